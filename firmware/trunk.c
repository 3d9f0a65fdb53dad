#include "firmware/trunk.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Trunk COM of the URDF inertial (the legs' come from kin_leg_com). */
static const double trunk_com_m[3] = {0.01, 0.0, 0.00358};

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(trunk_config_t, key, field, def, lo, hi, unit, doc)
const param_t trunk_params[] = {
    P("trunk.kp_roll_nm_rad", kp_roll_nm_rad, 700.0, 0.0, 5000.0, "N m/rad",
      "trunk roll stiffness (notes: 600-800)"),
    P("trunk.kd_roll_nm_s_rad", kd_roll_nm_s_rad, 70.0, 0.0, 500.0, "N m s/rad",
      "trunk roll damping (notes: 60-80)"),
    P("trunk.kp_pitch_nm_rad", kp_pitch_nm_rad, 700.0, 0.0, 5000.0, "N m/rad",
      "trunk pitch stiffness"),
    P("trunk.kd_pitch_nm_s_rad", kd_pitch_nm_s_rad, 70.0, 0.0, 500.0, "N m s/rad",
      "trunk pitch damping"),
    P("trunk.mass_kg", mass_kg, 84.8, 1.0, 200.0, "kg",
      "mass carried by the stance legs' vertical force split (the URDF's 84.756, rounded)"),
    P("trunk.kp_height_n_m", kp_height_n_m, 0.0, 0.0, 1e5, "N/m",
      "height stiffness of the virtual model; 0: the trot holds the height with the kinematic "
      "stance references instead"),
    P("trunk.kd_height_n_s_m", kd_height_n_s_m, 0.0, 0.0, 5000.0, "N s/m",
      "vertical damping of the virtual model (0 and 400 gave the same step-up success over 100 "
      "trials)"),
    P("trunk.moment_lever_m", moment_lever_m, 0.3, 0.01, 2.0, "m",
      "stance force split: a roll or pitch moment error counts like a force error at this "
      "lever (where a pair of legs cannot give both, the total force gives way; an exact "
      "total rolled the trunk twice as far)"),
    PARAM_END,
};
#undef P

void trunk_default_config(trunk_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    param_defaults(cfg, trunk_params);
    cfg->g_m_s2 = KIN_G_M_S2;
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
    if (param_check(cfg, trunk_params, err, n)) {
        return -EINVAL;
    }
    if (!in(cfg->g_m_s2, 0.0, 20.0)) {
        return fail(err, n, "g_m_s2");
    }
    if (!in(cfg->height_des_m, 0.2, 0.8)) {
        return fail(err, n, "height_des_m");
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

/* Weighted least squares over the stance forces f (n <= 4 unknowns, 3 equations):
 *   sum f = Fz,  sum y_i f_i = Mx,  sum -x_i f_i = My   (x, y: feet about the COM)
 * minimising (sum f - Fz)^2 + (|M f - M_wanted| / lever)^2. With 3-4 legs all three are met
 * (least-norm: the tiny ridge only picks among exact solutions). With 2 legs or 1, not all can
 * be: putting the whole weight on a front pair or a lone diagonal whose line misses the COM
 * would tip the trunk, so the total gives way where the moments cannot be met; the joint
 * position loop carries the rest. (An exact-sum split rolled the trunk to 16 deg on flat
 * ground against 8 deg with this.) */
static void distribute(const trunk_config_t *cfg, const double px[HYQ_N_LEGS],
                       const double py[HYQ_N_LEGS], const int stance[HYQ_N_LEGS], double fz,
                       double mx, double my, double f[HYQ_N_LEGS])
{
    int idx[HYQ_N_LEGS], n = 0;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        f[i] = 0.0;
        if (stance[i]) {
            idx[n++] = i;
        }
    }
    const double wm = 1.0 / (cfg->moment_lever_m * cfg->moment_lever_m);
    const double w[3] = {1.0, wm, wm}, b[3] = {fz, mx, my};
    double a[3][HYQ_N_LEGS];
    for (int k = 0; k < n; k++) {
        a[0][k] = 1.0;
        a[1][k] = py[idx[k]];
        a[2][k] = -px[idx[k]];
    }
    /* normal equations N x = r, N = A^T W A + ridge, solved by Cholesky (N is SPD) */
    double nm[HYQ_N_LEGS][HYQ_N_LEGS], r[HYQ_N_LEGS], tr = 0.0;
    for (int i = 0; i < n; i++) {
        r[i] = 0.0;
        for (int e = 0; e < 3; e++) {
            r[i] += a[e][i] * w[e] * b[e];
        }
        for (int j = 0; j < n; j++) {
            nm[i][j] = 0.0;
            for (int e = 0; e < 3; e++) {
                nm[i][j] += a[e][i] * w[e] * a[e][j];
            }
        }
        tr += nm[i][i];
    }
    for (int i = 0; i < n; i++) {
        nm[i][i] += 1e-10 * tr;
    }
    for (int j = 0; j < n; j++) {
        for (int k = 0; k < j; k++) {
            nm[j][j] -= nm[j][k] * nm[j][k];
        }
        nm[j][j] = sqrt(nm[j][j]);
        for (int i = j + 1; i < n; i++) {
            for (int k = 0; k < j; k++) {
                nm[i][j] -= nm[i][k] * nm[j][k];
            }
            nm[i][j] /= nm[j][j];
        }
    }
    double x[HYQ_N_LEGS];
    for (int i = 0; i < n; i++) { /* L y = r */
        double v = r[i];
        for (int k = 0; k < i; k++) {
            v -= nm[i][k] * x[k];
        }
        x[i] = v / nm[i][i];
    }
    for (int i = n - 1; i >= 0; i--) { /* L^T x = y */
        double v = x[i];
        for (int k = i + 1; k < n; k++) {
            v -= nm[k][i] * x[k];
        }
        x[i] = v / nm[i][i];
    }
    for (int k = 0; k < n; k++) {
        f[idx[k]] = x[k];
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

/* The stance feet's lever arms about the COM (horizontal frame), the trunk height over them and
 * its rate. */
static void geometry(const trunk_config_t *cfg, const kin_leg_t k[HYQ_N_LEGS],
                     const double qd_rad_s[HYQ_N_JOINTS], const double w[3], const kin_att_t *att,
                     const int stance[HYQ_N_LEGS], int n, double px[HYQ_N_LEGS],
                     double py[HYQ_N_LEGS], trunk_out_t *out)
{
    double wh[3], com_h[3];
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
}

/* The legs' vertical forces within [fz_min_n, fz_max_n]: bounds, then the remainder once over
 * the legs still free. */
static void bound_forces(const trunk_config_t *cfg, const int stance[HYQ_N_LEGS],
                         double f[HYQ_N_LEGS], trunk_out_t *out)
{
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
}

/* The stance legs' forces as joint torques, -J^T F. TRUNK_OK, or TRUNK_EINVAL (zeroed) if any
 * is not finite. */
static int torques(const kin_leg_t k[HYQ_N_LEGS], const kin_att_t *att,
                   const int stance[HYQ_N_LEGS], const double f[HYQ_N_LEGS], trunk_out_t *out)
{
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

    double px[HYQ_N_LEGS], py[HYQ_N_LEGS];
    geometry(cfg, k, qd_rad_s, w, att, stance, n, px, py, out);
    const double h = out->height_m, hd = out->height_rate_m_s;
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
    distribute(cfg, px, py, stance, fz, mx, my, f);
    bound_forces(cfg, stance, f, out);
    return torques(k, att, stance, f, out);
}
