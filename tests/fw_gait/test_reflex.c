/* reflex_: the peak of r against the wanted r_max over the paper's parameter ranges, checked
 * against an RK4 integration of eq. 1 written here; shared settling of r and theta;
 * continuity at the start and the end; the schedule; refusals. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/reflex.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

/* ---- independent reference: eq. 1 with Kd = 9.2 / t_rfx, Kp = Kd^2 / 4, RK4 ------------- */
typedef struct {
    double kd, kp, f, t_ret;
} ref_sys_t;

static void ref_deriv(const ref_sys_t *s, double t, const double y[4], double dy[4])
{
    double fr = t < s->t_ret ? s->f : 0.0;
    dy[0] = y[1];
    dy[1] = fr - s->kd * y[1] - s->kp * y[0];
    dy[2] = y[3];
    dy[3] = -s->kd * y[3] - s->kp * y[2];
}

/* One RK4 step; the caller never lets a step straddle t_ret. */
static void ref_rk4(const ref_sys_t *s, double t, double h, double y[4])
{
    double k1[4], k2[4], k3[4], k4[4], tmp[4];
    /* evaluate the pulse at the left end of the step for all stages: exact for a step that
     * lies entirely on one side of t_ret */
    double tl = t + 1e-3 * h;
    ref_deriv(s, tl, y, k1);
    for (int i = 0; i < 4; i++) {
        tmp[i] = y[i] + 0.5 * h * k1[i];
    }
    ref_deriv(s, tl, tmp, k2);
    for (int i = 0; i < 4; i++) {
        tmp[i] = y[i] + 0.5 * h * k2[i];
    }
    ref_deriv(s, tl, tmp, k3);
    for (int i = 0; i < 4; i++) {
        tmp[i] = y[i] + h * k3[i];
    }
    ref_deriv(s, tl, tmp, k4);
    for (int i = 0; i < 4; i++) {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/* Advances the reference from t0 to t1 in steps of at most hmax, stopping at t_ret. */
static void ref_advance(const ref_sys_t *s, double t0, double t1, double hmax, double y[4])
{
    double t = t0;
    while (t < t1 - 1e-15) {
        double te = t1;
        if (t < s->t_ret && t1 > s->t_ret) {
            te = s->t_ret;
        }
        int n = (int)ceil((te - t) / hmax);
        double h = (te - t) / n;
        for (int i = 0; i < n; i++) {
            ref_rk4(s, t + i * h, h, y);
        }
        t = te;
    }
}

static reflex_t started(double t_rfx, double r_max, double th0, double t_ret)
{
    reflex_t s;
    reflex_config_t cfg;
    reflex_default_config(&cfg);
    cfg.r_end_m = 1e-6;
    assert_int_equal(reflex_init(&s, &cfg, NULL, 0), 0);
    char err[128];
    assert_int_equal(reflex_start(&s, t_rfx, r_max, th0, t_ret, err, sizeof err), 0);
    return s;
}

/* Peak of r sampled by the firmware and by the reference, and the largest gap between the
 * two at the firmware's sample times, over the sweep t_rfx in [0.1, 1] s, t_ret in
 * [0.02, 0.2] s, at dt 1 ms and at an odd 0.7 ms. */
static void test_peak_sweep(void **unused)
{
    (void)unused;
    const double t_rfx[] = {0.1, 0.15, 0.2, 0.3, 0.5, 0.75, 1.0};
    const double t_ret[] = {0.02, 0.035, 0.05, 0.1, 0.15, 0.2};
    const double dts[] = {1e-3, 7e-4};
    const double r_max = 0.13;
    double worst_fw = 0.0, worst_ref = 0.0, worst_gap = 0.0;
    for (size_t a = 0; a < sizeof t_rfx / sizeof t_rfx[0]; a++) {
        for (size_t b = 0; b < sizeof t_ret / sizeof t_ret[0]; b++) {
            for (size_t c = 0; c < sizeof dts / sizeof dts[0]; c++) {
                double dt = dts[c];
                reflex_t s = started(t_rfx[a], r_max, 150 * DEG, t_ret[b]);
                double kd = 9.2 / t_rfx[a];
                ref_sys_t rs = {kd, kd * kd / 4.0, s.f_m_s2, t_ret[b]};
                double y[4] = {0.0, 0.0, 150 * DEG, 0.0};
                double peak_fw = 0.0, peak_ref = 0.0, t = 0.0;
                reflex_out_t o;
                reflex_in_t in = {0};
                int nsteps = (int)(3.0 * t_rfx[a] / dt);
                for (int k = 0; k < nsteps; k++) {
                    assert_int_equal(reflex_step(&s, &in, &o, dt), 0);
                    ref_advance(&rs, t, t + dt, dt / 50.0, y);
                    t += dt;
                    if (!o.active) {
                        break;
                    }
                    peak_fw = fmax(peak_fw, o.r_m);
                    peak_ref = fmax(peak_ref, y[0]);
                    worst_gap = fmax(worst_gap, fabs(o.r_m - y[0]) / r_max);
                    worst_gap = fmax(worst_gap, fabs(o.theta_rad - y[2]) / (150 * DEG));
                }
                /* A sampled maximum sits below the true peak by about r'' dt^2 / 8. */
                double rel_fw = fabs(peak_fw - r_max) / r_max;
                double rel_ref = fabs(peak_ref - r_max) / r_max;
                worst_fw = fmax(worst_fw, rel_fw);
                worst_ref = fmax(worst_ref, rel_ref);
                assert_true(rel_fw < 1e-3);
                assert_true(rel_ref < 1e-3);
            }
        }
    }
    /* The firmware's samples lie on the continuous solution: far below the 0.1 % budget. */
    assert_true(worst_gap < 1e-6);
    print_message("reflex peak: worst |max r - r_max| / r_max firmware %.2e, RK4 %.2e; worst "
                  "sample gap to RK4 %.2e (of r_max, theta0)\n",
                  worst_fw, worst_ref, worst_gap);
}

/* The true (continuous) peak is exactly r_max: refine the sample maximum at a fine dt. */
static void test_peak_exact_fine_dt(void **unused)
{
    (void)unused;
    reflex_t s = started(0.5, 0.1, 150 * DEG, 0.05);
    double tp = 0.0;
    reflex_force_for_peak(0.5, 0.1, 0.05, &tp);
    /* Step exactly to the predicted peak time, in two irregular steps. */
    reflex_out_t o;
    reflex_in_t in = {0};
    reflex_step(&s, &in, &o, 0.3 * tp);
    reflex_step(&s, &in, &o, 0.7 * tp);
    assert_true(fabs(o.r_m - 0.1) < 1e-12);
    assert_true(fabs(o.xd_m_s * cos(o.theta_rad) + o.zd_m_s * sin(o.theta_rad)) < 1e-9);
    /* and it is a maximum */
    reflex_out_t o2;
    reflex_step(&s, &in, &o2, 1e-4);
    assert_true(o2.r_m < o.r_m);
}

/* Time after which a signal stays below frac of its peak. */
static double settle_time(const double *x, int n, double dt, double frac)
{
    double peak = 0.0;
    for (int i = 0; i < n; i++) {
        peak = fmax(peak, fabs(x[i]));
    }
    for (int i = n - 1; i >= 0; i--) {
        if (fabs(x[i]) > frac * peak) {
            return (i + 1) * dt;
        }
    }
    return 0.0;
}

static void test_r_theta_settle_together(void **unused)
{
    (void)unused;
    enum { N = 4000 };
    static double r[N], th[N];
    const double t_rfx[] = {0.2, 0.5, 1.0};
    for (size_t a = 0; a < 3; a++) {
        double dt = t_rfx[a] * 4.0 / N;
        reflex_t s = started(t_rfx[a], 0.1, 150 * DEG, 0.1 * t_rfx[a]);
        reflex_out_t o;
        reflex_in_t in = {0};
        for (int k = 0; k < N; k++) {
            reflex_step(&s, &in, &o, dt);
            r[k] = o.r_m;
            th[k] = o.theta_rad;
        }
        double tr = settle_time(r, N, dt, 0.01), tt = settle_time(th, N, dt, 0.01);
        /* Both in [1, 2] t_rfx and within 0.4 t_rfx of each other (r, a pulse response, has
         * one more factor t: 1.72 against 1.44 t_rfx; with a pole twice as fast for theta they
         * would be a whole t_rfx apart). */
        assert_true(tr > t_rfx[a] && tr < 2.0 * t_rfx[a]);
        assert_true(tt > t_rfx[a] && tt < 2.0 * t_rfx[a]);
        assert_true(fabs(tr - tt) < 0.4 * t_rfx[a]);
        /* Same pole: r / theta levels off late on (4 % from 2 to 3 t_rfx; a pole 1.5 times
         * faster for theta would make it grow tenfold). */
        int k1 = (int)(2.0 * t_rfx[a] / dt), k2 = (int)(3.0 * t_rfx[a] / dt);
        double q1 = r[k1] / th[k1], q2 = r[k2] / th[k2];
        assert_true(fabs(q2 / q1 - 1.0) < 0.1);
        if (a == 1) {
            print_message("reflex settle (1 %%) t_rfx 0.5 s: r %.3f s, theta %.3f s\n", tr, tt);
        }
    }
}

/* No jump when it starts (r = 0, r' = 0) nor when it ends (below r_end_m). */
static void test_continuity_start_end(void **unused)
{
    (void)unused;
    reflex_t s;
    reflex_config_t cfg;
    reflex_default_config(&cfg);
    assert_int_equal(reflex_init(&s, &cfg, NULL, 0), 0);
    const double dt = 1e-3;
    reflex_out_t o, prev;
    reflex_in_t in = {0};
    reflex_step(&s, &in, &prev, dt);
    assert_false(prev.active);
    assert_true(prev.x_m == 0.0 && prev.z_m == 0.0);
    in.trigger = 1;
    in.alpha_rad = 135 * DEG;
    in.swing_time_s = 0.3;
    in.r_scale = 1.0;
    in.lag_m = 0.05;
    int starts = 0, ends = 0, k;
    double max_jump = 0.0, max_speed = 0.0, end_jump = -1.0;
    for (k = 0; k < 5000; k++) {
        reflex_step(&s, &in, &o, dt);
        in.trigger = 0;
        starts += o.started;
        ends += o.ended;
        if (o.started) {
            /* first sample after a start: r = F dt^2 / 2 to first order */
            assert_true(o.r_m > 0.0 && o.r_m < 0.5 * s.f_m_s2 * dt * dt * 1.01);
        }
        max_jump = fmax(max_jump, hypot(o.x_m - prev.x_m, o.z_m - prev.z_m));
        max_speed = fmax(max_speed, hypot(o.xd_m_s, o.zd_m_s));
        prev = o;
        if (ends) {
            break;
        }
    }
    assert_true(hypot(o.x_m, o.z_m) > 0.0); /* the last sample is still on the trajectory */
    reflex_step(&s, &in, &o, dt);           /* and the next one is zero */
    assert_true(o.x_m == 0.0 && o.z_m == 0.0 && !o.active);
    end_jump = hypot(prev.x_m, prev.z_m);
    assert_int_equal(starts, 1);
    assert_int_equal(ends, 1);
    assert_false(o.active);
    assert_true(end_jump >= 0.0 && end_jump < cfg.r_end_m);
    /* every step moves at most about |v|max dt */
    assert_true(max_jump <= max_speed * dt * 1.05);
    /* ended after the peak and within a few t_rfx */
    assert_true(k * dt > s.t_peak_s && k * dt < 4.0 * s.t_rfx_s);
}

static void test_velocity_matches_position(void **unused)
{
    (void)unused;
    reflex_t s = started(0.3, 0.12, 135 * DEG, 0.04);
    const double dt = 1e-4;
    reflex_out_t a, b;
    reflex_in_t in = {0};
    reflex_step(&s, &in, &a, dt);
    double worst = 0.0, vmax = 0.0;
    for (int k = 0; k < 6000; k++) {
        reflex_step(&s, &in, &b, dt);
        double fdx = (b.x_m - a.x_m) / dt, fdz = (b.z_m - a.z_m) / dt;
        double mx = 0.5 * (a.xd_m_s + b.xd_m_s), mz = 0.5 * (a.zd_m_s + b.zd_m_s);
        if (fabs(k * dt - 0.04) > 2 * dt) { /* away from the pulse edge (a kink in r') */
            worst = fmax(worst, hypot(fdx - mx, fdz - mz));
        }
        vmax = fmax(vmax, hypot(b.xd_m_s, b.zd_m_s));
        a = b;
    }
    assert_true(vmax > 0.5);
    assert_true(worst < 1e-3 * vmax);
}

static void test_schedule(void **unused)
{
    (void)unused;
    reflex_config_t c;
    reflex_default_config(&c);
    c.t_rfx_min_s = 0.05;
    c.t_rfx_max_s = 0.5;
    double near_apex = reflex_schedule_t_rfx_s(&c, 95 * DEG, 0.6);
    double early = reflex_schedule_t_rfx_s(&c, 170 * DEG, 0.6);
    assert_true(near_apex < early);
    assert_true(fabs(early - 0.6 * 170.0 / 180.0 * c.t_rfx_ratio) < 1e-12 ||
                early == c.t_rfx_max_s);
    assert_true(fabs(near_apex - 0.6 * 95.0 / 180.0) < 1e-12);
    assert_true(reflex_schedule_t_rfx_s(&c, 100 * DEG, 0.01) == c.t_rfx_min_s);
    assert_true(reflex_schedule_t_rfx_s(&c, 179 * DEG, 5.0) == c.t_rfx_max_s);
    assert_true(reflex_schedule_t_rfx_s(&c, NAN, 0.3) == c.t_rfx_min_s);

    /* A trigger through reflex_step uses it, with r_max = r_max_m * r_scale and t_ret = frac
     * t_rfx. */
    reflex_t s;
    assert_int_equal(reflex_init(&s, &c, NULL, 0), 0);
    reflex_in_t in = {1, 120 * DEG, 0.4, 0.7, 0.05};
    reflex_out_t o;
    reflex_step(&s, &in, &o, 1e-3);
    assert_true(o.started && o.active);
    assert_true(fabs(o.t_rfx_s - reflex_schedule_t_rfx_s(&c, 120 * DEG, 0.4)) < 1e-15);
    assert_true(fabs(o.r_max_m - c.r_max_m * 0.7) < 1e-15);
    assert_true(fabs(s.t_ret_s - c.t_ret_frac * o.t_rfx_s) < 1e-15);
    /* a second trigger while running does not restart it */
    double t_before = o.t_s;
    in.alpha_rad = 170 * DEG;
    reflex_step(&s, &in, &o, 1e-3);
    assert_false(o.started);
    assert_true(o.t_s > t_before);
    /* no start on a nonsense input */
    reflex_t s2;
    reflex_init(&s2, &c, NULL, 0);
    reflex_in_t bad = {1, 120 * DEG, 0.0, 1.0, 0.05};
    reflex_step(&s2, &bad, &o, 1e-3);
    assert_false(o.active);
    bad.swing_time_s = 0.3;
    bad.r_scale = NAN;
    reflex_step(&s2, &bad, &o, 1e-3);
    assert_false(o.active);
    /* with a lag required (min_lag_m > 0), a foot that follows its reference (lag within
     * min_lag_m) is not blocked: no start */
    reflex_config_t cl = c;
    cl.min_lag_m = 0.01;
    reflex_init(&s2, &cl, NULL, 0);
    bad.r_scale = 1.0;
    bad.lag_m = cl.min_lag_m;
    reflex_step(&s2, &bad, &o, 1e-3);
    assert_false(o.active);
    bad.lag_m = cl.min_lag_m + 1e-4;
    reflex_step(&s2, &bad, &o, 1e-3);
    assert_true(o.started);
    /* the default (0): no lag needed, a foot ahead of its reference starts too */
    assert_true(c.min_lag_m == 0.0);
    reflex_init(&s2, &c, NULL, 0);
    bad.lag_m = -0.005;
    reflex_step(&s2, &bad, &o, 1e-3);
    assert_true(o.started);
}

/* reflex_reset drops a running reflex (output zero at once) and keeps the schedule: the next
 * trigger gets this config's r_max, not the default's. */
static void test_reset(void **unused)
{
    (void)unused;
    reflex_config_t c;
    reflex_default_config(&c);
    c.r_max_m = 0.2;
    reflex_t s;
    assert_int_equal(reflex_init(&s, &c, NULL, 0), 0);
    reflex_in_t in = {1, 120 * DEG, 0.4, 0.5, 0.05};
    reflex_out_t o;
    for (int k = 0; k < 50; k++) {
        reflex_step(&s, &in, &o, 1e-3);
    }
    assert_true(o.active && o.r_m > 0.01);
    reflex_reset(&s);
    assert_false(s.active);
    in.trigger = 0;
    reflex_step(&s, &in, &o, 1e-3);
    assert_true(!o.active && o.x_m == 0.0 && o.z_m == 0.0);
    in.trigger = 1;
    reflex_step(&s, &in, &o, 1e-3);
    assert_true(o.started && fabs(o.r_max_m - 0.1) < 1e-15);
}

static void expect_start_refused(double t_rfx, double r_max, double th0, double t_ret,
                                 const char *name)
{
    reflex_t s;
    reflex_config_t c;
    reflex_default_config(&c);
    reflex_init(&s, &c, NULL, 0);
    char err[128] = "";
    assert_int_equal(reflex_start(&s, t_rfx, r_max, th0, t_ret, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, name));
    assert_false(s.active);
}

static void test_invalid_refused(void **unused)
{
    (void)unused;
    const double bad[] = {0.0, -0.1, NAN, INFINITY};
    for (int i = 0; i < 4; i++) {
        expect_start_refused(bad[i], 0.1, 2.0, 0.05, "t_rfx");
        expect_start_refused(0.5, bad[i], 2.0, 0.05, "r_max");
        expect_start_refused(0.5, 0.1, 2.0, bad[i], "t_ret");
    }
    expect_start_refused(0.5, 0.1, NAN, 0.05, "theta0");
    expect_start_refused(0.5, 0.1, INFINITY, 0.05, "theta0");

    struct {
        size_t off;
        double v;
        const char *name;
    } cases[] = {
        {offsetof(reflex_config_t, t_rfx_ratio), 0.0, "reflex.t_rfx_ratio"},
        {offsetof(reflex_config_t, t_rfx_min_s), -1.0, "reflex.t_rfx_min_s"},
        {offsetof(reflex_config_t, t_rfx_max_s), 0.05, "t_rfx_max_s"}, /* below min */
        {offsetof(reflex_config_t, r_max_m), NAN, "reflex.r_max_m"},
        {offsetof(reflex_config_t, theta0_rad), 4.0, "reflex.theta0_deg"},
        {offsetof(reflex_config_t, theta0_rad), 0.0, "reflex.theta0_deg"},
        {offsetof(reflex_config_t, t_ret_frac), 0.0, "reflex.t_ret_frac"},
        {offsetof(reflex_config_t, min_lag_m), -0.01, "reflex.min_lag_m"},
        {offsetof(reflex_config_t, r_end_m), 0.0, "r_end_m"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        reflex_config_t c;
        reflex_default_config(&c);
        assert_int_equal(reflex_check_config(&c, NULL, 0), 0);
        memcpy((char *)&c + cases[i].off, &cases[i].v, sizeof(double));
        char err[128] = "";
        assert_int_equal(reflex_check_config(&c, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
        reflex_t s;
        assert_int_equal(reflex_init(&s, &c, NULL, 0), -EINVAL);
    }
    /* a bad dt advances nothing and gives no NaN */
    reflex_t s = started(0.5, 0.1, 2.0, 0.05);
    reflex_out_t o;
    reflex_in_t in = {0};
    reflex_step(&s, &in, &o, 1e-3);
    double r = o.r_m;
    assert_int_equal(reflex_step(&s, &in, &o, NAN), -EINVAL);
    assert_int_equal(reflex_step(&s, &in, &o, 0.0), -EINVAL);
    assert_true(o.r_m == r && isfinite(o.x_m) && isfinite(o.zd_m_s));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_peak_sweep),
        cmocka_unit_test(test_peak_exact_fine_dt),
        cmocka_unit_test(test_r_theta_settle_together),
        cmocka_unit_test(test_continuity_start_end),
        cmocka_unit_test(test_velocity_matches_position),
        cmocka_unit_test(test_schedule),
        cmocka_unit_test(test_invalid_refused),
        cmocka_unit_test(test_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
