/* fw_kin modules in closed loop on the ODE rig (sim_rig/, built from the same URDF by another
 * engineer): the robot stands on gravity feed-forward + trunk virtual model + joint PD through
 * jctl_. Checked against the rig's ground truth: foot positions from kin_ and the measured
 * joint angles, foot forces from grf_ and the measured torques, attitude and height.
 * A separate binary from the unit tests: it needs libhyqsim and ODE. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/grf.h"
#include "firmware/jctl.h"
#include "firmware/kin.h"
#include "firmware/trunk.h"
#include "sim_rig/sim.h"

/* world <- trunk rotation of a quaternion, applied to v */
static void quat_rotate(const double q[4], const double v[3], double out[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double r[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    for (int i = 0; i < 3; i++) {
        out[i] = r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2];
    }
}

typedef struct {
    double max_fk_err_m;
    double max_grf_err_n; /* per foot, horizontal frame, after settling */
    double min_sum_fz_n, max_sum_fz_n;
    double max_tilt_rad;      /* after 1 s */
    double max_tilt_push_rad; /* in the first second */
    double max_height_err_m;  /* trunk_'s estimate vs its set-point */
    double max_hest_err_m;    /* trunk_'s estimate vs the truth */
    double roll_end_rad;      /* mean over the last 0.5 s */
    double pitch_end_rad;
    int safe_ticks;
} stand_result_t;

/* Stand for t_s seconds; the trunk module on or off (then gravity feed-forward + PD only). */
static void stand(double t_s, int use_trunk, double roll0_push_nm, double roll_des_rad,
                  double pitch_des_rad, stand_result_t *res)
{
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    c.noise_q_rad = c.noise_qd_rad_s = c.noise_tau_nm = 0.0;
    c.noise_imu_angle_rad = c.noise_gyro_rad_s = c.noise_acc_m_s2 = 0.0;
    hyq_sim_t *sim = hyq_sim_create(&c);
    assert_non_null(sim);

    grf_config_t gc;
    trunk_config_t tc;
    jctl_config_t jc;
    grf_default_config(&gc);
    trunk_default_config(&tc);
    jctl_default_config(&jc);
    jctl_t js;
    jctl_init(&js);
    trunk_in_t tin = {{1, 1, 1, 1}, roll_des_rad, pitch_des_rad};

    memset(res, 0, sizeof *res);
    res->min_sum_fz_n = 1e9;
    int n = (int)(t_s / c.control_period_s);
    for (int k = 0; k < n; k++) {
        hyq_state_t st;
        hyq_sim_truth_t tr;
        hyq_sim_get_state(sim, &st);
        hyq_sim_get_truth(sim, &tr);
        kin_att_t att;
        kin_leg_t legs[HYQ_N_LEGS];
        double tg[HYQ_N_JOINTS];
        grf_out_t g;
        trunk_out_t to;
        assert_int_equal(kin_attitude(st.imu_quat_wxyz, KIN_G_M_S2, &att), KIN_OK);
        assert_int_equal(kin_legs_full(st.q_rad, att.g_trunk_m_s2, legs, tg), KIN_OK);
        grf_estimate_kin(&gc, legs, tg, st.tau_nm, &att, st.fault_mask, &g);
        int trc = trunk_step_kin(&tc, &tin, legs, st.qd_rad_s, st.imu_gyro_rad_s, &att, &to);
        assert_int_equal(trc, TRUNK_OK);

        jctl_ref_t ref;
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            ref.q_des_rad[j] = hyq_stand_pose_rad(j);
            ref.qd_des_rad_s[j] = 0.0;
            ref.tau_ff_nm[j] = tg[j] + (use_trunk ? to.tau_nm[j] : 0.0);
        }
        /* a roll push: extra torque on the left HAA joints for the first 0.2 s */
        if (k < 200) {
            ref.tau_ff_nm[3 * HYQ_LF] += roll0_push_nm;
            ref.tau_ff_nm[3 * HYQ_LH] += roll0_push_nm;
        }
        hyq_cmd_t cmd;
        if (jctl_step(&js, &jc, &st, &ref, st.t_us, &cmd) != 0) {
            res->safe_ticks++;
        }

        /* FK vs truth: world foot = trunk_pos + R p_trunk */
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            double pw[3];
            quat_rotate(tr.trunk_quat_wxyz, legs[leg].p_m, pw);
            for (int i = 0; i < 3; i++) {
                double e = fabs(tr.trunk_pos_m[i] + pw[i] - tr.foot_pos_m[3 * leg + i]);
                res->max_fk_err_m = fmax(res->max_fk_err_m, e);
            }
        }
        if (k * c.control_period_s <= 1.0) {
            res->max_tilt_push_rad =
                fmax(res->max_tilt_push_rad, fmax(fabs(att.roll_rad), fabs(att.pitch_rad)));
        }
        /* after settling (and after the push) */
        if (k * c.control_period_s > 1.0) {
            double sum = 0.0;
            double yaw = atan2(2 * (tr.trunk_quat_wxyz[0] * tr.trunk_quat_wxyz[3] +
                                    tr.trunk_quat_wxyz[1] * tr.trunk_quat_wxyz[2]),
                               1 - 2 * (tr.trunk_quat_wxyz[2] * tr.trunk_quat_wxyz[2] +
                                        tr.trunk_quat_wxyz[3] * tr.trunk_quat_wxyz[3]));
            for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
                assert_true(g.valid[leg]);
                const double *fw = &tr.foot_force_n[3 * leg];
                /* horizontal frame = world turned by -yaw */
                double fh[3] = {cos(yaw) * fw[0] + sin(yaw) * fw[1],
                                -sin(yaw) * fw[0] + cos(yaw) * fw[1], fw[2]};
                for (int i = 0; i < 3; i++) {
                    res->max_grf_err_n = fmax(res->max_grf_err_n, fabs(g.f_h_n[leg][i] - fh[i]));
                }
                sum += g.f_h_n[leg][2];
            }
            res->min_sum_fz_n = fmin(res->min_sum_fz_n, sum);
            res->max_sum_fz_n = fmax(res->max_sum_fz_n, sum);
            res->max_tilt_rad =
                fmax(res->max_tilt_rad, fmax(fabs(att.roll_rad), fabs(att.pitch_rad)));
            res->max_height_err_m =
                fmax(res->max_height_err_m, fabs(to.height_m - tc.height_des_m));
            double hz = tr.trunk_pos_m[2];
            for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
                hz -= tr.foot_pos_m[3 * leg + 2] / HYQ_N_LEGS;
            }
            res->max_hest_err_m = fmax(res->max_hest_err_m, fabs(to.height_m - hz));
        }
        if (k >= n - 500) {
            res->roll_end_rad += att.roll_rad / 500;
            res->pitch_end_rad += att.pitch_rad / 500;
        }
        hyq_sim_step(sim, &cmd);
    }
    hyq_sim_destroy(sim);
}

static void test_stand_truth(void **state)
{
    (void)state;
    stand_result_t r;
    stand(3.0, 1, 0.0, 0.0, 0.0, &r);
    double w = KIN_ROBOT_MASS_KG * KIN_G_M_S2;
    printf("stand 3 s (trunk VM on): FK vs truth %.3g m, GRF vs truth %.3g N per foot, sum Fz "
           "%.1f..%.1f N (weight %.1f), tilt %.3g rad, height: estimate vs truth %.3g m, vs "
           "set-point %.3g m, safe ticks %d\n",
           r.max_fk_err_m, r.max_grf_err_n, r.min_sum_fz_n, r.max_sum_fz_n, w, r.max_tilt_rad,
           r.max_hest_err_m, r.max_height_err_m, r.safe_ticks);
    assert_int_equal(r.safe_ticks, 0);
    assert_true(r.max_fk_err_m < 1e-4);
    assert_true(r.max_grf_err_n < 15.0);
    assert_true(r.min_sum_fz_n > 0.97 * w && r.max_sum_fz_n < 1.03 * w);
    assert_true(r.max_tilt_rad < 0.02);
    assert_true(r.max_hest_err_m < 1e-4);
    assert_true(r.max_height_err_m < 0.01);
}

/* A roll push on the left legs: with the trunk virtual model the robot is level again after 1 s;
 * the restoring sign is right if the tilt after settling is small. */
#define PUSH_NM (-40.0)
static void test_roll_push(void **state)
{
    (void)state;
    stand_result_t with, without;
    stand(2.5, 1, PUSH_NM, 0.0, 0.0, &with);
    stand(2.5, 0, PUSH_NM, 0.0, 0.0, &without);
    printf("roll push %.0f Nm on the left HAAs for 0.2 s: peak tilt %.3g rad with the trunk VM, "
           "%.3g without; after 1 s %.3g / %.3g rad\n",
           PUSH_NM, with.max_tilt_push_rad, without.max_tilt_push_rad, with.max_tilt_rad,
           without.max_tilt_rad);
    assert_int_equal(with.safe_ticks, 0);
    assert_true(with.max_tilt_rad < 0.03);
}

/* Closed-loop sign check of the virtual model: a roll / pitch set-point moves the trunk that way
 * (the joint PD holding the stand pose resists, so only part of it is reached). */
static void test_setpoints(void **state)
{
    (void)state;
    stand_result_t r, p;
    stand(2.0, 1, 0.0, 0.05, 0.0, &r);
    stand(2.0, 1, 0.0, 0.0, -0.05, &p);
    printf("set-points: roll_des 0.05 -> roll %.4f rad (pitch %.4f); pitch_des -0.05 -> pitch "
           "%.4f rad (roll %.4f)\n",
           r.roll_end_rad, r.pitch_end_rad, p.pitch_end_rad, p.roll_end_rad);
    assert_true(r.roll_end_rad > 0.005 && r.roll_end_rad < 0.05);
    assert_true(fabs(r.pitch_end_rad) < 0.3 * r.roll_end_rad);
    assert_true(p.pitch_end_rad < -0.005 && p.pitch_end_rad > -0.05);
    assert_true(fabs(p.roll_end_rad) < 0.3 * fabs(p.pitch_end_rad));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stand_truth),
        cmocka_unit_test(test_roll_push),
        cmocka_unit_test(test_setpoints),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
