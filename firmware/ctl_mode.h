/* ctl_mode: what ctl.c, ctl_trot.c and ctl_cmd.c share (internal to ctl_; not an API). */
#ifndef CTL_MODE_H
#define CTL_MODE_H

#include <stddef.h>

#include "firmware/ctl.h"
#include "firmware/grf.h"
#include "firmware/kin.h"

#define CTL_PI 3.14159265358979323846

/* What the sensors say this tick (sense() in ctl.c). */
typedef struct {
    kin_att_t att;
    kin_leg_t legs[HYQ_N_LEGS];
    double hip_t[HYQ_N_LEGS][3];
    double tau_g[HYQ_N_LEGS][3];
    grf_out_t grf;
    double foot_h[HYQ_N_LEGS][3];    /* foot, hip-relative, horizontal frame */
    double foot_body[HYQ_N_LEGS][3]; /* foot, trunk origin, horizontal frame */
    double vel_h[HYQ_N_LEGS][3];     /* foot velocity relative to the trunk, horizontal frame */
} ctl_sense_t;

double ctl_smooth01(double t);
/* The CPG parameters of gait g: as the swing modifiers' gait hooks change them. */
void ctl_gait_cpg_config(const ctl_t *c, const ctl_gait_t *g, cpg_config_t *cc);
/* Step length of gait g (derived from the speed if g's is 0). */
double ctl_gait_step_length_m(const ctl_t *c, const ctl_gait_t *g);

/* The sample (ctl_sample.c). ctl_take_sample: the controller clock for jctl_'s freshness (a new
 * sample sets it; the same again advances it by dt), jctl_check_state's bits. ctl_plausible:
 * plaus_ on a finite sample; a dropped one is replaced by the last good one (NULL: none yet);
 * fault gets the reason when the stream itself is wrong. ctl_unsafe: why this sample sends the
 * controller to the safe state (NULL: it does not; buf may hold the text). */
uint32_t ctl_take_sample(ctl_t *c, const hyq_state_t *in, double dt_s);
const hyq_state_t *ctl_plausible(ctl_t *c, const hyq_state_t *in, ctl_events_t *ev, char *fault,
                                 size_t n);
const char *ctl_unsafe(const ctl_t *c, const hyq_state_t *in, int ok, uint32_t bits,
                       const ctl_sense_t *s, char *buf, size_t n);

/* The trot mode (ctl_trot.c). reset_mods: every swing modifier's reset hook (ctl_init and each
 * trot start). start: entered from idle (yaw_rad: the IMU heading to hold). */
void ctl_trot_reset_mods(ctl_t *c);
void ctl_trot_start(ctl_t *c, double yaw_rad, ctl_events_t *ev);
/* One trot tick: joint references q_des and each leg's load share (0..1) for trunk_. */
void ctl_trot_step(ctl_t *c, const ctl_sense_t *s, const hyq_state_t *in, ctl_status_t *status,
                   ctl_events_t *ev, double dt_s, double q_des[HYQ_N_JOINTS],
                   double load[HYQ_N_LEGS]);

#endif
