/* dyn_: leg inverse dynamics against the Eigen oracle (finite differences of the URDF chain's own
 * poses, no recursion in common), against kin_'s gravity torques, and the mass matrix's
 * properties. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/dyn.h"
#include "firmware/kin.h"
#include "tests/fw_kin/oracle.h"
#include "tests/fw_kin/test_util.h"

static int have_oracle;

static int setup(void **state)
{
    (void)state;
    have_oracle = oracle_load(NULL) == 0;
    return 0;
}

#define NEED_ORACLE()                                                                              \
    do {                                                                                           \
        if (!have_oracle) {                                                                        \
            if (getenv("CI") != NULL) {                                                            \
                fail_msg("URDF not found for the oracle (HYQ_URDF)");                              \
            }                                                                                      \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

/* 400 random states (angles in range, rates to 10 rad/s, accelerations to 200 rad/s^2, gravity
 * in any direction): the torques agree with the oracle's to 5e-4 N m, the oracle's own
 * finite-difference error at these rates (1.2e-4 seen; the torques are tens of N m). */
static void test_matches_oracle(void **state)
{
    (void)state;
    NEED_ORACLE();
    dyn_model_t m;
    dyn_model_init(&m);
    uint64_t s = 12345;
    double worst = 0.0;
    for (int k = 0; k < 400; k++) {
        int leg = k % 4;
        double q[3], qd[3], qdd[3], g[3], a0[3], t_dyn[3], t_or[3];
        tu_rand_leg(&s, leg, q);
        for (int j = 0; j < 3; j++) {
            qd[j] = tu_uniform(&s, -10.0, 10.0);
            qdd[j] = tu_uniform(&s, -200.0, 200.0);
            g[j] = tu_uniform(&s, -10.0, 10.0);
            a0[j] = -g[j];
        }
        dyn_leg_id(&m.leg[leg], q, qd, qdd, NULL, NULL, a0, t_dyn);
        assert_int_equal(oracle_leg_id(leg, q, qd, qdd, g, t_or), 0);
        for (int j = 0; j < 3; j++) {
            double e = fabs(t_dyn[j] - t_or[j]);
            worst = e > worst ? e : worst;
        }
    }
    printf("    dyn vs oracle: worst |dtau| %.2e N m over 400 states\n", worst);
    assert_true(worst < 5e-4);
}

/* At rest the torques are kin_'s gravity torques (another model of the same numbers). */
static void test_static_is_gravity(void **state)
{
    (void)state;
    dyn_model_t m;
    dyn_model_init(&m);
    uint64_t s = 99;
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < 200; k++) {
        int leg = k % 4;
        double q[3], g[3], a0[3], t_dyn[3], t_kin[3];
        tu_rand_leg(&s, leg, q);
        for (int j = 0; j < 3; j++) {
            g[j] = tu_uniform(&s, -10.0, 10.0);
            a0[j] = -g[j];
        }
        dyn_leg_id(&m.leg[leg], q, zero, zero, NULL, NULL, a0, t_dyn);
        assert_int_equal(kin_gravity_torques(leg, q, g, t_kin), KIN_OK);
        for (int j = 0; j < 3; j++) {
            assert_true(fabs(t_dyn[j] - t_kin[j]) < 1e-9);
        }
    }
}

/* M(q) is symmetric and positive definite, and M qdd is the torque of qdd alone. */
static void test_mass_matrix(void **state)
{
    (void)state;
    dyn_model_t m;
    dyn_model_init(&m);
    uint64_t s = 7;
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < 200; k++) {
        int leg = k % 4;
        double q[3], qdd[3], tau[3];
        dyn_mat3_t Mm;
        tu_rand_leg(&s, leg, q);
        dyn_leg_mass(&m.leg[leg], q, &Mm);
        double(*M)[3] = Mm.m;
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                assert_true(fabs(M[r][c] - M[c][r]) < 1e-12);
            }
            qdd[r] = tu_uniform(&s, -50.0, 50.0);
        }
        /* Sylvester: leading minors positive */
        double d1 = M[0][0], d2 = M[0][0] * M[1][1] - M[0][1] * M[1][0];
        double d3 = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                    M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                    M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
        assert_true(d1 > 0.0 && d2 > 0.0 && d3 > 0.0);
        dyn_leg_id(&m.leg[leg], q, zero, qdd, NULL, NULL, zero, tau);
        for (int r = 0; r < 3; r++) {
            double mq = M[r][0] * qdd[0] + M[r][1] * qdd[1] + M[r][2] * qdd[2];
            assert_true(fabs(mq - tau[r]) < 1e-9);
        }
    }
}

/* A trunk turning at w0 about its x axis needs of the front right leg what the same rate of its
 * HAA (axis +x, through the hip at p_haa) needs, plus the hip's centripetal acceleration
 * w0 x (w0 x p_haa). */
static void test_trunk_rate(void **state)
{
    (void)state;
    dyn_model_t m;
    dyn_model_init(&m);
    /* RF: HAA axis is +x of the trunk (rpy (0, pi/2, 0), child z = trunk x) */
    double q[3] = {-0.2, 0.75, -1.5}, zero[3] = {0, 0, 0}, a0[3] = {0, 0, 9.81};
    double w0[3] = {1.5, 0, 0}, t1[3], t2[3];
    dyn_leg_id(&m.leg[HYQ_RF], q, zero, zero, w0, NULL, a0, t1);
    double qd[3] = {1.5, 0, 0};
    /* w0 x (w0 x p) for p = (0.3735, -0.207, 0): (0, 1.5^2 * 0.207, 0) */
    double a1[3] = {a0[0], a0[1] + 1.5 * 1.5 * 0.207, a0[2]};
    dyn_leg_id(&m.leg[HYQ_RF], q, qd, zero, NULL, NULL, a1, t2);
    for (int j = 0; j < 3; j++) {
        assert_true(fabs(t1[j] - t2[j]) < 1e-9);
    }
    assert_true(fabs(t1[0]) + fabs(t1[1]) + fabs(t1[2]) > 1.0); /* not all zero */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matches_oracle),
        cmocka_unit_test(test_static_is_gravity),
        cmocka_unit_test(test_mass_matrix),
        cmocka_unit_test(test_trunk_rate),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
