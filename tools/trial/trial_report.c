/* hyq-trial's report: the trace CSV for the Fig. 4 script and the JSON line (the grader's
 * members, then the trial's own, through one writer). */
#include <inttypes.h>
#include <stdio.h>

#include "sim_rig/jw.h"
#include "tools/trial/trial.h"

void trial_trace_header(FILE *f)
{
    fprintf(f, "t_s,state");
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const char *n = hyq_leg_name(l);
        fprintf(f,
                ",%s_ref_x,%s_ref_z,%s_meas_x,%s_meas_z,%s_rfx_x,%s_rfx_z,%s_rfx,%s_swing,"
                "%s_td,%s_alpha,%s_world_x,%s_world_z,%s_fz",
                n, n, n, n, n, n, n, n, n, n, n, n, n);
    }
    fprintf(f, ",trunk_x,trunk_z,pitch_deg,roll_deg\n");
}

void trial_trace_row(FILE *f, const hyq_state_t *s, const ctl_status_t *st,
                     const hyq_sim_truth_t *truth, const hyq_grade_t *g)
{
    fprintf(f, "%.4f,%d", (double)s->t_us * 1e-6, st->ctl_state);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        fprintf(f, ",%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%d,%d,%.4f,%.5f,%.5f,%.1f",
                st->foot_ref_m[3 * l], st->foot_ref_m[3 * l + 2], st->foot_meas_m[3 * l],
                st->foot_meas_m[3 * l + 2], st->reflex_offset_m[3 * l],
                st->reflex_offset_m[3 * l + 2], st->reflex_active[l], st->swing[l],
                st->touchdown[l], st->alpha_rad[l], truth->foot_pos_m[3 * l],
                truth->foot_pos_m[3 * l + 2], truth->foot_force_n[3 * l + 2]);
    }
    fprintf(f, ",%.5f,%.5f,%.3f,%.3f\n", truth->trunk_pos_m[0], truth->trunk_pos_m[2], g->pitch_deg,
            g->roll_deg);
}

int trial_report(const trial_setup_t *t, const trial_result_t *r, FILE *f)
{
    const trial_opts_t *o = &t->o;
    const ctl_config_t *cfg = &t->cfg;
    if (!o->quiet) {
        fprintf(f,
                "lockstep errors %" PRId64 ", hal: read %" PRId64 " malformed %" PRId64
                " refused %" PRId64 ", sim refused joint cmds %" PRId64 "\n",
                r->lockstep_errors, r->hal_read, r->hal_malformed, r->hal_refused,
                r->sim_refused_joint_cmds);
    }
    char buf[16384];
    jw_t w;
    jw_begin(&w, buf, sizeof buf);
    hyq_grade_json(&r->grade, r->wall_s, &w);
    jw_uint(&w, "seed", o->seed);
    jw_num(&w, "obstacle_distance_m", "%.4f", o->obstacle_distance_m);
    jw_num(&w, "step_height_m", "%.4f", cfg->step_height_m);
    jw_num(&w, "step_length_m", "%.4f", cfg->step_length_m);
    jw_num(&w, "speed_m_s", "%.4f", cfg->speed_m_s);
    jw_num(&w, "frequency_hz", "%.3f", cfg->frequency_hz);
    jw_int(&w, "reflex", cfg->reflex_enable);
    jw_int(&w, "adapt", cfg->adapt_enable);
    jw_num(&w, "obstacle_length_m", "%.3f", t->sc.obstacle_length_m);
    jw_num(&w, "obstacle_width_m", "%.3f", t->sc.obstacle_width_m);
    jw_int(&w, "lockstep_errors", r->lockstep_errors);
    jw_str(&w, "transport", t->use_lcm ? "lcm" : "mem");
    if (o->stop_settled_s > 0.0) { /* only with the option */
        jw_num(&w, "stop_settled_s", "%.3f", o->stop_settled_s);
        jw_bool(&w, "stopped_settled", r->stopped_settled);
    }
    if (jw_end(&w) != 0) {
        fprintf(stderr, "hyq-trial: grading output failed\n");
        return -1;
    }
    return fprintf(f, "%s\n", buf) < 0 ? -1 : 0;
}
