/* Leg kinematics of HyQ: forward and inverse kinematics, foot Jacobian, leg gravity torques,
 * and the trunk <-> horizontal frame rotation from the IMU quaternion.
 *
 * Frames (docs/conventions.md): trunk frame = URDF `trunk` link, x forward, y left, z up. A foot
 * position is the centre of the URDF `<leg>_foot` sphere in the trunk frame. The horizontal
 * frame has the trunk origin and yaw and z along world vertical: p_h = Ry(pitch) Rx(roll) p_t.
 * Joint angles, zeros and signs are exactly the URDF's (hyq_model.h); the closed forms below
 * were derived from the URDF chain (HAA origin rpy/xyz, HFE rpy, KFE, foot joint) and are
 * checked against an Eigen chain built from the URDF file itself (tests/fw_kin/).
 *
 * Pure functions: no state, no I/O, no allocation. Every function checks its inputs; on a bad
 * input it returns a negative status and writes zeros (never NaN) to its outputs.
 */
#ifndef KIN_H
#define KIN_H

#include "robot/hyq_model.h"

/* URDF numbers (locosim hyq.urdf; lower leg 0.341 m, not DLS's 0.346 m). */
#define KIN_HAA_X_M       0.3735 /* |x| of the HAA origins in the trunk frame */
#define KIN_HAA_Y_M       0.207  /* |y| of the HAA origins */
#define KIN_HIP_LEN_M     0.08   /* HAA -> HFE */
#define KIN_UPPER_LEN_M   0.35   /* HFE -> KFE */
#define KIN_LOWER_LEN_M   0.341  /* KFE -> foot sphere centre */
#define KIN_FOOT_RADIUS_M 0.02175
#define KIN_HIP_MASS_KG   2.93
#define KIN_UPPER_MASS_KG 2.638
#define KIN_LOWER_MASS_KG 0.881
#define KIN_TRUNK_MASS_KG 58.96
#define KIN_ROBOT_MASS_KG 84.756 /* trunk + 4 legs; the feet are massless */
#define KIN_G_M_S2        9.81

enum kin_status {
    KIN_OK = 0,
    KIN_EINVAL = -1,       /* bad leg index, NULL pointer, NaN/inf input, zero quaternion */
    KIN_EUNREACHABLE = -2, /* IK target out of the leg's reach: best effort returned */
    KIN_ERANGE = -3,       /* IK solution outside the URDF joint range (mask says which) */
    KIN_ESINGULAR = -4,    /* Jacobian (numerically) singular */
};

/* 3x3 matrix, row major (a struct so that const pointers to it are plain C11). */
typedef struct {
    double m[3][3];
} kin_mat3_t;

/* Foot position and Jacobian of one leg, both in the trunk frame. jac.m[r][c] = d p[r] / d q[c]
 * (m/rad): foot velocity = J qd, joint torques balancing a foot force F = J^T F. */
typedef struct {
    double p_m[3];
    kin_mat3_t jac;
} kin_leg_t;

/* Attitude derived from the IMU quaternion (world <- trunk). r_ht is horizontal <- trunk
 * (= Ry(pitch) Rx(roll)); g_trunk is gravity (pointing down, magnitude g) in the trunk frame.
 * yaw (ZYX, about world z) is only the heading: no frame here depends on it. */
typedef struct {
    double roll_rad;
    double pitch_rad;
    double yaw_rad;
    kin_mat3_t r_ht;
    double g_trunk_m_s2[3];
} kin_att_t;

/* a - 2 pi k in (-pi, pi], for a in (-3 pi, 3 pi] (a difference of two angles). */
double kin_wrap_pi(double a);

/* HAA joint origin of a leg in the trunk frame. */
int kin_hip_position(int leg, double p_m[3]);
/* Foot position (trunk frame) from the leg's 3 joint angles (HAA, HFE, KFE). */
int kin_fk(int leg, const double q_rad[3], double p_m[3]);
/* 3x3 foot Jacobian d p / d q in the trunk frame. */
int kin_jacobian(int leg, const double q_rad[3], kin_mat3_t *j);
/* Both at once (shares the trigonometry). */
int kin_leg(int leg, const double q_rad[3], kin_leg_t *out);
/* All four legs from the 12 joint angles (joint index 3 * leg + j). */
int kin_legs(const double q_rad[HYQ_N_JOINTS], kin_leg_t out[HYQ_N_LEGS]);

/* Inverse kinematics: joint angles putting the foot at p_m (trunk frame), on the leg's knee
 * branch (front knee angle negative, hind positive) and on the HAA branch inside the HAA range.
 * Returns KIN_OK, KIN_EUNREACHABLE (target beyond reach or too close: the returned angles point
 * the fully stretched / folded leg at it, a finite best effort) or KIN_ERANGE (exact solution
 * returned, but outside the joint range). range_mask (may be NULL) gets bit j set for each joint
 * j (0..2) outside its URDF range, whatever the status. */
int kin_ik(int leg, const double p_m[3], double q_rad[3], unsigned *range_mask);
/* Bit j set for each joint of the leg outside its URDF range (0 = all inside); ~0u on bad input. */
unsigned kin_range_mask(int leg, const double q_rad[3]);

/* Joint torques that hold the leg's own links (hip assembly, upper leg, lower leg; not the
 * trunk) against gravity g_trunk (trunk frame, e.g. kin_att_t.g_trunk_m_s2): tau_g = h(q) in
 * M qdd + h = tau + J^T F_ext. Statically, tau = tau_g - J^T F for a foot force F. */
int kin_gravity_torques(int leg, const double q_rad[3], const double g_trunk_m_s2[3],
                        double tau_nm[3]);
/* kin_legs and the gravity torques of all legs in one pass (shared trigonometry: the cheap
 * way for a control tick). A leg with a NaN/inf angle (or any leg, for a bad g) gets zeros and
 * the call returns KIN_EINVAL; the other legs are still computed. */
int kin_legs_full(const double q_rad[HYQ_N_JOINTS], const double g_trunk_m_s2[3],
                  kin_leg_t out[HYQ_N_LEGS], double tau_g_nm[HYQ_N_JOINTS]);
/* Centre of mass of the leg's links (trunk frame) and their total mass. */
int kin_leg_com(int leg, const double q_rad[3], double com_m[3], double *mass_kg);

/* out = J v (e.g. foot velocity from joint velocities). */
void kin_mul_jv(const kin_mat3_t *j, const double v[3], double out[3]);
/* out = J^T f (e.g. joint torques from a foot force). */
void kin_mul_jtf(const kin_mat3_t *j, const double f[3], double out[3]);
/* Solve J x = b (e.g. joint velocities for a foot velocity). KIN_ESINGULAR (x = 0) when
 * |det J| < 1e-9 m^3. */
int kin_solve(const kin_mat3_t *j, const double b[3], double x[3]);

/* Roll, pitch, horizontal <- trunk rotation and gravity in the trunk frame from the IMU
 * quaternion (w, x, y, z; world <- trunk; normalised here) and the gravity magnitude. */
int kin_attitude(const double quat_wxyz[4], double g_m_s2, kin_att_t *out);
/* 1 if att holds a finite rotation (as kin_attitude returns on success), 0 otherwise (e.g. the
 * zeroed output of a failed kin_attitude). */
int kin_attitude_ok(const kin_att_t *att);
/* v_h = r_ht v_t and back (v_t = r_ht^T v_h). In and out may not alias. */
void kin_trunk_to_h(const kin_att_t *att, const double v_t[3], double v_h[3]);
void kin_h_to_trunk(const kin_att_t *att, const double v_h[3], double v_t[3]);

#endif
