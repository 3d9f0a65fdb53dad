/* ctl_ against hostile and absurd states (issue 13): finite but impossible values are dropped
 * or faulted before a command is computed from them, a frozen board is a fault, and a fuzz of
 * random and structured samples (extreme times and sequence numbers, NaN, huge values, forged
 * quaternions) never yields a non-finite command, a torque beyond the valves' limit, or
 * undefined behaviour (this runs under ASan+UBSan in make test). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/ctl.h"
#include "firmware/kin.h"
#include "tests/common/stand.h"

/* sensor noise for stand_state, deterministic */
static uint64_t nx = 88172645463325252ull;

static ctl_t ctl; /* large */

static void init_trot(void)
{
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    char err[128];
    assert_int_equal(ctl_init(&ctl, &cfg, err, sizeof err), 0);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&ctl, &start, err, sizeof err), 0);
}

static void assert_cmd_sane(const hyq_cmd_t *c)
{
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_true(c->mode[j] == HYQ_MODE_SAFE || c->mode[j] == HYQ_MODE_TORQUE);
        assert_true(isfinite(c->tau_ff_nm[j]) && fabs(c->tau_ff_nm[j]) <= HYQ_TORQUE_LIMIT_NM);
        assert_true(isfinite(c->q_des_rad[j]) && isfinite(c->qd_des_rad_s[j]));
        assert_true(isfinite(c->kp_nm_rad[j]) && isfinite(c->kd_nm_s_rad[j]));
    }
}

static int all_safe(const hyq_cmd_t *c)
{
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        if (c->mode[j] != HYQ_MODE_SAFE) {
            return 0;
        }
    }
    return 1;
}

static int has_event(const ctl_events_t *ev, int kind, const char *text)
{
    for (int i = 0; i < ev->n; i++) {
        if (ev->ev[i].kind == kind && (!text || strstr(ev->ev[i].text, text))) {
            return 1;
        }
    }
    return 0;
}

/* The probe of the issue: one absurd sample (q or qd 1e300, tau 1e300, a quaternion x1.09,
 * q 3 rad) used to give one +-150 N m command on all joints. Now it is dropped: the command of
 * that tick is computed from the last good sample, equal to the one before, and said. */
static void test_absurd_sample_dropped(void **st)
{
    (void)st;
    struct {
        int what, joint;
        double v;
        const char *why;
    } cases[] = {
        {0, 4, 1e300, "joint angle out of range"},  {1, 7, -1e300, "joint velocity out of range"},
        {2, 0, 1e300, "joint torque out of range"}, {3, -1, 1.09, "IMU quaternion not unit"},
        {0, 2, 3.0, "joint angle out of range"},
    };
    for (unsigned k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        init_trot();
        hyq_state_t s;
        hyq_cmd_t cmd, prev;
        ctl_events_t ev;
        int64_t seq = 1;
        for (; seq < 400; seq++) { /* stand and start */
            stand_state(&s, seq, &nx);
            ctl_step(&ctl, &s, &prev, NULL, &ev, 0.001);
        }
        stand_state(&s, seq++, &nx);
        double *f = cases[k].what == 0   ? s.q_rad
                    : cases[k].what == 1 ? s.qd_rad_s
                    : cases[k].what == 2 ? s.tau_nm
                                         : s.imu_quat_wxyz;
        if (cases[k].what == 3) {
            for (int i = 0; i < 4; i++) {
                f[i] *= cases[k].v;
            }
        } else {
            f[cases[k].joint] = cases[k].v;
        }
        ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
        assert_cmd_sane(&cmd);
        assert_false(all_safe(&cmd)); /* one bad sample does not drop the robot */
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            assert_true(fabs(cmd.tau_ff_nm[j] - prev.tau_ff_nm[j]) < 20.0);
        }
        assert_true(has_event(&ev, CTL_EV_FAULT, cases[k].why));
        /* a run of them: safe, the reason named */
        int safe_at = -1;
        for (int i = 0; i < 100 && safe_at < 0; i++) {
            ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
            s.seq++;
            s.t_us += 1000;
            assert_cmd_sane(&cmd);
            if (all_safe(&cmd)) {
                safe_at = i;
                assert_true(has_event(&ev, CTL_EV_SAFE_STATE, NULL));
            }
        }
        assert_true(safe_at >= 0 && safe_at < 60); /* drop_max 20, stale timeout 50 */
    }
}

/* A board that answers frozen values with a valid seq while its command moves: a fault. */
static void test_frozen_board_faulted(void **st)
{
    (void)st;
    init_trot();
    hyq_state_t s;
    hyq_cmd_t cmd;
    ctl_events_t ev;
    int64_t seq = 1;
    int safe_at = -1;
    for (; seq < 3000 && safe_at < 0; seq++) {
        stand_state(&s, seq, &nx);
        /* a real robot trots: the legs move (a small swing in every joint) */
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            double w = 2.0 * M_PI * 1.7, t = (double)seq * 1e-3;
            s.q_rad[j] += 0.05 * sin(w * t + j);
            s.qd_rad_s[j] = 0.05 * w * cos(w * t + j);
        }
        if (seq >= 1500) { /* joint 4 frozen at 0.6 rad */
            s.q_rad[4] = 0.6;
            s.qd_rad_s[4] = 0.0;
            s.tau_nm[4] = 0.0;
        }
        ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
        assert_cmd_sane(&cmd);
        if (all_safe(&cmd)) {
            safe_at = (int)seq;
            assert_true(has_event(&ev, CTL_EV_SAFE_STATE, "joint values frozen (lf_kfe)") ||
                        has_event(&ev, CTL_EV_SAFE_STATE, "implausible"));
        }
    }
    /* the freeze's first sample is a jump (dropped), then stuck_ticks (50) of repeats */
    assert_true(safe_at >= 1500 && safe_at < 1500 + 100);
}

/* Commands without effect (issue 27: hyq-sim ignored every command after a forged one and the
 * robot collapsed while ctl trotted on): the states say the knees fold by 0.8 rad over 2 s from
 * t = 1 s, whatever is commanded. effect_ sends ctl to the safe state, naming why; with
 * effect.enable 0 it trots on to the end. */
static int collapse_run(int enable, int *safe_at)
{
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    cfg.effect.enable = enable;
    char err[128];
    assert_int_equal(ctl_init(&ctl, &cfg, err, sizeof err), 0);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&ctl, &start, err, sizeof err), 0);
    hyq_state_t s;
    hyq_cmd_t cmd;
    ctl_events_t ev;
    *safe_at = -1;
    int said = 0;
    for (int64_t seq = 1; seq < 6000 && *safe_at < 0; seq++) {
        stand_state(&s, seq, &nx);
        double t = (double)seq * 1e-3, f = t < 1.0 ? 0.0 : t > 3.0 ? 1.0 : (t - 1.0) / 2.0;
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            int k = 3 * l + 2;
            double dir = s.q_rad[k] < 0.0 ? -1.0 : 1.0;
            s.q_rad[k] += dir * 0.8 * f;
            s.qd_rad_s[k] += f > 0.0 && f < 1.0 ? dir * 0.4 : 0.0;
        }
        ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
        assert_cmd_sane(&cmd);
        if (all_safe(&cmd)) {
            *safe_at = (int)seq;
            said = has_event(&ev, CTL_EV_SAFE_STATE, "commands without effect");
        }
    }
    return said;
}

static void test_commands_without_effect(void **st)
{
    (void)st;
    int safe_at;
    assert_true(collapse_run(1, &safe_at));
    assert_true(safe_at > 1000 && safe_at < 4500);
    assert_false(collapse_run(0, &safe_at));
    assert_int_equal(safe_at, -1);
}

/* The probe: utime INT64_MIN / INT64_MAX with a large seq, repeated (the old clock overflowed:
 * signed overflow, which the sanitizer build aborts on). */
static void test_time_extremes(void **st)
{
    (void)st;
    init_trot();
    hyq_state_t s;
    hyq_cmd_t cmd;
    ctl_events_t ev;
    for (int64_t seq = 1; seq < 300; seq++) {
        stand_state(&s, seq, &nx);
        ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
    }
    const int64_t t[] = {INT64_MAX, INT64_MAX, INT64_MIN, INT64_MIN, INT64_MAX - 1, 0};
    const int64_t q[] = {INT64_MAX, INT64_MAX, INT64_MIN, INT64_MAX / 2, 5, INT64_MIN};
    for (unsigned i = 0; i < sizeof t / sizeof t[0]; i++) {
        for (int rep = 0; rep < 3; rep++) {
            stand_state(&s, 300, &nx);
            s.t_us = t[i];
            s.seq = q[i];
            ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.5);
            assert_cmd_sane(&cmd);
        }
    }
    assert_true(all_safe(&cmd)); /* time went back and jumped: stale, safe */
}

/* The probe: a flood of refused gait commands (each one an event) filled the tick's 16 event
 * slots, and the SAFE_STATE event of that tick was lost. Slots are kept for it now. */
static void test_safe_state_event_never_crowded_out(void **st)
{
    (void)st;
    init_trot();
    hyq_state_t s;
    hyq_cmd_t cmd;
    ctl_events_t ev;
    for (int64_t seq = 1; seq < 300; seq++) {
        stand_state(&s, seq, &nx);
        ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
    }
    char err[128];
    ctl_gait_cmd_t bad = {.set_mask = CTL_SET_SPEED, .speed_m_s = 5.0};
    for (int i = 0; i < 100; i++) {
        assert_int_equal(ctl_gait_command(&ctl, &bad, err, sizeof err), -EINVAL);
    }
    stand_state(&s, 300, &nx);
    s.fault_mask = 1u << 7; /* a board reports a fault */
    ctl_step(&ctl, &s, &cmd, NULL, &ev, 0.001);
    assert_true(all_safe(&cmd));
    assert_true(has_event(&ev, CTL_EV_SAFE_STATE, "joint fault"));
    assert_true(ev.dropped > 0); /* the refusals beyond the slots, counted */
    assert_true(ev.n <= CTL_MAX_EVENTS);
}

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}
static double rnd_double(void)
{
    static const double special[] = {0.0, -0.0, 1e300,  -1e300, INFINITY, -INFINITY, NAN,
                                     3.0, -3.0, 1e-300, 150.0,  1e6,      DBL_MAX,   -DBL_MAX};
    uint64_t r = rnd();
    if (r % 4 == 0) {
        return special[(r >> 8) % (sizeof special / sizeof special[0])];
    }
    return ((double)(r >> 11) / (double)(1ull << 53) - 0.5) * 4.0;
}
static int64_t rnd_i64(int64_t near)
{
    static const int64_t special[] = {0, 1, -1, INT64_MIN, INT64_MAX, INT64_MAX - 1, INT64_MIN + 1};
    uint64_t r = rnd();
    switch (r % 5) {
    case 0: return special[(r >> 8) % (sizeof special / sizeof special[0])];
    case 1: return (int64_t)rnd();
    default: return near + (int64_t)((r >> 8) % 5) - 1; /* near the last: back, same, ahead */
    }
}

/* 200 000 ticks: stretches of a good standing state with random corruptions, extreme time and
 * sequence numbers, random bytes; commands always sane, no UB (the sanitizers abort on one). */
static void test_fuzz_ctl_step(void **st)
{
    (void)st;
    init_trot();
    hyq_state_t s, good;
    hyq_cmd_t cmd;
    ctl_status_t status;
    ctl_events_t ev;
    int64_t seq = 1;
    long safe_ticks = 0;
    for (long k = 0; k < 200000; k++) {
        stand_state(&good, seq++, &nx);
        s = good;
        uint64_t r = rnd();
        switch (r % 8) {
        case 0: { /* one field of the arrays */
            double *fields[] = {s.q_rad, s.qd_rad_s, s.tau_nm};
            fields[(r >> 8) % 3][(r >> 16) % 12] = rnd_double();
            break;
        }
        case 1:
            for (int i = 0; i < 4; i++) {
                s.imu_quat_wxyz[i] = rnd_double();
            }
            s.imu_gyro_rad_s[(r >> 8) % 3] = rnd_double();
            break;
        case 2:
            s.t_us = rnd_i64(good.t_us);
            s.seq = rnd_i64(good.seq);
            break;
        case 3: /* random bytes */
            for (size_t i = 0; i < sizeof s; i++) {
                ((uint8_t *)&s)[i] = (uint8_t)rnd();
            }
            break;
        case 4: s.fault_mask = (uint32_t)rnd(); break;
        default: break; /* good */
        }
        ctl_step(&ctl, (r >> 60) == 0 ? NULL : &s, &cmd, &status, &ev,
                 (r >> 50) % 64 == 0 ? rnd_double() : 0.001);
        assert_cmd_sane(&cmd);
        safe_ticks += all_safe(&cmd);
        if (k % 5000 == 4999) { /* stop (leaves safe) and start again now and then */
            char err[128];
            ctl_gait_cmd_t stop = {.action = CTL_ACTION_STOP}, start = {.action = CTL_ACTION_START};
            ctl_gait_command(&ctl, &stop, err, sizeof err);
            stand_state(&good, seq++, &nx);
            ctl_step(&ctl, &good, &cmd, NULL, &ev, 0.001);
            ctl_gait_command(&ctl, &start, err, sizeof err);
        }
    }
    assert_true(safe_ticks > 0); /* the corruptions did reach the safety */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_absurd_sample_dropped),
        cmocka_unit_test(test_frozen_board_faulted),
        cmocka_unit_test(test_commands_without_effect),
        cmocka_unit_test(test_time_extremes),
        cmocka_unit_test(test_safe_state_event_never_crowded_out),
        cmocka_unit_test(test_fuzz_ctl_step),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
