/* HAL mem backend (hal/mem/hal_mem.h) through the generic HAL: it opens only with a mailbox,
 * hands states and commands over unchanged, pairs each command with the state read, refuses
 * what the sim backend refuses (and hands nothing over), safe commands, typed counters. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hal/hal.h"
#include "hal/mem/hal_mem.h"

static hyq_state_t sample(int64_t seq)
{
    hyq_state_t s;
    memset(&s, 0, sizeof s);
    s.seq = seq;
    s.t_us = 1000 * seq;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        s.q_rad[j] = 0.01 * j + 1e-3 * (double)seq;
        s.qd_rad_s[j] = -0.5 * j;
        s.tau_nm[j] = 3.0 * j;
    }
    s.imu_quat_wxyz[0] = 1.0;
    s.imu_acc_m_s2[2] = 9.81;
    return s;
}

static hyq_cmd_t command(int64_t seq)
{
    hyq_cmd_t c;
    memset(&c, 0, sizeof c);
    c.seq = seq;
    c.state_seq = seq;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        c.mode[j] = HYQ_MODE_PD;
        c.q_des_rad[j] = 0.1 * j;
        c.kp_nm_rad[j] = 300.0;
        c.kd_nm_s_rad[j] = 8.0;
        c.tau_ff_nm[j] = -1.0 * j;
    }
    return c;
}

/* The typed counters; a mailbox loses, drops and garbles nothing. */
static hal_counters_t counters(const hal_t *h)
{
    hal_stats_t st;
    memset(&st, 0, sizeof st);
    assert_int_equal(hal_stats(h, &st), 0);
    assert_string_equal(st.backend, "mem");
    assert_int_equal(st.c.states_lost + st.c.states_dropped + st.c.malformed, 0);
    assert_int_equal(st.n, 4); /* shown: the four it has */
    return st.c;
}

/* An empty mailbox and the backend open on it. */
static void open_mem(hal_t *h, hal_mem_box_t *box)
{
    memset(box, 0, sizeof *box);
    assert_int_equal(hal_mem_open(h, box), 0);
    assert_ptr_equal(h->ops, &hal_mem_ops);
}

static void test_open_needs_box(void **unused)
{
    (void)unused;
    hal_t h;
    assert_int_equal(hal_open(&h, "mem://"), -EINVAL); /* a URL cannot name a mailbox */
    assert_null(h.ops);
    h.ops = &hal_mem_ops;
    assert_int_equal(hal_mem_open(&h, NULL), -EINVAL);
    assert_null(h.ops); /* left closed */
    hal_mem_box_t box;
    memset(&box, 0, sizeof box);
    assert_int_equal(hal_mem_open(&h, &box), 0);
    hyq_state_t s;
    assert_int_equal(hal_wait(&h, 1000), 0);     /* nothing handed over: no wait */
    assert_int_equal(hal_read(&h, &s), -EAGAIN); /* and nothing to read */
    assert_int_equal(hal_events(&h, NULL, 0), -ENOSYS);
    hal_close(&h);
}

static void test_state_and_cmd_handed_over(void **unused)
{
    (void)unused;
    hal_mem_box_t box;
    hal_t h;
    open_mem(&h, &box);
    for (int64_t k = 1; k <= 3; k++) {
        box.state = sample(k);
        box.state_fresh = 1;
        assert_int_equal(hal_wait(&h, 1000), 1);
        hyq_state_t s;
        assert_int_equal(hal_read(&h, &s), 0);
        hyq_state_t want = sample(k);
        assert_memory_equal(&s, &want, sizeof s);
        assert_int_equal(box.state_fresh, 0);
        assert_int_equal(hal_wait(&h, 1000), 0); /* read: not fresh again */
        hyq_cmd_t c = command(k);
        c.state_seq = 99; /* the backend pairs it with the state read, as hal/sim does */
        assert_int_equal(hal_write(&h, &c), 0);
        assert_int_equal(box.cmd_fresh, 1);
        assert_int_equal(box.cmd.state_seq, k);
        c.state_seq = k;
        assert_memory_equal(&box.cmd, &c, sizeof c);
        box.cmd_fresh = 0;
    }
    hal_counters_t n = counters(&h);
    assert_int_equal(n.states_read, 3);
    assert_int_equal(n.cmds_sent, 3);
    assert_int_equal(n.cmd_seq_mismatch, 3);
    hal_close(&h);
}

static void test_bad_cmd_refused_and_safe(void **unused)
{
    (void)unused;
    hal_mem_box_t box;
    hal_t h;
    open_mem(&h, &box);
    box.state = sample(7);
    box.state_fresh = 1;
    hyq_state_t s;
    assert_int_equal(hal_read(&h, &s), 0);
    hyq_cmd_t bad = command(7);
    bad.tau_ff_nm[5] = NAN;
    assert_int_equal(hal_write(&h, &bad), -EINVAL);
    bad = command(7);
    bad.kd_nm_s_rad[11] = INFINITY;
    assert_int_equal(hal_write(&h, &bad), -EINVAL);
    bad = command(7);
    bad.mode[0] = 3;
    assert_int_equal(hal_write(&h, &bad), -EINVAL);
    assert_int_equal(hal_write(&h, NULL), -EINVAL);
    assert_int_equal(box.cmd_fresh, 0); /* nothing handed over */
    assert_int_equal(counters(&h).cmds_refused, 4);
    hyq_cmd_t good = command(7);
    assert_int_equal(hal_write(&h, &good), 0);
    box.cmd_fresh = 0;
    assert_int_equal(hal_safe(&h), 0);
    assert_int_equal(box.cmd_fresh, 1);
    assert_int_equal(box.cmd.seq, 8); /* one past the last sent */
    assert_int_equal(box.cmd.state_seq, 7);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_int_equal(box.cmd.mode[j], HYQ_MODE_SAFE);
        assert_true(box.cmd.kp_nm_rad[j] == 0.0 && box.cmd.tau_ff_nm[j] == 0.0);
    }
    assert_int_equal(counters(&h).cmds_sent, 2);
    hal_close(&h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_needs_box),
        cmocka_unit_test(test_state_and_cmd_handed_over),
        cmocka_unit_test(test_bad_cmd_refused_and_safe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
