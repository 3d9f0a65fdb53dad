/* Closed-form HyQ leg kinematics. Derivation (docs/conventions.md has the details):
 * every leg's HFE and KFE axes are the trunk y axis rotated by HAA about the HAA axis, which is
 * the trunk x axis (-x for left legs, +x for right ones: URDF HAA rpy (0, pi/2, pi) or
 * (0, pi/2, 0)). So with phi = s q_haa (s = -1 left, +1 right) a point v of the leg, written in
 * the "leg plane" frame P (trunk axes at the HAA origin, HAA angle zero), is at
 * p = p_haa + Rx(phi) v. In P the upper and lower leg frames are, for every leg,
 *   x_u = (-sin q2, 0, -cos q2), y_u = (-cos q2, 0, sin q2), z_u = (0, 1, 0),
 * and the same with q2 + q3 for the lower leg; HFE is 0.08 m below HAA (along -z of P).
 */
#include "firmware/kin.h"

#include <math.h>
#include <stddef.h>

typedef struct {
    double haa_x_m, haa_y_m; /* HAA origin in the trunk frame */
    double s;                /* HAA axis = s * trunk x */
    double knee;             /* knee branch: sign of KFE */
    double hip_com_m[2];     /* hip assembly COM in P: (x, z) */
    double up_com_m[3];      /* upper leg COM in its URDF link frame */
    double lo_com_m[3];      /* lower leg COM in its URDF link frame */
} leg_geom_t;

/* Read off the URDF inertials; hip COMs already mapped to P (hip frame x = -z_P, z = -+x_P). */
static const leg_geom_t geom[HYQ_N_LEGS] = {
    {KIN_HAA_X_M,
     KIN_HAA_Y_M,
     -1.0,
     -1.0,
     {-0.16931, -0.04263},
     {0.15074, -0.02625, 0.0},
     {0.1254, 4e-05, -0.0001}},
    {KIN_HAA_X_M,
     -KIN_HAA_Y_M,
     1.0,
     -1.0,
     {-0.16931, -0.04263},
     {0.15074, -0.02625, 0.0},
     {0.1254, 4e-05, -0.0001}},
    {-KIN_HAA_X_M,
     KIN_HAA_Y_M,
     -1.0,
     1.0,
     {0.16931, -0.04263},
     {0.15074, 0.02625, 0.0},
     {0.1254, -4e-05, 0.0001}},
    {-KIN_HAA_X_M,
     -KIN_HAA_Y_M,
     1.0,
     1.0,
     {0.16931, -0.04263},
     {0.15074, 0.02625, 0.0},
     {0.1254, -4e-05, 0.0001}},
};

static int leg_ok(int leg)
{
    return leg >= 0 && leg < HYQ_N_LEGS;
}

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static void zero3(double v[3])
{
    v[0] = v[1] = v[2] = 0.0;
}

static void zero33(kin_mat3_t *a)
{
    for (int r = 0; r < 3; r++) {
        zero3(a->m[r]);
    }
}

/* p = p_haa + Rx(phi) v */
static void plane_to_trunk(const leg_geom_t *g, double cphi, double sphi, const double v[3],
                           double p[3])
{
    p[0] = g->haa_x_m + v[0];
    p[1] = g->haa_y_m + cphi * v[1] - sphi * v[2];
    p[2] = sphi * v[1] + cphi * v[2];
}

/* Rx(phi) v, no offset */
static void rot_plane(double cphi, double sphi, const double v[3], double out[3])
{
    out[0] = v[0];
    out[1] = cphi * v[1] - sphi * v[2];
    out[2] = sphi * v[1] + cphi * v[2];
}

int kin_hip_position(int leg, double p_m[3])
{
    if (p_m == NULL) {
        return KIN_EINVAL;
    }
    if (!leg_ok(leg)) {
        zero3(p_m);
        return KIN_EINVAL;
    }
    p_m[0] = geom[leg].haa_x_m;
    p_m[1] = geom[leg].haa_y_m;
    p_m[2] = 0.0;
    return KIN_OK;
}

/* The trigonometry every quantity of a leg shares. */
typedef struct {
    double cphi, sphi; /* of phi = s q_haa */
    double s2, c2;     /* of q_hfe */
    double s23, c23;   /* of q_hfe + q_kfe */
} leg_trig_t;

/* sincos (glibc, _GNU_SOURCE from the Makefile): one call for both, the values of sin and cos */
static void leg_trig(const leg_geom_t *g, const double q[3], leg_trig_t *t)
{
    sincos(g->s * q[0], &t->sphi, &t->cphi);
    sincos(q[1], &t->s2, &t->c2);
    sincos(q[1] + q[2], &t->s23, &t->c23);
}

static void leg_pos(const leg_geom_t *g, const leg_trig_t *t, double p_m[3])
{
    const double l1 = KIN_UPPER_LEN_M, l2 = KIN_LOWER_LEN_M;
    double v[3] = {-l1 * t->s2 - l2 * t->s23, 0.0, -KIN_HIP_LEN_M - l1 * t->c2 - l2 * t->c23};
    plane_to_trunk(g, t->cphi, t->sphi, v, p_m);
}

static void leg_kin(const leg_geom_t *g, const leg_trig_t *t, kin_leg_t *out)
{
    const double l1 = KIN_UPPER_LEN_M, l2 = KIN_LOWER_LEN_M;
    leg_pos(g, t, out->p_m);

    /* HAA column: s * (e_x x (Rx v)) */
    double col[3];
    col[0] = 0.0;
    col[1] = -g->s * out->p_m[2];
    col[2] = g->s * (out->p_m[1] - g->haa_y_m);
    double d2[3] = {-l1 * t->c2 - l2 * t->c23, 0.0, l1 * t->s2 + l2 * t->s23};
    double d3[3] = {-l2 * t->c23, 0.0, l2 * t->s23};
    double c2t[3], c3t[3];
    rot_plane(t->cphi, t->sphi, d2, c2t);
    rot_plane(t->cphi, t->sphi, d3, c3t);
    for (int r = 0; r < 3; r++) {
        out->jac.m[r][0] = col[r];
        out->jac.m[r][1] = c2t[r];
        out->jac.m[r][2] = c3t[r];
    }
}

int kin_leg(int leg, const double q_rad[3], kin_leg_t *out)
{
    if (out == NULL) {
        return KIN_EINVAL;
    }
    if (!leg_ok(leg) || q_rad == NULL || !finite3(q_rad)) {
        zero3(out->p_m);
        zero33(&out->jac);
        return KIN_EINVAL;
    }
    leg_trig_t t;
    leg_trig(&geom[leg], q_rad, &t);
    leg_kin(&geom[leg], &t, out);
    return KIN_OK;
}

int kin_fk(int leg, const double q_rad[3], double p_m[3])
{
    if (p_m == NULL) {
        return KIN_EINVAL;
    }
    if (!leg_ok(leg) || q_rad == NULL || !finite3(q_rad)) {
        zero3(p_m);
        return KIN_EINVAL;
    }
    leg_trig_t t; /* the position only: the Jacobian is half of leg_kin's work */
    leg_trig(&geom[leg], q_rad, &t);
    leg_pos(&geom[leg], &t, p_m);
    return KIN_OK;
}

int kin_jacobian(int leg, const double q_rad[3], kin_mat3_t *j)
{
    if (j == NULL) {
        return KIN_EINVAL;
    }
    kin_leg_t k;
    int rc = kin_leg(leg, q_rad, &k);
    *j = k.jac;
    return rc;
}

int kin_legs(const double q_rad[HYQ_N_JOINTS], kin_leg_t out[HYQ_N_LEGS])
{
    if (out == NULL) {
        return KIN_EINVAL;
    }
    int rc = KIN_OK;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        int r = kin_leg(leg, q_rad == NULL ? NULL : &q_rad[3 * leg], &out[leg]);
        if (r != KIN_OK) {
            rc = r;
        }
    }
    return rc;
}

unsigned kin_range_mask(int leg, const double q_rad[3])
{
    if (!leg_ok(leg) || q_rad == NULL) {
        return ~0u;
    }
    unsigned mask = 0;
    for (int j = 0; j < 3; j++) {
        hyq_range_t r = hyq_joint_range(3 * leg + j);
        /* !(inside) so that NaN counts as outside */
        if (!(q_rad[j] >= r.lower_rad && q_rad[j] <= r.upper_rad)) {
            mask |= 1u << j;
        }
    }
    return mask;
}

double kin_wrap_pi(double a)
{
    if (a > M_PI) {
        a -= 2.0 * M_PI;
    } else if (a <= -M_PI) {
        a += 2.0 * M_PI;
    }
    return a;
}

/* Sagittal 2-link solution for one HAA branch; returns 1 if the target was out of reach. */
static int ik_branch(const leg_geom_t *g, const double r[3], double vz_sign, double q[3])
{
    const double l1 = KIN_UPPER_LEN_M, l2 = KIN_LOWER_LEN_M;
    double rho = sqrt(r[1] * r[1] + r[2] * r[2]);
    /* foot in P is (r_x, 0, vz_sign * rho); r_y = -sin(phi) vz, r_z = cos(phi) vz */
    double phi = (vz_sign < 0.0) ? atan2(r[1], -r[2]) : atan2(-r[1], r[2]);
    q[0] = g->s * phi;
    double xs = -r[0];                          /* = l1 s2 + l2 s23 */
    double ys = -vz_sign * rho - KIN_HIP_LEN_M; /* = l1 c2 + l2 c23 */
    double dd = xs * xs + ys * ys;
    double c3 = (dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    int unreachable = 0;
    if (c3 > 1.0) {
        c3 = 1.0;
        unreachable = 1;
    } else if (c3 < -1.0) {
        c3 = -1.0;
        unreachable = 1;
    }
    q[2] = g->knee * acos(c3);
    q[1] = kin_wrap_pi(atan2(xs, ys) - atan2(l2 * sin(q[2]), l1 + l2 * cos(q[2])));
    return unreachable;
}

int kin_ik(int leg, const double p_m[3], double q_rad[3], unsigned *range_mask)
{
    if (range_mask != NULL) {
        *range_mask = ~0u;
    }
    if (q_rad == NULL) {
        return KIN_EINVAL;
    }
    zero3(q_rad);
    if (!leg_ok(leg) || p_m == NULL || !finite3(p_m)) {
        return KIN_EINVAL;
    }
    const leg_geom_t *g = &geom[leg];
    double r[3] = {p_m[0] - g->haa_x_m, p_m[1] - g->haa_y_m, p_m[2]};
    /* Foot below the HAA axis (in the leg plane) is the normal branch; a foot tucked above it
     * needs the other one, which is the only one with HAA in range there. */
    int unreachable = ik_branch(g, r, -1.0, q_rad);
    unsigned mask = kin_range_mask(leg, q_rad);
    if (mask & 1u) {
        double alt[3];
        int alt_unreach = ik_branch(g, r, 1.0, alt);
        unsigned alt_mask = kin_range_mask(leg, alt);
        if (!(alt_mask & 1u)) {
            for (int j = 0; j < 3; j++) {
                q_rad[j] = alt[j];
            }
            unreachable = alt_unreach;
            mask = alt_mask;
        }
    }
    if (range_mask != NULL) {
        *range_mask = mask;
    }
    if (unreachable) {
        return KIN_EUNREACHABLE;
    }
    return mask ? KIN_ERANGE : KIN_OK;
}

/* Link COMs in P and their partial derivatives w.r.t. q2, q3 (in P; the q1 part is a rotation). */
typedef struct {
    double c[3][3];   /* hip, upper, lower COM in P */
    double dq2[3][3]; /* d c / d q2 */
    double dq3[3][3]; /* d c / d q3 */
    double m[3];
} leg_coms_t;

static void leg_coms(const leg_geom_t *g, const leg_trig_t *t, leg_coms_t *o)
{
    const double l1 = KIN_UPPER_LEN_M, d = KIN_HIP_LEN_M;
    double s2 = t->s2, c2 = t->c2, s23 = t->s23, c23 = t->c23;
    const double *u = g->up_com_m, *w = g->lo_com_m;

    o->m[0] = KIN_HIP_MASS_KG;
    o->m[1] = KIN_UPPER_MASS_KG;
    o->m[2] = KIN_LOWER_MASS_KG;

    o->c[0][0] = g->hip_com_m[0];
    o->c[0][1] = 0.0;
    o->c[0][2] = g->hip_com_m[1];
    /* upper: o2 + a x_u + b y_u + c z_u */
    o->c[1][0] = -u[0] * s2 - u[1] * c2;
    o->c[1][1] = u[2];
    o->c[1][2] = -d - u[0] * c2 + u[1] * s2;
    /* lower: o3 + a x_l + b y_l + c z_l */
    o->c[2][0] = -l1 * s2 - w[0] * s23 - w[1] * c23;
    o->c[2][1] = w[2];
    o->c[2][2] = -d - l1 * c2 - w[0] * c23 + w[1] * s23;

    for (int i = 0; i < 3; i++) {
        zero3(o->dq2[i]);
        zero3(o->dq3[i]);
    }
    o->dq2[1][0] = -u[0] * c2 + u[1] * s2;
    o->dq2[1][2] = u[0] * s2 + u[1] * c2;
    o->dq3[2][0] = -w[0] * c23 + w[1] * s23;
    o->dq3[2][2] = w[0] * s23 + w[1] * c23;
    o->dq2[2][0] = -l1 * c2 + o->dq3[2][0];
    o->dq2[2][2] = l1 * s2 + o->dq3[2][2];
}

static void leg_gravity(const leg_geom_t *g, const leg_trig_t *t, const double gt[3],
                        double tau_nm[3])
{
    /* gravity in P: Rx(phi)^T g */
    double gp[3] = {gt[0], t->cphi * gt[1] + t->sphi * gt[2], -t->sphi * gt[1] + t->cphi * gt[2]};
    leg_coms_t o;
    leg_coms(g, t, &o);
    double t1 = 0.0, t2 = 0.0, t3 = 0.0;
    for (int i = 0; i < 3; i++) {
        /* HAA column of the COM Jacobian in P: s (e_x x c) = s (0, -c_z, c_y) */
        double jc1 = g->s * (-o.c[i][2] * gp[1] + o.c[i][1] * gp[2]);
        t1 += o.m[i] * jc1;
        t2 += o.m[i] * (o.dq2[i][0] * gp[0] + o.dq2[i][2] * gp[2]);
        t3 += o.m[i] * (o.dq3[i][0] * gp[0] + o.dq3[i][2] * gp[2]);
    }
    /* h = -sum m_i J_ci^T g */
    tau_nm[0] = -t1;
    tau_nm[1] = -t2;
    tau_nm[2] = -t3;
}

int kin_gravity_torques(int leg, const double q_rad[3], const double g_trunk_m_s2[3],
                        double tau_nm[3])
{
    if (tau_nm == NULL) {
        return KIN_EINVAL;
    }
    zero3(tau_nm);
    if (!leg_ok(leg) || q_rad == NULL || g_trunk_m_s2 == NULL || !finite3(q_rad) ||
        !finite3(g_trunk_m_s2)) {
        return KIN_EINVAL;
    }
    leg_trig_t t;
    leg_trig(&geom[leg], q_rad, &t);
    leg_gravity(&geom[leg], &t, g_trunk_m_s2, tau_nm);
    return KIN_OK;
}

int kin_legs_full(const double q_rad[HYQ_N_JOINTS], const double g_trunk_m_s2[3],
                  kin_leg_t out[HYQ_N_LEGS], double tau_g_nm[HYQ_N_JOINTS])
{
    if (out == NULL || tau_g_nm == NULL) {
        return KIN_EINVAL;
    }
    int g_ok = g_trunk_m_s2 != NULL && finite3(g_trunk_m_s2);
    int rc = KIN_OK;
    for (int leg = 0; leg < HYQ_N_LEGS; leg++) {
        const double *q = q_rad == NULL ? NULL : &q_rad[3 * leg];
        if (q == NULL || !finite3(q) || !g_ok) {
            zero3(out[leg].p_m);
            zero33(&out[leg].jac);
            zero3(&tau_g_nm[3 * leg]);
            rc = KIN_EINVAL;
            continue;
        }
        leg_trig_t t;
        leg_trig(&geom[leg], q, &t);
        leg_kin(&geom[leg], &t, &out[leg]);
        leg_gravity(&geom[leg], &t, g_trunk_m_s2, &tau_g_nm[3 * leg]);
    }
    return rc;
}

int kin_leg_com(int leg, const double q_rad[3], double com_m[3], double *mass_kg)
{
    if (mass_kg != NULL) {
        *mass_kg = 0.0;
    }
    if (com_m == NULL) {
        return KIN_EINVAL;
    }
    zero3(com_m);
    if (!leg_ok(leg) || q_rad == NULL || !finite3(q_rad)) {
        return KIN_EINVAL;
    }
    const leg_geom_t *g = &geom[leg];
    leg_trig_t t;
    leg_trig(g, q_rad, &t);
    leg_coms_t o;
    leg_coms(g, &t, &o);
    double sum[3] = {0.0, 0.0, 0.0}, m = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int r = 0; r < 3; r++) {
            sum[r] += o.m[i] * o.c[i][r];
        }
        m += o.m[i];
    }
    for (int r = 0; r < 3; r++) {
        sum[r] /= m;
    }
    plane_to_trunk(g, t.cphi, t.sphi, sum, com_m);
    if (mass_kg != NULL) {
        *mass_kg = m;
    }
    return KIN_OK;
}

void kin_mul_jv(const kin_mat3_t *j, const double v[3], double out[3])
{
    for (int r = 0; r < 3; r++) {
        out[r] = j->m[r][0] * v[0] + j->m[r][1] * v[1] + j->m[r][2] * v[2];
    }
}

void kin_mul_jtf(const kin_mat3_t *j, const double f[3], double out[3])
{
    for (int c = 0; c < 3; c++) {
        out[c] = j->m[0][c] * f[0] + j->m[1][c] * f[1] + j->m[2][c] * f[2];
    }
}

int kin_solve(const kin_mat3_t *j, const double b[3], double x[3])
{
    if (x == NULL) {
        return KIN_EINVAL;
    }
    zero3(x);
    if (j == NULL || b == NULL || !finite3(b) || !finite3(j->m[0]) || !finite3(j->m[1]) ||
        !finite3(j->m[2])) {
        return KIN_EINVAL;
    }
    const double(*a)[3] = j->m;
    /* Cramer / adjugate: exact enough for 3x3 and branch-free. */
    double c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    double c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    double c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    double det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    if (!(fabs(det) >= 1e-9)) {
        return KIN_ESINGULAR;
    }
    double inv[3][3] = {
        {c00, a[0][2] * a[2][1] - a[0][1] * a[2][2], a[0][1] * a[1][2] - a[0][2] * a[1][1]},
        {c01, a[0][0] * a[2][2] - a[0][2] * a[2][0], a[0][2] * a[1][0] - a[0][0] * a[1][2]},
        {c02, a[0][1] * a[2][0] - a[0][0] * a[2][1], a[0][0] * a[1][1] - a[0][1] * a[1][0]},
    };
    for (int r = 0; r < 3; r++) {
        x[r] = (inv[r][0] * b[0] + inv[r][1] * b[1] + inv[r][2] * b[2]) / det;
    }
    return KIN_OK;
}

int kin_attitude(const double quat_wxyz[4], double g_m_s2, kin_att_t *out)
{
    if (out == NULL) {
        return KIN_EINVAL;
    }
    out->roll_rad = out->pitch_rad = out->yaw_rad = 0.0;
    zero33(&out->r_ht);
    zero3(out->g_trunk_m_s2);
    if (quat_wxyz == NULL || !isfinite(g_m_s2) || !(g_m_s2 >= 0.0)) {
        return KIN_EINVAL;
    }
    double n2 = 0.0;
    for (int i = 0; i < 4; i++) {
        n2 += quat_wxyz[i] * quat_wxyz[i];
    }
    if (!isfinite(n2) || !(n2 > 1e-12)) {
        return KIN_EINVAL;
    }
    double inv = 1.0 / sqrt(n2);
    double w = quat_wxyz[0] * inv, x = quat_wxyz[1] * inv;
    double y = quat_wxyz[2] * inv, z = quat_wxyz[3] * inv;
    /* third row of R (world <- trunk) = world z in trunk coordinates; yaw does not enter */
    double r20 = 2.0 * (x * z - w * y);
    double r21 = 2.0 * (y * z + w * x);
    double r22 = 1.0 - 2.0 * (x * x + y * y);
    double roll = atan2(r21, r22);
    double pitch = atan2(-r20, sqrt(r21 * r21 + r22 * r22));
    double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
    out->roll_rad = roll;
    out->pitch_rad = pitch;
    out->yaw_rad = atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z));
    /* Ry(pitch) Rx(roll) */
    out->r_ht.m[0][0] = cp;
    out->r_ht.m[0][1] = sp * sr;
    out->r_ht.m[0][2] = sp * cr;
    out->r_ht.m[1][0] = 0.0;
    out->r_ht.m[1][1] = cr;
    out->r_ht.m[1][2] = -sr;
    out->r_ht.m[2][0] = -sp;
    out->r_ht.m[2][1] = cp * sr;
    out->r_ht.m[2][2] = cp * cr;
    /* g_t = r_ht^T (0, 0, -g) */
    for (int c = 0; c < 3; c++) {
        out->g_trunk_m_s2[c] = -g_m_s2 * out->r_ht.m[2][c];
    }
    return KIN_OK;
}

int kin_attitude_ok(const kin_att_t *att)
{
    if (att == NULL || !finite3(att->g_trunk_m_s2) || !isfinite(att->roll_rad) ||
        !isfinite(att->pitch_rad)) {
        return 0;
    }
    for (int r = 0; r < 3; r++) {
        if (!finite3(att->r_ht.m[r])) {
            return 0;
        }
        const double *v = att->r_ht.m[r];
        double n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if (!(fabs(n2 - 1.0) < 1e-9)) {
            return 0;
        }
    }
    return 1;
}

void kin_trunk_to_h(const kin_att_t *att, const double v_t[3], double v_h[3])
{
    kin_mul_jv(&att->r_ht, v_t, v_h);
}

void kin_h_to_trunk(const kin_att_t *att, const double v_h[3], double v_t[3])
{
    kin_mul_jtf(&att->r_ht, v_h, v_t);
}
