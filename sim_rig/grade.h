/* Grading of one trial from the simulator's ground truth, the one grader of hyq-sim, hyq-trial
 * and the campaigns. Call hyq_grade_init() after hyq_sim_create(), hyq_grade_update() after
 * every hyq_sim_step(), hyq_grade_event() for each controller event (the kinds of hyq_event_t;
 * hyq-sim hears them on HYQ_EVENT, hyq-trial from its loop), then hyq_grade_json().
 *
 * stepped_up: obstacle height > 0: all four feet end on the platform top (the surface each foot
 * touched last is the platform), the trunk never passed 30 deg of roll or pitch and never
 * touched the ground or the platform, and the robot did not fall. success: stepped up and
 * walked on (HYQ_GRADE_WALK_*: after the fourth foot up, once the operator's trot is back, 10 s
 * and 1 m in it at the commanded speed, no false reflex since the fourth foot up, no safe
 * state). Obstacle height 0: did not
 * fall. fell: the trunk touched anything, a hip or upper leg touched the ground, |roll| or
 * |pitch| passed 30 deg, or the robot collapsed: the trunk origin came closer than 0.35 m to
 * the terrain below it (standing: 0.596 m; folded onto the joint stops in safe mode: 0.32 m).
 *
 * Besides (the "sample" part): per leg the reflex triggers and shank contact onsets, when each
 * foot first stood on the platform top, the step length walked on the top, the lowest trunk
 * origin, a safe state; these are taken from each sample the controller acted on (the state
 * before a step), as the state it saw and its truth.
 */
#ifndef HYQ_SIM_GRADE_H
#define HYQ_SIM_GRADE_H

#include <stdint.h>
#include <stdio.h>

#include "hyq_ctl_status_t.h"
#include "sim_rig/event_grade.h"
#include "sim_rig/jw.h"
#include "sim_rig/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HYQ_GRADE_MAX_TILT_RAD       0.5235987755982988 /* 30 deg */
#define HYQ_GRADE_MIN_TRUNK_HEIGHT_M 0.35
/* A foot is "passing" the edge while its centre is within this x distance of the face. */
#define HYQ_GRADE_EDGE_WINDOW_M 0.15
/* Walk-on: a step-up succeeds only once, after its fourth foot was first on the top, the
 * operator's trot is back (no step-up gait: the negotiation walks at its own speed) and the
 * robot has walked on in it this long and this far, at the commanded speed within
 * HYQ_GRADE_SPEED_TOL (or 1 cm/s), still in that trot at the end, with no false reflex since
 * the fourth foot up. */
#define HYQ_GRADE_WALK_S    10.0
#define HYQ_GRADE_WALK_M    1.0
#define HYQ_GRADE_SPEED_TOL 0.2

typedef struct {
    hyq_sim_config_t cfg; /* the sim's, copied at init (terrain, the domain for the JSON) */
    /* Terrain, copied at init. Positions are tested in the platform's frame
     * (hyq_sim_platform_point), so a turned platform is graded as an unturned one. */
    double obstacle_height_m;
    double obstacle_x_m;
    double obstacle_half_width_m;
    double start_trunk_x_m;

    double sim_time_s;
    double trunk_x_m; /* latest */
    double max_abs_roll_rad;
    double max_abs_pitch_rad;
    double min_trunk_height_m; /* trunk origin above the terrain below it (ground or top) */
    double obstacle_length_m;
    /* Per foot: smallest distance between the foot sphere and the platform's front top edge
     * while passing it (negative: penetration); valid only if edge_passed. */
    double edge_clearance_m[HYQ_N_LEGS];
    uint8_t edge_passed[HYQ_N_LEGS];
    uint8_t last_surface[HYQ_N_LEGS]; /* HYQ_SIM_TOUCH_* of the foot's latest contact, 0 none */
    /* Where each foot centre was (world) when it first touched the platform (face or top). */
    double first_platform_contact_m[HYQ_N_LEGS][3];
    uint8_t touched_platform[HYQ_N_LEGS];

    /* Contact onsets (a period with contact after one without), per part type. */
    int shank_contacts;
    int shank_platform_contacts;
    int hip_contacts;
    int upper_leg_contacts;
    int trunk_contacts;
    uint8_t nonfoot_touched_platform; /* shank, upper leg, hip or trunk ever on the platform */
    uint8_t trunk_touched_ground;
    uint8_t trunk_touched_platform;
    uint8_t body_touched_ground; /* hip or upper leg on the ground */
    hyq_sim_contacts_t prev;
    int64_t refused_joint_cmds;

    /* Controller events (hyq_grade_event). */
    int reflex_triggers, reflex_per_leg[HYQ_N_LEGS];
    int touchdowns;
    uint8_t safe_state;
    /* The sample part, from the state before each step (pending: the one to take next). */
    hyq_sim_truth_t pending;
    hyq_sim_contacts_t pending_c;
    double roll_deg, pitch_deg; /* of the last sample taken */
    double min_trunk_z_m;       /* world z of the trunk origin */
    int shank_per_leg[HYQ_N_LEGS];
    uint8_t shank_prev[HYQ_N_LEGS];
    double up_t_s[HYQ_N_LEGS]; /* first time each foot stood on the top (-1: never) */
    double swing_start_x_m[HYQ_N_LEGS];
    uint8_t in_air[HYQ_N_LEGS];
    double top_step_sum_m;
    int top_steps;
    uint8_t sample_fell; /* the first fall: tilt past 30 deg, body contact, or fell above */
    double fell_t_s;
    evg_t evg; /* reflexes and touchdowns against the truth */
    /* walk-on (step-ups) */
    double up4_t_s;            /* when all four feet had been on the top (-1: not yet) */
    double back_t_s, back_x_m; /* then the operator's trot back (-1: not yet), trunk x */
    double walk_t_s, walk_x_m; /* the walk-on's end: its time and trunk x (-1: not yet) */
    int walk_false;            /* false reflexes since up4 */
    uint8_t walk_trot_back;    /* at the walk-on's end the gait in use was the operator's */
    hyq_ctl_status_t ctl;      /* the controller's latest status */
    uint8_t have_ctl;
} hyq_grade_t;

/* Distance between a sphere (centre c, radius r) and the segment x = edge_x, z = edge_z,
 * |y| <= half_width; negative if the segment is inside the sphere. */
double hyq_grade_sphere_edge_clearance(const double c_m[3], double r_m, double edge_x_m,
                                       double edge_z_m, double half_width_m);

void hyq_grade_init(hyq_grade_t *g, const hyq_sim_t *sim);
void hyq_grade_update(hyq_grade_t *g, const hyq_sim_t *sim);

int hyq_grade_feet_on_platform(const hyq_grade_t *g);
int hyq_grade_fell(const hyq_grade_t *g);
/* All four feet on the top (a platform) and no fall: the step-up itself. */
int hyq_grade_stepped_up(const hyq_grade_t *g);
/* The verdict: flat ground, no fall; a platform, stepped up and walked on (HYQ_GRADE_WALK_*). */
int hyq_grade_success(const hyq_grade_t *g);

/* A controller event at t_us: kind is hyq_event_t's KIND_* (REFLEX_START, TOUCHDOWN, SAFE_STATE
 * are counted; reflexes and touchdowns graded against the truth), leg -1 if none. Returns as
 * evg_event. */
int hyq_grade_event(hyq_grade_t *g, int64_t t_us, int32_t kind, int leg);
/* The controller's status of a tick (its swing phases for the impacts; the commanded and the
 * in-use gait for the walk-on). */
void hyq_grade_status(hyq_grade_t *g, const hyq_ctl_status_t *status);
/* The walk-on is complete (or, flat ground, never needed): a step-up trial may end. */
int hyq_grade_walked_on(const hyq_grade_t *g);
/* The sample time of the first fall (-1: none). */
double hyq_grade_fell_time_s(const hyq_grade_t *g);

/* The grading as members of the object w is writing, the domain's values (sim_rig/sim_opts.h,
 * by their JSON keys) among them. */
void hyq_grade_json(const hyq_grade_t *g, double wall_time_s, jw_t *w);
/* The grading alone as one JSON object on one line (newline included). 0, or -1 on a write
 * error. */
int hyq_grade_write_json(const hyq_grade_t *g, double wall_time_s, FILE *f);

#ifdef __cplusplus
}
#endif

#endif
