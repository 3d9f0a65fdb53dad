/* hyq_bench: time of one ctl_step with all four legs in swing and a reflex running on each,
 * median over many ticks, and a check that the tick allocates nothing (malloc, calloc, realloc
 * and free are wrapped with -Wl,--wrap and counted while ticking). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/ctl.h"
#include "firmware/kin.h"
#include "tests/common/alloc_count.h"

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Sensor noise as the sim rig's (sd 1e-4 rad, 5e-3 rad/s, 0.5 N m; uniform here): a real
 * sensor never repeats itself exactly, and plaus_ takes a frozen joint for a dead board. */
static double noise(void)
{
    static uint64_t x = 88172645463325252ull;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return (double)(x >> 11) / (double)(1ull << 52) - 1.0;
}

static void stand_state(hyq_state_t *s, int64_t seq)
{
    memset(s, 0, sizeof *s);
    s->seq = seq;
    s->t_us = seq * 1000;
    s->imu_quat_wxyz[0] = 1.0;
    s->imu_acc_m_s2[2] = 9.81;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        s->q_rad[j] = hyq_stand_pose_rad(j) + 1e-4 * noise();
        s->qd_rad_s[j] = 5e-3 * noise();
        s->tau_nm[j] = 0.5 * noise();
    }
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 200000;
    if (n < 1000) {
        n = 1000;
    }
    static ctl_t c;
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    if (ctl_init(&c, &cfg, NULL, 0)) {
        return 1;
    }
    hyq_state_t s;
    hyq_cmd_t out;
    ctl_status_t st;
    ctl_events_t ev;
    stand_state(&s, 1);
    ctl_step(&c, &s, &out, &st, &ev, 0.001);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    ctl_gait_command(&c, &start, NULL, 0);
    int64_t *t = malloc((size_t)n * sizeof *t);
    if (!t) {
        return 1;
    }
    long alloc0 = alloc_count_allocs() + alloc_count_frees();
    if (alloc0 < 1) { /* the malloc of t above must have been seen, or the wrap is not in */
        printf("ctl_step: allocation counter not working (link without --wrap?)\n");
        return 1;
    }
    int swing_ticks = 0, reflex_ticks = 0;
    for (int k = 0; k < n; k++) {
        stand_state(&s, k + 2);
        /* The worst case: every leg in swing with a reflex running. The CPG is steered there
         * (all legs past lift-off) and the reflexes are restarted whenever they end. */
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            c.trot.cpg.swing[l] = 1;
            c.trot.leg[l].td_pending = 0;
            if (!c.trot.reflex.leg[l].active) {
                reflex_start(&c.trot.reflex.leg[l], 0.3, 0.13, 2.356, 0.03, NULL, 0);
            }
            s.tau_nm[3 * l + 1] += 20.0 * sin(0.01 * k + l); /* forces that change */
        }
        int64_t t0 = now_ns();
        ctl_step(&c, &s, &out, &st, &ev, 0.001);
        t[k] = now_ns() - t0;
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            swing_ticks += st.swing[l];
            reflex_ticks += st.reflex_active[l];
        }
    }
    long allocs = alloc_count_allocs() + alloc_count_frees() - alloc0;
    qsort(t, (size_t)n, sizeof *t, cmp_i64);
    double med_us = 1e-3 * (double)t[n / 2];
    printf("ctl_step: %d ticks, all legs in swing %.0f %% and in a reflex %.0f %% of leg-ticks\n",
           n, 100.0 * swing_ticks / (4.0 * n), 100.0 * reflex_ticks / (4.0 * n));
    printf("ctl_step: median %.2f us, p90 %.2f us, p99 %.2f us, max %.2f us (target median <= 5 "
           "us: ratio %.2f)\n",
           med_us, 1e-3 * (double)t[(int)(0.9 * n)], 1e-3 * (double)t[(int)(0.99 * n)],
           1e-3 * (double)t[n - 1], med_us / 5.0);
    printf("ctl_step: %ld allocations during %d ticks\n", allocs, n);
    free(t);
    return allocs == 0 ? 0 : 1;
}
