/* swing: the interface of the trot's swing modifiers (docs/architecture.md, "The trot").
 *
 * A swing modifier is anything that changes a leg's motion in the trot: terrain adaptation
 * (terrain_: where the ellipse sits), the hind step-up (stepup_: high swings, the transition
 * gait), the elevator reflex (reflex_). The CPG's ellipse is the base they modify. Each one
 * is a module with its own state and config and a const swing_mod_t of hooks; every hook is
 * optional (NULL: not called). The trot (firmware/ctl_trot.c) calls the hooks in the order of
 * one list, TROT_MODS in firmware/trot.h, stage by stage:
 *
 *   contact_ -> td_ignore (any: a felt touchdown is ignored) -> td_felt -> cpg_ -> sense
 *   -> per leg: touchdown (the CPG's stance starts) | liftoff (origin_z folded first)
 *   -> tick -> impact (for each leg whose frontal impact a tick hook took)
 *   -> per leg: the foot reference = ellipse origin (origin_z folded over the list) + CPG
 *      + the sum of the offset hooks + the trot's own held offsets; gait: the operator's gait
 *      folded through the gait hooks in ascending gait_priority (then list order).
 *
 * Hooks see a swing_ctx_t: this tick's oscillators, the terrain estimate, the operator's
 * gait, each leg as sensed, and each leg's swing intent (what the modifier that planned the
 * swing says about it, read by the others: a planned reach-over, a foothold not yet known).
 * They raise events into x->ev at x->t_us. Frames: the horizontal frame (x forward, z up),
 * heights above the leg's nominal ellipse origin. Pure: no I/O, no globals, no allocation. */
#ifndef SWING_H
#define SWING_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/cpg.h"
#include "firmware/ctl_event.h"
#include "robot/hyq_model.h"

struct terrain_est; /* firmware/terrain.h */

/* An offset to a leg's foot reference (x, z) and its time derivative. */
typedef struct {
    double p_m[2];
    double v_m_s[2];
} swing_offset_t;

/* The gait a gait hook may change: frequency, duty factor, forward speed. */
typedef struct {
    double freq_hz;
    double duty;
    double speed_m_s;
} swing_gait_t;

/* What the modifier that planned a swing says about it; cleared at lift-off (before the
 * liftoff hooks) and after the touchdown hooks. */
typedef struct {
    int no_reflex;     /* the swing lags its reference on purpose (a reach-over): no reflex */
    int unsure;        /* where it lands is not known (up or not): no foothold reference yet */
    int up_check;      /* a touchdown above up_above_m landed up_m higher than it lifted off */
    double up_above_m; /* (heights above the nominal origin) */
    double up_m;
} swing_intent_t;

/* One leg this tick. "in": filled by the trot before the hooks; "out": written by hooks. */
typedef struct {
    const cpg_leg_out_t *cpg; /* in: this tick's oscillator output */
    double foot_h_m[3];       /* in: foot, hip-relative, horizontal frame */
    double foot_body_m[3];    /* in: foot, trunk origin, horizontal frame */
    double vel_h_m_s[3];      /* in: foot velocity relative to the trunk, horizontal frame */
    double grf_h_n[3];        /* in: estimated force on the foot, horizontal frame */
    int grf_valid;            /* in: the estimate is usable */
    int at_limit;             /* in: a joint of the leg is within 0.02 rad of its range's end */
    int stance;               /* in: in stance (not its first tick) */
    int loaded;               /* in: carries its full share of the trunk (before this tick) */
    double zs_m;              /* in: stance height above the nominal origin */
    double swing_t_s;         /* in: time since lift-off */
    double lag_m;             /* in: previous reference x minus the measured foot x */
    int td_pending;           /* in: a touchdown was felt, the CPG not told yet */
    double td_z_m;            /* in, touchdown: the foot's height above its nominal origin */
    int impact;               /* in: contact_ confirmed a frontal impact this tick */
    double beta_rad;          /* in: its force direction atan2(Fz, Fx) */
    double progress;          /* in, offset: swing progress, 0 lift-off, 1 nominal touchdown */
    swing_offset_t base;      /* in, offset: the swing without modifiers, above the origin */
    int impact_taken;         /* out, tick: a modifier acted on the impact (the reflex) */
    swing_intent_t *intent;   /* in/out: the swing's intent (liftoff hooks write it) */
} swing_leg_t;

typedef struct {
    const cpg_out_t *cpg;          /* this tick's oscillators (the gait in use) */
    const struct terrain_est *ter; /* terrain_'s estimate */
    double speed_cmd_m_s;          /* the operator's gait, before any gait hook */
    double freq_cmd_hz;
    double duty_cmd;
    int reflex_enable, adapt_enable; /* the operator's switches */
    int hind_rules;                  /* the blind hind step-up is in use (stepup.blind) */
    double r_scale;                  /* step height in use over the start-up one */
    int64_t t_us;                    /* for events */
    ctl_events_t *ev;                /* events go here (may be NULL) */
    swing_leg_t leg[HYQ_N_LEGS];
} swing_ctx_t;

typedef struct swing_mod {
    const char *name;
    int gait_priority; /* the gait hook's turn: ascending, so the highest has the last word */
    /* at ctl_init and at every trot start: fresh state, config cfg */
    void (*reset)(void *self, const void *cfg);
    /* every tick, before the phase changes: what the stance feet say */
    void (*sense)(void *self, const void *cfg, swing_ctx_t *x);
    /* a touchdown felt by contact_ in a swing: 1 to ignore it (a reach-over still rising) */
    int (*td_ignore)(const void *self, const void *cfg, int leg, const swing_ctx_t *x);
    /* ... one not ignored (the foot is held there until the CPG is told) */
    void (*td_felt)(void *self, const void *cfg, int leg, swing_ctx_t *x);
    /* the CPG's stance starts (x->leg[leg].td_z_m: where the foot is) */
    void (*touchdown)(void *self, const void *cfg, int leg, swing_ctx_t *x);
    /* the CPG's swing starts: plan it (write x->leg[leg].intent) */
    void (*liftoff)(void *self, const void *cfg, int leg, swing_ctx_t *x);
    /* every tick after the phase changes */
    void (*tick)(void *self, const void *cfg, swing_ctx_t *x, double dt_s);
    /* a frontal impact a tick hook took (x->leg[leg].impact_taken) */
    void (*impact)(void *self, const void *cfg, int leg, swing_ctx_t *x);
    /* the leg's ellipse origin height above its nominal one, given the list's so far */
    double (*origin_z)(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                       double z_m);
    /* add this modifier's offset to *sum (a swing leg's reference; sum: the list's so far) */
    void (*offset)(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                   swing_offset_t *sum);
    /* change the gait in use (*g: the operator's as folded so far; also outside a tick) */
    void (*gait)(const void *self, const void *cfg, swing_gait_t *g);
} swing_mod_t;

#endif
