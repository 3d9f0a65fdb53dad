#include "hal/socketcan/socketcan.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "hal/canbus/can_sock.h"
#include "hal/socketcan/sc_url.h"
#include "hyq_bus_stats_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

/* SC_EVENTS_MAX: events kept for hal_events; a burst (every node lost at once: 12 faults, one
 * safe state) fits. */
enum { SC_STATS_EVERY_CYCLES = 100, SC_EVENTS_MAX = 32 };
/* Transmit faults: txfail (<= SC_TXFAIL_MAX) cycles with unsent frames on a bus within
 * SC_TXFAIL_WINDOW cycles are a fault (docs/can-bus.md section 6). */
enum { SC_TXFAIL_MAX = 16, SC_TXFAIL_WINDOW = 100 };

/* The IMU board's frames: all three make a sample. */
enum { IMU_QUAT = 1, IMU_GYRO = 2, IMU_ACC = 4, IMU_ALL = 7 };

typedef struct {
    sc_url_t url;
    int n_socks; /* joint buses, + the IMU bus (last) if imu= */
    bool imu;
    uint8_t imu_seen; /* IMU_* of this cycle */
    int32_t imu_age;
    bool imu_lost;
    bool imu_fault_reported;
    int8_t imu_state;
    uint8_t imu_status;
    can_sock_t bus[CANBUS_MAX_BUSES + 1];
    lcm_t *lcm;                        /* the bus statistics' (lcm=), NULL: none */
    hal_event_t events[SC_EVENTS_MAX]; /* ring: oldest at ev_head */
    int ev_head, ev_n;
    int64_t events_dropped;
    uint8_t sync_counter;
    hyq_state_t state;
    bool seen[CANBUS_N_NODES];
    bool lost[CANBUS_N_NODES];
    bool fault_reported[CANBUS_N_NODES];
    bool fault_said[CANBUS_N_NODES]; /* a FAULT heartbeat or EMCY: latched, unlike node_state,
                                        which the next state frame overwrites */
    bool imu_fault_said;
    int32_t age[CANBUS_N_NODES];
    int8_t node_state[CANBUS_N_NODES];
    uint8_t status[CANBUS_N_NODES];
    int64_t node_seq_errors[CANBUS_N_NODES];
    canbus_counters_t decode[CANBUS_MAX_BUSES + 1];
    int bus_state_reported[CANBUS_MAX_BUSES + 1];
    /* Transmit faults of the cycle: bit b, a frame on bus b that could not be sent (after the
     * retry) since the last SYNC; bit b of sync_failed, this cycle's SYNC did not go out on b
     * (its nodes cannot answer: not waited for). */
    uint32_t tx_fail_mask;
    uint32_t sync_failed;
    int tx_last_err[CANBUS_MAX_BUSES + 1];
    /* per bus, the cycle numbers of the last SC_TXFAIL_MAX cycles with unsent frames (ring) */
    int64_t tx_fail_cycle[CANBUS_MAX_BUSES + 1][SC_TXFAIL_MAX];
    int32_t tx_fail_n[CANBUS_MAX_BUSES + 1]; /* how many so far */
    bool tx_fault_said[CANBUS_MAX_BUSES + 1];
    int32_t passive_run[CANBUS_MAX_BUSES + 1]; /* cycles in a row with bus b error-passive */
    int64_t next_sync_us; /* pace=1: CLOCK_MONOTONIC deadline of the next SYNC */
    int64_t sync_sent_us; /* CLOCK_REALTIME, the clock of the receive stamps */
    int64_t last_rx_us;
    int64_t latency_sum_us;
    int64_t latency_n;
    uint64_t window_bits[CANBUS_MAX_BUSES + 1];
    int64_t window_cycles;
    double load_pct[CANBUS_MAX_BUSES + 1];
    hal_socketcan_info_t info;
    bool fresh;               /* the last hal_wait's state not yet read */
    int64_t states_read;      /* for hal_stats' typed counters (not shown: cycles says it) */
    int64_t cmds_sent;        /* hal_write calls that sent the command (not shown) */
    int64_t cmd_seq_mismatch; /* hal_write answering another state than the last (not shown) */
} sc_t;

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int bus_of(const sc_t *sc, int joint)
{
    return canbus_bus_of_joint(joint, sc->url.n_buses);
}

/* Queues the event for hal_events (the caller publishes it); a full queue drops the newest. */
static void sc_event(sc_t *sc, int32_t kind, int joint, int32_t code, const char *text)
{
    if (sc->ev_n >= SC_EVENTS_MAX) {
        sc->events_dropped++;
        return;
    }
    hal_event_t *ev = &sc->events[(sc->ev_head + sc->ev_n) % SC_EVENTS_MAX];
    sc->ev_n++;
    memset(ev, 0, sizeof *ev);
    ev->t_us = sc->state.t_us;
    ev->kind = kind;
    ev->joint = (int8_t)joint;
    ev->leg = (int8_t)(joint >= 0 ? joint / 3 : -1);
    ev->code = code;
    snprintf(ev->text, sizeof ev->text, "%s", text);
}

/* One frame on bus b. A full queue (ENOBUFS: the interface's queue, EAGAIN: the socket's
 * buffer) gets one immediate retry, which costs a system call and no waiting; a frame that still
 * fails is dropped and marks bus b's cycle (tx_fail_mask). 0 or -errno. */
static int send_frame(sc_t *sc, int b, const canbus_frame_t *f)
{
    int rc = can_sock_send(&sc->bus[b], f); /* every failed write is counted in tx_errors */
    if (rc == -ENOBUFS || rc == -EAGAIN) {
        rc = can_sock_send(&sc->bus[b], f);
        if (rc == 0) {
            sc->info.tx_retry_ok++;
        }
    }
    if (rc < 0) {
        sc->info.tx_dropped++;
        sc->tx_fail_mask |= 1u << b;
        sc->tx_last_err[b] = -rc;
    }
    return rc;
}

static void send_safe_cmds(sc_t *sc)
{
    canbus_cmd_t c = {.mode = CANBUS_MODE_SAFE, .seq6 = sc->sync_counter & 0x3fu, .tau_ff_nm = 0};
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        canbus_frame_t f;
        if (canbus_encode_cmd((uint8_t)canbus_node_of_joint(j), &c, &f) == 0) {
            (void)send_frame(sc, bus_of(sc, j), &f);
        }
    }
}

/* The robot's safe state, latched: every valve safe, every node out of OPERATIONAL. */
static void latch_safe(sc_t *sc, int joint, const char *why)
{
    if (sc->info.safe_latched) {
        return;
    }
    sc->info.safe_latched = true;
    snprintf(sc->info.safe_reason, sizeof sc->info.safe_reason, "%s", why);
    send_safe_cmds(sc);
    canbus_frame_t f;
    (void)canbus_encode_nmt(CANBUS_NMT_ENTER_PREOP, 0, &f);
    for (int b = 0; b < sc->n_socks; b++) {
        (void)send_frame(sc, b, &f);
    }
    char text[96];
    snprintf(text, sizeof text, "safe state: %s", why);
    sc_event(sc, HAL_EV_SAFE_STATE, joint, 0, text);
}

/* Bus b went down (now DOWN): said once per episode, and the safe state at once, whichever way
 * it was noticed (ENETDOWN on a write, POLLERR while waiting): the other buses' boards must not
 * wait for the end of the cycle. */
static void bus_went_down(sc_t *sc, int b, const char *how)
{
    if (sc->bus[b].bus_state != CAN_SOCK_BUS_DOWN ||
        sc->bus_state_reported[b] == CAN_SOCK_BUS_DOWN) {
        return;
    }
    char text[96];
    snprintf(text, sizeof text, "bus %s down%s", sc->bus[b].ifname, how);
    sc->bus_state_reported[b] = CAN_SOCK_BUS_DOWN;
    sc_event(sc, HAL_EV_FAULT, -1, CAN_SOCK_BUS_DOWN, text);
    latch_safe(sc, -1, text);
}

static void handle_imu(sc_t *sc, int b, const canbus_msg_t *m, int64_t t_us)
{
    if (!sc->imu || b != sc->url.n_buses) {
        sc->info.foreign++;
        return;
    }
    uint8_t bit = 0;
    switch (m->kind) {
    case CANBUS_MSG_HB:
        sc->imu_state = (int8_t)m->u.hb_state;
        sc->imu_fault_said |= m->u.hb_state == CANBUS_NODE_FAULT;
        return;
    case CANBUS_MSG_EMCY: {
        char text[96];
        snprintf(text, sizeof text, "IMU (node 13): EMCY 0x%04x err 0x%02x %s", m->u.emcy.code,
                 m->u.emcy.err_reg, canbus_node_state_name(m->u.emcy.node_state));
        sc->imu_state = (int8_t)m->u.emcy.node_state;
        sc->imu_fault_said |= m->u.emcy.node_state == CANBUS_NODE_FAULT;
        sc_event(sc, m->u.emcy.code == CANBUS_EMCY_NONE ? HAL_EV_INFO : HAL_EV_FAULT, -1,
                 m->u.emcy.code, text);
        return;
    }
    case CANBUS_MSG_IMU_QUAT: bit = IMU_QUAT; break;
    case CANBUS_MSG_IMU_GYRO: bit = IMU_GYRO; break;
    case CANBUS_MSG_IMU_ACC: bit = IMU_ACC; break;
    default: return;
    }
    if (m->u.imu.seq != sc->sync_counter || (sc->imu_seen & bit)) {
        sc->info.seq_errors++;
        return;
    }
    sc->imu_seen |= bit;
    const double *v = m->u.imu.v;
    if (bit == IMU_QUAT) {
        memcpy(sc->state.imu_quat_wxyz, v, 4 * sizeof v[0]);
        sc->imu_status = m->u.imu.status;
        sc->imu_state = (int8_t)(m->u.imu.status & CANBUS_ST_NODE_MASK);
    } else {
        memcpy(bit == IMU_GYRO ? sc->state.imu_gyro_rad_s : sc->state.imu_acc_m_s2, v,
               3 * sizeof v[0]);
    }
    if (t_us > sc->last_rx_us) {
        sc->last_rx_us = t_us;
    }
}

static void handle_frame(sc_t *sc, int b, const canbus_frame_t *f, int64_t t_us)
{
    if (f->flags & CANBUS_F_ERR) {
        int st = sc->bus[b].bus_state;
        if (st != sc->bus_state_reported[b]) {
            char text[96];
            snprintf(text, sizeof text, "bus %s: %s (error class 0x%03x)%s", sc->bus[b].ifname,
                     can_sock_bus_state_name(st), (unsigned)f->id,
                     st == CAN_SOCK_BUS_PASSIVE ? "; safe state if it stays" : "");
            /* back to error-active is news, not a fault */
            sc_event(sc, st == CAN_SOCK_BUS_ACTIVE ? HAL_EV_INFO : HAL_EV_FAULT, -1, st, text);
            sc->bus_state_reported[b] = st;
            if (st == CAN_SOCK_BUS_OFF) {
                latch_safe(sc, -1, text);
            }
        }
        return;
    }
    canbus_msg_t m;
    int rc = canbus_decode(f, &m);
    canbus_count(&sc->decode[b], rc);
    if (rc != 0) {
        return;
    }
    if (m.kind == CANBUS_MSG_SYNC || m.kind == CANBUS_MSG_NMT || m.kind == CANBUS_MSG_CMD) {
        sc->info.foreign++; /* another master on the bus: count, never obey */
        return;
    }
    if (m.node == CANBUS_IMU_NODE) {
        handle_imu(sc, b, &m, t_us);
        return;
    }
    int j = canbus_joint_of_node(m.node);
    if (bus_of(sc, j) != b) {
        sc->info.foreign++;
        return;
    }
    switch (m.kind) {
    case CANBUS_MSG_STATE:
        if (m.u.state.seq != sc->sync_counter || sc->seen[j]) {
            sc->info.seq_errors++;
            sc->node_seq_errors[j]++;
            return;
        }
        sc->seen[j] = true;
        sc->state.q_rad[j] = m.u.state.q_rad;
        sc->state.qd_rad_s[j] = m.u.state.qd_rad_s;
        sc->state.tau_nm[j] = m.u.state.tau_nm;
        sc->status[j] = m.u.state.status;
        sc->node_state[j] = (int8_t)(m.u.state.status & CANBUS_ST_NODE_MASK);
        if (t_us > sc->last_rx_us) {
            sc->last_rx_us = t_us;
        }
        return;
    case CANBUS_MSG_HB:
        sc->node_state[j] = (int8_t)m.u.hb_state;
        sc->fault_said[j] |= m.u.hb_state == CANBUS_NODE_FAULT;
        return;
    case CANBUS_MSG_EMCY: {
        char text[96];
        snprintf(text, sizeof text, "node %d (%s): EMCY 0x%04x err 0x%02x %s detail %u", m.node,
                 hyq_joint_name(j), m.u.emcy.code, m.u.emcy.err_reg,
                 canbus_node_state_name(m.u.emcy.node_state), m.u.emcy.detail);
        sc->node_state[j] = (int8_t)m.u.emcy.node_state;
        sc->fault_said[j] |= m.u.emcy.node_state == CANBUS_NODE_FAULT;
        /* 0x0000 "error reset": an NMT reset cleared the board's latched faults */
        sc_event(sc, m.u.emcy.code == CANBUS_EMCY_NONE ? HAL_EV_INFO : HAL_EV_FAULT, j,
                 m.u.emcy.code, text);
        return;
    }
    default: return;
    }
}

/* Receives until pred() holds or the CLOCK_MONOTONIC deadline passes. */
static int collect(sc_t *sc, int64_t deadline_us, bool (*pred)(const sc_t *))
{
    struct pollfd pfd[CANBUS_MAX_BUSES + 1];
    int n = sc->n_socks;
    uint32_t errored = 0; /* buses that reported POLLERR in this call: left out until it ends */
    while (!pred(sc)) {
        int64_t left = deadline_us - mono_us();
        if (left <= 0) {
            return 0;
        }
        for (int b = 0; b < n; b++) {
            pfd[b].fd = (errored & (1u << b)) ? -1 : sc->bus[b].fd;
            pfd[b].events = POLLIN;
            pfd[b].revents = 0;
        }
        /* ppoll: a 1 ms granularity would cost a whole cycle */
        struct timespec ts = {.tv_sec = left / 1000000, .tv_nsec = (left % 1000000) * 1000};
        int pr = ppoll(pfd, (nfds_t)n, &ts, NULL);
        if (pr < 0) {
            if (errno == EINTR) {
                continue;
            }
            int e = errno;
            fprintf(stderr, "hal_socketcan: ppoll: %s\n", strerror(e));
            return -e;
        }
        for (int b = 0; b < n; b++) {
            if (pfd[b].revents & (POLLERR | POLLHUP | POLLNVAL)) {
                /* The interface went down (ENETDOWN): taking the error clears it; the socket
                 * stays bound and receives again once the interface is back up. Left out for
                 * the rest of this call whatever the error was, so that it cannot spin. */
                int e = can_sock_take_error(&sc->bus[b]); /* ENETDOWN: bus DOWN */
                sc->info.socket_errors++;
                if (pfd[b].revents & (POLLHUP | POLLNVAL)) {
                    sc->bus[b].bus_state = CAN_SOCK_BUS_DOWN;
                }
                errored |= 1u << b;
                char how[48];
                snprintf(how, sizeof how, ": socket error (%s)", e < 0 ? strerror(-e) : "none");
                bus_went_down(sc, b, how);
            }
            if (!(pfd[b].revents & POLLIN)) {
                continue;
            }
            for (int k = 0; k < 64; k++) {
                canbus_frame_t f;
                int64_t t_us;
                int rc = can_sock_recv(&sc->bus[b], &f, &t_us);
                if (rc == 0) {
                    break;
                }
                if (rc < 0) {
                    fprintf(stderr, "hal_socketcan: %s: recvmsg: %s\n", sc->bus[b].ifname,
                            strerror(-rc));
                    break; /* bus state already DOWN if the interface went away */
                }
                handle_frame(sc, b, &f, t_us);
            }
        }
    }
    return 1;
}

/* Every node not yet lost has answered. With every node lost there is nothing to wait for,
 * but the cycle still takes its timeout: a caller looping on hal_wait must not spin. */
static bool all_live_seen(const sc_t *sc)
{
    int live = 0;
    /* a bus whose SYNC did not go out this cycle cannot answer it: nothing to wait for there */
    uint32_t mute = sc->sync_failed;
    for (int b = 0; b < sc->n_socks; b++) { /* nor on a bus that went down meanwhile */
        mute |= sc->bus[b].bus_state == CAN_SOCK_BUS_DOWN ? 1u << b : 0u;
    }
    if (sc->imu && !sc->imu_lost && !(mute & (1u << sc->url.n_buses))) {
        live++;
        if (sc->imu_seen != IMU_ALL) {
            return false;
        }
    }
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (!sc->lost[j] && !(mute & (1u << bus_of(sc, j)))) {
            live++;
            if (!sc->seen[j]) {
                return false;
            }
        }
    }
    return live > 0;
}

static bool all_booted(const sc_t *sc)
{
    if (sc->imu && sc->imu_state < 0) {
        return false;
    }
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (sc->node_state[j] < 0) {
            return false;
        }
    }
    return true;
}

static bool all_operational(const sc_t *sc)
{
    if (sc->imu && sc->imu_state != CANBUS_NODE_OPERATIONAL) {
        return false;
    }
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (sc->node_state[j] != CANBUS_NODE_OPERATIONAL) {
            return false;
        }
    }
    return true;
}

static void name_missing(const sc_t *sc, const char *what, int want)
{
    fprintf(stderr, "hal_socketcan: no %s from:", what);
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (want < 0 ? sc->node_state[j] < 0 : sc->node_state[j] != want) {
            fprintf(stderr, " node %d (%s on %s)", canbus_node_of_joint(j), hyq_joint_name(j),
                    sc->bus[bus_of(sc, j)].ifname);
        }
    }
    if (sc->imu && (want < 0 ? sc->imu_state < 0 : sc->imu_state != want)) {
        fprintf(stderr, " node 13 (imu on %s)", sc->url.imu_ifname);
    }
    fprintf(stderr, "\n");
}

static void sc_close(void *ctx)
{
    sc_t *sc = ctx;
    if (sc == NULL) {
        return;
    }
    canbus_frame_t f;
    (void)canbus_encode_nmt(CANBUS_NMT_ENTER_PREOP, 0, &f);
    for (int b = 0; b < sc->n_socks; b++) {
        if (sc->bus[b].fd >= 0) {
            (void)send_frame(sc, b, &f);
        }
        can_sock_close(&sc->bus[b]);
    }
    if (sc->lcm) {
        lcm_destroy(sc->lcm);
    }
    free(sc);
}

/* The LCM for the bus statistics (lcm=), the backend's own. 0 or -errno (the caller closes
 * sc). */
static int open_lcm(sc_t *sc)
{
    if (sc->url.lcm_url[0] == '\0') {
        return 0;
    }
    char why[320];
    if (hyq_lcm_url(sc->url.lcm_url, 0, why, sizeof why) == NULL) {
        fprintf(stderr, "hal_socketcan: lcm=: %s\n", why);
        return -EINVAL;
    }
    sc->lcm = lcm_create(sc->url.lcm_url);
    if (sc->lcm == NULL) {
        fprintf(stderr, "hal_socketcan: lcm_create(%s) failed (multicast route?)\n",
                sc->url.lcm_url);
        return -EIO;
    }
    return 0;
}

/* One socket per joint bus, and the IMU's (last) if imu=. 0 or -errno (the caller closes sc). */
static int open_buses(sc_t *sc)
{
    sc->imu = sc->url.imu_ifname[0] != '\0';
    sc->n_socks = sc->url.n_buses + (sc->imu ? 1 : 0);
    sc->imu_state = -1;
    /* Joint buses: EMCY, STATE, heartbeat; the IMU bus also its gyro and acc frames. */
    const can_sock_filter_t filt[] = {{CANBUS_ID_EMCY, 0x780},
                                      {CANBUS_ID_STATE, 0x780},
                                      {CANBUS_ID_HB, 0x780},
                                      {CANBUS_ID_IMU_GYRO, 0x7ff},
                                      {CANBUS_ID_IMU_ACC, 0x7ff}};
    for (int b = 0; b < sc->n_socks; b++) {
        bool imu_bus = b == sc->url.n_buses;
        int rc = can_sock_open(&sc->bus[b], imu_bus ? sc->url.imu_ifname : sc->url.ifname[b], filt,
                               imu_bus ? 5 : 3, true);
        if (rc < 0) {
            return rc;
        }
    }
    return 0;
}

/* Bring-up: reset every node, wait for all boot-ups, start, wait for OPERATIONAL. 0 or -errno
 * (-EHOSTUNREACH: a node did not answer in boot_ms; the caller closes sc). */
static int bring_up(sc_t *sc)
{
    int rc;
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        sc->node_state[j] = -1;
    }
    canbus_frame_t f;
    (void)canbus_encode_nmt(CANBUS_NMT_RESET, 0, &f);
    for (int b = 0; b < sc->n_socks; b++) {
        if ((rc = can_sock_send(&sc->bus[b], &f)) < 0) {
            fprintf(stderr, "hal_socketcan: %s: write(NMT reset): %s\n", sc->bus[b].ifname,
                    strerror(-rc));
            return rc;
        }
    }
    int64_t deadline = mono_us() + (int64_t)sc->url.boot_ms * 1000;
    if ((rc = collect(sc, deadline, all_booted)) <= 0) {
        if (rc == 0) {
            name_missing(sc, "boot-up heartbeat", -1);
        }
        return rc < 0 ? rc : -EHOSTUNREACH;
    }
    (void)canbus_encode_nmt(CANBUS_NMT_START, 0, &f);
    for (int b = 0; b < sc->n_socks; b++) {
        (void)send_frame(sc, b, &f);
    }
    if ((rc = collect(sc, deadline, all_operational)) <= 0) {
        if (rc == 0) {
            name_missing(sc, "operational heartbeat", CANBUS_NODE_OPERATIONAL);
        }
        return rc < 0 ? rc : -EHOSTUNREACH;
    }
    return 0;
}

static int sc_open(void **ctx, const char *rest)
{
    *ctx = NULL;
    sc_t *sc = calloc(1, sizeof *sc);
    if (sc == NULL) {
        return -ENOMEM;
    }
    for (int b = 0; b <= CANBUS_MAX_BUSES; b++) {
        sc->bus[b].fd = -1;
    }
    int rc = sc_url_parse(rest, &sc->url);
    if (rc < 0) {
        free(sc);
        return rc;
    }
    if ((rc = open_lcm(sc)) < 0 || (rc = open_buses(sc)) < 0 || (rc = bring_up(sc)) < 0) {
        sc_close(sc);
        return rc;
    }
    /* A FAULT said before the NMT reset took effect (a board that tripped in an earlier run)
     * is history: every node has said OPERATIONAL since. */
    memset(sc->fault_said, 0, sizeof sc->fault_said);
    sc->imu_fault_said = false;
    sc->state.imu_quat_wxyz[0] = 1.0; /* no IMU on the joint bus (header) */
    sc->state.imu_acc_m_s2[2] = 9.81;
    sc->state.seq = -1;
    sc->tx_fail_mask = 0; /* the bring-up's NMT frames are not a cycle's */
    sc->next_sync_us = mono_us();
    *ctx = sc;
    return 0;
}

static void publish_stats(sc_t *sc)
{
    for (int b = 0; b < sc->n_socks; b++) {
        uint64_t bits = sc->bus[b].cnt.rx_bits + sc->bus[b].cnt.tx_bits;
        /* Load at the nominal cycle rate: the figure the real bus sees when paced, and the
         * meaningful one in lockstep, where wall-clock time runs slower. */
        double t_s = (double)sc->window_cycles * (double)sc->url.period_us * 1e-6;
        sc->load_pct[b] =
            t_s > 0 ? 100.0 * (double)(bits - sc->window_bits[b]) / ((double)sc->url.bitrate * t_s)
                    : 0.0;
        sc->window_bits[b] = bits;
    }
    sc->window_cycles = 0;
    if (sc->lcm == NULL) {
        return;
    }
    hyq_bus_stats_t m;
    memset(&m, 0, sizeof m);
    m.utime = sc->state.t_us;
    m.n_buses = (int8_t)sc->n_socks;
    for (int b = 0; b < sc->n_socks; b++) {
        const can_sock_counters_t *c = &sc->bus[b].cnt;
        m.rx_frames[b] = (int64_t)c->rx_frames;
        m.tx_frames[b] = (int64_t)c->tx_frames;
        m.tx_errors[b] = (int64_t)c->tx_errors;
        m.rx_overflow[b] = (int64_t)(c->rx_overflow + c->ctrl_overflow);
        m.malformed[b] =
            (int64_t)(sc->decode[b].unknown_id + sc->decode[b].bad_len + sc->decode[b].bad_value);
        m.error_frames[b] = (int64_t)c->error_frames;
        m.bus_state[b] = (int8_t)sc->bus[b].bus_state;
        m.load_pct[b] = sc->load_pct[b];
    }
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        m.node_state[j] = sc->lost[j] ? HYQ_BUS_STATS_T_NODE_LOST : sc->node_state[j];
        m.node_age_cycles[j] = sc->age[j];
        m.node_seq_errors[j] = sc->node_seq_errors[j];
    }
    if (hyq_bus_stats_t_publish(sc->lcm, HYQ_CH_BUS_STATS, &m) < 0) {
        fprintf(stderr, "hal_socketcan: lcm publish %s failed\n", HYQ_CH_BUS_STATS);
    }
}

/* pace=1: sleeps until the next SYNC's deadline; a late call counts an overrun and restarts
 * the schedule from now. */
static void pace_sync(sc_t *sc)
{
    int64_t now = mono_us();
    if (now < sc->next_sync_us) {
        struct timespec ts = {.tv_sec = sc->next_sync_us / 1000000,
                              .tv_nsec = (sc->next_sync_us % 1000000) * 1000};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
        }
        sc->next_sync_us += sc->url.period_us;
    } else {
        if (now - sc->next_sync_us > sc->url.period_us) {
            sc->info.overruns++;
        }
        sc->next_sync_us = now + sc->url.period_us;
    }
}

/* A new cycle: its SYNC on every bus (sync_failed: where it did not go out). */
static void send_sync(sc_t *sc)
{
    sc->sync_counter++;
    memset(sc->seen, 0, sizeof sc->seen);
    sc->imu_seen = 0;
    canbus_frame_t f;
    (void)canbus_encode_sync(sc->sync_counter, &f);
    sc->sync_sent_us = can_sock_now_us();
    sc->last_rx_us = 0;
    sc->sync_failed = 0;
    for (int b = 0; b < sc->n_socks; b++) {
        int rc = send_frame(sc, b, &f);
        if (rc < 0) {
            sc->sync_failed |= 1u << b;
            char how[48];
            snprintf(how, sizeof how, ": write(SYNC): %s", strerror(-rc));
            bus_went_down(sc, b, how);
        } else if (sc->bus[b].bus_state == CAN_SOCK_BUS_DOWN) {
            /* The interface is back. Its boards went safe by their own watchdog meanwhile and
             * the others were sent to pre-operational: only a new bring-up (hal_close, then
             * hal_open: NMT reset of every node) may command torque again. */
            char text[96];
            snprintf(text, sizeof text, "bus %s up again; the safe state holds until reopened",
                     sc->bus[b].ifname);
            sc->bus[b].bus_state = CAN_SOCK_BUS_ACTIVE;
            sc->bus_state_reported[b] = CAN_SOCK_BUS_ACTIVE;
            sc_event(sc, HAL_EV_INFO, -1, CAN_SOCK_BUS_ACTIVE, text);
        }
    }
}

/* Transmit faults: a cycle's sends are the last cycle's commands and this cycle's SYNC. A
 * bus that could not send in txfail cycles out of SC_TXFAIL_WINDOW does not keep up with
 * the load it was sized for: safe, rather than its boards tripping one by one. */
static void check_tx_faults(sc_t *sc)
{
    if (sc->tx_fail_mask != 0) {
        sc->info.tx_missed_cycles++;
    }
    const int64_t cyc = sc->info.cycles;
    const int lim = sc->url.txfail_limit;
    for (int b = 0; b < sc->n_socks; b++) {
        /* a bus that is down has its own fault (above) */
        if (!(sc->tx_fail_mask & (1u << b)) || sc->bus[b].bus_state == CAN_SOCK_BUS_DOWN) {
            continue;
        }
        int32_t k = sc->tx_fail_n[b]++;
        sc->tx_fail_cycle[b][k % SC_TXFAIL_MAX] = cyc;
        /* the lim-th failure back from this one (this one is the first) */
        int64_t oldest = k + 1 >= lim ? sc->tx_fail_cycle[b][(k + 1 - lim) % SC_TXFAIL_MAX] : -1;
        if (oldest >= 0 && cyc - oldest < SC_TXFAIL_WINDOW && !sc->tx_fault_said[b]) {
            sc->tx_fault_said[b] = true; /* once: the safe state is latched anyway */
            char text[96];
            snprintf(text, sizeof text, "bus %s: frames not sent in %d of %lld cycles (%s)",
                     sc->bus[b].ifname, lim, (long long)(cyc - oldest + 1),
                     strerror(sc->tx_last_err[b]));
            sc_event(sc, HAL_EV_FAULT, -1, sc->tx_last_err[b], text);
            latch_safe(sc, -1, text);
        }
    }
    sc->tx_fail_mask = 0;
}

/* The joint nodes after the cycle's wait: ages, lost nodes, faults, the state's fault_mask.
 * *answered: the nodes that answered; returns whether a live node missed the cycle. */
static bool check_joints(sc_t *sc, int *answered)
{
    bool missed = false;
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (sc->seen[j]) {
            (*answered)++;
            sc->info.answered[j]++;
            sc->age[j] = 0;
        } else {
            sc->age[j]++;
            sc->node_seq_errors[j]++;
            if (!sc->lost[j]) {
                missed = true;
            }
            if (!sc->lost[j] && sc->age[j] >= sc->url.lost_cycles) {
                sc->lost[j] = true;
                sc->info.lost_mask |= 1u << j;
                char text[96];
                snprintf(text, sizeof text, "node %d (%s on %s) lost: no state for %d cycles",
                         canbus_node_of_joint(j), hyq_joint_name(j), sc->bus[bus_of(sc, j)].ifname,
                         sc->age[j]);
                sc_event(sc, HAL_EV_FAULT, j, 0, text);
                latch_safe(sc, j, text);
            }
        }
        uint8_t faults = sc->status[j] & (CANBUS_ST_WATCHDOG | CANBUS_ST_SENSOR | CANBUS_ST_SUPPLY);
        bool in_fault = sc->node_state[j] == CANBUS_NODE_FAULT || faults != 0 || sc->fault_said[j];
        if (in_fault && !sc->fault_reported[j]) {
            sc->fault_reported[j] = true;
            char text[96];
            snprintf(text, sizeof text, "node %d (%s) in fault, status 0x%02x%s",
                     canbus_node_of_joint(j), hyq_joint_name(j), sc->status[j],
                     sc->fault_said[j] ? ", said FAULT (heartbeat or EMCY)" : "");
            sc_event(sc, HAL_EV_FAULT, j, sc->status[j], text);
            latch_safe(sc, j, text);
        }
        if (!sc->seen[j] || sc->lost[j] || in_fault ||
            sc->node_state[j] != CANBUS_NODE_OPERATIONAL) {
            sc->state.fault_mask |= 1u << j;
        }
    }
    return missed;
}

/* The IMU board after the cycle's wait (if imu=): its age, lost, fault. Returns whether it
 * missed the cycle while not lost. */
static bool check_imu(sc_t *sc)
{
    bool missed = false;
    if (sc->imu_seen == IMU_ALL) {
        sc->imu_age = 0;
    } else if (!sc->imu_lost) {
        missed = true;
        if (++sc->imu_age >= sc->url.lost_cycles) {
            sc->imu_lost = true;
            char text[96];
            snprintf(text, sizeof text, "IMU (node 13 on %s) lost: no sample for %d cycles",
                     sc->url.imu_ifname, sc->imu_age);
            sc_event(sc, HAL_EV_FAULT, -1, 0, text);
            latch_safe(sc, -1, text);
        }
    }
    bool bad = sc->imu_state == CANBUS_NODE_FAULT || (sc->imu_status & CANBUS_ST_SENSOR) ||
               sc->imu_fault_said;
    if (bad && !sc->imu_fault_reported) {
        sc->imu_fault_reported = true;
        char text[96];
        snprintf(text, sizeof text, "IMU (node 13) in fault, status 0x%02x", sc->imu_status);
        sc_event(sc, HAL_EV_FAULT, -1, sc->imu_status, text);
        latch_safe(sc, -1, text);
    }
    return missed;
}

/* The buses' states after the cycle's wait: down, or error-passive for too long. */
static void check_buses(sc_t *sc)
{
    bool passive = false;
    for (int b = 0; b < sc->n_socks; b++) {
        int st = sc->bus[b].bus_state;
        bus_went_down(sc, b, ""); /* a receive error said it, if nothing else did */
        /* Error-passive (docs/can-bus.md section 6): data still flows, so not at once; a bus
         * that stays passive for `passive` cycles has not recovered and goes safe. */
        if (st != CAN_SOCK_BUS_PASSIVE) {
            sc->passive_run[b] = 0;
            continue;
        }
        passive = true;
        if (++sc->passive_run[b] == sc->url.passive_limit) {
            char text[96];
            snprintf(text, sizeof text, "bus %s: error-passive for %d cycles", sc->bus[b].ifname,
                     sc->passive_run[b]);
            sc_event(sc, HAL_EV_FAULT, -1, st, text);
            latch_safe(sc, -1, text);
        }
    }
    if (passive) {
        sc->info.passive_cycles++;
    }
}

static int sc_wait(void *ctx, int64_t timeout_us)
{
    sc_t *sc = ctx;
    if (sc->url.pace) {
        pace_sync(sc);
    }
    send_sync(sc);
    check_tx_faults(sc);
    sc->info.cycles++;
    sc->window_cycles++;
    if (timeout_us < sc->url.wait_us) {
        timeout_us = sc->url.wait_us;
    }
    int rc = collect(sc, mono_us() + (timeout_us > 0 ? timeout_us : 0), all_live_seen);
    if (rc < 0) {
        return rc;
    }
    sc->state.seq++;
    /* The sample answering the k-th SYNC (seq k - 1) ends the k-th period: the emulator's
     * physics clock, and hyq-sim's. */
    sc->state.t_us = (sc->state.seq + 1) * sc->url.period_us;
    sc->state.fault_mask = 0;
    int answered = 0;
    bool missed = check_joints(sc, &answered);
    if (sc->imu && check_imu(sc)) {
        missed = true;
    }
    check_buses(sc);
    if (missed) {
        sc->info.missed_cycles++;
    }
    if (sc->last_rx_us > 0 && answered > 0) {
        int64_t lat = sc->last_rx_us - sc->sync_sent_us;
        sc->info.last_latency_us = lat;
        if (lat > sc->info.max_latency_us) {
            sc->info.max_latency_us = lat;
        }
        sc->latency_sum_us += lat;
        sc->latency_n++;
    }
    if (sc->info.cycles % SC_STATS_EVERY_CYCLES == 0) {
        publish_stats(sc);
    }
    sc->fresh = answered > 0;
    return answered > 0 ? 1 : 0;
}

static int sc_read(void *ctx, hyq_state_t *out)
{
    sc_t *sc = ctx;
    *out = sc->state;
    if (sc->fresh) {
        sc->fresh = false;
        sc->states_read++;
    }
    return 0;
}

static int sc_write(void *ctx, const hyq_cmd_t *cmd)
{
    sc_t *sc = ctx;
    if (cmd->state_seq != sc->state.seq) {
        sc->cmd_seq_mismatch++;
    }
    canbus_frame_t f[CANBUS_N_NODES];
    int refused = 0;
    int nsat = 0;
    for (int j = 0; j < CANBUS_N_NODES && refused == 0; j++) {
        canbus_cmd_t c = {.mode = CANBUS_MODE_SAFE, .seq6 = sc->sync_counter & 0x3fu};
        switch (cmd->mode[j]) {
        case HYQ_MODE_SAFE: break;
        case HYQ_MODE_TORQUE:
            c.mode = CANBUS_MODE_TORQUE;
            c.tau_ff_nm = cmd->tau_ff_nm[j];
            break;
        case HYQ_MODE_PD:
            /* Closed here on this cycle's sample: the law the board would run, one frame. */
            c.mode = CANBUS_MODE_TORQUE;
            c.tau_ff_nm = cmd->tau_ff_nm[j] +
                          cmd->kp_nm_rad[j] * (cmd->q_des_rad[j] - sc->state.q_rad[j]) +
                          cmd->kd_nm_s_rad[j] * (cmd->qd_des_rad_s[j] - sc->state.qd_rad_s[j]);
            break;
        default: refused = -EINVAL; continue;
        }
        if (!isfinite(c.tau_ff_nm)) {
            refused = -EDOM; /* refused even when latched safe: the caller must hear of it */
            continue;
        }
        if (sc->info.safe_latched) {
            c.mode = CANBUS_MODE_SAFE;
            c.tau_ff_nm = 0.0;
        }
        int rc = canbus_encode_cmd((uint8_t)canbus_node_of_joint(j), &c, &f[j]);
        if (rc < 0) {
            refused = rc;
        } else if (rc == CANBUS_SATURATED) {
            nsat++;
        }
    }
    if (refused != 0) {
        sc->info.cmd_refused++;
        if (sc->info.cmd_refused == 1 || sc->info.cmd_refused % 1000 == 0) {
            char text[96];
            snprintf(text, sizeof text,
                     "command %lld refused (%s), joints safe this cycle; %lld so far",
                     (long long)cmd->seq, refused == -EDOM ? "non-finite value" : "bad mode",
                     (long long)sc->info.cmd_refused);
            sc_event(sc, HAL_EV_CMD_REFUSED, -1, -refused, text);
        }
        send_safe_cmds(sc);
        return refused;
    }
    sc->info.cmd_saturated += nsat;
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        (void)send_frame(sc, bus_of(sc, j), &f[j]);
    }
    sc->cmds_sent++;
    return 0;
}

static int sc_safe(void *ctx)
{
    send_safe_cmds(ctx);
    return 0;
}

static void sc_info(const sc_t *sc, hal_socketcan_info_t *out)
{
    *out = sc->info;
    memset(&out->decode, 0, sizeof out->decode);
    for (int b = 0; b < sc->n_socks; b++) {
        out->decode.ok += sc->decode[b].ok;
        out->decode.unknown_id += sc->decode[b].unknown_id;
        out->decode.bad_len += sc->decode[b].bad_len;
        out->decode.bad_value += sc->decode[b].bad_value;
    }
    out->rx_overflow = 0;
    out->tx_errors = 0;
    for (int b = 0; b < sc->n_socks; b++) {
        out->rx_overflow += (int64_t)(sc->bus[b].cnt.rx_overflow + sc->bus[b].cnt.ctrl_overflow);
        out->tx_errors += (int64_t)sc->bus[b].cnt.tx_errors;
    }
    out->mean_latency_us =
        sc->latency_n > 0 ? (double)sc->latency_sum_us / (double)sc->latency_n : 0.0;
}

int hal_socketcan_info(const hal_t *h, hal_socketcan_info_t *out)
{
    if (h == NULL || h->ops != &hal_socketcan_ops || h->ctx == NULL || out == NULL) {
        return -EINVAL;
    }
    sc_info(h->ctx, out);
    return 0;
}

static int sc_events(void *ctx, hal_event_t *out, int max)
{
    sc_t *sc = ctx;
    int n = 0;
    while (n < max && sc->ev_n > 0) {
        out[n++] = sc->events[sc->ev_head];
        sc->ev_head = (sc->ev_head + 1) % SC_EVENTS_MAX;
        sc->ev_n--;
    }
    return n;
}

static int sc_stats(void *ctx, hal_stats_t *out)
{
    const sc_t *sc = ctx;
    hal_socketcan_info_t i;
    sc_info(sc, &i);
    out->c = (hal_counters_t){
        .states_read = sc->states_read,
        .states_lost = 0, /* no stream seq to lose: a board that misses a cycle is missed_cycles */
        .states_dropped = i.foreign,
        .malformed = (int64_t)(i.decode.unknown_id + i.decode.bad_len + i.decode.bad_value),
        .cmds_sent = sc->cmds_sent,
        .cmds_refused = i.cmd_refused,
        .cmd_seq_mismatch = sc->cmd_seq_mismatch,
        .events_dropped = sc->events_dropped,
    };
    hal_stats_show(out, "cycles", i.cycles);
    hal_stats_show(out, "missed_cycles", i.missed_cycles);
    hal_stats_show(out, "overruns", i.overruns);
    hal_stats_show(out, "cmd_refused", i.cmd_refused);
    hal_stats_show(out, "cmd_saturated", i.cmd_saturated);
    hal_stats_show(out, "seq_errors", i.seq_errors);
    hal_stats_show(out, "foreign", i.foreign);
    hal_stats_show(out, "rx_overflow", i.rx_overflow);
    hal_stats_show(out, "decode_ok", (int64_t)i.decode.ok);
    hal_stats_show(out, "decode_unknown_id", (int64_t)i.decode.unknown_id);
    hal_stats_show(out, "decode_bad_len", (int64_t)i.decode.bad_len);
    hal_stats_show(out, "decode_bad_value", (int64_t)i.decode.bad_value);
    hal_stats_show(out, "latency_last_us", i.last_latency_us);
    hal_stats_show(out, "latency_max_us", i.max_latency_us);
    hal_stats_show(out, "latency_mean_us", (int64_t)i.mean_latency_us);
    hal_stats_show(out, "safe_latched", i.safe_latched ? 1 : 0);
    hal_stats_show(out, "lost_mask", (int64_t)i.lost_mask);
    hal_stats_show(out, "tx_errors", i.tx_errors);
    hal_stats_show(out, "tx_retry_ok", i.tx_retry_ok);
    hal_stats_show(out, "tx_dropped", i.tx_dropped);
    hal_stats_show(out, "tx_missed_cycles", i.tx_missed_cycles);
    hal_stats_show(out, "passive_cycles", i.passive_cycles);
    hal_stats_show(out, "socket_errors", i.socket_errors);
    hal_stats_show(out, "events_dropped", sc->events_dropped);
    return 0;
}

static int sc_lcm_url(const char *rest, hal_lcm_info_t *out)
{
    sc_url_t u;
    int rc = sc_url_parse(rest, &u);
    if (rc < 0) {
        return rc;
    }
    if (u.lcm_url[0] == '\0') {
        return -ENOENT;
    }
    if (strlen(u.lcm_url) >= sizeof out->url) {
        return -ENAMETOOLONG;
    }
    memcpy(out->url, u.lcm_url, strlen(u.lcm_url) + 1);
    out->carries_io = 0; /* the bus statistics only: states and commands are on the bus */
    return 0;
}

const hal_ops_t hal_socketcan_ops = {
    .scheme = "socketcan",
    .open = sc_open,
    .wait = sc_wait,
    .read = sc_read,
    .write = sc_write,
    .safe = sc_safe,
    .close = sc_close,
    .stats = sc_stats,
    .events = sc_events,
    .lcm_url = sc_lcm_url,
};
