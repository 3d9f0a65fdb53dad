/* The controller's joint-level input and output, independent of any transport.
 * The HAL backends fill hyq_state_t from LCM or CAN and send hyq_cmd_t on; the firmware
 * modules never see LCM or SocketCAN. Joint order and signs: robot/hyq_model.h. */
#ifndef HYQ_IO_H
#define HYQ_IO_H

#ifdef __cplusplus
extern "C" {
#endif

#include <stdint.h>

#include "robot/hyq_model.h"

/* One sample of everything the controller may see: joints and IMU, nothing else (blind). */
typedef struct {
    int64_t t_us;                  /* sample time (simulated time in simulation) */
    int64_t seq;                   /* +1 per control period */
    double q_rad[HYQ_N_JOINTS];    /* joint positions */
    double qd_rad_s[HYQ_N_JOINTS]; /* joint velocities */
    double tau_nm[HYQ_N_JOINTS];   /* measured joint torques */
    double imu_quat_wxyz[4];       /* trunk orientation, world <- trunk */
    double imu_gyro_rad_s[3];      /* angular rate, trunk frame */
    double imu_acc_m_s2[3];        /* specific force, trunk frame */
    uint32_t fault_mask;           /* bit i: joint i faulty or not answering */
    int64_t rx_mono_us;            /* when it (or the first state since the last read, if newer ones
                                      replaced it) reached this process, CLOCK_MONOTONIC us; 0: not known.
                                      For timing only: the controller never depends on it */
} hyq_state_t;

enum hyq_joint_mode {
    HYQ_MODE_SAFE = 0,   /* valve safe state: damping only */
    HYQ_MODE_TORQUE = 1, /* tau_ff only */
    HYQ_MODE_PD = 2,     /* tau_ff + kp (q_des - q) + kd (qd_des - qd) */
};

/* One command for all joints. A backend applies it as a whole or not at all. */
typedef struct {
    int64_t seq;       /* command counter */
    int64_t state_seq; /* seq of the state sample this answers */
    uint8_t mode[HYQ_N_JOINTS];
    double q_des_rad[HYQ_N_JOINTS];
    double qd_des_rad_s[HYQ_N_JOINTS];
    double tau_ff_nm[HYQ_N_JOINTS];
    double kp_nm_rad[HYQ_N_JOINTS];
    double kd_nm_s_rad[HYQ_N_JOINTS];
} hyq_cmd_t;

#ifdef __cplusplus
}
#endif

#endif
