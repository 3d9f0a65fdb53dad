/* Shared by test_sim and bench_sim: an open-loop diagonal stepping pattern on PD, a
 * deterministic command sequence that keeps the feet making and breaking contact. */
#ifndef TESTS_SIM_STEPPING_H
#define TESTS_SIM_STEPPING_H

#include <math.h>
#include <string.h>

#include "robot/hyq_io.h"

static inline void stepping_cmd(const hyq_state_t *s, hyq_cmd_t *cmd)
{
    const double t = (double)s->t_us * 1e-6;
    memset(cmd, 0, sizeof *cmd);
    cmd->seq = s->seq;
    cmd->state_seq = s->seq;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        const int leg = j / 3, diag = leg == HYQ_LF || leg == HYQ_RH;
        const double phase = sin(2.0 * M_PI * 1.5 * t + (diag ? 0.0 : M_PI));
        const double lift = phase > 0.0 ? 0.3 * phase : 0.0;
        double q = hyq_stand_pose_rad(j);
        if (j % 3 == HYQ_KFE) {
            q += hyq_is_front(leg) ? -lift : lift;
        } else if (j % 3 == HYQ_HFE) {
            q += hyq_is_front(leg) ? 0.5 * lift : -0.5 * lift;
        }
        cmd->mode[j] = HYQ_MODE_PD;
        cmd->q_des_rad[j] = q;
        cmd->kp_nm_rad[j] = 500.0;
        cmd->kd_nm_s_rad[j] = 10.0;
    }
}

#endif
