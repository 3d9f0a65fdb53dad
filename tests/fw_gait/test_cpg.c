/* cpg_: limit cycle against the ellipse (Ls, Hs), period and swing time, trot phase locking
 * from a perturbed start, the touchdown cut at positive, zero and negative heights with its
 * stance line and lift-off, continuity through parameter changes, soft landing, velocity
 * consistency, refusals. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/cpg.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)
#define DT  1e-3

static cpg_config_t base_cfg(int soft)
{
    cpg_config_t c;
    cpg_default_config(&c);
    c.step_length_m = 0.05;
    c.step_height_m = 0.09;
    c.step_freq_hz = 1.7;
    c.duty_factor = 0.5;
    c.soft_landing = soft;
    return c;
}

static cpg_t make(const cpg_config_t *c)
{
    cpg_t s;
    char err[128];
    assert_int_equal(cpg_init(&s, c, err, sizeof err), 0);
    return s;
}

static const cpg_in_t no_td = {{0}};

static double wrap(double a)
{
    while (a > PI) {
        a -= 2 * PI;
    }
    while (a <= -PI) {
        a += 2 * PI;
    }
    return a;
}

/* Without touchdowns every leg follows the whole oscillator after its first lift-off. */
static void check_ellipse(double ls, double hs, double f, double df)
{
    cpg_config_t c = base_cfg(0);
    c.step_length_m = ls;
    c.step_height_m = hs;
    c.step_freq_hz = f;
    c.duty_factor = df;
    cpg_t s = make(&c);
    /* start well off the cycle: inside for the front legs, outside for the hind ones */
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double g = leg < 2 ? 0.3 : 1.8;
        s.u[leg] *= g;
        s.v[leg] = g * (leg == 0 ? 0.2 : s.v[leg]);
    }
    cpg_out_t o;
    int n_settle = (int)(5.0 / DT), n_meas = (int)(3.0 / f / DT);
    for (int k = 0; k < n_settle; k++) {
        cpg_step(&s, &no_td, &o, DT);
    }
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        assert_true(o.leg[leg].swing); /* all lifted off once, none touched down */
    }
    double xmin = 1, xmax = -1, zmin = 1, zmax = -1, worst_shape = 0;
    for (int k = 0; k < n_meas; k++) {
        cpg_step(&s, &no_td, &o, DT);
        for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
            const cpg_leg_out_t *l = &o.leg[leg];
            xmin = fmin(xmin, l->x_m);
            xmax = fmax(xmax, l->x_m);
            zmin = fmin(zmin, l->z_m);
            zmax = fmax(zmax, l->z_m);
            double rr = sqrt(pow(2 * l->x_m / ls, 2) + pow(l->z_m / hs, 2));
            worst_shape = fmax(worst_shape, fabs(rr - 1.0));
        }
    }
    double e_ls = (xmax - xmin) / ls - 1.0, e_hs = zmax / hs - 1.0, e_hs2 = -zmin / hs - 1.0;
    print_message("ellipse Ls %.3f Hs %.3f f %.1f Df %.2f: Ls err %+.3f %%, Hs err %+.3f %% "
                  "(bottom %+.3f %%), radius err %.3f %%\n",
                  ls, hs, f, df, 100 * e_ls, 100 * e_hs, 100 * e_hs2, 100 * worst_shape);
    assert_true(fabs(e_ls) < 0.02);
    assert_true(fabs(e_hs) < 0.02);
    assert_true(fabs(e_hs2) < 0.02);
    assert_true(worst_shape < 0.02);
    assert_true(fabs(xmax + xmin) < 0.01 * ls); /* centred on the origin */
}

static void test_limit_cycle_is_the_ellipse(void **unused)
{
    (void)unused;
    check_ellipse(0.05, 0.09, 1.7, 0.5);
    check_ellipse(0.029, 0.07, 1.0, 0.5);
    check_ellipse(0.12, 0.1, 2.0, 0.7);
}

/* Period from upward zero crossings of z (interpolated), swing time from the z > 0 share. */
static void check_period(double f, double df)
{
    cpg_config_t c = base_cfg(0);
    c.step_freq_hz = f;
    c.duty_factor = df;
    cpg_t s = make(&c);
    cpg_out_t o;
    for (int k = 0; k < 3000; k++) {
        cpg_step(&s, &no_td, &o, DT);
    }
    double zp = o.leg[0].z_m, t = 0, t_up[64], t_dn[64];
    int nu = 0, nd = 0;
    for (int k = 0; k < (int)(20.0 / f / DT) && nu < 64 && nd < 64; k++) {
        cpg_step(&s, &no_td, &o, DT);
        t += DT;
        double z = o.leg[0].z_m;
        if (zp < 0 && z >= 0) {
            t_up[nu++] = t - DT * z / (z - zp);
        }
        if (zp > 0 && z <= 0) {
            t_dn[nd++] = t - DT * z / (z - zp);
        }
        zp = z;
    }
    assert_true(nu > 10 && nd > 10);
    double period = (t_up[nu - 1] - t_up[0]) / (nu - 1);
    /* swing: up crossing to the next down crossing */
    int j = 0;
    while (t_dn[j] < t_up[0]) {
        j++;
    }
    double swing = t_dn[j] - t_up[0];
    double e_t = period * f - 1.0, e_sw = swing / ((1 - df) / f) - 1.0;
    print_message("period f %.1f Df %.2f: T err %+.4f %%, swing time err %+.3f %%\n", f, df,
                  100 * e_t, 100 * e_sw);
    assert_true(fabs(e_t) < 0.005);
    assert_true(fabs(e_sw) < 0.02);
}

static void test_period_and_swing_time(void **unused)
{
    (void)unused;
    check_period(1.7, 0.5);
    check_period(1.0, 0.6);
    check_period(2.5, 0.75);
}

static double phase(const cpg_t *s, int leg)
{
    return atan2(s->v[leg], s->u[leg]);
}

static void test_trot_locking(void **unused)
{
    (void)unused;
    cpg_config_t c = base_cfg(1);
    cpg_t s = make(&c);
    /* far from a trot: LF 0, RF 100, LH 220, RH 60 deg */
    const double ph0[HYQ_N_LEGS] = {0.0, 100 * DEG, 220 * DEG, 60 * DEG};
    assert_int_equal(cpg_set_phases(&s, ph0), 0);
    double d0 = fabs(wrap(phase(&s, HYQ_LF) - phase(&s, HYQ_RH)));
    cpg_out_t o;
    for (int k = 0; k < 30000; k++) {
        cpg_step(&s, &no_td, &o, DT);
    }
    double lf_rh = wrap(phase(&s, HYQ_LF) - phase(&s, HYQ_RH));
    double rf_lh = wrap(phase(&s, HYQ_RF) - phase(&s, HYQ_LH));
    double lf_rf = wrap(phase(&s, HYQ_LF) - phase(&s, HYQ_RF));
    print_message("trot after 30 s from a perturbed start: LF-RH %.3f deg, RF-LH %.3f deg, "
                  "LF-RF %.3f deg\n",
                  lf_rh / DEG, rf_lh / DEG, lf_rf / DEG);
    assert_true(d0 > 50 * DEG);
    assert_true(fabs(lf_rh) < 1 * DEG);
    assert_true(fabs(rf_lh) < 1 * DEG);
    assert_true(fabs(fabs(lf_rf) - PI) < 1 * DEG);
    /* The notes' form of the coupling locks the same trot. */
    cpg_config_t cn = c;
    cn.coupling_diffusive = 0;
    cpg_t sn = make(&cn);
    assert_int_equal(cpg_set_phases(&sn, ph0), 0);
    for (int k = 0; k < 30000; k++) {
        cpg_step(&sn, &no_td, &o, DT);
    }
    assert_true(fabs(wrap(phase(&sn, HYQ_LF) - phase(&sn, HYQ_RH))) < 1 * DEG);
    assert_true(fabs(fabs(wrap(phase(&sn, HYQ_LF) - phase(&sn, HYQ_RF))) - PI) < 1 * DEG);
    /* The nominal start stays a trot. */
    cpg_t s2 = make(&c);
    for (int k = 0; k < 5000; k++) {
        cpg_step(&s2, &no_td, &o, DT);
    }
    assert_true(fabs(wrap(phase(&s2, HYQ_LF) - phase(&s2, HYQ_RH))) < 0.1 * DEG);
    assert_true(fabs(fabs(wrap(phase(&s2, HYQ_LF) - phase(&s2, HYQ_LH))) - PI) < 0.1 * DEG);
}

/* Run leg LF (others undisturbed) until its descending reference passes z_target in the
 * front half, touch down there, and follow stance and lift-off. */
static void check_cut(double z_frac, int soft)
{
    cpg_config_t c = base_cfg(soft);
    cpg_t s = make(&c);
    cpg_out_t o;
    cpg_in_t in = no_td;
    const double hs = c.step_height_m, vf = cpg_speed_m_s(&c), z_target = z_frac * hs;
    /* settle a couple of periods with normal touchdowns at z = 0 for every leg */
    for (int k = 0; k < 3000; k++) {
        cpg_step(&s, &in, &o, DT);
        for (int i = 0; i < HYQ_N_LEGS; i++) {
            in.touchdown[i] = o.leg[i].swing && o.leg[i].x_m > 0 && o.leg[i].z_m <= 0.0;
        }
    }
    /* wait for LF's next swing (the others keep landing at z = 0), then for it to descend
     * through z_target in front */
    int k = 0;
    while (!o.leg[0].liftoff && k++ < 3000) {
        cpg_step(&s, &in, &o, DT);
        for (int i = 0; i < HYQ_N_LEGS; i++) {
            in.touchdown[i] = o.leg[i].swing && o.leg[i].x_m > 0 && o.leg[i].z_m <= 0.0;
        }
    }
    assert_true(o.leg[0].liftoff);
    in = no_td;
    cpg_leg_out_t prev = o.leg[0];
    while (k++ < 6000) {
        cpg_step(&s, &in, &o, DT);
        if (o.leg[0].x_m > 0 && o.leg[0].zd_m_s < 0 && o.leg[0].z_m <= z_target) {
            break;
        }
        prev = o.leg[0];
    }
    assert_true(o.leg[0].swing && o.leg[0].z_m <= z_target);
    double z_td = o.leg[0].z_m, x_td = o.leg[0].x_m;
    in.touchdown[0] = 1;
    cpg_step(&s, &in, &o, DT);
    in.touchdown[0] = 0;
    assert_true(o.leg[0].touchdown && !o.leg[0].swing);
    /* the stance line: height z_td, parallel to the ground, moving at -Vf */
    assert_true(o.leg[0].z_m == z_td);
    assert_true(fabs(o.leg[0].x_m - (x_td - vf * DT)) < 1e-12);
    assert_true(o.leg[0].zd_m_s == 0.0 && fabs(o.leg[0].xd_m_s + vf) < 1e-12);
    int n_stance = 1;
    double x_prev = o.leg[0].x_m;
    prev = o.leg[0];
    while (!o.leg[0].liftoff && n_stance < 5000) {
        cpg_step(&s, &in, &o, DT);
        if (o.leg[0].swing) {
            break;
        }
        assert_true(o.leg[0].z_m == z_td);
        assert_true(fabs(x_prev - o.leg[0].x_m - vf * DT) < 1e-12);
        x_prev = o.leg[0].x_m;
        prev = o.leg[0];
        n_stance++;
    }
    /* lift-off: the oscillator came back above the stance line on its rear half */
    assert_true(o.leg[0].liftoff && o.leg[0].swing);
    double zo = s.hs_m * s.v[0];
    assert_true(s.u[0] < 0 && zo >= z_td && zo - z_td < 2.0 * hs * 7.0 * DT);
    /* no jump at lift-off: the first swing sample moves no more than a tick at swing speed */
    double jump = hypot(o.leg[0].x_m - prev.x_m, o.leg[0].z_m - prev.z_m);
    double v_sw = hypot(o.leg[0].xd_m_s, o.leg[0].zd_m_s) + vf;
    assert_true(jump <= 1.5 * v_sw * DT + 1e-9);
    /* after the apex the reference is the oscillator's again */
    int m = 0;
    while (m++ < 2000 && !(o.leg[0].x_m > 0.01 && o.leg[0].z_m < 0.9 * hs)) {
        cpg_step(&s, &in, &o, DT);
    }
    assert_true(s.blend_d0_rad[0] == 0.0);
    assert_true(fabs(o.leg[0].x_m - 0.5 * s.ls_m * s.u[0]) < 1e-12);
    /* stance length: from touchdown to the oscillator crossing the same height behind */
    print_message("cut at z = %+.3f m (soft %d): stance %.3f s, alpha at td %.1f deg\n", z_td, soft,
                  n_stance * DT, atan2(z_td, x_td) / DEG);
}

static void test_touchdown_cut_any_height(void **unused)
{
    (void)unused;
    check_cut(0.5, 0);
    check_cut(0.0, 0);
    check_cut(-0.4, 0);
    check_cut(0.5, 1);
    check_cut(0.0, 1);
    check_cut(-0.4, 1);
}

/* A stance line at or below the bottom of the cycle (a touchdown at the very bottom of a
 * search) must not hold the stance for ever. */
static void test_stance_below_cycle_lifts_off(void **unused)
{
    (void)unused;
    cpg_config_t c = base_cfg(0);
    cpg_t s = make(&c);
    cpg_out_t o;
    cpg_step(&s, &no_td, &o, DT);
    assert_false(o.leg[1].swing); /* RF starts in stance */
    s.z_td_m[1] = -1.01 * c.step_height_m;
    int k = 0;
    while (!o.leg[1].swing && k++ < 2000) {
        cpg_step(&s, &no_td, &o, DT);
    }
    assert_true(o.leg[1].swing && o.leg[1].liftoff);
    /* it lets go at the bottom of the cycle, a quarter period after the start in front */
    assert_true(fabs(k * DT - 0.25 / c.step_freq_hz) < 5 * DT);
    assert_true(s.u[1] < 0.0 && s.v[1] < -0.99);
}

/* ... nor one above the rear half of the cycle (safety net: lift-off at the apex). */
static void test_stance_above_cycle_lifts_off(void **unused)
{
    (void)unused;
    cpg_config_t c = base_cfg(1);
    cpg_t s = make(&c);
    cpg_out_t o;
    cpg_step(&s, &no_td, &o, DT);
    assert_false(o.leg[1].swing);
    s.z_td_m[1] = 1.05 * c.step_height_m;
    cpg_leg_out_t prev = o.leg[1];
    int k = 0;
    while (!o.leg[1].swing && k++ < 3000) {
        prev = o.leg[1];
        cpg_step(&s, &no_td, &o, DT);
    }
    assert_true(o.leg[1].swing && o.leg[1].liftoff);
    /* three quarters of a period after the start in front: at the apex */
    assert_true(fabs(k * DT - 0.75 / c.step_freq_hz) < 5 * DT);
    assert_true(s.u[1] >= 0.0 && s.v[1] > 0.99);
    /* and without a jump */
    assert_true(hypot(o.leg[1].x_m - prev.x_m, o.leg[1].z_m - prev.z_m) < 1e-3);
}

static double max_step(cpg_t *s, int n, const cpg_config_t *change_at_0)
{
    cpg_out_t o;
    cpg_step(s, &no_td, &o, DT);
    cpg_out_t prev = o;
    if (change_at_0) {
        assert_int_equal(cpg_set_config(s, change_at_0, NULL, 0), 0);
    }
    double worst = 0;
    for (int k = 0; k < n; k++) {
        cpg_step(s, &no_td, &o, DT);
        for (int i = 0; i < HYQ_N_LEGS; i++) {
            worst =
                fmax(worst, hypot(o.leg[i].x_m - prev.leg[i].x_m, o.leg[i].z_m - prev.leg[i].z_m));
        }
        prev = o;
    }
    return worst;
}

static void test_parameter_change_no_jump(void **unused)
{
    (void)unused;
    for (int tau0 = 0; tau0 < 2; tau0++) {
        cpg_config_t c = base_cfg(1);
        if (tau0) {
            c.param_tau_s = 0.0;
        }
        cpg_t s = make(&c);
        double steady = max_step(&s, 3000, NULL); /* largest per-tick move in a steady trot */
        /* change everything at once, mid-stride */
        cpg_config_t c2 = c;
        c2.step_length_m = 0.15;
        c2.step_height_m = 0.04;
        c2.step_freq_hz = 1.2;
        c2.duty_factor = 0.65;
        c2.soft_landing = 0;
        double after = max_step(&s, 3000, &c2);
        print_message("parameter change (tau %.1f s): largest tick move %.2f mm, steady %.2f "
                      "mm\n",
                      c.param_tau_s, 1e3 * after, 1e3 * steady);
        if (tau0) {
            assert_true(after > 5e-3); /* without smoothing the reference jumps */
        } else {
            assert_true(after < 1.5 * steady);
        }
    }
    /* A refused change changes nothing. */
    cpg_config_t c = base_cfg(1);
    cpg_t s = make(&c);
    cpg_config_t bad = c;
    bad.step_height_m = -0.1;
    char err[128] = "";
    assert_int_equal(cpg_set_config(&s, &bad, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "step_height_m"));
    assert_true(s.cfg.step_height_m == c.step_height_m);
}

static void test_velocity_consistent(void **unused)
{
    (void)unused;
    for (int soft = 0; soft < 2; soft++) {
        cpg_config_t c = base_cfg(soft);
        cpg_t s = make(&c);
        cpg_out_t o, p;
        cpg_in_t in = no_td;
        cpg_step(&s, &in, &p, DT);
        double worst = 0, vmax = 0;
        for (int k = 0; k < 6000; k++) {
            if (k == 3000) { /* include a parameter ramp */
                cpg_config_t c2 = c;
                c2.step_length_m = 0.1;
                c2.step_height_m = 0.06;
                cpg_set_config(&s, &c2, NULL, 0);
            }
            cpg_step(&s, &in, &o, DT);
            for (int i = 0; i < HYQ_N_LEGS; i++) {
                const cpg_leg_out_t *a = &p.leg[i], *b = &o.leg[i];
                in.touchdown[i] = b->swing && b->x_m > 0 && b->z_m <= 0.0;
                if (a->swing != b->swing || b->liftoff || b->touchdown || k == 3000) {
                    continue; /* velocity steps there by design (and the filter's rate) */
                }
                double fdx = (b->x_m - a->x_m) / DT, fdz = (b->z_m - a->z_m) / DT;
                double ex = fdx - 0.5 * (a->xd_m_s + b->xd_m_s);
                double ez = fdz - 0.5 * (a->zd_m_s + b->zd_m_s);
                worst = fmax(worst, hypot(ex, ez));
                vmax = fmax(vmax, hypot(b->xd_m_s, b->zd_m_s));
            }
            p = o;
        }
        print_message("velocity vs finite difference (soft %d): worst %.4f m/s of %.3f m/s\n", soft,
                      worst, vmax);
        assert_true(worst < 0.02 * vmax);
    }
}

/* Landing speed at z = 0 without a touchdown cut: about Hs w_swing for the ellipse, near zero
 * with the soft landing; apex and length kept. */
static void test_soft_landing(void **unused)
{
    (void)unused;
    double land[2], apex[2], len[2];
    for (int soft = 0; soft < 2; soft++) {
        cpg_config_t c = base_cfg(soft);
        cpg_t s = make(&c);
        cpg_out_t o;
        for (int k = 0; k < 3000; k++) {
            cpg_step(&s, &no_td, &o, DT);
        }
        double zp = o.leg[0].z_m, zmax = 0, xmin = 1, xmax = -1;
        land[soft] = NAN;
        for (int k = 0; k < 1200; k++) {
            cpg_step(&s, &no_td, &o, DT);
            const cpg_leg_out_t *l = &o.leg[0];
            if (zp > 0 && l->z_m <= 0 && l->x_m > 0) {
                land[soft] = hypot(l->xd_m_s, l->zd_m_s);
            }
            zp = l->z_m;
            zmax = fmax(zmax, l->z_m);
            xmin = fmin(xmin, l->x_m);
            xmax = fmax(xmax, l->x_m);
        }
        apex[soft] = zmax;
        len[soft] = xmax - xmin;
    }
    double w_sw = PI * 1.7 / 0.5;
    print_message("landing speed at z = 0: ellipse %.3f m/s, soft %.3f m/s\n", land[0], land[1]);
    assert_true(fabs(land[0] - 0.09 * w_sw) < 0.05 * 0.09 * w_sw);
    assert_true(land[1] < 0.05 * land[0]);
    assert_true(fabs(apex[1] - apex[0]) < 1e-3 * apex[0]);
    assert_true(fabs(len[1] - len[0]) < 1e-3 * len[0]);
}

static void test_alpha_and_speed(void **unused)
{
    (void)unused;
    cpg_config_t c = base_cfg(1);
    assert_true(fabs(cpg_speed_m_s(&c) - 0.05 * 1.7 / 0.5) < 1e-15);
    assert_true(fabs(cpg_step_length_for_speed(0.1, 0.5, 1.7) - 0.1 * 0.5 / 1.7) < 1e-15);
    assert_true(fabs(cpg_swing_time_s(&c) - 0.5 / 1.7) < 1e-15);
    cpg_t s = make(&c);
    cpg_out_t o;
    /* on the axes alpha is exact: RF starts in stance at z = 0 in front (0), then behind (pi) */
    cpg_step(&s, &no_td, &o, DT);
    assert_true(!o.leg[1].swing && o.leg[1].z_m == 0.0 && o.leg[1].alpha_rad == 0.0);
    int g0 = 0;
    while (o.leg[1].x_m >= 0.0 && g0++ < 1000) {
        cpg_step(&s, &no_td, &o, DT);
    }
    assert_true(!o.leg[1].swing && o.leg[1].alpha_rad == PI);
    /* alpha along a swing of RF (in stance at the start): from about 180 over 90 at the apex
     * to about 0, decreasing */
    o.leg[1].liftoff = 0;
    int guard = 0;
    while (!o.leg[1].liftoff && guard++ < 2000) {
        cpg_step(&s, &no_td, &o, DT);
    }
    assert_true(o.leg[1].liftoff);
    double a_lo = o.leg[1].alpha_rad, a_prev = a_lo, zmax = 0, a_at_zmax = 0;
    int monotone = 1;
    while ((o.leg[1].z_m > 0 || o.leg[1].x_m < 0) && guard++ < 4000) {
        cpg_step(&s, &no_td, &o, DT);
        const cpg_leg_out_t *l = &o.leg[1];
        if (l->z_m > 0) {
            monotone &= l->alpha_rad < a_prev;
            if (l->z_m > zmax) {
                zmax = l->z_m;
                a_at_zmax = l->alpha_rad;
            }
            assert_true(fabs(l->alpha_rad - atan2(l->z_m, l->x_m)) < 3e-9);
        }
        a_prev = l->alpha_rad;
    }
    assert_true(guard < 4000);
    assert_true(monotone);
    assert_true(a_lo > 170 * DEG);
    assert_true(fabs(a_at_zmax - 90 * DEG) < 3 * DEG);
}

static void test_refusals_and_dt(void **unused)
{
    (void)unused;
    struct {
        size_t off;
        double v;
        const char *name;
    } cases[] = {
        {offsetof(cpg_config_t, step_length_m), 0.0, "step_length_m"},
        {offsetof(cpg_config_t, step_length_m), NAN, "step_length_m"},
        {offsetof(cpg_config_t, step_height_m), -0.01, "step_height_m"},
        {offsetof(cpg_config_t, step_freq_hz), 0.0, "step_freq_hz"},
        {offsetof(cpg_config_t, step_freq_hz), INFINITY, "step_freq_hz"},
        {offsetof(cpg_config_t, duty_factor), 0.95, "duty_factor"},
        {offsetof(cpg_config_t, conv_gain_1_s), 0.0, "conv_gain_1_s"},
        {offsetof(cpg_config_t, coupling_gain_1_s), -1.0, "coupling_gain_1_s"},
        {offsetof(cpg_config_t, sigmoid_b), 1.0, "sigmoid_b"},
        {offsetof(cpg_config_t, param_tau_s), -0.1, "param_tau_s"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        cpg_config_t c = base_cfg(1);
        assert_int_equal(cpg_check_config(&c, NULL, 0), 0);
        memcpy((char *)&c + cases[i].off, &cases[i].v, sizeof(double));
        char err[128] = "";
        assert_int_equal(cpg_check_config(&c, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
    }
    cpg_config_t c = base_cfg(1);
    c.soft_landing = 2;
    char err[128] = "";
    cpg_t s;
    assert_int_equal(cpg_init(&s, &c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "soft_landing"));

    c = base_cfg(1);
    s = make(&c);
    cpg_out_t o;
    for (int k = 0; k < 100; k++) {
        cpg_step(&s, &no_td, &o, DT);
    }
    double x = o.leg[0].x_m;
    assert_int_equal(cpg_step(&s, &no_td, &o, NAN), -EINVAL);
    assert_int_equal(cpg_step(&s, &no_td, &o, -DT), -EINVAL);
    assert_true(o.leg[0].x_m == x && o.leg[0].xd_m_s == 0.0 && isfinite(o.leg[0].alpha_rad));
    const double bad_ph[HYQ_N_LEGS] = {0, NAN, 0, 0};
    assert_int_equal(cpg_set_phases(&s, bad_ph), -EINVAL);

    /* A long dt is split into <= 1 ms substeps: 10 ms ticks follow the 1 ms solution. */
    cpg_t a = make(&c), b = make(&c);
    cpg_out_t oa, ob;
    for (int k = 0; k < 300; k++) {
        cpg_step(&a, &no_td, &oa, 10 * DT);
        for (int j = 0; j < 10; j++) {
            cpg_step(&b, &no_td, &ob, DT);
        }
    }
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        assert_true(fabs(oa.leg[i].z_m - ob.leg[i].z_m) < 2e-3);
        assert_true(isfinite(oa.leg[i].x_m));
    }
}

/* cpg_reset restarts the trot with the commanded config: the same state as a fresh cpg_init,
 * also after a parameter change that was still being approached. */
static void test_reset(void **unused)
{
    (void)unused;
    cpg_config_t c = base_cfg(1);
    cpg_t s = make(&c);
    cpg_out_t o;
    for (int k = 0; k < 700; k++) {
        cpg_step(&s, &no_td, &o, DT);
    }
    cpg_config_t c2 = c;
    c2.step_freq_hz = 1.2;
    c2.step_height_m = 0.07;
    assert_int_equal(cpg_set_config(&s, &c2, NULL, 0), 0);
    cpg_step(&s, &no_td, &o, DT);
    cpg_reset(&s);
    cpg_t fresh = make(&c2);
    assert_memory_equal(&s, &fresh, sizeof s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_limit_cycle_is_the_ellipse),
        cmocka_unit_test(test_period_and_swing_time),
        cmocka_unit_test(test_trot_locking),
        cmocka_unit_test(test_touchdown_cut_any_height),
        cmocka_unit_test(test_stance_below_cycle_lifts_off),
        cmocka_unit_test(test_stance_above_cycle_lifts_off),
        cmocka_unit_test(test_parameter_change_no_jump),
        cmocka_unit_test(test_velocity_consistent),
        cmocka_unit_test(test_soft_landing),
        cmocka_unit_test(test_alpha_and_speed),
        cmocka_unit_test(test_refusals_and_dt),
        cmocka_unit_test(test_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
