#include "tests/common/stand.h"

#include <string.h>

#include "firmware/grf.h"
#include "firmware/kin.h"
#include "robot/hyq_model.h"

/* uniform in [-1, 1) */
static double draw(uint64_t *x)
{
    *x ^= *x << 13;
    *x ^= *x >> 7;
    *x ^= *x << 17;
    return (double)(*x >> 11) / (double)(1ull << 52) - 1.0;
}

void stand_state(hyq_state_t *s, int64_t seq, uint64_t *noise)
{
    memset(s, 0, sizeof *s);
    s->seq = seq;
    s->t_us = seq * 1000;
    s->imu_quat_wxyz[0] = 1.0;
    s->imu_acc_m_s2[2] = 9.81;
    kin_att_t att;
    kin_attitude(s->imu_quat_wxyz, KIN_G_M_S2, &att);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        double q[3];
        for (int j = 0; j < 3; j++) {
            q[j] = s->q_rad[3 * l + j] = hyq_stand_pose_rad(3 * l + j);
        }
        double f[3] = {0.0, 0.0, 0.25 * KIN_ROBOT_MASS_KG * KIN_G_M_S2}, tau[3];
        grf_torques_for_force(l, q, f, &att, tau);
        for (int j = 0; j < 3; j++) {
            s->tau_nm[3 * l + j] = tau[j];
            if (noise) {
                s->tau_nm[3 * l + j] += 0.5 * draw(noise);
                s->q_rad[3 * l + j] += 1e-4 * draw(noise);
                s->qd_rad_s[3 * l + j] = 5e-3 * draw(noise);
            }
        }
    }
    if (noise) {
        s->imu_gyro_rad_s[0] = 5e-3 * draw(noise);
    }
}
