#include "firmware/trunk.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Trunk COM of the URDF inertial (the legs' come from kin_leg_com). */
static const double trunk_com_m[3] = {0.01, 0.0, 0.00358};

void trunk_default_config(trunk_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->mass_kg = KIN_ROBOT_MASS_KG;
    cfg->g_m_s2 = KIN_G_M_S2;
    cfg->kp_height_n_m = 2500.0;
    cfg->kd_height_n_s_m = 400.0;
    cfg->kp_roll_nm_rad = 700.0;
    cfg->kd_roll_nm_s_rad = 70.0;
    cfg->kp_pitch_nm_rad = 700.0;
    cfg->kd_pitch_nm_s_rad = 70.0;
    cfg->fz_min_n = 0.0;
    cfg->fz_max_n = 1500.0;
    /* stand pose: height and whole-robot COM */
    double h = 0.0, msum = KIN_TRUNK_MASS_KG, c[3];
    for (int r = 0; r < 3; r++) {
        c[r] = KIN_TRUNK_MASS_KG * trunk_com_m[r];
    }
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        double q[3], p[3], lc[3], m;
        for (int j = 0; j < 3; j++) {
            q[j] = hyq_stand_pose_rad(3 * leg + j);
        }
        kin_fk(leg, q, p);
        kin_leg_com(leg, q, lc, &m);
        h -= p[2] / HYQ_N_LEGS;
        for (int r = 0; r < 3; r++) {
            c[r] += m * lc[r];
        }
        msum += m;
    }
    cfg->height_des_m = h;
    for (int r = 0; r < 3; r++) {
        cfg->com_trunk_m[r] = c[r] / msum;
    }
}

static int in(double v, double lo, double hi)
{
    return v >= lo && v <= hi;
}

static int fail(char *err, size_t n, const char *field)
{
    if (err != NULL && n > 0) {
        snprintf(err, n, "trunk.%s out of range", field);
    }
    return -EINVAL;
}

int trunk_check_config(const trunk_config_t *cfg, char *err, size_t n)
{
    if (cfg == NULL) {
        return fail(err, n, "config (NULL)");
    }
    if (!(cfg->mass_kg > 0.0 && cfg->mass_kg <= 200.0)) {
        return fail(err, n, "mass_kg");
    }
    if (!in(cfg->g_m_s2, 0.0, 20.0)) {
        return fail(err, n, "g_m_s2");
    }
    if (!in(cfg->height_des_m, 0.2, 0.8)) {
        return fail(err, n, "height_des_m");
    }
    if (!in(cfg->kp_height_n_m, 0.0, 1e5)) {
        return fail(err, n, "kp_height_n_m");
    }
    if (!in(cfg->kd_height_n_s_m, 0.0, 1e4)) {
        return fail(err, n, "kd_height_n_s_m");
    }
    if (!in(cfg->kp_roll_nm_rad, 0.0, 5000.0)) {
        return fail(err, n, "kp_roll_nm_rad");
    }
    if (!in(cfg->kd_roll_nm_s_rad, 0.0, 500.0)) {
        return fail(err, n, "kd_roll_nm_s_rad");
    }
    if (!in(cfg->kp_pitch_nm_rad, 0.0, 5000.0)) {
        return fail(err, n, "kp_pitch_nm_rad");
    }
    if (!in(cfg->kd_pitch_nm_s_rad, 0.0, 500.0)) {
        return fail(err, n, "kd_pitch_nm_s_rad");
    }
    for (int r = 0; r < 3; r++) {
        if (!in(cfg->com_trunk_m[r], -0.2, 0.2)) {
            return fail(err, n,
                        r == 0   ? "com_trunk_m[0]"
                        : r == 1 ? "com_trunk_m[1]"
                                 : "com_trunk_m[2]");
        }
    }
    if (!(cfg->fz_max_n > 0.0 && cfg->fz_max_n <= 5000.0)) {
        return fail(err, n, "fz_max_n");
    }
    if (!(cfg->fz_min_n >= 0.0 && cfg->fz_min_n < cfg->fz_max_n)) {
        return fail(err, n, "fz_min_n");
    }
    if (err != NULL && n > 0) {
        err[0] = '\0';
    }
    return 0;
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* f = Fz/n + B^T pinv(B B^T) r over the stance legs, B = [y~; -x~] (feet positions centred on
 * their mean). The 2x2 pseudo-inverse drops a direction that the legs cannot reach (a trot
 * diagonal's moment along the diagonal) instead of blowing it up. */
static void distribute(const double px[HYQ_N_LEGS], const double py[HYQ_N_LEGS],
                       const int stance[HYQ_N_LEGS], int n, double fz, double mx, double my,
                       double f[HYQ_N_LEGS])
{
    double xm = 0.0, ym = 0.0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (stance[i]) {
            xm += px[i] / n;
            ym += py[i] / n;
        }
    }
    double a11 = 0.0, a12 = 0.0, a22 = 0.0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (stance[i]) {
            double yt = py[i] - ym, xt = -(px[i] - xm);
            a11 += yt * yt;
            a12 += yt * xt;
            a22 += xt * xt;
        }
    }
    /* residual moments once the equal split (acting at the feet's centroid) is counted */
    double r1 = mx - fz * ym, r2 = my + fz * xm;
    /* eigen-decomposition of the symmetric 2x2 [a11 a12; a12 a22] */
    double th = 0.5 * atan2(2.0 * a12, a11 - a22), c = cos(th), s = sin(th);
    double l1 = a11 * c * c + 2.0 * a12 * c * s + a22 * s * s;
    double l2 = a11 * s * s - 2.0 * a12 * c * s + a22 * c * c;
    double tol = 1e-9 * fmax(l1, l2) + 1e-12;
    double p1 = (c * r1 + s * r2), p2 = (-s * r1 + c * r2); /* r in the eigen basis */
    p1 = (l1 > tol) ? p1 / l1 : 0.0;
    p2 = (l2 > tol) ? p2 / l2 : 0.0;
    double v1 = c * p1 - s * p2, v2 = s * p1 + c * p2;
    double sum = 0.0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        f[i] = stance[i] ? fz / n + (py[i] - ym) * v1 - (px[i] - xm) * v2 : 0.0;
        sum += f[i];
    }
    /* sum(delta) = 0 holds up to rounding; make sum(f) = Fz exact to it */
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (stance[i]) {
            f[i] -= (sum - fz) / n;
        }
    }
}

static void zero_out(trunk_out_t *out)
{
    memset(out, 0, sizeof *out);
}

int trunk_step(const trunk_config_t *cfg, const trunk_in_t *in_, const double q_rad[HYQ_N_JOINTS],
               const double qd_rad_s[HYQ_N_JOINTS], const double gyro_rad_s[3],
               const kin_att_t *att, trunk_out_t *out)
{
    if (out == NULL) {
        return TRUNK_EINVAL;
    }
    kin_leg_t k[HYQ_N_LEGS];
    if (q_rad == NULL || kin_legs(q_rad, k) != KIN_OK) {
        zero_out(out);
        return TRUNK_EINVAL;
    }
    return trunk_step_kin(cfg, in_, k, qd_rad_s, gyro_rad_s, att, out);
}

static int legs_finite(const kin_leg_t k[HYQ_N_LEGS])
{
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (!all_finite(k[i].p_m, 3)) {
            return 0;
        }
        for (int r = 0; r < 3; r++) {
            if (!all_finite(k[i].jac.m[r], 3)) {
                return 0;
            }
        }
    }
    return 1;
}

int trunk_step_kin(const trunk_config_t *cfg, const trunk_in_t *in_, const kin_leg_t k[HYQ_N_LEGS],
                   const double qd_rad_s[HYQ_N_JOINTS], const double gyro_rad_s[3],
                   const kin_att_t *att, trunk_out_t *out)
{
    if (out == NULL) {
        return TRUNK_EINVAL;
    }
    zero_out(out);
    if (trunk_check_config(cfg, NULL, 0) != 0 || in_ == NULL || k == NULL || qd_rad_s == NULL ||
        gyro_rad_s == NULL || !legs_finite(k) || !all_finite(qd_rad_s, HYQ_N_JOINTS) ||
        !all_finite(gyro_rad_s, 3) || !isfinite(in_->roll_des_rad) ||
        !isfinite(in_->pitch_des_rad) || !kin_attitude_ok(att)) {
        return TRUNK_EINVAL;
    }
    int stance[HYQ_N_LEGS], n = 0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        stance[i] = in_->stance[i] != 0;
        n += stance[i];
    }
    /* Euler (ZYX) rates from the body rate */
    double cr = cos(att->roll_rad), sr = sin(att->roll_rad), tp = tan(att->pitch_rad);
    const double *w = gyro_rad_s;
    double roll_rate = w[0] + sr * tp * w[1] + cr * tp * w[2];
    double pitch_rate = cr * w[1] - sr * w[2];
    out->roll_rate_rad_s = roll_rate;
    out->pitch_rate_rad_s = pitch_rate;
    out->n_stance = n;
    if (n == 0) {
        return TRUNK_NO_STANCE;
    }

    double wh[3], com_h[3], px[HYQ_N_LEGS], py[HYQ_N_LEGS];
    kin_trunk_to_h(att, w, wh);
    kin_trunk_to_h(att, cfg->com_trunk_m, com_h);
    double h = 0.0, hd = 0.0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        double ph[3], vt[3], vh[3];
        kin_trunk_to_h(att, k[i].p_m, ph);
        px[i] = ph[0] - com_h[0];
        py[i] = ph[1] - com_h[1];
        if (!stance[i]) {
            continue;
        }
        kin_mul_jv(&k[i].jac, &qd_rad_s[3 * i], vt);
        kin_trunk_to_h(att, vt, vh);
        /* z of v_h + (w_h x p_h) */
        double vz = vh[2] + wh[0] * ph[1] - wh[1] * ph[0];
        h -= ph[2] / n;
        hd -= vz / n;
    }
    out->height_m = h;
    out->height_rate_m_s = hd;

    double fz = cfg->mass_kg * cfg->g_m_s2 + cfg->kp_height_n_m * (cfg->height_des_m - h) -
                cfg->kd_height_n_s_m * hd;
    fz = clampd(fz, 0.0, n * cfg->fz_max_n);
    double mx = cfg->kp_roll_nm_rad * (in_->roll_des_rad - att->roll_rad) -
                cfg->kd_roll_nm_s_rad * roll_rate;
    double my = cfg->kp_pitch_nm_rad * (in_->pitch_des_rad - att->pitch_rad) -
                cfg->kd_pitch_nm_s_rad * pitch_rate;
    out->fz_n = fz;
    out->m_roll_nm = mx;
    out->m_pitch_nm = my;

    double f[HYQ_N_LEGS];
    distribute(px, py, stance, n, fz, mx, my, f);
    /* bounds, then the remainder once over the legs still free */
    double rest = 0.0;
    int free_legs = 0, bound[HYQ_N_LEGS] = {0};
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (!stance[i]) {
            continue;
        }
        double c = clampd(f[i], cfg->fz_min_n, cfg->fz_max_n);
        if (c != f[i]) {
            out->clamped = 1;
            bound[i] = 1;
            rest += f[i] - c;
            f[i] = c;
        } else {
            free_legs++;
        }
    }
    if (out->clamped && free_legs > 0) {
        for (int i = 0; i < HYQ_N_LEGS; i++) {
            if (stance[i] && !bound[i]) {
                f[i] = clampd(f[i] + rest / free_legs, cfg->fz_min_n, cfg->fz_max_n);
            }
        }
    }

    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (!stance[i]) {
            continue; /* exactly zero, already */
        }
        out->f_h_n[i][2] = f[i];
        kin_h_to_trunk(att, out->f_h_n[i], out->f_trunk_n[i]);
        double jtf[3];
        kin_mul_jtf(&k[i].jac, out->f_trunk_n[i], jtf);
        for (int j = 0; j < 3; j++) {
            out->tau_nm[3 * i + j] = -jtf[j];
        }
    }
    if (!all_finite(out->tau_nm, HYQ_N_JOINTS)) {
        zero_out(out);
        return TRUNK_EINVAL;
    }
    return TRUNK_OK;
}
