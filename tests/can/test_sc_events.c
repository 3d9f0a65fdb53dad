/* SocketCAN backend, without a bus: its events go through the HAL (hal_events, oldest first, a
 * full queue counted as dropped) rather than onto LCM, its counters (hal_stats, typed and shown;
 * hal_socketcan_info), and the
 * LCM URL of its URL (hal_lcm_url). Intrusive (includes the .c) to feed it a bus-off error frame
 * and a refused command on sockets that are not open (their sends fail and are counted). */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hal/socketcan/socketcan.c"

static sc_t *fake_sc(void)
{
    sc_t *sc = calloc(1, sizeof *sc);
    assert_non_null(sc);
    assert_int_equal(sc_url_parse("vcan0,vcan1,vcan2,vcan3?lcm=none", &sc->url), 0);
    sc->n_socks = 4;
    for (int b = 0; b < 4; b++) {
        sc->bus[b].fd = -1;
        snprintf(sc->bus[b].ifname, sizeof sc->bus[b].ifname, "vcan%d", b);
    }
    sc->state.t_us = 7000;
    return sc;
}

static void test_busoff_is_two_hal_events(void **unused)
{
    (void)unused;
    sc_t *sc = fake_sc();
    hal_t h = {&hal_socketcan_ops, sc};
    hal_event_t ev[8];
    assert_int_equal(hal_events(&h, ev, 8), 0);
    /* What can_sock_recv leaves behind on a bus-off error frame. */
    sc->bus[1].bus_state = CAN_SOCK_BUS_OFF;
    canbus_frame_t f = {.id = 0x040, .len = 8, .flags = CANBUS_F_ERR};
    handle_frame(sc, 1, &f, 0);
    assert_true(sc->info.safe_latched);
    assert_int_equal(hal_events(&h, ev, 8), 2);
    assert_int_equal(ev[0].kind, HAL_EV_FAULT);
    assert_int_equal(ev[0].code, CAN_SOCK_BUS_OFF);
    assert_int_equal(ev[0].t_us, 7000);
    assert_string_equal(ev[0].text, "bus vcan1: bus-off (error class 0x040)");
    assert_int_equal(ev[1].kind, HAL_EV_SAFE_STATE);
    assert_string_equal(ev[1].text, "safe state: bus vcan1: bus-off (error class 0x040)");
    assert_int_equal(hal_events(&h, ev, 8), 0); /* drained */
    /* The same state again is not news. */
    handle_frame(sc, 1, &f, 0);
    assert_int_equal(hal_events(&h, ev, 8), 0);
    free(sc);
}

static void test_refused_command_event(void **unused)
{
    (void)unused;
    sc_t *sc = fake_sc();
    hal_t h = {&hal_socketcan_ops, sc};
    hyq_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        cmd.mode[j] = HYQ_MODE_TORQUE;
    }
    cmd.tau_ff_nm[4] = NAN;
    cmd.seq = 41;
    assert_int_equal(hal_write(&h, &cmd), -EDOM);
    hal_event_t ev[2];
    assert_int_equal(hal_events(&h, ev, 2), 1);
    assert_int_equal(ev[0].kind, HAL_EV_CMD_REFUSED);
    assert_int_equal(ev[0].code, EDOM);
    assert_non_null(strstr(ev[0].text, "command 41 refused (non-finite value)"));
    free(sc);
}

static void test_queue_order_and_drops(void **unused)
{
    (void)unused;
    sc_t *sc = fake_sc();
    hal_t h = {&hal_socketcan_ops, sc};
    for (int i = 0; i < SC_EVENTS_MAX + 8; i++) {
        char text[32];
        snprintf(text, sizeof text, "event %d", i);
        sc_event(sc, HAL_EV_FAULT, i % HYQ_N_JOINTS, i, text);
    }
    hal_event_t ev[SC_EVENTS_MAX];
    assert_int_equal(hal_events(&h, ev, 5), 5); /* a partial drain, oldest first */
    assert_string_equal(ev[0].text, "event 0");
    assert_int_equal(ev[4].code, 4);
    assert_int_equal(ev[4].leg, 1);
    assert_int_equal(ev[4].joint, 4);
    sc_event(sc, HAL_EV_INFO, -1, 99, "after the drain"); /* room again: kept, last */
    int n = hal_events(&h, ev, SC_EVENTS_MAX);
    assert_int_equal(n, SC_EVENTS_MAX - 5 + 1);
    assert_string_equal(ev[0].text, "event 5");
    assert_string_equal(ev[n - 2].text, "event 31");
    assert_string_equal(ev[n - 1].text, "after the drain");
    assert_int_equal(ev[n - 1].leg, -1);
    hal_stats_t st;
    assert_int_equal(hal_stats(&h, &st), 0);
    assert_string_equal(st.backend, "socketcan");
    assert_int_equal(st.c.events_dropped, 8);
    /* shown as hyqctl prints them: cycles first, events_dropped last */
    assert_string_equal(st.shown[0].name, "cycles");
    assert_string_equal(st.shown[st.n - 1].name, "events_dropped");
    assert_int_equal(st.shown[st.n - 1].value, 8);
    hal_socketcan_info_t info;
    assert_int_equal(hal_socketcan_info(&h, &info), 0);
    assert_false(info.safe_latched);
    static const hal_ops_t not_sc = {.scheme = "other"};
    hal_t other = {&not_sc, sc};
    assert_int_equal(hal_socketcan_info(&other, &info), -EINVAL);
    free(sc);
}

/* Error-passive is a FAULT event without the safe state (that waits for passive= cycles in
 * sc_wait), back to error-active an INFO; an EMCY "error reset" (0x0000) is INFO, a command
 * timeout a FAULT. The transmit counters are in hal_stats. */
static void test_passive_and_emcy_kinds(void **unused)
{
    (void)unused;
    sc_t *sc = fake_sc();
    hal_t h = {&hal_socketcan_ops, sc};
    hal_event_t ev[8];
    sc->bus[1].bus_state = CAN_SOCK_BUS_PASSIVE; /* what can_sock_recv leaves behind */
    canbus_frame_t f = {.id = 0x004, .len = 8, .flags = CANBUS_F_ERR};
    handle_frame(sc, 1, &f, 0);
    assert_false(sc->info.safe_latched);
    assert_int_equal(hal_events(&h, ev, 8), 1);
    assert_int_equal(ev[0].kind, HAL_EV_FAULT);
    assert_int_equal(ev[0].code, CAN_SOCK_BUS_PASSIVE);
    assert_string_equal(ev[0].text,
                        "bus vcan1: passive (error class 0x004); safe state if it stays");
    sc->bus[1].bus_state = CAN_SOCK_BUS_ACTIVE;
    handle_frame(sc, 1, &f, 0);
    assert_int_equal(hal_events(&h, ev, 8), 1);
    assert_int_equal(ev[0].kind, HAL_EV_INFO);
    assert_false(sc->info.safe_latched);
    canbus_emcy_t e = {.code = CANBUS_EMCY_NONE, .node_state = CANBUS_NODE_PREOP};
    canbus_frame_t ef;
    assert_int_equal(canbus_encode_emcy(5, &e, &ef), 0); /* node 5: rf_hfe, on vcan1 */
    handle_frame(sc, 1, &ef, 0);
    e.code = CANBUS_EMCY_CMD_TIMEOUT;
    e.node_state = CANBUS_NODE_FAULT;
    assert_int_equal(canbus_encode_emcy(5, &e, &ef), 0);
    handle_frame(sc, 1, &ef, 0);
    assert_int_equal(hal_events(&h, ev, 8), 2);
    assert_int_equal(ev[0].kind, HAL_EV_INFO);
    assert_int_equal(ev[1].kind, HAL_EV_FAULT);
    assert_int_equal(ev[1].code, CANBUS_EMCY_CMD_TIMEOUT);
    /* a foreign frame (a SYNC: another master) is a dropped input; junk is malformed */
    canbus_frame_t sync;
    assert_int_equal(canbus_encode_sync(3, &sync), 0);
    handle_frame(sc, 0, &sync, 0);
    canbus_frame_t junk = {.id = 0x7ff, .len = 3};
    handle_frame(sc, 0, &junk, 0);
    hal_stats_t st;
    assert_int_equal(hal_stats(&h, &st), 0);
    assert_int_equal(st.c.states_dropped, 1);
    assert_int_equal(st.c.malformed, 1);
    assert_int_equal(st.c.states_lost, 0);
    free(sc);
}

static void test_lcm_url(void **unused)
{
    (void)unused;
    hal_lcm_info_t li;
    assert_int_equal(
        hal_lcm_url("socketcan://can0,can1?pace=0&lcm=udpm://239.255.76.67:7700?ttl=0", &li), 0);
    assert_string_equal(li.url, "udpm://239.255.76.67:7700?ttl=0");
    assert_int_equal(li.carries_io, 0); /* the bus statistics only */
    assert_int_equal(hal_lcm_url("socketcan://can0?lcm=none", &li), -ENOENT);
    assert_int_equal(hal_lcm_url("socketcan://", &li), -EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_busoff_is_two_hal_events),
        cmocka_unit_test(test_refused_command_event),
        cmocka_unit_test(test_queue_order_and_drops),
        cmocka_unit_test(test_passive_and_emcy_kinds),
        cmocka_unit_test(test_lcm_url),
    };
    return cmocka_run_group_tests_name("socketcan events", tests, NULL, NULL);
}
