/* event_grade: the controller's reflexes and touchdowns graded against the simulator's truth
 * (docs/grading.md). Fed with what the truth channel carries (per foot: any contact, a contact on
 * a face or an edge), the controller's status (swing, phase alpha, reflex running) and its
 * events, in time order; no simulator needed, so a log is graded the same way as a live run.
 *
 *   trigger   a REFLEX_START of leg l at t: true if foot l touched a face or an edge at a sample
 *             in [t - EVG_WINDOW_US, t], else false.
 *   impact    a contact of foot l on a face itself (the wall flag: the normal within 17 deg of
 *             horizontal, the foot's centre no higher than the edge; gaps under EVG_GAP_US
 *             joined), taken at its first sample where the controller has l in swing before the
 *             apex (alpha > 90 deg, where the paper's reflex may fire) with the foot centre at
 *             least EVG_RISE_M above where it last stood: the contact's start, or later for a
 *             foot that was against the face when its swing began, or brushed it low, and
 *             slides up it (a slide, counted among the impacts and on its own). Answered if l's
 * reflex was running then or starts within EVG_WINDOW_US after; else missed. Lower, the foot
 * brushes a face it stood beside as it lifts off: counted as a brush, not an impact (it is not in
 * the way of the swing); a contact that no reflex answered and whose force stayed under
 * EVG_IMPACT_N, or that lasted less than EVG_TAP_US of the window, is a graze (the foot slides past
 *             or taps an edge on its way over: it is not held), not an impact either;
 *             nor is one that starts less than EVG_LEAD_US before the controller's apex (at
 *             the phase rate of its last ticks): it cannot be sensed and answered before the
 *             CPG turns down (an apex contact: the foot lands on the edge).
 *   touchdown a TOUCHDOWN of leg l at t: its latency is t minus the start of foot l's contact
 *             with ground to stand on (not a face or an edge; gaps shorter than EVG_GAP_US
 *             joined); false if foot l touched nothing in [t - EVG_GAP_US, t]; dragged if that
 *             contact began before the swing did (the foot never left the ground: no landing to
 *             time; counted, not in the latency).
 * Counts are exact; the lists keep the first EVG_LIST entries. Pure C, no allocation. */
#ifndef SIM_EVENT_GRADE_H
#define SIM_EVENT_GRADE_H

#include <stdint.h>

#include "robot/hyq_model.h"
#include "sim_rig/jw.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EVG_WINDOW_US 60000 /* a trigger's look-back; an impact's answer time */
#define EVG_GAP_US    10000 /* contacts closer than this are one */
#define EVG_RISE_M    0.02  /* an impact's foot above where it stood */
#define EVG_IMPACT_N  30.0  /* an unanswered face contact weaker than this is a graze */
#define EVG_TAP_US    5000  /* ... or shorter than this (samples bearing EVG_LOADED_N) */
#define EVG_LOADED_N  5.0
#define EVG_LEAD_US   10000 /* an impact starts at least this before the apex */
enum { EVG_LIST = 64, EVG_HIST_MS = 256 };

typedef struct {
    int64_t t_us;
    int8_t leg;
    int8_t ok; /* trigger: true; impact: answered */
} evg_item_t;

typedef struct {
    int64_t t_us; /* the latest truth sample */
    int have_truth;
    int64_t foot_start_us[HYQ_N_LEGS];   /* the current ground contact's start (-1: none) */
    int64_t swing_start_us[HYQ_N_LEGS];  /* the controller's latest lift-off */
    int64_t foot_last_us[HYQ_N_LEGS];    /* the latest sample with a contact (-1: none) */
    int64_t ground_last_us[HYQ_N_LEGS];  /* ... with ground to stand on, not a face (-1: none) */
    int64_t face_last_us[HYQ_N_LEGS];    /* the latest sample on a face or an edge (-1: none) */
    int64_t wall_last_us[HYQ_N_LEGS];    /* the latest sample on the face itself (-1: none) */
    int64_t wall_start_us[HYQ_N_LEGS];   /* ... the start of that contact */
    uint8_t wall_classified[HYQ_N_LEGS]; /* that contact was an impact or an apex contact */
    double stood_z_m[HYQ_N_LEGS];        /* foot centre height at its latest ground contact */
    /* the controller's latest status */
    uint8_t swing[HYQ_N_LEGS], rfx_active[HYQ_N_LEGS];
    double alpha_rad[HYQ_N_LEGS];
    double alpha_rate_rad_s[HYQ_N_LEGS]; /* -d alpha / dt over the last tick (swing: > 0) */
    int64_t status_us;
    /* impacts waiting for their answer */
    int64_t pending_us[HYQ_N_LEGS]; /* -1: none */
    double pending_peak_n[HYQ_N_LEGS];
    int64_t pending_last_us[HYQ_N_LEGS];
    int64_t last_trigger_us[HYQ_N_LEGS];
    /* results */
    int triggers, triggers_true, triggers_false;
    int impacts, impacts_missed, brushes, grazes, apex_contacts;
    int slides; /* impacts opened on a contact that began before the swing before the apex */
    int touchdowns, touchdowns_false, touchdowns_dragged;
    int td_latency_hist[EVG_HIST_MS]; /* 1 ms bins; the last bin takes everything beyond */
    int n_trig, n_impact;
    evg_item_t trig[EVG_LIST];
    evg_item_t impact[EVG_LIST];
} evg_t;

void evg_init(evg_t *e);
/* One truth sample: per foot, a contact, a contact on a face or an edge, on the face itself, the
 * centre's height, the contact force's magnitude. */
void evg_truth(evg_t *e, int64_t t_us, const int8_t foot[HYQ_N_LEGS], const int8_t face[HYQ_N_LEGS],
               const int8_t wall[HYQ_N_LEGS], const double foot_z_m[HYQ_N_LEGS],
               const double foot_f_n[HYQ_N_LEGS]);
/* The controller's status of a tick. */
void evg_status(evg_t *e, int64_t t_us, const int8_t swing[HYQ_N_LEGS],
                const double alpha_rad[HYQ_N_LEGS], const int8_t reflex_active[HYQ_N_LEGS]);
/* A controller event (hyq_event_t KIND_*; only REFLEX_START and TOUCHDOWN are graded). Returns
 * 1 for a true trigger or a touchdown with contact, 0 for a false one, -1 otherwise. */
int evg_event(evg_t *e, int64_t t_us, int32_t kind, int leg);
/* The end of the run: impacts still waiting are missed. */
void evg_finish(evg_t *e);
/* Touchdown latency percentile (0..1) in ms, NAN if none. */
double evg_td_latency_ms(const evg_t *e, double q);
/* As members of the object w is writing. */
void evg_json(const evg_t *e, jw_t *w);

#ifdef __cplusplus
}
#endif

#endif
