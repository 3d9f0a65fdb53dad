/* Benchmark of the simulation rig: wall time per simulated second and real-time factor while
 * the robot steps in place (open-loop diagonal PD stepping, kp 500, kd 10, feet in and out of
 * contact) at a 1 kHz control rate, flat ground and with an 11 cm platform in the scene.
 * Median of 5 runs of 10 s each.
 *
 * For the peer benchmark (tools/bench/peer_bench.py), two one-shot modes print one JSON line:
 *   bench_sim --once H   one 10 s run with an H m platform: wall and CPU time, penetration
 *   bench_sim --stand    PD standing (the same gains) for 3 s: mass, the start pose, the vertical
 *                        force per foot averaged over the last 0.5 s */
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

static int once(double obstacle_height_m)
{
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    c.obstacle_height_m = obstacle_height_m;
    c.obstacle_distance_m = 0.6;
    hyq_sim_t *sim = hyq_sim_create(&c);
    if (!sim) {
        fprintf(stderr, "bench_sim: create failed\n");
        return 1;
    }
    hyq_state_t s;
    hyq_cmd_t cmd;
    const double t0 = now_s(), c0 = cpu_s();
    for (int k = 0; k < STEPS; ++k) {
        hyq_sim_get_state(sim, &s);
        stepping_cmd(&s, &cmd);
        hyq_sim_step(sim, &cmd);
    }
    const double wall = now_s() - t0, cpu = cpu_s() - c0;
    hyq_sim_stats_t st;
    hyq_sim_get_stats(sim, &st);
    hyq_sim_truth_t t;
    hyq_sim_get_truth(sim, &t);
    printf("{\"sim_time_s\": %.3f, \"wall_time_s\": %.6f, \"cpu_time_s\": %.6f, "
           "\"steps\": %d, \"max_foot_penetration_m\": %.6f, \"trunk_z_end_m\": %.5f}\n",
           st.sim_time_s, wall, cpu, STEPS, st.max_foot_penetration_m, t.trunk_pos_m[2]);
    hyq_sim_destroy(sim);
    return 0;
}

static int stand(void)
{
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    hyq_sim_t *sim = hyq_sim_create(&c);
    if (!sim) {
        fprintf(stderr, "bench_sim: create failed\n");
        return 1;
    }
    hyq_state_t s;
    hyq_cmd_t cmd;
    hyq_sim_truth_t t;
    hyq_sim_stats_t st;
    double fz[HYQ_N_LEGS] = {0}, sum = 0.0;
    int n = 0;
    for (int k = 0; k < 3000; ++k) {
        hyq_sim_get_state(sim, &s);
        stepping_cmd(&s, &cmd);
        for (int j = 0; j < HYQ_N_JOINTS; ++j) {
            cmd.q_des_rad[j] = hyq_stand_pose_rad(j); /* the pattern's gains, standing still */
        }
        hyq_sim_step(sim, &cmd);
        if (k >= 2500) {
            hyq_sim_get_truth(sim, &t);
            hyq_sim_get_stats(sim, &st);
            for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
                fz[leg] += t.foot_force_n[3 * leg + 2];
            }
            sum += st.contact_fz_sum_n;
            ++n;
        }
    }
    hyq_sim_get_stats(sim, &st);
    hyq_sim_get_truth(sim, &t);
    printf("{\"total_mass_kg\": %.6f, \"stand_height_m\": %.6f, "
           "\"trunk_z_end_m\": %.6f, \"sum_fz_n\": %.3f, \"foot_fz_n\": [%.3f, %.3f, %.3f, %.3f], "
           "\"stand_pose_rad\": [",
           st.total_mass_kg, st.stand_height_m, t.trunk_pos_m[2], sum / n, fz[0] / n, fz[1] / n,
           fz[2] / n, fz[3] / n);
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        printf("%s%.6f", j ? ", " : "", hyq_stand_pose_rad(j));
    }
    printf("], \"max_foot_penetration_m\": %.6f}\n", st.max_foot_penetration_m);
    hyq_sim_destroy(sim);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 2 && !strcmp(argv[1], "--stand")) {
        return stand();
    }
    if (argc == 3 && !strcmp(argv[1], "--once")) {
        char *end = NULL;
        const double h = strtod(argv[2], &end);
        if (end == argv[2] || *end || !isfinite(h) || h < 0.0 || h > 0.5) {
            fprintf(stderr, "bench_sim: bad platform height for --once: '%s' (0 .. 0.5 m)\n",
                    argv[2]);
            return 2;
        }
        return once(h);
    }
    if (argc != 1) {
        fprintf(stderr, "usage: bench_sim [--once PLATFORM_HEIGHT_M | --stand]\n");
        return 2;
    }
    if (bench("sim_step flat", 0.0) || bench("sim_step platform", 0.11)) {
        return 1;
    }
    return 0;
}
