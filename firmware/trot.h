/* trot: the state of ctl_'s trot mode (firmware/ctl_trot.c) and the list of its swing
 * modifiers (firmware/swing.h).
 *
 * TROT_MODS is the one place that names the modifiers, in the order their hooks run each tick
 * (ctl_trot.c calls them stage by stage in this order; the offsets add up in it). One line per
 * modifier: X(prefix, state type). Each supplies prefix_config_t (it becomes ctl_config_t's
 * field `prefix`, its keys prefix_params join the config file), its state type (trot_t's field
 * `prefix`) and the hooks prefix_swing. The order matters where hooks read what an earlier one
 * wrote: terrain's estimate is up to date before stepup's tick reads it; the reflex, last, takes
 * the impacts that terrain_ (the face) and stepup_ (negotiation) then hear of. */
#ifndef TROT_H
#define TROT_H

#include "firmware/contact.h"
#include "firmware/cpg.h"
#include "firmware/reflex.h"
#include "firmware/stepdown.h"
#include "firmware/stepup.h"
#include "firmware/swing.h"
#include "firmware/terrain.h"

#define TROT_MODS(X)                                                                               \
    X(terrain, terrain_t)                                                                          \
    X(stepup, stepup_t)                                                                            \
    X(reflex, reflex_legs_t)                                                                       \
    X(stepdown, stepdown_t)

/* One leg's foot reference in the trot: horizontal frame, hip-relative or relative to the leg's
 * nominal ellipse origin (see docs/closed-loop.md, "The foot reference"). */
typedef struct {
    double hold_m[2];      /* extra offset (x, z) captured at touchdown, held in stance */
    double hold_fade_m[2]; /* the hold being faded out over the swing */
    double zs_m;           /* stance foot height above the nominal origin */
    double shift_z_m;      /* swing ellipse origin shift (terrain), set at lift-off */
    double swing_t_s;      /* time since lift-off */
    double liftoff_z_m;    /* at lift-off: the foot's height above the lowest other stance foot */
    int td_pending;        /* touchdown felt, not yet passed to the CPG */
    double td_ref_m[3];    /* where that foot is held meanwhile (hip-relative) */
    double load;           /* stance load factor of the virtual model, 0..1 */
    double ref_prev_m[3];  /* the reference of the previous tick (hip-relative) */
    swing_intent_t intent; /* what the modifier that planned this swing says about it */
} trot_leg_t;

typedef struct {
    cpg_t cpg;
    cpg_out_t cpg_out;
    contact_t contact;
#define TROT_STATE(m, type) type m;
    TROT_MODS(TROT_STATE)
#undef TROT_STATE
    trot_leg_t leg[HYQ_N_LEGS];
    double yaw0_rad;                   /* IMU heading at the trot start (heading hold) */
    double stand_org_m[HYQ_N_LEGS][3]; /* nominal ellipse origins, set at the trot start */
    double blend_s;                    /* time since the trot start (blend from the stand pose) */
} trot_t;

#endif
