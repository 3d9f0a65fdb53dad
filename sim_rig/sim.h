/* HyQ simulation rig: ODE model of the robot, its valves and sensors, and the terrain.
 *
 * C API over a C++ implementation (sim_rig/sim.cc). The controller side of the rig is exactly
 * robot/hyq_io.h: hyq_sim_step() takes a hyq_cmd_t for one control period, and
 * hyq_sim_get_state() gives the hyq_state_t the controller may see. Ground truth (for
 * monitoring and grading only) comes from hyq_sim_get_truth() and hyq_sim_get_contacts().
 * Same config (seed included) and same commands give bit-identical results.
 */
#ifndef HYQ_SIM_H
#define HYQ_SIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" { /* robot/hyq_model.h has no C++ guards of its own */
#endif

#include "robot/hyq_io.h"
#include "hyq_sim_truth_t.h"

typedef struct hyq_sim hyq_sim_t;

/* The payload's box (trunk axes), for its inertia. */
#define HYQ_SIM_PAYLOAD_BOX_X_M 0.3
#define HYQ_SIM_PAYLOAD_BOX_Y_M 0.3
#define HYQ_SIM_PAYLOAD_BOX_Z_M 0.15

/* The platform's height: the one range (hyq-sim's and hyq-trial's --obstacle-height, the
 * config check), [0, HYQ_SIM_OBSTACLE_HEIGHT_MAX_M]; 0 is flat ground. */
#define HYQ_SIM_OBSTACLE_HEIGHT_MAX_M 0.5

/* ODE settings (docs/performance.md compares them on speed and the fidelity checks). */
enum { HYQ_SIM_SOLVER_STEP = 0, HYQ_SIM_SOLVER_QUICKSTEP = 1 };
enum { HYQ_SIM_SPACE_SIMPLE = 0, HYQ_SIM_SPACE_HASH = 1, HYQ_SIM_SPACE_QUADTREE = 2 };

typedef struct {
    /* Timing. Physics runs dWorldStep at control_period_s / physics_substeps; the valve model
     * (PD law and torque lag) is evaluated at the physics rate. */
    double control_period_s; /* 0.001 */
    int physics_substeps;    /* 1 */

    /* Terrain: ground plane z = 0 and, if obstacle_height_m > 0, a platform box whose front
     * face is at world x = obstacle_distance_m, centred on y = 0. */
    double obstacle_height_m;   /* 0 = flat ground only */
    double obstacle_distance_m; /* world x of the front face */
    double obstacle_width_m;    /* along y */
    double obstacle_length_m;   /* along x */
    /* The platform turned about the vertical through (obstacle_distance_m, 0), where the
     * trunk's straight path meets the face; positive counter-clockwise seen from above. */
    double obstacle_yaw_deg; /* 0 */
    double friction_mu;      /* Coulomb, every contact */

    /* Contact as a spring-damper through soft ERP/CFM, per contact point. */
    double contact_stiffness_n_m;
    double contact_damping_n_s_m;

    /* Valves: torque = first-order lag of the commanded torque, saturated. */
    double valve_time_constant_s;  /* 0.005 (about 30 Hz torque bandwidth) */
    double torque_limit_nm;        /* 150 (URDF effort limit) */
    double safe_damping_nm_s_rad;  /* MODE_SAFE: tau = -safe_damping * qd */
    double joint_viscous_nm_s_rad; /* URDF <dynamics damping>, always acting, not measured */

    /* Payload: a rigid box (HYQ_SIM_PAYLOAD_BOX_*) of payload_kg fixed to the trunk, its centre
     * at payload_{x,y,z}_m from the trunk's URDF COM in trunk axes: mass and inertia only, no
     * collision shape. The IMU stays at the URDF COM. */
    double payload_kg; /* 0 */
    double payload_x_m;
    double payload_y_m;
    double payload_z_m;

    /* Start: standing pose, feet on the ground, trunk origin at (start_x_m, 0, h_stand +
     * start_drop_m). start_x_jitter_m > 0 adds a seeded uniform offset in [0, jitter). */
    double start_x_m;
    double start_x_jitter_m;
    double start_drop_m;

    /* Sensor noise, standard deviations (0 = exact), each times noise_scale. Seeded by seed. */
    uint64_t seed;
    double noise_scale; /* 1 */
    double noise_q_rad;
    double noise_qd_rad_s;
    double noise_tau_nm;
    double noise_imu_angle_rad; /* small-angle rotation noise on the orientation */
    double noise_gyro_rad_s;
    double noise_acc_m_s2;

    /* ODE: the solver (dWorldStep, exact; or dWorldQuickStep, iterative: its iteration count
     * and successive over-relaxation factor), the collision space type of the robot and the
     * terrain, and the contact points kept per geom pair. */
    int ode_solver;            /* HYQ_SIM_SOLVER_STEP */
    int quickstep_iterations;  /* 20 (ODE's default), 1..1000 */
    double quickstep_sor;      /* 1.3 (ODE's default), (0, 2) */
    int ode_space;             /* HYQ_SIM_SPACE_SIMPLE */
    int max_contacts_per_pair; /* 4, 1..4 */
} hyq_sim_config_t;

/* Contact bits per body part: what it touches this control period. */
enum { HYQ_SIM_TOUCH_GROUND = 1, HYQ_SIM_TOUCH_PLATFORM = 2 };

/* A foot contact whose surface normal (out of the terrain) is this far from vertical, z below
 * it, is on a face or an edge (a step's riser or corner, a bar), not on ground to stand on; below
 * HYQ_SIM_WALL_NORMAL_Z it is on the face itself, the foot's centre no higher than the edge
 * (an impact in the way of the swing, not a foot on the corner). */
#define HYQ_SIM_FACE_NORMAL_Z 0.7
#define HYQ_SIM_WALL_NORMAL_Z 0.3

typedef struct {
    uint8_t foot[HYQ_N_LEGS];
    uint8_t foot_face[HYQ_N_LEGS]; /* 1: a contact point of the foot is on a face or an edge */
    uint8_t foot_wall[HYQ_N_LEGS]; /* 1: ... on the face itself (HYQ_SIM_WALL_NORMAL_Z) */
    uint8_t shank[HYQ_N_LEGS];     /* lower leg except the foot sphere */
    uint8_t upper_leg[HYQ_N_LEGS];
    uint8_t hip[HYQ_N_LEGS];
    uint8_t trunk;
} hyq_sim_contacts_t;

typedef struct {
    double sim_time_s;
    int64_t steps;              /* control periods done */
    int64_t refused_joint_cmds; /* joint commands refused (went to safe), total */
    double total_mass_kg;
    double contact_fz_sum_n;       /* vertical contact force on the robot, last period */
    double foot_penetration_m;     /* deepest foot contact, last period */
    double max_foot_penetration_m; /* deepest foot contact since creation */
    double start_x_m;              /* trunk origin x at the start, jitter included */
    double stand_height_m;         /* trunk origin height of the standing start pose */
} hyq_sim_stats_t;

/* Defaults (documented in sim_rig/README.md). */
void hyq_sim_config_default(hyq_sim_config_t *cfg);
/* 0 if cfg is usable; else -1 and a message naming the bad field in msg (NUL-terminated). */
int hyq_sim_config_check(const hyq_sim_config_t *cfg, char *msg, size_t msg_len);

/* A world point in the platform's frame: the frame of an unturned platform (face at
 * x = obstacle_distance_m, facing -x, centred on y = 0), so the grading's edge and top tests hold
 * for any obstacle_yaw_deg. Exactly the point itself when the yaw is 0. */
void hyq_sim_platform_point(const hyq_sim_config_t *cfg, const double world_m[3], double out_m[3]);

/* NULL if the config is bad (see hyq_sim_config_check) or allocation fails. */
struct hyq_sim *hyq_sim_create(const hyq_sim_config_t *cfg);
void hyq_sim_destroy(struct hyq_sim *sim);

/* Applies cmd for one control period and advances the physics. cmd NULL: every joint safe.
 * Joints whose command is invalid (unknown mode, NaN/inf, negative gain) go to the safe mode
 * for this period and are counted. Returns the number of joints refused this period. */
int hyq_sim_step(struct hyq_sim *sim, const hyq_cmd_t *cmd);

/* The controller's view: joints and IMU with noise, t_us and seq of the current sample. */
void hyq_sim_get_state(const struct hyq_sim *sim, hyq_state_t *state);
/* Ground truth of the current sample (not for the controller). */
void hyq_sim_get_truth(const struct hyq_sim *sim, hyq_sim_truth_t *truth);
void hyq_sim_get_contacts(const struct hyq_sim *sim, hyq_sim_contacts_t *contacts);
void hyq_sim_get_stats(const struct hyq_sim *sim, hyq_sim_stats_t *stats);
const hyq_sim_config_t *hyq_sim_get_config(const struct hyq_sim *sim);
/* How far the hinges are from their constraints now (for the fidelity checks): the largest
 * distance between a hinge's anchor as seen by its two bodies, and the largest angle between its
 * axis as seen by the two bodies. */
void hyq_sim_get_joint_error(const struct hyq_sim *sim, double *anchor_m, double *axis_rad);

#ifdef __cplusplus
}
#endif

#endif
