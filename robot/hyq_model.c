#include "robot/hyq_model.h"

#include <stddef.h>

#define DEG(d) ((d)*0.017453292519943295)

static const char *const joint_names[HYQ_N_JOINTS] = {
    "lf_haa", "lf_hfe", "lf_kfe", "rf_haa", "rf_hfe", "rf_kfe",
    "lh_haa", "lh_hfe", "lh_kfe", "rh_haa", "rh_hfe", "rh_kfe",
};
static const char *const leg_names[HYQ_N_LEGS] = {"LF", "RF", "LH", "RH"};

/* URDF limits: HAA -70..25 deg; HFE front -50..70, hind -70..50; KFE front -140..-20,
 * hind 20..140 deg. */
const hyq_range_t hyq_joint_ranges_rad[HYQ_N_JOINTS] = {
    {DEG(-70), DEG(25)}, {DEG(-50), DEG(70)}, {DEG(-140), DEG(-20)}, /* LF */
    {DEG(-70), DEG(25)}, {DEG(-50), DEG(70)}, {DEG(-140), DEG(-20)}, /* RF */
    {DEG(-70), DEG(25)}, {DEG(-70), DEG(50)}, {DEG(20), DEG(140)},   /* LH */
    {DEG(-70), DEG(25)}, {DEG(-70), DEG(50)}, {DEG(20), DEG(140)},   /* RH */
};

const char *hyq_joint_name(int joint)
{
    return (joint >= 0 && joint < HYQ_N_JOINTS) ? joint_names[joint] : NULL;
}

const char *hyq_leg_name(int leg)
{
    return (leg >= 0 && leg < HYQ_N_LEGS) ? leg_names[leg] : NULL;
}

double hyq_stand_pose_rad(int joint)
{
    if (joint < 0 || joint >= HYQ_N_JOINTS) {
        return 0.0;
    }
    double sign = hyq_is_front(joint / 3) ? 1.0 : -1.0;
    switch (joint % 3) {
    case HYQ_HAA: return -0.2;
    case HYQ_HFE: return sign * 0.75;
    default: return -sign * 1.5;
    }
}
