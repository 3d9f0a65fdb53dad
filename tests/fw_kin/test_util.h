/* Small helpers shared by the fw_kin tests: deterministic random numbers and poses. */
#ifndef FW_KIN_TEST_UTIL_H
#define FW_KIN_TEST_UTIL_H

#include <math.h>
#include <stdint.h>

#include "robot/hyq_model.h"

static inline double tu_rand(uint64_t *s)
{
    /* xorshift64*: reproducible across hosts and qemu */
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static inline double tu_uniform(uint64_t *s, double lo, double hi)
{
    return lo + (hi - lo) * tu_rand(s);
}

/* Random joint angles of one leg inside its URDF ranges. */
static inline void tu_rand_leg(uint64_t *s, int leg, double q[3])
{
    for (int j = 0; j < 3; j++) {
        hyq_range_t r = hyq_joint_range(3 * leg + j);
        q[j] = tu_uniform(s, r.lower_rad, r.upper_rad);
    }
}

static inline double tu_dist3(const double a[3], const double b[3])
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Quaternion (w, x, y, z) of Rz(yaw) Ry(pitch) Rx(roll). */
static inline void tu_quat_rpy(double roll, double pitch, double yaw, double q[4])
{
    double cr = cos(roll / 2), sr = sin(roll / 2), cp = cos(pitch / 2), sp = sin(pitch / 2);
    double cy = cos(yaw / 2), sy = sin(yaw / 2);
    q[0] = cy * cp * cr + sy * sp * sr;
    q[1] = cy * cp * sr - sy * sp * cr;
    q[2] = cy * sp * cr + sy * cp * sr;
    q[3] = sy * cp * cr - cy * sp * sr;
}

#endif
