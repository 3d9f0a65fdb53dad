/* grf_: force on the foot from joint torques. The torques of a known force are built with the
 * Eigen oracle (its own Jacobian and gravity torques), not with kin_, so a sign or frame slip in
 * either shows up. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/grf.h"
#include "tests/fw_kin/oracle.h"
#include "tests/fw_kin/test_util.h"

static int have_oracle;

static int setup(void **state)
{
    (void)state;
    have_oracle = oracle_load(NULL) == 0;
    return 0;
}

/* skipped without the URDF, but a failure in CI (CI=true), where shared/ is always there */
#define NEED_ORACLE()                                                                              \
    do {                                                                                           \
        if (!have_oracle) {                                                                        \
            if (getenv("CI") != NULL) {                                                            \
                fail_msg("URDF not found for the oracle (HYQ_URDF)");                              \
            }                                                                                      \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

/* tau = tau_g - J^T F with the oracle's J and tau_g */
static void oracle_tau(int leg, const double q[3], const double f[3], const kin_att_t *att,
                       double tau[3])
{
    double p[3], j[3][3], tg[3];
    assert_int_equal(oracle_leg(leg, q, att->g_trunk_m_s2, p, j, tg), 0);
    for (int c = 0; c < 3; c++) {
        tau[c] = tg[c] - (j[0][c] * f[0] + j[1][c] * f[1] + j[2][c] * f[2]);
    }
}

static void level(kin_att_t *att)
{
    double quat[4] = {1, 0, 0, 0};
    assert_int_equal(kin_attitude(quat, KIN_G_M_S2, att), KIN_OK);
}

static void test_recovers_known_force(void **state)
{
    (void)state;
    NEED_ORACLE();
    grf_config_t cfg;
    grf_default_config(&cfg);
    uint64_t s = 77;
    double emax = 0, ehmax = 0;
    int n_ok = 0;
    for (int n = 0; n < 4000; n++) {
        int leg = n % 4;
        double q[3], f[3], quat[4], tau[3], ft[3], fh[3], lever;
        tu_rand_leg(&s, leg, q);
        for (int r = 0; r < 3; r++) {
            f[r] = tu_uniform(&s, -500, 500);
        }
        tu_quat_rpy(tu_uniform(&s, -0.5, 0.5), tu_uniform(&s, -0.5, 0.5), tu_uniform(&s, -3, 3),
                    quat);
        kin_att_t att;
        assert_int_equal(kin_attitude(quat, KIN_G_M_S2, &att), KIN_OK);
        oracle_tau(leg, q, f, &att, tau);
        int rc = grf_leg(&cfg, leg, q, tau, &att, ft, fh, &lever);
        if (lever < cfg.min_lever_m) {
            assert_int_equal(rc, GRF_ESINGULAR);
            continue;
        }
        assert_int_equal(rc, GRF_OK);
        n_ok++;
        /* horizontal frame: z is world vertical, the norm is kept */
        double w = quat[0], x = quat[1], y = quat[2], z = quat[3];
        double world_z = 2 * (x * z - w * y) * f[0] + 2 * (y * z + w * x) * f[1] +
                         (1 - 2 * (x * x + y * y)) * f[2];
        for (int r = 0; r < 3; r++) {
            emax = fmax(emax, fabs(ft[r] - f[r]));
        }
        ehmax = fmax(ehmax, fabs(fh[2] - world_z));
        ehmax =
            fmax(ehmax, fabs(hypot(hypot(fh[0], fh[1]), fh[2]) - hypot(hypot(f[0], f[1]), f[2])));
    }
    printf("grf: known force recovered on %d/4000 configs, max error %.3g N (trunk), %.3g N "
           "(horizontal)\n",
           n_ok, emax, ehmax);
    assert_true(n_ok > 3000);
    assert_true(emax <= 1e-9);
    assert_true(ehmax <= 1e-9);
}

/* Standing on level ground with the weight shared: +z on every foot. Then pitched: the force
 * that is vertical in the world comes out vertical in the horizontal frame. */
static void test_standing_signs(void **state)
{
    (void)state;
    NEED_ORACLE();
    grf_config_t cfg;
    grf_default_config(&cfg);
    double share = KIN_ROBOT_MASS_KG * KIN_G_M_S2 / 4;
    double q12[HYQ_N_JOINTS], tau12[HYQ_N_JOINTS];
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        q12[j] = hyq_stand_pose_rad(j);
    }
    double quat[4];
    tu_quat_rpy(0.05, -0.2, 0.7, quat);
    kin_att_t att;
    assert_int_equal(kin_attitude(quat, KIN_G_M_S2, &att), KIN_OK);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double fh[3] = {0, 0, share}, ft[3];
        kin_h_to_trunk(&att, fh, ft);
        oracle_tau(leg, &q12[3 * leg], ft, &att, &tau12[3 * leg]);
    }
    grf_out_t out;
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 0, &out), 4);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        assert_true(out.valid[leg]);
        assert_true(fabs(out.f_h_n[leg][2] - share) < 1e-9);
        assert_true(fabs(out.f_h_n[leg][0]) < 1e-9 && fabs(out.f_h_n[leg][1]) < 1e-9);
        /* trunk frame: pitched nose up (pitch < 0): the world vertical has a +x part */
        assert_true(out.f_trunk_n[leg][0] > 0.1 * share);
        assert_true(fabs(out.lever_m[leg] - 0.185) < 0.005);
    }
    /* joint torques: a leg that only holds itself reads zero force */
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double f0[3] = {0, 0, 0};
        oracle_tau(leg, &q12[3 * leg], f0, &att, &tau12[3 * leg]);
    }
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 0, &out), 4);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        for (int r = 0; r < 3; r++) {
            assert_true(fabs(out.f_h_n[leg][r]) < 1e-9);
        }
    }
}

/* lever_m is a lower bound of sigma_min(J) within sqrt 3 (checked against Eigen's SVD), and
 * the threshold flags a straight knee. */
static void test_condition_measure(void **state)
{
    (void)state;
    NEED_ORACLE();
    grf_config_t cfg;
    grf_default_config(&cfg);
    kin_att_t att;
    level(&att);
    uint64_t s = 5;
    for (int n = 0; n < 2000; n++) {
        int leg = n % 4;
        double q[3], tau[3] = {1, 2, 3}, ft[3], fh[3], lever;
        tu_rand_leg(&s, leg, q);
        kin_leg_t k;
        kin_leg(leg, q, &k);
        double sig = oracle_sigma_min(k.jac.m);
        grf_leg(&cfg, leg, q, tau, &att, ft, fh, &lever);
        assert_true(lever <= sig * (1 + 1e-9));
        assert_true(lever >= sig / sqrt(3.0) * (1 - 1e-9));
    }
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double sgn = hyq_is_front(leg) ? 1.0 : -1.0;
        /* 0 (straight), then within the flagged zone, then at the 20 deg limit (valid) */
        double knee[3] = {0.0, -sgn * 0.2, -sgn * 0.349};
        int expect[3] = {GRF_ESINGULAR, GRF_ESINGULAR, GRF_OK};
        for (int i = 0; i < 3; i++) {
            double q[3] = {-0.2, sgn * 0.4, knee[i]}, f[3] = {0, 0, 200}, tau[3], ft[3], fh[3];
            double lever;
            oracle_tau(leg, q, f, &att, tau);
            tau[2] += 0.5; /* a torque error that a singular leg would blow up */
            assert_int_equal(grf_leg(&cfg, leg, q, tau, &att, ft, fh, &lever), expect[i]);
            if (expect[i] != GRF_OK) {
                assert_true(ft[0] == 0 && ft[1] == 0 && ft[2] == 0);
                assert_true(fh[0] == 0 && fh[1] == 0 && fh[2] == 0);
                assert_true(lever < cfg.min_lever_m);
            } else {
                /* 0.5 Nm error -> at most 0.5 / lever N */
                double err = hypot(hypot(ft[0] - f[0], ft[1] - f[1]), ft[2] - f[2]);
                assert_true(err <= 0.5 / lever + 1e-9);
                assert_true(lever > cfg.min_lever_m);
            }
        }
    }
}

static void test_bad_inputs(void **state)
{
    (void)state;
    grf_config_t cfg;
    grf_default_config(&cfg);
    kin_att_t att;
    level(&att);
    double q12[HYQ_N_JOINTS], tau12[HYQ_N_JOINTS];
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        q12[j] = hyq_stand_pose_rad(j);
        tau12[j] = 10.0;
    }
    grf_out_t out;
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 0, &out), 4);

    tau12[4] = NAN;    /* RF */
    q12[9] = INFINITY; /* RH */
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 0, &out), 2);
    assert_false(out.valid[HYQ_RF]);
    assert_false(out.valid[HYQ_RH]);
    assert_int_equal(out.status[HYQ_RF], GRF_EINVAL);
    for (int r = 0; r < 3; r++) {
        assert_true(out.f_trunk_n[HYQ_RF][r] == 0 && out.f_h_n[HYQ_RF][r] == 0);
        assert_true(out.f_trunk_n[HYQ_RH][r] == 0 && out.f_h_n[HYQ_RH][r] == 0);
    }
    assert_true(out.valid[HYQ_LF] && out.valid[HYQ_LH]);

    /* faulty joint 7 (LH HFE) */
    tau12[4] = 10.0;
    q12[9] = hyq_stand_pose_rad(9);
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 1u << 7, &out), 3);
    assert_int_equal(out.status[HYQ_LH], GRF_EFAULT);
    assert_true(out.f_h_n[HYQ_LH][2] == 0);

    /* failed attitude (zeroed) is refused, not used as "no gravity, no rotation" */
    kin_att_t bad;
    double quat0[4] = {0, 0, 0, 0};
    kin_attitude(quat0, 9.81, &bad);
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &bad, 0, &out), 0);
    assert_int_equal(out.status[HYQ_LF], GRF_EINVAL);
    att.r_ht.m[1][1] = NAN;
    assert_int_equal(grf_estimate(&cfg, q12, tau12, &att, 0, &out), 0);
    level(&att);

    /* implausibly large torque -> GRF_ELARGE, zero force */
    double ft[3], fh[3];
    double q[3] = {-0.2, 0.75, -1.5}, tau[3] = {0, 0, 1500};
    assert_int_equal(grf_leg(&cfg, HYQ_LF, q, tau, &att, ft, fh, NULL), GRF_ELARGE);
    assert_true(ft[2] == 0 && fh[2] == 0);

    /* bad config */
    grf_config_t c2 = cfg;
    c2.min_lever_m = NAN;
    assert_int_equal(grf_estimate(&c2, q12, tau12, &att, 0, &out), GRF_EINVAL);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        assert_false(out.valid[leg]);
        assert_true(out.f_h_n[leg][2] == 0);
    }
    assert_int_equal(grf_leg(&cfg, 4, q, tau, &att, ft, fh, NULL), GRF_EINVAL);
}

/* The fast path equals the per-leg one; a leg zeroed by kin_legs_full is invalid. */
static void test_estimate_kin(void **state)
{
    (void)state;
    grf_config_t cfg;
    grf_default_config(&cfg);
    uint64_t s = 8;
    double q[HYQ_N_JOINTS], tau[HYQ_N_JOINTS], tg[HYQ_N_JOINTS], quat[4];
    tu_quat_rpy(0.1, -0.1, 1.0, quat);
    kin_att_t att;
    kin_attitude(quat, KIN_G_M_S2, &att);
    for (int n = 0; n < 100; n++) {
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            tu_rand_leg(&s, leg, &q[3 * leg]);
        }
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            tau[j] = tu_uniform(&s, -100, 100);
        }
        kin_leg_t legs[HYQ_N_LEGS];
        grf_out_t a, b;
        kin_legs_full(q, att.g_trunk_m_s2, legs, tg);
        int na = grf_estimate(&cfg, q, tau, &att, 0, &a);
        int nb = grf_estimate_kin(&cfg, legs, tg, tau, &att, 0, &b);
        assert_int_equal(na, nb);
        assert_memory_equal(&a, &b, sizeof a);
    }
    q[1] = NAN;
    kin_leg_t legs[HYQ_N_LEGS];
    grf_out_t b;
    kin_legs_full(q, att.g_trunk_m_s2, legs, tg);
    grf_estimate_kin(&cfg, legs, tg, tau, &att, 1u << 11, &b);
    assert_false(b.valid[HYQ_LF]);
    assert_int_equal(b.status[HYQ_RH], GRF_EFAULT);
    assert_true(b.f_h_n[HYQ_LF][2] == 0 && b.f_h_n[HYQ_RH][2] == 0);
    tau[3] = NAN;
    grf_estimate_kin(&cfg, legs, tg, tau, &att, 0, &b);
    assert_int_equal(b.status[HYQ_RF], GRF_EINVAL);
    assert_int_equal(grf_estimate_kin(&cfg, NULL, tg, tau, &att, 0, &b), GRF_EINVAL);
}

static void test_check_config(void **state)
{
    (void)state;
    grf_config_t cfg;
    char err[64];
    grf_default_config(&cfg);
    assert_int_equal(grf_check_config(&cfg, err, sizeof err), 0);
    struct {
        double *field;
        double value;
        const char *name;
    } cases[] = {
        {&cfg.min_lever_m, 0.0, "min_lever_m"},      {&cfg.min_lever_m, NAN, "min_lever_m"},
        {&cfg.min_lever_m, 0.5, "min_lever_m"},      {&cfg.max_force_n, -1.0, "max_force_n"},
        {&cfg.max_force_n, INFINITY, "max_force_n"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        grf_default_config(&cfg);
        *cases[i].field = cases[i].value;
        assert_int_equal(grf_check_config(&cfg, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
    }
    assert_int_equal(grf_check_config(NULL, err, sizeof err), -EINVAL);
    assert_int_equal(grf_check_config(&cfg, NULL, 0), -EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recovers_known_force), cmocka_unit_test(test_standing_signs),
        cmocka_unit_test(test_condition_measure),    cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_check_config),         cmocka_unit_test(test_estimate_kin),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
