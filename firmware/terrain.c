/* terrain: blind odometry, foothold elevations, step/face, stall, body height. See terrain.h. */
#include "firmware/terrain.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware/kin.h"

#define ELEV_LIMIT_M  0.35 /* an elevation estimate beyond this is an error, not a step */
#define FACE_BEHIND_M 0.05 /* no impact felt: the face is this far behind the front footholds */

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(terrain_config_t, key, field, def, lo, hi, unit, doc)
const param_t terrain_params[] = {
    P("terrain.min_lift_m", min_lift_m, 0.03, 0.0, 0.2, "m",
      "adapt off: an ellipse origin is raised only as far as needed to keep this lift above "
      "the leg's last foothold (else a touchdown above the apex would never lift off)"),
    P("terrain.body_rate_m_s", body_rate_m_s, 0.05, 0.0, 1.0, "m/s",
      "adapt on: rate at which the trunk height follows the mean foothold elevation"),
    P("terrain.load_n", load_n, 120.0, 10.0, 1000.0, "N",
      "a stance foot's elevation is measured once it carries this estimated force"),
    P("terrain.deadband_m", deadband_m, 0.03, 0.0, 0.2, "m",
      "a foothold elevation estimate moves only if it changes by more than this (stops the "
      "estimates' small errors from random-walking the legs apart)"),
    P("terrain.stance_tau_s", stance_tau_s, 0.15, 0.01, 5.0, "s",
      "a stance foot's height settles from where it touched to the terrain target with this "
      "time constant (kinematic trunk height control)"),
    P("terrain.still_m_s", still_m_s, 0.15, 0.01, 1.0, "m/s",
      "a foothold elevation is taken only while the foot and each stance foot it is measured "
      "against move vertically alike relative to the trunk (within this): a foot still falling "
      "past the face or sliding off the corner already reads as loaded"),
    P("terrain.min_step_m", min_step_m, 0.04, 0.005, 0.3, "m",
      "front feet standing this much above the hind ones count as a step"),
    P("terrain.up_margin_m", up_margin_m, 0.02, 0.0, 0.1, "m",
      "stepup.blind: a hind foot still below is measured up only if it stands within this of "
      "the step top the front feet found (a foot pressed against the face, its shank on the "
      "edge, reads 7-8 cm of an 11 cm step; until then it keeps the high swing)"),
    PARAM_END,
};
#undef P

void terrain_default_config(terrain_config_t *cfg)
{
    param_defaults(cfg, terrain_params);
}

int terrain_check_config(const terrain_config_t *cfg, char *err, size_t n)
{
    return param_check(cfg, terrain_params, err, n);
}

void terrain_reset(terrain_t *s)
{
    memset(s, 0, sizeof *s);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        s->elev_done[l] = 1; /* the start ground: elevation 0, known */
    }
    s->est.face_x_m = NAN;
}

void terrain_init(terrain_t *s)
{
    terrain_reset(s);
}

int terrain_below(const terrain_est_t *e, int leg)
{
    return e->elev_m[leg] - e->hind_low_m < 0.5 * e->step_full_m;
}

/* Odometry: the mean displacement of the stance feet that stood the tick before too. */
static void odometry(terrain_t *s, const terrain_in_t *in)
{
    double dx = 0.0;
    int nst = 0;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (in->stance[l] && s->odo_ok[l]) {
            dx -= in->foot_m[l][0] - s->foot_prev_m[l][0];
            nst++;
        }
    }
    if (nst > 0) {
        s->est.odom_x_m += dx / nst;
    }
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        /* every stance foot counts, also while its load ramps in (leaving those out lost
         * ~10 % of the distance); a held touchdown does not (the foot may still move) */
        s->odo_ok[l] = in->stance[l];
        for (int i = 0; i < 3; i++) {
            s->foot_prev_m[l][i] = in->foot_m[l][i];
        }
    }
}

/* One foothold. Returns 0: no reference yet (retried), 1: measured, 2: a hind foot partly up
 * (hind-rule: no estimate, no reference this stance). */
static int foothold(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in, int leg)
{
    terrain_est_t *e = &s->est;
    double sum = 0.0;
    int n = 0;
    /* References: feet measured in their own current stance. Walking forward the front feet
     * meet a step first, and a front foot just landed on it still carries its old elevation;
     * measured against it a hind foot read a step down (-11 cm) that is not there, and the step
     * the hind legs then planned for was half the real one (9 of 300 seeds stalled so at
     * 11 cm). A front foot with no such reference may use an unmeasured hind foot (walking
     * forward, the front foot is the one that met the step), never the other front foot: a
     * front foot on the ground measured against one just landed on the top read -10 cm. */
    /* A hind foot after a high swing may also use a front foot known up the step: in the
     * transition the hind feet are unsure and the front feet's own footholds need a measured
     * reference, so without this nobody was ever measured again (the transition never ended;
     * seen on every 45 s run at 11 cm). A front foot standing on the step's top stays there. */
    int up_ref = e->front_up && !hyq_is_front(leg) && s->elev_unsure[leg];
    for (int pass = 0; pass < 2 && n == 0; pass++) {
        if (pass == 1 && !hyq_is_front(leg)) {
            break;
        }
        for (int k = 0; k < HYQ_N_LEGS; k++) {
            int known_up = up_ref && hyq_is_front(k) &&
                           e->elev_m[k] - e->hind_low_m > e->step_full_m - cfg->up_margin_m;
            if (k != leg && in->stance[k] && in->loaded[k] && in->fz_n[k] > cfg->load_n &&
                !s->elev_unsure[k] &&
                (s->elev_done[k] || known_up || (pass == 1 && !hyq_is_front(k)))) {
                if (fabs(in->vz_m_s[k] - in->vz_m_s[leg]) > cfg->still_m_s) {
                    return 0; /* not settled: retried */
                }
                sum += e->elev_m[k] + in->foot_m[leg][2] - in->foot_m[k][2];
                n++;
            }
        }
    }
    if (n == 0) {
        return 0;
    }
    double est = sum / n;
    if (e->front_up && in->hind_rules && !hyq_is_front(leg) && terrain_below(e, leg) &&
        est - e->hind_low_m < e->step_full_m - cfg->up_margin_m) {
        /* a hind foot not up yet, now partly up: on the corner, or held against the face by
         * its shank on the edge (that reads 7-8 cm of an 11 cm step, so any fixed fraction of
         * the step is too lax; on the top it reads the step within ~1 cm) */
        return 2;
    }
    if (fabs(est - e->elev_m[leg]) > cfg->deadband_m) {
        e->elev_m[leg] = clampd(est, -ELEV_LIMIT_M, ELEV_LIMIT_M);
    }
    return 1;
}

void terrain_sense(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in,
                   terrain_out_t *out)
{
    memset(out->elev_changed, 0, sizeof out->elev_changed);
    odometry(s, in);
    terrain_est_t *e = &s->est;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        out->elev_before_m[l] = e->elev_m[l];
        /* A hind foot taken as up while the hind legs step up may have been on the corner and
         * slid off it later in the same stance: it is watched for the rest of the stance. */
        int watch = s->elev_done[l] && e->front_up && !hyq_is_front(l) && in->hind_rules &&
                    !terrain_below(e, l);
        /* So is a front foot just found up a step: one on the corner slides back off it in the
         * same stance, and as a reference it then gave the hind feet a step (and the hind legs a
         * plan) of a fraction of the real one (seen at 11 cm: 0.1 m read for a foot at 0). */
        watch = watch || (s->elev_done[l] && s->elev_rose[l]);
        if (in->stance[l] && in->loaded[l] && (!s->elev_done[l] || watch) &&
            in->fz_n[l] > cfg->load_n) {
            double before = e->elev_m[l];
            int r = foothold(s, cfg, in, l);
            s->elev_done[l] = r != 0;
            if (hyq_is_front(l) && e->elev_m[l] > before + cfg->min_step_m) {
                s->elev_rose[l] = 1;
            }
            if (r == 1) {
                s->elev_unsure[l] = 0;
            } else if (r == 2) {
                s->elev_unsure[l] = 1;
            }
            out->elev_changed[l] = e->elev_m[l] != out->elev_before_m[l];
        }
    }
}

void terrain_touchdown(terrain_t *s, int leg, int unsure, double up_m)
{
    if (unsure) {
        s->elev_unsure[leg] = 1;
    } else if (up_m != 0.0) {
        s->est.elev_m[leg] = s->est.elev_m[leg] + up_m;
    }
    s->elev_done[leg] = 0;
    s->elev_rose[leg] = 0;
}

/* What the front feet found: a step (its height, and where its face was in odometry). */
static void detect_step(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in,
                        terrain_out_t *out)
{
    terrain_est_t *e = &s->est;
    const double *el = e->elev_m;
    double front = 0.5 * (el[HYQ_LF] + el[HYQ_RF]);
    double hind = 0.5 * (el[HYQ_LH] + el[HYQ_RH]);
    int up = el[HYQ_LF] - hind > cfg->min_step_m && el[HYQ_RF] - hind > cfg->min_step_m;
    out->front_up_now = 0;
    if (up && !e->front_up) {
        e->front_up = 1;
        e->step_h_m = front - hind;
        e->hind_low_m = fmin(el[HYQ_LH], el[HYQ_RH]);
        e->step_full_m = front - e->hind_low_m;
        e->step_first_m = e->step_full_m;
        if (!isfinite(e->face_x_m)) {
            /* no impact felt (the feet swung over it): the face is behind the front footholds */
            double xf = fmin(in->foot_m[HYQ_LF][0], in->foot_m[HYQ_RF][0]);
            e->face_x_m = e->odom_x_m + xf - FACE_BEHIND_M;
        }
        out->front_up_now = 1;
    } else if (e->front_up) {
        /* the lower level as the hind feet measure it now (a foothold taken while a front
         * foot's own elevation was still stale can have put it below the start ground) */
        double low_now = fmin(el[HYQ_LH], el[HYQ_RH]);
        if (low_now > e->hind_low_m + cfg->deadband_m && front - low_now > cfg->min_step_m) {
            e->hind_low_m = low_now;
            e->step_full_m = front - low_now;
        }
        if (front - hind > cfg->min_step_m) {
            e->step_h_m = front - hind;
        } else if (front - hind < 0.5 * cfg->min_step_m) {
            e->front_up = 0; /* all up (or down again): the next step is a new one */
            e->face_x_m = NAN;
        }
    }
    e->one_up = el[HYQ_LF] - hind > cfg->min_step_m || el[HYQ_RF] - hind > cfg->min_step_m;
}

void terrain_step(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in,
                  terrain_out_t *out, double dt_s)
{
    terrain_est_t *e = &s->est;
    detect_step(s, cfg, in, out);
    /* Stall: with the front feet up, the odometry (sampled every 0.5 s) advanced less than a
     * fifth of one second's commanded travel since the sample before; judged from the second
     * sample on. */
    s->stall_clock_s += dt_s;
    if (s->stall_clock_s >= 0.5) {
        s->stall_clock_s = 0.0;
        s->odom_hist_m[0] = s->odom_hist_m[1];
        s->odom_hist_m[1] = e->odom_x_m;
        s->odom_hist_n = s->odom_hist_n < 2 ? s->odom_hist_n + 1 : 2;
        e->stalled = e->front_up && s->odom_hist_n >= 2 &&
                     e->odom_x_m - s->odom_hist_m[0] < 0.2 * in->speed_m_s * 1.0;
    }
    /* Trunk height follows the mean foothold elevation (adapt) or stays (paper). */
    const double *el = e->elev_m;
    double front = 0.5 * (el[HYQ_LF] + el[HYQ_RF]);
    double hind = 0.5 * (el[HYQ_LH] + el[HYQ_RH]);
    double target = in->adapt ? 0.5 * (front + hind) : 0.0;
    double dmax = cfg->body_rate_m_s * dt_s;
    e->body_z_m += clampd(target - e->body_z_m, -dmax, dmax);
}

void terrain_impact(terrain_t *s, int leg, double foot_x_m)
{
    if (hyq_is_front(leg) && !isfinite(s->est.face_x_m)) {
        s->est.face_x_m = s->est.odom_x_m + foot_x_m + KIN_FOOT_RADIUS_M;
    }
}

double terrain_origin_z(const terrain_est_t *e, const terrain_config_t *cfg, int leg, int adapt,
                        double step_height_m)
{
    if (adapt) {
        return e->elev_m[leg];
    }
    double room = step_height_m - cfg->min_lift_m;
    double need = e->elev_m[leg] - (room > 0.0 ? room : 0.0);
    return need > 0.0 ? need : 0.0;
}

/* ---- the swing modifier (swing.h) ------------------------------------------------------ */
static void sw_reset(void *self, const void *cfg)
{
    (void)cfg;
    terrain_reset(self);
}

/* The estimator's input from what the trot sensed this tick (before the phase changes). */
static void sw_input(const swing_ctx_t *x, terrain_in_t *tin)
{
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const swing_leg_t *g = &x->leg[l];
        tin->stance[l] = g->stance;
        tin->loaded[l] = g->loaded;
        tin->fz_n[l] = g->grf_valid ? g->grf_h_n[2] : 0.0;
        tin->vz_m_s[l] = g->vel_h_m_s[2];
        memcpy(tin->foot_m[l], g->foot_body_m, sizeof tin->foot_m[l]);
    }
    tin->hind_rules = x->hind_rules;
    tin->adapt = x->adapt_enable;
    tin->speed_m_s = x->cpg->speed_m_s;
}

static void sw_sense(void *self, const void *cfg, swing_ctx_t *x)
{
    terrain_t *s = self;
    terrain_in_t tin;
    sw_input(x, &tin);
    terrain_out_t tout;
    terrain_sense(s, cfg, &tin, &tout);
    const double *el = s->est.elev_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (tout.elev_changed[l]) {
            ctl_event_t *e = ctl_push_event(x->ev, x->t_us, CTL_EV_INFO, l,
                                            "%s foothold elevation %.3f m (was %.3f)",
                                            hyq_leg_name(l), el[l], tout.elev_before_m[l]);
            if (e) {
                e->value[0] = el[l];
                e->value[1] = tout.elev_before_m[l];
            }
        }
    }
}

static void sw_touchdown(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    const swing_leg_t *g = &x->leg[leg];
    const swing_intent_t *in = g->intent;
    double up_m = in->up_check && g->td_z_m > in->up_above_m ? in->up_m : 0.0;
    terrain_touchdown(self, leg, in->unsure, up_m);
}

static void sw_tick(void *self, const void *cfg, swing_ctx_t *x, double dt_s)
{
    terrain_t *s = self;
    terrain_in_t tin;
    sw_input(x, &tin);
    terrain_out_t tout;
    terrain_step(s, cfg, &tin, &tout, dt_s);
    if (tout.front_up_now) {
        ctl_event_t *e = ctl_push_event(x->ev, x->t_us, CTL_EV_INFO, -1,
                                        "front feet up a %.3f m step, face at odometry x %.3f m",
                                        s->est.step_h_m, s->est.face_x_m);
        if (e) {
            e->value[0] = s->est.step_h_m;
            e->value[1] = s->est.face_x_m;
        }
    }
}

static void sw_impact(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    terrain_impact(self, leg, x->leg[leg].foot_body_m[0]);
}

static double sw_origin_z(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                          double z_m)
{
    const terrain_t *s = self;
    return z_m + terrain_origin_z(&s->est, cfg, leg, x->adapt_enable, x->cpg->step_height_m);
}

const swing_mod_t terrain_swing = {
    .name = "terrain",
    .reset = sw_reset,
    .sense = sw_sense,
    .touchdown = sw_touchdown,
    .tick = sw_tick,
    .impact = sw_impact,
    .origin_z = sw_origin_z,
};
