/* kin_: forward/inverse kinematics, Jacobian, gravity torques, attitude. Checked against finite
 * differences, symmetry, round trips and the Eigen oracle built from the URDF (oracle.cc). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/kin.h"
#include "tests/fw_kin/oracle.h"
#include "tests/fw_kin/test_util.h"

static int have_oracle;

static int setup(void **state)
{
    (void)state;
    have_oracle = oracle_load(NULL) == 0;
    if (!have_oracle) {
        fprintf(stderr, "oracle: URDF not found (set HYQ_URDF)\n");
    }
    return 0;
}

/* Without the URDF the oracle tests are skipped on a workstation but fail in CI (CI=true), where
 * shared/ is always beside the clone. */
#define NEED_ORACLE()                                                                              \
    do {                                                                                           \
        if (!have_oracle) {                                                                        \
            if (getenv("CI") != NULL) {                                                            \
                fail_msg("URDF not found for the oracle (HYQ_URDF)");                              \
            }                                                                                      \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

static void test_ranges_match_urdf(void **state)
{
    (void)state;
    NEED_ORACLE();
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        for (int j = 0; j < 3; j++) {
            double lo, hi;
            assert_int_equal(oracle_range(leg, j, &lo, &hi), 0);
            hyq_range_t r = hyq_joint_range(3 * leg + j);
            assert_true(fabs(r.lower_rad - lo) < 1e-12);
            assert_true(fabs(r.upper_rad - hi) < 1e-12);
        }
    }
}

static void test_masses_match_urdf(void **state)
{
    (void)state;
    NEED_ORACLE();
    double total = KIN_TRUNK_MASS_KG;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double q[3] = {0.1, 0.2, 0.3}, com[3], m;
        assert_int_equal(kin_leg_com(leg, q, com, &m), KIN_OK);
        assert_true(fabs(m - oracle_leg_mass(leg)) < 1e-12);
        total += m;
    }
    assert_true(fabs(total - KIN_ROBOT_MASS_KG) < 1e-9);
}

/* FK, Jacobian and gravity torques against the Eigen chain on random configurations (inside
 * and 0.5 rad beyond the ranges) and random gravity vectors. */
static void test_oracle(void **state)
{
    (void)state;
    NEED_ORACLE();
    uint64_t s = 0x1234567u;
    double ep = 0, ej = 0, et = 0;
    for (int n = 0; n < 4000; n++) {
        int leg = n % 4;
        double q[3], g[3];
        for (int j = 0; j < 3; j++) {
            hyq_range_t r = hyq_joint_range(3 * leg + j);
            q[j] = tu_uniform(&s, r.lower_rad - 0.5, r.upper_rad + 0.5);
            g[j] = tu_uniform(&s, -10.0, 10.0);
        }
        double po[3], jo[3][3], to[3];
        assert_int_equal(oracle_leg(leg, q, g, po, jo, to), 0);
        kin_leg_t k;
        double t[3];
        assert_int_equal(kin_leg(leg, q, &k), KIN_OK);
        assert_int_equal(kin_gravity_torques(leg, q, g, t), KIN_OK);
        for (int r = 0; r < 3; r++) {
            ep = fmax(ep, fabs(k.p_m[r] - po[r]));
            et = fmax(et, fabs(t[r] - to[r]));
            for (int c = 0; c < 3; c++) {
                ej = fmax(ej, fabs(k.jac.m[r][c] - jo[r][c]));
            }
        }
    }
    printf("oracle: max |dp| %.3g m, |dJ| %.3g m/rad, |dtau_g| %.3g Nm (4000 configs)\n", ep, ej,
           et);
    assert_true(ep < 1e-12);
    assert_true(ej < 1e-12);
    assert_true(et < 1e-11);
}

static void test_jacobian_fd(void **state)
{
    (void)state;
    uint64_t s = 42;
    double emax = 0;
    const double h = 1e-6;
    for (int n = 0; n < 2000; n++) {
        int leg = n % 4;
        double q[3];
        tu_rand_leg(&s, leg, q);
        kin_mat3_t j;
        assert_int_equal(kin_jacobian(leg, q, &j), KIN_OK);
        for (int c = 0; c < 3; c++) {
            double qp[3] = {q[0], q[1], q[2]}, qm[3] = {q[0], q[1], q[2]}, pp[3], pm[3];
            qp[c] += h;
            qm[c] -= h;
            kin_fk(leg, qp, pp);
            kin_fk(leg, qm, pm);
            for (int r = 0; r < 3; r++) {
                emax = fmax(emax, fabs((pp[r] - pm[r]) / (2 * h) - j.m[r][c]));
            }
        }
    }
    printf("Jacobian vs central differences: max error %.3g m/rad\n", emax);
    assert_true(emax <= 1e-6);
}

/* Gravity torques are the gradient of the leg's potential energy V = -sum m_i c_i . g. */
static void test_gravity_is_gradient(void **state)
{
    (void)state;
    uint64_t s = 7;
    double emax = 0;
    const double h = 1e-6;
    for (int n = 0; n < 1000; n++) {
        int leg = n % 4;
        double q[3], g[3], tau[3];
        tu_rand_leg(&s, leg, q);
        for (int r = 0; r < 3; r++) {
            g[r] = tu_uniform(&s, -10, 10);
        }
        assert_int_equal(kin_gravity_torques(leg, q, g, tau), KIN_OK);
        for (int c = 0; c < 3; c++) {
            double v[2];
            for (int k = 0; k < 2; k++) {
                double qq[3] = {q[0], q[1], q[2]}, com[3], m;
                qq[c] += k ? -h : h;
                assert_int_equal(kin_leg_com(leg, qq, com, &m), KIN_OK);
                v[k] = -m * (com[0] * g[0] + com[1] * g[1] + com[2] * g[2]);
            }
            emax = fmax(emax, fabs((v[0] - v[1]) / (2 * h) - tau[c]));
        }
    }
    printf("gravity torque vs dV/dq: max error %.3g Nm\n", emax);
    assert_true(emax < 1e-6);
}

/* Standing on flat ground the knee holds the lower leg: gravity torque sign per branch. */
static void test_gravity_signs(void **state)
{
    (void)state;
    double g[3] = {0, 0, -KIN_G_M_S2};
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double q[3], tau[3];
        for (int j = 0; j < 3; j++) {
            q[j] = hyq_stand_pose_rad(3 * leg + j);
        }
        assert_int_equal(kin_gravity_torques(leg, q, g, tau), KIN_OK);
        /* front lower leg points forward-down (q2+q3 < 0): gravity pulls it back to vertical,
         * i.e. towards positive KFE, so holding it needs a negative torque; hind mirrored. */
        if (hyq_is_front(leg)) {
            assert_true(tau[2] < 0);
        } else {
            assert_true(tau[2] > 0);
        }
        /* magnitude bounded by the whole leg's weight on a 0.35 m lever */
        for (int j = 0; j < 3; j++) {
            assert_true(fabs(tau[j]) < 6.45 * KIN_G_M_S2 * 0.5);
        }
    }
    double zero[3] = {0, 0, 0}, tau[3], q[3] = {0.3, 0.4, -1.0};
    assert_int_equal(kin_gravity_torques(HYQ_LF, q, zero, tau), KIN_OK);
    assert_true(tau[0] == 0 && tau[1] == 0 && tau[2] == 0);
}

/* Mirror symmetry: RF is LF mirrored in y; LH is LF mirrored in x with HFE/KFE negated. */
static void test_symmetry(void **state)
{
    (void)state;
    uint64_t s = 99;
    for (int n = 0; n < 200; n++) {
        double q[3], qh[3] = {0}, plf[3], prf[3], plh[3];
        tu_rand_leg(&s, HYQ_LF, q);
        qh[0] = q[0];
        qh[1] = -q[1];
        qh[2] = -q[2];
        kin_fk(HYQ_LF, q, plf);
        kin_fk(HYQ_RF, q, prf);
        kin_fk(HYQ_LH, qh, plh);
        assert_true(fabs(plf[0] - prf[0]) < 1e-14 && fabs(plf[1] + prf[1]) < 1e-14 &&
                    fabs(plf[2] - prf[2]) < 1e-14);
        assert_true(fabs(plf[0] + plh[0]) < 1e-14 && fabs(plf[1] - plh[1]) < 1e-14 &&
                    fabs(plf[2] - plh[2]) < 1e-14);
    }
    /* stand pose: feet below the hips, abducted outwards (HAA -0.2), about 0.57 m down */
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double q[3], p[3], hip[3];
        for (int j = 0; j < 3; j++) {
            q[j] = hyq_stand_pose_rad(3 * leg + j);
        }
        kin_fk(leg, q, p);
        kin_hip_position(leg, hip);
        assert_true(fabs(p[0] - hip[0]) < 0.02);
        assert_true(fabs(p[1]) > fabs(hip[1]) + 0.05);
        assert_true(p[2] < -0.55 && p[2] > -0.6);
    }
}

static void test_ik_roundtrip_grid(void **state)
{
    (void)state;
    const int n = 15;
    double eq = 0, ep = 0;
    int checked = 0, skipped = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        hyq_range_t r[3];
        for (int j = 0; j < 3; j++) {
            r[j] = hyq_joint_range(3 * leg + j);
        }
        for (int a = 0; a < n; a++) {
            for (int b = 0; b < n; b++) {
                for (int c = 0; c < n; c++) {
                    double q[3] = {r[0].lower_rad + (r[0].upper_rad - r[0].lower_rad) * a / (n - 1),
                                   r[1].lower_rad + (r[1].upper_rad - r[1].lower_rad) * b / (n - 1),
                                   r[2].lower_rad +
                                       (r[2].upper_rad - r[2].lower_rad) * c / (n - 1)};
                    double p[3], qi[3], pi[3], hip[3];
                    unsigned mask;
                    kin_fk(leg, q, p);
                    int rc = kin_ik(leg, p, qi, &mask);
                    kin_fk(leg, qi, pi);
                    ep = fmax(ep, tu_dist3(p, pi));
                    assert_true(tu_dist3(p, pi) < 1e-9);
                    /* on the ends of the ranges rounding may put IK a hair outside */
                    assert_true(rc == KIN_OK || rc == KIN_ERANGE);
                    /* HAA is ill-defined when the foot is on the HAA axis */
                    kin_hip_position(leg, hip);
                    double rho = hypot(p[1] - hip[1], p[2]);
                    if (rho < 0.05) {
                        skipped++;
                        continue;
                    }
                    checked++;
                    for (int j = 0; j < 3; j++) {
                        eq = fmax(eq, fabs(qi[j] - q[j]));
                    }
                }
            }
        }
    }
    printf("IK o FK grid %d^3 x 4 legs: max |dq| %.3g rad (%d checked, %d near HAA axis), "
           "max foot residual %.3g m\n",
           n, eq, checked, skipped, ep);
    assert_true(eq < 1e-9);
}

static void test_ik_knee_branch_and_range(void **state)
{
    (void)state;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double sgn = hyq_is_front(leg) ? 1.0 : -1.0;
        /* knee nearly straight (outside the 20 deg limit) but on the leg's branch */
        double q[3] = {-0.1, sgn * 0.3, -sgn * 0.1}, p[3], qi[3];
        unsigned mask;
        kin_fk(leg, q, p);
        assert_int_equal(kin_ik(leg, p, qi, &mask), KIN_ERANGE);
        assert_int_equal(mask, 4u);
        assert_true(fabs(qi[2] - q[2]) < 1e-9);
        /* HFE beyond its range: exact solution returned, bit 1 set */
        double q2[3] = {-0.1, sgn * 1.45, -sgn * 1.0};
        kin_fk(leg, q2, p);
        assert_int_equal(kin_ik(leg, p, qi, &mask), KIN_ERANGE);
        assert_int_equal(mask, 2u);
        for (int j = 0; j < 3; j++) {
            assert_true(fabs(qi[j] - q2[j]) < 1e-9);
        }
        /* a target inside the range gives the knee sign of the branch */
        double q3[3] = {0.0, sgn * 0.5, -sgn * 1.0};
        kin_fk(leg, q3, p);
        assert_int_equal(kin_ik(leg, p, qi, &mask), KIN_OK);
        assert_int_equal(mask, 0u);
        assert_true(qi[2] * (hyq_is_front(leg) ? -1.0 : 1.0) > 0);
    }
}

static void test_ik_unreachable(void **state)
{
    (void)state;
    uint64_t s = 5;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double hip[3];
        kin_hip_position(leg, hip);
        /* far: 1.2 m below the hip; near: at the HFE joint */
        double targets[2][3] = {{hip[0] + 0.1, hip[1], -1.2}, {hip[0], hip[1], -KIN_HIP_LEN_M}};
        for (int t = 0; t < 2; t++) {
            double q[3];
            unsigned mask;
            assert_int_equal(kin_ik(leg, targets[t], q, &mask), KIN_EUNREACHABLE);
            for (int j = 0; j < 3; j++) {
                assert_true(isfinite(q[j]));
            }
            /* best effort: no sampled configuration gets closer to the target */
            double pb[3];
            kin_fk(leg, q, pb);
            double best = tu_dist3(pb, targets[t]);
            for (int n = 0; n < 3000; n++) {
                double qs[3], ps[3];
                for (int j = 0; j < 3; j++) {
                    qs[j] = tu_uniform(&s, -M_PI, M_PI);
                }
                /* same knee branch as the leg */
                qs[2] = fabs(qs[2]) * (hyq_is_front(leg) ? -1.0 : 1.0);
                kin_fk(leg, qs, ps);
                assert_true(tu_dist3(ps, targets[t]) >= best - 1e-9);
            }
        }
    }
}

static void test_invalid_inputs(void **state)
{
    (void)state;
    double q[3] = {0.1, NAN, -1.0}, p[3] = {1, 1, 1}, tau[3] = {1, 1, 1};
    assert_int_equal(kin_fk(HYQ_LF, q, p), KIN_EINVAL);
    assert_true(p[0] == 0 && p[1] == 0 && p[2] == 0);
    kin_mat3_t j;
    assert_int_equal(kin_jacobian(HYQ_LF, q, &j), KIN_EINVAL);
    assert_true(j.m[1][1] == 0);
    double g[3] = {0, 0, -9.81};
    assert_int_equal(kin_gravity_torques(HYQ_LF, q, g, tau), KIN_EINVAL);
    assert_true(tau[0] == 0 && tau[1] == 0 && tau[2] == 0);
    double ok[3] = {0.1, 0.5, -1.0};
    double ginf[3] = {0, INFINITY, 0};
    assert_int_equal(kin_gravity_torques(HYQ_LF, ok, ginf, tau), KIN_EINVAL);
    assert_int_equal(kin_fk(4, ok, p), KIN_EINVAL);
    assert_int_equal(kin_fk(-1, ok, p), KIN_EINVAL);
    assert_int_equal(kin_fk(HYQ_LF, NULL, p), KIN_EINVAL);
    assert_int_equal(kin_range_mask(7, ok), ~0u);
    double qn[3] = {NAN, 0.5, -1.0};
    assert_int_equal(kin_range_mask(HYQ_LF, qn), 1u);

    double pt[3] = {0.3, INFINITY, -0.5}, qi[3] = {5, 5, 5};
    unsigned mask = 0;
    assert_int_equal(kin_ik(HYQ_LF, pt, qi, &mask), KIN_EINVAL);
    assert_true(qi[0] == 0 && qi[1] == 0 && qi[2] == 0);
    assert_int_equal(mask, ~0u);

    kin_leg_t legs[4];
    double q12[HYQ_N_JOINTS] = {0};
    q12[7] = NAN;
    assert_int_equal(kin_legs(q12, legs), KIN_EINVAL);
    assert_true(legs[2].p_m[2] == 0 && legs[0].p_m[2] < 0);

    double quat0[4] = {0, 0, 0, 0}, quatn[4] = {1, NAN, 0, 0};
    kin_att_t att;
    assert_int_equal(kin_attitude(quat0, 9.81, &att), KIN_EINVAL);
    assert_true(att.r_ht.m[0][0] == 0 && att.g_trunk_m_s2[2] == 0);
    assert_int_equal(kin_attitude(quatn, 9.81, &att), KIN_EINVAL);
    double quat1[4] = {1, 0, 0, 0};
    assert_int_equal(kin_attitude(quat1, NAN, &att), KIN_EINVAL);
}

static void test_attitude(void **state)
{
    (void)state;
    uint64_t s = 11;
    for (int n = 0; n < 500; n++) {
        double roll = tu_uniform(&s, -1.2, 1.2), pitch = tu_uniform(&s, -1.2, 1.2);
        double yaw = tu_uniform(&s, -3.1, 3.1), quat[4];
        tu_quat_rpy(roll, pitch, yaw, quat);
        double scale = tu_uniform(&s, 0.5, 2.0);
        for (int i = 0; i < 4; i++) {
            quat[i] *= scale; /* not normalised on purpose */
        }
        kin_att_t att;
        assert_int_equal(kin_attitude(quat, 9.81, &att), KIN_OK);
        assert_true(fabs(att.roll_rad - roll) < 1e-12);
        assert_true(fabs(att.pitch_rad - pitch) < 1e-12);
        assert_true(fabs(kin_wrap_pi(att.yaw_rad - yaw)) < 1e-12);
        /* world z of a trunk vector equals its horizontal-frame z; g_trunk rotates to -z */
        double w = quat[0] / scale, x = quat[1] / scale, y = quat[2] / scale, z = quat[3] / scale;
        double v[3] = {tu_uniform(&s, -1, 1), tu_uniform(&s, -1, 1), tu_uniform(&s, -1, 1)};
        double world_z = 2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] +
                         (1 - 2 * (x * x + y * y)) * v[2];
        double vh[3], vt[3], gh[3];
        kin_trunk_to_h(&att, v, vh);
        assert_true(fabs(vh[2] - world_z) < 1e-12);
        kin_h_to_trunk(&att, vh, vt);
        assert_true(tu_dist3(v, vt) < 1e-12);
        kin_trunk_to_h(&att, att.g_trunk_m_s2, gh);
        assert_true(fabs(gh[0]) < 1e-12 && fabs(gh[1]) < 1e-12 && fabs(gh[2] + 9.81) < 1e-12);
    }
}

static void test_solve_and_products(void **state)
{
    (void)state;
    uint64_t s = 3;
    for (int n = 0; n < 200; n++) {
        int leg = n % 4;
        double q[3], qd[3], v[3], x[3], f[3], t[3];
        tu_rand_leg(&s, leg, q);
        kin_leg_t k;
        kin_leg(leg, q, &k);
        for (int j = 0; j < 3; j++) {
            qd[j] = tu_uniform(&s, -5, 5);
            f[j] = tu_uniform(&s, -300, 300);
        }
        kin_mul_jv(&k.jac, qd, v);
        assert_int_equal(kin_solve(&k.jac, v, x), KIN_OK);
        for (int j = 0; j < 3; j++) {
            assert_true(fabs(x[j] - qd[j]) < 1e-9);
        }
        /* power: F . (J qd) = (J^T F) . qd */
        kin_mul_jtf(&k.jac, f, t);
        double p1 = f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
        double p2 = t[0] * qd[0] + t[1] * qd[1] + t[2] * qd[2];
        assert_true(fabs(p1 - p2) < 1e-9 * (1 + fabs(p1)));
    }
    kin_mat3_t sing = {{{1, 2, 3}, {2, 4, 6}, {0, 1, 0}}};
    double b[3] = {1, 1, 1}, x[3] = {9, 9, 9};
    assert_int_equal(kin_solve(&sing, b, x), KIN_ESINGULAR);
    assert_true(x[0] == 0 && x[1] == 0 && x[2] == 0);
}

/* kin_legs_full = kin_legs + kin_gravity_torques, bit for bit; a NaN leg is zeroed alone. */
static void test_legs_full(void **state)
{
    (void)state;
    uint64_t s = 21;
    double q[HYQ_N_JOINTS], tg[HYQ_N_JOINTS], g[3] = {0.5, -1.0, -9.7};
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        tu_rand_leg(&s, leg, &q[3 * leg]);
    }
    kin_leg_t a[HYQ_N_LEGS], b[HYQ_N_LEGS];
    assert_int_equal(kin_legs_full(q, g, a, tg), KIN_OK);
    assert_int_equal(kin_legs(q, b), KIN_OK);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double t[3];
        kin_gravity_torques(leg, &q[3 * leg], g, t);
        assert_memory_equal(&a[leg], &b[leg], sizeof a[leg]);
        assert_memory_equal(t, &tg[3 * leg], sizeof t);
    }
    q[4] = NAN;
    assert_int_equal(kin_legs_full(q, g, a, tg), KIN_EINVAL);
    assert_true(a[HYQ_RF].p_m[2] == 0 && a[HYQ_RF].jac.m[2][2] == 0 && tg[4] == 0);
    assert_memory_equal(&a[HYQ_LF], &b[HYQ_LF], sizeof a[0]);
    g[1] = INFINITY;
    assert_int_equal(kin_legs_full(q, g, a, tg), KIN_EINVAL);
    assert_true(a[HYQ_LF].p_m[2] == 0 && tg[0] == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ranges_match_urdf),
        cmocka_unit_test(test_masses_match_urdf),
        cmocka_unit_test(test_oracle),
        cmocka_unit_test(test_jacobian_fd),
        cmocka_unit_test(test_gravity_is_gradient),
        cmocka_unit_test(test_gravity_signs),
        cmocka_unit_test(test_symmetry),
        cmocka_unit_test(test_ik_roundtrip_grid),
        cmocka_unit_test(test_ik_knee_branch_and_range),
        cmocka_unit_test(test_ik_unreachable),
        cmocka_unit_test(test_invalid_inputs),
        cmocka_unit_test(test_attitude),
        cmocka_unit_test(test_solve_and_products),
        cmocka_unit_test(test_legs_full),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
