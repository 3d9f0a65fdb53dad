/* contact_: touchdown and frontal-impact areas at and around every boundary (alpha 0, +-90,
 * 180 deg; beta 135, -90, -150 deg; force thresholds), debounce, lift-off blanking, one impact
 * per contact (the foot free again re-arms it), the free-foot and the height rules, no overlap
 * of the two areas, refusals. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/contact.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)
#define DT  1e-3

static contact_config_t cfg_with(int td_samples, int imp_samples, double blank_s)
{
    contact_config_t c;
    contact_default_config(&c);
    c.td_min_samples = td_samples;
    c.impact_min_samples = imp_samples;
    c.liftoff_blank_s = blank_s;
    c.free_min_samples = 1;
    return c;
}

static contact_t make(const contact_config_t *c)
{
    contact_t s;
    assert_int_equal(contact_init(&s, c, NULL, 0), 0);
    return s;
}

/* One tick with leg 0 (LF) in swing at alpha_deg, force (fx, 0, fz), its foot rise_m above the
 * ground; other legs in stance. */
static contact_out_t tick_at(contact_t *s, double alpha_rad, double fx, double fz, double rise_m)
{
    contact_in_t in;
    memset(&in, 0, sizeof in);
    in.rise_m[0] = rise_m;
    in.alpha_rad[0] = alpha_rad;
    in.swing[0] = 1;
    in.grf_n[0][0] = fx;
    in.grf_n[0][2] = fz;
    in.grf_valid[0] = 1;
    for (int i = 1; i < HYQ_N_LEGS; i++) { /* stance legs loaded: must never detect */
        in.alpha_rad[i] = alpha_rad;
        in.grf_n[i][0] = fx;
        in.grf_n[i][2] = fz;
        in.grf_valid[i] = 1;
    }
    contact_out_t o;
    assert_int_equal(contact_step(s, &in, &o, DT), 0);
    for (int i = 1; i < HYQ_N_LEGS; i++) {
        assert_false(o.touchdown[i] || o.impact[i]);
    }
    return o;
}

static contact_out_t tick(contact_t *s, double alpha_rad, double fx, double fz)
{
    return tick_at(s, alpha_rad, fx, fz, 0.1);
}

/* Fresh detector, leg 0 in swing, single-sample detection, no blanking. */
static int td_at(double alpha_rad, double fz)
{
    contact_config_t c = cfg_with(1, 1, 0.0);
    contact_t s = make(&c);
    return tick(&s, alpha_rad, 0.0, fz).touchdown[0];
}

/* ... a free tick first (an impact needs a foot that has been free) */
static int impact_at(double alpha_rad, double fx, double fz)
{
    contact_config_t c = cfg_with(1, 1, 0.0);
    contact_t s = make(&c);
    tick(&s, alpha_rad, 0.0, 0.0);
    return tick(&s, alpha_rad, fx, fz).impact[0];
}

static void test_touchdown_alpha_boundaries(void **unused)
{
    (void)unused;
    const double e = 0.01 * DEG, f = 200.0;
    /* upper end: the apex */
    assert_false(td_at(90 * DEG, f));
    assert_true(td_at(90 * DEG - e, f));
    assert_false(td_at(90 * DEG + e, f));
    /* zero: inside the default area (-90, 90) */
    assert_true(td_at(0.0, f));
    assert_true(td_at(e, f));
    assert_true(td_at(-e, f));
    /* lower end of the default area */
    assert_false(td_at(-90 * DEG, f));
    assert_true(td_at(-90 * DEG + e, f));
    assert_false(td_at(-90 * DEG - e, f));
    /* rear half: never */
    assert_false(td_at(180 * DEG, f));
    assert_false(td_at(135 * DEG, f));
    assert_false(td_at(-135 * DEG, f));

    /* The strict "above the centre line" area (0, 90): alpha = 0 is outside. */
    contact_config_t c = cfg_with(1, 1, 0.0);
    c.td_alpha_min_rad = 0.0;
    contact_t s = make(&c);
    assert_false(tick(&s, 0.0, 0.0, f).touchdown[0]);
    assert_false(tick(&s, -e, 0.0, f).touchdown[0]);
    assert_true(tick(&s, e, 0.0, f).touchdown[0]);
}

static void test_touchdown_force_threshold(void **unused)
{
    (void)unused;
    contact_config_t c;
    contact_default_config(&c);
    double th = c.td_force_n;
    assert_false(td_at(45 * DEG, th));
    assert_true(td_at(45 * DEG, th + 0.01));
    assert_false(td_at(45 * DEG, th - 0.01));
    assert_false(td_at(45 * DEG, -500.0)); /* pulled down: not a ground contact */
}

static void test_touchdown_debounce(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(3, 1, 0.0);
    contact_t s = make(&c);
    assert_false(tick(&s, 45 * DEG, 0, 100).touchdown[0]);
    assert_false(tick(&s, 44 * DEG, 0, 100).touchdown[0]);
    assert_false(tick(&s, 43 * DEG, 0, 10).touchdown[0]); /* a gap restarts the count */
    assert_false(tick(&s, 42 * DEG, 0, 100).touchdown[0]);
    assert_false(tick(&s, 41 * DEG, 0, 100).touchdown[0]);
    assert_true(tick(&s, 40 * DEG, 0, 100).touchdown[0]);
    /* invalid sample in between resets too */
    contact_t s2 = make(&c);
    tick(&s2, 45 * DEG, 0, 100);
    tick(&s2, 45 * DEG, 0, 100);
    contact_in_t in;
    memset(&in, 0, sizeof in);
    in.swing[0] = 1;
    in.alpha_rad[0] = 45 * DEG;
    in.grf_n[0][2] = 100;
    in.grf_valid[0] = 0;
    contact_out_t o;
    contact_step(&s2, &in, &o, DT);
    assert_false(o.touchdown[0]);
    assert_false(tick(&s2, 45 * DEG, 0, 100).touchdown[0]);
    assert_false(tick(&s2, 45 * DEG, 0, 100).touchdown[0]);
    assert_true(tick(&s2, 45 * DEG, 0, 100).touchdown[0]);
}

static void test_impact_alpha_boundaries(void **unused)
{
    (void)unused;
    const double e = 0.01 * DEG;
    /* frontal push, beta = 180 deg */
    assert_false(impact_at(90 * DEG, -200, 0));
    assert_true(impact_at(90 * DEG + e, -200, 0));
    assert_false(impact_at(90 * DEG - e, -200, 0));
    assert_true(impact_at(180 * DEG, -200, 0));
    assert_true(impact_at(180 * DEG - e, -200, 0));
    assert_false(impact_at(-180 * DEG + e, -200, 0)); /* rear, below the centre line */
    assert_false(impact_at(0.0, -200, 0));
    assert_false(impact_at(45 * DEG, -200, 0));
}

static void test_impact_beta_boundaries(void **unused)
{
    (void)unused;
    const double a = 135 * DEG, f = 100.0, e = 0.01 * DEG;
    /* around 135 deg (the default; the paper's 120) */
    assert_true(impact_at(a, f * cos(135 * DEG + e), f * sin(135 * DEG + e)));
    assert_false(impact_at(a, f * cos(135 * DEG - e), f * sin(135 * DEG - e)));
    assert_false(impact_at(a, f * cos(125 * DEG), f * sin(125 * DEG))); /* a scuff's friction */
    /* around -90 deg (the default; the paper's -150 below) */
    assert_true(impact_at(a, f * cos(-90 * DEG - e), f * sin(-90 * DEG - e)));
    assert_false(impact_at(a, f * cos(-90 * DEG + e), f * sin(-90 * DEG + e)));
    /* between -90 and 135 the long way round: not frontal */
    assert_false(impact_at(a, 0, f));     /* 90: pushed up */
    assert_false(impact_at(a, f, 0));     /* 0: pushed forward */
    assert_false(impact_at(a, 0.01, -f)); /* beta -89.99 deg: just not beyond -90 */
    /* exactly on the limit: open boundary. Configure beta_hi to the beta of the force used. */
    contact_config_t c = cfg_with(1, 1, 0.0);
    double fx = -60.0, fz = 80.0;
    c.beta_hi_rad = atan2(fz, fx);
    contact_t s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_false(tick(&s, a, fx, fz).impact[0]);
    c.beta_hi_rad = atan2(80.0, 60.0); /* 53 deg: now 127 deg is beyond it */
    s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_true(tick(&s, a, fx, fz).impact[0]);
    c = cfg_with(1, 1, 0.0);
    fx = -80.0;
    fz = -45.0;
    c.beta_lo_rad = atan2(fz, fx);
    s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_false(tick(&s, a, fx, fz).impact[0]);
    /* The friction case: a foot sliding up the face reads beta -135 deg. Detected with the
     * default -90; not with the paper's -150. */
    assert_true(impact_at(a, f * cos(-135 * DEG), f * sin(-135 * DEG)));
    c = cfg_with(1, 1, 0.0);
    c.beta_lo_rad = -150 * DEG;
    s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_false(tick(&s, a, f * cos(-135 * DEG), f * sin(-135 * DEG)).impact[0]);
    s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_true(tick(&s, a, f * cos(-150 * DEG - e), f * sin(-150 * DEG - e)).impact[0]);
    s = make(&c);
    tick(&s, a, 0.0, 0.0);
    assert_false(tick(&s, a, f * cos(-150 * DEG + e), f * sin(-150 * DEG + e)).impact[0]);
}

static void test_impact_force_threshold(void **unused)
{
    (void)unused;
    contact_config_t c;
    contact_default_config(&c);
    double th = c.impact_force_n, b = 160 * DEG;
    assert_false(impact_at(135 * DEG, th * cos(b), th * sin(b)));
    double g = th + 0.01;
    assert_true(impact_at(135 * DEG, g * cos(b), g * sin(b)));
    g = th - 0.01;
    assert_false(impact_at(135 * DEG, g * cos(b), g * sin(b)));
}

/* The hind legs' threshold is their own: a force between the two is an impact of a front foot
 * only. */
static void test_impact_force_hind(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(1, 1, 0.0);
    assert_true(c.impact_force_hind_n > c.impact_force_n);
    double g = 0.5 * (c.impact_force_n + c.impact_force_hind_n), b = 160 * DEG;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        contact_t s = make(&c);
        contact_in_t in;
        memset(&in, 0, sizeof in);
        contact_out_t o;
        for (int k = 0; k < 2; k++) { /* free, then the force */
            in.alpha_rad[leg] = 135 * DEG;
            in.swing[leg] = 1;
            in.rise_m[leg] = 0.1;
            in.grf_valid[leg] = 1;
            in.grf_n[leg][0] = k ? g * cos(b) : 0.0;
            in.grf_n[leg][2] = k ? g * sin(b) : 0.0;
            assert_int_equal(contact_step(&s, &in, &o, DT), 0);
        }
        assert_int_equal(o.impact[leg], hyq_is_front(leg));
    }
}

static void test_liftoff_blanking_and_rearm(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(1, 2, 0.05);
    contact_t s = make(&c);
    int first = -1, n_imp = 0;
    for (int k = 0; k < 200; k++) {
        double fx = k < 10 ? 0.0 : -100.0; /* free for 10 ms, then pressed */
        contact_out_t o = tick(&s, 170 * DEG - k * 0.2 * DEG, fx, 0.0);
        if (o.impact[0]) {
            n_imp++;
            if (first < 0) {
                first = k;
            }
        }
    }
    /* the window opens at 0.05 s (tick 50, the first swing tick being 0); two samples */
    assert_int_equal(first, 51);
    assert_int_equal(n_imp, 1); /* one per contact: the foot never came free again */
    /* free again for a sample (free_min_samples 1 here), then pressed: a second impact */
    assert_false(tick(&s, 120 * DEG, 0.0, 0.0).impact[0]);
    assert_false(tick(&s, 120 * DEG, -100.0, 0.0).impact[0]);
    assert_true(tick(&s, 120 * DEG, -100.0, 0.0).impact[0]);
    /* a stance tick and a new swing re-arm, with a new blanking window */
    contact_in_t in;
    memset(&in, 0, sizeof in);
    contact_out_t o;
    contact_step(&s, &in, &o, DT);
    first = -1;
    for (int k = 0; k < 100; k++) {
        o = tick(&s, 150 * DEG, k < 10 ? 0.0 : -100.0, 0.0);
        if (o.impact[0] && first < 0) {
            first = k;
        }
    }
    assert_int_equal(first, 51);
}

static void test_areas_never_overlap(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(1, 1, 0.0);
    /* a force that satisfies both force rules: Fz 60 > 50 N, beta 149 deg, |F| 117 N */
    for (int k = -3600; k <= 3600; k++) {
        double a = k * 0.05 * DEG;
        contact_t s = make(&c);
        tick(&s, a, 0.0, 0.0); /* free */
        contact_out_t o = tick(&s, a, -100.0, 60.0);
        assert_false(o.td_window[0] && o.impact_window[0]);
        assert_false(o.touchdown[0] && o.impact[0]);
        /* and each area is where it should be */
        assert_int_equal(o.touchdown[0], a > -PI / 2 && a < PI / 2);
        assert_int_equal(o.impact[0], a > PI / 2);
    }
    /* a config that would overlap is refused */
    c.td_alpha_max_rad = 100 * DEG;
    char err[160] = "";
    assert_int_equal(contact_check_config(&c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "td_alpha_max_rad"));
}

/* A foot still loaded from its stance (a late lift-off pushing back) never reads as an impact,
 * however long; once free, the same push does. */
static void test_free_foot_rule(void **unused)
{
    (void)unused;
    contact_config_t c;
    contact_default_config(&c);
    contact_t s = make(&c);
    for (int k = 0; k < 300; k++) { /* loaded, where it lifted off (under slide_rise_m) */
        assert_false(tick_at(&s, 150 * DEG, -60.0, 40.0 + (k % 7), 0.01).impact[0]);
    }
    int n = 0;
    for (int k = 0; k < c.free_min_samples; k++) {
        tick(&s, 150 * DEG, 0.0, 5.0);
    }
    for (int k = 0; k < 10; k++) {
        n += tick(&s, 150 * DEG, -100.0, 0.0).impact[0];
    }
    assert_int_equal(n, 1);
}

/* A foot loaded since its stance that rises slide_rise_m up (sliding up a face it stood
 * against) has its swing's first impact; not a second one, and none with the rule off. */
static void test_slide_rule(void **unused)
{
    (void)unused;
    contact_config_t c;
    contact_default_config(&c);
    for (int on = 0; on <= 1; on++) {
        c.slide_rise_m = on ? 0.025 : 0.0;
        contact_t s = make(&c);
        int n = 0, first = -1;
        for (int k = 0; k < 200; k++) { /* 5 mm per tick up the face, pushed back and down */
            contact_out_t o = tick_at(&s, 150 * DEG, -80.0, -80.0, 0.005 * k);
            if (o.impact[0] && first < 0) {
                first = k;
            }
            n += o.impact[0];
        }
        assert_int_equal(n, on);
        if (on) { /* rise 0.025 passed at k = 6, blanking over at k = 10, then two samples */
            assert_int_equal(first, 11);
        }
    }
}

/* A foot within impact_rise_m of the ground it stands on touches that ground (a scuff, a drag),
 * not an obstacle: no impact; higher, the same force is one. */
static void test_height_rule(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(1, 1, 0.0);
    contact_t s = make(&c);
    tick_at(&s, 120 * DEG, 0.0, 0.0, 0.0);
    assert_false(tick_at(&s, 120 * DEG, -100.0, -10.0, c.impact_rise_m - 0.001).impact[0]);
    s = make(&c);
    tick_at(&s, 120 * DEG, 0.0, 0.0, 0.0);
    assert_true(tick_at(&s, 120 * DEG, -100.0, -10.0, c.impact_rise_m + 0.001).impact[0]);
}

static void test_stance_and_invalid_ignored(void **unused)
{
    (void)unused;
    contact_config_t c = cfg_with(1, 1, 0.0);
    contact_t s = make(&c);
    contact_in_t in;
    memset(&in, 0, sizeof in);
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        in.alpha_rad[i] = 45 * DEG;
        in.grf_n[i][2] = 500.0;
        in.grf_valid[i] = 1;
    }
    contact_out_t o;
    contact_step(&s, &in, &o, DT);
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        assert_false(o.touchdown[i]);
    }
    in.swing[2] = 1;
    in.grf_n[2][2] = NAN;
    contact_step(&s, &in, &o, DT);
    assert_false(o.touchdown[2]);
    in.grf_n[2][2] = 500.0;
    assert_int_equal(contact_step(&s, &in, &o, NAN), -EINVAL);
    assert_false(o.touchdown[2]);
    assert_int_equal(contact_step(&s, &in, &o, DT), 0);
    assert_true(o.touchdown[2]);
}

static void test_config_refused(void **unused)
{
    (void)unused;
    struct {
        size_t off;
        double v;
        const char *name;
    } cases[] = {
        {offsetof(contact_config_t, td_force_n), 0.0, "td_force_n"},
        {offsetof(contact_config_t, td_force_n), NAN, "td_force_n"},
        {offsetof(contact_config_t, td_alpha_min_rad), -4.0, "td_alpha_min_rad"},
        {offsetof(contact_config_t, td_alpha_max_rad), -2.0, "td_alpha_max_rad"},
        {offsetof(contact_config_t, impact_force_n), -1.0, "impact_force_n"},
        {offsetof(contact_config_t, impact_alpha_min_rad), 3.2, "impact_alpha_min_rad"},
        {offsetof(contact_config_t, beta_hi_rad), 0.0, "contact.beta_hi_deg"},
        {offsetof(contact_config_t, beta_hi_rad), 3.2, "contact.beta_hi_deg"},
        {offsetof(contact_config_t, beta_lo_rad), 0.1, "contact.beta_lo_deg"},
        {offsetof(contact_config_t, beta_lo_rad), -3.2, "contact.beta_lo_deg"},
        {offsetof(contact_config_t, liftoff_blank_s), -0.01, "liftoff_blank_s"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        contact_config_t c;
        contact_default_config(&c);
        assert_int_equal(contact_check_config(&c, NULL, 0), 0);
        memcpy((char *)&c + cases[i].off, &cases[i].v, sizeof(double));
        char err[160] = "";
        assert_int_equal(contact_check_config(&c, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, cases[i].name));
    }
    contact_config_t c;
    contact_default_config(&c);
    c.td_min_samples = 0;
    char err[160] = "";
    assert_int_equal(contact_check_config(&c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "td_min_samples"));
    contact_default_config(&c);
    c.impact_min_samples = -1;
    contact_t s;
    assert_int_equal(contact_init(&s, &c, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "impact_min_samples"));
}

/* A restart with the state's own config (contact_init(&s, &s.cfg)) keeps that config. */
static void test_init_in_place(void **state)
{
    (void)state;
    contact_t s;
    contact_config_t c;
    contact_default_config(&c);
    c.td_force_n = 77.0;
    c.beta_lo_rad = -1.5;
    assert_int_equal(contact_init(&s, &c, NULL, 0), 0);
    assert_int_equal(contact_init(&s, &s.cfg, NULL, 0), 0);
    assert_true(s.cfg.td_force_n == 77.0 && s.cfg.beta_lo_rad == -1.5);
    assert_int_equal(contact_init(&s, NULL, NULL, 0), -EINVAL);
}

/* The first tick of a swing, free for 5 ticks then pressed with a constant frontal force, that
 * detects an impact (-1: none). */
static int first_impact(contact_t *s)
{
    for (int k = 0; k < 200; k++) {
        if (tick(s, 150 * DEG, k < 5 ? 0.0 : -100.0, 0.0).impact[0]) {
            return k;
        }
    }
    return -1;
}

/* contact_reset clears the counts and the swing clock mid-swing, and keeps the config (with the
 * defaults the first impact would come at tick 11, not at this config's). */
static void test_reset_keeps_config(void **state)
{
    (void)state;
    contact_config_t c = cfg_with(1, 3, 0.02);
    contact_t s = make(&c);
    int first = first_impact(&s);
    assert_true(first > 0 && first != 11);
    contact_reset(&s);
    assert_int_equal(first_impact(&s), first);
    assert_true(s.cfg.liftoff_blank_s == 0.02 && s.cfg.impact_min_samples == 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_in_place),
        cmocka_unit_test(test_reset_keeps_config),
        cmocka_unit_test(test_touchdown_alpha_boundaries),
        cmocka_unit_test(test_touchdown_force_threshold),
        cmocka_unit_test(test_touchdown_debounce),
        cmocka_unit_test(test_impact_alpha_boundaries),
        cmocka_unit_test(test_impact_beta_boundaries),
        cmocka_unit_test(test_impact_force_threshold),
        cmocka_unit_test(test_impact_force_hind),
        cmocka_unit_test(test_liftoff_blanking_and_rearm),
        cmocka_unit_test(test_free_foot_rule),
        cmocka_unit_test(test_height_rule),
        cmocka_unit_test(test_slide_rule),
        cmocka_unit_test(test_areas_never_overlap),
        cmocka_unit_test(test_stance_and_invalid_ignored),
        cmocka_unit_test(test_config_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
