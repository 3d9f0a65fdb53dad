/* stepup_: the transition gait on and off after delay_m / hold_m of commanded travel, blind high
 * swings (plan and profile heights at given swing progress), odometry step-up swings, touchdowns,
 * the ellipse origins and the transition's frequency and duty. The terrain estimate is set by
 * hand (stepup_ reads it only). */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/stepup.h"

static double smooth(double t)
{
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    return t * t * (3.0 - 2.0 * t);
}

/* Front feet up an 11 cm step (lower level 0), hind feet below. */
static void front_up(terrain_est_t *e)
{
    memset(e, 0, sizeof *e);
    e->elev_m[HYQ_LF] = e->elev_m[HYQ_RF] = 0.11;
    e->front_up = 1;
    e->one_up = 1;
    e->step_h_m = 0.11;
    e->step_full_m = 0.11;
    e->face_x_m = NAN;
}

static void test_config(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg);
    char err[128];
    assert_int_equal(stepup_check_config(&cfg, err, sizeof err), 0);
    cfg.td_min = 1.5;
    assert_int_equal(stepup_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "td_min"));
    stepup_default_config(&cfg);
    cfg.blind = 2;
    assert_int_equal(stepup_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "blind"));
    stepup_default_config(&cfg);
    cfg.reach_m = NAN;
    assert_int_equal(stepup_check_config(&cfg, NULL, 0), -EINVAL);
}

/* Ticks of dt until the transition flag changes (at most max); the ticks run. */
static int ticks_until_change(stepup_t *s, const stepup_config_t *cfg, const stepup_in_t *in,
                              double dt, int max)
{
    stepup_out_t out;
    for (int k = 1; k <= max; k++) {
        stepup_step(s, cfg, in, &out, dt);
        if (out.changed) {
            return k;
        }
    }
    return -1;
}

static void test_transition_on_and_off(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* delay 0.3 m, hold 0.2 m */
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    front_up(&e);
    stepup_in_t in = {.ter = &e, .speed_m_s = 0.1};
    /* 0.3 m at 0.1 m/s in 1 ms ticks: 3000 ticks (one more if the sum rounds down) */
    int k = ticks_until_change(&s, &cfg, &in, 0.001, 5000);
    assert_true(k >= 3000 && k <= 3001);
    assert_int_equal(s.trans, 1);
    /* both hind feet up: kept for hold_m = 0.2 m of travel, then off */
    e.elev_m[HYQ_LH] = e.elev_m[HYQ_RH] = 0.10;
    k = ticks_until_change(&s, &cfg, &in, 0.001, 5000);
    assert_true(k >= 2000 && k <= 2002);
    assert_int_equal(s.trans, 0);
    /* one hind foot below again: straight back on (the travel since a front foot is up kept
     * counting during the transition) */
    e.elev_m[HYQ_RH] = 0.0;
    assert_int_equal(ticks_until_change(&s, &cfg, &in, 0.001, 1), 1);
    assert_int_equal(s.trans, 1);
    /* a front foot down before the delay: the travel restarts from 0 */
    stepup_reset(&s);
    assert_true(s.fup_travel_m == 0.0 && !s.trans);
    assert_int_equal(ticks_until_change(&s, &cfg, &in, 0.001, 2000), -1);
    e.one_up = 0;
    e.front_up = 0;
    stepup_out_t out;
    stepup_step(&s, &cfg, &in, &out, 0.001);
    assert_true(s.fup_travel_m == 0.0);
    /* disabled: never */
    front_up(&e);
    cfg.enable = 0;
    stepup_reset(&s);
    assert_int_equal(ticks_until_change(&s, &cfg, &in, 0.001, 5000), -1);
}

static void test_freq_and_duty(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* 0.8 Hz, duty 0.75 */
    stepup_t s;
    stepup_init(&s);
    assert_true(stepup_freq_hz(&s, &cfg, 1.7) == 1.7);
    assert_true(stepup_duty(&s, &cfg, 0.5) == 0.5);
    s.trans = 1;
    assert_true(stepup_freq_hz(&s, &cfg, 1.7) == 0.8);
    assert_true(stepup_freq_hz(&s, &cfg, 0.6) == 0.6); /* only ever lower */
    assert_true(stepup_duty(&s, &cfg, 0.5) == 0.75);
    cfg.freq_hz = 0.0;
    cfg.duty = 0.0;
    assert_true(stepup_freq_hz(&s, &cfg, 1.7) == 1.7);
    assert_true(stepup_duty(&s, &cfg, 0.5) == 0.5);
}

/* Negotiation: from a front impact (or a front foot up) until the hind feet are up and hold_m
 * more, the speed in use is the operator's clamped to [0.08, 0.15] (0 stays 0); outside,
 * untouched. Every front impact starts it again; a hind one does not. */
static void test_negotiation_speed(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* 0.08 .. 0.15 m/s, face_m 0.4, hold 0.2 */
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    memset(&e, 0, sizeof e);
    e.face_x_m = NAN;
    stepup_in_t in = {.ter = &e, .speed_m_s = 0.25, .speed_cmd_m_s = 0.25};
    stepup_out_t out;
    stepup_step(&s, &cfg, &in, &out, 0.001);
    assert_false(out.changed || s.negot);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.25) == 0.25);
    /* a hind impact: nothing; a front impact: on, the speed changes */
    assert_int_equal(stepup_impact(&s, &cfg, HYQ_LH, 0.25), 0);
    assert_false(s.negot);
    assert_int_equal(stepup_impact(&s, &cfg, HYQ_RF, 0.25), 1);
    assert_true(s.negot);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.25) == 0.15);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.05) == 0.08);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.1) == 0.1);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.0) == 0.0); /* in place stays in place */
    /* no step follows: over after face_m = 0.4 m of travel at the speed in use (0.15 m/s) */
    in.speed_m_s = 0.15;
    int k = 1;
    for (; k <= 5000 && s.negot; k++) {
        stepup_step(&s, &cfg, &in, &out, 0.001);
    }
    assert_true(k >= 2660 && k <= 2670); /* 0.4 / 0.15 s in 1 ms ticks, from the impact */
    assert_true(out.changed);
    assert_true(stepup_speed_m_s(&s, &cfg, 0.25) == 0.25);
    /* the next front impact (the face a first false one was not): on again */
    assert_int_equal(stepup_impact(&s, &cfg, HYQ_LF, 0.25), 1);
    assert_true(s.negot);
    for (k = 1; k <= 5000 && s.negot; k++) {
        stepup_step(&s, &cfg, &in, &out, 0.001);
    }
    /* a front foot up: on while up, then hold_m of travel */
    e.one_up = 1;
    stepup_step(&s, &cfg, &in, &out, 0.001);
    assert_true(s.negot && out.changed);
    for (int i = 0; i < 20000; i++) {
        stepup_step(&s, &cfg, &in, &out, 0.001);
        assert_true(s.negot);
    }
    e.one_up = 0;
    for (k = 1; k <= 5000 && s.negot; k++) {
        stepup_step(&s, &cfg, &in, &out, 0.001);
    }
    assert_true(k >= 1330 && k <= 1336); /* 0.2 / 0.15 s */
    /* inside the range nothing changes: the CPG is not told */
    stepup_reset(&s);
    assert_int_equal(stepup_impact(&s, &cfg, HYQ_LF, 0.1), 0);
    assert_true(s.negot);
    /* both 0: off */
    cfg.speed_min_m_s = cfg.speed_max_m_s = 0.0;
    assert_true(stepup_speed_m_s(&s, &cfg, 0.25) == 0.25);
}

/* Given up (walked max_m past the first front foot up, the hind feet taken as past it): the
 * transition and the negotiation end and stay ended while terrain_ still has the front feet up
 * over a hind foot read low (front_up kept in its band, one_up not). Before, the next tick
 * re-armed the negotiation for good: 0.15 m/s of a commanded 0.25. */
static void test_given_up_stays_off(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* max_m 1.5, hold 0.2, 0.08 .. 0.15 m/s */
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    front_up(&e);
    e.elev_m[HYQ_LF] = e.elev_m[HYQ_RF] = 0.078;
    e.elev_m[HYQ_LH] = 0.077;
    e.elev_m[HYQ_RH] = 0.010; /* read low, never measured up again */
    stepup_in_t in = {.ter = &e, .speed_m_s = 0.15, .speed_cmd_m_s = 0.25};
    stepup_out_t out;
    int gave_up = 0;
    for (int k = 0; k < 20000 && !gave_up; k++) {
        e.odom_x_m += in.speed_m_s * 0.001;
        stepup_step(&s, &cfg, &in, &out, 0.001);
        gave_up = out.gave_up;
    }
    assert_true(gave_up && s.trans && s.negot);
    /* the transition's hold, then off; the step band: front_up kept, one_up gone */
    for (int k = 0; k < 3000 && s.trans; k++) {
        e.odom_x_m += in.speed_m_s * 0.001;
        stepup_step(&s, &cfg, &in, &out, 0.001);
    }
    assert_false(s.trans);
    e.one_up = 0;
    in.speed_m_s = 0.25;
    for (int k = 0; k < 10000; k++) {
        e.odom_x_m += in.speed_m_s * 0.001;
        stepup_step(&s, &cfg, &in, &out, 0.001);
        assert_false(s.trans || s.negot);
    }
    assert_true(stepup_speed_m_s(&s, &cfg, 0.25) == 0.25);
    /* the terrain leaves the step (all up): the next step is a new one */
    e.front_up = 0;
    stepup_step(&s, &cfg, &in, &out, 0.001);
    assert_false(s.gave_up);
}

static void test_high_swing_plan(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* clearance 3 cm, reach 12 cm, delay 0.3 m */
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    front_up(&e);
    stepup_in_t in = {.ter = &e, .speed_m_s = 0.1, .step_freq_hz = 0.8, .zs_m = -0.02};
    stepup_out_t out;
    /* before delay_m of travel: no plan */
    s.fup_travel_m = 0.29;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    s.fup_travel_m = 0.31;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_HIGH);
    const stepup_swing_t *su = &s.leg[HYQ_LH];
    assert_true(su->active && su->blind);
    assert_true(fabs(su->land_m - 0.11) < 1e-12 && fabs(su->bump_m - 0.14) < 1e-12);
    assert_true(su->ext_m == 0.12 && su->base_m == -0.02);
    /* the lower level raised since (a hind foot partly up, its shank on the edge): the plan
     * keeps the step first found */
    e.step_first_m = 0.11;
    e.step_full_m = 0.05;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_true(fabs(su->land_m - 0.11) < 1e-12 && fabs(su->bump_m - 0.14) < 1e-12);
    e.step_full_m = 0.11;
    /* front legs, a hind foot already up, the front feet not up, disabled: none */
    stepup_liftoff(&s, &cfg, HYQ_RF, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    e.elev_m[HYQ_RH] = 0.10;
    stepup_liftoff(&s, &cfg, HYQ_RH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    e.front_up = 0;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    assert_false(s.leg[HYQ_LH].active); /* a lift-off clears the last plan */
    e.front_up = 1;
    cfg.enable = 0;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
}

static void test_high_swing_profile(void **st)
{
    (void)st;
    stepup_t s;
    stepup_init(&s);
    stepup_swing_t *su = &s.leg[HYQ_RH];
    su->active = su->blind = 1;
    su->land_m = 0.11;
    su->bump_m = 0.14;
    su->ext_m = 0.12;
    su->base_m = 0.0;
    double dx, dz;
    /* foot height (the ellipse at 0 here) at swing progress s */
    const struct {
        double s, h, x;
    } want[] = {
        {0.0, 0.0, 0.0},
        {0.175, 0.07, 0.0},                      /* rising: half way at half of 35 % */
        {0.35, 0.14, 0.12 * smooth(0.05 / 0.4)}, /* at the apex by 35 % */
        {0.5, 0.14, 0.06},                       /* forward half way at 50 % */
        {0.7, 0.14, 0.12},                       /* reach done by 70 % */
        {0.775, 0.125, 0.12},                    /* half way down to the step top */
        {0.85, 0.11, 0.12},                      /* on the step top at 85 % */
        {0.925, 0.055, 0.12},                    /* on down to the lower level */
        {1.0, 0.0, 0.12},
        {1.2, 0.0, 0.12},
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        stepup_offset(&s, HYQ_RH, want[i].s, 0.0, &dx, &dz);
        assert_true(fabs(dz - want[i].h) < 1e-12);
        assert_true(fabs(dx - want[i].x) < 1e-12);
    }
    /* on the absolute height: the ellipse's own 5 cm count, and the stance height it lifted
     * from (base 2 cm) */
    su->base_m = 0.02;
    stepup_offset(&s, HYQ_RH, 0.35, 0.07, &dx, &dz);
    assert_true(fabs(dz - (0.14 - 0.05)) < 1e-12);
    /* an ellipse already above the profile: nothing added */
    stepup_offset(&s, HYQ_RH, 0.925, 0.10, &dx, &dz);
    assert_true(dz == 0.0);
    /* no plan: zero */
    stepup_offset(&s, HYQ_LH, 0.5, 0.0, &dx, &dz);
    assert_true(dx == 0.0 && dz == 0.0);
}

static void test_odometry_plan_and_profile(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* shank reach 16 cm, past 10 cm, ext max 25 cm */
    cfg.blind = 0;
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    front_up(&e);
    e.odom_x_m = 1.0;
    /* 0.1 m/s at 1 Hz: 10 cm per step */
    stepup_in_t in = {.ter = &e, .speed_m_s = 0.1, .step_freq_hz = 1.0, .foot_x_m = -0.4};
    stepup_out_t out;
    /* no face known: none */
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    /* face 0.3 m ahead of the foot: the next step (10 cm) still lands 20 cm clear (> 16) */
    e.face_x_m = 1.0 - 0.4 + 0.3;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    /* 0.2 m ahead: within reach; ext = 0.2 + 0.10 - 0.10 = 0.2 */
    e.face_x_m = 1.0 - 0.4 + 0.2;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_ODO);
    assert_true(fabs(out.face_m - 0.2) < 1e-12);
    const stepup_swing_t *su = &s.leg[HYQ_LH];
    assert_true(su->active && !su->blind && fabs(su->ext_m - 0.2) < 1e-12);
    assert_true(fabs(su->land_m - 0.11) < 1e-12 && fabs(su->bump_m - 0.14) < 1e-12);
    /* 5 cm ahead: ext clamped up to half of ext_max (12.5 cm) */
    e.face_x_m = 1.0 - 0.4 + 0.05;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_true(fabs(s.leg[HYQ_LH].ext_m - 0.125) < 1e-12);
    /* already 11 cm past it: none */
    e.face_x_m = 1.0 - 0.4 - 0.11;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    /* stalled: the odometry is not believed, the foot is a shank's reach from the face */
    e.stalled = 1;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_ODO);
    assert_true(fabs(out.face_m - 0.16) < 1e-12);
    assert_true(fabs(s.leg[HYQ_LH].ext_m - 0.16) < 1e-12);
    /* the foot itself up more than half the step: none */
    e.elev_m[HYQ_LH] = 0.06;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_int_equal(out.plan, STEPUP_NONE);
    /* a zero frequency (no step travel): the face distance itself */
    e.elev_m[HYQ_LH] = 0.0;
    in.step_freq_hz = 0.0;
    stepup_liftoff(&s, &cfg, HYQ_LH, &in, &out);
    assert_true(fabs(s.leg[HYQ_LH].ext_m - 0.25) < 1e-12); /* 0.16 + 0.10, clamped to 0.25 */

    /* profile: up by 25 %, forward 10-70 %, down to the step top by 100 %, then searching */
    stepup_swing_t *w = &s.leg[HYQ_LH];
    w->ext_m = 0.2;
    double dx, dz;
    stepup_offset(&s, HYQ_LH, 0.125, 0.0, &dx, &dz);
    assert_true(fabs(dz - 0.07) < 1e-12 && fabs(dx - 0.2 * smooth(0.025 / 0.6)) < 1e-12);
    stepup_offset(&s, HYQ_LH, 0.4, 0.0, &dx, &dz);
    assert_true(fabs(dz - 0.14) < 1e-12 && fabs(dx - 0.1) < 1e-12);
    stepup_offset(&s, HYQ_LH, 0.9, 0.0, &dx, &dz);
    assert_true(fabs(dz - 0.125) < 1e-12 && fabs(dx - 0.2) < 1e-12);
    stepup_offset(&s, HYQ_LH, 1.2, 0.0, &dx, &dz);
    assert_true(fabs(dz - 0.055) < 1e-12);
    stepup_offset(&s, HYQ_LH, 1.5, 0.0, &dx, &dz);
    assert_true(dz == 0.0);
}

static void test_touchdown_and_early(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* td_min 0.8 */
    stepup_t s;
    stepup_init(&s);
    int unsure;
    double up;
    /* a high swing: touchdowns before 80 % of the swing ignored; landed: unsure */
    s.leg[HYQ_LH].active = s.leg[HYQ_LH].blind = 1;
    s.leg[HYQ_LH].land_m = 0.11;
    assert_true(stepup_early(&s, &cfg, HYQ_LH, 0.23, 0.3));
    assert_false(stepup_early(&s, &cfg, HYQ_LH, 0.25, 0.3));
    stepup_touchdown(&s, HYQ_LH, 0.11, &unsure, &up);
    assert_true(unsure == 1 && up == 0.0);
    assert_false(s.leg[HYQ_LH].active || s.leg[HYQ_LH].blind);
    assert_false(stepup_early(&s, &cfg, HYQ_LH, 0.0, 0.3));
    /* a step-up swing that touched down above 60 % of its landing height: up by the step */
    s.leg[HYQ_RH].active = 1;
    s.leg[HYQ_RH].land_m = 0.10;
    stepup_touchdown(&s, HYQ_RH, 0.061, &unsure, &up);
    assert_true(unsure == 0 && up == 0.10);
    assert_false(s.leg[HYQ_RH].active);
    s.leg[HYQ_RH].active = 1;
    stepup_touchdown(&s, HYQ_RH, 0.059, &unsure, &up);
    assert_true(unsure == 0 && up == 0.0);
    /* no plan: nothing */
    stepup_touchdown(&s, HYQ_RF, 0.5, &unsure, &up);
    assert_true(unsure == 0 && up == 0.0);
}

static void test_origin(void **st)
{
    (void)st;
    stepup_config_t cfg;
    stepup_default_config(&cfg); /* extend 4 cm, level */
    stepup_t s;
    stepup_init(&s);
    terrain_est_t e;
    front_up(&e);
    e.hind_low_m = 0.01;
    e.elev_m[HYQ_LH] = 0.01;
    e.elev_m[HYQ_RH] = 0.11; /* up */
    const double tz = 0.33;  /* terrain_origin_z's answer */
    /* no transition: the terrain's */
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        assert_true(stepup_origin_z(&s, &cfg, l, &e, 0, tz) == tz);
    }
    s.trans = 1;
    /* a hind leg below: 4 cm longer (over its own elevation with adapt) */
    assert_true(fabs(stepup_origin_z(&s, &cfg, HYQ_LH, &e, 0, tz) + 0.04) < 1e-12);
    assert_true(fabs(stepup_origin_z(&s, &cfg, HYQ_LH, &e, 1, tz) - (0.01 - 0.04)) < 1e-12);
    /* a hind leg up: the terrain's */
    assert_true(stepup_origin_z(&s, &cfg, HYQ_RH, &e, 0, tz) == tz);
    /* level, adapt off: the front legs up the step above the hind level, less the extension */
    assert_true(fabs(stepup_origin_z(&s, &cfg, HYQ_LF, &e, 0, tz) - (0.11 - 0.01 - 0.04)) < 1e-12);
    e.elev_m[HYQ_RF] = 0.03;
    assert_true(stepup_origin_z(&s, &cfg, HYQ_RF, &e, 0, tz) == 0.0); /* never below 0 */
    assert_true(stepup_origin_z(&s, &cfg, HYQ_LF, &e, 1, tz) == tz);  /* adapt: the terrain's */
    cfg.level = 0;
    assert_true(stepup_origin_z(&s, &cfg, HYQ_LF, &e, 0, tz) == tz);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_transition_on_and_off),
        cmocka_unit_test(test_freq_and_duty),
        cmocka_unit_test(test_negotiation_speed),
        cmocka_unit_test(test_given_up_stays_off),
        cmocka_unit_test(test_high_swing_plan),
        cmocka_unit_test(test_high_swing_profile),
        cmocka_unit_test(test_odometry_plan_and_profile),
        cmocka_unit_test(test_touchdown_and_early),
        cmocka_unit_test(test_origin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
