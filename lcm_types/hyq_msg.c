#include "lcm_types/hyq_msg.h"

#include <string.h>

/* The mirrored types, checked where they meet: a field whose size differs would be cut by the
 * copies below; a mode numbered differently would mean another valve state. */
#define SAME_SIZE(a, b, fa, fb)                                                                    \
    _Static_assert(sizeof(((const a *)0)->fa) == sizeof(((const b *)0)->fb),                       \
                   #a "." #fa " vs " #b "." #fb)
SAME_SIZE(hyq_state_t, hyq_robot_state_t, q_rad, q_rad);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, qd_rad_s, qd_rad_s);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, tau_nm, tau_nm);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, imu_quat_wxyz, imu_quat_wxyz);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, imu_gyro_rad_s, imu_gyro_rad_s);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, imu_acc_m_s2, imu_acc_m_s2);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, t_us, utime);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, seq, seq);
SAME_SIZE(hyq_state_t, hyq_robot_state_t, fault_mask, joint_fault_mask);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, seq, seq);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, state_seq, state_seq);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, mode, mode);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, q_des_rad, q_des_rad);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, qd_des_rad_s, qd_des_rad_s);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, tau_ff_nm, tau_ff_nm);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, kp_nm_rad, kp_nm_rad);
SAME_SIZE(hyq_cmd_t, hyq_joint_cmd_t, kd_nm_s_rad, kd_nm_s_rad);
#undef SAME_SIZE
_Static_assert(HYQ_MODE_SAFE == HYQ_JOINT_CMD_T_MODE_SAFE, "joint modes");
_Static_assert(HYQ_MODE_TORQUE == HYQ_JOINT_CMD_T_MODE_TORQUE, "joint modes");
_Static_assert(HYQ_MODE_PD == HYQ_JOINT_CMD_T_MODE_PD, "joint modes");

void hyq_msg_from_state(const hyq_state_t *s, hyq_robot_state_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = s->t_us;
    m->seq = s->seq;
    memcpy(m->q_rad, s->q_rad, sizeof m->q_rad);
    memcpy(m->qd_rad_s, s->qd_rad_s, sizeof m->qd_rad_s);
    memcpy(m->tau_nm, s->tau_nm, sizeof m->tau_nm);
    memcpy(m->imu_quat_wxyz, s->imu_quat_wxyz, sizeof m->imu_quat_wxyz);
    memcpy(m->imu_gyro_rad_s, s->imu_gyro_rad_s, sizeof m->imu_gyro_rad_s);
    memcpy(m->imu_acc_m_s2, s->imu_acc_m_s2, sizeof m->imu_acc_m_s2);
    m->joint_fault_mask = (int32_t)s->fault_mask;
}

void hyq_msg_to_state(const hyq_robot_state_t *m, hyq_state_t *s)
{
    memset(s, 0, sizeof *s);
    s->t_us = m->utime;
    s->seq = m->seq;
    memcpy(s->q_rad, m->q_rad, sizeof s->q_rad);
    memcpy(s->qd_rad_s, m->qd_rad_s, sizeof s->qd_rad_s);
    memcpy(s->tau_nm, m->tau_nm, sizeof s->tau_nm);
    memcpy(s->imu_quat_wxyz, m->imu_quat_wxyz, sizeof s->imu_quat_wxyz);
    memcpy(s->imu_gyro_rad_s, m->imu_gyro_rad_s, sizeof s->imu_gyro_rad_s);
    memcpy(s->imu_acc_m_s2, m->imu_acc_m_s2, sizeof s->imu_acc_m_s2);
    s->fault_mask = (uint32_t)m->joint_fault_mask;
}

void hyq_msg_from_cmd(const hyq_cmd_t *c, int64_t utime, hyq_joint_cmd_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = utime;
    m->seq = c->seq;
    m->state_seq = c->state_seq;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        m->mode[j] = (int8_t)c->mode[j];
    }
    memcpy(m->q_des_rad, c->q_des_rad, sizeof m->q_des_rad);
    memcpy(m->qd_des_rad_s, c->qd_des_rad_s, sizeof m->qd_des_rad_s);
    memcpy(m->tau_ff_nm, c->tau_ff_nm, sizeof m->tau_ff_nm);
    memcpy(m->kp_nm_rad, c->kp_nm_rad, sizeof m->kp_nm_rad);
    memcpy(m->kd_nm_s_rad, c->kd_nm_s_rad, sizeof m->kd_nm_s_rad);
}

void hyq_msg_to_cmd(const hyq_joint_cmd_t *m, hyq_cmd_t *c)
{
    memset(c, 0, sizeof *c);
    c->seq = m->seq;
    c->state_seq = m->state_seq;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        /* A negative mode stays out of range (as 255 and up), for the receiver to refuse. */
        c->mode[j] = (uint8_t)m->mode[j];
    }
    memcpy(c->q_des_rad, m->q_des_rad, sizeof c->q_des_rad);
    memcpy(c->qd_des_rad_s, m->qd_des_rad_s, sizeof c->qd_des_rad_s);
    memcpy(c->tau_ff_nm, m->tau_ff_nm, sizeof c->tau_ff_nm);
    memcpy(c->kp_nm_rad, m->kp_nm_rad, sizeof c->kp_nm_rad);
    memcpy(c->kd_nm_s_rad, m->kd_nm_s_rad, sizeof c->kd_nm_s_rad);
}
