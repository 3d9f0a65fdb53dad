/* terrain_: odometry, foothold elevations (two feet at known heights, dead band, rejection
 * while feet move differently, the partial-hind rule and the watch), step and face detection,
 * stall, body height, the ellipse origin guard. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/kin.h"
#include "firmware/terrain.h"

#define Z0 (-0.57) /* a foot on the start ground, below the trunk origin */

/* Four loaded stance feet on the start ground, standing still. */
static void standing(terrain_in_t *in)
{
    memset(in, 0, sizeof *in);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        in->stance[l] = 1;
        in->loaded[l] = 1;
        in->fz_n[l] = 200.0;
        in->foot_m[l][0] = hyq_is_front(l) ? 0.37 : -0.37;
        in->foot_m[l][1] = hyq_is_left(l) ? 0.3 : -0.3;
        in->foot_m[l][2] = Z0;
    }
    in->speed_m_s = 0.1;
}

static void fixture(terrain_t *t, terrain_config_t *cfg, terrain_in_t *in)
{
    terrain_default_config(cfg);
    terrain_init(t);
    standing(in);
}

static void test_config(void **st)
{
    (void)st;
    terrain_config_t cfg;
    terrain_default_config(&cfg);
    char err[128];
    assert_int_equal(terrain_check_config(&cfg, err, sizeof err), 0);
    cfg.load_n = 5.0;
    assert_int_equal(terrain_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "load_n"));
    terrain_default_config(&cfg);
    cfg.deadband_m = NAN;
    assert_int_equal(terrain_check_config(&cfg, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "deadband_m"));
    assert_int_equal(terrain_check_config(&cfg, NULL, 0), -EINVAL);
}

static void test_reset(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    fixture(&t, &cfg, &in);
    t.est.elev_m[2] = 0.1;
    t.est.front_up = 1;
    t.est.odom_x_m = 3.0;
    t.est.body_z_m = 0.05;
    t.odo_ok[1] = 1;
    terrain_reset(&t);
    assert_true(t.est.elev_m[2] == 0.0 && !t.est.front_up && t.est.odom_x_m == 0.0);
    assert_true(t.est.body_z_m == 0.0 && !t.odo_ok[1] && isnan(t.est.face_x_m));
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        assert_int_equal(t.elev_done[l], 1); /* the start ground is known */
    }
}

static void test_odometry(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    /* first tick: no stance foot of the tick before, no motion */
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(t.est.odom_x_m == 0.0);
    /* every foot moves back 1 mm per tick: the trunk moved 1 mm forward */
    for (int k = 0; k < 10; k++) {
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            in.foot_m[l][0] -= 0.001;
        }
        terrain_sense(&t, &cfg, &in, &out);
    }
    assert_true(fabs(t.est.odom_x_m - 0.010) < 1e-12);
    /* two feet back 2 mm, one 4 mm, one in swing moving forward: the mean of the stance ones */
    in.stance[HYQ_LF] = 0;
    in.foot_m[HYQ_LF][0] += 0.05;
    in.foot_m[HYQ_RF][0] -= 0.002;
    in.foot_m[HYQ_LH][0] -= 0.002;
    in.foot_m[HYQ_RH][0] -= 0.004;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(fabs(t.est.odom_x_m - (0.010 + 0.008 / 3.0)) < 1e-12);
    /* LF back in stance: it does not count on its first tick (it may still move) */
    in.stance[HYQ_LF] = 1;
    in.foot_m[HYQ_LF][0] -= 0.03;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(fabs(t.est.odom_x_m - (0.010 + 0.008 / 3.0)) < 1e-12);
}

/* LH touched down and is loaded at foot height z; the others are references. */
static int measure_lh(terrain_t *t, const terrain_config_t *cfg, terrain_in_t *in, double z)
{
    terrain_out_t out;
    terrain_touchdown(t, HYQ_LH, 0, 0.0);
    in->foot_m[HYQ_LH][2] = z;
    terrain_sense(t, cfg, in, &out);
    return out.elev_changed[HYQ_LH];
}

static void test_elevation_from_references(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    /* references: RF at elevation 0 (foot at Z0), LF at 0.10 but its foot only 7 cm higher
     * (the estimates disagree by 3 cm), RH not loaded (no reference). LH 12 cm above RF's foot:
     * e = mean(0 + 0.12, 0.10 + 0.05) = 0.135 */
    t.est.elev_m[HYQ_LF] = 0.10;
    in.foot_m[HYQ_LF][2] = Z0 + 0.07;
    in.loaded[HYQ_RH] = 0;
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.12));
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.135) < 1e-12);
    assert_int_equal(t.elev_done[HYQ_LH], 1);
    /* taken once per stance: a later change of the foot height is not read */
    in.foot_m[HYQ_LH][2] = Z0 + 0.30;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.135) < 1e-12);
    assert_false(out.elev_changed[HYQ_LH]);
}

/* References are feet measured in their own current stance. A trot's diagonal LF + RH just
 * landed, LF 11 cm up a step, RH on the start ground, the other pair in the air. The old rule
 * measured RH first against LF's stale elevation (0): RH read -11 cm, a step down that is not
 * there. Now a hind foot waits for a measured reference, and a front foot without one uses any:
 * LF = RH's 0 + 0.11, then RH against LF = 0. */
static void test_hind_needs_measured_references(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    in.stance[HYQ_RF] = in.loaded[HYQ_RF] = 0;
    in.stance[HYQ_LH] = in.loaded[HYQ_LH] = 0;
    terrain_touchdown(&t, HYQ_LF, 0, 0.0);
    terrain_touchdown(&t, HYQ_RH, 0, 0.0);
    in.foot_m[HYQ_LF][2] = Z0 + 0.11;
    /* LF's load still ramping in: RH has no measured reference, it waits */
    in.loaded[HYQ_LF] = 0;
    terrain_sense(&t, &cfg, &in, &out);
    assert_int_equal(t.elev_done[HYQ_RH], 0);
    assert_true(t.est.elev_m[HYQ_RH] == 0.0);
    in.loaded[HYQ_LF] = 1;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(fabs(t.est.elev_m[HYQ_LF] - 0.11) < 1e-12);
    assert_int_equal(t.elev_done[HYQ_RH], 1);
    assert_true(fabs(t.est.elev_m[HYQ_RH]) < 1e-12); /* not -0.11 */
    /* LF rose a step in this stance: it is watched; slid back off the corner (its foot down to
     * the start ground), it reads 0 again before it can mislead anyone */
    in.foot_m[HYQ_LF][2] = Z0;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(fabs(t.est.elev_m[HYQ_LF]) < 1e-12);
    assert_true(out.elev_changed[HYQ_LF]);
}

static void test_dead_band_and_clamp(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    fixture(&t, &cfg, &in);
    /* 2.9 cm up: inside the 3 cm dead band, kept at 0 (but measured) */
    assert_false(measure_lh(&t, &cfg, &in, Z0 + 0.029));
    assert_true(t.est.elev_m[HYQ_LH] == 0.0);
    assert_int_equal(t.elev_done[HYQ_LH], 1);
    /* 3.1 cm: moves */
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.031));
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.031) < 1e-12);
    /* half a metre: clamped to the 0.35 m limit */
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.5));
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.35) < 1e-12);
    assert_true(measure_lh(&t, &cfg, &in, Z0 - 0.5));
    assert_true(fabs(t.est.elev_m[HYQ_LH] + 0.35) < 1e-12);
}

static void test_rejected_while_feet_move_differently(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    /* LH still falling past the face at 0.2 m/s relative to the others: no estimate, retried */
    in.vz_m_s[HYQ_LH] = -0.2;
    assert_false(measure_lh(&t, &cfg, &in, Z0 + 0.08));
    assert_true(t.est.elev_m[HYQ_LH] == 0.0);
    assert_int_equal(t.elev_done[HYQ_LH], 0);
    /* within still_m_s (0.15) of every reference: taken the next tick */
    in.vz_m_s[HYQ_LH] = -0.14;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(out.elev_changed[HYQ_LH]);
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.08) < 1e-12);
    /* the trunk tipping (one reference foot moving): rejected as well */
    in.vz_m_s[HYQ_LH] = 0.0;
    in.vz_m_s[HYQ_RF] = 0.3;
    assert_false(measure_lh(&t, &cfg, &in, Z0));
    assert_int_equal(t.elev_done[HYQ_LH], 0);
}

static void test_load_and_reference_gates(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    /* the measured foot itself must carry load_n and be loaded */
    in.fz_n[HYQ_LH] = 100.0;
    assert_false(measure_lh(&t, &cfg, &in, Z0 + 0.1));
    in.fz_n[HYQ_LH] = 200.0;
    in.loaded[HYQ_LH] = 0;
    terrain_sense(&t, &cfg, &in, &out);
    assert_false(out.elev_changed[HYQ_LH]);
    in.loaded[HYQ_LH] = 1;
    /* no reference carries load_n: nothing to measure against, retried */
    in.fz_n[HYQ_LF] = in.fz_n[HYQ_RF] = in.fz_n[HYQ_RH] = 100.0;
    terrain_sense(&t, &cfg, &in, &out);
    assert_false(out.elev_changed[HYQ_LH]);
    assert_int_equal(t.elev_done[HYQ_LH], 0);
    /* an unsure leg is no reference: only RF (at 0) counts, LF's 0.2 does not */
    in.fz_n[HYQ_LF] = in.fz_n[HYQ_RF] = 200.0;
    t.est.elev_m[HYQ_LF] = 0.2;
    t.elev_unsure[HYQ_LF] = 1; /* landed from a high swing, not measured yet */
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(out.elev_changed[HYQ_LH]);
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.1) < 1e-12);
}

/* The front feet up an 11 cm step, the hind feet at 0. */
static void front_up(terrain_t *t, terrain_config_t *cfg, terrain_in_t *in)
{
    terrain_out_t out;
    fixture(t, cfg, in);
    t->est.elev_m[HYQ_LF] = t->est.elev_m[HYQ_RF] = 0.11;
    in->foot_m[HYQ_LF][2] = in->foot_m[HYQ_RF][2] = Z0 + 0.11;
    in->hind_rules = 1;
    terrain_step(t, cfg, in, &out, 0.001);
    assert_true(out.front_up_now && t->est.front_up);
}

static void test_partial_hind_rule(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    front_up(&t, &cfg, &in);
    /* LH reads 8 cm of the 11 cm step (shank on the edge): below 11 - 2 cm, no estimate, and
     * it is nobody's reference this stance (not retried) */
    assert_false(measure_lh(&t, &cfg, &in, Z0 + 0.08));
    assert_true(t.est.elev_m[HYQ_LH] == 0.0);
    assert_int_equal(t.elev_unsure[HYQ_LH], 1);
    assert_int_equal(t.elev_done[HYQ_LH], 1);
    /* 9.5 cm: within up_margin_m of the top, taken */
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.095));
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.095) < 1e-12);
    assert_int_equal(t.elev_unsure[HYQ_LH], 0);
    /* without the hind rules (odometry step-up), 8 cm is an estimate like any other */
    front_up(&t, &cfg, &in);
    in.hind_rules = 0;
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.08));
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.08) < 1e-12);
    /* a front foot is never held to the rule */
    front_up(&t, &cfg, &in);
    t.est.elev_m[HYQ_LF] = 0.0;
    terrain_touchdown(&t, HYQ_LF, 0, 0.0);
    in.foot_m[HYQ_LF][2] = Z0 + 0.05;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(out.elev_changed[HYQ_LF]);
}

static void test_watch_brings_a_slide_off_back(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    front_up(&t, &cfg, &in);
    assert_true(measure_lh(&t, &cfg, &in, Z0 + 0.10)); /* LH up */
    /* later in the same stance it slid off the corner: watched, so measured again */
    in.foot_m[HYQ_LH][2] = Z0 + 0.005;
    terrain_sense(&t, &cfg, &in, &out);
    assert_true(out.elev_changed[HYQ_LH]);
    assert_true(fabs(t.est.elev_m[HYQ_LH] - 0.005) < 1e-12);
    assert_true(terrain_below(&t.est, HYQ_LH));
    /* below again, and measured: not watched any more */
    in.foot_m[HYQ_LH][2] = Z0 + 0.10;
    terrain_sense(&t, &cfg, &in, &out);
    assert_false(out.elev_changed[HYQ_LH]);
}

static void test_touchdown(void **st)
{
    (void)st;
    terrain_t t;
    terrain_init(&t);
    t.est.elev_m[HYQ_RH] = 0.01;
    terrain_touchdown(&t, HYQ_RH, 0, 0.11);
    assert_true(fabs(t.est.elev_m[HYQ_RH] - 0.12) < 1e-12);
    assert_int_equal(t.elev_done[HYQ_RH], 0);
    assert_int_equal(t.elev_unsure[HYQ_RH], 0);
    terrain_touchdown(&t, HYQ_RH, 1, 0.11); /* unsure: nothing added */
    assert_true(fabs(t.est.elev_m[HYQ_RH] - 0.12) < 1e-12);
    assert_int_equal(t.elev_unsure[HYQ_RH], 1);
}

static void test_step_and_face(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    t.est.odom_x_m = 1.0;
    in.foot_m[HYQ_LF][0] = 0.40;
    in.foot_m[HYQ_RF][0] = 0.35;
    /* one front foot up: one_up, not front_up */
    t.est.elev_m[HYQ_LF] = 0.11;
    t.est.elev_m[HYQ_LH] = 0.01;
    t.est.elev_m[HYQ_RH] = -0.01;
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_true(t.est.one_up && !t.est.front_up && !out.front_up_now);
    /* both up: a step of front - hind mean, the face 5 cm behind the rearmost front foothold */
    t.est.elev_m[HYQ_RF] = 0.09;
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_true(out.front_up_now && t.est.front_up);
    assert_true(fabs(t.est.step_h_m - 0.10) < 1e-12);
    assert_true(fabs(t.est.hind_low_m + 0.01) < 1e-12);
    assert_true(fabs(t.est.step_full_m - 0.11) < 1e-12);
    assert_true(fabs(t.est.face_x_m - (1.0 + 0.35 - 0.05)) < 1e-12);
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_false(out.front_up_now); /* once */
    /* the hind feet re-measured higher (the lower by 4 cm, beyond the dead band): the level
     * follows */
    t.est.elev_m[HYQ_LH] = t.est.elev_m[HYQ_RH] = 0.03;
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_true(fabs(t.est.hind_low_m - 0.03) < 1e-12);
    assert_true(fabs(t.est.step_full_m - 0.07) < 1e-12);
    assert_true(fabs(t.est.step_h_m - 0.07) < 1e-12);
    /* by 2 cm only (within the dead band): the level stays */
    t.est.elev_m[HYQ_LH] = t.est.elev_m[HYQ_RH] = 0.05;
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_true(fabs(t.est.hind_low_m - 0.03) < 1e-12);
    assert_true(fabs(t.est.step_h_m - 0.05) < 1e-12);
    /* both hind feet up: front - hind below half min_step: forgotten */
    t.est.elev_m[HYQ_LH] = t.est.elev_m[HYQ_RH] = 0.09;
    terrain_step(&t, &cfg, &in, &out, 0.001);
    assert_true(!t.est.front_up && isnan(t.est.face_x_m) && !t.est.one_up);
}

static void test_face_from_impact(void **st)
{
    (void)st;
    terrain_t t;
    terrain_init(&t);
    t.est.odom_x_m = 0.5;
    terrain_impact(&t, HYQ_LH, 0.3); /* a hind leg: nothing */
    assert_true(isnan(t.est.face_x_m));
    terrain_impact(&t, HYQ_RF, 0.3);
    assert_true(fabs(t.est.face_x_m - (0.8 + KIN_FOOT_RADIUS_M)) < 1e-12);
    terrain_impact(&t, HYQ_LF, 0.1); /* known already */
    assert_true(fabs(t.est.face_x_m - (0.8 + KIN_FOOT_RADIUS_M)) < 1e-12);
}

/* Runs terrain_step for dur_s at dt with the odometry advancing at v_m_s; the stall flag. */
static int stall_after(terrain_t *t, const terrain_config_t *cfg, terrain_in_t *in, double v_m_s,
                       double dur_s)
{
    terrain_out_t out;
    const double dt = 0.001;
    int n = (int)llround(dur_s / dt);
    for (int k = 0; k < n; k++) {
        t->est.odom_x_m += v_m_s * dt;
        terrain_step(t, cfg, in, &out, dt);
    }
    return t->est.stalled;
}

static void test_stall(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    front_up(&t, &cfg, &in); /* speed 0.1 m/s */
    /* no advance: not yet at 0.9 s (one odometry sample only), stalled by 1.01 s */
    assert_false(stall_after(&t, &cfg, &in, 0.0, 0.9));
    assert_true(stall_after(&t, &cfg, &in, 0.0, 0.11));
    /* advancing at 0.05 m/s (2.5 cm per half second, above a fifth of 0.1 m/s x 1 s): not */
    assert_false(stall_after(&t, &cfg, &in, 0.05, 1.0));
    /* at 0.03 m/s (1.5 cm per half second): stalled */
    assert_true(stall_after(&t, &cfg, &in, 0.03, 1.0));
    /* the front feet down again: no stall, whatever the odometry */
    t.est.elev_m[HYQ_LF] = t.est.elev_m[HYQ_RF] = 0.0;
    assert_false(stall_after(&t, &cfg, &in, 0.0, 1.0));
}

static void test_body_height(void **st)
{
    (void)st;
    terrain_t t;
    terrain_config_t cfg;
    terrain_in_t in;
    terrain_out_t out;
    fixture(&t, &cfg, &in);
    t.est.elev_m[HYQ_LF] = t.est.elev_m[HYQ_RF] = 0.11;
    in.adapt = 1;
    /* target: the mean elevation 5.5 cm, approached at 0.05 m/s */
    terrain_step(&t, &cfg, &in, &out, 0.01);
    assert_true(fabs(t.est.body_z_m - 0.0005) < 1e-12);
    for (int k = 0; k < 200; k++) {
        terrain_step(&t, &cfg, &in, &out, 0.01);
    }
    assert_true(fabs(t.est.body_z_m - 0.055) < 1e-12);
    /* adapt off: back to 0 at the same rate */
    in.adapt = 0;
    terrain_step(&t, &cfg, &in, &out, 0.1);
    assert_true(fabs(t.est.body_z_m - 0.050) < 1e-12);
}

static void test_origin(void **st)
{
    (void)st;
    terrain_config_t cfg;
    terrain_default_config(&cfg); /* min_lift 3 cm */
    terrain_est_t e;
    memset(&e, 0, sizeof e);
    e.elev_m[HYQ_LF] = 0.11;
    e.elev_m[HYQ_RF] = 0.04;
    /* adapt: the elevation itself */
    assert_true(terrain_origin_z(&e, &cfg, HYQ_LF, 1, 0.09) == 0.11);
    /* paper: raised only by what keeps 3 cm of an Hs 9 cm swing above the foothold */
    assert_true(fabs(terrain_origin_z(&e, &cfg, HYQ_LF, 0, 0.09) - 0.05) < 1e-12);
    assert_true(terrain_origin_z(&e, &cfg, HYQ_RF, 0, 0.09) == 0.0);
    /* Hs below min_lift: the whole elevation */
    assert_true(fabs(terrain_origin_z(&e, &cfg, HYQ_RF, 0, 0.02) - 0.04) < 1e-12);
    /* below: the hind level plus half the step */
    e.hind_low_m = 0.01;
    e.step_full_m = 0.10;
    e.elev_m[HYQ_LH] = 0.059;
    e.elev_m[HYQ_RH] = 0.061;
    assert_true(terrain_below(&e, HYQ_LH));
    assert_false(terrain_below(&e, HYQ_RH));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config),
        cmocka_unit_test(test_reset),
        cmocka_unit_test(test_odometry),
        cmocka_unit_test(test_elevation_from_references),
        cmocka_unit_test(test_hind_needs_measured_references),
        cmocka_unit_test(test_dead_band_and_clamp),
        cmocka_unit_test(test_rejected_while_feet_move_differently),
        cmocka_unit_test(test_load_and_reference_gates),
        cmocka_unit_test(test_partial_hind_rule),
        cmocka_unit_test(test_watch_brings_a_slide_off_back),
        cmocka_unit_test(test_touchdown),
        cmocka_unit_test(test_step_and_face),
        cmocka_unit_test(test_face_from_impact),
        cmocka_unit_test(test_stall),
        cmocka_unit_test(test_body_height),
        cmocka_unit_test(test_origin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
