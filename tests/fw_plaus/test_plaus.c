/* plaus_: each implausible value is named and dropped, persistent faults (frozen board, frozen
 * IMU, a run of drops) are faults, and a real-looking stream passes untouched. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/plaus.h"

typedef struct {
    plaus_config_t cfg;
    plaus_t s;
    hyq_state_t st;
    double cmd[HYQ_N_JOINTS];
    plaus_out_t out;
    uint64_t rng;
} fx_t;

/* Deterministic noise in [-1, 1]. */
static double noise(fx_t *f)
{
    f->rng = f->rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(f->rng >> 11) / (double)(1ull << 52) * 2.0 - 1.0;
}

static void fx_init(fx_t *f)
{
    memset(f, 0, sizeof *f);
    plaus_default_config(&f->cfg);
    plaus_init(&f->s);
    f->rng = 42;
    f->st.t_us = 1000000;
    f->st.seq = 10;
    f->st.imu_quat_wxyz[0] = 1.0;
    f->st.imu_acc_m_s2[2] = 9.81;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        f->st.q_rad[j] = hyq_stand_pose_rad(j);
    }
}

/* A trotting-like sample: joints swing at 2 Hz with consistent q and qd, sensor noise. */
static void fx_advance(fx_t *f)
{
    double t = (double)f->st.t_us * 1e-6 + 0.001;
    f->st.t_us += 1000;
    f->st.seq += 1;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double w = 2.0 * M_PI * 2.0;
        f->st.q_rad[j] = hyq_stand_pose_rad(j) + 0.2 * sin(w * t + j) + 1e-4 * noise(f);
        f->st.qd_rad_s[j] = 0.2 * w * cos(w * t + j) + 5e-3 * noise(f);
        f->st.tau_nm[j] = 30.0 * sin(w * t + j) + 0.5 * noise(f);
        f->cmd[j] = f->st.tau_nm[j];
    }
    double a = 0.05 * sin(2.0 * M_PI * t); /* roll, rate as the gyro says */
    f->st.imu_quat_wxyz[0] = cos(0.5 * a);
    f->st.imu_quat_wxyz[1] = sin(0.5 * a);
    f->st.imu_gyro_rad_s[0] = 0.05 * 2.0 * M_PI * cos(2.0 * M_PI * t) + 5e-3 * noise(f);
}

static uint32_t fx_step(fx_t *f)
{
    plaus_in_t in = {&f->st, f->cmd};
    return plaus_step(&f->s, &f->cfg, &in, &f->out);
}

static void test_config(void **state)
{
    (void)state;
    plaus_config_t c;
    plaus_default_config(&c);
    char err[80];
    assert_int_equal(plaus_check_config(&c, err, sizeof err), 0);
    c.qd_max_rad_s = NAN;
    assert_int_equal(plaus_check_config(&c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "plaus.qd_max_rad_s"));
    plaus_default_config(&c);
    c.stuck_ticks = 1;
    assert_int_equal(plaus_check_config(&c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "plaus.stuck_ticks"));
    assert_int_equal(plaus_check_config(NULL, err, sizeof err), -EINVAL);
}

/* 10 s of a plausible stream: nothing flagged. */
static void test_plausible_stream_passes(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    for (int k = 0; k < 10000; k++) {
        fx_advance(&f);
        assert_int_equal(fx_step(&f), 0);
        assert_false(f.out.drop || f.out.fault);
    }
    assert_int_equal(f.s.n_dropped, 0);
}

static void test_ranges_named_and_dropped(void **state)
{
    (void)state;
    struct {
        int what; /* 0 q, 1 qd, 2 tau */
        int joint;
        double value;
        uint32_t reason;
    } cases[] = {
        {0, 5, 3.0, PLAUS_R_Q_RANGE},      {0, 2, -1e300, PLAUS_R_Q_RANGE},
        {1, 7, 1e300, PLAUS_R_QD_RANGE},   {1, 0, -31.0, PLAUS_R_QD_RANGE},
        {2, 11, 1e300, PLAUS_R_TAU_RANGE}, {2, 3, 401.0, PLAUS_R_TAU_RANGE},
    };
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        fx_t f;
        fx_init(&f);
        fx_advance(&f);
        assert_int_equal(fx_step(&f), 0);
        fx_advance(&f);
        double *v = cases[i].what == 0   ? f.st.q_rad
                    : cases[i].what == 1 ? f.st.qd_rad_s
                                         : f.st.tau_nm;
        v[cases[i].joint] = cases[i].value;
        assert_int_equal(fx_step(&f) & cases[i].reason, cases[i].reason);
        assert_true(f.out.drop);
        assert_false(f.out.fault);
        assert_int_equal(f.out.joint, cases[i].joint);
    }
    /* The margin: the URDF range end + 0.19 rad passes (no jump check on the first sample). */
    fx_t f;
    fx_init(&f);
    f.st.q_rad[4] = hyq_joint_range(4).upper_rad + 0.19;
    assert_int_equal(fx_step(&f), 0);
}

static void test_imu_ranges(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    for (int i = 0; i < 4; i++) {
        f.st.imu_quat_wxyz[i] *= 1.09; /* the probe's forged quaternion */
    }
    assert_int_equal(fx_step(&f), PLAUS_R_QUAT);
    assert_int_equal(f.out.joint, -1);
    fx_init(&f);
    f.st.imu_quat_wxyz[0] = 1.01; /* inside the tolerance */
    assert_int_equal(fx_step(&f), 0);
    fx_init(&f);
    f.st.imu_gyro_rad_s[2] = 40.0;
    assert_int_equal(fx_step(&f), PLAUS_R_IMU_RANGE);
    fx_init(&f);
    f.st.imu_acc_m_s2[0] = 200.0;
    assert_int_equal(fx_step(&f), PLAUS_R_IMU_RANGE);
}

/* A joint that moves 0.1 rad in 1 ms while reporting 0 rad/s is dropped; the next sample is
 * judged against the last accepted one, so the stream resumes. */
static void test_position_velocity_jump(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    for (int k = 0; k < 10; k++) {
        fx_advance(&f);
        assert_int_equal(fx_step(&f), 0);
    }
    fx_advance(&f);
    f.st.q_rad[8] += 0.1;
    assert_int_equal(fx_step(&f), PLAUS_R_Q_JUMP);
    assert_int_equal(f.out.joint, 8);
    assert_true(f.out.drop);
    fx_advance(&f);
    assert_int_equal(fx_step(&f), 0);
    /* 0.02 rad off the velocity's prediction: inside q_jump_rad */
    fx_advance(&f);
    f.st.q_rad[1] += 0.02;
    assert_int_equal(fx_step(&f), 0);
}

static void test_imu_jump(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    fx_advance(&f);
    assert_int_equal(fx_step(&f), 0);
    /* 0.2 rad of yaw in one period with a gyro saying almost nothing */
    fx_advance(&f);
    double w = f.st.imu_quat_wxyz[0], x = f.st.imu_quat_wxyz[1];
    double c = cos(0.1), s = sin(0.1); /* q * (cos 0.1, 0, 0, sin 0.1) */
    f.st.imu_quat_wxyz[0] = w * c;
    f.st.imu_quat_wxyz[1] = x * c;
    f.st.imu_quat_wxyz[2] = x * s;
    f.st.imu_quat_wxyz[3] = w * s;
    assert_int_equal(fx_step(&f), PLAUS_R_IMU_JUMP);
    /* the same turn is fine if the gyro saw 200 rad/s... which is out of range instead */
    f.st.imu_gyro_rad_s[2] = 200.0;
    assert_int_equal(fx_step(&f), PLAUS_R_IMU_RANGE);
}

static void test_drops_in_a_row_are_a_fault(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    for (int k = 1; k <= f.cfg.drop_max; k++) {
        fx_advance(&f);
        f.st.tau_nm[0] = 1e6;
        uint32_t r = fx_step(&f);
        assert_true(f.out.drop);
        assert_int_equal(f.out.fault, k == f.cfg.drop_max);
        assert_int_equal((r & PLAUS_R_DROPS) != 0, k == f.cfg.drop_max);
    }
    assert_string_equal(plaus_reason_text(PLAUS_R_DROPS), "too many implausible samples in a row");
}

/* The probe: a board answering q 0.6, qd 0 (frozen) with valid seq while its commands move. */
static void test_frozen_joint(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    fx_advance(&f);
    assert_int_equal(fx_step(&f), 0);
    int first = -1;
    for (int k = 1; k <= 200 && first < 0; k++) {
        fx_advance(&f);
        f.st.q_rad[4] = 0.6;
        f.st.qd_rad_s[4] = 0.0;
        f.st.tau_nm[4] = 0.0;
        uint32_t r = fx_step(&f);
        if (r) {
            assert_int_equal(r, PLAUS_R_JOINT_STUCK);
            assert_true(f.out.fault);
            assert_false(f.out.drop);
            assert_int_equal(f.out.joint, 4);
            first = k;
        }
    }
    /* the first frozen sample and stuck_ticks - 1 repeats */
    assert_int_equal(first, f.cfg.stuck_ticks);

    /* Frozen values with a steady command (a joint at rest, a still robot): no fault. */
    fx_init(&f);
    for (int k = 0; k < 500; k++) {
        f.st.t_us += 1000;
        f.st.seq++;
        assert_int_equal(fx_step(&f), 0);
    }
}

static void test_frozen_imu(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    fx_advance(&f);
    assert_int_equal(fx_step(&f), 0);
    double q0[4], g0[3];
    memcpy(q0, f.st.imu_quat_wxyz, sizeof q0);
    memcpy(g0, f.st.imu_gyro_rad_s, sizeof g0);
    int first = -1;
    for (int k = 1; k <= 200 && first < 0; k++) {
        fx_advance(&f); /* the legs move on */
        memcpy(f.st.imu_quat_wxyz, q0, sizeof q0);
        memcpy(f.st.imu_gyro_rad_s, g0, sizeof g0);
        uint32_t r = fx_step(&f);
        if (r) {
            assert_int_equal(r, PLAUS_R_IMU_STUCK);
            assert_true(f.out.fault);
            first = k;
        }
    }
    assert_int_equal(first, f.cfg.stuck_ticks - 1); /* the repeats of the held sample */
}

/* The same sample again (no news this period) is neither a jump nor a freeze. */
static void test_repeated_sample_is_no_evidence(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    fx_advance(&f);
    assert_int_equal(fx_step(&f), 0);
    for (int k = 0; k < 500; k++) {
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            f.cmd[j] = 50.0 * sin(0.1 * k);
        }
        assert_int_equal(fx_step(&f), 0);
    }
    assert_int_equal(f.s.same_n[0], 0);
}

static void test_reset_and_null(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    fx_advance(&f);
    fx_step(&f);
    fx_advance(&f);
    f.st.q_rad[0] = 10.0;
    fx_step(&f);
    assert_int_equal(f.s.n_dropped, 1);
    plaus_reset(&f.s);
    assert_false(f.s.have_prev);
    assert_int_equal(f.s.n_dropped, 1);
    /* after a reset a far-away sample is a first sample again: no jump check */
    fx_advance(&f);
    f.st.q_rad[0] = hyq_stand_pose_rad(0) + 0.3;
    assert_int_equal(fx_step(&f), 0);
    plaus_out_t out;
    assert_int_equal(plaus_step(&f.s, &f.cfg, NULL, &out), PLAUS_R_QUAT);
    assert_true(out.fault && out.drop);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_plausible_stream_passes),
        cmocka_unit_test(test_ranges_named_and_dropped),
        cmocka_unit_test(test_imu_ranges),
        cmocka_unit_test(test_position_velocity_jump),
        cmocka_unit_test(test_imu_jump),
        cmocka_unit_test(test_drops_in_a_row_are_a_fault),
        cmocka_unit_test(test_frozen_joint),
        cmocka_unit_test(test_frozen_imu),
        cmocka_unit_test(test_repeated_sample_is_no_evidence),
        cmocka_unit_test(test_reset_and_null),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
