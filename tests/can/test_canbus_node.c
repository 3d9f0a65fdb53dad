/* Valve-board state machine and watchdog, the backend's URL parser, and the error-frame
 * classification of the SocketCAN adapter (pure parts; the sockets are tested on vcan). */
#include <errno.h>
#include <linux/can/error.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hal/canbus/can_sock.h"
#include "sim_rig/valve_emu/valve_node.h"
#include "hal/socketcan/sc_url.h"

static const vnode_config_t cfg = {.wd_cycles = 20, .wd_us = 50000, .hb_us = 100000};

static canbus_msg_t decode(const canbus_frame_t *f)
{
    canbus_msg_t m;
    assert_int_equal(canbus_decode(f, &m), 0);
    return m;
}

static canbus_msg_t nmt(uint8_t cmd, uint8_t node)
{
    canbus_frame_t f;
    assert_int_equal(canbus_encode_nmt(cmd, node, &f), 0);
    return decode(&f);
}

static canbus_msg_t cmd_msg(uint8_t node, uint8_t seq, double tau)
{
    canbus_frame_t f;
    canbus_cmd_t c = {.mode = CANBUS_MODE_TORQUE, .seq6 = seq, .tau_ff_nm = tau};
    assert_true(canbus_encode_cmd(node, &c, &f) >= 0);
    return decode(&f);
}

/* A node booted and started at t = 0. */
static void started(vnode_t *n, vnode_out_t *out)
{
    vnode_init(n, 5, &cfg);
    out->n = 0;
    vnode_reset(n, 0, out);
    assert_int_equal(out->n, 1); /* boot-up heartbeat */
    canbus_msg_t hb = decode(&out->f[0]);
    assert_int_equal(hb.kind, CANBUS_MSG_HB);
    assert_int_equal(hb.u.hb_state, CANBUS_NODE_BOOT);
    assert_int_equal(n->state, CANBUS_NODE_PREOP);
    canbus_msg_t c = cmd_msg(5, 0, 10.0);
    vnode_on_msg(n, &c, 0, out);
    assert_int_equal(n->cnt.cmds_refused, 1); /* commands are ignored before START */
    out->n = 0;
    canbus_msg_t s = nmt(CANBUS_NMT_START, 0);
    vnode_on_msg(n, &s, 0, out);
    assert_int_equal(n->state, CANBUS_NODE_OPERATIONAL);
    assert_int_equal(out->n, 1);
}

static void test_node_applies_commands(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    canbus_cmd_t applied;
    vnode_on_sync(&n, 1, 1000, &applied, &out);
    assert_int_equal(applied.mode, CANBUS_MODE_SAFE); /* nothing commanded yet */
    canbus_msg_t c = cmd_msg(5, 1, 12.5);
    vnode_on_msg(&n, &c, 1500, &out);
    assert_int_equal(n.cnt.cmds_ok, 1);
    vnode_on_sync(&n, 2, 2000, &applied, &out);
    assert_int_equal(applied.mode, CANBUS_MODE_TORQUE);
    assert_true(fabs(applied.tau_ff_nm - 12.5) < 1e-9);
    assert_true(vnode_status(&n) & CANBUS_ST_ACTIVE);
    /* a command for another node, or for an old SYNC, changes nothing */
    canbus_msg_t other = cmd_msg(6, 2, -50.0);
    vnode_on_msg(&n, &other, 2500, &out);
    canbus_msg_t stale = cmd_msg(5, 1, -50.0);
    vnode_on_msg(&n, &stale, 2500, &out);
    assert_int_equal(n.cnt.cmds_stale, 1);
    /* a missed cycle holds the last valid command */
    vnode_on_sync(&n, 3, 3000, &applied, &out);
    assert_true(fabs(applied.tau_ff_nm - 12.5) < 1e-9);
    /* the state frame answers the last SYNC */
    canbus_frame_t f;
    vnode_state_frame(&n, 0.5, -1.0, 12.5, &f);
    canbus_msg_t m = decode(&f);
    assert_int_equal(m.u.state.seq, 3);
    assert_int_equal(m.u.state.status & CANBUS_ST_NODE_MASK, CANBUS_NODE_OPERATIONAL);
    /* a sensor giving NaN: zeros and the sensor bit, never a NaN on the bus */
    vnode_state_frame(&n, NAN, 0.0, 0.0, &f);
    m = decode(&f);
    assert_true(m.u.state.status & CANBUS_ST_SENSOR);
    assert_true(m.u.state.q_rad == 0.0);
}

static void test_node_cycle_watchdog(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    canbus_cmd_t applied;
    vnode_on_sync(&n, 1, 0, &applied, &out);
    canbus_msg_t c = cmd_msg(5, 1, 30.0);
    vnode_on_msg(&n, &c, 0, &out);
    vnode_on_sync(&n, 2, 0, &applied, &out); /* fresh: counter reset */
    /* 19 SYNCs without a command: still operational, holding 30 N*m */
    out.n = 0;
    for (uint8_t k = 3; k < 3 + 19; k++) {
        vnode_on_sync(&n, k, 0, &applied, &out);
    }
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    assert_int_equal(out.n, 0);
    assert_true(fabs(applied.tau_ff_nm - 30.0) < 1e-9);
    /* the 20th: safe, EMCY 0x8250, heartbeat FAULT */
    vnode_on_sync(&n, 22, 0, &applied, &out);
    assert_int_equal(n.state, CANBUS_NODE_FAULT);
    assert_int_equal(applied.mode, CANBUS_MODE_SAFE);
    assert_int_equal(n.cnt.wd_trips, 1);
    assert_int_equal(out.n, 2);
    canbus_msg_t e = decode(&out.f[0]);
    assert_int_equal(e.kind, CANBUS_MSG_EMCY);
    assert_int_equal(e.u.emcy.code, CANBUS_EMCY_CMD_TIMEOUT);
    assert_int_equal(e.u.emcy.node_state, CANBUS_NODE_FAULT);
    assert_true(e.u.emcy.err_reg & CANBUS_ST_WATCHDOG);
    /* FAULT ignores commands and START; only a reset leaves it */
    canbus_msg_t late = cmd_msg(5, 22, 30.0);
    vnode_on_msg(&n, &late, 0, &out);
    vnode_on_sync(&n, 23, 0, &applied, &out);
    assert_int_equal(applied.mode, CANBUS_MODE_SAFE);
    canbus_msg_t s = nmt(CANBUS_NMT_START, 5);
    vnode_on_msg(&n, &s, 0, &out);
    assert_int_equal(n.state, CANBUS_NODE_FAULT);
    out.n = 0;
    canbus_msg_t r = nmt(CANBUS_NMT_RESET, 0);
    vnode_on_msg(&n, &r, 0, &out);
    assert_int_equal(n.state, CANBUS_NODE_PREOP);
    assert_int_equal(out.n, 2); /* boot-up heartbeat, EMCY error reset */
    canbus_msg_t er = decode(&out.f[1]);
    assert_int_equal(er.u.emcy.code, CANBUS_EMCY_NONE);
    assert_int_equal(vnode_status(&n) & ~CANBUS_ST_NODE_MASK, 0);
}

/* Not armed before the first valid command: a controller slow to its first cycle (or one that
 * starts the nodes and never commands) leaves the valves safe, not in FAULT. */
static void test_node_watchdog_armed_by_first_command(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    canbus_cmd_t applied;
    out.n = 0;
    for (int k = 1; k <= 100; k++) {
        vnode_on_sync(&n, (uint8_t)k, k * 1000, &applied, &out);
        assert_int_equal(applied.mode, CANBUS_MODE_SAFE);
    }
    vnode_poll(&n, 1000000, &out);
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    assert_int_equal(n.cnt.wd_trips, 0);
    assert_true(vnode_next_deadline_us(&n) == n.next_hb_us); /* the heartbeat only */
    /* the first command arms it: 50 ms of the clock later, FAULT */
    canbus_msg_t c = cmd_msg(5, 100, 3.0);
    vnode_on_msg(&n, &c, 1000000, &out);
    assert_int_equal(n.cnt.cmds_ok, 1);
    vnode_poll(&n, 1049999, &out);
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    vnode_poll(&n, 1050000, &out);
    assert_int_equal(n.state, CANBUS_NODE_FAULT);
}

static void test_node_clock_watchdog(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    canbus_cmd_t applied;
    vnode_on_sync(&n, 1, 1000, &applied, &out);
    canbus_msg_t c = cmd_msg(5, 1, 1.0);
    vnode_on_msg(&n, &c, 10000, &out);
    /* the emulator sleeps until then: the watchdog (before the heartbeat at 100 ms) */
    assert_int_equal(vnode_next_deadline_us(&n), 10000 + 50000);
    /* the controller died: no SYNC, no command; the clock alone must take the valve safe */
    out.n = 0;
    vnode_poll(&n, 10000 + 49999, &out);
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    vnode_poll(&n, 10000 + 50000, &out);
    assert_int_equal(n.state, CANBUS_NODE_FAULT);
    canbus_msg_t e = decode(&out.f[0]);
    assert_int_equal(e.kind, CANBUS_MSG_EMCY);
    assert_int_equal(e.u.emcy.detail, 50);                /* ms since the last valid command */
    assert_int_equal(vnode_next_deadline_us(&n), 100000); /* in FAULT: the heartbeat only */
    /* the IMU board's watchdog is INT64_MAX: no overflow, no deadline */
    const vnode_config_t never = {.wd_cycles = UINT32_MAX, .wd_us = INT64_MAX, .hb_us = 0};
    vnode_t imu;
    vnode_init(&imu, 13, &never);
    vnode_reset(&imu, 5000, NULL);
    canbus_msg_t go = nmt(CANBUS_NMT_START, 0);
    vnode_on_msg(&imu, &go, 5000, NULL);
    assert_int_equal(imu.state, CANBUS_NODE_OPERATIONAL);
    assert_true(vnode_next_deadline_us(&imu) == INT64_MAX);
    /* periodic heartbeat */
    vnode_t h;
    vnode_init(&h, 1, &cfg);
    vnode_reset(&h, 0, NULL);
    out.n = 0;
    vnode_poll(&h, 99999, &out);
    assert_int_equal(out.n, 0);
    vnode_poll(&h, 100000, &out);
    assert_int_equal(out.n, 1);
    assert_int_equal(decode(&out.f[0]).u.hb_state, CANBUS_NODE_PREOP);
}

static void test_node_enter_preop(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    canbus_cmd_t applied;
    vnode_on_sync(&n, 1, 0, &applied, &out);
    canbus_msg_t c = cmd_msg(5, 1, 5.0);
    vnode_on_msg(&n, &c, 0, &out);
    canbus_msg_t p = nmt(CANBUS_NMT_ENTER_PREOP, 6); /* another node: ignored */
    vnode_on_msg(&n, &p, 0, &out);
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    p = nmt(CANBUS_NMT_ENTER_PREOP, 5);
    vnode_on_msg(&n, &p, 0, &out);
    assert_int_equal(n.state, CANBUS_NODE_PREOP);
    vnode_on_sync(&n, 2, 0, &applied, &out);
    assert_int_equal(applied.mode, CANBUS_MODE_SAFE);
    /* PREOP never trips the watchdog */
    for (int k = 0; k < 100; k++) {
        vnode_on_sync(&n, (uint8_t)k, 0, &applied, &out);
    }
    vnode_poll(&n, 10000000, &out);
    assert_int_equal(n.state, CANBUS_NODE_PREOP);
}

static void test_url(void **st)
{
    (void)st;
    sc_url_t u;
    assert_int_equal(sc_url_parse("can0,can1,can2,can3", &u), 0);
    assert_int_equal(u.n_buses, 4);
    assert_string_equal(u.ifname[3], "can3");
    assert_int_equal(u.period_us, 1000);
    assert_int_equal(u.pace, 1);
    assert_int_equal(u.lost_cycles, 3);
    assert_int_equal(u.passive_limit, 100);
    assert_int_equal(u.txfail_limit, 3);
    assert_string_equal(u.lcm_url, "udpm://239.255.76.67:7667?ttl=0");
    assert_int_equal(sc_url_parse("vcan0?passive=0&txfail=7", &u), 0);
    assert_int_equal(u.passive_limit, 0);
    assert_int_equal(u.txfail_limit, 7);
    assert_int_equal(
        sc_url_parse(
            "vcan0?pace=0&lost=5&period_us=2000&wait_us=50000&lcm=udpm://1.2.3.4:5?ttl=1&x=y", &u),
        0);
    assert_int_equal(u.n_buses, 1);
    assert_int_equal(u.pace, 0);
    assert_int_equal(u.lost_cycles, 5);
    assert_int_equal(u.period_us, 2000);
    assert_int_equal(u.wait_us, 50000);
    assert_string_equal(u.lcm_url, "udpm://1.2.3.4:5?ttl=1&x=y"); /* lcm= takes the rest */
    assert_int_equal(sc_url_parse("can0,can1,can2,can3?imu=can4&lcm=none", &u), 0);
    assert_string_equal(u.imu_ifname, "can4");
    assert_int_equal(u.n_buses, 4);
    assert_int_equal(sc_url_parse("a,b,c,d,e,f,g,h?imu=i", &u), -EINVAL); /* 9 sockets */
    assert_int_equal(sc_url_parse("vcan0?lcm=none", &u), 0);
    assert_string_equal(u.lcm_url, "");
    const char *bad[] = {"",
                         ",",
                         "a,,b",
                         "a,",
                         "vcan0?bogus=1",
                         "vcan0?lost=0",
                         "vcan0?pace=2",
                         "vcan0?txfail=0",
                         "vcan0?txfail=17",
                         "vcan0?passive=-1",
                         "vcan0?passive=100001",
                         "vcan0?lost",
                         "vcan0?lost=3x",
                         "a,b,c,d,e,f,g,h,i",
                         "averyveryverylongname",
                         "can0/x"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        if (sc_url_parse(bad[i], &u) != -EINVAL) {
            fail_msg("accepted \"%s\"", bad[i]);
        }
    }
}

static void test_error_frames(void **st)
{
    (void)st;
    bool ovf;
    canbus_frame_t f = {.id = CAN_ERR_BUSOFF, .len = 8, .flags = CANBUS_F_ERR, .data = {0}};
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_ACTIVE, &ovf), CAN_SOCK_BUS_OFF);
    f.id = CAN_ERR_CRTL;
    f.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_ACTIVE, &ovf), CAN_SOCK_BUS_PASSIVE);
    f.data[1] = CAN_ERR_CRTL_RX_WARNING;
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_ACTIVE, &ovf), CAN_SOCK_BUS_WARNING);
    assert_false(ovf);
    f.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_WARNING, &ovf), CAN_SOCK_BUS_WARNING);
    assert_true(ovf);
    f.id = CAN_ERR_RESTARTED;
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_OFF, &ovf), CAN_SOCK_BUS_ACTIVE);
    f.id = CAN_ERR_PROT | CAN_ERR_ACK; /* counted, no state change */
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_PASSIVE, &ovf), CAN_SOCK_BUS_PASSIVE);
    f.flags = 0;
    f.id = CAN_ERR_BUSOFF;
    assert_int_equal(can_sock_error_state(&f, CAN_SOCK_BUS_ACTIVE, &ovf), CAN_SOCK_BUS_ACTIVE);
}

/* Junk as the HIL flood sends it (random ids, lengths and data; the master's NMT and SYNC ids
 * only with content that does not decode), fed the way the emulator does, between the cycles
 * of a healthy controller: the board stays OPERATIONAL and applies the controller's command. */
static void test_node_ignores_junk(void **st)
{
    (void)st;
    vnode_t n;
    vnode_out_t out = {.n = 0};
    started(&n, &out);
    uint64_t left0 = n.cnt.left_operational;
    uint32_t x = 12345u;
    long junk = 0, bad_cmds = 0;
    canbus_cmd_t applied;
    for (int cycle = 0; cycle < 20000; cycle++) {
        uint8_t seq = (uint8_t)cycle;
        vnode_on_sync(&n, seq, cycle * 1000, &applied, &out);
        assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
        if (cycle > 0) {
            assert_int_equal(applied.mode, CANBUS_MODE_TORQUE);
        }
        for (int k = 0; k < 5; k++) {
            canbus_frame_t f = {.id = 0, .len = 0, .flags = 0};
            x = x * 1103515245u + 12345u;
            f.id = (x >> 8) & 0x7ffu;
            if (k == 0) {
                f.id = (x >> 20) & 1u ? CANBUS_ID_CMD + 5 : CANBUS_ID_NMT; /* its own ids */
            }
            x = x * 1103515245u + 12345u;
            f.len = (uint8_t)((x >> 16) % 9u);
            for (int i = 0; i < 8; i++) {
                x = x * 1103515245u + 12345u;
                f.data[i] = (uint8_t)(x >> 24);
            }
            canbus_msg_t m;
            int rc = canbus_decode(&f, &m);
            if (f.id == CANBUS_ID_NMT || f.id == CANBUS_ID_SYNC) {
                if (rc == 0) {
                    continue; /* a valid NMT or SYNC is the master speaking: not junk */
                }
            }
            junk++;
            if (rc == 0 && (m.kind == CANBUS_MSG_NMT || m.kind == CANBUS_MSG_CMD)) {
                vnode_on_msg(&n, &m, cycle * 1000 + 100, &out);
            } else if (rc != 0 && f.id == CANBUS_ID_CMD + 5) {
                vnode_on_bad_cmd(&n);
                bad_cmds++;
            }
        }
        out.n = 0;
        canbus_msg_t c = cmd_msg(5, (uint8_t)(seq & 0x3fu), 5.0);
        vnode_on_msg(&n, &c, cycle * 1000 + 500, &out);
        vnode_poll(&n, cycle * 1000 + 600, &out);
        out.n = 0;
    }
    assert_true(junk > 90000 && bad_cmds > 1000);
    assert_int_equal(n.state, CANBUS_NODE_OPERATIONAL);
    assert_int_equal(n.cnt.left_operational, left0);
    assert_int_equal(n.cnt.wd_trips, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_node_applies_commands),
        cmocka_unit_test(test_node_cycle_watchdog),
        cmocka_unit_test(test_node_clock_watchdog),
        cmocka_unit_test(test_node_watchdog_armed_by_first_command),
        cmocka_unit_test(test_node_enter_preop),
        cmocka_unit_test(test_node_ignores_junk),
        cmocka_unit_test(test_url),
        cmocka_unit_test(test_error_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
