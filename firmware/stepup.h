/* stepup: the hind legs' way up a step the front feet found (docs/closed-loop.md, "The hind
 * legs"). The hind feet cannot feel a face in time (their shanks meet the edge first), so their
 * swings are planned from what terrain_ says the front feet found.
 *
 *   transition gait  from delay_m of commanded travel (speed x time: an upper bound of the true
 *                    travel) after a front foot was first up a step, while a hind foot is below
 *                    it, and for hold_m of travel after both are up: gait frequency freq_hz and
 *                    duty factor duty (stepup_freq_hz, stepup_duty), the hind legs extend_m
 *                    longer while below, and with `level` the front legs' origins up the rest
 *                    of the step (stepup_origin_z).
 *   high swing       (blind, the default) each swing of a hind foot below the step, from delay_m
 *                    of travel on, rises first to the step + clearance_m (absolute foot height,
 *                    by 35 % of the swing), then reaches forward by reach_m (30-70 %), down to
 *                    the step top at 85 % and to the lower level by 100 %: one that lands below
 *                    is simply the next one's start. Touchdowns before td_min of its swing time
 *                    are ignored (it is in the air, rising or over the corner).
 *   step-up swing    (blind = 0: odometry) at lift-off, if the next ordinary step would bring the
 *                    foot within shank_reach_m (+ odo_margin_m) of the face, rise to the step +
 *                    clearance_m by 25 % of the swing, reach forward to land past_m past the
 *                    face (at most ext_max_m, at least half of it) and land on the step.
 *   negotiation      from a front impact on a face (every one: stepup_impact) or a front
 *                    foot up a step, until the transition gait is over and hold_m of travel more
 *                    (face_m after an impact that led to no step): the trot runs at the operator's
 *                    speed clamped to [speed_min_m_s, speed_max_m_s] (stepup_speed_m_s; a
 *                    trot in place, speed 0, stays in place). The
 *                    step-up was tuned and works at 0.08-0.15 m/s; at 0.25 m/s the second front
 *                    foot's impact tipped the trunk past the tilt limit (6 of 10 seeds up), at
 *                    0.05 m/s the hind feet took too long (5 of 10); clamped, 10 of 10 each.
 * Order within a tick: stepup_touchdown / stepup_liftoff per leg -> stepup_step (transition);
 * stepup_offset and stepup_origin_z while building the references.
 * Units: m, s. Pure: no I/O, no globals, no allocation. */
#ifndef STEPUP_H
#define STEPUP_H

#include <stddef.h>

#include "firmware/terrain.h"

typedef struct {
    int enable;           /* plan hind step-ups at all */
    double clearance_m;   /* apex above the step top */
    double shank_reach_m; /* foot-to-face distance at which the hind shank meets the edge */
    double past_m;        /* land the hind foot this far past the face */
    double odo_margin_m;  /* odometry uncertainty allowed for: plan this much earlier */
    double ext_max_m;     /* longest extra forward reach of a step-up swing */
    int blind;            /* 1: high swings without odometry; 0: odometry-planned swings */
    double reach_m;       /* high swing: extra forward reach */
    double td_min;        /* high swing: touchdowns before this fraction of the swing ignored */
    double delay_m;       /* commanded travel after a front foot is up before high swings */
    int level;            /* front legs on the full step height during the transition */
    double extend_m;      /* hind legs this much longer during the transition */
    double hold_m;        /* the transition is kept this much travel after the hind feet are up */
    double max_m;         /* ... and ends this much odometry travel after the first front foot up */
    double duty;          /* duty factor during the transition (0: unchanged) */
    double freq_hz;       /* gait frequency during the transition (0: unchanged) */
    double speed_min_m_s; /* negotiation: the speed range (both 0: the operator's speed) */
    double speed_max_m_s;
    double face_m; /* negotiation after a front impact that found no step: this travel */
} stepup_config_t;

/* Keys, defaults and ranges: stepup_params (stepup.c; docs/hyqctl.conf). */
extern const param_t stepup_params[];

/* One leg's planned swing. */
typedef struct {
    int active;    /* this swing is a step-up (or high) swing */
    int blind;     /* a high swing: rise-first profile on the absolute foot height */
    double bump_m; /* lift above the nominal ellipse at the apex (blind: absolute apex height) */
    double land_m; /* height above the nominal ground to land at */
    double ext_m;  /* extra forward reach */
    double base_m; /* blind: height of the ellipse origin above the ground it lifted from */
} stepup_swing_t;

typedef struct {
    stepup_swing_t leg[HYQ_N_LEGS];
    int trans;            /* the transition gait is in use */
    int negot;            /* a step is being negotiated: the speed is clamped */
    double negot_left_m;  /* travel left before the negotiation ends (refilled while on a step) */
    double fup_travel_m;  /* commanded travel since a front foot was first up a step */
    double hold_travel_m; /* commanded travel since both hind feet were up */
    double fup_odom0_m;   /* odometry x when a front foot was first up */
    int gave_up;          /* walked max_m past it: the hind feet are taken as past the step */
} stepup_t;

/* Inputs. ter: terrain_'s estimate (read only). */
typedef struct {
    const terrain_est_t *ter;
    double speed_m_s;     /* forward speed in use (the CPG's) */
    double speed_cmd_m_s; /* stepup_step: the operator's speed (before stepup_speed_m_s) */
    double step_freq_hz;  /* gait frequency in use (stepup_liftoff) */
    double zs_m;          /* stepup_liftoff: the leg's stance height above its nominal origin */
    double foot_x_m;      /* stepup_liftoff: the foot's x, horizontal frame, trunk origin */
} stepup_in_t;

enum stepup_plan { STEPUP_NONE = 0, STEPUP_HIGH = 1, STEPUP_ODO = 2 };
typedef struct {
    int plan;      /* stepup_liftoff: enum stepup_plan of the swing just planned */
    double face_m; /* STEPUP_ODO: foot centre to the face at lift-off */
    int changed;   /* stepup_step: the transition gait or the negotiation went on or off */
    int gave_up;   /* stepup_step: max_m walked, this tick */
} stepup_out_t;

/* INFO event code: the step-up is over, the gait in use is the operator's again (value[0]: 1 if
 * the hind feet were taken as past it after stepup.max_m, 0 if measured up). */
enum { STEPUP_EVENT_DONE = 0x5354 };

void stepup_default_config(stepup_config_t *cfg);
/* 0 if valid; -EINVAL and err (may be NULL) names the field otherwise. */
int stepup_check_config(const stepup_config_t *cfg, char *err, size_t n);
void stepup_init(stepup_t *s);
void stepup_reset(stepup_t *s);
/* The transition gait: on / off from the travel and the hind feet's levels. */
void stepup_step(stepup_t *s, const stepup_config_t *cfg, const stepup_in_t *in, stepup_out_t *out,
                 double dt_s);
/* A leg lifted off: plan its swing (front legs: none). */
void stepup_liftoff(stepup_t *s, const stepup_config_t *cfg, int leg, const stepup_in_t *in,
                    stepup_out_t *out);
/* A leg touched down at foot_z_m above its nominal origin. *unsure: a high swing landed,
 * up or not its own foothold says (terrain_touchdown); *up_m: a step-up swing that touched down
 * high landed on the step, this much up (else 0). The plan ends. */
void stepup_touchdown(stepup_t *s, int leg, double foot_z_m, int *unsure, double *up_m);
/* Touchdown to be ignored: a high swing before td_min of its swing time. */
int stepup_early(const stepup_t *s, const stepup_config_t *cfg, int leg, double swing_t_s,
                 double swing_time_s);
/* Offset (dx, dz) of a leg's planned swing at swing progress s_prog (0 lift-off, 1 nominal
 * touchdown, > 1 searching downwards). z_sw: the swing's height without the plan, above its
 * nominal origin (the blind profile is on the absolute foot height). Zero if none planned. */
void stepup_offset(const stepup_t *s, int leg, double s_prog, double z_sw, double *dx, double *dz);
/* Ellipse origin height of a leg: terrain_z (terrain_origin_z), except in the transition: a hind
 * leg below extend_m longer; with `level` (adapt off) a front leg up the step above the hind
 * feet's level. */
double stepup_origin_z(const stepup_t *s, const stepup_config_t *cfg, int leg,
                       const terrain_est_t *ter, int adapt, double terrain_z);
/* Gait frequency and duty factor in use: the operator's, or the transition's (a frequency only if
 * lower, a duty if set). */
double stepup_freq_hz(const stepup_t *s, const stepup_config_t *cfg, double freq_hz);
double stepup_duty(const stepup_t *s, const stepup_config_t *cfg, double duty);
/* A front foot's reflex started (an impact on a face): negotiate for face_m of travel at least.
 * Returns 1 if the speed in use changed (tell the CPG). Hind legs: nothing. */
int stepup_impact(stepup_t *s, const stepup_config_t *cfg, int leg, double speed_cmd_m_s);
/* Forward speed in use: the operator's, clamped to [speed_min_m_s, speed_max_m_s] while a step
 * is negotiated. */
double stepup_speed_m_s(const stepup_t *s, const stepup_config_t *cfg, double speed_m_s);

/* stepup_ as a swing modifier of the trot (firmware/swing.h), state stepup_t, config
 * stepup_config_t: td_ignore (stepup_early), touchdown (the plan ends), liftoff (plan the swing,
 * its intent: a reach-over, no reflex; a foothold not known yet), tick (the transition gait, as
 * an event), impact (negotiation), origin_z (stepup_origin_z), offset (stepup_offset and its
 * rate), gait (frequency, duty, the negotiation speed). */
extern const swing_mod_t stepup_swing;

#endif
