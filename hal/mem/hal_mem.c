/* HAL mem backend (hal/mem/hal_mem.h): hyq_state_t and hyq_cmd_t through hal_mem_box_t. */
#include "hal/mem/hal_mem.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    hal_mem_box_t *box;
    int64_t read_seq;     /* seq of the state hal_read returned last (-1: none) */
    int64_t next_cmd_seq; /* for the safe command: one past the last seq handed over */
    int64_t states_read, cmds_sent, cmds_refused, cmd_seq_mismatch;
} mem_ctx_t;

/* By URL there is no mailbox to hand over: mem:// is only for hal_mem_open. */
static int mem_open(void **ctx, const char *rest)
{
    (void)ctx;
    (void)rest;
    return -EINVAL;
}

int hal_mem_open(hal_t *h, hal_mem_box_t *box)
{
    if (h == NULL) {
        return -EINVAL;
    }
    h->ops = NULL; /* closed on failure, as hal_open leaves it */
    h->ctx = NULL;
    if (box == NULL) {
        return -EINVAL;
    }
    mem_ctx_t *c = calloc(1, sizeof *c);
    if (c == NULL) {
        return -ENOMEM;
    }
    c->box = box;
    c->read_seq = -1;
    h->ops = &hal_mem_ops;
    h->ctx = c;
    return 0;
}

static int mem_wait(void *ctx, int64_t timeout_us)
{
    (void)timeout_us; /* the state is there or it will not come while we wait */
    return ((mem_ctx_t *)ctx)->box->state_fresh ? 1 : 0;
}

static int mem_read(void *ctx, hyq_state_t *out)
{
    mem_ctx_t *c = ctx;
    if (out == NULL) {
        return -EINVAL;
    }
    if (c->read_seq < 0 && !c->box->state_fresh) {
        return -EAGAIN; /* nothing was ever handed over */
    }
    *out = c->box->state;
    if (c->box->state_fresh) {
        c->states_read++;
    }
    c->box->state_fresh = 0;
    c->read_seq = out->seq;
    return 0;
}

static void hand_over(mem_ctx_t *c, const hyq_cmd_t *cmd)
{
    c->box->cmd = *cmd;
    c->box->cmd.state_seq = c->read_seq; /* the pairing is the backend's, as in hal/sim */
    c->box->cmd_fresh = 1;
    c->cmds_sent++;
    if (cmd->seq >= c->next_cmd_seq) {
        c->next_cmd_seq = cmd->seq + 1;
    }
}

static int mem_write(void *ctx, const hyq_cmd_t *cmd)
{
    mem_ctx_t *c = ctx;
    if (cmd == NULL || !hal_cmd_ok(cmd)) {
        c->cmds_refused++;
        return -EINVAL;
    }
    if (cmd->state_seq != c->read_seq) {
        c->cmd_seq_mismatch++;
    }
    hand_over(c, cmd);
    return 0;
}

static int mem_safe(void *ctx)
{
    mem_ctx_t *c = ctx;
    hyq_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd); /* MODE_SAFE everywhere, no gains, no torque */
    cmd.seq = c->next_cmd_seq;
    hand_over(c, &cmd);
    return 0;
}

static void mem_close(void *ctx)
{
    free(ctx);
}

static int mem_stats(void *ctx, hal_stats_t *out)
{
    const mem_ctx_t *c = ctx;
    /* nothing is decoded or can go missing in a mailbox: no lost, dropped or malformed states */
    out->c.states_read = c->states_read;
    out->c.cmds_sent = c->cmds_sent;
    out->c.cmds_refused = c->cmds_refused;
    out->c.cmd_seq_mismatch = c->cmd_seq_mismatch;
    hal_stats_show(out, "states_read", c->states_read);
    hal_stats_show(out, "cmds_sent", c->cmds_sent);
    hal_stats_show(out, "cmds_refused", c->cmds_refused);
    hal_stats_show(out, "cmd_seq_mismatch", c->cmd_seq_mismatch);
    return 0;
}

const hal_ops_t hal_mem_ops = {
    .scheme = "mem",
    .open = mem_open,
    .wait = mem_wait,
    .read = mem_read,
    .write = mem_write,
    .safe = mem_safe,
    .close = mem_close,
    .stats = mem_stats,
};
