/* jctl_: PD + feed-forward, saturation, limit zones, desired-velocity filter, and the safe
 * state at every boundary (NaN/inf anywhere, stale, seq gap, timeout, fault, latch). */
#include <errno.h>
#include <float.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/jctl.h"
#include "tests/fw_kin/test_util.h"

#define T0_US 1000000

typedef struct {
    jctl_config_t cfg;
    jctl_t s;
    hyq_state_t st;
    jctl_ref_t ref;
    hyq_cmd_t cmd;
} fx_t;

static void fx_init(fx_t *f)
{
    memset(f, 0, sizeof *f);
    jctl_default_config(&f->cfg);
    jctl_init(&f->s);
    f->st.t_us = T0_US;
    f->st.seq = 100;
    f->st.imu_quat_wxyz[0] = 1.0;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        f->st.q_rad[i] = hyq_stand_pose_rad(i);
        f->ref.q_des_rad[i] = hyq_stand_pose_rad(i);
    }
}

/* next sample, one period later */
static uint32_t fx_step(fx_t *f)
{
    uint32_t r = jctl_step(&f->s, &f->cfg, &f->st, &f->ref, f->st.t_us, &f->cmd);
    f->st.t_us += 1000;
    f->st.seq += 1;
    return r;
}

static void assert_safe_cmd(const fx_t *f)
{
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        assert_int_equal(f->cmd.mode[i], HYQ_MODE_SAFE);
        assert_true(f->cmd.tau_ff_nm[i] == 0.0 && f->cmd.kp_nm_rad[i] == 0.0);
        assert_true(f->cmd.q_des_rad[i] == 0.0 && f->cmd.qd_des_rad_s[i] == 0.0);
        assert_true(f->cmd.kd_nm_s_rad[i] == f->cfg.safe_kd_nm_s_rad ||
                    (!isfinite(f->cfg.safe_kd_nm_s_rad) && f->cmd.kd_nm_s_rad[i] == 10.0));
    }
}

static void test_pd_law(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    f.cfg.qd_filter_s = 0.0;
    uint64_t s = 1;
    for (int n = 0; n < 200; n++) {
        double expect[HYQ_N_JOINTS];
        for (int k = 0; k < 3; k++) { /* gains per joint kind */
            f.cfg.kp_nm_rad[k] = tu_uniform(&s, 0, 800);
            f.cfg.kd_nm_s_rad[k] = tu_uniform(&s, 0, 20);
        }
        for (int i = 0; i < HYQ_N_JOINTS; i++) {
            hyq_range_t r = hyq_joint_range(i);
            /* inside the range, outside the zones */
            f.st.q_rad[i] = tu_uniform(&s, r.lower_rad + 0.06, r.upper_rad - 0.06);
            f.ref.q_des_rad[i] = tu_uniform(&s, r.lower_rad + 0.06, r.upper_rad - 0.06);
            f.st.qd_rad_s[i] = tu_uniform(&s, -3, 3);
            f.ref.qd_des_rad_s[i] = tu_uniform(&s, -3, 3);
            f.ref.tau_ff_nm[i] = tu_uniform(&s, -60, 60);
            expect[i] = f.ref.tau_ff_nm[i] +
                        f.cfg.kp_nm_rad[i % 3] * (f.ref.q_des_rad[i] - f.st.q_rad[i]) +
                        f.cfg.kd_nm_s_rad[i % 3] * (f.ref.qd_des_rad_s[i] - f.st.qd_rad_s[i]);
            expect[i] = fmax(-150.0, fmin(150.0, expect[i]));
        }
        int64_t seq = f.st.seq;
        assert_int_equal(fx_step(&f), 0);
        assert_int_equal(f.cmd.state_seq, seq);
        assert_int_equal(f.cmd.seq, n + 1);
        for (int i = 0; i < HYQ_N_JOINTS; i++) {
            assert_int_equal(f.cmd.mode[i], HYQ_MODE_TORQUE);
            assert_true(fabs(f.cmd.tau_ff_nm[i] - expect[i]) < 1e-9);
            assert_true(f.cmd.kp_nm_rad[i] == 0.0 && f.cmd.kd_nm_s_rad[i] == 0.0);
        }
    }
}

static void test_saturation(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    f.cfg.tau_max_nm = 120.0;
    f.ref.tau_ff_nm[0] = 120.0;        /* exactly at the limit: passes */
    f.ref.tau_ff_nm[1] = 120.0 + 1e-9; /* just above: clipped */
    f.ref.tau_ff_nm[2] = -1e6;
    f.ref.tau_ff_nm[3] = 119.999;
    assert_int_equal(fx_step(&f), 0);
    assert_true(f.cmd.tau_ff_nm[0] == 120.0);
    assert_true(f.cmd.tau_ff_nm[1] == 120.0);
    assert_true(f.cmd.tau_ff_nm[2] == -120.0);
    assert_true(fabs(f.cmd.tau_ff_nm[3] - 119.999) < 1e-12);
    assert_int_equal(f.s.sat_mask, (1u << 1) | (1u << 2));
    /* the config cannot exceed the URDF effort limit */
    f.cfg.tau_max_nm = HYQ_TORQUE_LIMIT_NM + 1e-9;
    assert_int_equal(fx_step(&f), JCTL_R_CONFIG);
}

static void test_limit_zones(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    f.cfg.qd_filter_s = 0.0;
    f.cfg.limit_margin_rad = 0.05; /* zones of 0.05 rad (the default is 0: none) */
    const int j = HYQ_LF * 3 + HYQ_KFE;
    hyq_range_t r = hyq_joint_range(j);
    double m = f.cfg.limit_margin_rad, k = f.cfg.limit_k_nm_rad, kp = f.cfg.kp_nm_rad[j % 3];
    double hi = r.upper_rad - m, lo = r.lower_rad + m;

    /* at the zone edge nothing changes: PD pushing up */
    f.st.q_rad[j] = hi;
    f.ref.q_des_rad[j] = hi;
    f.ref.tau_ff_nm[j] = 30.0;
    assert_int_equal(fx_step(&f), 0);
    assert_true(fabs(f.cmd.tau_ff_nm[j] - 30.0) < 1e-12);
    assert_int_equal(f.s.limit_mask, 0u);

    /* 0.02 rad into the upper zone, everything pushing further in: only the spring remains */
    f.st.q_rad[j] = hi + 0.02;
    f.ref.q_des_rad[j] = r.upper_rad + 0.5; /* clamped to the zone edge */
    assert_int_equal(fx_step(&f), 0);
    assert_true(fabs(f.cmd.q_des_rad[j] - hi) < 1e-15);
    assert_true(fabs(f.cmd.tau_ff_nm[j] - (-k * 0.02)) < 1e-9);
    assert_int_equal(f.s.limit_mask, 1u << j);

    /* in the zone, a command pulling out is kept and the spring adds to it */
    f.ref.tau_ff_nm[j] = -10.0;
    f.ref.q_des_rad[j] = hi - 0.1;
    assert_int_equal(fx_step(&f), 0);
    double pd = -10.0 + kp * (hi - 0.1 - (hi + 0.02));
    assert_true(fabs(f.cmd.tau_ff_nm[j] - fmax(-150.0, pd - k * 0.02)) < 1e-9);

    /* lower zone, mirrored; a desired velocity out of the range is dropped when clamped */
    f.st.q_rad[j] = lo - 0.01;
    f.ref.q_des_rad[j] = r.lower_rad - 1.0;
    f.ref.qd_des_rad_s[j] = -2.0;
    f.ref.tau_ff_nm[j] = -50.0;
    assert_int_equal(fx_step(&f), 0);
    assert_true(fabs(f.cmd.q_des_rad[j] - lo) < 1e-15);
    assert_true(fabs(f.cmd.tau_ff_nm[j] - k * 0.01) < 1e-9);

    /* beyond the hard limit the spring keeps growing, up to saturation */
    f.st.q_rad[j] = r.lower_rad - 0.5;
    assert_int_equal(fx_step(&f), 0);
    assert_true(f.cmd.tau_ff_nm[j] == 150.0);
}

static void test_velocity_filter(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    for (int k = 0; k < 3; k++) {
        f.cfg.kd_nm_s_rad[k] = 10.0; /* below the saturation at the velocity limit */
    }
    double tf = f.cfg.qd_filter_s;
    /* first sample: the filter starts at the reference */
    f.ref.qd_des_rad_s[5] = 0.0;
    assert_int_equal(fx_step(&f), 0);
    /* step of 2 rad/s, then 10 periods at 1 ms: y_n = 2 (1 - (1 - a)^n), a = dt / (tf + dt) */
    f.ref.qd_des_rad_s[5] = 2.0;
    double a = 0.001 / (tf + 0.001);
    for (int n = 1; n <= 10; n++) {
        assert_int_equal(fx_step(&f), 0);
        double y = 2.0 * (1.0 - pow(1.0 - a, n));
        assert_true(fabs(f.cmd.qd_des_rad_s[5] - y) < 1e-12);
        /* the kd term uses the filtered value */
        double expect = f.cfg.kd_nm_s_rad[5 % 3] * y;
        assert_true(fabs(f.cmd.tau_ff_nm[5] - expect) < 1e-9);
    }
    /* a 2 ms period gives the larger gain of the real spacing */
    double prev = f.cmd.qd_des_rad_s[5];
    f.st.t_us += 1000;
    f.st.seq += 1;
    assert_int_equal(fx_step(&f), 0);
    double a2 = 0.002 / (tf + 0.002);
    assert_true(fabs(f.cmd.qd_des_rad_s[5] - (prev + a2 * (2.0 - prev))) < 1e-12);
    /* filter off: pass-through */
    f.cfg.qd_filter_s = 0.0;
    f.ref.qd_des_rad_s[5] = -1.0;
    assert_int_equal(fx_step(&f), 0);
    assert_true(f.cmd.qd_des_rad_s[5] == -1.0);
    /* held at the velocity limit: exactly at it passes, beyond is clipped */
    f.ref.qd_des_rad_s[5] = HYQ_VELOCITY_LIMIT_RAD_S;
    f.ref.qd_des_rad_s[6] = -50.0;
    assert_int_equal(fx_step(&f), 0);
    assert_true(f.cmd.qd_des_rad_s[5] == HYQ_VELOCITY_LIMIT_RAD_S);
    assert_true(f.cmd.qd_des_rad_s[6] == -HYQ_VELOCITY_LIMIT_RAD_S);
    assert_true(fabs(f.cmd.tau_ff_nm[6] - f.cfg.kd_nm_s_rad[6 % 3] * -HYQ_VELOCITY_LIMIT_RAD_S) <
                1e-9);
}

static void test_nan_anywhere(void **state)
{
    (void)state;
    const double bad[2] = {NAN, INFINITY};
    for (int b = 0; b < 2; b++) {
        for (int field = 0; field < 9; field++) {
            fx_t f;
            fx_init(&f);
            f.cfg.latch_safe = 0;
            assert_int_equal(fx_step(&f), 0);
            uint32_t want = field < 6 ? JCTL_R_STATE : JCTL_R_REF;
            switch (field) {
            case 0: f.st.q_rad[11] = bad[b]; break;
            case 1: f.st.qd_rad_s[0] = bad[b]; break;
            case 2: f.st.tau_nm[6] = -bad[b]; break;
            case 3: f.st.imu_quat_wxyz[2] = bad[b]; break;
            case 4: f.st.imu_gyro_rad_s[1] = bad[b]; break;
            case 5: f.st.imu_acc_m_s2[2] = bad[b]; break;
            case 6: f.ref.q_des_rad[3] = bad[b]; break;
            case 7: f.ref.qd_des_rad_s[8] = bad[b]; break;
            default: f.ref.tau_ff_nm[1] = bad[b]; break;
            }
            assert_int_equal(fx_step(&f), want);
            assert_safe_cmd(&f);
            assert_true(f.s.safe);
        }
    }
    /* config NaN -> safe with the built-in damping */
    fx_t f;
    fx_init(&f);
    f.cfg.kd_nm_s_rad[7 % 3] = NAN;
    assert_int_equal(fx_step(&f), JCTL_R_CONFIG);
    assert_safe_cmd(&f);
    f.cfg.kd_nm_s_rad[7 % 3] = 10.0;
    f.cfg.safe_kd_nm_s_rad = INFINITY;
    assert_int_equal(fx_step(&f), JCTL_R_CONFIG);
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        assert_true(f.cmd.kd_nm_s_rad[i] == 10.0);
    }
    /* output overflow from finite inputs */
    fx_init(&f);
    f.ref.tau_ff_nm[2] = 1.7e308;
    f.st.qd_rad_s[2] = -1e306;
    assert_int_equal(fx_step(&f), JCTL_R_OUTPUT);
    assert_safe_cmd(&f);
    /* NULL inputs */
    fx_init(&f);
    f.cfg.latch_safe = 0;
    assert_int_equal(jctl_step(&f.s, &f.cfg, NULL, &f.ref, T0_US, &f.cmd), JCTL_R_STATE);
    assert_int_equal(f.cmd.state_seq, -1);
    assert_safe_cmd(&f);
    assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, NULL, T0_US, &f.cmd), JCTL_R_REF);
    assert_int_equal(jctl_step(NULL, &f.cfg, &f.st, &f.ref, T0_US, &f.cmd), JCTL_R_STATE);
    assert_safe_cmd(&f);
}

static void test_staleness(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    f.cfg.latch_safe = 0;
    assert_int_equal(fx_step(&f), 0);

    /* same t_us again */
    f.st.t_us -= 1000;
    assert_int_equal(fx_step(&f), JCTL_R_STALE);
    assert_safe_cmd(&f);
    /* t_us advances but seq repeats */
    f.st.seq -= 2;
    assert_int_equal(fx_step(&f), JCTL_R_STALE);
    assert_int_equal(fx_step(&f), 0); /* seq prev+1: fine again (not latched) */

    /* gap of exactly max_seq_gap: fine; one more: safe */
    f.st.seq += f.cfg.max_seq_gap - 1;
    assert_int_equal(fx_step(&f), 0);
    f.st.seq += f.cfg.max_seq_gap;
    assert_int_equal(fx_step(&f), JCTL_R_SEQ_GAP);

    /* age exactly timeout: fine; 1 us more: safe (both directions) */
    fx_init(&f);
    f.cfg.latch_safe = 0;
    int64_t to = (int64_t)(f.cfg.timeout_s * 1e6);
    assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, &f.ref, f.st.t_us + to, &f.cmd), 0);
    f.st.t_us += 1000;
    f.st.seq++;
    assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, &f.ref, f.st.t_us + to + 1, &f.cmd),
                     JCTL_R_TIMEOUT);
    f.st.t_us += 1000;
    f.st.seq++;
    assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, &f.ref, f.st.t_us - to - 1, &f.cmd),
                     JCTL_R_TIMEOUT);
    assert_safe_cmd(&f);

    /* the very same sample again: used again, same torque, until older than the timeout */
    fx_init(&f);
    f.cfg.latch_safe = 0;
    f.ref.q_des_rad[4] += 0.1;
    f.ref.qd_des_rad_s[4] = 1.0;
    assert_int_equal(fx_step(&f), 0);
    double tau0 = f.cmd.tau_ff_nm[4], qd0 = f.cmd.qd_des_rad_s[4];
    f.st.t_us -= 1000;
    f.st.seq -= 1;
    for (int64_t age = 0; age <= to; age += 1000) {
        assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, &f.ref, f.st.t_us + age, &f.cmd), 0);
        assert_true(f.cmd.tau_ff_nm[4] == tau0 && f.cmd.qd_des_rad_s[4] == qd0);
    }
    assert_int_equal(jctl_step(&f.s, &f.cfg, &f.st, &f.ref, f.st.t_us + to + 1, &f.cmd),
                     JCTL_R_TIMEOUT);
    assert_safe_cmd(&f);

    /* samples further apart than the timeout (seq fine) */
    fx_init(&f);
    f.cfg.latch_safe = 0;
    assert_int_equal(fx_step(&f), 0);
    f.st.t_us += to; /* now prev + 1 ms + timeout */
    assert_int_equal(fx_step(&f), JCTL_R_TIMEOUT);

    /* fault bit */
    fx_init(&f);
    f.st.fault_mask = 1u << 9;
    assert_int_equal(jctl_check_state(&f.st), JCTL_R_FAULT);
    assert_int_equal(fx_step(&f), JCTL_R_FAULT);
    assert_safe_cmd(&f);
    assert_string_equal(jctl_reason_text(JCTL_R_FAULT | JCTL_R_LATCHED), "joint fault");
    assert_string_equal(jctl_reason_text(JCTL_R_TIMEOUT), "state timeout");
    assert_string_equal(jctl_reason_text(0), "none");
    f.st.imu_gyro_rad_s[1] = NAN;
    assert_int_equal(jctl_check_state(&f.st), JCTL_R_STATE | JCTL_R_FAULT);
    assert_int_equal(jctl_check_state(NULL), JCTL_R_STATE);
}

static void test_latch(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f);
    assert_int_equal(fx_step(&f), 0);
    f.st.q_rad[4] = NAN;
    assert_int_equal(fx_step(&f), JCTL_R_STATE);
    f.st.q_rad[4] = 0.5;
    /* good samples stay safe while latched */
    for (int n = 0; n < 3; n++) {
        assert_int_equal(fx_step(&f), JCTL_R_LATCHED);
        assert_safe_cmd(&f);
    }
    assert_int_equal(f.s.latched, JCTL_R_STATE);
    assert_true(f.s.n_safe == 4);
    jctl_reset(&f.s);
    assert_int_equal(fx_step(&f), 0);
    assert_int_equal(f.cmd.mode[0], HYQ_MODE_TORQUE);
    /* command counter keeps counting through the safe period */
    assert_int_equal(f.cmd.seq, 6);
}

static void test_check_config(void **state)
{
    (void)state;
    jctl_config_t cfg;
    char err[64];
    jctl_default_config(&cfg);
    assert_int_equal(jctl_check_config(&cfg, err, sizeof err), 0);
    struct {
        double *field;
        double value;
        const char *name;
    } cases[] = {
        {&cfg.kp_nm_rad[1], -1.0, "jctl.kp_hfe_nm_rad"},
        {&cfg.kd_nm_s_rad[2], NAN, "jctl.kd_kfe_nm_s_rad"},
        {&cfg.tau_max_nm, 0.0, "tau_max_nm"},
        {&cfg.tau_max_nm, 150.1, "tau_max_nm"},
        {&cfg.limit_margin_rad, 0.31, "limit_margin_rad"},
        {&cfg.limit_k_nm_rad, -5.0, "limit_k_nm_rad"},
        {&cfg.qd_filter_s, -0.001, "qd_filter_s"},
        {&cfg.timeout_s, 0.0, "safety.stale_timeout_s"},
        {&cfg.safe_kd_nm_s_rad, INFINITY, "safe_kd_nm_s_rad"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        jctl_default_config(&cfg);
        *cases[i].field = cases[i].value;
        assert_int_equal(jctl_check_config(&cfg, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
    }
    jctl_default_config(&cfg);
    cfg.max_seq_gap = 0;
    assert_int_equal(jctl_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "max_seq_gap"));
    jctl_default_config(&cfg);
    cfg.latch_safe = 2;
    assert_int_equal(jctl_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "latch_safe"));
    assert_int_equal(jctl_check_config(NULL, err, sizeof err), -EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pd_law),       cmocka_unit_test(test_saturation),
        cmocka_unit_test(test_limit_zones),  cmocka_unit_test(test_velocity_filter),
        cmocka_unit_test(test_nan_anywhere), cmocka_unit_test(test_staleness),
        cmocka_unit_test(test_latch),        cmocka_unit_test(test_check_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
