/* stepup: hind transition gait, high swings, step-up swings. See stepup.h. */
#include "firmware/stepup.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static double smooth01(double t)
{
    t = clampd(t, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(stepup_config_t, key, field, def, lo, hi, unit, doc)
#define B(key, field, def, doc) PARAM_B(stepup_config_t, key, field, def, doc)
const param_t stepup_params[] = {
    B("stepup.enable", enable, 1,
      "hind legs: plan their swings up the step the front feet found (1)"),
    B("stepup.blind", blind, 1,
      "hind legs without odometry: from the moment the front feet are measured up a step until "
      "a hind foot is measured up, every swing of that hind foot rises first to the step height "
      "+ stepup.clearance_m, then reaches forward by stepup.reach_m and lands (on the lower "
      "level again: simply repeated) (1); 0: the odometry-planned step-up swing"),
    P("stepup.clearance_m", clearance_m, 0.03, 0.0, 0.2, "m",
      "step-up or high swing: foot apex above the step top"),
    P("stepup.reach_m", reach_m, 0.12, 0.0, 0.3, "m",
      "stepup.blind: extra forward reach of a high swing beyond the nominal step"),
    P("stepup.delay_m", delay_m, 0.30, 0.0, 2.0, "m",
      "high swings and the transition gait start once the commanded travel (speed x time, an "
      "upper bound of the true travel: slip and stalls only lose distance) since a front foot "
      "was first measured up a step exceeds this; the hind feet, about 0.75 m behind, cannot "
      "reach the face sooner (0: from the moment both front feet are up)"),
    P("stepup.td_min", td_min, 0.8, 0.0, 1.0, "",
      "stepup.blind: a high swing ignores touchdowns before this fraction of its swing time (it "
      "is in the air, rising or over the corner, until it comes down to land)"),
    P("stepup.shank_reach_m", shank_reach_m, 0.16, 0.0, 0.3, "m",
      "stepup.blind 0: foot-to-face distance at which a hind shank (knee forward) meets the "
      "edge"),
    P("stepup.past_m", past_m, 0.10, 0.0, 0.3, "m",
      "stepup.blind 0: a step-up swing lands this far past the face"),
    P("stepup.odo_margin_m", odo_margin_m, 0.0, 0.0, 0.5, "m",
      "stepup.blind 0: odometry error allowed for over the front-to-hind distance: step-up "
      "swings start this much earlier (one that lands short is repeated)"),
    P("stepup.ext_max_m", ext_max_m, 0.25, 0.0, 0.3, "m",
      "stepup.blind 0: longest extra forward reach of a step-up swing"),
    P("stepup.freq_hz", freq_hz, 0.8, 0.0, 5.0, "Hz",
      "transition gait: the gait frequency while the front feet are up and a hind foot is not "
      "(longer swings for the high lift; the speed is kept; used only if lower), 0: unchanged"),
    P("stepup.duty", duty, 0.75, 0.0, 0.9, "",
      "transition gait: the duty factor (above 0.5: both diagonals stand together for a while; "
      "a diagonal pair alone cannot hold the trunk tipping about the line between its feet, "
      "and at 0.8 Hz a duty of 0.6 left it alone for 0.5 s per swing: 15-28 deg of roll; 0.75 "
      "gives the 1.7 Hz trot's ~0.3 s), 0: unchanged"),
    B("stepup.level", level, 1,
      "transition gait, adapt off: the front legs' origins go up the full step (not only as "
      "far as terrain.min_lift_m needs), so the trunk stays level and the hind hips high (1)"),
    P("stepup.extend_m", extend_m, 0.04, 0.0, 0.1, "m",
      "transition gait: the hind legs stand this much longer (hips higher; the forward knee "
      "comes back, so the shank meets the edge nearer the foot); with stepup.level the front "
      "legs take the rest of the step"),
    P("stepup.speed_min_m_s", speed_min_m_s, 0.08, 0.0, 0.3, "m/s",
      "negotiation (a front impact or a front foot up a step, until the hind feet are up and "
      "stepup.hold_m more): the speed is at least this (the hind step-up at 0.05 m/s fell 5 of "
      "10 seeds, at 0.08-0.15 none); 0 with stepup.speed_max_m_s 0: the operator's speed"),
    P("stepup.speed_max_m_s", speed_max_m_s, 0.15, 0.0, 0.3, "m/s",
      "negotiation: the speed is at most this (at 0.25 m/s the second front foot's impact tipped "
      "the trunk past safety.tilt_deg in 4 of 10 seeds, at 0.2 none)"),
    P("stepup.face_m", face_m, 0.4, 0.0, 2.0, "m",
      "negotiation after a front impact on a face that no front foot got up (yet): this much "
      "commanded travel"),
    P("stepup.max_m", max_m, 1.5, 0.5, 10.0, "m",
      "the transition, the high swings and the negotiation end once the odometry has walked "
      "this far past the first front foot up, the hind feet measured up or not (they are 0.75 m "
      "behind the front feet: a step they never met, a false start, footholds never measured)"),
    P("stepup.hold_m", hold_m, 0.2, 0.0, 2.0, "m",
      "the transition gait is kept for this much commanded travel after both hind feet are "
      "measured up (they stand near the edge; an abrupt change back slid them off it)"),
    PARAM_END,
};
#undef P
#undef B

void stepup_default_config(stepup_config_t *cfg)
{
    param_defaults(cfg, stepup_params);
}

int stepup_check_config(const stepup_config_t *cfg, char *err, size_t n)
{
    return param_check(cfg, stepup_params, err, n);
}

void stepup_reset(stepup_t *s)
{
    memset(s, 0, sizeof *s);
}

void stepup_init(stepup_t *s)
{
    stepup_reset(s);
}

void stepup_step(stepup_t *s, const stepup_config_t *cfg, const stepup_in_t *in, stepup_out_t *out,
                 double dt_s)
{
    const terrain_est_t *t = in->ter;
    out->gave_up = 0;
    /* Commanded travel since the first front foot stood a step above the hind feet; the
     * odometry's x then. Kept while the terrain still has the front feet up: a hind foot read
     * low after the step was given up (terrain_'s step band: up at min_step_m, down at half of
     * it) had otherwise re-armed the negotiation on the next tick and held it for good (seen:
     * 0.15 m/s of a commanded 0.25 for 17 s, walk-on never in the operator's trot). */
    if (t->one_up || t->front_up || s->trans) {
        if (s->fup_travel_m == 0.0) {
            s->fup_odom0_m = t->odom_x_m;
        }
        s->fup_travel_m += in->speed_m_s * dt_s;
    } else {
        s->fup_travel_m = 0.0;
        s->gave_up = 0; /* the step is behind us (or was never there): the next is a new one */
    }
    /* The hind feet are 0.75 m behind the front ones: walked max_m past the first front foot
     * up, they have met the step (or there is none for them), measured up or not. */
    if (!s->gave_up && s->fup_travel_m > 0.0 && t->odom_x_m - s->fup_odom0_m > cfg->max_m) {
        s->gave_up = 1;
        out->gave_up = 1;
    }
    /* From the front feet up until both hind feet are measured up, and hold_m beyond. */
    int low = !s->gave_up && t->front_up && (terrain_below(t, HYQ_LH) || terrain_below(t, HYQ_RH));
    if (s->trans && !low) {
        s->hold_travel_m += in->speed_m_s * dt_s;
    } else {
        s->hold_travel_m = 0.0;
    }
    int trans = (low && cfg->enable && s->fup_travel_m >= cfg->delay_m) ||
                (s->trans && !low && s->hold_travel_m < cfg->hold_m);
    double v_before = stepup_speed_m_s(s, cfg, in->speed_cmd_m_s);
    out->changed = trans != s->trans;
    int trans_ended = s->trans && !trans;
    s->trans = trans;
    /* Negotiation: refilled while on the step (and by stepup_impact), counted down by the
     * travel after it; over with the transition once the hind feet are up (the operator's
     * speed again at once: the walk-on after a step-up is at the commanded speed). */
    if (trans_ended && !low) {
        s->negot_left_m = 0.0;
    } else if (!s->gave_up && (t->one_up || t->front_up || trans)) {
        s->negot_left_m = cfg->hold_m > 1e-3 ? cfg->hold_m : 1e-3;
    } else if (s->gave_up && !trans && s->negot_left_m > cfg->hold_m) {
        s->negot_left_m = cfg->hold_m; /* a face's negotiation winds down as after a step */
    } else {
        s->negot_left_m -= in->speed_m_s * dt_s;
    }
    s->negot = s->negot_left_m > 0.0;
    /* the CPG is told only of a speed that changes (inside the range nothing does) */
    out->changed = out->changed || stepup_speed_m_s(s, cfg, in->speed_cmd_m_s) != v_before;
}

int stepup_impact(stepup_t *s, const stepup_config_t *cfg, int leg, double speed_cmd_m_s)
{
    if (!hyq_is_front(leg)) {
        return 0;
    }
    double v_before = stepup_speed_m_s(s, cfg, speed_cmd_m_s);
    if (s->negot_left_m < cfg->face_m) {
        s->negot_left_m = cfg->face_m;
    }
    s->negot = 1;
    return stepup_speed_m_s(s, cfg, speed_cmd_m_s) != v_before;
}

double stepup_speed_m_s(const stepup_t *s, const stepup_config_t *cfg, double speed_m_s)
{
    /* a trot in place (0) stays in place: only a walk is taken into the range */
    if (!s->negot || speed_m_s <= 0.0 || (cfg->speed_min_m_s <= 0.0 && cfg->speed_max_m_s <= 0.0)) {
        return speed_m_s;
    }
    double hi = cfg->speed_max_m_s > 0.0 ? cfg->speed_max_m_s : speed_m_s;
    return clampd(speed_m_s, cfg->speed_min_m_s, hi);
}

/* Blind: the front feet are up a step and this foot is not, so the face is somewhere ahead.
 * Rise first above it, then reach forward. */
static void plan_high(stepup_t *s, const stepup_config_t *cfg, int leg, const stepup_in_t *in,
                      stepup_out_t *out)
{
    stepup_swing_t *su = &s->leg[leg];
    const terrain_est_t *t = in->ter;
    if (!terrain_below(t, leg) || s->fup_travel_m < cfg->delay_m || s->gave_up) {
        return; /* this foot is up, the hind feet cannot be near the face yet, or are past it */
    }
    su->active = 1;
    su->blind = 1;
    /* never below the step first found: a hind foot that slid off the corner with its shank on
     * the edge measures partly up, which raised the lower level and shrank the plan under the
     * edge for good (paper-11cm seed 1098: apex 4 cm short, 30 s against the face) */
    double step = fmax(t->step_full_m, t->step_first_m);
    su->land_m = step;
    su->bump_m = step + cfg->clearance_m;
    su->ext_m = cfg->reach_m;
    /* heights are taken from where this foot lifted off (its stance height), not from the
     * elevation estimates (relative ones: their common offset may have drifted) */
    su->base_m = in->zs_m;
    out->plan = STEPUP_HIGH;
}

/* Odometry: the face at its odometry x; a swing that would bring the foot within a shank's
 * reach of it reaches over it instead. */
static void plan_odo(stepup_t *s, const stepup_config_t *cfg, int leg, const stepup_in_t *in,
                     stepup_out_t *out)
{
    stepup_swing_t *su = &s->leg[leg];
    const terrain_est_t *t = in->ter;
    if (!isfinite(t->face_x_m) || t->elev_m[leg] > 0.5 * t->step_h_m) {
        return;
    }
    double d = t->face_x_m - (t->odom_x_m + in->foot_x_m); /* foot centre to the face */
    if (t->stalled) {
        /* The trunk does not advance with the front feet up: the hind shanks are on the edge,
         * whatever the odometry says. The foot is then a shank's reach from the face. */
        d = cfg->shank_reach_m;
    }
    double travel = in->step_freq_hz > 0.0 ? in->speed_m_s / in->step_freq_hz : 0.0;
    /* The odometry over the ~0.75 m between front and hind feet is good to about +-0.15 m
     * (slip): start early and reach far; a step-up swing that lands short just repeats. */
    if (d < -0.1 || d - travel > cfg->shank_reach_m + cfg->odo_margin_m) {
        return; /* already past it, or the next step still lands clear of the edge */
    }
    su->active = 1;
    su->land_m = t->step_h_m;
    su->bump_m = t->step_h_m + cfg->clearance_m;
    su->ext_m = clampd(d + cfg->past_m - travel, 0.5 * cfg->ext_max_m, cfg->ext_max_m);
    out->plan = STEPUP_ODO;
    out->face_m = d;
}

void stepup_liftoff(stepup_t *s, const stepup_config_t *cfg, int leg, const stepup_in_t *in,
                    stepup_out_t *out)
{
    memset(&s->leg[leg], 0, sizeof s->leg[leg]);
    out->plan = STEPUP_NONE;
    out->face_m = 0.0;
    if (hyq_is_front(leg) || !cfg->enable || !in->ter->front_up) {
        return;
    }
    if (cfg->blind) {
        plan_high(s, cfg, leg, in, out);
    } else {
        plan_odo(s, cfg, leg, in, out);
    }
}

void stepup_touchdown(stepup_t *s, int leg, double foot_z_m, int *unsure, double *up_m)
{
    stepup_swing_t *su = &s->leg[leg];
    *unsure = su->blind;
    /* a step-up swing whose foot touched down high landed on the step: say so now, before
     * another leg's elevation is taken relative to this one */
    *up_m = !su->blind && su->active && foot_z_m > 0.6 * su->land_m ? su->land_m : 0.0;
    su->active = 0;
    su->blind = 0;
}

int stepup_early(const stepup_t *s, const stepup_config_t *cfg, int leg, double swing_t_s,
                 double swing_time_s)
{
    return s->leg[leg].blind && swing_t_s < cfg->td_min * swing_time_s;
}

void stepup_offset(const stepup_t *s, int leg, double s_prog, double z_sw, double *dx, double *dz)
{
    const stepup_swing_t *su = &s->leg[leg];
    *dx = 0.0;
    *dz = 0.0;
    if (!su->active) {
        return;
    }
    if (su->blind) {
        /* Rise first, on the foot's absolute height (the ellipse's own lift counts): above the
         * step top + clearance by 35 % of the swing, and only then forward (30-70 %), so the
         * whole shank (knee forward, above the foot) is over the corner before the knee reaches
         * the face. Down to the step top at 85 %, then to the lower level at 100 % (so the
         * trot's support is not left short: a late landing there tipped the trunk). */
        double h;
        if (s_prog < 0.7) {
            h = su->bump_m * smooth01(s_prog / 0.35);
        } else if (s_prog < 0.85) {
            h = su->land_m + (su->bump_m - su->land_m) * (1.0 - smooth01((s_prog - 0.7) / 0.15));
        } else {
            h = su->land_m * (1.0 - smooth01((s_prog - 0.85) / 0.15));
        }
        double have = z_sw - su->base_m;
        *dz = h > have ? h - have : 0.0;
        *dx = su->ext_m * smooth01((s_prog - 0.3) / 0.4);
        return;
    }
    /* Rise first, then reach forward: the hind shank must be above the edge before the knee
     * gets there. */
    *dx = su->ext_m * smooth01((s_prog - 0.1) / 0.6);
    if (s_prog < 0.8) {
        *dz = su->bump_m * smooth01(s_prog / 0.25);
    } else if (s_prog < 1.0) {
        *dz = su->land_m + (su->bump_m - su->land_m) * (1.0 - smooth01((s_prog - 0.8) / 0.2));
    } else {
        *dz = su->land_m * (1.0 - smooth01((s_prog - 1.0) / 0.4));
    }
}

double stepup_origin_z(const stepup_t *s, const stepup_config_t *cfg, int leg,
                       const terrain_est_t *ter, int adapt, double terrain_z)
{
    double ext = s->trans ? cfg->extend_m : 0.0;
    if (s->trans && !hyq_is_front(leg) && terrain_below(ter, leg)) {
        /* a hind leg below: longer, its hip higher over the lower level */
        return (adapt ? ter->elev_m[leg] : 0.0) - ext;
    }
    if (!adapt && s->trans && cfg->level && hyq_is_front(leg)) {
        /* the hind legs step up: a level trunk keeps the hind hips high over the lower level */
        double sh = ter->elev_m[leg] - ter->hind_low_m - ext;
        return sh > 0.0 ? sh : 0.0;
    }
    return terrain_z;
}

double stepup_freq_hz(const stepup_t *s, const stepup_config_t *cfg, double freq_hz)
{
    double fh = cfg->freq_hz;
    return s->trans && fh > 0.0 && fh < freq_hz ? fh : freq_hz;
}

double stepup_duty(const stepup_t *s, const stepup_config_t *cfg, double duty)
{
    return s->trans && cfg->duty > 0.0 ? cfg->duty : duty;
}

/* ---- the swing modifier (swing.h) ------------------------------------------------------ */
static double dsmooth01(double t)
{
    return t > 0.0 && t < 1.0 ? 6.0 * t * (1.0 - t) : 0.0;
}

static void sw_reset(void *self, const void *cfg)
{
    (void)cfg;
    stepup_reset(self);
}

static int sw_td_ignore(const void *self, const void *cfg, int leg, const swing_ctx_t *x)
{
    return stepup_early(self, cfg, leg, x->leg[leg].swing_t_s, x->cpg->swing_time_s);
}

static void sw_touchdown(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    int unsure;
    double up_m;
    stepup_touchdown(self, leg, x->leg[leg].td_z_m, &unsure, &up_m);
}

/* A hind swing planned at lift-off from what the front feet found. */
static void sw_liftoff(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    stepup_t *s = self;
    swing_leg_t *g = &x->leg[leg];
    stepup_in_t in = {.ter = x->ter,
                      .speed_m_s = x->cpg->speed_m_s,
                      .step_freq_hz = x->cpg->step_freq_hz,
                      .zs_m = g->zs_m,
                      .foot_x_m = g->foot_body_m[0]};
    stepup_out_t out;
    stepup_liftoff(s, cfg, leg, &in, &out);
    const stepup_swing_t *su = &s->leg[leg];
    g->intent->no_reflex = su->active;
    g->intent->unsure = su->blind;
    g->intent->up_check = su->active && !su->blind;
    g->intent->up_above_m = 0.6 * su->land_m;
    g->intent->up_m = su->land_m;
    if (out.plan == STEPUP_HIGH) {
        ctl_push_event(x->ev, x->t_us, CTL_EV_INFO, leg,
                       "%s high swing: step %.3f m, apex %.3f m, reach +%.3f m", hyq_leg_name(leg),
                       su->land_m, su->bump_m, su->ext_m);
    } else if (out.plan == STEPUP_ODO) {
        ctl_event_t *e =
            ctl_push_event(x->ev, x->t_us, CTL_EV_INFO, leg,
                           "%s step-up swing: face %.3f m ahead, step %.3f m, reach +%.3f m",
                           hyq_leg_name(leg), out.face_m, su->land_m, su->ext_m);
        if (e) {
            e->value[0] = out.face_m;
            e->value[1] = su->land_m;
            e->value[2] = su->ext_m;
        }
    }
}

/* The transition gait on or off (which changes the gait: the trot folds it). */
static void sw_tick(void *self, const void *cfg, swing_ctx_t *x, double dt_s)
{
    stepup_t *s = self;
    stepup_in_t in = {
        .ter = x->ter, .speed_m_s = x->cpg->speed_m_s, .speed_cmd_m_s = x->speed_cmd_m_s};
    stepup_out_t out;
    int busy = s->trans || s->negot;
    stepup_step(s, cfg, &in, &out, dt_s);
    const stepup_config_t *c = cfg;
    if (out.gave_up) {
        ctl_push_event(
            x->ev, x->t_us, CTL_EV_INFO, -1,
            "step: %.2f m walked past the first front foot up: hind feet taken as past it",
            c->max_m);
    }
    if (out.changed) {
        ctl_push_event(
            x->ev, x->t_us, CTL_EV_INFO, -1, "step: hind transition %s, %.2f Hz, %.3f m/s%s",
            s->trans ? "on" : "off", stepup_freq_hz(s, cfg, x->freq_cmd_hz),
            stepup_speed_m_s(s, cfg, x->speed_cmd_m_s), s->negot ? " (negotiating)" : "");
    }
    if (busy && !s->trans && !s->negot) {
        /* the gait in use is the operator's again */
        ctl_event_t *e = ctl_push_event(x->ev, x->t_us, CTL_EV_INFO, -1,
                                        "step-up done: the operator's trot (%.2f Hz, %.3f m/s)%s",
                                        x->freq_cmd_hz, x->speed_cmd_m_s,
                                        s->gave_up ? " (hind feet not measured up)" : "");
        if (e) {
            e->code = STEPUP_EVENT_DONE;
            e->value[0] = s->gave_up;
        }
    }
}

static void sw_impact(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)stepup_impact(self, cfg, leg, x->speed_cmd_m_s); /* the trot folds the gait after */
}

static double sw_origin_z(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                          double z_m)
{
    return stepup_origin_z(self, cfg, leg, x->ter, x->adapt_enable, z_m);
}

/* stepup_offset and its time derivative (the progress runs at 1 / swing time). */
static void sw_offset(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                      swing_offset_t *sum)
{
    (void)cfg;
    const stepup_t *s = self;
    const swing_leg_t *g = &x->leg[leg];
    const stepup_swing_t *su = &s->leg[leg];
    double dx, dz;
    stepup_offset(s, leg, g->progress, g->base.p_m[1], &dx, &dz);
    sum->p_m[0] += dx;
    sum->p_m[1] += dz;
    if (!su->active) {
        return;
    }
    double t_sw = x->cpg->swing_time_s > 1e-3 ? x->cpg->swing_time_s : 1e-3;
    double rate = 1.0 / t_sw, sp = g->progress, vx, vz;
    if (su->blind) {
        double h, dh;
        if (sp < 0.7) {
            h = su->bump_m * smooth01(sp / 0.35);
            dh = su->bump_m * dsmooth01(sp / 0.35) / 0.35;
        } else if (sp < 0.85) {
            h = su->land_m + (su->bump_m - su->land_m) * (1.0 - smooth01((sp - 0.7) / 0.15));
            dh = -(su->bump_m - su->land_m) * dsmooth01((sp - 0.7) / 0.15) / 0.15;
        } else {
            h = su->land_m * (1.0 - smooth01((sp - 0.85) / 0.15));
            dh = -su->land_m * dsmooth01((sp - 0.85) / 0.15) / 0.15;
        }
        vz = h > g->base.p_m[1] - su->base_m ? dh * rate - g->base.v_m_s[1] : 0.0;
        vx = su->ext_m * dsmooth01((sp - 0.3) / 0.4) / 0.4 * rate;
    } else {
        vx = su->ext_m * dsmooth01((sp - 0.1) / 0.6) / 0.6 * rate;
        if (sp < 0.8) {
            vz = su->bump_m * dsmooth01(sp / 0.25) / 0.25 * rate;
        } else if (sp < 1.0) {
            vz = -(su->bump_m - su->land_m) * dsmooth01((sp - 0.8) / 0.2) / 0.2 * rate;
        } else {
            vz = -su->land_m * dsmooth01((sp - 1.0) / 0.4) / 0.4 * rate;
        }
    }
    sum->v_m_s[0] += vx;
    sum->v_m_s[1] += vz;
}

static void sw_gait(const void *self, const void *cfg, swing_gait_t *g)
{
    g->freq_hz = stepup_freq_hz(self, cfg, g->freq_hz);
    g->duty = stepup_duty(self, cfg, g->duty);
    g->speed_m_s = stepup_speed_m_s(self, cfg, g->speed_m_s);
}

const swing_mod_t stepup_swing = {
    .name = "stepup",
    .gait_priority = 10,
    .reset = sw_reset,
    .td_ignore = sw_td_ignore,
    .touchdown = sw_touchdown,
    .liftoff = sw_liftoff,
    .tick = sw_tick,
    .impact = sw_impact,
    .origin_z = sw_origin_z,
    .offset = sw_offset,
    .gait = sw_gait,
};
