/* dyn: rigid-body dynamics of HyQ's legs from the URDF table (robot/hyq_urdf.h): the recursive
 * Newton-Euler algorithm over each leg's chain trunk -> hip assembly -> upper leg -> lower leg.
 *
 * dyn_leg_id gives the joint torques that move a leg with (q, qd, qdd) on a trunk that turns at
 * w0 with dw0 and whose origin accelerates at a0 minus gravity (all in the trunk frame; a trunk
 * at rest: a0 = -g, what an accelerometer at the origin reads), with no force at the foot. So
 *   tau_measured - dyn_leg_id(...) = J^T f_on_leg,
 * the torques the environment's force at the foot explains (grf_ uses it: without the leg's own
 * inertia a swinging foot reads 40-100 N of force it does not feel). dyn_leg_mass gives the leg's
 * joint-space mass matrix M(q) (by columns of the same algorithm; for tests and feed-forward).
 * Frames and signs are the URDF's: joint i turns link i about its axis (z here) by q_i; link
 * frames, COMs and inertia tensors as in the URDF. Pure: no I/O, no globals, no allocation. */
#ifndef DYN_H
#define DYN_H

#include "robot/hyq_model.h"

typedef struct {
    double m[3][3];
} dyn_mat3_t;

typedef struct {
    dyn_mat3_t R[3];   /* per joint: parent <- child rotation of its origin (q = 0) */
    double p_m[3][3];  /* per joint: the child origin in the parent frame */
    double axis[3][3]; /* per joint: its axis in the child frame (unit) */
    double m_kg[3];    /* per link: mass, COM (link frame), inertia about the COM */
    double c_m[3][3];
    dyn_mat3_t I[3];
} dyn_leg_model_t;

typedef struct {
    dyn_leg_model_t leg[HYQ_N_LEGS];
} dyn_model_t;

/* The model from the URDF table. */
void dyn_model_init(dyn_model_t *m);

/* Inverse dynamics of a leg (see above). Any of w0, dw0 may be NULL (zero). */
void dyn_leg_id(const dyn_leg_model_t *m, const double q[3], const double qd[3],
                const double qdd[3], const double w0[3], const double dw0[3], const double a0[3],
                double tau_nm[3]);

/* The leg's joint-space mass matrix at q (kg m^2; symmetric, positive definite). */
void dyn_leg_mass(const dyn_leg_model_t *m, const double q[3], dyn_mat3_t *M);

#endif
