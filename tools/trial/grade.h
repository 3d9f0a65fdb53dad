/* grade: extra measurements of a closed-loop trial beyond the sim rig's grading (which decides
 * success): reflex triggers per leg (controller events), shank contacts per leg, when each foot
 * first stood on the platform top, and the step length walked on the platform (foot advance
 * between a lift-off and the next landing, both on the top, from ground truth). */
#ifndef TRIAL_GRADE_H
#define TRIAL_GRADE_H

#include <stddef.h>

#include "firmware/ctl.h"
#include "hyq_sim_truth_t.h"
#include "sim_rig/sim.h"

typedef struct {
    hyq_sim_config_t sc; /* the sim's config: the platform, its yaw */
    double height_m, face_x_m, length_m;
    double roll_deg, pitch_deg; /* last sample */
    double max_abs_roll_deg, max_abs_pitch_deg;
    double start_x_m, end_x_m, min_trunk_z_m;
    int have_start;
    int fell;
    double fell_t_s;
    int body_contact;
    int feet_on_platform;
    int success;
    int reflex_triggers, reflex_per_leg[HYQ_N_LEGS];
    int shank_contacts, shank_per_leg[HYQ_N_LEGS];
    int shank_prev[HYQ_N_LEGS];
    int touchdowns;
    int safe_state;
    /* first time each foot is on the platform top (-1: never) */
    double up_t_s[HYQ_N_LEGS];
    /* step length on the platform: mean foot advance per swing for feet on the top */
    double swing_start_x[HYQ_N_LEGS];
    int in_air[HYQ_N_LEGS];
    double top_step_sum_m;
    int top_steps;
    double t_s;
} grade_t;

void grade_init(grade_t *g, const hyq_sim_config_t *sc);
void grade_event(grade_t *g, const ctl_event_t *e);
/* Once per control period. trotting: the gait was started (the distance counts from then). */
void grade_sample(grade_t *g, const hyq_sim_truth_t *truth, const hyq_sim_contacts_t *c, double t_s,
                  int trotting);
void grade_finish(grade_t *g, const hyq_sim_truth_t *truth, const hyq_sim_contacts_t *c);
/* JSON members (no braces) with what the sim rig's grading (sim_rig/grade.h) does not say. */
int grade_json(const grade_t *g, char *buf, size_t n);

#endif
