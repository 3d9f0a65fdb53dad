/* reflex: the local elevator reflex of one foot (Focchi et al., section 2, eqs. 1-8).
 *
 * A unit mass in polar coordinates (r, theta) in the X-Z plane of the horizontal frame
 * (x forward, z up, origin at the foot's CPG reference):
 *     r''     + Kd r'     + Kp r     = Fr(t)   Fr = |Fr| for 0 <= t < t_ret, else 0
 *     theta'' + Kd theta' + Kp theta = 0       r(0) = 0, theta(0) = theta0, rates 0
 * with Kd = 9.2 / t_rfx and Kp = Kd^2 / 4: a double pole at -p, p = 4.6 / t_rfx, for both
 * coordinates, so r and theta share their settling time. The offset added to the CPG
 * reference is P_rfx = (r cos theta, 0, r sin theta). |Fr| is set in closed form so that the
 * peak of r is r_max (derivation in firmware/README.md, "Reflex: closed form for |Fr|").
 *
 * Discretisation: the exact state transition of the critically damped system with a zero-order
 * hold on the pulse (the pulse edge is honoured inside the step where it falls), so every
 * sample lies on the continuous solution at any dt. No exp() per tick while dt stays the same.
 *
 * Continuity: the reflex starts with r = r' = 0 (no jump) and ends when t > t_peak and
 * r < r_end_m (default 1e-4 m = 0.1 mm): the last jump is below r_end_m. Until it ends a new
 * trigger is ignored (the running trajectory is never restarted mid-way).
 *
 * Units: s, m, rad; Fr in m/s^2 (unit mass). Pure: no I/O, no globals, no allocation. */
#ifndef REFLEX_H
#define REFLEX_H

#include <stddef.h>

#include "firmware/param.h"
#include "firmware/swing.h"

/* Schedule used by reflex_step() at a trigger (paper section 3: t_rfx from the CPG phase,
 * r_max tied to the step height). Keys, defaults and ranges of the first group: reflex_params
 * (reflex.c; docs/hyqctl.conf). */
typedef struct {
    double t_rfx_ratio; /* t_rfx = ratio * swing time left */
    double t_rfx_min_s; /* clamp of t_rfx, min <= max */
    double t_rfx_max_s;
    double r_max_m;    /* r_max at r_scale 1 */
    double theta0_rad; /* retraction direction from +x */
    double t_ret_frac; /* t_ret = frac * t_rfx */
    double min_lag_m;  /* a trigger counts only for a foot lagging its reference by more */
    /* not in the config file: */
    double r_end_m; /* end threshold on r after the peak, (0, 0.01] (default 1e-4 m) */
} reflex_config_t;

extern const param_t reflex_params[];

/* Input of one tick. */
typedef struct {
    int trigger;         /* frontal impact seen this tick (contact_): start if idle ...    */
    double alpha_rad;    /* CPG phase of this leg at the trigger, (pi/2, pi] expected     */
    double swing_time_s; /* whole swing duration of the gait, (1 - Df) / f                */
    double r_scale;      /* r_max = r_max_m * r_scale (the step height in use over the   */
                         /* start-up one: r_max follows an operator change of Hs)       */
    double lag_m;        /* ... and the foot lags its reference in x by more than min_lag */
} reflex_in_t;

typedef struct {
    double x_m, z_m;       /* P_rfx, horizontal frame, add to the CPG reference            */
    double xd_m_s, zd_m_s; /* its time derivative (exact)                                   */
    double r_m, theta_rad; /* polar state                                                  */
    int active;            /* a reflex is running (output may be non-zero)                  */
    int started;           /* a reflex started in this tick                                 */
    int ended;             /* ended in this tick: last sample (r < r_end_m), 0 from the next */
    double t_s;            /* time since the start of the running reflex                   */
    double t_rfx_s;        /* its parameters (valid while active)                          */
    double r_max_m;
} reflex_out_t;

typedef struct {
    reflex_config_t cfg;
    int active;
    /* running reflex */
    double p_1_s;   /* 4.6 / t_rfx: the double pole is at -p */
    double f_m_s2;  /* |Fr| */
    double t_ret_s; /* pulse length */
    double t_peak_s;
    double t_rfx_s, r_max_m;
    double t_s;
    double r_m, rd_m_s, th_rad, thd_rad_s;
    /* transition over the cached step h: Phi = e^{-ph} [[1+ph, h], [-p^2 h, 1-ph]],
     * Gamma = [(1 - (1+ph) e^{-ph}) / p^2, h e^{-ph}] (zero-order hold) */
    double h_s;
    double phi[4], gam[2];
} reflex_t;

/* Paper's experiment: theta0 135 deg, r_max 13 cm, t_rfx in [0.1, 1] s. */
void reflex_default_config(reflex_config_t *cfg);
/* 0 if valid; -EINVAL and err names the field otherwise. err may be NULL. */
int reflex_check_config(const reflex_config_t *cfg, char *err, size_t n);
/* Idle reflex with this schedule. 0 or -EINVAL (state left idle with defaults). */
int reflex_init(reflex_t *s, const reflex_config_t *cfg, char *err, size_t n);
/* Idle again (a running reflex is dropped), keeping the schedule. */
void reflex_reset(reflex_t *s);
/* Schedule: t_rfx for a trigger at phase alpha_rad with the given swing duration:
 * clamp(ratio * swing_time * alpha / pi, min, max). alpha / pi is the part of the swing left
 * (alpha runs from pi at lift-off to 0 at the nominal touchdown), so a trigger near the apex
 * gets a shorter, faster reflex. */
double reflex_schedule_t_rfx_s(const reflex_config_t *cfg, double alpha_rad, double swing_time_s);
/* |Fr| (m/s^2) giving a peak r_max for settling time t_rfx and pulse t_ret; the peak time
 * goes to *t_peak_s if not NULL. NaN if an argument is not > 0 (callers check first). */
double reflex_force_for_peak(double t_rfx_s, double r_max_m, double t_ret_s, double *t_peak_s);
/* Starts a reflex with explicit parameters (tools, tests). All > 0 and finite, theta0 finite;
 * else -EINVAL, err names the parameter, state unchanged. Restarts even if active. */
int reflex_start(reflex_t *s, double t_rfx_s, double r_max_m, double theta0_rad, double t_ret_s,
                 char *err, size_t n);
/* Current output without advancing time. */
void reflex_output(const reflex_t *s, reflex_out_t *out);
/* One tick: start on in->trigger if idle (parameters from the schedule; invalid inputs such as
 * a non-positive swing time or r_scale, a foot not lagging: no start), then advance by dt_s and
 * write the output at the new time. dt_s <= 0 or not finite: time does not advance, -EINVAL; else
 * 0. */
int reflex_step(reflex_t *s, const reflex_in_t *in, reflex_out_t *out, double dt_s);

/* The reflex as a swing modifier of the trot (firmware/swing.h): one reflex per leg, its
 * output, config reflex_config_t. tick: a frontal impact (contact_) on a leg in its swing, not
 * held after a felt touchdown and not reaching over on purpose (the swing's intent), with the
 * reflex enabled, starts the leg's reflex (the impact is then taken: the other modifiers hear of
 * it); every leg's reflex advances. td_felt: a felt touchdown ends the leg's reflex. offset:
 * P_rfx and its rate. */
typedef struct {
    reflex_t leg[HYQ_N_LEGS];
    reflex_out_t out[HYQ_N_LEGS];
} reflex_legs_t;
extern const swing_mod_t reflex_swing;

#endif
