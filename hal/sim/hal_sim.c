/* HAL sim backend (hal/sim/hal_sim.h): hyq_state_t from HYQ_STATE, hyq_cmd_t to HYQ_CMD. */
#include "hal/sim/hal_sim.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"
#include "lcm_types/hyq_msg.h"

/* Messages handled per hal_wait call before it looks at the clock again: a sender faster than
 * us must not keep hal_wait past its timeout. */
enum { SIM_DRAIN_MAX = 64 };

/* Dropped input is reported as an event at most once per this much state time. */
#define SIM_REPORT_EVERY_US 1000000
/* A state stream is one publisher's (robot_state_t.stream_id) with seq and utime advancing,
 * each step by at most these (a simulator never skips a second; a forged seq near INT64_MAX
 * would otherwise lock the real stream out for good). */
#define SIM_SEQ_STEP_MAX  1000
#define SIM_TIME_STEP_MAX 1000000
/* States that do not fit the current stream take over only after the current stream has been
 * silent this long: a restarted simulator (a new stream id, seq from 0) is followed, a second
 * publisher beside a live one is not. */
#define SIM_SWITCH_AFTER_US 100000
/* A state more than SIM_SEQ_GAP_NOW past the last accepted one (states lost, or one forged with
 * the stream's id and a seq ahead) is taken only once SIM_CONFIRM_N states in order, each at most
 * SIM_SEQ_GAP_NOW past the one before, have come with it and the current stream has not gone on
 * meanwhile: one forged datagram at seq + 500 was taken, the genuine states after it dropped as
 * stale, and the controller went safe at the gap it made (issue 27). */
#define SIM_SEQ_GAP_NOW 5
enum { SIM_CONFIRM_N = 3 };
enum { SIM_EVENTS_MAX = 4 };

typedef struct {
    lcm_t *lcm;
    int own_lcm; /* 1: created by open, destroyed by close */
    lcm_subscription_t *sub;
    hyq_state_t latest;     /* last accepted state */
    int have_state;         /* latest is valid */
    int fresh;              /* latest not yet returned by hal_read */
    int64_t read_seq;       /* seq of the state last returned by hal_read (-1: none) */
    int64_t read_t_us;      /* its time */
    int64_t next_cmd_seq;   /* for safe commands: one past the last seq sent */
    uint8_t cmd_buf[1024];  /* encoded HYQ_CMD (524 B): no allocation per period */
    int64_t stream_id;      /* of the current stream */
    int64_t last_accept_us; /* monotonic clock of the last accepted state */
    int64_t bad_reported;   /* dropped states already said in an event */
    int64_t bad_report_t_us;
    hyq_robot_state_t ahead;        /* the last of a run of states ahead of the stream, held */
    int ahead_n;                    /* how many in that run (0: none held) */
    hal_event_t ev[SIM_EVENTS_MAX]; /* stream changes, said at the next hal_events */
    int n_ev;
    hal_sim_counters_t n;
} sim_ctx_t;

static int64_t mono_us(void)
{
    struct timespec ts;
    /* CLOCK_MONOTONIC cannot fail with a valid pointer; no check needed beyond that. */
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* 1 if the message is a usable state. */
static int state_ok(const hyq_robot_state_t *m)
{
    if (!hal_all_finite(m->q_rad, HYQ_N_JOINTS) || !hal_all_finite(m->qd_rad_s, HYQ_N_JOINTS) ||
        !hal_all_finite(m->tau_nm, HYQ_N_JOINTS) || !hal_all_finite(m->imu_quat_wxyz, 4) ||
        !hal_all_finite(m->imu_gyro_rad_s, 3) || !hal_all_finite(m->imu_acc_m_s2, 3)) {
        return 0;
    }
    /* A quaternion far from unit length is a sender bug, not an orientation. */
    double n2 = 0.0;
    for (int i = 0; i < 4; i++) {
        n2 += m->imu_quat_wxyz[i] * m->imu_quat_wxyz[i];
    }
    return n2 > 0.81 && n2 < 1.21;
}

__attribute__((format(printf, 3, 4))) static void queue_event(sim_ctx_t *c, int kind,
                                                              const char *fmt, ...)
{
    if (c->n_ev >= SIM_EVENTS_MAX) {
        c->n.events_dropped++; /* the other counters still say what happened */
        return;
    }
    hal_event_t *e = &c->ev[c->n_ev++];
    memset(e, 0, sizeof *e);
    e->t_us = c->latest.t_us;
    e->kind = kind;
    e->leg = -1;
    e->joint = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->text, sizeof e->text, fmt, ap);
    va_end(ap);
}

/* Where m stands against the current stream. */
enum { ST_NEXT, ST_RESEND, ST_CONFLICT, ST_STALE, ST_JUMP, ST_FOREIGN };
static int classify(const sim_ctx_t *c, const hyq_robot_state_t *m)
{
    const hyq_state_t *l = &c->latest;
    if (m->stream_id != c->stream_id) {
        return ST_FOREIGN;
    }
    if (m->seq == l->seq && m->utime == l->t_us) {
        hyq_state_t s;
        hyq_msg_to_state(m, &s);
        s.rx_mono_us = l->rx_mono_us;
        return memcmp(&s, l, sizeof s) == 0 ? ST_RESEND : ST_CONFLICT;
    }
    if (m->seq <= l->seq || m->utime <= l->t_us) {
        return ST_STALE;
    }
    /* both > the last: the differences cannot overflow past INT64_MAX unless huge */
    if ((uint64_t)m->seq - (uint64_t)l->seq > SIM_SEQ_STEP_MAX ||
        (uint64_t)m->utime - (uint64_t)l->t_us > SIM_TIME_STEP_MAX) {
        return ST_JUMP;
    }
    return ST_NEXT;
}

/* The kernel's receive time (SO_TIMESTAMP, wall clock) on our monotonic clock. */
static int64_t rx_mono(const lcm_recv_buf_t *rbuf)
{
    struct timespec rt;
    (void)clock_gettime(CLOCK_REALTIME, &rt);
    int64_t now_wall = (int64_t)rt.tv_sec * 1000000 + rt.tv_nsec / 1000;
    int64_t now = mono_us();
    int64_t age = now_wall - rbuf->recv_utime;
    return rbuf->recv_utime > 0 && age >= 0 && age < 10000000 ? now - age : now;
}

static void accept_state(sim_ctx_t *c, const hyq_robot_state_t *m, int64_t rx_us)
{
    if (c->have_state && m->stream_id == c->stream_id && m->seq > c->latest.seq + 1) {
        c->n.seq_lost += m->seq - c->latest.seq - 1;
    }
    /* rx_mono_us: when the first state not yet read arrived, i.e. when the loop should have
     * woken; a reader that fell behind (the newest replaces the rest) still sees how late */
    int64_t first_rx_us = c->fresh ? c->latest.rx_mono_us : rx_us;
    if (c->fresh) {
        c->n.states_skipped++;
    }
    hyq_msg_to_state(m, &c->latest);
    c->latest.rx_mono_us = first_rx_us;
    c->stream_id = m->stream_id;
    c->have_state = 1;
    c->fresh = 1;
    c->last_accept_us = rx_us;
    c->n.states_accepted++;
}

/* The current stream's next state, or one of a run ahead of it (SIM_SEQ_GAP_NOW). */
static void take_next(sim_ctx_t *c, const hyq_robot_state_t *m, int64_t rx_us)
{
    if (!c->have_state || m->seq - c->latest.seq <= SIM_SEQ_GAP_NOW) {
        c->n.jumps += c->ahead_n; /* the stream went on: what was ahead of it was not its own */
        c->ahead_n = 0;
        accept_state(c, m, rx_us);
        return;
    }
    const hyq_robot_state_t *a = &c->ahead;
    int follows = c->ahead_n > 0 && m->seq > a->seq && m->seq - a->seq <= SIM_SEQ_GAP_NOW &&
                  m->utime > a->utime && m->utime - a->utime <= SIM_TIME_STEP_MAX;
    if (!follows) {
        c->n.jumps += c->ahead_n;
        c->ahead_n = 0;
    }
    c->ahead = *m;
    if (++c->ahead_n >= SIM_CONFIRM_N) {
        c->ahead_n = 0;
        accept_state(c, m, rx_us); /* states really were lost: the gap is counted */
    }
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    sim_ctx_t *c = user;
    hyq_robot_state_t m;
    if (rbuf->data_size > INT32_MAX) {
        c->n.malformed++;
        return;
    }
    int len = (int)rbuf->data_size;
    /* Exactly one whole message: a shorter buffer fails decode, a longer one is not ours. */
    if (hyq_robot_state_t_decode(rbuf->data, 0, len, &m) != len || !state_ok(&m)) {
        c->n.malformed++;
        return;
    }
    int64_t rx_us = rx_mono(rbuf);
    int k = c->have_state ? classify(c, &m) : ST_NEXT;
    switch (k) {
    case ST_NEXT: take_next(c, &m, rx_us); return;
    case ST_RESEND:
        /* lockstep: our answer to it was lost; answer it again (the same sample) */
        if (!c->fresh && c->read_seq == m.seq) {
            c->fresh = 1;
            c->n.resends++;
        }
        return;
    default: break;
    }
    /* Not the current stream's next state: dropped, unless the current stream is gone. */
    if (rx_us - c->last_accept_us <= SIM_SWITCH_AFTER_US) {
        int64_t *cnt = k == ST_CONFLICT ? &c->n.conflicts
                       : k == ST_STALE  ? &c->n.stale
                       : k == ST_JUMP   ? &c->n.jumps
                                        : &c->n.foreign;
        (*cnt)++;
    } else {
        queue_event(c, HAL_EV_FAULT, "hal sim: state stream %s: seq %lld -> %lld, %.0f ms silent",
                    m.stream_id != c->stream_id ? "restarted" : "resynchronised",
                    (long long)c->latest.seq, (long long)m.seq,
                    (double)(rx_us - c->last_accept_us) * 1e-3);
        c->n.switches++;
        c->have_state = 0; /* no gap counted across streams */
        c->ahead_n = 0;
        accept_state(c, &m, rx_us);
    }
}

static int sim_attach(sim_ctx_t *c, lcm_t *lcm, int own)
{
    memset(c, 0, sizeof *c);
    c->lcm = lcm;
    c->own_lcm = own;
    c->read_seq = -1;
    c->bad_report_t_us = INT64_MIN;
    c->sub = lcm_subscribe(lcm, HYQ_CH_STATE, on_state, c);
    if (c->sub == NULL) {
        fprintf(stderr, "hal_sim: lcm_subscribe(%s) failed\n", HYQ_CH_STATE);
        return -EIO;
    }
    return 0;
}

static int sim_open(void **ctx, const char *rest)
{
    if (ctx == NULL || rest == NULL) {
        return -EINVAL;
    }
    char why[320];
    const char *url = hyq_lcm_url(rest, 0, why, sizeof why); /* "": the default */
    if (url == NULL) {
        fprintf(stderr, "hal_sim: %s\n", why);
        return -EINVAL;
    }
    sim_ctx_t *c = malloc(sizeof *c);
    if (c == NULL) {
        fprintf(stderr, "hal_sim: malloc: out of memory\n");
        return -ENOMEM;
    }
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "hal_sim: lcm_create(%s) failed (no multicast route?)\n", url);
        free(c);
        return -EIO;
    }
    int rc = sim_attach(c, lcm, 1);
    if (rc < 0) {
        lcm_destroy(lcm);
        free(c);
        return rc;
    }
    *ctx = c;
    return 0;
}

int hal_sim_open_shared(hal_t *h, lcm_t *lcm)
{
    if (h == NULL) {
        return -EINVAL;
    }
    h->ops = NULL; /* closed on failure, as hal_open leaves it */
    h->ctx = NULL;
    if (lcm == NULL) {
        return -EINVAL;
    }
    sim_ctx_t *c = malloc(sizeof *c);
    if (c == NULL) {
        fprintf(stderr, "hal_sim: malloc: out of memory\n");
        return -ENOMEM;
    }
    int rc = sim_attach(c, lcm, 0); /* borrowed: close leaves it open */
    if (rc < 0) {
        free(c);
        return rc;
    }
    h->ops = &hal_sim_ops;
    h->ctx = c;
    return 0;
}

int hal_sim_counters(const hal_t *h, hal_sim_counters_t *out)
{
    if (h == NULL || h->ops != &hal_sim_ops || out == NULL) {
        return -EINVAL;
    }
    *out = ((const sim_ctx_t *)h->ctx)->n;
    return 0;
}

static int sim_lcm_url(const char *rest, hal_lcm_info_t *out)
{
    const char *url = hyq_lcm_url(rest, 0, out->why, sizeof out->why); /* "": the default */
    if (url == NULL) {
        return -EINVAL;
    }
    if (strlen(url) >= sizeof out->url) {
        return -ENAMETOOLONG;
    }
    memcpy(out->url, url, strlen(url) + 1);
    out->carries_io = 1;
    return 0;
}

static int sim_wait(void *ctx, int64_t timeout_us)
{
    sim_ctx_t *c = ctx;
    int64_t deadline_us = mono_us() + (timeout_us > 0 ? timeout_us : 0);
    for (;;) {
        /* Take everything already there, so that the newest state wins. */
        for (int i = 0; i < SIM_DRAIN_MAX; i++) {
            int rc = lcm_handle_timeout(c->lcm, 0);
            if (rc < 0) {
                c->n.lcm_errors++;
                return -EIO;
            }
            if (rc == 0) {
                break;
            }
        }
        if (c->fresh) {
            return 1;
        }
        int64_t left_us = deadline_us - mono_us();
        if (left_us <= 0) {
            return 0;
        }
        /* Round up: waking early would only spin. */
        int64_t left_ms = (left_us + 999) / 1000;
        int rc = lcm_handle_timeout(c->lcm, left_ms > 1000000 ? 1000000 : (int)left_ms);
        if (rc < 0) {
            if (errno == EINTR) {
                return -EINTR; /* a signal (hyqctl's SIGTERM): let the caller look */
            }
            c->n.lcm_errors++;
            return -EIO;
        }
    }
}

static int sim_read(void *ctx, hyq_state_t *out)
{
    sim_ctx_t *c = ctx;
    if (out == NULL) {
        return -EINVAL;
    }
    if (!c->have_state) {
        return -EAGAIN;
    }
    *out = c->latest;
    if (c->fresh) {
        c->n.states_read++;
    }
    c->fresh = 0;
    c->read_seq = c->latest.seq;
    c->read_t_us = c->latest.t_us;
    return 0;
}

static int publish_cmd(sim_ctx_t *c, const hyq_cmd_t *cmd)
{
    hyq_joint_cmd_t m;
    /* The pairing is the backend's: the lockstep simulator steps on the state we last read. */
    hyq_msg_from_cmd(cmd, c->read_t_us, &m);
    m.state_seq = c->read_seq;
    int len = hyq_joint_cmd_t_encode(c->cmd_buf, 0, (int)sizeof c->cmd_buf, &m);
    if (len < 0 || lcm_publish(c->lcm, HYQ_CH_CMD, c->cmd_buf, (unsigned)len) != 0) {
        c->n.publish_errors++;
        return -EIO;
    }
    c->n.cmds_sent++;
    if (cmd->seq >= c->next_cmd_seq) {
        c->next_cmd_seq = cmd->seq + 1;
    }
    return 0;
}

static int sim_write(void *ctx, const hyq_cmd_t *cmd)
{
    sim_ctx_t *c = ctx;
    if (cmd == NULL || !hal_cmd_ok(cmd)) {
        c->n.cmds_refused++;
        return -EINVAL;
    }
    if (cmd->state_seq != c->read_seq) {
        c->n.cmd_seq_mismatch++;
    }
    return publish_cmd(c, cmd);
}

static int sim_safe(void *ctx)
{
    sim_ctx_t *c = ctx;
    hyq_cmd_t cmd;
    /* All zero: MODE_SAFE (the simulator applies its own safe damping), no gains, no torque. */
    memset(&cmd, 0, sizeof cmd);
    cmd.seq = c->next_cmd_seq;
    cmd.state_seq = c->read_seq;
    return publish_cmd(c, &cmd);
}

static void sim_close(void *ctx)
{
    sim_ctx_t *c = ctx;
    if (c == NULL) {
        return;
    }
    if (c->sub != NULL && lcm_unsubscribe(c->lcm, c->sub) != 0) {
        fprintf(stderr, "hal_sim: lcm_unsubscribe(%s) failed\n", HYQ_CH_STATE);
    }
    if (c->own_lcm) {
        lcm_destroy(c->lcm);
    }
    free(c);
}

static int sim_stats(void *ctx, hal_stats_t *out)
{
    const hal_sim_counters_t *n = &((const sim_ctx_t *)ctx)->n;
    out->c = (hal_counters_t){
        .states_read = n->states_read,
        .states_lost = n->seq_lost,
        .states_dropped = n->malformed + n->stale + n->foreign + n->jumps + n->conflicts,
        .malformed = n->malformed,
        .cmds_sent = n->cmds_sent,
        .cmds_refused = n->cmds_refused,
        .cmd_seq_mismatch = n->cmd_seq_mismatch,
        .events_dropped = n->events_dropped,
    };
    hal_stats_show(out, "states_accepted", n->states_accepted);
    hal_stats_show(out, "states_read", n->states_read);
    hal_stats_show(out, "states_skipped", n->states_skipped);
    hal_stats_show(out, "malformed", n->malformed);
    hal_stats_show(out, "stale", n->stale);
    hal_stats_show(out, "foreign", n->foreign);
    hal_stats_show(out, "jumps", n->jumps);
    hal_stats_show(out, "conflicts", n->conflicts);
    hal_stats_show(out, "resends", n->resends);
    hal_stats_show(out, "switches", n->switches);
    hal_stats_show(out, "seq_lost", n->seq_lost);
    hal_stats_show(out, "cmds_sent", n->cmds_sent);
    hal_stats_show(out, "cmds_refused", n->cmds_refused);
    hal_stats_show(out, "cmd_seq_mismatch", n->cmd_seq_mismatch);
    hal_stats_show(out, "publish_errors", n->publish_errors);
    hal_stats_show(out, "lcm_errors", n->lcm_errors);
    return 0;
}

/* One event when states were dropped since the last one, at most once a second of state time:
 * junk on HYQ_STATE is worth knowing of, not worth a flood of events. */
static int sim_events(void *ctx, hal_event_t *out, int max)
{
    sim_ctx_t *c = ctx;
    int k = 0;
    for (; k < c->n_ev && k < max; k++) {
        out[k] = c->ev[k];
    }
    memmove(c->ev, c->ev + k, (size_t)(c->n_ev - k) * sizeof c->ev[0]);
    c->n_ev -= k;
    const hal_sim_counters_t *n = &c->n;
    int64_t bad = n->malformed + n->stale + n->foreign + n->jumps + n->conflicts;
    if (k >= max || bad == c->bad_reported ||
        (c->bad_report_t_us != INT64_MIN &&
         c->read_t_us - c->bad_report_t_us < SIM_REPORT_EVERY_US)) {
        return k;
    }
    hal_event_t *e = &out[k];
    memset(e, 0, sizeof *e);
    e->t_us = c->read_t_us;
    e->kind = HAL_EV_FAULT;
    e->leg = -1;
    e->joint = -1;
    /* foreign, jumping or conflicting states are another sender on HYQ_STATE: forged or a
     * second simulator; either way not the robot */
    snprintf(e->text, sizeof e->text,
             "hal sim: dropped %lld malformed, %lld stale, %lld foreign, %lld jumps, %lld forged",
             (long long)n->malformed, (long long)n->stale, (long long)n->foreign,
             (long long)n->jumps, (long long)n->conflicts);
    c->bad_reported = bad;
    c->bad_report_t_us = c->read_t_us;
    return k + 1;
}

const hal_ops_t hal_sim_ops = {
    .scheme = "sim",
    .open = sim_open,
    .wait = sim_wait,
    .read = sim_read,
    .write = sim_write,
    .safe = sim_safe,
    .close = sim_close,
    .stats = sim_stats,
    .events = sim_events,
    .lcm_url = sim_lcm_url,
};
