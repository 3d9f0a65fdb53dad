#include "firmware/grf.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

static void zero3(double v[3])
{
    v[0] = v[1] = v[2] = 0.0;
}

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

const param_t grf_params[] = {
    PARAM_D(grf_config_t, "grf.min_lever_m", min_lever_m, 0.04, 0.005, 0.45, "m",
            "a leg whose condition measure 1 / ||J^-1|| is below this (the knee within ~13 deg "
            "of straight) gives no force estimate"),
    PARAM_D(grf_config_t, "grf.max_force_n", max_force_n, 4000.0, 100.0, 20000.0, "N",
            "an estimated foot force above this (~5 x the weight) is implausible: no estimate"),
    PARAM_B(grf_config_t, "grf.leg_dynamics", leg_dynamics, 1,
            "the estimate subtracts the leg's own inverse dynamics (inertia, Coriolis, gravity; "
            "1), not gravity alone (0, the paper: a swinging foot then reads 40-100 N of its own "
            "motion as force)"),
    PARAM_D(grf_config_t, "grf.accel_tau_s", accel_tau_s, 0.001, 0.0, 0.05, "s",
            "grf.leg_dynamics: the joint accelerations are the measured rates' differences "
            "low-passed with this time constant (1 ms: 2 ms lagged a fast lift-off into 30-45 N "
            "in the air, 0.5 ms and 0 let the rates' noise through; docs/grading.md)"),
    PARAM_END,
};

void grf_default_config(grf_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    param_defaults(cfg, grf_params);
}

static int fail(char *err, size_t n, const char *field)
{
    if (err != NULL && n > 0) {
        snprintf(err, n, "grf.%s out of range", field);
    }
    return -EINVAL;
}

int grf_check_config(const grf_config_t *cfg, char *err, size_t n)
{
    if (cfg == NULL) {
        return fail(err, n, "config (NULL)");
    }
    if (param_check(cfg, grf_params, err, n)) {
        return -EINVAL;
    }
    if (err != NULL && n > 0) {
        err[0] = '\0';
    }
    return 0;
}

/* (J^T)^-1 b = (J^-1)^T b = adj(J)^T b / det; lever = |det| / ||adj||_F = 1 / ||J^-1||_F. */
static int solve_jt(const kin_mat3_t *j, const double b[3], double x[3], double *lever)
{
    const double(*a)[3] = j->m;
    double c[3][3]; /* cofactors: adj(J) = c^T, so (J^-1)^T = c / det */
    for (int r = 0; r < 3; r++) {
        int r1 = (r + 1) % 3, r2 = (r + 2) % 3;
        for (int k = 0; k < 3; k++) {
            int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
            c[r][k] = a[r1][k1] * a[r2][k2] - a[r1][k2] * a[r2][k1];
        }
    }
    double det = a[0][0] * c[0][0] + a[0][1] * c[0][1] + a[0][2] * c[0][2];
    double fro2 = 0.0;
    for (int r = 0; r < 3; r++) {
        for (int k = 0; k < 3; k++) {
            fro2 += c[r][k] * c[r][k];
        }
    }
    *lever = (fro2 > 0.0) ? fabs(det) / sqrt(fro2) : 0.0;
    if (!(fabs(det) > 0.0)) {
        zero3(x);
        return 0;
    }
    for (int r = 0; r < 3; r++) {
        x[r] = (c[r][0] * b[0] + c[r][1] * b[1] + c[r][2] * b[2]) / det;
    }
    return 1;
}

static int kin_finite(const kin_leg_t *k)
{
    return finite3(k->p_m) && finite3(k->jac.m[0]) && finite3(k->jac.m[1]) && finite3(k->jac.m[2]);
}

/* The estimate from the leg's Jacobian and gravity torques; cfg and att already checked. */
static int leg_force(const grf_config_t *cfg, const kin_leg_t *k, const double tau_g[3],
                     const double tau_nm[3], const kin_att_t *att, double f_trunk_n[3],
                     double f_h_n[3], double *lever_m)
{
    if (!finite3(tau_nm) || !finite3(tau_g) || !kin_finite(k)) {
        return GRF_EINVAL;
    }
    /* J^T F = tau_g - tau */
    double b[3] = {tau_g[0] - tau_nm[0], tau_g[1] - tau_nm[1], tau_g[2] - tau_nm[2]};
    double f[3], lever;
    int ok = solve_jt(&k->jac, b, f, &lever);
    *lever_m = lever;
    if (!ok || !(lever >= cfg->min_lever_m)) {
        return GRF_ESINGULAR;
    }
    double norm = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (!(norm <= cfg->max_force_n)) {
        return GRF_ELARGE;
    }
    for (int r = 0; r < 3; r++) {
        f_trunk_n[r] = f[r];
    }
    kin_trunk_to_h(att, f, f_h_n);
    return GRF_OK;
}

int grf_leg(const grf_config_t *cfg, int leg, const double q_rad[3], const double tau_nm[3],
            const kin_att_t *att, double f_trunk_n[3], double f_h_n[3], double *lever_m)
{
    if (lever_m != NULL) {
        *lever_m = 0.0;
    }
    if (f_trunk_n == NULL || f_h_n == NULL) {
        return GRF_EINVAL;
    }
    zero3(f_trunk_n);
    zero3(f_h_n);
    if (grf_check_config(cfg, NULL, 0) != 0 || q_rad == NULL || tau_nm == NULL ||
        !kin_attitude_ok(att)) {
        return GRF_EINVAL;
    }
    kin_leg_t k;
    double tau_g[3], lever = 0.0;
    if (kin_leg(leg, q_rad, &k) != KIN_OK ||
        kin_gravity_torques(leg, q_rad, att->g_trunk_m_s2, tau_g) != KIN_OK) {
        return GRF_EINVAL;
    }
    int st = leg_force(cfg, &k, tau_g, tau_nm, att, f_trunk_n, f_h_n, &lever);
    if (lever_m != NULL) {
        *lever_m = lever;
    }
    if (st != GRF_OK) {
        zero3(f_trunk_n);
        zero3(f_h_n);
    }
    return st;
}

int grf_estimate_kin(const grf_config_t *cfg, const kin_leg_t legs[HYQ_N_LEGS],
                     const double tau_g_nm[HYQ_N_JOINTS], const double tau_nm[HYQ_N_JOINTS],
                     const kin_att_t *att, uint32_t fault_mask, grf_out_t *out)
{
    if (out == NULL) {
        return GRF_EINVAL;
    }
    int bad = grf_check_config(cfg, NULL, 0) != 0 || legs == NULL || tau_g_nm == NULL ||
              tau_nm == NULL || !kin_attitude_ok(att);
    int n_valid = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        zero3(out->f_trunk_n[leg]);
        zero3(out->f_h_n[leg]);
        out->lever_m[leg] = 0.0;
        int st;
        if (bad) {
            st = GRF_EINVAL;
        } else if ((fault_mask >> (3 * leg)) & 7u) {
            st = GRF_EFAULT;
        } else {
            st = leg_force(cfg, &legs[leg], &tau_g_nm[3 * leg], &tau_nm[3 * leg], att,
                           out->f_trunk_n[leg], out->f_h_n[leg], &out->lever_m[leg]);
            if (st != GRF_OK) {
                zero3(out->f_trunk_n[leg]);
                zero3(out->f_h_n[leg]);
            }
        }
        out->status[leg] = st;
        out->valid[leg] = st == GRF_OK;
        n_valid += out->valid[leg];
    }
    return bad ? GRF_EINVAL : n_valid;
}

int grf_estimate(const grf_config_t *cfg, const double q_rad[HYQ_N_JOINTS],
                 const double tau_nm[HYQ_N_JOINTS], const kin_att_t *att, uint32_t fault_mask,
                 grf_out_t *out)
{
    if (out == NULL) {
        return GRF_EINVAL;
    }
    int bad = grf_check_config(cfg, NULL, 0) != 0 || q_rad == NULL || tau_nm == NULL;
    int n_valid = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        int st;
        if (bad) {
            zero3(out->f_trunk_n[leg]);
            zero3(out->f_h_n[leg]);
            out->lever_m[leg] = 0.0;
            st = GRF_EINVAL;
        } else if ((fault_mask >> (3 * leg)) & 7u) {
            zero3(out->f_trunk_n[leg]);
            zero3(out->f_h_n[leg]);
            out->lever_m[leg] = 0.0;
            st = GRF_EFAULT;
        } else {
            st = grf_leg(cfg, leg, &q_rad[3 * leg], &tau_nm[3 * leg], att, out->f_trunk_n[leg],
                         out->f_h_n[leg], &out->lever_m[leg]);
        }
        out->status[leg] = st;
        out->valid[leg] = st == GRF_OK;
        n_valid += out->valid[leg];
    }
    return bad ? GRF_EINVAL : n_valid;
}

int grf_torques_for_force(int leg, const double q_rad[3], const double f_trunk_n[3],
                          const kin_att_t *att, double tau_nm[3])
{
    if (tau_nm == NULL) {
        return GRF_EINVAL;
    }
    zero3(tau_nm);
    if (f_trunk_n == NULL || !finite3(f_trunk_n) || !kin_attitude_ok(att)) {
        return GRF_EINVAL;
    }
    kin_leg_t k;
    double tau_g[3], jtf[3];
    if (kin_leg(leg, q_rad, &k) != KIN_OK ||
        kin_gravity_torques(leg, q_rad, att->g_trunk_m_s2, tau_g) != KIN_OK) {
        return GRF_EINVAL;
    }
    kin_mul_jtf(&k.jac, f_trunk_n, jtf);
    for (int r = 0; r < 3; r++) {
        tau_nm[r] = tau_g[r] - jtf[r];
    }
    return GRF_OK;
}
