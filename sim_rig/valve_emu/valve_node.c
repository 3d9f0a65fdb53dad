#include "sim_rig/valve_emu/valve_node.h"

#include <math.h>
#include <string.h>

static void out_push(vnode_out_t *out, const canbus_frame_t *f)
{
    if (out != NULL && out->n < (int)(sizeof out->f / sizeof out->f[0])) {
        out->f[out->n++] = *f;
    }
}

static void send_hb(vnode_t *n, vnode_out_t *out)
{
    canbus_frame_t f;
    if (canbus_encode_hb(n->node_id, n->state, &f) == 0) {
        out_push(out, &f);
    }
}

static void send_emcy(vnode_t *n, uint16_t code, uint32_t detail, vnode_out_t *out)
{
    canbus_emcy_t e = {
        .code = code, .err_reg = n->faults, .node_state = n->state, .detail = detail};
    canbus_frame_t f;
    if (canbus_encode_emcy(n->node_id, &e, &f) == 0) {
        out_push(out, &f);
    }
}

void vnode_init(vnode_t *n, uint8_t node_id, const vnode_config_t *cfg)
{
    memset(n, 0, sizeof *n);
    n->node_id = node_id;
    n->cfg = *cfg;
    n->state = CANBUS_NODE_BOOT;
}

void vnode_reset(vnode_t *n, int64_t now_us, vnode_out_t *out)
{
    uint8_t had_faults = n->faults;
    if (n->state == CANBUS_NODE_OPERATIONAL) {
        n->cnt.left_operational++;
    }
    n->state = CANBUS_NODE_BOOT;
    n->faults = 0;
    n->have_cmd = false;
    n->cmd_fresh = false;
    n->cycles_without_cmd = 0;
    send_hb(n, out); /* boot-up message: state BOOT */
    if (had_faults) {
        send_emcy(n, CANBUS_EMCY_NONE, 0, out);
    }
    n->state = CANBUS_NODE_PREOP;
    n->next_hb_us = now_us + n->cfg.hb_us;
}

static void trip(vnode_t *n, int64_t now_us, vnode_out_t *out)
{
    n->state = CANBUS_NODE_FAULT;
    n->cnt.left_operational++;
    n->faults |= CANBUS_ST_WATCHDOG;
    n->have_cmd = false;
    n->cnt.wd_trips++;
    int64_t ms = (now_us - n->last_cmd_us) / 1000;
    send_emcy(n, CANBUS_EMCY_CMD_TIMEOUT, ms < 0 ? 0u : (uint32_t)ms, out);
    send_hb(n, out); /* says FAULT now rather than at the next period */
}

void vnode_on_msg(vnode_t *n, const canbus_msg_t *m, int64_t now_us, vnode_out_t *out)
{
    if (m->kind == CANBUS_MSG_NMT && (m->node == 0 || m->node == n->node_id)) {
        switch (m->u.nmt.cmd) {
        case CANBUS_NMT_START:
            if (n->state == CANBUS_NODE_PREOP) {
                n->state = CANBUS_NODE_OPERATIONAL;
                n->have_cmd = false;
                n->cmd_fresh = false;
                n->cycles_without_cmd = 0;
                n->last_cmd_us = now_us; /* armed by the first valid command (below) */
                send_hb(n, out);
            }
            break;
        case CANBUS_NMT_ENTER_PREOP:
            if (n->state == CANBUS_NODE_OPERATIONAL) {
                n->state = CANBUS_NODE_PREOP;
                n->cnt.left_operational++;
                n->have_cmd = false;
                send_hb(n, out);
            }
            break;
        case CANBUS_NMT_RESET: vnode_reset(n, now_us, out); break;
        default: break;
        }
        return;
    }
    if (m->kind != CANBUS_MSG_CMD || m->node != n->node_id) {
        return;
    }
    if (n->state != CANBUS_NODE_OPERATIONAL) {
        n->cnt.cmds_refused++;
        return;
    }
    if (m->u.cmd.seq6 != (n->last_sync & 0x3fu)) {
        n->cnt.cmds_stale++;
        return;
    }
    n->cmd = m->u.cmd;
    n->have_cmd = true;
    n->cmd_fresh = true;
    n->last_cmd_us = now_us;
    n->faults &= (uint8_t)~CANBUS_ST_CMD_REFUSED;
    n->cnt.cmds_ok++;
}

void vnode_on_bad_cmd(vnode_t *n)
{
    n->cnt.cmds_refused++;
    n->faults |= CANBUS_ST_CMD_REFUSED;
}

void vnode_on_sync(vnode_t *n, uint8_t counter, int64_t now_us, canbus_cmd_t *applied,
                   vnode_out_t *out)
{
    n->cnt.syncs++;
    if (n->state == CANBUS_NODE_OPERATIONAL) {
        if (n->cmd_fresh) {
            n->cycles_without_cmd = 0;
        } else if (n->have_cmd && ++n->cycles_without_cmd >= n->cfg.wd_cycles) {
            trip(n, now_us, out);
        }
    }
    n->cmd_fresh = false;
    n->last_sync = counter;
    canbus_cmd_t safe = {.mode = CANBUS_MODE_SAFE, .seq6 = 0, .tau_ff_nm = 0.0};
    *applied = (n->state == CANBUS_NODE_OPERATIONAL && n->have_cmd) ? n->cmd : safe;
}

void vnode_poll(vnode_t *n, int64_t now_us, vnode_out_t *out)
{
    if (n->state == CANBUS_NODE_OPERATIONAL && n->have_cmd &&
        now_us - n->last_cmd_us >= n->cfg.wd_us) {
        trip(n, now_us, out);
    }
    if (n->cfg.hb_us > 0 && now_us >= n->next_hb_us) {
        send_hb(n, out);
        n->next_hb_us = now_us + n->cfg.hb_us;
    }
}

int64_t vnode_next_deadline_us(const vnode_t *n)
{
    int64_t t = INT64_MAX;
    /* saturating: the IMU board's watchdog is INT64_MAX (never) */
    if (n->state == CANBUS_NODE_OPERATIONAL && n->have_cmd &&
        n->cfg.wd_us < INT64_MAX - n->last_cmd_us) {
        t = n->last_cmd_us + n->cfg.wd_us;
    }
    if (n->cfg.hb_us > 0 && n->next_hb_us < t) {
        t = n->next_hb_us;
    }
    return t;
}

uint8_t vnode_status(const vnode_t *n)
{
    uint8_t st = (uint8_t)(n->state & CANBUS_ST_NODE_MASK) | n->faults;
    if (n->state == CANBUS_NODE_OPERATIONAL && n->have_cmd && n->cmd.mode == CANBUS_MODE_TORQUE) {
        st |= CANBUS_ST_ACTIVE;
    }
    return st;
}

void vnode_state_frame(const vnode_t *n, double q_rad, double qd_rad_s, double tau_nm,
                       canbus_frame_t *f)
{
    canbus_state_t s = {.q_rad = q_rad,
                        .qd_rad_s = qd_rad_s,
                        .tau_nm = tau_nm,
                        .status = vnode_status(n),
                        .seq = n->last_sync};
    if (!isfinite(q_rad) || !isfinite(qd_rad_s) || !isfinite(tau_nm)) {
        s.q_rad = s.qd_rad_s = s.tau_nm = 0.0;
        s.status |= CANBUS_ST_SENSOR;
    }
    (void)canbus_encode_state(n->node_id, &s, f); /* finite, valid status: cannot fail */
}
