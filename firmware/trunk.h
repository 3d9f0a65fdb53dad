/* trunk: attitude and height stabilisation by a virtual model over the stance legs.
 *
 * Wanted wrench (horizontal frame, about the robot's COM):
 *   Fz      = m g + kp_h (h_des - h) - kd_h dh/dt          (clamped to [0, n fz_max])
 *   M_roll  = kp_r (roll_des - roll) - kd_r droll/dt        (about horizontal x)
 *   M_pitch = kp_p (pitch_des - pitch) - kd_p dpitch/dt     (about horizontal y)
 * h: trunk origin above the stance feet (foot sphere centres), -mean z of the stance feet in
 * the horizontal frame; dh/dt from J qd and the trunk rate. Roll/pitch rates are the ZYX Euler
 * rates from the gyro. Signs: roll > 0 lifts the left side, so M_roll < 0 loads the right legs;
 * pitch > 0 lowers the nose, so M_pitch < 0 loads the front legs.
 *
 * Distribution: vertical forces f_i on the n stance legs only (swing legs get exactly zero: a
 * 2 % share rolled the prototype), the weighted least-squares solution of
 *   sum f = Fz,  sum y_i f_i = M_roll,  sum -x_i f_i = M_pitch   (about the COM)
 * with a moment error M weighing like a force error M / moment_lever_m. With 3-4 legs all three
 * hold (least-norm); with a pair or one leg the total gives way where the moments cannot be
 * met (a front pair cannot carry the whole weight without pitching the trunk). Each f_i is then
 * kept in [fz_min, fz_max] (the remainder spread over the other legs, once).
 * Joint torques: F_h = (0, 0, f_i) is the force the foot must receive from the ground (the
 * grf_ convention), F_t = r_ht^T F_h, tau = -J^T F_t; so grf_ fed with tau + tau_g gives F_t.
 * Pure: no state, no I/O, no allocation.
 */
#ifndef TRUNK_H
#define TRUNK_H

#include <stddef.h>

#include "firmware/kin.h"
#include "firmware/param.h"
#include "robot/hyq_model.h"

/* Keys, defaults and ranges of the first group: trunk_params (trunk.c; docs/hyqctl.conf). */
typedef struct {
    double mass_kg;       /* the weight the feet carry */
    double kp_height_n_m; /* height stiffness and damping */
    double kd_height_n_s_m;
    double kp_roll_nm_rad; /* attitude stiffness and damping */
    double kd_roll_nm_s_rad;
    double kp_pitch_nm_rad;
    double kd_pitch_nm_s_rad;
    double moment_lever_m; /* a moment error M weighs like a force error M / lever where not
                              all can be met */
    /* not in the config file: */
    double g_m_s2;         /* [0, 20], default KIN_G_M_S2 */
    double height_des_m;   /* [0.2, 0.8], default: the stand pose's (0.574 m) */
    double com_trunk_m[3]; /* robot COM in the trunk frame, |each| <= 0.2; default: URDF
                              masses at the stand pose */
    double fz_min_n;       /* [0, fz_max), default 0: a foot cannot pull */
    double fz_max_n;       /* (0, 5000], default 1500 per leg */
} trunk_config_t;

extern const param_t trunk_params[];

typedef struct {
    int stance[HYQ_N_LEGS]; /* 1: leg in stance, carries a share */
    double roll_des_rad;    /* usually 0 */
    double pitch_des_rad;
} trunk_in_t;

enum trunk_status {
    TRUNK_OK = 0,
    TRUNK_NO_STANCE = 1, /* no stance leg: nothing to push with, all outputs zero */
    TRUNK_EINVAL = -1,   /* bad config, NULL, NaN/inf input: all outputs zero */
};

typedef struct {
    double height_m; /* estimated (0 with no stance leg) */
    double height_rate_m_s;
    double roll_rate_rad_s;
    double pitch_rate_rad_s;
    double fz_n;      /* wanted total vertical force */
    double m_roll_nm; /* wanted moments */
    double m_pitch_nm;
    double f_h_n[HYQ_N_LEGS][3];     /* force each foot must receive, horizontal frame */
    double f_trunk_n[HYQ_N_LEGS][3]; /* the same in the trunk frame */
    double tau_nm[HYQ_N_JOINTS];     /* -J^T F_trunk (stance), 0 (swing) */
    int n_stance;
    int clamped; /* a leg force was held at fz_min or fz_max */
} trunk_out_t;

/* Defaults as listed above (computes the stand-pose height and COM with kin_). */
void trunk_default_config(trunk_config_t *cfg);
/* 0 if valid; else -EINVAL and err (may be NULL) names the field, e.g. "trunk.kp_roll_nm_rad". */
int trunk_check_config(const trunk_config_t *cfg, char *err, size_t n);
/* One tick. q, qd: joint angles and rates; gyro: IMU rate (trunk frame); att: kin_attitude of
 * the IMU quaternion. Returns enum trunk_status. */
int trunk_step(const trunk_config_t *cfg, const trunk_in_t *in, const double q_rad[HYQ_N_JOINTS],
               const double qd_rad_s[HYQ_N_JOINTS], const double gyro_rad_s[3],
               const kin_att_t *att, trunk_out_t *out);
/* The same from the legs' kinematics already computed this tick (kin_legs / kin_legs_full). */
int trunk_step_kin(const trunk_config_t *cfg, const trunk_in_t *in,
                   const kin_leg_t legs[HYQ_N_LEGS], const double qd_rad_s[HYQ_N_JOINTS],
                   const double gyro_rad_s[3], const kin_att_t *att, trunk_out_t *out);

#endif
