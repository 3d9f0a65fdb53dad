/* HAL sim backend on memq://, through the generic HAL (opened with hal_sim_open_shared on the
 * test's LCM, as the in-process trial opens it): the state conversion, malformed and stale
 * states counted, dropped and reported as an event, commands paired with the state read, safe
 * commands, bad commands refused, timeout, the backend's counters and the typed ones hal_stats
 * makes of them, the LCM URL a HAL URL names, and the borrowed-LCM lockstep of the trial. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "hal/hal.h"
#include "hal/sim/hal_sim.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"

typedef struct {
    hal_t h;
    lcm_t *lcm;
    hyq_joint_cmd_t_subscription_t *sub;
    int n_cmds;
    hyq_joint_cmd_t last_cmd;
} fixture_t;

static void on_cmd(const lcm_recv_buf_t *rbuf, const char *channel, const hyq_joint_cmd_t *msg,
                   void *user)
{
    (void)rbuf;
    (void)channel;
    fixture_t *f = user;
    f->n_cmds++;
    f->last_cmd = *msg;
}

static int setup(void **state)
{
    static fixture_t f;
    memset(&f, 0, sizeof f);
    f.lcm = lcm_create("memq://");
    if (f.lcm == NULL) {
        return -1;
    }
    if (hal_sim_open_shared(&f.h, f.lcm) != 0) {
        return -1;
    }
    f.sub = hyq_joint_cmd_t_subscribe(f.lcm, HYQ_CH_CMD, on_cmd, &f);
    *state = &f;
    return f.sub == NULL ? -1 : 0;
}

static int teardown(void **state)
{
    fixture_t *f = *state;
    hal_close(&f->h); /* borrowed LCM: left open */
    hyq_joint_cmd_t_unsubscribe(f->lcm, f->sub);
    lcm_destroy(f->lcm);
    return 0;
}

static hyq_robot_state_t make_state(int64_t seq)
{
    hyq_robot_state_t s;
    memset(&s, 0, sizeof s);
    s.utime = 1000 * seq;
    s.seq = seq;
    for (int i = 0; i < 12; i++) {
        s.q_rad[i] = 0.1 * i - 0.6;
        s.qd_rad_s[i] = 0.01 * i;
        s.tau_nm[i] = -2.0 * i;
    }
    s.imu_quat_wxyz[0] = 1.0;
    s.imu_gyro_rad_s[1] = 0.25;
    s.imu_acc_m_s2[2] = 9.81;
    s.joint_fault_mask = 0x801;
    return s;
}

/* The backend's own counters (hal_sim_counters); the typed ones of hal_stats agree with them. */
static hal_sim_counters_t sim_counters(const hal_t *h)
{
    hal_sim_counters_t n;
    assert_int_equal(hal_sim_counters(h, &n), 0);
    hal_stats_t st;
    assert_int_equal(hal_stats(h, &st), 0);
    assert_string_equal(st.backend, "sim");
    assert_int_equal(st.c.states_read, n.states_read);
    assert_int_equal(st.c.states_lost, n.seq_lost);
    assert_int_equal(st.c.states_dropped,
                     n.malformed + n.stale + n.foreign + n.jumps + n.conflicts);
    assert_int_equal(st.c.malformed, n.malformed);
    assert_int_equal(st.c.cmds_sent, n.cmds_sent);
    assert_int_equal(st.c.cmds_refused, n.cmds_refused);
    assert_int_equal(st.c.cmd_seq_mismatch, n.cmd_seq_mismatch);
    assert_int_equal(st.n, 16); /* every counter shown (hyqctl's line), first states_accepted */
    assert_string_equal(st.shown[0].name, "states_accepted");
    assert_int_equal(st.shown[0].value, n.states_accepted);
    return n;
}

static hal_sim_counters_t counters(fixture_t *f)
{
    return sim_counters(&f->h);
}

static void test_state_conversion(void **state)
{
    fixture_t *f = *state;
    hyq_robot_state_t m = make_state(5);
    assert_int_equal(hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m), 0);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    hyq_state_t s;
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 5);
    assert_int_equal(s.t_us, 5000);
    assert_memory_equal(s.q_rad, m.q_rad, sizeof s.q_rad);
    assert_memory_equal(s.qd_rad_s, m.qd_rad_s, sizeof s.qd_rad_s);
    assert_memory_equal(s.tau_nm, m.tau_nm, sizeof s.tau_nm);
    assert_memory_equal(s.imu_quat_wxyz, m.imu_quat_wxyz, sizeof s.imu_quat_wxyz);
    assert_memory_equal(s.imu_gyro_rad_s, m.imu_gyro_rad_s, sizeof s.imu_gyro_rad_s);
    assert_memory_equal(s.imu_acc_m_s2, m.imu_acc_m_s2, sizeof s.imu_acc_m_s2);
    assert_int_equal(s.fault_mask, 0x801);
    /* Read once: the next wait has nothing new. */
    assert_int_equal(hal_wait(&f->h, 0), 0);
    assert_int_equal(counters(f).states_accepted, 1);
    assert_int_equal(counters(f).states_read, 1);
}

static void test_malformed_dropped(void **state)
{
    fixture_t *f = *state;
    hyq_robot_state_t good = make_state(10);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &good);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    hyq_state_t s;
    assert_int_equal(hal_read(&f->h, &s), 0);

    hyq_robot_state_t bad = make_state(11);
    bad.q_rad[3] = NAN;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &bad);
    bad = make_state(12);
    bad.imu_acc_m_s2[0] = INFINITY;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &bad);
    bad = make_state(13);
    bad.imu_quat_wxyz[0] = 0.0; /* not a rotation */
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &bad);
    /* Wrong sizes: truncated, one byte too many, and another type on the channel. */
    uint8_t buf[1024];
    bad = make_state(14);
    int n = hyq_robot_state_t_encode(buf, 0, (int)sizeof buf, &bad);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(f->lcm, HYQ_CH_STATE, buf, (unsigned)n - 8), 0);
    assert_int_equal(lcm_publish(f->lcm, HYQ_CH_STATE, buf, (unsigned)n + 1), 0);
    hyq_joint_cmd_t foreign;
    memset(&foreign, 0, sizeof foreign);
    hyq_joint_cmd_t_publish(f->lcm, HYQ_CH_STATE, &foreign);
    /* Not newer than the state already taken (the same one again is a resend: below). */
    hyq_robot_state_t old = make_state(9);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &old);
    old = make_state(3);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &old);

    assert_int_equal(hal_wait(&f->h, 2000), 0);
    hal_sim_counters_t c = counters(f);
    assert_int_equal(c.malformed, 6);
    assert_int_equal(c.stale, 2);
    assert_int_equal(c.states_accepted, 1);
    /* The last good state is still what read returns. */
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 10);
    assert_true(isfinite(s.q_rad[3]));

    /* The stream goes on after garbage. */
    good = make_state(15);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &good);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 15);

    /* Said once as an event (a FAULT naming the counts), then not again within a second of
     * state time however much more junk comes. */
    hal_event_t ev[4];
    assert_int_equal(hal_events(&f->h, ev, 4), 1);
    assert_int_equal(ev[0].kind, HAL_EV_FAULT);
    assert_int_equal(ev[0].t_us, 15000);
    assert_string_equal(ev[0].text,
                        "hal sim: dropped 6 malformed, 2 stale, 0 foreign, 0 jumps, 0 forged");
    assert_int_equal(hal_events(&f->h, ev, 4), 0);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &old);
    for (int64_t q = 500; q <= 502; q++) { /* a gap: taken once a run of 3 came */
        good = make_state(q);
        hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &good);
    }
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 502);
    assert_int_equal(hal_events(&f->h, ev, 4), 0); /* 487 ms later */
    for (int64_t q = 1015; q <= 1017; q++) {
        good = make_state(q);
        hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &good);
    }
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(hal_events(&f->h, ev, 4), 1);
    assert_string_equal(ev[0].text,
                        "hal sim: dropped 6 malformed, 3 stale, 0 foreign, 0 jumps, 0 forged");
    assert_int_equal(hal_events(&f->h, ev, 4), 0);
}

/* Lockstep: the simulator resends the state its answer got lost for; it is answered again.
 * The same seq and time with other content is not a resend: a second (forged) sender. */
static void test_resend_and_conflict(void **state)
{
    fixture_t *f = *state;
    hyq_robot_state_t m = make_state(20);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    hyq_state_t s;
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 20);
    assert_int_equal(counters(f).resends, 1);
    hyq_robot_state_t forged = m;
    forged.q_rad[2] += 0.3;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &forged);
    assert_int_equal(hal_wait(&f->h, 2000), 0);
    assert_int_equal(counters(f).conflicts, 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_true(s.q_rad[2] == m.q_rad[2]);
}

/* A forged seq far ahead (near INT64_MAX) must not lock the real stream out; seq gaps are
 * counted as lost states. */
static void test_forged_jump_and_gaps(void **state)
{
    fixture_t *f = *state;
    hyq_state_t s;
    hyq_robot_state_t m = make_state(30);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    hyq_robot_state_t forged = make_state(31);
    forged.seq = INT64_MAX - 5;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &forged);
    forged = make_state(31);
    forged.utime = INT64_MAX - 5;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &forged);
    m = make_state(34); /* 31..33 never arrived */
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 34);
    assert_int_equal(counters(f).jumps, 2);
    assert_int_equal(counters(f).seq_lost, 3);
}

/* A state of the live stream far ahead (forged: seq + 500) is held, and dropped as a jump once
 * the stream goes on; a real gap (states lost) is taken once 3 states in order have come. */
static void test_one_datagram_ahead(void **state)
{
    fixture_t *f = *state;
    hyq_state_t s;
    hyq_robot_state_t m = make_state(50);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    hyq_robot_state_t forged = make_state(550);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &forged);
    assert_int_equal(hal_wait(&f->h, 2000), 0); /* held, not handed out */
    m = make_state(51);
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 51);
    assert_int_equal(counters(f).jumps, 1);
    assert_int_equal(counters(f).seq_lost, 0);
    /* 52..79 lost: 80 and 81 are held, 82 confirms the run */
    for (int64_t q = 80; q <= 82; q++) {
        m = make_state(q);
        hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
        assert_int_equal(hal_wait(&f->h, q < 82 ? 2000 : 10000), q < 82 ? 0 : 1);
    }
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 82);
    assert_int_equal(counters(f).seq_lost, 30);
    assert_int_equal(counters(f).jumps, 1);
}

static void sleep_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

/* Another stream id: ignored while the current stream lives (a second publisher), followed
 * once the current one has been silent for 100 ms (a restarted simulator, seq from 0). */
static void test_second_publisher_and_restart(void **state)
{
    fixture_t *f = *state;
    hyq_state_t s;
    hyq_robot_state_t m = make_state(40);
    m.stream_id = 111;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    hyq_robot_state_t other = make_state(1);
    other.stream_id = 222;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &other);
    assert_int_equal(hal_wait(&f->h, 2000), 0);
    assert_int_equal(counters(f).foreign, 1);
    sleep_ms(120);
    other = make_state(2);
    other.stream_id = 222;
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &other);
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 2);
    assert_int_equal(counters(f).switches, 1);
    hal_event_t ev[4];
    int n = hal_events(&f->h, ev, 4);
    assert_true(n >= 1);
    assert_int_equal(ev[0].kind, HAL_EV_FAULT);
    assert_non_null(strstr(ev[0].text, "state stream restarted: seq 40 -> 2"));
    /* and the old stream, back, is now the foreign one */
    hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&f->h, 2000), 0);
    assert_int_equal(counters(f).foreign, 2);
}

static hyq_cmd_t make_cmd(int64_t seq, int64_t state_seq)
{
    hyq_cmd_t c;
    memset(&c, 0, sizeof c);
    c.seq = seq;
    c.state_seq = state_seq;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        c.mode[i] = HYQ_MODE_PD;
        c.q_des_rad[i] = 0.05 * i;
        c.qd_des_rad_s[i] = -0.5;
        c.tau_ff_nm[i] = 1.5 * i;
        c.kp_nm_rad[i] = 300.0;
        c.kd_nm_s_rad[i] = 8.0;
    }
    return c;
}

static void test_cmd_pairing(void **state)
{
    fixture_t *f = *state;
    /* Several states before a read: the newest wins; the command answers it. */
    for (int64_t seq = 20; seq <= 22; seq++) {
        hyq_robot_state_t m = make_state(seq);
        hyq_robot_state_t_publish(f->lcm, HYQ_CH_STATE, &m);
    }
    assert_int_equal(hal_wait(&f->h, 10000), 1);
    hyq_state_t s;
    assert_int_equal(hal_read(&f->h, &s), 0);
    assert_int_equal(s.seq, 22);
    assert_int_equal(counters(f).states_skipped, 2);

    hyq_cmd_t cmd = make_cmd(7, s.seq);
    assert_int_equal(hal_write(&f->h, &cmd), 0);
    while (lcm_handle_timeout(f->lcm, 0) > 0) {
    }
    assert_int_equal(f->n_cmds, 1);
    assert_int_equal(f->last_cmd.state_seq, 22);
    assert_int_equal(f->last_cmd.utime, 22000);
    assert_int_equal(f->last_cmd.seq, 7);
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        assert_int_equal(f->last_cmd.mode[i], HYQ_MODE_PD);
        assert_true(f->last_cmd.q_des_rad[i] == cmd.q_des_rad[i]);
        assert_true(f->last_cmd.qd_des_rad_s[i] == cmd.qd_des_rad_s[i]);
        assert_true(f->last_cmd.tau_ff_nm[i] == cmd.tau_ff_nm[i]);
        assert_true(f->last_cmd.kp_nm_rad[i] == cmd.kp_nm_rad[i]);
        assert_true(f->last_cmd.kd_nm_s_rad[i] == cmd.kd_nm_s_rad[i]);
    }
    assert_int_equal(counters(f).cmd_seq_mismatch, 0);

    /* A safe command answers the same state, with the next seq, everything zero. */
    assert_int_equal(hal_safe(&f->h), 0);
    while (lcm_handle_timeout(f->lcm, 0) > 0) {
    }
    assert_int_equal(f->n_cmds, 2);
    assert_int_equal(f->last_cmd.state_seq, 22);
    assert_int_equal(f->last_cmd.seq, 8);
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        assert_int_equal(f->last_cmd.mode[i], HYQ_JOINT_CMD_T_MODE_SAFE);
        assert_true(f->last_cmd.kp_nm_rad[i] == 0.0);
        assert_true(f->last_cmd.tau_ff_nm[i] == 0.0);
    }
    assert_int_equal(counters(f).cmds_sent, 2);
}

static void test_bad_cmd_refused(void **state)
{
    fixture_t *f = *state;
    hyq_cmd_t cmd = make_cmd(1, -1);
    cmd.tau_ff_nm[4] = NAN;
    assert_int_equal(hal_write(&f->h, &cmd), -EINVAL);
    cmd = make_cmd(2, -1);
    cmd.mode[0] = 7;
    assert_int_equal(hal_write(&f->h, &cmd), -EINVAL);
    assert_int_equal(hal_write(&f->h, NULL), -EINVAL);
    while (lcm_handle_timeout(f->lcm, 0) > 0) {
    }
    assert_int_equal(f->n_cmds, 0);
    assert_int_equal(counters(f).cmds_refused, 3);
    /* Before any state: nothing to read. */
    hyq_state_t s;
    assert_int_equal(hal_read(&f->h, &s), -EAGAIN);
}

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void test_wait_timeout(void **state)
{
    fixture_t *f = *state;
    int64_t t0 = mono_us();
    assert_int_equal(hal_wait(&f->h, 20000), 0);
    int64_t dt = mono_us() - t0;
    /* Not before the timeout; the upper bound is loose (no wall-clock assertions beyond sanity). */
    assert_true(dt >= 19000);
    assert_true(dt < 2000000);
    assert_int_equal(hal_wait(&f->h, 0), 0);
}

/* The in-process trial's shape: one memq:// LCM in one thread; the "simulator" answers each
 * command with the next state from inside its handler, and hal_wait drives it. */
typedef struct {
    lcm_t *lcm;
    int64_t seq;
    int64_t answered;
} fake_sim_t;

static void fake_sim_on_cmd(const lcm_recv_buf_t *rbuf, const char *channel,
                            const hyq_joint_cmd_t *msg, void *user)
{
    (void)rbuf;
    (void)channel;
    fake_sim_t *sim = user;
    if (msg->state_seq != sim->seq) {
        return; /* lockstep: only the answer to the last state steps the simulator */
    }
    sim->answered++;
    sim->seq++;
    hyq_robot_state_t m = make_state(sim->seq);
    hyq_robot_state_t_publish(sim->lcm, HYQ_CH_STATE, &m);
}

static void test_borrowed_lcm_lockstep(void **unused)
{
    (void)unused;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    hal_t h;
    assert_int_equal(hal_sim_open_shared(&h, lcm), 0);
    fake_sim_t sim = {lcm, 1, 0};
    hyq_joint_cmd_t_subscription_t *sub =
        hyq_joint_cmd_t_subscribe(lcm, HYQ_CH_CMD, fake_sim_on_cmd, &sim);
    assert_non_null(sub);
    hyq_robot_state_t m = make_state(1);
    hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
    for (int64_t k = 1; k <= 100; k++) {
        assert_int_equal(hal_wait(&h, 5000), 1);
        hyq_state_t s;
        assert_int_equal(hal_read(&h, &s), 0);
        assert_int_equal(s.seq, k);
        hyq_cmd_t cmd = make_cmd(k, s.seq);
        assert_int_equal(hal_write(&h, &cmd), 0);
    }
    /* The last command is delivered by the next handle, as the next hal_wait would. */
    while (lcm_handle_timeout(lcm, 0) > 0) {
    }
    assert_int_equal(sim.answered, 100);
    assert_int_equal(sim_counters(&h).states_skipped, 0);
    assert_int_equal(sim_counters(&h).cmds_sent, 100);
    hal_event_t ev;
    assert_int_equal(hal_events(&h, &ev, 1), 0); /* nothing dropped, nothing to say */
    hal_close(&h);
    /* Borrowed: still usable after close. */
    assert_int_equal(hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m), 0);
    hyq_joint_cmd_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
}

/* By URL the backend opens an LCM of its own, even on memq://: another memq:// LCM of this
 * process is another bus. */
static void test_url_opens_own_lcm(void **unused)
{
    (void)unused;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    hal_t h;
    h.ops = &hal_sim_ops; /* whatever it held: left closed */
    assert_int_equal(hal_sim_open_shared(&h, NULL), -EINVAL);
    assert_null(h.ops);
    assert_int_equal(hal_open(&h, "sim://memq://"), 0);
    hyq_robot_state_t m = make_state(1);
    hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
    assert_int_equal(hal_wait(&h, 2000), 0); /* not on the backend's LCM */
    hal_close(&h);
    lcm_destroy(lcm);
}

static void test_bad_urls_and_handles(void **unused)
{
    (void)unused;
    hal_t h;
    assert_int_equal(hal_open(&h, "sim://can0"), -EINVAL);
    assert_null(h.ops);
    /* refused by hyq_lcm_url before liblcm sees it (issue 13 probe 3) */
    assert_int_equal(hal_open(&h, "sim://nosuch://x"), -EINVAL);
    assert_null(h.ops);
    assert_int_equal(hal_open(&h, "sim://tcpq://127.0.0.1:1"), -EINVAL);
    assert_null(h.ops);
    assert_int_equal(hal_open(&h, "nosuch://x"), -ENOENT);
    assert_int_equal(hal_open(&h, "no-scheme"), -EINVAL);
    hal_t closed = {NULL, NULL};
    hal_stats_t st;
    hal_event_t ev;
    assert_int_equal(hal_stats(&closed, &st), -ENOSYS);
    assert_int_equal(hal_events(&closed, &ev, 1), -ENOSYS);
    assert_int_equal(hal_wait(&closed, 0), -ENOSYS);
    hal_sim_counters_t n;
    assert_int_equal(hal_sim_counters(&closed, &n), -EINVAL);
    /* The LCM a HAL URL names, without opening anything: the sim backend's carries its traffic,
     * the joint bus's only the bus statistics; a bad LCM URL says why. */
    hal_lcm_info_t li;
    assert_int_equal(hal_lcm_url("sim://", &li), 0);
    assert_string_equal(li.url, HYQ_LCM_DEFAULT_URL);
    assert_int_equal(li.carries_io, 1);
    assert_int_equal(hal_lcm_url("sim://memq://", &li), 0);
    assert_string_equal(li.url, "memq://");
    assert_int_equal(hal_lcm_url("sim://can0", &li), -EINVAL);
    assert_non_null(strstr(li.why, "can0"));
    assert_int_equal(hal_lcm_url("sim://tcpq://127.0.0.1:1", &li), -EINVAL);
    assert_non_null(strstr(li.why, "scheme 'tcpq://' is not supported"));
    assert_int_equal(hal_lcm_url("socketcan://vcan0?lcm=memq://", &li), 0);
    assert_string_equal(li.url, "memq://");
    assert_int_equal(li.carries_io, 0);
    assert_int_equal(hal_lcm_url("socketcan://vcan0?lcm=none", &li), -ENOENT);
    assert_int_equal(hal_lcm_url("socketcan://vcan0", &li), 0);
    assert_string_equal(li.url, HYQ_LCM_DEFAULT_URL);
    assert_int_equal(hal_lcm_url("nosuch://x", &li), -ENOENT);
    assert_int_equal(hal_lcm_url("sim://", NULL), -EINVAL);
    /* Shown counters: more than HAL_STATS_MAX are ignored. */
    memset(&st, 0, sizeof st);
    for (int i = 0; i < HAL_STATS_MAX + 3; i++) {
        hal_stats_show(&st, i == 0 ? "first" : "other", i);
    }
    assert_int_equal(st.n, HAL_STATS_MAX);
    assert_string_equal(st.shown[0].name, "first");
    assert_int_equal(st.shown[HAL_STATS_MAX - 1].value, HAL_STATS_MAX - 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_state_conversion, setup, teardown),
        cmocka_unit_test_setup_teardown(test_malformed_dropped, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cmd_pairing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bad_cmd_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_wait_timeout, setup, teardown),
        cmocka_unit_test(test_borrowed_lcm_lockstep),
        cmocka_unit_test(test_url_opens_own_lcm),
        cmocka_unit_test(test_bad_urls_and_handles),
        cmocka_unit_test_setup_teardown(test_resend_and_conflict, setup, teardown),
        cmocka_unit_test_setup_teardown(test_forged_jump_and_gaps, setup, teardown),
        cmocka_unit_test_setup_teardown(test_one_datagram_ahead, setup, teardown),
        cmocka_unit_test_setup_teardown(test_second_publisher_and_restart, setup, teardown),
    };
    return cmocka_run_group_tests_name("hal_sim", tests, NULL, NULL);
}
