/* HyQ robot description shared by the controller, the sim rig and the bus code.
 *
 * Joint index = 3 * leg + j, legs LF, RF, LH, RH, joints HAA, HFE, KFE. Zero angles, signs and
 * ranges are the URDF's (shared/data/hyq/hyq.urdf, locosim snapshot): front knees bend to
 * negative angles, hind knees to positive ones. Geometry and inertia that only one module
 * needs live in that module (kinematics in fw_kin, bodies in the sim rig), both read off the
 * same URDF; docs/conventions.md says which numbers were chosen and why.
 */
#ifndef HYQ_MODEL_H
#define HYQ_MODEL_H

#ifdef __cplusplus
extern "C" {
#endif

enum { HYQ_N_LEGS = 4, HYQ_N_LEG_JOINTS = 3, HYQ_N_JOINTS = 12 };
enum hyq_leg { HYQ_LF = 0, HYQ_RF = 1, HYQ_LH = 2, HYQ_RH = 3 };
enum hyq_leg_joint { HYQ_HAA = 0, HYQ_HFE = 1, HYQ_KFE = 2 };

#define HYQ_TORQUE_LIMIT_NM      150.0 /* URDF effort limit, every joint */
#define HYQ_VELOCITY_LIMIT_RAD_S 12.0

typedef struct {
    double lower_rad;
    double upper_rad;
} hyq_range_t;

/* Joint name as in the URDF without "_joint", e.g. "lf_haa". NULL if out of range. */
const char *hyq_joint_name(int joint);
/* Short leg name "LF".."RH". NULL if out of range. */
const char *hyq_leg_name(int leg);
/* URDF position ranges by joint index; read them through hyq_joint_range. */
extern const hyq_range_t hyq_joint_ranges_rad[HYQ_N_JOINTS];
/* URDF position range of a joint (index 0..11); {0,0} if out of range. Inline: the controller
 * checks every joint against it several times a tick. */
static inline hyq_range_t hyq_joint_range(int joint)
{
    hyq_range_t none = {0.0, 0.0};
    return (joint >= 0 && joint < HYQ_N_JOINTS) ? hyq_joint_ranges_rad[joint] : none;
}
/* Standing pose of the notes (HAA -0.2, HFE +-0.75, KFE -+1.5 rad front/hind). */
double hyq_stand_pose_rad(int joint);
static inline int hyq_is_front(int leg)
{
    return leg == HYQ_LF || leg == HYQ_RF;
}
static inline int hyq_is_left(int leg)
{
    return leg == HYQ_LF || leg == HYQ_LH;
}

#ifdef __cplusplus
}
#endif

#endif
