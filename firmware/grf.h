/* grf: ground reaction force per leg from the joint torques (blind: no foot sensors).
 *
 *   F = -(J^T)^-1 (tau - tau_g(q))
 *
 * J: the 3x3 foot Jacobian (kin_), tau: measured joint torques, tau_g: the leg's own gravity
 * torques (kin_gravity_torques, gravity from the IMU). F is the force of the environment on the
 * foot, in the trunk frame and rotated to the horizontal frame (standing: F_h z ~ +weight share;
 * a frontal hit while walking forward: F_h x < 0). With grf.leg_dynamics (the default) ctl_
 * passes the leg's inverse dynamics (firmware/dyn.h: inertia, Coriolis, gravity, from the
 * measured rates and their filtered derivative) as tau_g, so that a swinging foot reads what
 * touches it, not the 40-100 N its own motion needs; 0: gravity only (the paper).
 *
 * Validity: a leg near a singular configuration (knee straight, foot on the HAA axis) would turn
 * small torque errors into huge forces. The condition measure is lever_m = 1 / ||J^-1||_F: a
 * lower bound of the smallest singular value of J (within a factor sqrt 3), so a torque error
 * of e N m gives a force error of at most e / lever_m N. Standing (HAA -0.2, HFE 0.75, KFE -1.5)
 * lever_m = 0.185 m; at the knee's 20 deg limit about 0.053 m; 0 with the knee straight. Below
 * min_lever_m (default 0.04 m: the knee within ~13 deg of straight), or with |F| above
 * max_force_n, a faulty joint, or any NaN/inf input, the leg is invalid and its force is zero.
 * Pure: no state, no I/O, no allocation.
 */
#ifndef GRF_H
#define GRF_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/kin.h"
#include "firmware/param.h"
#include "robot/hyq_model.h"

/* Keys, defaults and ranges: grf_params (grf.c; docs/hyqctl.conf). */
typedef struct {
    double min_lever_m; /* condition threshold (see above) */
    double max_force_n; /* implausible force -> invalid */
    int leg_dynamics;   /* the caller (ctl_) passes the leg's inverse dynamics as tau_g */
    double accel_tau_s; /* ... with joint accelerations low-passed with this */
} grf_config_t;

extern const param_t grf_params[];

enum grf_status {
    GRF_OK = 0,
    GRF_EINVAL = -1,    /* bad leg, NULL, NaN/inf input, invalid config */
    GRF_ESINGULAR = -2, /* lever_m < min_lever_m */
    GRF_ELARGE = -3,    /* |F| > max_force_n */
    GRF_EFAULT = -4,    /* a joint of the leg is marked faulty */
};

typedef struct {
    double f_trunk_n[HYQ_N_LEGS][3]; /* force on the foot, trunk frame (0 if invalid) */
    double f_h_n[HYQ_N_LEGS][3];     /* the same in the horizontal frame */
    double lever_m[HYQ_N_LEGS];      /* condition measure (0 if not computed) */
    int valid[HYQ_N_LEGS];           /* 1 if the estimate is usable */
    int status[HYQ_N_LEGS];          /* enum grf_status of each leg */
} grf_out_t;

void grf_default_config(grf_config_t *cfg);
/* 0 if valid; else -EINVAL and err (may be NULL) names the field, e.g. "grf.min_lever_m". */
int grf_check_config(const grf_config_t *cfg, char *err, size_t n);

/* One leg: q, tau (HAA, HFE, KFE), att from kin_attitude (gravity and horizontal rotation).
 * f_trunk_n, f_h_n, lever_m: outputs (lever_m may be NULL). Returns enum grf_status; on any
 * status but GRF_OK the forces are zero. */
int grf_leg(const grf_config_t *cfg, int leg, const double q_rad[3], const double tau_nm[3],
            const kin_att_t *att, double f_trunk_n[3], double f_h_n[3], double *lever_m);
/* All legs; fault_mask bit i (joint i faulty, hyq_state_t.fault_mask) invalidates joint i's leg.
 * Returns the number of valid legs (0..4), or GRF_EINVAL (all invalid) for a bad cfg, att or
 * pointer. */
int grf_estimate(const grf_config_t *cfg, const double q_rad[HYQ_N_JOINTS],
                 const double tau_nm[HYQ_N_JOINTS], const kin_att_t *att, uint32_t fault_mask,
                 grf_out_t *out);
/* The same from kinematics already computed this tick (kin_legs_full: legs and tau_g), the
 * cheap path for the control loop. A leg whose kinematics failed (zeroed by kin_legs_full) has
 * a zero Jacobian and reads GRF_ESINGULAR. */
int grf_estimate_kin(const grf_config_t *cfg, const kin_leg_t legs[HYQ_N_LEGS],
                     const double tau_g_nm[HYQ_N_JOINTS], const double tau_nm[HYQ_N_JOINTS],
                     const kin_att_t *att, uint32_t fault_mask, grf_out_t *out);
/* The torques a leg must measure for the foot to feel the force F (trunk frame), statically:
 * tau = tau_g - J^T F (the inverse of the estimate; for tests and simulation checks). */
int grf_torques_for_force(int leg, const double q_rad[3], const double f_trunk_n[3],
                          const kin_att_t *att, double tau_nm[3]);

#endif
