/* plaus: is this state sample physically possible? The check between the bus and the
 * controller for values that are finite (jctl_ already refuses NaN/inf) but cannot be true:
 * a corrupted frame, a forged message, a board or an IMU that froze.
 *
 * Per sample (instant checks; a failing sample is dropped, see below):
 *   PLAUS_R_Q_RANGE    q outside the URDF range widened by q_margin_rad
 *   PLAUS_R_QD_RANGE   |qd| > qd_max_rad_s
 *   PLAUS_R_TAU_RANGE  |tau| > tau_max_nm
 *   PLAUS_R_QUAT       | |quaternion| - 1 | > quat_norm_tol (a real IMU sends unit quaternions)
 *   PLAUS_R_IMU_RANGE  |gyro| > gyro_max_rad_s or |acc| > acc_max_m_s2 (beyond any IMU's range)
 * Against the previous accepted sample (dt from t_us, skipped if dt is not in (0, 0.1] s):
 *   PLAUS_R_Q_JUMP     |q - q_prev - (qd + qd_prev)/2 dt| > q_jump_rad: position and velocity
 *                      disagree (a joint cannot move that far at the velocity it reports)
 *   PLAUS_R_IMU_JUMP   the rotation between the two quaternions exceeds what the gyro's mean
 *                      rate turns in dt by more than imu_jump_rad
 * Over a window (persistent faults: the sample itself looks fine):
 *   PLAUS_R_JOINT_STUCK  a joint's q, qd and tau repeat exactly for stuck_ticks samples while
 *                        its commanded torque moved by more than stuck_cmd_nm in that window
 *   PLAUS_R_IMU_STUCK    quaternion and gyro repeat exactly for stuck_ticks samples while some
 *                        joint moved by more than imu_stuck_q_rad (legs move, trunk frozen?)
 *
 * Policy: plaus_step returns the reason bits. out->drop: the sample must not be used (an
 * instant or jump failure: treat it as not received; the caller's staleness rule then decides
 * when the robot goes safe); out->fault: the stream itself is wrong (a stuck board or IMU, or
 * drop_max consecutive dropped samples): go safe. A dropped sample does not become the
 * reference for the next jump check (the last accepted one stays). out->joint names the first
 * joint at fault (-1: none or the IMU).
 * Pure: the caller owns plaus_t; no I/O, no allocation. Time comes in through the samples. */
#ifndef PLAUS_H
#define PLAUS_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/param.h"
#include "robot/hyq_io.h"

typedef struct {
    double q_margin_rad;    /* plaus.* keys: ranges and defaults in plaus_params */
    double qd_max_rad_s;    /* (0, 100], default 30 (URDF limit 12; impacts read higher) */
    double tau_max_nm;      /* (0, 1000], default 400 (valves give at most 150) */
    double quat_norm_tol;   /* (0, 0.5], default 0.02 */
    double gyro_max_rad_s;  /* (0, 100], default 35 (2000 deg/s, a common IMU range) */
    double acc_max_m_s2;    /* (0, 1000], default 160 (16 g) */
    double q_jump_rad;      /* (0, 1], default 0.03 per sample */
    double imu_jump_rad;    /* (0, 1], default 0.05 per sample */
    int stuck_ticks;        /* [2, 10000], default 50 */
    double stuck_cmd_nm;    /* [0, 1000], default 5 */
    double imu_stuck_q_rad; /* [0, 1], default 0.02 */
    int drop_max;           /* [1, 1000], default 20 consecutive dropped samples -> fault */
} plaus_config_t;

enum plaus_reason {
    PLAUS_R_Q_RANGE = 1u << 0,
    PLAUS_R_QD_RANGE = 1u << 1,
    PLAUS_R_TAU_RANGE = 1u << 2,
    PLAUS_R_QUAT = 1u << 3,
    PLAUS_R_IMU_RANGE = 1u << 4,
    PLAUS_R_Q_JUMP = 1u << 5,
    PLAUS_R_IMU_JUMP = 1u << 6,
    PLAUS_R_JOINT_STUCK = 1u << 7,
    PLAUS_R_IMU_STUCK = 1u << 8,
    PLAUS_R_DROPS = 1u << 9, /* drop_max consecutive samples dropped */
};
/* The per-sample reasons (bits 0-6): such a sample is dropped, not a fault by itself. */
#define PLAUS_R_DROP_MASK 0x7Fu

typedef struct {
    const hyq_state_t *state; /* this period's sample (finite: jctl_check_state passed) */
    const double *cmd_tau_nm; /* the torque last commanded per joint (NULL: unknown, 0) */
} plaus_in_t;

typedef struct {
    uint32_t reason; /* enum plaus_reason bits of this sample (0: plausible) */
    int drop;        /* do not use this sample */
    int fault;       /* the stream is wrong: safe state */
    int joint;       /* first joint at fault, -1 if none or the IMU */
} plaus_out_t;

typedef struct {
    int have_prev;
    hyq_state_t prev;         /* last accepted sample */
    int same_n[HYQ_N_JOINTS]; /* samples in a row with q, qd, tau exactly repeated */
    double cmd_lo_nm[HYQ_N_JOINTS], cmd_hi_nm[HYQ_N_JOINTS]; /* commanded torque in that run */
    int imu_same_n;
    double q_run0_rad[HYQ_N_JOINTS]; /* joint angles when the IMU run began */
    int drops_in_row;
    uint32_t n_dropped; /* counters: samples dropped, faults raised */
    uint32_t n_faults;
} plaus_t;

/* Keys, defaults and ranges: plaus_params (plaus.c; docs/hyqctl.conf). */
extern const param_t plaus_params[];

void plaus_default_config(plaus_config_t *cfg);
/* 0 if valid; else -EINVAL and err names the field ("plaus.q_margin_rad"). */
int plaus_check_config(const plaus_config_t *cfg, char *err, size_t n);
void plaus_init(plaus_t *s);
/* Forgets the history (the next sample is the first); keeps the counters. */
void plaus_reset(plaus_t *s);
/* One sample. Returns out->reason. A NULL argument: PLAUS_R_QUAT | fault (nothing to check). */
uint32_t plaus_step(plaus_t *s, const plaus_config_t *cfg, const plaus_in_t *in, plaus_out_t *out);
/* A short name of the lowest reason bit set ("joint angle out of range", ...; "none"). */
const char *plaus_reason_text(uint32_t reason);

#endif
