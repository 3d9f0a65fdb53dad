/* cpg: foot reference trajectories of the trot, one RCF oscillator per leg (Barasuol et al.
 * 2013; equations in shared notes hyq-model.md), with the touchdown "cut" output filter.
 *
 * Frame: horizontal frame (x forward, z up), per leg relative to the ellipse origin (x0, z0)
 * that the caller chooses (under the hip at standing height). y is not touched.
 *
 * Oscillator, integrated in normalised coordinates u = 2 x / Ls, v = z / Hs (so a change of Ls
 * or Hs rescales the ellipse without moving the state):
 *     u' = a rho u + w v,    v' = g rho v - w u + k_c (sum_j C_ij v_j - 3 v_i),  rho = 1 - u^2 -
 * v^2 w  = (pi f / Df) [ Df/(1-Df) s(b v) + s(-b v) ],  s(y) = 1 / (1 + e^-y) which is the notes'
 * system with (Hs_i / Hs_j) z_j / Hs_i = v_j; C is the trot matrix (LF, RF, LH, RH) [0 -1 -1 1; -1
 * 0 1 -1; -1 1 0 -1; 1 -1 -1 0], k_c its gain. The trot locks LF with RH and RF with LH, the pairs
 * half a period apart. Integrated with RK4, substeps <= 1 ms.
 *
 * Gait parameters: the step frequency f is primary. The stance (lower half, Df T) covers Ls,
 * so the forward speed is derived: Vf = Ls f / Df (cpg_speed_m_s). For a wanted speed use
 * Ls = Vf Df / f (cpg_step_length_for_speed). E.g. 0.1 m/s at 1.7 Hz, Df 0.5: Ls = 2.9 cm
 * (the paper's 5 cm, 0.1 m/s, 1.7 Hz imply Df 0.85). Swing time (1 - Df) / f.
 *
 * Coupling: the notes' term k_c sum_j C_ij v_j equals 3 k_c v_i once the trot is locked: it
 * pumps the v equation, which measured +1.5 % on Hs and +1.0 % on the period (k_c 1, a = g =
 * 100 /s, 1.7 Hz; the period error is about 9 k_c^2 / (8 w^2), worse at low f). The default
 * (coupling_diffusive = 1) subtracts that 3 k_c v_i, i.e. k_c sum_j C_ij (v_j - C_ij v_i):
 * zero in the locked trot, so the cycle is the uncoupled ellipse with the exact period, and
 * the same pull towards the trot off it. coupling_diffusive = 0 is the notes' form.
 * With Df != 0.5 the pairs are not mirror images half a period apart, so some coupling stays:
 * at 1 Hz, Df 0.6 the swing lasts +0.75 % (k_c 0.5) or +2 % (k_c 1) longer. k_c 0.5 locks a
 * trot from 100 deg off to within 1 deg in about 4 s (2 s at k_c 1).
 *
 * Output filter per leg (reference = what the foot should do):
 *   swing:  follows the oscillator. A touchdown (cpg_in_t.touchdown, from contact_) switches to
 *           stance at the reference of the previous tick: its height z_td becomes the stance
 *           line, parallel to the ground, along which the foot moves at -Vf.
 *   stance: x -= Vf dt, z = z_td. Lift-off when the oscillator, rising on its rear half, is
 *           at or above z_td: the tick it crosses z_td upwards (a stance line below the cycle
 *           lets go at once; a touchdown flagged on the rear half gives a one-tick stance; a
 *           line above the rear half lets go when the oscillator passes the apex, so a stance
 *           never lasts more than about one period). The gap
 * between the stance point and the oscillator at lift-off (non-zero when z_td != 0: the stance at
 * Vf and the ellipse do not cover the same x) is added and faded out with a smoothstep over the
 * oscillator phase up to the apex, so the reference never jumps. A swing that finds no ground keeps
 * following the oscillator (below the centre line and around): the foot keeps searching. Soft
 * landing (option, default on): on the front half the swing height is v -> sign(v)(3v^2 - 2|v|^3)
 * (blended in over 0 < u < 0.3 so nothing jumps), which lands at z = 0 with zero vertical and
 * horizontal speed instead of Hs w_swing (about 1 m/s for Hs 9 cm at 1.7 Hz); above v = 0.5 it lies
 * higher than the ellipse, below lower. The apex and the step length are kept.
 *
 * alpha: angle of the foot reference (x, z) about the ellipse centre, from +x, atan2(z, x) in
 * (-pi, pi]: the swing runs from about pi over the apex pi/2 to 0 (paper Fig. 2 left).
 * Computed without libm to within 3e-9 rad, exactly 0, +-pi/2, pi on the axes.
 *
 * Parameter changes (cpg_set_config) are validated as a whole and approached with a first-order
 * filter of time constant param_tau_s, so the reference stays continuous.
 * Pure: no I/O, no globals, no allocation. Cost: 4 legs x 4 RK4 stages, exp() only while a
 * leg is within |b v| < 20 of the centre line; about 0.5 us per tick measured (bench_gait). */
#ifndef CPG_H
#define CPG_H

#include <stddef.h>

#include "firmware/param.h"
#include "robot/hyq_model.h"

/* The swing height Hs the oscillator takes: the one range of Hs. The controller's start-up value
 * (gait.step_height_m), the operator's limits (limits.step_height_*) and hyq-trial's
 * --step-height are checked against it; the operator's limits narrow it (docs/envelope.md). */
#define CPG_STEP_HEIGHT_MIN_M 0.01
#define CPG_STEP_HEIGHT_MAX_M 0.25

typedef struct {
    double step_length_m;     /* Ls, (0, 1]                          (default 0.029)           */
    double step_height_m;     /* Hs, [CPG_STEP_HEIGHT_MIN_M, _MAX_M] (default 0.09)            */
    double step_freq_hz;      /* f = 1/T, (0, 5]                     (default 1.7)             */
    double duty_factor;       /* Df, [0.2, 0.9]                      (default 0.5)             */
    double conv_gain_1_s;     /* a = g, attraction to the cycle, [1, 500]   (default 100)     */
    double coupling_gain_1_s; /* k_c, [0, 10]                      (default 0.5)             */
    double sigmoid_b;         /* b on v (dimensionless), [5, 1000]   (default 100)             */
    double param_tau_s;       /* smoothing of parameter changes, [0, 10] (default 0.2 s)       */
    int soft_landing;         /* key cpg.soft_landing (cpg_params)                             */
    int coupling_diffusive;   /* 0 notes' coupling, 1 without its self term (default 1)      */
} cpg_config_t;

extern const param_t cpg_params[];

typedef struct {
    int touchdown[HYQ_N_LEGS]; /* touchdown detected this tick (contact_out_t.touchdown) */
} cpg_in_t;

typedef struct {
    double x_m, z_m;       /* reference relative to the ellipse origin, horizontal frame */
    double xd_m_s, zd_m_s; /* its velocity                                              */
    double alpha_rad;      /* phase, atan2(z_m, x_m)                                    */
    int swing;             /* 1 swing, 0 stance                                         */
    int touchdown;         /* stance started this tick                                  */
    int liftoff;           /* swing started this tick                                   */
} cpg_leg_out_t;

typedef struct {
    cpg_leg_out_t leg[HYQ_N_LEGS];
    double speed_m_s;    /* Vf in use (after smoothing)  */
    double swing_time_s; /* (1 - Df) / f in use          */
    double step_length_m, step_height_m, step_freq_hz, duty_factor; /* in use */
} cpg_out_t;

typedef struct {
    cpg_config_t cfg;                /* commanded (validated) */
    double ls_m, hs_m, f_hz, df, sl; /* in use: filtered towards cfg (sl: soft-landing weight) */
    double u[HYQ_N_LEGS], v[HYQ_N_LEGS];
    int swing[HYQ_N_LEGS];
    double z_td_m[HYQ_N_LEGS], x_st_m[HYQ_N_LEGS];
    double zo_prev_m[HYQ_N_LEGS];                      /* oscillator height of the previous tick */
    double x_prev_m[HYQ_N_LEGS], z_prev_m[HYQ_N_LEGS]; /* reference of the previous tick */
    double blend_dx_m[HYQ_N_LEGS], blend_dz_m[HYQ_N_LEGS], blend_d0_rad[HYQ_N_LEGS];
    int rear_seen[HYQ_N_LEGS]; /* oscillator was on its rear half during this stance */
} cpg_t;

void cpg_default_config(cpg_config_t *cfg);
/* 0 if valid; -EINVAL and err names the field otherwise. err may be NULL. */
int cpg_check_config(const cpg_config_t *cfg, char *err, size_t n);
/* Checks cfg and starts the trot: LF, RH at lift-off (rear, z = 0), RF, LH at touchdown
 * (front, z = 0, stance). Parameters are used as given (no smoothing at start).
 * 0 or -EINVAL (state then holds the defaults). */
int cpg_init(cpg_t *s, const cpg_config_t *cfg, char *err, size_t n);
/* Restarts the trot as cpg_init does, with the commanded config (s->cfg) used as given. */
void cpg_reset(cpg_t *s);
/* Restarts the oscillators at the given phases (rad, counter-clockwise from +x on the
 * normalised ellipse, pi = lift-off point); a leg whose phase wrapped to (-pi, pi] is not in
 * (0, pi] starts in stance at z = 0.
 * -EINVAL if a phase is not finite (nothing changed). */
int cpg_set_phases(cpg_t *s, const double phase_rad[HYQ_N_LEGS]);
/* New commanded parameters, validated as a whole (-EINVAL: nothing changes); approached with
 * param_tau_s. */
int cpg_set_config(cpg_t *s, const cpg_config_t *cfg, char *err, size_t n);
/* One tick of dt_s (> 0, finite; split into RK4 substeps of at most 1 ms). Invalid dt_s:
 * nothing advances, out holds the previous reference with zero velocity, -EINVAL. */
int cpg_step(cpg_t *s, const cpg_in_t *in, cpg_out_t *out, double dt_s);

/* Vf = Ls f / Df. */
double cpg_speed_m_s(const cpg_config_t *cfg);
/* Ls = Vf Df / f. */
double cpg_step_length_for_speed(double speed_m_s, double duty_factor, double step_freq_hz);
/* Swing duration (1 - Df) / f. */
double cpg_swing_time_s(const cpg_config_t *cfg);

#endif
