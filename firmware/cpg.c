#include "firmware/cpg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define CPG_PI       3.14159265358979323846
#define CPG_MAX_H_S  0.001 /* RK4 substep: a h = 0.1 and w h < 0.07 for the allowed ranges */
#define CPG_SOFT_U   0.3   /* soft-landing shaping blended in over 0 < u < CPG_SOFT_U */
#define CPG_SIGM_SAT 36.0  /* |y| beyond: s(y) is 0 or 1 in double precision, skip exp() */

/* Trot coupling (LF, RF, LH, RH), Righetti & Ijspeert 2008. */
static const double trot_c[HYQ_N_LEGS][HYQ_N_LEGS] = {
    {0, -1, -1, 1}, {-1, 0, 1, -1}, {-1, 1, 0, -1}, {1, -1, -1, 0}};

static int refuse(char *err, size_t n, const char *what)
{
    if (err && n) {
        snprintf(err, n, "%s", what);
    }
    return -EINVAL;
}

static int in_range(double v, double lo, double hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

const param_t cpg_params[] = {
    PARAM_B(cpg_config_t, "cpg.soft_landing", soft_landing, 1,
            "swing lands at zero vertical speed (1) instead of the ellipse's ~1 m/s (0)"),
    PARAM_END,
};

void cpg_default_config(cpg_config_t *cfg)
{
    cfg->step_length_m = 0.029; /* 0.1 m/s at 1.7 Hz, Df 0.5 */
    cfg->step_height_m = 0.09;
    cfg->step_freq_hz = 1.7;
    cfg->duty_factor = 0.5;
    cfg->conv_gain_1_s = 100.0;
    cfg->coupling_gain_1_s = 0.5;
    cfg->sigmoid_b = 100.0;
    cfg->param_tau_s = 0.2;
    cfg->coupling_diffusive = 1;
    param_defaults(cfg, cpg_params);
}

int cpg_check_config(const cpg_config_t *c, char *err, size_t n)
{
    if (!c) {
        return refuse(err, n, "cpg config: NULL");
    }
    if (!(in_range(c->step_length_m, 0.0, 1.0) && c->step_length_m > 0.0)) {
        return refuse(err, n, "cpg step_length_m: must be in (0, 1] m");
    }
    if (!in_range(c->step_height_m, CPG_STEP_HEIGHT_MIN_M, CPG_STEP_HEIGHT_MAX_M)) {
        return refuse(err, n, "cpg step_height_m: must be in [0.01, 0.25] m");
    }
    if (!(in_range(c->step_freq_hz, 0.0, 5.0) && c->step_freq_hz > 0.0)) {
        return refuse(err, n, "cpg step_freq_hz: must be in (0, 5] Hz");
    }
    if (!in_range(c->duty_factor, 0.2, 0.9)) {
        return refuse(err, n, "cpg duty_factor: must be in [0.2, 0.9]");
    }
    if (!in_range(c->conv_gain_1_s, 1.0, 500.0)) {
        return refuse(err, n, "cpg conv_gain_1_s: must be in [1, 500] 1/s");
    }
    if (!in_range(c->coupling_gain_1_s, 0.0, 10.0)) {
        return refuse(err, n, "cpg coupling_gain_1_s: must be in [0, 10] 1/s");
    }
    if (!in_range(c->sigmoid_b, 5.0, 1000.0)) {
        return refuse(err, n, "cpg sigmoid_b: must be in [5, 1000]");
    }
    if (!in_range(c->param_tau_s, 0.0, 10.0)) {
        return refuse(err, n, "cpg param_tau_s: must be in [0, 10] s");
    }
    if (param_check(c, cpg_params, err, n)) {
        return -EINVAL;
    }
    if (c->coupling_diffusive != 0 && c->coupling_diffusive != 1) {
        return refuse(err, n, "cpg coupling_diffusive: must be 0 or 1");
    }
    return 0;
}

double cpg_speed_m_s(const cpg_config_t *cfg)
{
    return cfg->step_length_m * cfg->step_freq_hz / cfg->duty_factor;
}

double cpg_step_length_for_speed(double speed_m_s, double duty_factor, double step_freq_hz)
{
    return speed_m_s * duty_factor / step_freq_hz;
}

double cpg_swing_time_s(const cpg_config_t *cfg)
{
    return (1.0 - cfg->duty_factor) / cfg->step_freq_hz;
}

/* ---- oscillator ------------------------------------------------------------------------- */
typedef struct {
    double a, kc, b, w_st, ratio; /* w_st = pi f / Df, ratio = Df / (1 - Df) */
    double self;                  /* 3 (diffusive coupling) or 0 (the notes' form) */
} rhs_par_t;

static double sigm(double y)
{
    if (y > CPG_SIGM_SAT) {
        return 1.0;
    }
    if (y < -CPG_SIGM_SAT) {
        return 0.0;
    }
    return 1.0 / (1.0 + exp(-y));
}

static void rhs(const rhs_par_t *p, const double *u, const double *v, double *du, double *dv)
{
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        double rho = 1.0 - u[i] * u[i] - v[i] * v[i];
        double s1 = sigm(p->b * v[i]); /* s(-y) = 1 - s(y) */
        double w = p->w_st * (p->ratio * s1 + (1.0 - s1));
        double c = 0.0;
        for (int j = 0; j < HYQ_N_LEGS; j++) {
            c += trot_c[i][j] * v[j];
        }
        du[i] = p->a * rho * u[i] + w * v[i];
        dv[i] = p->a * rho * v[i] - w * u[i] + p->kc * (c - p->self * v[i]);
    }
}

static void rk4(const rhs_par_t *p, double *u, double *v, double h)
{
    enum { N = HYQ_N_LEGS };
    double k1u[N], k1v[N], k2u[N], k2v[N], k3u[N], k3v[N], k4u[N], k4v[N], tu[N], tv[N];
    rhs(p, u, v, k1u, k1v);
    for (int i = 0; i < N; i++) {
        tu[i] = u[i] + 0.5 * h * k1u[i];
        tv[i] = v[i] + 0.5 * h * k1v[i];
    }
    rhs(p, tu, tv, k2u, k2v);
    for (int i = 0; i < N; i++) {
        tu[i] = u[i] + 0.5 * h * k2u[i];
        tv[i] = v[i] + 0.5 * h * k2v[i];
    }
    rhs(p, tu, tv, k3u, k3v);
    for (int i = 0; i < N; i++) {
        tu[i] = u[i] + h * k3u[i];
        tv[i] = v[i] + h * k3v[i];
    }
    rhs(p, tu, tv, k4u, k4v);
    for (int i = 0; i < N; i++) {
        u[i] += h / 6.0 * (k1u[i] + 2.0 * k2u[i] + 2.0 * k3u[i] + k4u[i]);
        v[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

static rhs_par_t rhs_params(const cpg_t *s)
{
    rhs_par_t p;
    p.a = s->cfg.conv_gain_1_s;
    p.kc = s->cfg.coupling_gain_1_s;
    p.b = s->cfg.sigmoid_b;
    p.w_st = CPG_PI * s->f_hz / s->df;
    p.ratio = s->df / (1.0 - s->df);
    p.self = s->cfg.coupling_diffusive ? 3.0 : 0.0;
    return p;
}

/* ---- output shaping ----------------------------------------------------------------------- */
static double smooth3(double t)
{
    return t * t * (3.0 - 2.0 * t);
}

static double dsmooth3(double t)
{
    return 6.0 * t * (1.0 - t);
}

/* Oscillator height, normalised, with the soft-landing shaping (weight sl) and its rate. */
static void shaped_v(double u, double v, double du, double dv, double sl, double dsl, double *zn,
                     double *dzn)
{
    double wu = 0.0, dwu = 0.0;
    if (u >= CPG_SOFT_U) {
        wu = 1.0;
    } else if (u > 0.0) {
        wu = smooth3(u / CPG_SOFT_U);
        dwu = dsmooth3(u / CPG_SOFT_U) / CPG_SOFT_U;
    }
    double av = fabs(v), sv = v, dsv = 1.0;
    if (av <= 1.0) {
        sv = (v < 0.0 ? -1.0 : 1.0) * av * av * (3.0 - 2.0 * av);
        dsv = 6.0 * av * (1.0 - av);
    }
    double m = sl * wu;
    *zn = v + m * (sv - v);
    *dzn = dv + m * (dsv - 1.0) * dv + (sl * dwu * du + dsl * wu) * (sv - v);
}

/* atan2 in (-pi, pi] without libm (a libm atan2 cost 64 ns here, a third of the tick):
 * octant reduction, then atan(t) = pi/6 + atan((sqrt3 t - 1) / (sqrt3 + t)) above
 * tan(pi/12), then the odd series to t^11 on |t| <= tan(pi/12) = 0.268 (next term
 * t^13 / 13 < 3e-9 rad). Exact at 0, +-pi/2 and pi, so the contact areas' limits are. */
static double cpg_atan2(double y, double x)
{
    double ax = fabs(x), ay = fabs(y);
    if (ax == 0.0 && ay == 0.0) {
        return 0.0;
    }
    int swap = ay > ax;
    double t = swap ? ax / ay : ay / ax, base = 0.0;
    if (t > 0.26794919243112270) { /* 2 - sqrt(3) */
        t = (1.7320508075688772 * t - 1.0) / (1.7320508075688772 + t);
        base = CPG_PI / 6.0;
    }
    double t2 = t * t;
    double a =
        base +
        t * (1.0 + t2 * (-1.0 / 3 + t2 * (1.0 / 5 + t2 * (-1.0 / 7 + t2 * (1.0 / 9 - t2 / 11)))));
    if (swap) {
        a = CPG_PI / 2.0 - a;
    }
    if (x < 0.0) {
        a = CPG_PI - a;
    }
    return y < 0.0 ? -a : a;
}

/* Clockwise phase distance of the normalised state to the apex, in [0, 2 pi). */
static double apex_dist(double u, double v)
{
    double d = cpg_atan2(v, u) - CPG_PI / 2.0;
    return d < 0.0 ? d + 2.0 * CPG_PI : d;
}

static void set_leg_out(cpg_leg_out_t *o, double x, double z, double xd, double zd, int swing)
{
    o->x_m = x;
    o->z_m = z;
    o->xd_m_s = xd;
    o->zd_m_s = zd;
    o->alpha_rad = cpg_atan2(z, x);
    o->swing = swing;
}

static void fill_common(const cpg_t *s, cpg_out_t *out)
{
    out->speed_m_s = s->ls_m * s->f_hz / s->df;
    out->swing_time_s = (1.0 - s->df) / s->f_hz;
    out->step_length_m = s->ls_m;
    out->step_height_m = s->hs_m;
    out->step_freq_hz = s->f_hz;
    out->duty_factor = s->df;
}

/* ---- public ----------------------------------------------------------------------------- */
int cpg_set_phases(cpg_t *s, const double phase_rad[HYQ_N_LEGS])
{
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        if (!isfinite(phase_rad[i])) {
            return -EINVAL;
        }
    }
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        double u = cos(phase_rad[i]), v = sin(phase_rad[i]);
        s->u[i] = u;
        s->v[i] = v;
        s->swing[i] = cpg_atan2(v, u) > 0.0; /* (0, pi]: pi (lift-off) swings, 0 (touchdown) not */
        s->blend_dx_m[i] = s->blend_dz_m[i] = s->blend_d0_rad[i] = 0.0;
        s->zo_prev_m[i] = s->hs_m * v;
        if (s->swing[i]) {
            double zn, dzn;
            shaped_v(u, v, 0.0, 0.0, s->sl, 0.0, &zn, &dzn);
            s->x_prev_m[i] = 0.5 * s->ls_m * u;
            s->z_prev_m[i] = s->hs_m * zn;
        } else {
            s->z_td_m[i] = 0.0;
            s->x_st_m[i] = 0.5 * s->ls_m * u;
            s->x_prev_m[i] = s->x_st_m[i];
            s->z_prev_m[i] = 0.0;
        }
    }
    return 0;
}

int cpg_init(cpg_t *s, const cpg_config_t *cfg, char *err, size_t n)
{
    memset(s, 0, sizeof *s);
    cpg_config_t c;
    cpg_default_config(&c);
    int rc = cpg_check_config(cfg, err, n);
    if (rc == 0) {
        c = *cfg;
    }
    s->cfg = c;
    s->ls_m = c.step_length_m;
    s->hs_m = c.step_height_m;
    s->f_hz = c.step_freq_hz;
    s->df = c.duty_factor;
    s->sl = c.soft_landing ? 1.0 : 0.0;
    const double ph[HYQ_N_LEGS] = {CPG_PI, 0.0, 0.0, CPG_PI}; /* LF, RF, LH, RH */
    cpg_set_phases(s, ph);
    return rc;
}

void cpg_reset(cpg_t *s)
{
    cpg_config_t keep = s->cfg;
    cpg_init(s, &keep, NULL, 0); /* s->cfg was checked when it was set */
}

int cpg_set_config(cpg_t *s, const cpg_config_t *cfg, char *err, size_t n)
{
    int rc = cpg_check_config(cfg, err, n);
    if (rc == 0) {
        s->cfg = *cfg;
    }
    return rc;
}

/* Touchdown: the force was measured with the previous reference commanded, so the stance line
 * starts there. */
static void take_touchdowns(cpg_t *s, const cpg_in_t *in, int td_now[HYQ_N_LEGS])
{
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        td_now[i] = 0;
        if (in && in->touchdown[i] && s->swing[i]) {
            s->swing[i] = 0;
            s->z_td_m[i] = s->z_prev_m[i];
            s->x_st_m[i] = s->x_prev_m[i];
            s->blend_dx_m[i] = s->blend_dz_m[i] = s->blend_d0_rad[i] = 0.0;
            s->rear_seen[i] = 0;
            td_now[i] = 1;
        }
    }
}

/* The rates of the smoothed parameters (for the velocities). */
typedef struct {
    double dls, dhs, dsl;
} param_rates_t;

/* Parameters: first-order approach (backward Euler, no exp), then the oscillators over dt_s in
 * RK4 substeps; du, dv: their rates at the end. */
static param_rates_t advance(cpg_t *s, double dt_s, double du[HYQ_N_LEGS], double dv[HYQ_N_LEGS])
{
    double k = dt_s / (s->cfg.param_tau_s + dt_s);
    double ls0 = s->ls_m, hs0 = s->hs_m, sl0 = s->sl;
    s->ls_m += k * (s->cfg.step_length_m - s->ls_m);
    s->hs_m += k * (s->cfg.step_height_m - s->hs_m);
    s->f_hz += k * (s->cfg.step_freq_hz - s->f_hz);
    s->df += k * (s->cfg.duty_factor - s->df);
    s->sl += k * ((s->cfg.soft_landing ? 1.0 : 0.0) - s->sl);
    param_rates_t r = {(s->ls_m - ls0) / dt_s, (s->hs_m - hs0) / dt_s, (s->sl - sl0) / dt_s};

    rhs_par_t p = rhs_params(s);
    int nsub = (int)ceil(dt_s / CPG_MAX_H_S - 1e-9);
    if (nsub < 1) {
        nsub = 1;
    }
    double h = dt_s / nsub;
    for (int j = 0; j < nsub; j++) {
        rk4(&p, s->u, s->v, h);
    }
    rhs(&p, s->u, s->v, du, dv);
    return r;
}

/* Stance: along the stance line; lift-off when the oscillator, rising on its rear half, is at or
 * above the stance line (normally the tick it crosses it; a line at or below the bottom of the
 * cycle lets go as soon as the oscillator rises, instead of holding the stance). */
static void stance_leg(cpg_t *s, int i, int td_now, double u, double v, double xo, double zo,
                       double vf, double dt_s, cpg_leg_out_t *o)
{
    s->x_st_m[i] -= vf * dt_s;
    if (u < 0.0) {
        s->rear_seen[i] = 1;
    }
    /* Safety net: a line the oscillator never reaches (above its rear half) lets go when the
     * oscillator passes the apex. */
    int over_apex = s->rear_seen[i] && u >= 0.0 && v > 0.0;
    if (!td_now && ((u < 0.0 && zo > s->zo_prev_m[i] && zo >= s->z_td_m[i]) || over_apex)) {
        s->swing[i] = 1;
        o->liftoff = 1;
        s->blend_dx_m[i] = s->x_st_m[i] - xo;
        s->blend_dz_m[i] = s->z_td_m[i] - zo;
        s->blend_d0_rad[i] = apex_dist(u, v);
    }
}

/* Swing: the oscillator, and the gap from the stance at lift-off faded out up to the apex. */
static void swing_leg(cpg_t *s, int i, double u, double v, double du, double dv, double x, double z,
                      double xd, double zd, cpg_leg_out_t *o)
{
    if (s->blend_d0_rad[i] > 0.0) {
        double d = apex_dist(u, v);
        if (d > s->blend_d0_rad[i]) { /* passed the apex: the gap is gone */
            s->blend_dx_m[i] = s->blend_dz_m[i] = s->blend_d0_rad[i] = 0.0;
        } else {
            double t = d / s->blend_d0_rad[i];
            double ddot = (u * dv - v * du) / (u * u + v * v); /* phase rate */
            double wb = smooth3(t), dwb = dsmooth3(t) * ddot / s->blend_d0_rad[i];
            x += s->blend_dx_m[i] * wb;
            z += s->blend_dz_m[i] * wb;
            xd += s->blend_dx_m[i] * dwb;
            zd += s->blend_dz_m[i] * dwb;
        }
    }
    set_leg_out(o, x, z, xd, zd, 1);
}

int cpg_step(cpg_t *s, const cpg_in_t *in, cpg_out_t *out, double dt_s)
{
    if (!(isfinite(dt_s) && dt_s > 0.0)) {
        for (int i = 0; i < HYQ_N_LEGS; i++) {
            memset(&out->leg[i], 0, sizeof out->leg[i]);
            set_leg_out(&out->leg[i], s->x_prev_m[i], s->z_prev_m[i], 0.0, 0.0, s->swing[i]);
        }
        fill_common(s, out);
        return -EINVAL;
    }
    int td_now[HYQ_N_LEGS];
    take_touchdowns(s, in, td_now);
    double du[HYQ_N_LEGS], dv[HYQ_N_LEGS];
    param_rates_t r = advance(s, dt_s, du, dv);

    double vf = s->ls_m * s->f_hz / s->df;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        cpg_leg_out_t *o = &out->leg[i];
        memset(o, 0, sizeof *o);
        double u = s->u[i], v = s->v[i];
        double zn, dzn;
        shaped_v(u, v, du[i], dv[i], s->sl, r.dsl, &zn, &dzn);
        double xo = 0.5 * s->ls_m * u, dxo = 0.5 * (s->ls_m * du[i] + r.dls * u);
        double zo = s->hs_m * zn, dzo = s->hs_m * dzn + r.dhs * zn;
        if (!s->swing[i]) {
            stance_leg(s, i, td_now[i], u, v, xo, zo, vf, dt_s, o);
        }
        s->zo_prev_m[i] = zo;
        if (s->swing[i]) {
            swing_leg(s, i, u, v, du[i], dv[i], xo, zo, dxo, dzo, o);
        } else {
            set_leg_out(o, s->x_st_m[i], s->z_td_m[i], -vf, 0.0, 0);
        }
        o->touchdown = td_now[i];
        s->x_prev_m[i] = o->x_m;
        s->z_prev_m[i] = o->z_m;
    }
    fill_common(s, out);
    return 0;
}
