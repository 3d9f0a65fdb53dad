/* contact: touchdown and frontal-impact detection per leg from the estimated ground reaction
 * force (Focchi et al., section 2 and Fig. 2 left).
 *
 * Frame: horizontal frame (x forward, z up). The force is the one of the environment on the
 * foot (a frontal hit pushes back: Fx < 0; the ground pushes up: Fz > 0).
 *
 * Only swing legs are examined; alpha is the CPG phase (cpg_: angle of the foot reference
 * about the ellipse centre from +x; the swing runs from about pi over the apex pi/2 to 0).
 *   touchdown: td_alpha_min < alpha < td_alpha_max (the descending side) and Fz > td_force_n
 *   impact:    alpha > impact_alpha_min (the ascending swing, before the apex),
 *              |(Fx, Fz)| > impact_force_n (hind legs: impact_force_hind_n) and
 *              beta = atan2(Fz, Fx) > beta_hi or < beta_lo,
 *              and at least liftoff_blank_s since the swing started (the lift-off transient
 *              reads 75-108 N in swing and gave false reflexes in the prototype), and only
 *              once the foot has been free in this swing (|F| below free_force_n for
 *              free_min_samples samples): an impact is a force that rises on a free foot; a
 *              foot still loaded from its stance (a late lift-off pushing back) is not one;
 *              and with the foot at least impact_rise_m above the ground it stands on: lower, it
 *              touches the ground it walks on (a scuff, a drag) or brushes a wall it stood
 *              beside, not an obstacle in its way. A foot never free but slide_rise_m up (the
 *              first impact of its swing) counts as free: loaded that high, it is sliding up
 *              a face it stood against when the swing began, not pushing off the ground.
 * td_alpha_max <= impact_alpha_min is enforced, so the two areas never overlap. Defaults:
 * touchdown in (-pi/2, pi/2), the whole descending semi-ellipse of the paper's Fig. 2, so a
 * foot that finds no ground at z = 0 (step down) still gets a touchdown below the centre line;
 * set td_alpha_min_rad = 0 for the strict "descending half of the swing above the centre".
 * Each condition must hold for min_samples consecutive valid samples (debounce); an invalid
 * sample resets the counts. One impact per contact: after one, the foot must be free again
 * (free_force_n) before the next is detected (a reflex the caller did not start on the first,
 * say for lack of lag, can start on a second push against the face in the same swing).
 * Boundaries are open: alpha exactly on a limit, force exactly on a threshold, beta exactly
 * on beta_hi/beta_lo do not detect. Pure: no I/O, no globals, no allocation. */
#ifndef CONTACT_H
#define CONTACT_H

#include <stddef.h>

#include "firmware/param.h"
#include "robot/hyq_model.h"

/* The first group's keys, defaults and ranges: contact_params (contact.c; docs/hyqctl.conf).
 * beta_lo's default is -90 deg, not the paper's -150 (see there). */
typedef struct {
    double td_force_n;          /* touchdown force                                         */
    double impact_force_n;      /* impact force, front legs                                */
    double impact_force_hind_n; /* impact force, hind legs                                 */
    double beta_hi_rad;         /* impact direction limits                                 */
    double beta_lo_rad;
    double liftoff_blank_s; /* no impact this long after lift-off                      */
    double free_force_n;    /* a foot reads less than this when free in the air        */
    double impact_rise_m;   /* an impact only this far above the foot's lift-off       */
    double slide_rise_m;    /* ... and a loaded foot this far up counts as free (0: off) */
    /* not in the config file: */
    double td_alpha_min_rad;     /* >= -pi (default -pi/2)                              */
    double td_alpha_max_rad;     /* > min, <= impact_alpha_min_rad (default pi/2)       */
    int td_min_samples;          /* >= 1 (default 2)                                    */
    double impact_alpha_min_rad; /* in [0, pi) (default pi/2)                         */
    int impact_min_samples;      /* >= 1 (default 2)                                    */
    int free_min_samples;        /* >= 1 (default 3)                                    */
} contact_config_t;

extern const param_t contact_params[];

typedef struct {
    double alpha_rad[HYQ_N_LEGS]; /* CPG phase per leg                                   */
    int swing[HYQ_N_LEGS];        /* CPG says swing                                      */
    double grf_n[HYQ_N_LEGS][3];  /* force on the foot, horizontal frame (x, y, z)       */
    int grf_valid[HYQ_N_LEGS];    /* estimate usable (joints healthy, Jacobian regular)  */
    double rise_m[HYQ_N_LEGS];    /* foot height above the ground the robot stands on     */
    int at_limit[HYQ_N_LEGS];     /* a joint of the leg is on its stop: no impact from it */
} contact_in_t;

typedef struct {
    int touchdown[HYQ_N_LEGS];     /* touchdown confirmed this tick (feed cpg_in_t.touchdown) */
    int impact[HYQ_N_LEGS];        /* frontal impact confirmed this tick (reflex trigger)     */
    double beta_rad[HYQ_N_LEGS];   /* atan2(Fz, Fx), computed only in the reflex area with  */
                                   /* |F_xz| over impact_force_n (else 0)                  */
    int td_window[HYQ_N_LEGS];     /* leg is in the touchdown area now                     */
    int impact_window[HYQ_N_LEGS]; /* leg is in the reflex area now (after blanking)     */
    int free[HYQ_N_LEGS];          /* the foot has been free in this swing                */
} contact_out_t;

typedef struct {
    contact_config_t cfg;
    int was_swing[HYQ_N_LEGS];
    double swing_time_s[HYQ_N_LEGS]; /* time since the swing started */
    int td_count[HYQ_N_LEGS];
    int impact_count[HYQ_N_LEGS];
    int free_count[HYQ_N_LEGS]; /* consecutive samples below free_force_n */
    int was_free[HYQ_N_LEGS];   /* the foot has been free in this swing */
    int had_impact[HYQ_N_LEGS]; /* an impact was detected in this swing */
} contact_t;

void contact_default_config(contact_config_t *cfg);
/* 0 if valid; -EINVAL and err names the field otherwise. err may be NULL. */
int contact_check_config(const contact_config_t *cfg, char *err, size_t n);
/* 0 or -EINVAL (state initialised with the defaults then). */
int contact_init(contact_t *s, const contact_config_t *cfg, char *err, size_t n);
/* Restart (no swing seen, counts cleared), keeping the config. */
void contact_reset(contact_t *s);
/* One tick. dt_s (> 0, finite) advances the blanking clocks; if it is not (or in is NULL),
 * nothing is detected this tick, out is all zero and -EINVAL is returned. */
int contact_step(contact_t *s, const contact_in_t *in, contact_out_t *out, double dt_s);

#endif
