#include "sim_rig/valve_emu/valve_emu.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal/canbus/can_sock.h"
#include "hal/socketcan/sc_url.h"

enum { IMU = CANBUS_N_NODES }; /* index of the IMU board in node[] and mute[] */

struct vemu {
    vemu_config_t cfg;
    int n_socks; /* n_buses, + 1 with the IMU bus (the last) */
    can_sock_t bus[CANBUS_MAX_BUSES + 1];
    vnode_t node[CANBUS_N_NODES + 1];
    bool mute[CANBUS_N_NODES + 1];
    /* Fault injection (vemu_set_freeze): the board's readings as at the first frozen cycle. */
    bool freeze[CANBUS_N_NODES];
    bool frozen_set[CANBUS_N_NODES];
    double freeze_q_rad[CANBUS_N_NODES]; /* NaN: hold the measured q */
    double frozen_q_rad[CANBUS_N_NODES], frozen_tau_nm[CANBUS_N_NODES];
    bool bus_down[CANBUS_MAX_BUSES + 1]; /* said once per down episode */
    canbus_cmd_t applied[CANBUS_N_NODES];
    /* The cycle being gathered: SYNC counter, buses that sent it, deadline. */
    bool pending;
    uint8_t pending_counter;
    uint32_t pending_mask;
    int64_t pending_deadline_us;
    hyq_cmd_t cmd;
    hyq_state_t state;
    vemu_stats_t st;
};

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

void vemu_config_default(vemu_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->period_us = 1000;
    cfg->node.wd_cycles = 20;
    cfg->node.wd_us = 50000;
    cfg->node.hb_us = 100000;
    cfg->sync_gather_us = 20000;
}

int vemu_config_parse_url(vemu_config_t *cfg, const char *url)
{
    const char *scheme = "socketcan://";
    if (url == NULL || strncmp(url, scheme, strlen(scheme)) != 0) {
        fprintf(stderr, "vemu: bus URL must start with %s\n", scheme);
        return -EINVAL;
    }
    sc_url_t u;
    int rc = sc_url_parse(url + strlen(scheme), &u);
    if (rc < 0) {
        return rc;
    }
    cfg->n_buses = u.n_buses;
    for (int b = 0; b < u.n_buses; b++) {
        memcpy(cfg->name_store[b], u.ifname[b], sizeof cfg->name_store[b]);
        cfg->buses[b] = cfg->name_store[b];
    }
    cfg->imu_bus = NULL;
    if (u.imu_ifname[0] != '\0') {
        memcpy(cfg->name_store[CANBUS_MAX_BUSES], u.imu_ifname, sizeof cfg->name_store[0]);
        cfg->imu_bus = cfg->name_store[CANBUS_MAX_BUSES];
    }
    cfg->period_us = u.period_us;
    return 0;
}

static void log_frames(vemu_t *e, int joint, const vnode_out_t *out)
{
    if (e->cfg.log == NULL) {
        return;
    }
    for (int i = 0; i < out->n; i++) {
        canbus_msg_t m;
        if (canbus_decode(&out->f[i], &m) != 0) {
            continue;
        }
        char text[96];
        if (m.kind == CANBUS_MSG_EMCY) {
            snprintf(text, sizeof text, "%s: EMCY 0x%04x err 0x%02x (%s), detail %u",
                     hyq_joint_name(joint), m.u.emcy.code, m.u.emcy.err_reg,
                     canbus_node_state_name(m.u.emcy.node_state), m.u.emcy.detail);
            e->cfg.log(e->cfg.user, joint, m.u.emcy.code, text);
        }
    }
}

/* The buses whose SYNC completes a cycle: all but those that went down (a board set on a real
 * bus does not wait for the other buses; the gather only keeps the physics in step). */
static uint32_t live_buses(const vemu_t *e)
{
    uint32_t m = 0;
    for (int b = 0; b < e->n_socks; b++) {
        m |= e->bus_down[b] ? 0u : 1u << b;
    }
    return m;
}

/* Bus index of board k (a joint, or IMU). */
static int bus_of(const vemu_t *e, int k)
{
    return k == IMU ? e->cfg.n_buses : canbus_bus_of_joint(k, e->cfg.n_buses);
}

static int n_boards(const vemu_t *e)
{
    return e->cfg.imu_bus ? CANBUS_N_NODES + 1 : CANBUS_N_NODES;
}

/* Sends a board's frames on its bus, unless the board is muted. */
static void send_out(vemu_t *e, int joint, const vnode_out_t *out)
{
    if (e->mute[joint]) {
        return;
    }
    int b = bus_of(e, joint);
    can_sock_t *s = &e->bus[b];
    for (int i = 0; i < out->n; i++) {
        int rc = can_sock_send(s, &out->f[i]);
        if (rc == 0) {
            e->st.tx_frames++;
        } else {
            e->st.tx_errors++;
        }
        if (rc == -ENETDOWN || rc == -ENODEV || rc == -ENXIO) {
            e->bus_down[b] = true; /* the send took the socket's error: poll will not say it */
        }
    }
    log_frames(e, joint, out);
}

int vemu_open(vemu_t **out, const vemu_config_t *cfg)
{
    *out = NULL;
    if (cfg->n_buses < 1 || cfg->n_buses > CANBUS_MAX_BUSES || cfg->step == NULL ||
        cfg->period_us <= 0 || cfg->node.wd_cycles < 1) {
        fprintf(stderr, "vemu: bad configuration\n");
        return -EINVAL;
    }
    vemu_t *e = calloc(1, sizeof *e);
    if (e == NULL) {
        fprintf(stderr, "vemu: calloc failed\n");
        return -ENOMEM;
    }
    e->cfg = *cfg;
    /* Own copies of the names: the caller's config (and its name_store) may go away. */
    for (int b = 0; b < cfg->n_buses + 1; b++) {
        const char *name = b < cfg->n_buses ? cfg->buses[b] : cfg->imu_bus;
        if (name == NULL) {
            continue;
        }
        snprintf(e->cfg.name_store[b], sizeof e->cfg.name_store[b], "%s", name);
        if (b < cfg->n_buses) {
            e->cfg.buses[b] = e->cfg.name_store[b];
        } else {
            e->cfg.imu_bus = e->cfg.name_store[b];
        }
    }
    for (int b = 0; b <= CANBUS_MAX_BUSES; b++) {
        e->bus[b].fd = -1;
    }
    e->n_socks = cfg->n_buses + (cfg->imu_bus ? 1 : 0);
    /* The boards listen to NMT, SYNC and commands; the rest never reaches user space. */
    const can_sock_filter_t filt[] = {
        {CANBUS_ID_NMT, 0x7ff}, {CANBUS_ID_SYNC, 0x7ff}, {CANBUS_ID_CMD, 0x780}};
    for (int b = 0; b < e->n_socks; b++) {
        int rc = can_sock_open(&e->bus[b], b < cfg->n_buses ? cfg->buses[b] : cfg->imu_bus, filt, 3,
                               true);
        if (rc < 0) {
            vemu_close(e);
            return rc;
        }
    }
    int64_t now = mono_us();
    /* The IMU takes no commands: its watchdog never trips. */
    const vnode_config_t imu_cfg = {
        .wd_cycles = UINT32_MAX, .wd_us = INT64_MAX, .hb_us = cfg->node.hb_us};
    for (int j = 0; j < n_boards(e); j++) {
        vnode_init(&e->node[j], j == IMU ? CANBUS_IMU_NODE : (uint8_t)canbus_node_of_joint(j),
                   j == IMU ? &imu_cfg : &cfg->node);
        vnode_out_t o = {.n = 0};
        vnode_reset(&e->node[j], now, &o);
        send_out(e, j, &o);
    }
    *out = e;
    return 0;
}

void vemu_close(vemu_t *e)
{
    if (e == NULL) {
        return;
    }
    for (int b = 0; b <= CANBUS_MAX_BUSES; b++) {
        can_sock_close(&e->bus[b]);
    }
    free(e);
}

void vemu_set_mute(vemu_t *e, int joint, bool mute)
{
    if (joint >= 0 && joint < n_boards(e)) {
        e->mute[joint] = mute;
    }
}

void vemu_set_freeze(vemu_t *e, int joint, bool freeze, double q_rad)
{
    if (joint >= 0 && joint < CANBUS_N_NODES) {
        e->freeze[joint] = freeze;
        e->frozen_set[joint] = false;
        e->freeze_q_rad[joint] = q_rad;
    }
}

int vemu_node_state(const vemu_t *e, int joint)
{
    return (joint >= 0 && joint < n_boards(e)) ? e->node[joint].state : -1;
}

void vemu_get_stats(const vemu_t *e, vemu_stats_t *out)
{
    *out = e->st;
    out->wd_trips = out->cmds_ok = out->cmds_stale = out->cmds_refused = 0;
    out->left_operational = 0;
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        out->left_operational += e->node[j].cnt.left_operational;
        out->wd_trips += e->node[j].cnt.wd_trips;
        out->cmds_ok += e->node[j].cnt.cmds_ok;
        out->cmds_stale += e->node[j].cnt.cmds_stale;
        out->cmds_refused += e->node[j].cnt.cmds_refused;
    }
    out->rx_overflow = 0;
    for (int b = 0; b < e->n_socks; b++) {
        out->rx_overflow += e->bus[b].cnt.rx_overflow;
    }
}

/* The IMU board's three frames for this period; a non-finite reading: identity, zeros and
 * the sensor bit (never a NaN on the bus). */
static void send_imu(vemu_t *e)
{
    const hyq_state_t *st = &e->state;
    vnode_t *n = &e->node[IMU];
    uint8_t status = vnode_status(n) & CANBUS_ST_NODE_MASK;
    vnode_out_t o = {.n = 3};
    const double one[4] = {1.0, 0.0, 0.0, 0.0}, zero[3] = {0.0, 0.0, 0.0};
    bool ok = true;
    for (int i = 0; i < 4; i++) {
        ok = ok && isfinite(st->imu_quat_wxyz[i]);
    }
    for (int i = 0; i < 3; i++) {
        ok = ok && isfinite(st->imu_gyro_rad_s[i]) && isfinite(st->imu_acc_m_s2[i]);
    }
    if (!ok || canbus_encode_imu_quat(st->imu_quat_wxyz, status, n->last_sync, &o.f[0]) < 0) {
        ok = false;
        (void)canbus_encode_imu_quat(one, status | CANBUS_ST_SENSOR, n->last_sync, &o.f[0]);
    }
    (void)canbus_encode_imu_vec(CANBUS_MSG_IMU_GYRO, ok ? st->imu_gyro_rad_s : zero, n->last_sync,
                                &o.f[1]);
    (void)canbus_encode_imu_vec(CANBUS_MSG_IMU_ACC, ok ? st->imu_acc_m_s2 : zero, n->last_sync,
                                &o.f[2]);
    send_out(e, IMU, &o);
}

/* One physics period for the gathered SYNC: watchdogs, step(), state frames. */
static int run_cycle(vemu_t *e, int64_t now)
{
    uint32_t all = (1u << e->n_socks) - 1u;
    if ((e->pending_mask & all) != all) {
        e->st.partial_cycles++;
    }
    memset(&e->cmd, 0, sizeof e->cmd);
    e->cmd.seq = (int64_t)e->st.cycles;
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        int b = canbus_bus_of_joint(j, e->cfg.n_buses);
        if (e->pending_mask & (1u << b)) {
            vnode_out_t o = {.n = 0};
            vnode_on_sync(&e->node[j], e->pending_counter, now, &e->applied[j], &o);
            send_out(e, j, &o);
        }
        e->cmd.mode[j] = e->applied[j].mode == CANBUS_MODE_TORQUE ? HYQ_MODE_TORQUE : HYQ_MODE_SAFE;
        e->cmd.tau_ff_nm[j] = e->cmd.mode[j] == HYQ_MODE_TORQUE ? e->applied[j].tau_ff_nm : 0.0;
    }
    if (e->cfg.imu_bus && (e->pending_mask & (1u << e->cfg.n_buses))) {
        canbus_cmd_t unused;
        vnode_out_t o = {.n = 0};
        vnode_on_sync(&e->node[IMU], e->pending_counter, now, &unused, &o);
        send_out(e, IMU, &o);
    }
    e->state.seq = (int64_t)e->st.cycles;
    e->state.t_us = (int64_t)(e->st.cycles + 1) * e->cfg.period_us;
    int rc = e->cfg.step(e->cfg.user, &e->cmd, &e->state);
    e->st.cycles++;
    e->pending = false;
    if (rc != 0) {
        return -ECANCELED;
    }
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        int b = canbus_bus_of_joint(j, e->cfg.n_buses);
        if (!(e->pending_mask & (1u << b)) || e->mute[j]) {
            continue;
        }
        double q = e->state.q_rad[j], qd = e->state.qd_rad_s[j], tau = e->state.tau_nm[j];
        if (e->freeze[j]) {
            if (!e->frozen_set[j]) {
                e->frozen_q_rad[j] = isfinite(e->freeze_q_rad[j]) ? e->freeze_q_rad[j] : q;
                e->frozen_tau_nm[j] = tau;
                e->frozen_set[j] = true;
            }
            q = e->frozen_q_rad[j];
            qd = 0.0;
            tau = e->frozen_tau_nm[j];
        }
        canbus_frame_t f;
        vnode_state_frame(&e->node[j], q, qd, tau, &f);
        vnode_out_t o = {.f = {f}, .n = 1};
        send_out(e, j, &o);
    }
    if (e->cfg.imu_bus && (e->pending_mask & (1u << e->cfg.n_buses)) && !e->mute[IMU]) {
        send_imu(e);
    }
    return 1;
}

static int handle_frame(vemu_t *e, int b, const canbus_frame_t *f, int64_t now)
{
    if (f->flags & CANBUS_F_ERR) {
        return 0; /* counted by can_sock; a board does not act on the bus state */
    }
    e->st.rx_frames++;
    canbus_msg_t m;
    int rc = canbus_decode(f, &m);
    canbus_count(&e->st.decode, rc);
    if (rc != 0) {
        /* A command id of one of this bus's boards that did not decode: the board says so. */
        uint32_t node = f->id & 0x7fu;
        if ((f->id & 0x780u) == CANBUS_ID_CMD && node >= 1 && node <= CANBUS_N_NODES &&
            bus_of(e, (int)node - 1) == b && !(f->flags)) {
            vnode_on_bad_cmd(&e->node[node - 1]);
        }
        return 0;
    }
    int steps = 0;
    switch (m.kind) {
    case CANBUS_MSG_SYNC:
        if (e->pending && m.u.sync_counter != e->pending_counter) {
            steps = run_cycle(e, now); /* a new cycle began before the old one completed */
            if (steps < 0) {
                return steps;
            }
        }
        if (!e->pending) {
            e->pending = true;
            e->pending_counter = m.u.sync_counter;
            e->pending_mask = 0;
            e->pending_deadline_us = now + e->cfg.sync_gather_us;
        }
        e->pending_mask |= 1u << b;
        if ((e->pending_mask & live_buses(e)) == live_buses(e)) {
            int r = run_cycle(e, now);
            return r < 0 ? r : steps + r;
        }
        return steps;
    case CANBUS_MSG_NMT:
    case CANBUS_MSG_CMD:
        for (int j = 0; j < n_boards(e); j++) {
            if (bus_of(e, j) != b) {
                continue;
            }
            vnode_out_t o = {.n = 0};
            vnode_on_msg(&e->node[j], &m, now, &o);
            send_out(e, j, &o);
        }
        if (m.kind == CANBUS_MSG_CMD && bus_of(e, canbus_joint_of_node(m.node)) != b) {
            e->st.foreign_node++;
        }
        return 0;
    default: return 0; /* filtered out by the kernel; nothing to do if it slips through */
    }
}

/* timeout_us, shortened to the pending cycle's gather deadline and the boards' watchdogs, so
 * that each fires on time. */
static int64_t poll_timeout_us(const vemu_t *e, int64_t timeout_us)
{
    int64_t now = mono_us();
    int64_t deadline = e->pending ? e->pending_deadline_us : INT64_MAX;
    for (int j = 0; j < n_boards(e); j++) { /* a board's watchdog fires on time */
        int64_t d = vnode_next_deadline_us(&e->node[j]);
        deadline = d < deadline ? d : deadline;
    }
    if (deadline != INT64_MAX) {
        int64_t left = deadline - now;
        if (left < timeout_us) {
            timeout_us = left < 0 ? 0 : left;
        }
    }
    return timeout_us;
}

/* Bus b after poll said revents: its socket error taken, then up to 64 frames handled. The
 * physics steps taken (0 or more), or -errno. */
static int read_bus(vemu_t *e, int b, short revents, int64_t now)
{
    int steps = 0;
    bool errored = false;
    if (revents & (POLLERR | POLLHUP | POLLNVAL)) {
        /* The interface went down: taking the error clears it (poll would report it again
         * and again: a busy loop); the socket receives again once the interface is up. */
        int err = can_sock_take_error(&e->bus[b]);
        e->st.bus_errors++;
        errored = true;
        if ((err == -ENETDOWN || err == -ENODEV || err == -ENXIO) && !e->bus_down[b]) {
            fprintf(stderr, "vemu: %s: %s\n", e->bus[b].ifname, strerror(-err));
            e->bus_down[b] = true;
        }
    }
    if (!(revents & POLLIN)) {
        return 0;
    }
    for (int k = 0; k < 64; k++) { /* bounded: one bus cannot starve the others */
        canbus_frame_t f;
        int64_t t_us;
        int rc = can_sock_recv(&e->bus[b], &f, &t_us);
        if (rc == 0) {
            break;
        }
        if (rc == -ENETDOWN || rc == -ENODEV || rc == -ENXIO) {
            e->st.bus_errors++;
            e->bus_down[b] = true;
            break; /* the interface went down under us: as above */
        }
        if (rc == 1 && !errored) {
            e->bus_down[b] = false; /* a frame since the error: the interface is back */
        }
        if (rc < 0) {
            fprintf(stderr, "vemu: %s: recvmsg: %s\n", e->bus[b].ifname, strerror(-rc));
            return rc;
        }
        rc = handle_frame(e, b, &f, now);
        if (rc < 0) {
            return rc;
        }
        steps += rc;
    }
    return steps;
}

int vemu_poll(vemu_t *e, int64_t timeout_us)
{
    struct pollfd pfd[CANBUS_MAX_BUSES + 1];
    int n = e->n_socks;
    timeout_us = poll_timeout_us(e, timeout_us);
    for (int b = 0; b < n; b++) {
        pfd[b].fd = e->bus[b].fd;
        pfd[b].events = POLLIN;
        pfd[b].revents = 0;
    }
    int timeout_ms = (int)((timeout_us + 999) / 1000);
    int pr = poll(pfd, (nfds_t)n, timeout_ms);
    if (pr < 0 && errno != EINTR) {
        int err = errno;
        fprintf(stderr, "vemu: poll: %s\n", strerror(err));
        return -err;
    }
    int steps = 0;
    int64_t now = mono_us();
    for (int b = 0; b < n && pr > 0; b++) {
        int rc = read_bus(e, b, pfd[b].revents, now);
        if (rc < 0) {
            return rc;
        }
        steps += rc;
    }
    now = mono_us();
    if (e->pending &&
        (now >= e->pending_deadline_us || (e->pending_mask & live_buses(e)) == live_buses(e))) {
        int rc = run_cycle(e, now);
        if (rc < 0) {
            return rc;
        }
        steps += rc;
    }
    for (int j = 0; j < n_boards(e); j++) {
        vnode_out_t o = {.n = 0};
        vnode_poll(&e->node[j], now, &o);
        send_out(e, j, &o);
    }
    return steps;
}
