/* terrain: what the feet tell a blind controller about the ground (no camera, no map, no
 * simulator truth: joint q/qd, the GRF estimate and the IMU only).
 *
 * The estimate (terrain_est_t, read by the step-up planner and the foot references):
 *   odometry   trunk x from the stance feet: a loaded stance foot stands still, so the trunk moved
 *              by minus the change of its position in the horizontal frame (differences of
 *              positions, so the trunk's rotation is accounted for exactly), averaged over the
 *              stance feet that were stance feet the tick before too.
 *   elevation  per leg, the height of its last foothold above the start ground, taken once per
 *              stance when the leg carries load, relative to the other loaded stance feet whose
 *              elevation is known: e_l = mean_k (e_k + z_l - z_k), all at the same instant (no
 *              integration, so no drift). Only while the foot and each reference foot move
 *              alike vertically (within still_m_s): the first loaded instant is often a foot
 *              still falling past the face or sliding off the corner. A dead band (deadband_m)
 *              stops small errors from random-walking the legs apart.
 *   step       both front feet min_step_m above the mean hind elevation: the front feet are up a
 *              step of height step_h_m (front mean - hind mean); hind_low_m is the hind feet's
 *              (lower) level and step_full_m the step above it. The face: where a front foot
 *              felt an impact (terrain_impact), or 5 cm behind the front footholds. Down again
 *              (front - hind below half min_step_m): forgotten, the next step is a new one.
 *   stall      front feet up and the odometry, sampled every 0.5 s, advanced less than a fifth
 *              of one second's commanded travel since the sample before (judged from the
 *              second sample, 1 s after the start): the hind shanks are on the edge.
 *   body       the trunk height offset follows the mean foothold elevation (adapt on) at
 *              body_rate_m_s, or 0 (the paper).
 * Hind-rule (in->hind_rules, the blind hind step-up in use): a hind foot below the step that now
 * reads partly up (less than the step top - up_margin_m: on the corner, or held against the
 * face by its shank on the edge) gives no estimate and is nobody's reference this stance; a
 * hind foot taken as up is watched for the rest of its stance (a slide-off brings it down).
 *
 * Order within a tick: terrain_sense (the stance feet) -> terrain_touchdown per leg touching
 * down -> terrain_step (step, stall, body) -> terrain_impact per front-leg reflex start.
 * Units: m, s, N. Pure: no I/O, no globals, no allocation. */
#ifndef TERRAIN_H
#define TERRAIN_H

#include <stddef.h>

#include "firmware/param.h"
#include "firmware/swing.h"
#include "robot/hyq_model.h"

typedef struct {
    double min_lift_m;    /* adapt off: keep at least this lift above the last foothold */
    double body_rate_m_s; /* adapt on: how fast the trunk follows the mean elevation */
    double load_n;        /* a stance foot carrying this much gives an elevation */
    double deadband_m;    /* elevation changes smaller than this are ignored */
    double stance_tau_s;  /* stance height settles to the terrain target with this */
    double still_m_s;     /* ... a foothold is taken only while foot and references move alike */
    double min_step_m;    /* a front elevation change above this counts as a step */
    double up_margin_m;   /* hind-rule: a hind foot counts as up only this close to the top */
} terrain_config_t;

/* Keys, defaults and ranges: terrain_params (terrain.c; docs/hyqctl.conf). */
extern const param_t terrain_params[];

/* The estimate: the module's output, kept in its state and always current. */
typedef struct terrain_est {
    double elev_m[HYQ_N_LEGS]; /* foothold elevation per leg above the start ground */
    double odom_x_m;           /* blind odometry: trunk x since the trot started */
    int front_up;              /* both front feet stand a step above the hind ones */
    int one_up;                /* at least one front foot does (updated by terrain_step) */
    double step_h_m;           /* the step's height (front mean - hind mean; 0: none) */
    double face_x_m;           /* odometry x of its face (NAN: not known) */
    double hind_low_m;         /* the hind feet's lower level */
    double step_full_m;        /* the step above hind_low_m */
    double step_first_m;       /* step_full_m when the front feet were found up */
    int stalled;               /* front feet up and the trunk not advancing */
    double body_z_m;           /* trunk height offset following the terrain (adapt) */
} terrain_est_t;

typedef struct {
    terrain_est_t est;
    int elev_done[HYQ_N_LEGS];   /* this stance's foothold is taken */
    int elev_unsure[HYQ_N_LEGS]; /* not measured yet after a high swing: nobody's reference */
    int elev_rose[HYQ_N_LEGS];   /* a front foot found up a step in this stance: watched */
    double foot_prev_m[HYQ_N_LEGS][3];
    int odo_ok[HYQ_N_LEGS]; /* that foot was a stance foot the tick before */
    double stall_clock_s, odom_hist_m[2];
    int odom_hist_n;
} terrain_t;

typedef struct {
    int stance[HYQ_N_LEGS];       /* in stance (not the touchdown tick) */
    int loaded[HYQ_N_LEGS];       /* carries its full share (the virtual model's load) */
    double fz_n[HYQ_N_LEGS];      /* estimated vertical foot force (0 if invalid) */
    double vz_m_s[HYQ_N_LEGS];    /* foot velocity relative to the trunk, vertical */
    double foot_m[HYQ_N_LEGS][3]; /* foot, horizontal frame, trunk origin */
    int hind_rules;               /* the blind hind step-up is in use */
    int adapt;                    /* the trunk follows the terrain (body_z_m) */
    double speed_m_s;             /* commanded forward speed in use */
} terrain_in_t;

typedef struct {
    int elev_changed[HYQ_N_LEGS];     /* terrain_sense: this leg's elevation moved ... */
    double elev_before_m[HYQ_N_LEGS]; /* ... from this */
    int front_up_now;                 /* terrain_step: the front feet were found up a step */
} terrain_out_t;

void terrain_default_config(terrain_config_t *cfg);
/* 0 if valid; -EINVAL and err (may be NULL) names the field otherwise. */
int terrain_check_config(const terrain_config_t *cfg, char *err, size_t n);
/* The trot starts: every foot on the start ground (elevation 0), odometry 0, no step known. */
void terrain_init(terrain_t *s);
void terrain_reset(terrain_t *s);
/* The stance feet: odometry and foothold elevations (out->elev_changed). */
void terrain_sense(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in,
                   terrain_out_t *out);
/* A leg touched down: its foothold is taken again in the coming stance. unsure: not a reference
 * until measured (a high swing may have landed on the corner); up_m: already known to have
 * landed this much higher (a planned step-up swing that touched down high). */
void terrain_touchdown(terrain_t *s, int leg, int unsure, double up_m);
/* Step and face, stall, body height. dt_s > 0. */
void terrain_step(terrain_t *s, const terrain_config_t *cfg, const terrain_in_t *in,
                  terrain_out_t *out, double dt_s);
/* A front leg's reflex started (a frontal impact): the face is where that foot is, if no face is
 * known yet. foot_x_m: the foot's x (horizontal frame, trunk origin). Hind legs: nothing. */
void terrain_impact(terrain_t *s, int leg, double foot_x_m);
/* A hind leg below the step the front feet found (only meaningful while est->front_up). */
int terrain_below(const terrain_est_t *e, int leg);
/* Height of a leg's ellipse origin above the nominal ground: its foothold elevation (adapt), or
 * the paper's fixed origin raised only as far as needed to keep min_lift_m of swing above the
 * foothold (a touchdown above the apex would otherwise never lift off). */
double terrain_origin_z(const terrain_est_t *e, const terrain_config_t *cfg, int leg, int adapt,
                        double step_height_m);

/* terrain_ as a swing modifier of the trot (firmware/swing.h), state terrain_t, config
 * terrain_config_t: sense (odometry, footholds; elevation changes as events), touchdown (the
 * swing's intent: a foothold not known yet, or known to be up), tick (step, stall, body
 * height; the step found as an event), impact (the face), origin_z (terrain_origin_z). */
extern const swing_mod_t terrain_swing;

#endif
