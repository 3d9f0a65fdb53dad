/* hyq-trial's parts: the options (trial_opts.c), the run (trial_run.c), the report (the JSON
 * line and the trace, trial_report.c); hyq_trial.c joins them. */
#ifndef TRIAL_H
#define TRIAL_H

#include <stdint.h>
#include <stdio.h>

#include "firmware/ctl.h"
#include "sim_rig/grade.h"
#include "sim_rig/sim.h"

typedef struct {
    double obstacle_height_m;
    double obstacle_distance_m;
    double obstacle_length_m;
    double duration_s;     /* NAN: long enough for all four feet at the speed asked */
    double settle_s;       /* idle (stand) time before the trot starts */
    double stop_settled_s; /* NAN: run the whole duration */
    double jitter_m;
    uint64_t seed;
    const char *log_path;
    const char *trace_path;
    const char *config_path;
    int print_config;
    int quiet;
    const char *transport; /* "lcm", "mem"; NULL: lcm with --log, else mem */
    /* gait overrides (NAN: keep the config's) */
    double step_height_m, step_length_m, speed_m_s, frequency_hz;
    int reflex, adapt; /* -1: keep */
} trial_opts_t;

/* What a trial is run with: the options, the controller's config, the sim's, the duration. */
typedef struct {
    trial_opts_t o;
    ctl_config_t cfg;
    hyq_sim_config_t sc;
    double duration_s;
    int use_lcm; /* state and command over memq:// LCM (else the HAL mem backend) */
} trial_setup_t;

/* What the run measured, for the report. */
typedef struct {
    hyq_grade_t grade;
    int64_t lockstep_errors;
    int64_t hal_read, hal_malformed, hal_refused; /* -1: not counted */
    int64_t sim_refused_joint_cmds;
    int stopped_settled;
    int start_refused; /* the controller refused the start (the exit status is then 1) */
    double wall_s;
} trial_result_t;

/* Options and configs from argv (version: for --version). 1: run it; 0: exit with *status (0 after
 * help, the option list, the version or --print-config; 2 after a bad option or config, said on
 * stderr). */
int trial_setup(int argc, char **argv, const char *version, trial_setup_t *t, int *status);

/* The trial. 0 ran (success or not), 1 it could not run, 2 a file could not be written. */
int trial_run(const trial_setup_t *t, trial_result_t *r);

/* The trace CSV (Fig. 4 script): header, and one row for the tick that answered state s. */
void trial_trace_header(FILE *f);
void trial_trace_row(FILE *f, const hyq_state_t *s, const ctl_status_t *st,
                     const hyq_sim_truth_t *truth, const hyq_grade_t *g);
/* The last stdout line: one JSON object. 0, or -1 if it could not be written. */
int trial_report(const trial_setup_t *t, const trial_result_t *r, FILE *f);

#endif
