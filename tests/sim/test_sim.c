/* Unit tests of the simulation rig (sim_rig/sim.h, sim_rig/grade.h) through its C API. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "sim_rig/grade.h"
#include "sim_rig/sim.h"
#include "tests/sim/stepping.h"

#define G_M_S2 9.81

/* ---- Independent kinematics, straight from the URDF joint origins --------------------- */
typedef struct {
    double m[3][3];
} mat3;

static mat3 mat_mul(mat3 a, mat3 b)
{
    mat3 r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
        }
    }
    return r;
}

static void mat_vec(mat3 a, const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) {
        out[i] = a.m[i][0] * v[0] + a.m[i][1] * v[1] + a.m[i][2] * v[2];
    }
}

static mat3 rot_x(double t)
{
    mat3 r = {{{1, 0, 0}, {0, cos(t), -sin(t)}, {0, sin(t), cos(t)}}};
    return r;
}
static mat3 rot_y(double t)
{
    mat3 r = {{{cos(t), 0, sin(t)}, {0, 1, 0}, {-sin(t), 0, cos(t)}}};
    return r;
}
static mat3 rot_z(double t)
{
    mat3 r = {{{cos(t), -sin(t), 0}, {sin(t), cos(t), 0}, {0, 0, 1}}};
    return r;
}
static mat3 rpy(double r, double p, double y)
{
    return mat_mul(rot_z(y), mat_mul(rot_y(p), rot_x(r)));
}

/* Foot centre in the trunk frame. URDF (locosim hyq.urdf): HAA origin (+-0.3735, +-0.207, 0)
 * rpy (0, pi/2, pi) left / (0, pi/2, 0) right; HFE origin (0.08, 0, 0) rpy (+-pi/2, 0, 0)
 * left/right; KFE origin (0.35, 0, 0); foot (0.341, 0, 0); every axis z. */
static void urdf_foot_in_trunk(int leg, const double q[3], double out[3])
{
    const int front = leg == 0 || leg == 1, left = leg == 0 || leg == 2;
    double p[3] = {front ? 0.3735 : -0.3735, left ? 0.207 : -0.207, 0.0};
    mat3 R = mat_mul(rpy(0, M_PI / 2, left ? M_PI : 0.0), rot_z(q[0]));
    const double hfe[3] = {0.08, 0, 0}, kfe[3] = {0.35, 0, 0}, foot[3] = {0.341, 0, 0};
    double d[3];
    mat_vec(R, hfe, d);
    for (int i = 0; i < 3; ++i) {
        p[i] += d[i];
    }
    R = mat_mul(R, mat_mul(rpy(left ? M_PI / 2 : -M_PI / 2, 0, 0), rot_z(q[1])));
    mat_vec(R, kfe, d);
    for (int i = 0; i < 3; ++i) {
        p[i] += d[i];
    }
    R = mat_mul(R, rot_z(q[2]));
    mat_vec(R, foot, d);
    for (int i = 0; i < 3; ++i) {
        out[i] = p[i] + d[i];
    }
}

static mat3 quat_to_mat(const double q[4])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    mat3 r = {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
               {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
               {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
    return r;
}

/* ---- A standing controller of the test's own: PD on the standing pose plus a slow integral
 * term that takes over the gravity load (so the joints end on the pose exactly). A fast one
 * (ki 1500) makes the legs fight each other through the ground: a fore-aft oscillation. -- */
typedef struct {
    double ki_nm_rad_s; /* 0: plain PD */
    double kd_nm_s_rad;
    double integral_nm[HYQ_N_JOINTS];
} stand_ctl_t;

static void stand_cmd(stand_ctl_t *c, const hyq_state_t *s, double dt_s, hyq_cmd_t *cmd)
{
    const double ki = c->ki_nm_rad_s;
    memset(cmd, 0, sizeof *cmd);
    cmd->seq = s->seq;
    cmd->state_seq = s->seq;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        const double q_des = hyq_stand_pose_rad(j);
        c->integral_nm[j] += ki * (q_des - s->q_rad[j]) * dt_s;
        cmd->mode[j] = HYQ_MODE_PD;
        cmd->q_des_rad[j] = q_des;
        cmd->kp_nm_rad[j] = 500.0;
        cmd->kd_nm_s_rad[j] = c->kd_nm_s_rad;
        cmd->tau_ff_nm[j] = c->integral_nm[j];
    }
}

static hyq_sim_config_t quiet_config(void)
{
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    c.noise_q_rad = c.noise_qd_rad_s = c.noise_tau_nm = 0.0;
    c.noise_imu_angle_rad = c.noise_gyro_rad_s = c.noise_acc_m_s2 = 0.0;
    return c;
}

static void test_total_mass(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    assert_non_null(sim);
    hyq_sim_stats_t s;
    hyq_sim_get_stats(sim, &s);
    print_message("total mass %.4f kg (URDF 84.756)\n", s.total_mass_kg);
    assert_true(fabs(s.total_mass_kg - 84.756) <= 0.001 * 84.756);
    hyq_sim_destroy(sim);
}

static void test_config_check(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    char msg[128];
    assert_int_equal(hyq_sim_config_check(&c, msg, sizeof msg), 0);
    c.friction_mu = -1.0;
    assert_int_equal(hyq_sim_config_check(&c, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "friction_mu"));
    assert_null(hyq_sim_create(&c));
    c = quiet_config();
    c.contact_stiffness_n_m = NAN;
    assert_int_equal(hyq_sim_config_check(&c, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "contact_stiffness_n_m"));
}

/* The start pose: joints read the standing pose, and ODE's feet sit where the test's own URDF
 * chain puts them (signs and zeros of every joint). */
static void test_start_pose_matches_urdf(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.start_x_m = 0.3;
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_state_t s;
    hyq_sim_truth_t t;
    hyq_sim_get_state(sim, &s);
    hyq_sim_get_truth(sim, &t);
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        assert_true(fabs(s.q_rad[j] - hyq_stand_pose_rad(j)) < 1e-9);
    }
    assert_true(fabs(t.trunk_pos_m[0] - 0.3) < 1e-12);
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        double p[3];
        urdf_foot_in_trunk(leg, &s.q_rad[3 * leg], p);
        for (int i = 0; i < 3; ++i) {
            assert_true(fabs(t.trunk_pos_m[i] + p[i] - t.foot_pos_m[3 * leg + i]) < 1e-9);
        }
        assert_true(fabs(t.foot_pos_m[3 * leg + 2] - 0.02175) < 1e-9); /* on the ground */
    }
    hyq_sim_destroy(sim);
}

static void test_standing(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    stand_ctl_t ctl = {300.0, 10.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    double fz_sum = 0.0, z_sum = 0.0, pen_max = 0.0;
    int n = 0;
    for (int k = 0; k < 6000; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        assert_int_equal(hyq_sim_step(sim, &cmd), 0);
        if (k >= 5000) {
            hyq_sim_stats_t ss;
            hyq_sim_truth_t t;
            hyq_sim_get_stats(sim, &ss);
            hyq_sim_get_truth(sim, &t);
            fz_sum += ss.contact_fz_sum_n;
            z_sum += t.trunk_pos_m[2];
            pen_max = fmax(pen_max, ss.foot_penetration_m);
            ++n;
        }
    }
    hyq_sim_stats_t ss;
    hyq_sim_get_stats(sim, &ss);
    const double fz = fz_sum / n, z = z_sum / n, mg = ss.total_mass_kg * G_M_S2;
    /* Height from the URDF chain at the standing pose, trunk level, foot sphere on z = 0. */
    double q[3], p[3];
    for (int j = 0; j < 3; ++j) {
        q[j] = hyq_stand_pose_rad(j);
    }
    urdf_foot_in_trunk(HYQ_LF, q, p);
    const double z_pred = 0.02175 - p[2];
    print_message("standing: sum Fz %.2f N vs m g %.2f N (%.3f %%); trunk z %.5f m, predicted "
                  "%.5f m (%.2f mm); foot penetration %.3f mm\n",
                  fz, mg, 100.0 * (fz - mg) / mg, z, z_pred, 1e3 * (z - z_pred), 1e3 * pen_max);
    assert_true(fabs(fz - mg) <= 0.01 * mg);
    assert_true(fabs(z - z_pred) <= 0.01);
    assert_true(pen_max <= 0.002);

    /* Foot positions from the measured angles and the trunk pose match ODE's (signs). */
    hyq_sim_truth_t t;
    hyq_sim_get_state(sim, &s);
    hyq_sim_get_truth(sim, &t);
    const mat3 R = quat_to_mat(t.trunk_quat_wxyz);
    double worst = 0.0;
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        double pt[3], pw[3];
        urdf_foot_in_trunk(leg, &s.q_rad[3 * leg], pt);
        mat_vec(R, pt, pw);
        for (int i = 0; i < 3; ++i) {
            worst = fmax(worst, fabs(t.trunk_pos_m[i] + pw[i] - t.foot_pos_m[3 * leg + i]));
        }
    }
    print_message("foot position, kinematics vs ODE: worst %.4f mm\n", 1e3 * worst);
    assert_true(worst < 1e-4);

    /* IMU at rest: specific force +g along trunk z, no rate, level. */
    print_message("IMU at rest: acc (%.4f %.4f %.4f) m/s^2, gyro |%.2e| rad/s, quat w %.6f\n",
                  s.imu_acc_m_s2[0], s.imu_acc_m_s2[1], s.imu_acc_m_s2[2],
                  fabs(s.imu_gyro_rad_s[0]) + fabs(s.imu_gyro_rad_s[1]) + fabs(s.imu_gyro_rad_s[2]),
                  s.imu_quat_wxyz[0]);
    assert_true(fabs(s.imu_acc_m_s2[2] - G_M_S2) < 0.02);
    assert_true(fabs(s.imu_acc_m_s2[0]) < 0.05 && fabs(s.imu_acc_m_s2[1]) < 0.05);
    assert_true(fabs(s.imu_gyro_rad_s[0]) + fabs(s.imu_gyro_rad_s[1]) < 1e-3);
    assert_true(fabs(s.imu_quat_wxyz[0] - 1.0) < 1e-4);
    hyq_sim_destroy(sim);
}

static void test_drop(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.start_drop_m = 0.3;
    hyq_sim_t *sim = hyq_sim_create(&c);
    /* Plain PD: an integral term fights itself once the feet land where the pose does not put
     * them (the four legs close a loop through the ground). */
    stand_ctl_t ctl = {0.0, 20.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    hyq_sim_truth_t t;
    double qd_max = 0.0, v_max = 0.0, acc_fall_max = 0.0;
    for (int k = 0; k < 6000; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        hyq_sim_step(sim, &cmd);
        hyq_sim_get_state(sim, &s);
        hyq_sim_get_truth(sim, &t);
        if (k >= 1 && k < 200) { /* free fall (touchdown after 247 ms): specific force 0 */
            for (int i = 0; i < 3; ++i) {
                acc_fall_max = fmax(acc_fall_max, fabs(s.imu_acc_m_s2[i]));
            }
        }
        for (int j = 0; j < HYQ_N_JOINTS; ++j) {
            assert_true(isfinite(s.q_rad[j]) && isfinite(s.qd_rad_s[j]));
            qd_max = fmax(qd_max, fabs(s.qd_rad_s[j]));
        }
        for (int i = 0; i < 3; ++i) {
            assert_true(isfinite(t.trunk_pos_m[i]));
            v_max = fmax(v_max, fabs(t.trunk_vel_m_s[i]));
        }
    }
    hyq_sim_stats_t ss;
    hyq_sim_get_stats(sim, &ss);
    double v_end = 0.0;
    for (int i = 0; i < 3; ++i) {
        v_end = fmax(v_end, fmax(fabs(t.trunk_vel_m_s[i]), fabs(t.trunk_omega_rad_s[i])));
    }
    print_message("drop 0.3 m: max |qd| %.2f rad/s, max |v| %.3f m/s, after 6 s |v|,|w| < %.5f, "
                  "trunk z %.4f (stand %.4f), max foot penetration %.2f mm\n",
                  qd_max, v_max, v_end, t.trunk_pos_m[2], ss.stand_height_m,
                  1e3 * ss.max_foot_penetration_m);
    print_message("IMU in free fall: |specific force| <= %.2e m/s^2\n", acc_fall_max);
    assert_true(acc_fall_max < 1e-6);
    assert_true(qd_max < 30.0);
    assert_true(v_max < 3.5); /* free fall from 0.3 m: 2.43 m/s */
    assert_true(v_end < 0.01);
    assert_true(fabs(t.trunk_pos_m[2] - ss.stand_height_m) < 0.03); /* PD sags under load */
    hyq_sim_destroy(sim);
}

static void run_stepping(hyq_sim_t *sim, int steps)
{
    hyq_state_t s;
    hyq_cmd_t cmd;
    for (int k = 0; k < steps; ++k) {
        hyq_sim_get_state(sim, &s);
        stepping_cmd(&s, &cmd);
        hyq_sim_step(sim, &cmd);
    }
}

static void test_deterministic(void **st)
{
    (void)st;
    hyq_sim_config_t c;
    hyq_sim_config_default(&c); /* noise on */
    c.seed = 42;
    c.start_x_jitter_m = 0.05;
    c.obstacle_height_m = 0.11;
    c.obstacle_distance_m = 0.6;
    hyq_sim_t *a = hyq_sim_create(&c);
    hyq_sim_t *b = hyq_sim_create(&c);
    run_stepping(a, 10000);
    run_stepping(b, 10000);
    hyq_state_t sa, sb;
    hyq_sim_truth_t ta, tb;
    hyq_sim_get_state(a, &sa);
    hyq_sim_get_state(b, &sb);
    hyq_sim_get_truth(a, &ta);
    hyq_sim_get_truth(b, &tb);
    assert_int_equal(sa.t_us, 10000000);
    assert_memory_equal(&sa, &sb, sizeof sa);
    assert_memory_equal(&ta, &tb, sizeof ta);

    c.seed = 43; /* another seed: other noise and another start */
    hyq_sim_t *d = hyq_sim_create(&c);
    hyq_sim_stats_t s1, s2;
    hyq_sim_get_stats(a, &s1);
    hyq_sim_get_stats(d, &s2);
    assert_true(s1.start_x_m != s2.start_x_m);
    assert_true(s1.start_x_m >= 0.0 && s1.start_x_m < 0.05);
    run_stepping(d, 10);
    hyq_sim_get_state(d, &sb);
    hyq_sim_get_state(a, &sa);
    assert_true(sb.q_rad[0] != sa.q_rad[0]);
    hyq_sim_destroy(a);
    hyq_sim_destroy(b);
    hyq_sim_destroy(d);
}

static void test_refused_commands(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_state_t s;
    hyq_cmd_t cmd;
    hyq_sim_get_state(sim, &s);
    stepping_cmd(&s, &cmd);
    cmd.q_des_rad[1] = NAN;
    cmd.mode[4] = 7;
    cmd.kd_nm_s_rad[7] = INFINITY;
    cmd.kp_nm_rad[8] = -5.0;
    cmd.mode[10] = HYQ_MODE_TORQUE;
    cmd.tau_ff_nm[10] = NAN;
    cmd.q_des_rad[11] = NAN; /* ignored: torque mode uses tau_ff only */
    cmd.mode[11] = HYQ_MODE_TORQUE;
    assert_int_equal(hyq_sim_step(sim, &cmd), 5);
    assert_int_equal(hyq_sim_step(sim, &cmd), 5);
    hyq_sim_stats_t ss;
    hyq_sim_get_stats(sim, &ss);
    assert_int_equal(ss.refused_joint_cmds, 10);
    hyq_sim_get_state(sim, &s);
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        assert_true(isfinite(s.q_rad[j]) && isfinite(s.tau_nm[j]));
    }
    hyq_sim_destroy(sim);
}

/* A refused joint command is the safe mode: bit-identical to commanding MODE_SAFE there. */
static void test_refused_is_safe(void **st)
{
    (void)st;
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    hyq_sim_t *a = hyq_sim_create(&c);
    hyq_sim_t *b = hyq_sim_create(&c);
    hyq_state_t sa, sb;
    hyq_cmd_t ca, cb;
    for (int k = 0; k < 500; ++k) {
        hyq_sim_get_state(a, &sa);
        hyq_sim_get_state(b, &sb);
        stepping_cmd(&sa, &ca);
        stepping_cmd(&sb, &cb);
        ca.mode[2] = 9;        /* unknown mode */
        ca.tau_ff_nm[7] = NAN; /* PD with a NaN */
        cb.mode[2] = HYQ_MODE_SAFE;
        cb.mode[7] = HYQ_MODE_SAFE;
        assert_int_equal(hyq_sim_step(a, &ca), 2);
        assert_int_equal(hyq_sim_step(b, &cb), 0);
    }
    hyq_sim_get_state(a, &sa);
    hyq_sim_get_state(b, &sb);
    assert_memory_equal(&sa, &sb, sizeof sa);
    hyq_sim_destroy(a);
    hyq_sim_destroy(b);
}

/* MODE_SAFE everywhere: the robot sinks on the damped joints (no free fall), and the
 * measured torque is the damping torque -d qd through the valve lag. */
static void test_safe_mode_sinks_damped(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_state_t s;
    hyq_sim_truth_t t;
    double vz_min = 0.0;
    for (int k = 0; k < 300; ++k) {
        hyq_sim_step(sim, NULL);
        hyq_sim_get_truth(sim, &t);
        vz_min = fmin(vz_min, t.trunk_vel_m_s[2]);
    }
    hyq_sim_get_state(sim, &s);
    print_message("safe mode: trunk sinks at up to %.3f m/s, z %.3f m after 0.3 s; knee LF "
                  "qd %.3f rad/s, tau %.2f N m\n",
                  vz_min, t.trunk_pos_m[2], s.qd_rad_s[2], s.tau_nm[2]);
    assert_true(vz_min > -1.0);  /* free fall would be -2.9 m/s after 0.3 s */
    assert_true(vz_min < -0.01); /* but it does sink */
    /* Damping opposes the motion. */
    assert_true(s.tau_nm[2] * s.qd_rad_s[2] < 0.0);

    /* Left in safe mode the robot collapses: graded as fallen. */
    hyq_grade_t g;
    hyq_grade_init(&g, sim);
    for (int k = 0; k < 3000; ++k) {
        hyq_sim_step(sim, NULL);
        hyq_grade_update(&g, sim);
    }
    hyq_sim_get_truth(sim, &t);
    print_message("safe mode, 3.3 s: trunk z %.3f m (lowest %.3f), trunk on the ground %d, "
                  "fell %d\n",
                  t.trunk_pos_m[2], g.min_trunk_height_m, g.trunk_touched_ground,
                  hyq_grade_fell(&g));
    /* It folds onto the knee stops (trunk about 0.32 m up) instead of lying down: graded as
     * a fall through the collapse rule. */
    assert_true(g.min_trunk_height_m < HYQ_GRADE_MIN_TRUNK_HEIGHT_M);
    assert_true(hyq_grade_fell(&g));
    assert_false(hyq_grade_success(&g));
    hyq_sim_destroy(sim);
}

/* Noise sd as configured (IMU at rest: in test_standing). */
static void test_imu_and_noise(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_cmd_t cmd;

    /* Noise: a robot hanging still is not needed; the noise is the difference of two sims
     * with the same physics (noise never feeds back: the valve PD uses true angles). */
    hyq_sim_config_t cn;
    hyq_sim_config_default(&cn);
    hyq_sim_t *noisy = hyq_sim_create(&cn);
    hyq_sim_t *exact = hyq_sim_create(&c);
    double sq_q = 0.0, sq_tau = 0.0, sq_acc = 0.0;
    int n = 0;
    hyq_state_t sn, se;
    for (int k = 0; k < 1000; ++k) {
        hyq_sim_get_state(exact, &se);
        stepping_cmd(&se, &cmd); /* same command for both: open loop */
        hyq_sim_step(noisy, &cmd);
        hyq_sim_step(exact, &cmd);
        hyq_sim_get_state(noisy, &sn);
        hyq_sim_get_state(exact, &se);
        for (int j = 0; j < HYQ_N_JOINTS; ++j) {
            sq_q += (sn.q_rad[j] - se.q_rad[j]) * (sn.q_rad[j] - se.q_rad[j]);
            sq_tau += (sn.tau_nm[j] - se.tau_nm[j]) * (sn.tau_nm[j] - se.tau_nm[j]);
            ++n;
        }
        for (int i = 0; i < 3; ++i) {
            sq_acc += (sn.imu_acc_m_s2[i] - se.imu_acc_m_s2[i]) *
                      (sn.imu_acc_m_s2[i] - se.imu_acc_m_s2[i]);
        }
    }
    const double sd_q = sqrt(sq_q / n), sd_tau = sqrt(sq_tau / n);
    const double sd_acc = sqrt(sq_acc / (3.0 * 1000.0));
    print_message("noise sd: q %.3e rad (set %.1e), tau %.3f N m (set %.2f), acc %.4f m/s^2 "
                  "(set %.3f)\n",
                  sd_q, cn.noise_q_rad, sd_tau, cn.noise_tau_nm, sd_acc, cn.noise_acc_m_s2);
    assert_true(fabs(sd_q / cn.noise_q_rad - 1.0) < 0.05);
    assert_true(fabs(sd_tau / cn.noise_tau_nm - 1.0) < 0.05);
    assert_true(fabs(sd_acc / cn.noise_acc_m_s2 - 1.0) < 0.08);
    hyq_sim_destroy(noisy);
    hyq_sim_destroy(exact);
}

/* Gyro = trunk angular velocity in the trunk frame: compare with the rate of the true
 * orientation, w_body = 2 conj(q) dq/dt, over the open-loop stepping (the trunk rocks). */
static void test_gyro_frame(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_state_t s0, s1;
    hyq_sim_truth_t t0, t1;
    hyq_cmd_t cmd;
    double err_max = 0.0, w_max = 0.0;
    hyq_sim_get_state(sim, &s0);
    hyq_sim_get_truth(sim, &t0);
    for (int k = 0; k < 2000; ++k) {
        stepping_cmd(&s0, &cmd);
        hyq_sim_step(sim, &cmd);
        hyq_sim_get_state(sim, &s1);
        hyq_sim_get_truth(sim, &t1);
        const double *a = t0.trunk_quat_wxyz, *b = t1.trunk_quat_wxyz;
        const double dt = c.control_period_s;
        /* conj(a) * (b - a) / dt, vector part, times 2 */
        const double dq[4] = {(b[0] - a[0]) / dt, (b[1] - a[1]) / dt, (b[2] - a[2]) / dt,
                              (b[3] - a[3]) / dt};
        const double w[3] = {
            2.0 * (a[0] * dq[1] - a[1] * dq[0] - a[2] * dq[3] + a[3] * dq[2]),
            2.0 * (a[0] * dq[2] + a[1] * dq[3] - a[2] * dq[0] - a[3] * dq[1]),
            2.0 * (a[0] * dq[3] - a[1] * dq[2] + a[2] * dq[1] - a[3] * dq[0]),
        };
        for (int i = 0; i < 3; ++i) {
            /* ODE moves the orientation with the new rate: compare with the later sample. */
            err_max = fmax(err_max, fabs(w[i] - s1.imu_gyro_rad_s[i]));
            w_max = fmax(w_max, fabs(s1.imu_gyro_rad_s[i]));
        }
        s0 = s1;
        t0 = t1;
    }
    print_message("gyro vs orientation rate: worst %.2e rad/s (rates up to %.3f rad/s)\n", err_max,
                  w_max);
    assert_true(w_max > 0.05);
    assert_true(err_max < 1e-6); /* a world-frame rate would be off by tilt x rate, ~1e-3 */
    hyq_sim_destroy(sim);
}

/* Two physics substeps per control period: standing still works and gives the same load. */
static void test_substeps(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.physics_substeps = 2;
    hyq_sim_t *sim = hyq_sim_create(&c);
    stand_ctl_t ctl = {300.0, 10.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    for (int k = 0; k < 2000; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        hyq_sim_step(sim, &cmd);
    }
    hyq_sim_stats_t ss;
    hyq_sim_get_stats(sim, &ss);
    assert_true(fabs(ss.sim_time_s - 2.0) < 1e-9);
    assert_true(fabs(ss.contact_fz_sum_n - ss.total_mass_kg * G_M_S2) < 0.01 * 831.0);
    hyq_sim_destroy(sim);
}

/* The ODE settings (docs/performance.md): bad values are refused by name; every solver and
 * space stands with the load of the robot's weight, and the hinge error stays small. */
static void test_ode_settings(void **st)
{
    (void)st;
    char msg[128];
    const struct {
        int field;
        int value;
        const char *name;
    } bad[] = {{0, 2, "ode_solver"},
               {1, 0, "quickstep_iterations"},
               {2, 3, "ode_space"},
               {3, 5, "max_contacts_per_pair"},
               {3, 0, "max_contacts_per_pair"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        hyq_sim_config_t c = quiet_config();
        int *f[] = {&c.ode_solver, &c.quickstep_iterations, &c.ode_space, &c.max_contacts_per_pair};
        *f[bad[i].field] = bad[i].value;
        assert_int_equal(hyq_sim_config_check(&c, msg, sizeof msg), -1);
        assert_non_null(strstr(msg, bad[i].name));
        assert_null(hyq_sim_create(&c));
    }
    hyq_sim_config_t c = quiet_config();
    c.quickstep_sor = 2.0;
    assert_int_equal(hyq_sim_config_check(&c, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "quickstep_sor"));

    const int solver[] = {HYQ_SIM_SOLVER_STEP, HYQ_SIM_SOLVER_QUICKSTEP, HYQ_SIM_SOLVER_STEP,
                          HYQ_SIM_SOLVER_STEP};
    const int space[] = {HYQ_SIM_SPACE_SIMPLE, HYQ_SIM_SPACE_SIMPLE, HYQ_SIM_SPACE_HASH,
                         HYQ_SIM_SPACE_QUADTREE};
    for (int v = 0; v < 4; ++v) {
        c = quiet_config();
        c.ode_solver = solver[v];
        c.ode_space = space[v];
        c.quickstep_iterations = 50;
        hyq_sim_t *sim = hyq_sim_create(&c);
        assert_non_null(sim);
        stand_ctl_t ctl = {300.0, 10.0, {0}};
        hyq_state_t s;
        hyq_cmd_t cmd;
        for (int k = 0; k < 2000; ++k) {
            hyq_sim_get_state(sim, &s);
            stand_cmd(&ctl, &s, c.control_period_s, &cmd);
            hyq_sim_step(sim, &cmd);
        }
        hyq_sim_stats_t ss;
        hyq_sim_get_stats(sim, &ss);
        double anchor_m = -1.0, axis_rad = -1.0;
        hyq_sim_get_joint_error(sim, &anchor_m, &axis_rad);
        print_message("solver %d space %d: sum Fz / m g %.5f, hinge error %.2e m %.2e rad\n",
                      solver[v], space[v], ss.contact_fz_sum_n / (ss.total_mass_kg * G_M_S2),
                      anchor_m, axis_rad);
        assert_true(fabs(ss.contact_fz_sum_n - ss.total_mass_kg * G_M_S2) < 0.01 * 831.0);
        assert_true(anchor_m >= 0.0 && anchor_m < 1e-3);
        assert_true(axis_rad >= 0.0 && axis_rad < 0.02);
        hyq_sim_destroy(sim);
    }
}

/* Measured torque = the valve's lag of the command, saturated at the limit. */
static void test_valve_lag(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        cmd.mode[j] = HYQ_MODE_TORQUE;
    }
    cmd.tau_ff_nm[0] = 100.0;
    cmd.tau_ff_nm[1] = 1000.0; /* saturates */
    hyq_state_t s;
    for (int k = 1; k <= 20; ++k) {
        hyq_sim_step(sim, &cmd);
        hyq_sim_get_state(sim, &s);
        const double f = 1.0 - exp(-(double)k * c.control_period_s / c.valve_time_constant_s);
        assert_true(fabs(s.tau_nm[0] - 100.0 * f) < 1e-9);
        assert_true(fabs(s.tau_nm[1] - HYQ_TORQUE_LIMIT_NM * f) < 1e-9);
        if (k == 5) {
            print_message("valve: %.3f N m after one time constant (63.2 %% of 100)\n",
                          s.tau_nm[0]);
        }
    }
    hyq_sim_destroy(sim);
}

static void test_edge_clearance(void **st)
{
    (void)st;
    const double c1[3] = {1.05, 0.1, 0.11};
    assert_true(fabs(hyq_grade_sphere_edge_clearance(c1, 0.02, 1.0, 0.11, 0.5) - 0.03) < 1e-12);
    const double c2[3] = {0.97, 0.0, 0.15}; /* 3 cm before, 4 cm above: 5 cm from the edge */
    assert_true(fabs(hyq_grade_sphere_edge_clearance(c2, 0.02, 1.0, 0.11, 0.5) - 0.03) < 1e-12);
    const double c3[3] = {1.0, 0.8, 0.11}; /* beyond the end of the edge, 0.3 m along y */
    assert_true(fabs(hyq_grade_sphere_edge_clearance(c3, 0.0, 1.0, 0.11, 0.5) - 0.3) < 1e-12);
}

/* A robot standing still on flat ground: graded as not fallen; on a platform scene it has no
 * feet on the platform, hence no success. */
static void test_grade_standing(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.obstacle_height_m = 0.11;
    c.obstacle_distance_m = 0.6;
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_grade_t g;
    hyq_grade_init(&g, sim);
    stand_ctl_t ctl = {300.0, 10.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    for (int k = 0; k < 500; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        hyq_sim_step(sim, &cmd);
        hyq_grade_update(&g, sim);
    }
    assert_false(hyq_grade_fell(&g));
    assert_int_equal(hyq_grade_feet_on_platform(&g), 0);
    assert_false(hyq_grade_success(&g));
    assert_true(g.max_abs_pitch_rad < 0.01 && g.max_abs_roll_rad < 0.01);
    assert_int_equal(g.shank_contacts, 0);
    assert_true(fabs(g.sim_time_s - 0.5) < 1e-9);
    hyq_sim_destroy(sim);
}

/* Dropped with the hind feet 3 cm before the face of an 11 cm platform that reaches under the
 * front feet: the front feet end on the top, the hind feet on the ground, and the hind shanks
 * (knees forward) land on the edge, which the contact classes and the grade must see. */
static void test_grade_shank_on_edge(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.obstacle_height_m = 0.11;
    c.start_drop_m = 0.16;
    hyq_sim_t *probe = hyq_sim_create(&c);
    hyq_sim_truth_t t;
    hyq_sim_get_truth(probe, &t);
    c.obstacle_distance_m = t.foot_pos_m[3 * HYQ_LH] + 0.03;
    hyq_sim_destroy(probe);
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_grade_t g;
    hyq_grade_init(&g, sim);
    stand_ctl_t ctl = {0.0, 20.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    for (int k = 0; k < 2000; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        hyq_sim_step(sim, &cmd);
        hyq_grade_update(&g, sim);
    }
    print_message("shank on edge: %d shank contacts (%d on the platform), feet on platform %d, "
                  "hind clearance %.2f mm\n",
                  g.shank_contacts, g.shank_platform_contacts, hyq_grade_feet_on_platform(&g),
                  1e3 * g.edge_clearance_m[HYQ_LH]);
    assert_true(g.shank_platform_contacts >= 2);
    assert_true(g.nonfoot_touched_platform);
    assert_int_equal(g.last_surface[HYQ_LF], HYQ_SIM_TOUCH_PLATFORM);
    assert_int_equal(g.last_surface[HYQ_RF], HYQ_SIM_TOUCH_PLATFORM);
    assert_int_equal(g.last_surface[HYQ_LH], HYQ_SIM_TOUCH_GROUND);
    assert_int_equal(g.last_surface[HYQ_RH], HYQ_SIM_TOUCH_GROUND);
    assert_int_equal(hyq_grade_feet_on_platform(&g), 2);
    assert_true(g.edge_passed[HYQ_LH] && g.edge_clearance_m[HYQ_LH] > 0.0);
    assert_false(g.edge_passed[HYQ_LF]); /* front feet start 0.7 m past the face */
    assert_false(hyq_grade_success(&g));
    hyq_sim_destroy(sim);
}

/* Standing with the front feet pressed 4 mm into the face of an 11 cm platform: they touch the
 * platform (its face) and the ground, but they have not stepped up, so the grade must not count
 * them on the platform (it did, before the on-top rule). */
static void test_grade_foot_against_face(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    c.obstacle_height_m = 0.11;
    hyq_sim_t *probe = hyq_sim_create(&c);
    hyq_sim_truth_t t;
    hyq_sim_get_truth(probe, &t);
    c.obstacle_distance_m = t.foot_pos_m[3 * HYQ_LF] + 0.02175 - 0.004;
    hyq_sim_destroy(probe);
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_grade_t g;
    hyq_grade_init(&g, sim);
    stand_ctl_t ctl = {0.0, 20.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    hyq_sim_contacts_t contacts;
    int face_touches = 0;
    for (int k = 0; k < 500; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c.control_period_s, &cmd);
        /* HFE < 0 swings the thigh forward: press the front feet into the face. */
        cmd.tau_ff_nm[3 * HYQ_LF + HYQ_HFE] -= 40.0;
        cmd.tau_ff_nm[3 * HYQ_RF + HYQ_HFE] -= 40.0;
        hyq_sim_step(sim, &cmd);
        hyq_grade_update(&g, sim);
        hyq_sim_get_contacts(sim, &contacts);
        face_touches += (contacts.foot[HYQ_LF] & HYQ_SIM_TOUCH_PLATFORM) != 0;
        /* Stop on a period with LF on the face: the grade's last surface is decided now. */
        if (k > 50 && (contacts.foot[HYQ_LF] & HYQ_SIM_TOUCH_PLATFORM)) {
            break;
        }
    }
    print_message("front foot on the face in %d periods\n", face_touches);
    assert_true(contacts.foot[HYQ_LF] & HYQ_SIM_TOUCH_PLATFORM); /* really on the face */
    assert_int_equal(g.last_surface[HYQ_LF], HYQ_SIM_TOUCH_GROUND);
    assert_int_equal(g.last_surface[HYQ_RF], HYQ_SIM_TOUCH_GROUND);
    assert_int_equal(hyq_grade_feet_on_platform(&g), 0);
    hyq_sim_destroy(sim);
}

/* Stands the robot with the PD + integral law for n steps; returns the mean vertical contact
 * force of the last 500 and of the front feet, the feet's mean x (front, hind) from the truth. */
static void stand_for(hyq_sim_t *sim, int n, double *fz, double *fz_front, double *x_front,
                      double *x_hind)
{
    const hyq_sim_config_t *c = hyq_sim_get_config(sim);
    stand_ctl_t ctl = {300.0, 10.0, {0}};
    hyq_state_t s;
    hyq_cmd_t cmd;
    double sum = 0.0, front = 0.0, xf = 0.0, xh = 0.0;
    int m = 0;
    for (int k = 0; k < n; ++k) {
        hyq_sim_get_state(sim, &s);
        stand_cmd(&ctl, &s, c->control_period_s, &cmd);
        hyq_sim_step(sim, &cmd);
        if (k >= n - 500) {
            hyq_sim_stats_t ss;
            hyq_sim_truth_t t;
            hyq_sim_get_stats(sim, &ss);
            hyq_sim_get_truth(sim, &t);
            sum += ss.contact_fz_sum_n;
            front += t.foot_force_n[3 * HYQ_LF + 2] + t.foot_force_n[3 * HYQ_RF + 2];
            xf += 0.5 * (t.foot_pos_m[3 * HYQ_LF] + t.foot_pos_m[3 * HYQ_RF]) - t.trunk_pos_m[0];
            xh += 0.5 * (t.foot_pos_m[3 * HYQ_LH] + t.foot_pos_m[3 * HYQ_RH]) - t.trunk_pos_m[0];
            ++m;
        }
    }
    *fz = sum / m;
    *fz_front = front / m;
    *x_front = xf / m;
    *x_hind = xh / m;
}

/* A 10 kg payload 0.2 m ahead of the trunk's COM: the mass counts, the start pose is the same,
 * the robot's weight rises by m g and the front feet take the share the lever says; the IMU
 * (at the URDF COM, not the moved body COM) still reads g at rest. */
static void test_payload(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *bare = hyq_sim_create(&c);
    c.payload_kg = 10.0;
    c.payload_x_m = 0.2;
    hyq_sim_t *sim = hyq_sim_create(&c);
    hyq_sim_stats_t s0, s1;
    hyq_sim_get_stats(bare, &s0);
    hyq_sim_get_stats(sim, &s1);
    assert_true(fabs(s1.total_mass_kg - s0.total_mass_kg - 10.0) < 1e-9);
    hyq_sim_truth_t t0, t1;
    hyq_sim_get_truth(bare, &t0);
    hyq_sim_get_truth(sim, &t1);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs(t0.trunk_pos_m[i] - t1.trunk_pos_m[i]) < 1e-12);
    }
    for (int i = 0; i < 3 * HYQ_N_LEGS; ++i) {
        assert_true(fabs(t0.foot_pos_m[i] - t1.foot_pos_m[i]) < 1e-12);
    }
    double fz0, ff0, xf0, xh0, fz1, ff1, xf1, xh1;
    stand_for(bare, 3000, &fz0, &ff0, &xf0, &xh0);
    stand_for(sim, 3000, &fz1, &ff1, &xf1, &xh1);
    /* The payload's weight on the front pair: the lever from the hind feet to the payload
     * (trunk COM x 0.01 + 0.2 in the trunk frame) over the front-hind span. */
    const double w = 10.0 * G_M_S2;
    const double front_pred = w * (0.01 + 0.2 - xh1) / (xf1 - xh1);
    print_message("payload 10 kg at +0.2 m: sum Fz %+.2f N (m g %.2f), front %+.2f N (lever "
                  "%.2f)\n",
                  fz1 - fz0, w, ff1 - ff0, front_pred);
    assert_true(fabs(fz1 - s1.total_mass_kg * G_M_S2) < 0.01 * fz1);
    assert_true(fabs((fz1 - fz0) - w) < 0.02 * w);
    assert_true(fabs((ff1 - ff0) - front_pred) < 0.1 * front_pred);
    hyq_state_t st1;
    hyq_sim_get_state(sim, &st1);
    assert_true(fabs(st1.imu_acc_m_s2[2] - G_M_S2) < 0.02);
    assert_true(fabs(st1.imu_acc_m_s2[0]) < 0.05 && fabs(st1.imu_acc_m_s2[1]) < 0.05);
    hyq_sim_destroy(bare);
    hyq_sim_destroy(sim);
}

/* A platform 5 cm high whose face is 1 cm ahead of the front feet: turned by +1 deg about the
 * point on the trunk's path (y = 0) the face moves 0.56 cm towards the left foot (y = +0.32 m),
 * not enough; by +3 deg 1.7 cm, and the left front foot touches it, the right one not; -3 deg
 * the other way round. The platform frame maps a point of the turned face onto x = face. */
static void test_platform_yaw(void **st)
{
    (void)st;
    hyq_sim_config_t c = quiet_config();
    hyq_sim_t *flat = hyq_sim_create(&c);
    hyq_sim_truth_t t;
    hyq_sim_get_truth(flat, &t);
    hyq_sim_destroy(flat);
    const double r_foot = 0.02175;
    c.obstacle_height_m = 0.05;
    c.obstacle_distance_m = t.foot_pos_m[3 * HYQ_LF] + r_foot + 0.01;
    const double yaw[] = {0.0, 1.0, 3.0, -3.0};
    const int lf[] = {0, 0, 1, 0}, rf[] = {0, 0, 0, 1};
    for (int i = 0; i < 4; ++i) {
        c.obstacle_yaw_deg = yaw[i];
        hyq_sim_t *sim = hyq_sim_create(&c);
        hyq_grade_t g;
        hyq_grade_init(&g, sim);
        hyq_sim_step(sim, NULL);
        hyq_grade_update(&g, sim);
        hyq_sim_contacts_t k;
        hyq_sim_get_contacts(sim, &k);
        assert_int_equal((k.foot[HYQ_LF] & HYQ_SIM_TOUCH_PLATFORM) != 0, lf[i]);
        assert_int_equal((k.foot[HYQ_RF] & HYQ_SIM_TOUCH_PLATFORM) != 0, rf[i]);
        assert_int_equal(g.touched_platform[HYQ_LF], lf[i]);
        assert_int_equal((k.foot[HYQ_LH] | k.foot[HYQ_RH]) & HYQ_SIM_TOUCH_PLATFORM, 0);
        hyq_sim_destroy(sim);
    }
    const double p[3] = {0.7, 0.2, 0.1};
    double q[3];
    c.obstacle_yaw_deg = 0.0;
    hyq_sim_platform_point(&c, p, q);
    assert_memory_equal(p, q, sizeof p);
    c.obstacle_yaw_deg = 20.0;
    const double a = 20.0 * M_PI / 180.0, along = 0.4;
    const double on_face[3] = {c.obstacle_distance_m - along * sin(a), along * cos(a), 0.03};
    hyq_sim_platform_point(&c, on_face, q);
    assert_true(fabs(q[0] - c.obstacle_distance_m) < 1e-12 && fabs(q[1] - along) < 1e-12);
    assert_true(q[2] == 0.03);
}

/* noise_scale multiplies every sd: 2 doubles the joint angle noise, 0 gives exact sensors. */
static void test_noise_scale(void **st)
{
    (void)st;
    hyq_sim_config_t ce = quiet_config(), c2, c0;
    hyq_sim_config_default(&c2);
    c2.noise_scale = 2.0;
    c0 = c2;
    c0.noise_scale = 0.0;
    hyq_sim_t *exact = hyq_sim_create(&ce), *n2 = hyq_sim_create(&c2), *n0 = hyq_sim_create(&c0);
    hyq_cmd_t cmd;
    hyq_state_t se, s2, s0;
    double sq = 0.0, sq_gyro = 0.0;
    int n = 0, same = 1;
    for (int k = 0; k < 500; ++k) {
        hyq_sim_get_state(exact, &se);
        stepping_cmd(&se, &cmd);
        hyq_sim_step(exact, &cmd);
        hyq_sim_step(n2, &cmd);
        hyq_sim_step(n0, &cmd);
        hyq_sim_get_state(exact, &se);
        hyq_sim_get_state(n2, &s2);
        hyq_sim_get_state(n0, &s0);
        for (int j = 0; j < HYQ_N_JOINTS; ++j) {
            sq += (s2.q_rad[j] - se.q_rad[j]) * (s2.q_rad[j] - se.q_rad[j]);
            ++n;
        }
        for (int i = 0; i < 3; ++i) {
            sq_gyro += (s2.imu_gyro_rad_s[i] - se.imu_gyro_rad_s[i]) *
                       (s2.imu_gyro_rad_s[i] - se.imu_gyro_rad_s[i]);
        }
        same = same && !memcmp(&s0, &se, sizeof se);
    }
    const double sd_q = sqrt(sq / n), sd_gyro = sqrt(sq_gyro / 1500.0);
    print_message("noise scale 2: q sd %.3e rad (2 x %.1e), gyro sd %.3e rad/s (2 x %.1e)\n", sd_q,
                  c2.noise_q_rad, sd_gyro, c2.noise_gyro_rad_s);
    assert_true(fabs(sd_q / (2.0 * c2.noise_q_rad) - 1.0) < 0.06);
    assert_true(fabs(sd_gyro / (2.0 * c2.noise_gyro_rad_s) - 1.0) < 0.08);
    assert_true(same);
    hyq_sim_destroy(exact);
    hyq_sim_destroy(n2);
    hyq_sim_destroy(n0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_total_mass),
        cmocka_unit_test(test_config_check),
        cmocka_unit_test(test_start_pose_matches_urdf),
        cmocka_unit_test(test_standing),
        cmocka_unit_test(test_drop),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_refused_commands),
        cmocka_unit_test(test_valve_lag),
        cmocka_unit_test(test_edge_clearance),
        cmocka_unit_test(test_grade_standing),
        cmocka_unit_test(test_grade_shank_on_edge),
        cmocka_unit_test(test_grade_foot_against_face),
        cmocka_unit_test(test_refused_is_safe),
        cmocka_unit_test(test_safe_mode_sinks_damped),
        cmocka_unit_test(test_imu_and_noise),
        cmocka_unit_test(test_gyro_frame),
        cmocka_unit_test(test_substeps),
        cmocka_unit_test(test_ode_settings),
        cmocka_unit_test(test_payload),
        cmocka_unit_test(test_platform_yaw),
        cmocka_unit_test(test_noise_scale),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
