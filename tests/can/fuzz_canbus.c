/* libFuzzer target: the joint-bus decoder, the candump log parser and a valve board's state
 * machine. Odd first byte: the rest is a log line; even: a raw frame (id, flags, len, data).
 * Checks beyond "no crash": a frame that decodes re-encodes to the same bytes, the exact
 * frame length lies within its bounds, and no decoded value is NaN. Built and run by
 * tests/can/check_fuzz.sh (clang -fsanitize=fuzzer,address,undefined). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "hal/canbus/canbus.h"
#include "sim_rig/valve_emu/valve_node.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_round_trip(const canbus_frame_t *f, const canbus_msg_t *m)
{
    canbus_frame_t g;
    int rc = -1;
    switch (m->kind) {
    case CANBUS_MSG_NMT: rc = canbus_encode_nmt(m->u.nmt.cmd, m->node, &g); break;
    case CANBUS_MSG_SYNC: rc = canbus_encode_sync(m->u.sync_counter, &g); break;
    case CANBUS_MSG_EMCY: rc = canbus_encode_emcy(m->node, &m->u.emcy, &g); break;
    case CANBUS_MSG_STATE:
        if (!isfinite(m->u.state.q_rad) || !isfinite(m->u.state.qd_rad_s) ||
            !isfinite(m->u.state.tau_nm)) {
            abort();
        }
        rc = canbus_encode_state(m->node, &m->u.state, &g);
        break;
    case CANBUS_MSG_CMD:
        if (!isfinite(m->u.cmd.tau_ff_nm) || fabs(m->u.cmd.tau_ff_nm) > CANBUS_CMD_TAU_MAX_NM) {
            abort();
        }
        rc = canbus_encode_cmd(m->node, &m->u.cmd, &g);
        break;
    case CANBUS_MSG_HB: rc = canbus_encode_hb(m->node, m->u.hb_state, &g); break;
    case CANBUS_MSG_IMU_QUAT: {
        const double *q = m->u.imu.v;
        double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        if (!(q[0] >= 0.0) || fabs(n2 - 1.0) > 1e-9) {
            abort();
        }
        rc = canbus_encode_imu_quat(q, m->u.imu.status, m->u.imu.seq, &g);
        break;
    }
    case CANBUS_MSG_IMU_GYRO:
    case CANBUS_MSG_IMU_ACC:
        rc = canbus_encode_imu_vec(m->kind, m->u.imu.v, m->u.imu.seq, &g);
        break;
    }
    if (rc != 0 || g.id != f->id || g.len != f->len || memcmp(g.data, f->data, f->len) != 0) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) {
        return 0;
    }
    canbus_frame_t f;
    memset(&f, 0, sizeof f);
    if (data[0] & 1u) {
        char line[256];
        size_t n = size - 1 < sizeof line - 1 ? size - 1 : sizeof line - 1;
        memcpy(line, data + 1, n);
        line[n] = '\0';
        char ifname[16];
        double t;
        if (canbus_parse_log_line(line, &f, ifname, (int)sizeof ifname, &t) != 0) {
            return 0;
        }
        if (strlen(ifname) >= sizeof ifname || f.len > 8 || !isfinite(t)) {
            abort();
        }
    } else {
        if (size < 4) {
            return 0;
        }
        f.id = (uint32_t)(data[1] | (data[2] << 8)) & 0x7ffu;
        f.flags = (data[0] >> 1) & 0x7u;
        f.len = data[3] & 0x0fu; /* up to 15: a bad length must be refused, not read */
        size_t n = size - 4 > 8 ? 8 : size - 4;
        memcpy(f.data, data + 4, n);
    }
    uint32_t bits = canbus_frame_bits_exact(&f);
    uint32_t len = f.len > 8 ? 8u : f.len;
    if (!(f.flags & (CANBUS_F_EXT | CANBUS_F_ERR | CANBUS_F_RTR)) &&
        (bits < 8u * len + 47u || bits > canbus_frame_bits_worst(len))) {
        abort();
    }
    canbus_msg_t m;
    int rc = canbus_decode(&f, &m);
    if (rc != 0) {
        return 0;
    }
    if (f.len > 8) {
        abort();
    }
    check_round_trip(&f, &m);
    /* the board's state machine takes whatever decodes */
    static const vnode_config_t cfg = {.wd_cycles = 3, .wd_us = 1000, .hb_us = 100};
    vnode_t node;
    vnode_init(&node, (uint8_t)(m.node >= 1 && m.node <= 12 ? m.node : 1), &cfg);
    vnode_out_t out = {.n = 0};
    vnode_reset(&node, 0, &out);
    canbus_msg_t start;
    canbus_frame_t sf;
    canbus_encode_nmt(CANBUS_NMT_START, 0, &sf);
    canbus_decode(&sf, &start);
    vnode_on_msg(&node, &start, 0, &out);
    canbus_cmd_t applied;
    out.n = 0;
    vnode_on_sync(&node, m.kind == CANBUS_MSG_SYNC ? m.u.sync_counter : 0, 10, &applied, &out);
    vnode_on_msg(&node, &m, 20, &out);
    vnode_on_sync(&node, 1, 30, &applied, &out);
    vnode_poll(&node, 5000, &out);
    if (!isfinite(applied.tau_ff_nm) || out.n > 4) {
        abort();
    }
    return 0;
}
