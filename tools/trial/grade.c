#include "tools/trial/grade.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define RAD2DEG 57.29577951308232

void grade_init(grade_t *g, const hyq_sim_config_t *sc)
{
    memset(g, 0, sizeof *g);
    g->sc = *sc;
    g->height_m = sc->obstacle_height_m;
    g->face_x_m = sc->obstacle_distance_m;
    g->length_m = sc->obstacle_length_m;
    g->min_trunk_z_m = 1e9;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        g->up_t_s[l] = -1.0;
    }
}

void grade_event(grade_t *g, const ctl_event_t *e)
{
    if (e->kind == CTL_EV_REFLEX_START) {
        g->reflex_triggers++;
        if (e->leg >= 0 && e->leg < HYQ_N_LEGS) {
            g->reflex_per_leg[e->leg]++;
        }
    } else if (e->kind == CTL_EV_TOUCHDOWN) {
        g->touchdowns++;
    } else if (e->kind == CTL_EV_SAFE_STATE) {
        g->safe_state = 1;
    }
}

/* Foot centre over the platform top (not in front of it, not below its top surface), in the
 * platform's frame (a turned platform is tested as an unturned one). */
static int on_top(const grade_t *g, const double *world)
{
    double p[3];
    hyq_sim_platform_point(&g->sc, world, p);
    return g->height_m > 0.0 && p[0] > g->face_x_m && p[0] < g->face_x_m + g->length_m &&
           p[2] > g->height_m - 0.005;
}

void grade_sample(grade_t *g, const hyq_sim_truth_t *t, const hyq_sim_contacts_t *c, double t_s,
                  int trotting)
{
    const double *q = t->trunk_quat_wxyz;
    double roll = atan2(2.0 * (q[0] * q[1] + q[2] * q[3]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
    double sp = 2.0 * (q[0] * q[2] - q[3] * q[1]);
    double pitch = asin(sp > 1.0 ? 1.0 : sp < -1.0 ? -1.0 : sp);
    g->t_s = t_s;
    g->roll_deg = roll * RAD2DEG;
    g->pitch_deg = pitch * RAD2DEG;
    if (fabs(g->roll_deg) > g->max_abs_roll_deg) {
        g->max_abs_roll_deg = fabs(g->roll_deg);
    }
    if (fabs(g->pitch_deg) > g->max_abs_pitch_deg) {
        g->max_abs_pitch_deg = fabs(g->pitch_deg);
    }
    if (t->trunk_pos_m[2] < g->min_trunk_z_m) {
        g->min_trunk_z_m = t->trunk_pos_m[2];
    }
    if (c->trunk || t->body_contact) {
        g->body_contact = 1;
    }
    if (!g->fell && (fabs(g->roll_deg) > 30.0 || fabs(g->pitch_deg) > 30.0 || g->body_contact)) {
        g->fell = 1;
        g->fell_t_s = t_s;
    }
    if (trotting && !g->have_start) {
        g->have_start = 1;
        g->start_x_m = t->trunk_pos_m[0];
    }
    g->end_x_m = t->trunk_pos_m[0];
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const double *p = &t->foot_pos_m[3 * l];
        double pp[3]; /* in the platform's frame: x along the approach */
        hyq_sim_platform_point(&g->sc, p, pp);
        int shank = c->shank[l] != 0;
        if (shank && !g->shank_prev[l]) {
            g->shank_contacts++;
            g->shank_per_leg[l]++;
        }
        g->shank_prev[l] = shank;
        int touching = c->foot[l] != 0;
        if (touching && on_top(g, p) && g->up_t_s[l] < 0.0) {
            g->up_t_s[l] = t_s;
        }
        if (!touching && !g->in_air[l]) {
            g->in_air[l] = 1;
            g->swing_start_x[l] = pp[0];
        } else if (touching && g->in_air[l]) {
            g->in_air[l] = 0;
            /* a step that starts and ends well on the top: walking on the platform */
            if (on_top(g, p) && g->swing_start_x[l] > g->face_x_m + 0.05) {
                g->top_step_sum_m += pp[0] - g->swing_start_x[l];
                g->top_steps++;
            }
        }
    }
}

void grade_finish(grade_t *g, const hyq_sim_truth_t *t, const hyq_sim_contacts_t *c)
{
    (void)c;
    g->feet_on_platform = 0;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (on_top(g, &t->foot_pos_m[3 * l])) {
            g->feet_on_platform++;
        }
    }
    int up = g->height_m > 0.0 ? g->feet_on_platform == 4 : 1;
    g->success = up && !g->fell && !g->safe_state;
}

int grade_json(const grade_t *g, char *buf, size_t n)
{
    /* Only what the sim rig's grading does not already say (no duplicate keys). */
    return snprintf(buf, n,
                    "\"reflex_per_leg\": [%d, %d, %d, %d], \"shank_per_leg\": [%d, %d, %d, %d], "
                    "\"safe_state\": %s, \"min_trunk_z_m\": %.4f, "
                    "\"up_time_s\": [%.3f, %.3f, %.3f, %.3f], \"platform_steps\": %d, "
                    "\"platform_step_length_m\": %.4f, \"touchdowns\": %d",
                    g->reflex_per_leg[0], g->reflex_per_leg[1], g->reflex_per_leg[2],
                    g->reflex_per_leg[3], g->shank_per_leg[0], g->shank_per_leg[1],
                    g->shank_per_leg[2], g->shank_per_leg[3], g->safe_state ? "true" : "false",
                    g->min_trunk_z_m, g->up_t_s[0], g->up_t_s[1], g->up_t_s[2], g->up_t_s[3],
                    g->top_steps, g->top_steps ? g->top_step_sum_m / g->top_steps : 0.0,
                    g->touchdowns);
}
