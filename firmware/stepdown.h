/* stepdown: a swing that finds no ground where it should land keeps going down, within the
 * leg's reach, until it touches (a step down; the paper cites Park et al. on large step-down
 * disturbances). A swing modifier of the trot (firmware/swing.h, listed in firmware/trot.h):
 * once a swing has lasted its nominal time without a felt touchdown, its foot reference goes
 * down at rate_m_s, at most reach_m below where the swing would have ended; a felt touchdown
 * holds the foot there (the trot's touchdown hold) and the stance ends it. Off by default
 * (stepdown.enable 0): the CPG's own swing then keeps searching along its ellipse.
 * Units: m, s. Pure: no I/O, no globals, no allocation. */
#ifndef STEPDOWN_H
#define STEPDOWN_H

#include <stddef.h>

#include "firmware/param.h"
#include "firmware/swing.h"

typedef struct {
    int enable;
    double rate_m_s; /* how fast the foot reaches down past the nominal touchdown */
    double reach_m;  /* at most this far below the swing's nominal end */
} stepdown_config_t;

/* Keys, defaults and ranges: stepdown_params (stepdown.c; docs/hyqctl.conf). */
extern const param_t stepdown_params[];

typedef struct {
    double over_s[HYQ_N_LEGS]; /* time past the nominal touchdown, this swing */
    int held[HYQ_N_LEGS];      /* a touchdown was felt: the reach stops where it is */
} stepdown_t;

void stepdown_default_config(stepdown_config_t *cfg);
/* 0 if valid; -EINVAL and err (may be NULL) names the key otherwise. */
int stepdown_check_config(const stepdown_config_t *cfg, char *err, size_t n);
void stepdown_reset(stepdown_t *s);
/* The extra depth (m, >= 0) and its rate of leg's swing now. */
double stepdown_depth_m(const stepdown_t *s, const stepdown_config_t *cfg, int leg,
                        double *rate_m_s);

/* The hooks: liftoff and touchdown restart the leg, td_felt holds it, tick counts the time past
 * the nominal touchdown, offset goes down. */
extern const swing_mod_t stepdown_swing;

#endif
