/* Grading of one trial from the simulator's ground truth (used by hyq-sim and by the
 * closed-loop trial program). Call hyq_grade_init() after hyq_sim_create(), then
 * hyq_grade_update() after every hyq_sim_step(), then hyq_grade_write_json().
 *
 * success: obstacle height > 0: all four feet end on the platform top (the surface each foot
 * touched last is the platform), the trunk never passed 30 deg of roll or pitch and never
 * touched the ground or the platform, and the robot did not fall. Obstacle height 0: did not
 * fall. fell: the trunk touched anything, a hip or upper leg touched the ground, |roll| or
 * |pitch| passed 30 deg, or the robot collapsed: the trunk origin came closer than 0.35 m to
 * the terrain below it (standing: 0.596 m; folded onto the joint stops in safe mode: 0.32 m).
 */
#ifndef HYQ_SIM_GRADE_H
#define HYQ_SIM_GRADE_H

#include <stdint.h>
#include <stdio.h>

#include "sim_rig/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HYQ_GRADE_MAX_TILT_RAD       0.5235987755982988 /* 30 deg */
#define HYQ_GRADE_MIN_TRUNK_HEIGHT_M 0.35
/* A foot is "passing" the edge while its centre is within this x distance of the face. */
#define HYQ_GRADE_EDGE_WINDOW_M 0.15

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
} hyq_grade_t;

/* Distance between a sphere (centre c, radius r) and the segment x = edge_x, z = edge_z,
 * |y| <= half_width; negative if the segment is inside the sphere. */
double hyq_grade_sphere_edge_clearance(const double c_m[3], double r_m, double edge_x_m,
                                       double edge_z_m, double half_width_m);

void hyq_grade_init(hyq_grade_t *g, const hyq_sim_t *sim);
void hyq_grade_update(hyq_grade_t *g, const hyq_sim_t *sim);

int hyq_grade_feet_on_platform(const hyq_grade_t *g);
int hyq_grade_fell(const hyq_grade_t *g);
int hyq_grade_success(const hyq_grade_t *g);

/* One JSON object on one line (newline included), the domain's values (sim_rig/sim_opts.h,
 * by their JSON keys) among them. Returns 0, or -1 on a write error. */
int hyq_grade_write_json(const hyq_grade_t *g, int reflex_triggers, double wall_time_s, FILE *f);

#ifdef __cplusplus
}
#endif

#endif
