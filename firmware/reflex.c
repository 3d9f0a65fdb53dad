#include "firmware/reflex.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define REFLEX_PI 3.14159265358979323846

static int refuse(char *err, size_t n, const char *what)
{
    if (err && n) {
        snprintf(err, n, "%s", what);
    }
    return -EINVAL;
}

static int pos_finite(double v)
{
    return isfinite(v) && v > 0.0;
}

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(reflex_config_t, key, field, def, lo, hi, unit, doc)
const param_t reflex_params[] = {
    P("reflex.r_max_m", r_max_m, 0.13, 0.01, 0.3, "m",
      "maximum retraction r_max at the start-up step height gait.step_height_m; an operator "
      "change of the step height scales it (the paper: 13 cm at Hs 9 cm)"),
    PARAM_DEG(reflex_config_t, "reflex.theta0_deg", theta0_rad, 135.0, 90.0, 180.0,
              "retraction angle theta0 in the X-Z plane (the paper: 135)"),
    P("reflex.t_ret_frac", t_ret_frac, 0.1, 0.01, 1.0, "",
      "retraction pulse t_ret as a fraction of the reflex duration t_rfx"),
    P("reflex.t_rfx_ratio", t_rfx_ratio, 1.0, 0.1, 5.0, "",
      "t_rfx = ratio * the swing time left at the trigger (shorter near the apex)"),
    P("reflex.t_rfx_min_s", t_rfx_min_s, 0.1, 0.02, 2.0, "s", "lower clamp of t_rfx"),
    P("reflex.t_rfx_max_s", t_rfx_max_s, 1.0, 0.02, 2.0, "s", "upper clamp of t_rfx"),
    P("reflex.min_lag_m", min_lag_m, 0.0, 0.0, 0.2, "m",
      "trigger only if the foot lags its reference in x by more than this (a blocked foot); 0: "
      "no lag needed (the default: with the legs' own dynamics out of the force estimate, "
      "grf.leg_dynamics, swing dynamics no longer read as 40-60 N impacts, and an impact on a "
      "face lags only once it has held the foot for a while)"),
    PARAM_END,
};
#undef P

void reflex_default_config(reflex_config_t *cfg)
{
    param_defaults(cfg, reflex_params);
    cfg->r_end_m = 1e-4;
}

int reflex_check_config(const reflex_config_t *c, char *err, size_t n)
{
    if (!c) {
        return refuse(err, n, "reflex config: NULL");
    }
    if (param_check(c, reflex_params, err, n)) {
        return -EINVAL;
    }
    if (c->t_rfx_max_s < c->t_rfx_min_s) {
        if (err && n) {
            snprintf(err, n, "reflex.t_rfx_max_s (%g) is below reflex.t_rfx_min_s (%g)",
                     c->t_rfx_max_s, c->t_rfx_min_s);
        }
        return -EINVAL;
    }
    if (!pos_finite(c->r_end_m) || c->r_end_m > 0.01) {
        return refuse(err, n, "reflex r_end_m: must be in (0, 0.01] m");
    }
    return 0;
}

int reflex_init(reflex_t *s, const reflex_config_t *cfg, char *err, size_t n)
{
    memset(s, 0, sizeof *s);
    reflex_default_config(&s->cfg);
    int rc = reflex_check_config(cfg, err, n);
    if (rc) {
        return rc;
    }
    s->cfg = *cfg;
    return 0;
}

void reflex_reset(reflex_t *s)
{
    reflex_config_t keep = s->cfg;
    memset(s, 0, sizeof *s);
    s->cfg = keep;
}

double reflex_schedule_t_rfx_s(const reflex_config_t *cfg, double alpha_rad, double swing_time_s)
{
    double left = alpha_rad / REFLEX_PI;
    left = left < 0.0 ? 0.0 : (left > 1.0 ? 1.0 : left);
    double t = cfg->t_rfx_ratio * swing_time_s * left;
    if (!(t >= cfg->t_rfx_min_s)) { /* also catches NaN */
        t = cfg->t_rfx_min_s;
    }
    return t > cfg->t_rfx_max_s ? cfg->t_rfx_max_s : t;
}

/* f(s) = (1 + s) e^{-s}: the unit step response of the double pole is (1 - f(p t)) / p^2. */
static double f_step(double s)
{
    return (1.0 + s) * exp(-s);
}

double reflex_force_for_peak(double t_rfx_s, double r_max_m, double t_ret_s, double *t_peak_s)
{
    if (!(pos_finite(t_rfx_s) && pos_finite(r_max_m) && pos_finite(t_ret_s))) {
        return NAN;
    }
    /* Derivation in firmware/README.md: r' = F [t e^{-pt} - (t - t_ret) e^{-p (t - t_ret)}]
     * vanishes at t_peak = t_ret / (1 - e^{-p t_ret}); r_max = F/p^2 [f(p(t_peak - t_ret)) -
     * f(p t_peak)]. expm1 keeps t_peak exact for short pulses. */
    double p = 4.6 / t_rfx_s;
    double tp = -t_ret_s / expm1(-p * t_ret_s);
    double a = f_step(p * (tp - t_ret_s)) - f_step(p * tp);
    if (t_peak_s) {
        *t_peak_s = tp;
    }
    return r_max_m * p * p / a;
}

int reflex_start(reflex_t *s, double t_rfx_s, double r_max_m, double theta0_rad, double t_ret_s,
                 char *err, size_t n)
{
    if (!pos_finite(t_rfx_s)) {
        return refuse(err, n, "reflex t_rfx: must be finite and > 0");
    }
    if (!pos_finite(r_max_m)) {
        return refuse(err, n, "reflex r_max: must be finite and > 0");
    }
    if (!isfinite(theta0_rad)) {
        return refuse(err, n, "reflex theta0: must be finite");
    }
    if (!pos_finite(t_ret_s)) {
        return refuse(err, n, "reflex t_ret: must be finite and > 0");
    }
    double tp = 0.0;
    double f = reflex_force_for_peak(t_rfx_s, r_max_m, t_ret_s, &tp);
    if (!pos_finite(f)) { /* extreme ratios under- or overflow */
        return refuse(err, n, "reflex t_ret: out of range for this t_rfx");
    }
    s->active = 1;
    s->p_1_s = 4.6 / t_rfx_s;
    s->f_m_s2 = f;
    s->t_ret_s = t_ret_s;
    s->t_peak_s = tp;
    s->t_rfx_s = t_rfx_s;
    s->r_max_m = r_max_m;
    s->t_s = 0.0;
    s->r_m = s->rd_m_s = s->thd_rad_s = 0.0;
    s->th_rad = theta0_rad;
    s->h_s = 0.0; /* p changed: recompute the transition */
    return 0;
}

/* Transition of the double pole -p over h (see reflex_t). */
static void transition(double p, double h, double phi[4], double gam[2])
{
    double e = exp(-p * h);
    double ph = p * h;
    phi[0] = e * (1.0 + ph);
    phi[1] = e * h;
    phi[2] = -e * p * ph;
    phi[3] = e * (1.0 - ph);
    gam[0] = -(expm1(-ph) + ph * e) / (p * p); /* 1 - (1+ph) e^{-ph}, without cancellation */
    gam[1] = e * h;
}

static void advance(const double phi[4], const double gam[2], double u, double *x, double *xd)
{
    double x0 = *x, v0 = *xd;
    *x = phi[0] * x0 + phi[1] * v0 + gam[0] * u;
    *xd = phi[2] * x0 + phi[3] * v0 + gam[1] * u;
}

void reflex_output(const reflex_t *s, reflex_out_t *out)
{
    memset(out, 0, sizeof *out);
    out->active = s->active;
    if (!s->active) {
        return;
    }
    double c = cos(s->th_rad), sn = sin(s->th_rad);
    out->r_m = s->r_m;
    out->theta_rad = s->th_rad;
    out->x_m = s->r_m * c;
    out->z_m = s->r_m * sn;
    out->xd_m_s = s->rd_m_s * c - s->r_m * sn * s->thd_rad_s;
    out->zd_m_s = s->rd_m_s * sn + s->r_m * c * s->thd_rad_s;
    out->t_s = s->t_s;
    out->t_rfx_s = s->t_rfx_s;
    out->r_max_m = s->r_max_m;
}

int reflex_step(reflex_t *s, const reflex_in_t *in, reflex_out_t *out, double dt_s)
{
    int started = 0, ended = 0;
    /* min_lag_m 0: no lag needed (an impact confirmed by its force alone) */
    int lags = s->cfg.min_lag_m <= 0.0 || in->lag_m > s->cfg.min_lag_m;
    if (in && in->trigger && !s->active && lags && pos_finite(in->swing_time_s) &&
        pos_finite(in->r_scale) && isfinite(in->alpha_rad)) {
        double t_rfx = reflex_schedule_t_rfx_s(&s->cfg, in->alpha_rad, in->swing_time_s);
        started = reflex_start(s, t_rfx, s->cfg.r_max_m * in->r_scale, s->cfg.theta0_rad,
                               s->cfg.t_ret_frac * t_rfx, NULL, 0) == 0;
    }
    if (!pos_finite(dt_s)) {
        reflex_output(s, out);
        out->started = started;
        return -EINVAL;
    }
    if (s->active) {
        double p = s->p_1_s;
        if (dt_s != s->h_s) {
            s->h_s = dt_s;
            transition(p, dt_s, s->phi, s->gam);
        }
        double t0 = s->t_s, t1 = t0 + dt_s;
        if (t0 < s->t_ret_s && t1 > s->t_ret_s) {
            /* The pulse ends inside this step: hold it for the first part only. Once per
             * reflex, so the two extra transitions (exp) are not a per-tick cost. */
            double h1 = s->t_ret_s - t0, phi1[4], gam1[2], phi2[4], gam2[2];
            transition(p, h1, phi1, gam1);
            transition(p, dt_s - h1, phi2, gam2);
            advance(phi1, gam1, s->f_m_s2, &s->r_m, &s->rd_m_s);
            advance(phi2, gam2, 0.0, &s->r_m, &s->rd_m_s);
        } else {
            advance(s->phi, s->gam, t0 < s->t_ret_s ? s->f_m_s2 : 0.0, &s->r_m, &s->rd_m_s);
        }
        advance(s->phi, s->gam, 0.0, &s->th_rad, &s->thd_rad_s);
        s->t_s = t1;
        if (t1 > s->t_peak_s && fabs(s->r_m) < s->cfg.r_end_m) {
            ended = 1;
        }
    }
    reflex_output(s, out);
    if (ended) { /* this tick still shows the last (tiny) sample; zero from the next one */
        s->active = 0;
        out->active = 0;
    }
    out->started = started;
    out->ended = ended;
    return 0;
}

/* ---- the swing modifier (swing.h) ------------------------------------------------------ */
static void sw_reset(void *self, const void *cfg)
{
    reflex_legs_t *s = self;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        reflex_init(&s->leg[l], cfg, NULL, 0); /* checked with the controller's config */
        memset(&s->out[l], 0, sizeof s->out[l]);
    }
}

static void sw_td_felt(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    reflex_legs_t *s = self;
    if (s->leg[leg].active) {
        reflex_reset(&s->leg[leg]);
        ctl_push_event(x->ev, x->t_us, CTL_EV_REFLEX_END, leg, "%s reflex end (touchdown)",
                       hyq_leg_name(leg));
    }
    memset(&s->out[leg], 0, sizeof s->out[leg]);
}

/* A frontal impact in the ascending swing of a foot that is blocked: it lags its reference.
 * Swing dynamics read as 40-60 N "impacts" too, but the foot follows its reference then. */
static void sw_tick(void *self, const void *cfg, swing_ctx_t *x, double dt_s)
{
    (void)cfg;
    reflex_legs_t *s = self;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        swing_leg_t *g = &x->leg[l];
        const cpg_leg_out_t *o = g->cpg;
        /* a reach-over swing lags on purpose; r_max follows the step height in use */
        reflex_in_t ri = {.trigger = g->impact && !g->intent->no_reflex && x->reflex_enable &&
                                     o->swing && !g->td_pending,
                          .alpha_rad = o->alpha_rad,
                          .swing_time_s = x->cpg->swing_time_s,
                          .r_scale = x->r_scale,
                          .lag_m = g->lag_m};
        reflex_out_t *ro = &s->out[l];
        reflex_step(&s->leg[l], &ri, ro, dt_s);
        if (ro->started) {
            double f = hypot(g->grf_h_n[0], g->grf_h_n[2]);
            ctl_event_t *e = ctl_push_event(
                x->ev, x->t_us, CTL_EV_REFLEX_START, l,
                "%s reflex: alpha %.0f beta %.0f deg, t_rfx %.2f s, %.0f N", hyq_leg_name(l),
                o->alpha_rad * 180.0 / REFLEX_PI, g->beta_rad * 180.0 / REFLEX_PI, ro->t_rfx_s, f);
            if (e) {
                e->value[0] = o->alpha_rad;
                e->value[1] = g->beta_rad;
                e->value[2] = ro->t_rfx_s;
                e->value[3] = f;
            }
            g->impact_taken = 1;
        }
        if (ro->ended) {
            ctl_push_event(x->ev, x->t_us, CTL_EV_REFLEX_END, l, "%s reflex end", hyq_leg_name(l));
        }
    }
}

static void sw_offset(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                      swing_offset_t *sum)
{
    (void)cfg;
    (void)x;
    const reflex_out_t *ro = &((const reflex_legs_t *)self)->out[leg];
    sum->p_m[0] += ro->x_m;
    sum->p_m[1] += ro->z_m;
    sum->v_m_s[0] += ro->xd_m_s;
    sum->v_m_s[1] += ro->zd_m_s;
}

const swing_mod_t reflex_swing = {
    .name = "reflex",
    .reset = sw_reset,
    .td_felt = sw_td_felt,
    .tick = sw_tick,
    .offset = sw_offset,
};
