/* trunk_: virtual model over the stance legs. Sign of the restoring moments, sum of forces,
 * zero for swing legs, the height estimate and its rate, and consistency with grf_. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/grf.h"
#include "firmware/trunk.h"
#include "tests/fw_kin/test_util.h"

typedef struct {
    trunk_config_t cfg;
    trunk_in_t in;
    double q[HYQ_N_JOINTS], qd[HYQ_N_JOINTS], gyro[3];
    kin_att_t att;
    trunk_out_t out;
} fx_t;

static void fx_init(fx_t *f, double roll, double pitch)
{
    memset(f, 0, sizeof *f);
    trunk_default_config(&f->cfg);
    /* the height loop on (the trot holds the height kinematically: 0 by default) */
    f->cfg.kp_height_n_m = 2500.0;
    f->cfg.kd_height_n_s_m = 400.0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        f->in.stance[i] = 1;
    }
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        f->q[j] = hyq_stand_pose_rad(j);
    }
    double quat[4];
    tu_quat_rpy(roll, pitch, 0.3, quat);
    assert_int_equal(kin_attitude(quat, KIN_G_M_S2, &f->att), KIN_OK);
}

static int fx_step(fx_t *f)
{
    return trunk_step(&f->cfg, &f->in, f->q, f->qd, f->gyro, &f->att, &f->out);
}

/* net moments of the vertical foot forces about the COM, horizontal frame */
static void moments(const fx_t *f, double *mx, double *my, double *fz)
{
    double com_h[3];
    kin_trunk_to_h(&f->att, f->cfg.com_trunk_m, com_h);
    *mx = *my = *fz = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double p[3], ph[3];
        kin_fk(leg, &f->q[3 * leg], p);
        kin_trunk_to_h(&f->att, p, ph);
        double fl = f->out.f_h_n[leg][2];
        *mx += (ph[1] - com_h[1]) * fl;
        *my -= (ph[0] - com_h[0]) * fl;
        *fz += fl;
    }
}

/* Gradient of the weighted least-squares cost at the module's forces, per stance leg: zero at
 * the optimum (up to the ridge), whatever the number of stance legs. Returns its largest entry
 * relative to the size of the terms. */
static double lsq_gradient(const fx_t *f)
{
    double mx, my, fz;
    moments(f, &mx, &my, &fz);
    double wm = 1.0 / (f->cfg.moment_lever_m * f->cfg.moment_lever_m);
    double e[3] = {fz - f->out.fz_n, mx - f->out.m_roll_nm, my - f->out.m_pitch_nm};
    double com_h[3], worst = 0.0;
    kin_trunk_to_h(&f->att, f->cfg.com_trunk_m, com_h);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        if (!f->in.stance[leg]) {
            continue;
        }
        double p[3], ph[3];
        kin_fk(leg, &f->q[3 * leg], p);
        kin_trunk_to_h(&f->att, p, ph);
        double a[3] = {1.0, ph[1] - com_h[1], -(ph[0] - com_h[0])};
        double g = a[0] * e[0] + wm * (a[1] * e[1] + a[2] * e[2]);
        double scale =
            f->out.fz_n + wm * (fabs(a[1] * f->out.m_roll_nm) + fabs(a[2] * f->out.m_pitch_nm));
        worst = fmax(worst, fabs(g) / scale);
    }
    return worst;
}

static void test_defaults(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0, 0);
    char err[64];
    assert_int_equal(trunk_check_config(&f.cfg, err, sizeof err), 0);
    /* the stand pose's own height, from kin */
    double h = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double p[3];
        kin_fk(leg, &f.q[3 * leg], p);
        h -= p[2] / 4;
    }
    assert_true(fabs(f.cfg.height_des_m - h) < 1e-12);
    assert_true(fabs(f.cfg.mass_kg - KIN_ROBOT_MASS_KG) < 0.05); /* the URDF's, rounded */
    /* COM a little ahead of the trunk origin (the trunk's own COM is at x = 0.01 m) */
    assert_true(f.cfg.com_trunk_m[0] > 0 && f.cfg.com_trunk_m[0] < 0.01);
    assert_true(fabs(f.cfg.com_trunk_m[1]) < 1e-3);
}

static void test_level_stand(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0, 0);
    assert_int_equal(fx_step(&f), TRUNK_OK);
    double w = f.cfg.mass_kg * KIN_G_M_S2, mx, my, fz;
    assert_true(fabs(f.out.height_m - f.cfg.height_des_m) < 1e-12);
    assert_true(fabs(f.out.fz_n - w) < 1e-9);
    moments(&f, &mx, &my, &fz);
    assert_true(fabs(fz - w) < 1e-6);
    assert_true(fabs(mx) < 1e-6 && fabs(my) < 1e-6);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        /* about a quarter each, all pushing up */
        assert_true(fabs(f.out.f_h_n[leg][2] - w / 4) < 0.05 * w);
    }
}

static void test_roll_restoring(void **state)
{
    (void)state;
    /* roll > 0: left side up; the right legs must push more (M_x < 0) */
    fx_t f;
    fx_init(&f, 0.1, 0);
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_true(fabs(f.out.m_roll_nm - (-f.cfg.kp_roll_nm_rad * 0.1)) < 1e-9);
    assert_true(fabs(f.out.m_pitch_nm) < 1e-9);
    double mx, my, fz;
    moments(&f, &mx, &my, &fz);
    assert_true(fabs(mx - f.out.m_roll_nm) < 1e-6);
    assert_true(fabs(my) < 1e-6);
    assert_true(f.out.f_h_n[HYQ_RF][2] > f.out.f_h_n[HYQ_LF][2] + 50);
    assert_true(f.out.f_h_n[HYQ_RH][2] > f.out.f_h_n[HYQ_LH][2] + 50);
    /* roll rate alone (level trunk): damping of the same sign */
    fx_init(&f, 0, 0);
    f.gyro[0] = 0.5;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_true(fabs(f.out.m_roll_nm + f.cfg.kd_roll_nm_s_rad * 0.5) < 1e-9);
    assert_true(f.out.f_h_n[HYQ_RF][2] > f.out.f_h_n[HYQ_LF][2]);
    /* pitch > 0: nose down; the front legs push more */
    fx_init(&f, 0, 0.1);
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_true(f.out.m_pitch_nm < 0);
    moments(&f, &mx, &my, &fz);
    assert_true(fabs(my - f.out.m_pitch_nm) < 1e-6 * fabs(f.out.m_pitch_nm));
    assert_true(f.out.f_h_n[HYQ_LF][2] > f.out.f_h_n[HYQ_LH][2] + 50);
    assert_true(f.out.f_h_n[HYQ_RF][2] > f.out.f_h_n[HYQ_RH][2] + 50);
    /* a wanted roll set-point acts like an error of the other sign */
    fx_init(&f, 0, 0);
    f.in.roll_des_rad = 0.05;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_true(f.out.m_roll_nm > 0 && f.out.f_h_n[HYQ_LF][2] > f.out.f_h_n[HYQ_RF][2]);
}

/* Every stance combination: forces sum to the wanted vertical force, swing legs get exactly
 * nothing (force and torque), and grf_ reads the commanded force back from tau + tau_g. */
static void test_stance_sets(void **state)
{
    (void)state;
    grf_config_t gcfg;
    grf_default_config(&gcfg);
    for (int set = 1; set < 16; set++) {
        fx_t f;
        fx_init(&f, 0.03, -0.02);
        f.gyro[0] = 0.1;
        f.gyro[1] = -0.2;
        int n = 0;
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            f.in.stance[leg] = (set >> leg) & 1;
            n += f.in.stance[leg];
        }
        /* a height error: legs bent 0.05 rad more at the knees */
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            f.q[3 * leg + 2] += hyq_is_front(leg) ? -0.05 : 0.05;
        }
        assert_int_equal(fx_step(&f), TRUNK_OK);
        assert_int_equal(f.out.n_stance, n);
        double h = 0;
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            if (f.in.stance[leg]) {
                double p[3], ph[3];
                kin_fk(leg, &f.q[3 * leg], p);
                kin_trunk_to_h(&f.att, p, ph);
                h -= ph[2] / n;
            }
        }
        assert_true(fabs(f.out.height_m - h) < 1e-12);
        double want = f.cfg.mass_kg * f.cfg.g_m_s2 +
                      f.cfg.kp_height_n_m * (f.cfg.height_des_m - h) -
                      f.cfg.kd_height_n_s_m * f.out.height_rate_m_s;
        assert_true(fabs(f.out.fz_n - want) < 1e-9);
        double sum = 0;
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            sum += f.out.f_h_n[leg][2];
            if (!f.in.stance[leg]) {
                for (int r = 0; r < 3; r++) {
                    assert_true(f.out.f_h_n[leg][r] == 0.0 && f.out.f_trunk_n[leg][r] == 0.0);
                    assert_true(f.out.tau_nm[3 * leg + r] == 0.0);
                }
                continue;
            }
            /* tau + tau_g measured -> the force the trunk module asked for */
            double tg[3], tau[3], ft[3], fh[3];
            kin_gravity_torques(leg, &f.q[3 * leg], f.att.g_trunk_m_s2, tg);
            for (int j = 0; j < 3; j++) {
                tau[j] = f.out.tau_nm[3 * leg + j] + tg[j];
            }
            assert_int_equal(grf_leg(&gcfg, leg, &f.q[3 * leg], tau, &f.att, ft, fh, NULL), GRF_OK);
            for (int r = 0; r < 3; r++) {
                assert_true(fabs(ft[r] - f.out.f_trunk_n[leg][r]) < 1e-9);
                assert_true(fabs(fh[r] - f.out.f_h_n[leg][r]) < 1e-9);
            }
            assert_true(f.out.f_h_n[leg][2] >= 0.0);
        }
        if (f.out.clamped) {
            continue;
        }
        /* the weighted least squares' optimum, with any number of legs */
        assert_true(lsq_gradient(&f) < 1e-8);
        /* with 3 or 4 legs the sum and both moments are met */
        if (n >= 3) {
            double mx, my, fz;
            moments(&f, &mx, &my, &fz);
            assert_true(fabs(sum - f.out.fz_n) < 1e-6);
            assert_true(fabs(mx - f.out.m_roll_nm) < 1e-6);
            assert_true(fabs(my - f.out.m_pitch_nm) < 1e-6);
        }
    }
}

/* The diagonal pair of a trot: the optimum; the part of the wanted moment the pair cannot make
 * (about the diagonal, where only the total force has a lever) costs some total force, and the
 * result beats the exact-sum equal split on the same cost. */
static void test_trot_pair(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0.08, 0.05);
    f.in.stance[HYQ_RF] = f.in.stance[HYQ_LH] = 0;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_false(f.out.clamped);
    assert_true(lsq_gradient(&f) < 1e-8);
    double mx, my, fz;
    moments(&f, &mx, &my, &fz);
    double wm = 1.0 / (f.cfg.moment_lever_m * f.cfg.moment_lever_m);
    double cost = pow(fz - f.out.fz_n, 2) +
                  wm * (pow(mx - f.out.m_roll_nm, 2) + pow(my - f.out.m_pitch_nm, 2));
    double com_h[3], ex = 0, ey = 0;
    kin_trunk_to_h(&f.att, f.cfg.com_trunk_m, com_h);
    for (int leg = 0; leg < HYQ_N_LEGS; leg += 3) {
        double p[3], ph[3];
        kin_fk(leg, &f.q[3 * leg], p);
        kin_trunk_to_h(&f.att, p, ph);
        ex += (ph[1] - com_h[1]) * f.out.fz_n / 2;
        ey -= (ph[0] - com_h[0]) * f.out.fz_n / 2;
    }
    double cost0 = wm * (pow(ex - f.out.m_roll_nm, 2) + pow(ey - f.out.m_pitch_nm, 2));
    assert_true(cost < cost0 - 1000.0);       /* here 1.306e5 against 1.366e5 */
    assert_true(fabs(fz - f.out.fz_n) > 1.0); /* the case does trade force for moment */
    assert_true(f.out.f_h_n[HYQ_LF][2] > 0 && f.out.f_h_n[HYQ_RH][2] > 0);
}

/* Only the front pair on the ground, trunk level and still: the roll moment is met, but the
 * weight cannot be carried ahead of the COM without pitching; the closed form of the least
 * squares in the total S with the feet at distance d ahead of the COM is
 * S = Fz / (1 + (d / lever)^2). */
static void test_front_pair(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0.0, 0.0);
    f.in.stance[HYQ_LH] = f.in.stance[HYQ_RH] = 0;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    double com_h[3], pl[3], pr[3], plh[3], prh[3];
    kin_trunk_to_h(&f.att, f.cfg.com_trunk_m, com_h);
    kin_fk(HYQ_LF, &f.q[0], pl);
    kin_fk(HYQ_RF, &f.q[3], pr);
    kin_trunk_to_h(&f.att, pl, plh);
    kin_trunk_to_h(&f.att, pr, prh);
    double d = 0.5 * (plh[0] + prh[0]) - com_h[0];
    assert_true(d > 0.3);
    double lev = f.cfg.moment_lever_m;
    double s_want = f.out.fz_n / (1.0 + (d / lev) * (d / lev));
    double s = f.out.f_h_n[HYQ_LF][2] + f.out.f_h_n[HYQ_RF][2];
    assert_true(fabs(s - s_want) < 1e-6 * f.out.fz_n);
    double mx, my, fz;
    moments(&f, &mx, &my, &fz);
    assert_true(fabs(mx - f.out.m_roll_nm) < 1e-6);
    /* a longer lever lets the total win: close to the whole weight */
    f.cfg.moment_lever_m = 2.0;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    s = f.out.f_h_n[HYQ_LF][2] + f.out.f_h_n[HYQ_RF][2];
    assert_true(s > 0.95 * f.out.fz_n);
}

/* A huge roll rate would ask the left feet to pull: held at fz_min, their share spread over
 * the right ones; the sum kept. */
static void test_clamp(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0.0, 0.0);
    f.gyro[0] = 20.0;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_true(f.out.clamped);
    assert_true(f.out.f_h_n[HYQ_LF][2] == f.cfg.fz_min_n);
    assert_true(f.out.f_h_n[HYQ_LH][2] == f.cfg.fz_min_n);
    double sum = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        sum += f.out.f_h_n[leg][2];
    }
    assert_true(fabs(sum - f.out.fz_n) < 1e-6);
    f.cfg.fz_max_n = 150.0;
    f.gyro[0] = 0.0;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    /* four legs can give at most 600 N: wanted force clamped, each leg at the cap */
    assert_true(fabs(f.out.fz_n - 600.0) < 1e-9);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        assert_true(f.out.f_h_n[leg][2] <= 150.0);
    }
}

/* dh/dt against a finite difference of the height while joints and trunk move. */
static void test_height_rate(void **state)
{
    (void)state;
    uint64_t s = 9;
    for (int n = 0; n < 50; n++) {
        fx_t f;
        double roll = tu_uniform(&s, -0.2, 0.2), pitch = tu_uniform(&s, -0.2, 0.2);
        fx_init(&f, roll, pitch);
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            f.qd[j] = tu_uniform(&s, -1, 1);
        }
        f.in.stance[n % 4] = 0;
        double wr = tu_uniform(&s, -1, 1), wp = tu_uniform(&s, -1, 1);
        /* gyro giving those Euler rates at yaw rate 0 (inverse of the Euler-rate map) */
        double cr = cos(roll), sr = sin(roll), tp = tan(pitch);
        f.gyro[1] = cr * wp;
        f.gyro[2] = -sr * wp;
        f.gyro[0] = wr - sr * tp * f.gyro[1] - cr * tp * f.gyro[2];
        assert_int_equal(fx_step(&f), TRUNK_OK);
        assert_true(fabs(f.out.roll_rate_rad_s - wr) < 1e-12);
        assert_true(fabs(f.out.pitch_rate_rad_s - wp) < 1e-12);
        double hd = f.out.height_rate_m_s, hh[2];
        const double dt = 1e-6;
        for (int k = 0; k < 2; k++) {
            fx_t g = f;
            double sg = k ? -1 : 1;
            for (int j = 0; j < HYQ_N_JOINTS; j++) {
                g.q[j] += sg * dt * f.qd[j];
            }
            double quat[4];
            tu_quat_rpy(roll + sg * dt * wr, pitch + sg * dt * wp, 0.3, quat);
            kin_attitude(quat, KIN_G_M_S2, &g.att);
            assert_int_equal(fx_step(&g), TRUNK_OK);
            hh[k] = g.out.height_m;
        }
        assert_true(fabs((hh[0] - hh[1]) / (2 * dt) - hd) < 1e-6);
    }
}

static void test_bad_inputs(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0, 0);
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        f.in.stance[leg] = 0;
    }
    assert_int_equal(fx_step(&f), TRUNK_NO_STANCE);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_true(f.out.tau_nm[j] == 0.0);
    }
    assert_true(f.out.fz_n == 0.0 && f.out.height_m == 0.0);

    double *fields[4];
    fx_init(&f, 0, 0);
    fields[0] = &f.q[5];
    fields[1] = &f.qd[10];
    fields[2] = &f.gyro[2];
    fields[3] = &f.att.r_ht.m[2][2];
    for (int i = 0; i < 4; i++) {
        double keep = *fields[i];
        *fields[i] = (i % 2) ? INFINITY : NAN;
        assert_int_equal(fx_step(&f), TRUNK_EINVAL);
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            assert_true(f.out.tau_nm[j] == 0.0);
        }
        assert_true(f.out.f_h_n[0][2] == 0.0);
        *fields[i] = keep;
        assert_int_equal(fx_step(&f), TRUNK_OK);
    }
    f.in.roll_des_rad = NAN;
    assert_int_equal(fx_step(&f), TRUNK_EINVAL);
    f.in.roll_des_rad = 0;
    f.cfg.kd_pitch_nm_s_rad = NAN;
    assert_int_equal(fx_step(&f), TRUNK_EINVAL);
    assert_int_equal(trunk_step(&f.cfg, &f.in, f.q, f.qd, f.gyro, NULL, &f.out), TRUNK_EINVAL);
}

static void test_step_kin_same(void **state)
{
    (void)state;
    fx_t f;
    fx_init(&f, 0.05, 0.02);
    f.gyro[1] = 0.3;
    f.in.stance[HYQ_LH] = 0;
    kin_leg_t legs[HYQ_N_LEGS];
    kin_legs(f.q, legs);
    trunk_out_t a;
    assert_int_equal(fx_step(&f), TRUNK_OK);
    assert_int_equal(trunk_step_kin(&f.cfg, &f.in, legs, f.qd, f.gyro, &f.att, &a), TRUNK_OK);
    assert_memory_equal(&a, &f.out, sizeof a);
    legs[2].jac.m[1][1] = NAN; /* even a swing leg's NaN is refused */
    assert_int_equal(trunk_step_kin(&f.cfg, &f.in, legs, f.qd, f.gyro, &f.att, &a), TRUNK_EINVAL);
    assert_true(a.tau_nm[0] == 0.0 && a.f_h_n[0][2] == 0.0);
}

static void test_check_config(void **state)
{
    (void)state;
    trunk_config_t cfg;
    char err[64];
    struct {
        double *field;
        double value;
        const char *name;
    } cases[] = {
        {&cfg.mass_kg, 0.0, "mass_kg"},
        {&cfg.g_m_s2, NAN, "g_m_s2"},
        {&cfg.height_des_m, 0.1, "height_des_m"},
        {&cfg.kp_height_n_m, -1, "kp_height_n_m"},
        {&cfg.kd_height_n_s_m, 1e5, "kd_height_n_s_m"},
        {&cfg.kp_roll_nm_rad, 5001, "kp_roll_nm_rad"},
        {&cfg.kd_roll_nm_s_rad, -1, "kd_roll_nm_s_rad"},
        {&cfg.kp_pitch_nm_rad, INFINITY, "kp_pitch_nm_rad"},
        {&cfg.kd_pitch_nm_s_rad, 501, "kd_pitch_nm_s_rad"},
        {&cfg.com_trunk_m[1], 0.3, "com_trunk_m[1]"},
        {&cfg.fz_max_n, 0.0, "fz_max_n"},
        {&cfg.fz_min_n, 1500.0, "fz_min_n"},
        {&cfg.moment_lever_m, 0.0, "moment_lever_m"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        trunk_default_config(&cfg);
        *cases[i].field = cases[i].value;
        assert_int_equal(trunk_check_config(&cfg, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
    }
    assert_int_equal(trunk_check_config(NULL, err, sizeof err), -EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),       cmocka_unit_test(test_level_stand),
        cmocka_unit_test(test_roll_restoring), cmocka_unit_test(test_stance_sets),
        cmocka_unit_test(test_trot_pair),      cmocka_unit_test(test_front_pair),
        cmocka_unit_test(test_clamp),          cmocka_unit_test(test_height_rate),
        cmocka_unit_test(test_bad_inputs),     cmocka_unit_test(test_check_config),
        cmocka_unit_test(test_step_kin_same),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
