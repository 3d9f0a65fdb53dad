/* event_grade: reflexes and touchdowns against the truth. See event_grade.h. */
#include "sim_rig/event_grade.h"

#include <math.h>
#include <string.h>

#include "hyq_event_t.h"

#define EVG_PI_2 1.5707963267948966

void evg_init(evg_t *e)
{
    memset(e, 0, sizeof *e);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        e->foot_start_us[l] = e->foot_last_us[l] = e->face_last_us[l] = -1;
        e->ground_last_us[l] = e->swing_start_us[l] = e->wall_last_us[l] = -1;
        e->wall_start_us[l] = -1;
        e->pending_us[l] = -1;
        e->last_trigger_us[l] = -1;
    }
}

static void add(evg_item_t *list, int *n, int64_t t_us, int leg, int ok)
{
    if (*n < EVG_LIST) {
        list[*n] = (evg_item_t){t_us, (int8_t)leg, (int8_t)ok};
        (*n)++;
    }
}

static void resolve(evg_t *e, int leg, int answered)
{
    if (!answered && (e->pending_peak_n[leg] < EVG_IMPACT_N ||
                      e->pending_last_us[leg] - e->pending_us[leg] < EVG_TAP_US)) {
        e->grazes++;
        e->pending_us[leg] = -1;
        return;
    }
    e->impacts++;
    e->impacts_missed += !answered;
    add(e->impact, &e->n_impact, e->pending_us[leg], leg, answered);
    e->pending_us[leg] = -1;
}

/* Opens the impact of leg l at t (a contact on the face itself, classified now). */
static void open_impact(evg_t *e, int l, int64_t t_us, double f_n)
{
    e->pending_us[l] = t_us;
    e->pending_last_us[l] = t_us;
    e->pending_peak_n[l] = f_n;
    int answered_before = e->last_trigger_us[l] >= 0 &&
                          e->last_trigger_us[l] >= e->swing_start_us[l] &&
                          e->last_trigger_us[l] >= e->wall_start_us[l];
    if (e->rfx_active[l] || answered_before) {
        resolve(e, l, 1); /* the running reflex, or one this swing fired on this contact */
    }
}

/* A sample of foot l on the face itself. A contact is classified once, at the first sample where
 * the foot is in a swing before its apex: at its start (an onset in the swing) or later (a foot
 * that was against the face when its swing began and slides up it). */
static void wall_sample(evg_t *e, int l, int64_t t_us, double z_m, double f_n)
{
    if (e->wall_last_us[l] < 0 || t_us - e->wall_last_us[l] > EVG_GAP_US) {
        e->wall_start_us[l] = t_us;
        e->wall_classified[l] = 0;
    }
    int onset = e->wall_start_us[l] == t_us;
    e->wall_last_us[l] = t_us;
    /* an impact where the paper's reflex may answer it: a swing before its apex */
    int before_apex = e->have_truth && e->swing[l] && e->alpha_rad[l] > EVG_PI_2;
    if (!before_apex || e->wall_classified[l]) {
        return;
    }
    int low = z_m - e->stood_z_m[l] < EVG_RISE_M;
    double rate = e->alpha_rate_rad_s[l];
    int late = rate > 0.0 && (e->alpha_rad[l] - EVG_PI_2) / rate < EVG_LEAD_US * 1e-6;
    if (low) {
        e->brushes += onset; /* beside where it stood; it may still slide up (then an impact too) */
        return;
    }
    e->wall_classified[l] = 1;
    if (late) {
        e->apex_contacts++;
    } else if (e->pending_us[l] < 0) {
        e->slides += !onset;
        open_impact(e, l, t_us, f_n);
    }
}

void evg_truth(evg_t *e, int64_t t_us, const int8_t foot[HYQ_N_LEGS], const int8_t face[HYQ_N_LEGS],
               const int8_t wall[HYQ_N_LEGS], const double foot_z_m[HYQ_N_LEGS],
               const double foot_f_n[HYQ_N_LEGS])
{
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (e->pending_us[l] >= 0 && wall[l] && foot_f_n[l] > EVG_LOADED_N) {
            e->pending_last_us[l] = t_us; /* a contact that bears: ODE's touching at 0 N is not */
            if (foot_f_n[l] > e->pending_peak_n[l]) {
                e->pending_peak_n[l] = foot_f_n[l];
            }
        }
        if (e->pending_us[l] >= 0 && t_us > e->pending_us[l] + EVG_WINDOW_US) {
            resolve(e, l, 0);
        }
        if (foot[l] && !face[l]) {
            e->stood_z_m[l] = foot_z_m[l];
        }
        if (foot[l]) {
            e->foot_last_us[l] = t_us;
        }
        if (foot[l] && !face[l]) {
            if (e->ground_last_us[l] < 0 || t_us - e->ground_last_us[l] > EVG_GAP_US) {
                e->foot_start_us[l] = t_us;
            }
            e->ground_last_us[l] = t_us;
        }
        if (face[l]) {
            e->face_last_us[l] = t_us;
        }
        if (wall[l]) {
            wall_sample(e, l, t_us, foot_z_m[l], foot_f_n[l]);
        }
    }
    e->t_us = t_us;
    e->have_truth = 1;
}

void evg_status(evg_t *e, int64_t t_us, const int8_t swing[HYQ_N_LEGS],
                const double alpha_rad[HYQ_N_LEGS], const int8_t reflex_active[HYQ_N_LEGS])
{
    double dt_s =
        e->status_us > 0 && t_us > e->status_us ? (double)(t_us - e->status_us) * 1e-6 : 0.0;
    e->status_us = t_us;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (swing[l] && !e->swing[l]) {
            e->swing_start_us[l] = t_us;
        }
        e->alpha_rate_rad_s[l] =
            dt_s > 0.0 && swing[l] ? (e->alpha_rad[l] - alpha_rad[l]) / dt_s : 0.0;
        e->swing[l] = swing[l] != 0;
        e->alpha_rad[l] = alpha_rad[l];
        e->rfx_active[l] = reflex_active[l] != 0;
    }
}

int evg_event(evg_t *e, int64_t t_us, int32_t kind, int leg)
{
    if (leg < 0 || leg >= HYQ_N_LEGS) {
        return -1;
    }
    if (kind == HYQ_EVENT_T_KIND_REFLEX_START) {
        int ok = e->face_last_us[leg] >= 0 && e->face_last_us[leg] >= t_us - EVG_WINDOW_US;
        e->triggers++;
        e->triggers_true += ok;
        e->triggers_false += !ok;
        add(e->trig, &e->n_trig, t_us, leg, ok);
        e->last_trigger_us[leg] = t_us;
        if (e->pending_us[leg] >= 0 && t_us >= e->pending_us[leg]) {
            resolve(e, leg, 1);
        }
        return ok;
    }
    if (kind == HYQ_EVENT_T_KIND_TOUCHDOWN) {
        int ok = e->foot_last_us[leg] >= 0 && e->foot_last_us[leg] >= t_us - EVG_GAP_US;
        e->touchdowns++;
        if (!ok) {
            e->touchdowns_false++;
            return 0;
        }
        int ground = e->ground_last_us[leg] >= t_us - EVG_GAP_US && e->ground_last_us[leg] >= 0;
        if (!ground || e->foot_start_us[leg] < e->swing_start_us[leg]) {
            e->touchdowns_dragged++; /* still on what it stood on, or against a face only */
            return 1;
        }
        int64_t ms = (t_us - e->foot_start_us[leg]) / 1000;
        ms = ms < 0 ? 0 : ms >= EVG_HIST_MS ? EVG_HIST_MS - 1 : ms;
        e->td_latency_hist[ms]++;
        return 1;
    }
    return -1;
}

void evg_finish(evg_t *e)
{
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (e->pending_us[l] >= 0) {
            resolve(e, l, 0);
        }
    }
}

double evg_td_latency_ms(const evg_t *e, double q)
{
    int n = 0;
    for (int i = 0; i < EVG_HIST_MS; i++) {
        n += e->td_latency_hist[i];
    }
    if (n == 0) {
        return NAN;
    }
    double need = q * n, cum = 0.0;
    for (int i = 0; i < EVG_HIST_MS; i++) {
        cum += e->td_latency_hist[i];
        if (cum >= need && e->td_latency_hist[i] > 0) {
            return i;
        }
    }
    return EVG_HIST_MS - 1;
}

static void items(jw_t *w, const char *key, const evg_item_t *list, int n, const char *ok_key)
{
    jw_arr(w, key);
    for (int i = 0; i < n; i++) {
        jw_obj(w, NULL);
        jw_num(w, "t_s", "%.3f", (double)list[i].t_us * 1e-6);
        jw_str(w, "leg", hyq_leg_name(list[i].leg));
        jw_bool(w, ok_key, list[i].ok);
        jw_obj_end(w);
    }
    jw_arr_end(w);
}

void evg_json(const evg_t *e, jw_t *w)
{
    jw_int(w, "reflex_true", e->triggers_true);
    jw_int(w, "reflex_false", e->triggers_false);
    jw_int(w, "impacts", e->impacts);
    jw_int(w, "impacts_missed", e->impacts_missed);
    jw_int(w, "face_brushes", e->brushes);
    jw_int(w, "face_grazes", e->grazes);
    jw_int(w, "face_slides", e->slides);
    jw_int(w, "apex_contacts", e->apex_contacts);
    jw_int(w, "touchdowns_false", e->touchdowns_false);
    jw_int(w, "touchdowns_dragged", e->touchdowns_dragged);
    jw_num(w, "touchdown_latency_median_ms", "%.0f", evg_td_latency_ms(e, 0.5));
    jw_num(w, "touchdown_latency_p95_ms", "%.0f", evg_td_latency_ms(e, 0.95));
    /* the histogram as [ms, count] pairs, for a campaign's own percentiles */
    jw_arr(w, "touchdown_latency_ms_hist");
    for (int i = 0; i < EVG_HIST_MS; i++) {
        if (e->td_latency_hist[i]) {
            jw_arr(w, NULL);
            jw_int(w, NULL, i);
            jw_int(w, NULL, e->td_latency_hist[i]);
            jw_arr_end(w);
        }
    }
    jw_arr_end(w);
    items(w, "reflex_list", e->trig, e->n_trig, "true");
    items(w, "impact_list", e->impact, e->n_impact, "answered");
}
