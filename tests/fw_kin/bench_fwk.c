/* Cost of the fw_kin part of one 12-joint control tick: attitude, FK + Jacobians, GRF for 4
 * legs, gravity torques, IK for 4 feet, the trunk virtual model and jctl. Prints medians. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/grf.h"
#include "firmware/jctl.h"
#include "firmware/kin.h"
#include "firmware/trunk.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

enum { REPS = 2001, INNER = 200 };

int main(void)
{
    grf_config_t gc;
    trunk_config_t tc;
    jctl_config_t jc;
    grf_default_config(&gc);
    trunk_default_config(&tc);
    jctl_default_config(&jc);
    jctl_t js;
    jctl_init(&js);
    hyq_state_t st;
    memset(&st, 0, sizeof st);
    st.imu_quat_wxyz[0] = 0.999;
    st.imu_quat_wxyz[1] = 0.02;
    st.imu_quat_wxyz[2] = -0.03;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        st.q_rad[j] = hyq_stand_pose_rad(j);
        st.tau_nm[j] = 20.0;
    }
    trunk_in_t tin = {{1, 0, 0, 1}, 0.0, 0.0};
    static double t_ns[REPS];
    double sink = 0.0;
    int64_t t_us = 1000;
    for (int r = 0; r < REPS; r++) {
        double t0 = now_ns();
        for (int k = 0; k < INNER; k++) {
            st.t_us = t_us;
            st.seq = t_us / 1000;
            t_us += 1000;
            st.q_rad[2] = -1.5 + 1e-6 * k;
            kin_att_t att;
            kin_leg_t legs[HYQ_N_LEGS];
            grf_out_t g;
            trunk_out_t tr;
            jctl_ref_t ref;
            hyq_cmd_t cmd;
            double tg[HYQ_N_JOINTS];
            kin_attitude(st.imu_quat_wxyz, KIN_G_M_S2, &att);
            kin_legs_full(st.q_rad, att.g_trunk_m_s2, legs, tg);
            grf_estimate_kin(&gc, legs, tg, st.tau_nm, &att, 0, &g);
            trunk_step_kin(&tc, &tin, legs, st.qd_rad_s, st.imu_gyro_rad_s, &att, &tr);
            for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
                kin_ik(leg, legs[leg].p_m, &ref.q_des_rad[3 * leg], NULL);
                for (int j = 0; j < 3; j++) {
                    ref.qd_des_rad_s[3 * leg + j] = 0.0;
                    ref.tau_ff_nm[3 * leg + j] = tg[3 * leg + j] + tr.tau_nm[3 * leg + j];
                }
            }
            jctl_step(&js, &jc, &st, &ref, st.t_us, &cmd);
            sink += cmd.tau_ff_nm[4] + g.f_h_n[0][2];
        }
        t_ns[r] = (now_ns() - t0) / INNER;
    }
    qsort(t_ns, REPS, sizeof t_ns[0], cmp);
    printf("fw_kin tick (attitude, kin_legs_full, GRF, trunk, 4x IK, jctl): median %.0f ns, "
           "p99 %.0f ns (budget 5000 ns) [%g]\n",
           t_ns[REPS / 2], t_ns[REPS * 99 / 100], sink * 0.0);
    return 0;
}
