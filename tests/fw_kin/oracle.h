/* C interface of the Eigen oracle (oracle.cc): the HyQ leg chains built from the URDF file. */
#ifndef FW_KIN_ORACLE_H
#define FW_KIN_ORACLE_H

#ifdef __cplusplus
extern "C" {
#endif

/* Load the URDF: path, or $HYQ_URDF, or the build-time default if path is NULL. 0 on success. */
int oracle_load(const char *path);
/* Foot position, geometric Jacobian and leg gravity torques (h(q) for gravity g, trunk frame). */
int oracle_leg(int leg, const double q[3], const double g[3], double p[3], double jac[3][3],
               double tau_g[3]);
/* Joint torques for (q, qd, qdd) of a leg on a trunk at rest, gravity g (trunk frame), from
 * finite differences of the chain's poses (no recursion shared with firmware/dyn.c). */
int oracle_leg_id(int leg, const double q[3], const double qd[3], const double qdd[3],
                  const double g[3], double tau[3]);
/* URDF joint limits. */
int oracle_range(int leg, int joint, double *lower, double *upper);
/* Sum of the leg's link masses in the URDF. */
double oracle_leg_mass(int leg);
/* Smallest singular value of a 3x3 matrix (Eigen JacobiSVD). */
double oracle_sigma_min(double jac[3][3]);

#ifdef __cplusplus
}
#endif

#endif
