/* Benchmark of the simulation rig: wall time per simulated second and real-time factor while
 * the robot steps in place (open-loop diagonal PD stepping, kp 500, kd 10, feet in and out of
 * contact) at a 1 kHz control rate, flat ground and with an 11 cm platform in the scene.
 * Median of 5 runs of 10 s each. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sim_rig/sim.h"
#include "tests/sim/stepping.h"

enum { RUNS = 5, STEPS = 10000 };

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int bench(const char *name, double obstacle_height_m)
{
    double wall[RUNS], cpu[RUNS];
    int contact_changes = 0, feet_down_min = 4;
    double z_min = 1e9, pen_max = 0.0;
    for (int r = 0; r < RUNS; ++r) {
        hyq_sim_config_t c;
        hyq_sim_config_default(&c);
        c.obstacle_height_m = obstacle_height_m;
        c.obstacle_distance_m = 0.6;
        c.seed = (uint64_t)r + 1;
        hyq_sim_t *sim = hyq_sim_create(&c);
        if (!sim) {
            fprintf(stderr, "bench_sim: create failed\n");
            return 1;
        }
        hyq_state_t s;
        hyq_cmd_t cmd;
        hyq_sim_truth_t t;
        int8_t prev[4] = {1, 1, 1, 1};
        const double t0 = now_s(), c0 = cpu_s();
        for (int k = 0; k < STEPS; ++k) {
            hyq_sim_get_state(sim, &s);
            stepping_cmd(&s, &cmd);
            hyq_sim_step(sim, &cmd);
            if (r == 0) {
                hyq_sim_get_truth(sim, &t);
                int down = 0;
                for (int leg = 0; leg < 4; ++leg) {
                    contact_changes += t.foot_contact[leg] != prev[leg];
                    prev[leg] = t.foot_contact[leg];
                    down += t.foot_contact[leg];
                }
                if (k > 1000 && down < feet_down_min) {
                    feet_down_min = down;
                }
                z_min = fmin(z_min, t.trunk_pos_m[2]);
            }
        }
        wall[r] = now_s() - t0;
        cpu[r] = cpu_s() - c0;
        hyq_sim_stats_t st;
        hyq_sim_get_stats(sim, &st);
        pen_max = fmax(pen_max, st.max_foot_penetration_m);
        hyq_sim_destroy(sim);
    }
    qsort(wall, RUNS, sizeof wall[0], cmp_double);
    qsort(cpu, RUNS, sizeof cpu[0], cmp_double);
    const double sim_s = STEPS * 1e-3, med = wall[RUNS / 2];
    printf("%s: median %.3f s wall per simulated s (%.1f us per 1 ms step), real-time factor "
           "%.1fx (min %.1fx, max %.1fx over %d runs; CPU time %.1f us per step, %.1fx); "
           "foot contact changes %d in 10 s, "
           "min feet down %d, trunk z min %.3f m, max foot penetration %.2f mm\n",
           name, med / sim_s, 1e6 * med / STEPS, sim_s / med, sim_s / wall[RUNS - 1],
           sim_s / wall[0], RUNS, 1e6 * cpu[RUNS / 2] / STEPS, sim_s / cpu[RUNS / 2],
           contact_changes, feet_down_min, z_min, 1e3 * pen_max);
    return 0;
}

int main(void)
{
    if (bench("sim_step flat", 0.0) || bench("sim_step platform", 0.11)) {
        return 1;
    }
    return 0;
}
