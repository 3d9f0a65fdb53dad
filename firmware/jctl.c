#include "firmware/jctl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

#define JCTL_SAFE_KD_FALLBACK 10.0

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(jctl_config_t, key, field, def, lo, hi, unit, doc)
const param_t jctl_params[] = {
    P("jctl.kp_haa_nm_rad", kp_nm_rad[0], 400.0, 0.0, 2000.0, "N m/rad",
      "joint PD position gain, HAA (notes: 300-600 best)"),
    P("jctl.kp_hfe_nm_rad", kp_nm_rad[1], 400.0, 0.0, 2000.0, "N m/rad",
      "joint PD position gain, HFE"),
    P("jctl.kp_kfe_nm_rad", kp_nm_rad[2], 400.0, 0.0, 2000.0, "N m/rad",
      "joint PD position gain, KFE"),
    P("jctl.kd_haa_nm_s_rad", kd_nm_s_rad[0], 30.0, 0.0, 100.0, "N m s/rad",
      "joint PD damping, HAA (10 gave 14 deg of roll on flat ground, 30 gives 8)"),
    P("jctl.kd_hfe_nm_s_rad", kd_nm_s_rad[1], 30.0, 0.0, 100.0, "N m s/rad",
      "joint PD damping, HFE"),
    P("jctl.kd_kfe_nm_s_rad", kd_nm_s_rad[2], 30.0, 0.0, 100.0, "N m s/rad",
      "joint PD damping, KFE"),
    P("jctl.qd_filter_s", qd_filter_s, 0.01, 0.0, 0.1, "s",
      "low-pass time constant on the desired joint velocity (reference steps gave 190-340 N m "
      "knee spikes unfiltered)"),
    P("jctl.tau_max_nm", tau_max_nm, HYQ_TORQUE_LIMIT_NM, 1.0, HYQ_TORQUE_LIMIT_NM, "N m",
      "joint torque saturation (PD + feed-forward)"),
    P("jctl.limit_margin_rad", limit_margin_rad, 0.0, 0.0, 0.3, "rad",
      "position references are kept this far inside the URDF joint ranges; beyond it a soft "
      "spring pushes back"),
    P("safety.stale_timeout_s", timeout_s, 0.05, 0.0005, 1.0, "s",
      "no new state sample for this long, or samples further apart: safe command"),
    PARAM_I(jctl_config_t, "safety.max_seq_gap", max_seq_gap, 50, 1, 1000, "",
            "state samples lost in a row (seq jump) beyond this: safe command"),
    PARAM_END,
};
#undef P

void jctl_default_config(jctl_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    param_defaults(cfg, jctl_params);
    cfg->limit_k_nm_rad = 1000.0;
    cfg->safe_kd_nm_s_rad = 10.0;
    cfg->latch_safe = 1;
}

static int in(double v, double lo, double hi)
{
    return v >= lo && v <= hi; /* false for NaN */
}

static int fail(char *err, size_t n, const char *field)
{
    if (err != NULL && n > 0) {
        snprintf(err, n, "jctl.%s out of range", field);
    }
    return -EINVAL;
}

int jctl_check_config(const jctl_config_t *cfg, char *err, size_t n)
{
    if (cfg == NULL) {
        return fail(err, n, "config (NULL)");
    }
    if (param_check(cfg, jctl_params, err, n)) {
        return -EINVAL;
    }
    if (!in(cfg->limit_k_nm_rad, 0.0, 10000.0)) {
        return fail(err, n, "limit_k_nm_rad");
    }
    if (!in(cfg->safe_kd_nm_s_rad, 0.0, 200.0)) {
        return fail(err, n, "safe_kd_nm_s_rad");
    }
    if (cfg->latch_safe != 0 && cfg->latch_safe != 1) {
        return fail(err, n, "latch_safe");
    }
    if (err != NULL && n > 0) {
        err[0] = '\0';
    }
    return 0;
}

void jctl_init(jctl_t *s)
{
    if (s == NULL) {
        return;
    }
    s->have_prev = 0;
    s->prev_t_us = 0;
    s->prev_seq = 0;
    s->cmd_seq = 0;
    s->safe = 0;
    s->reason = 0;
    s->latched = 0;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        s->qd_filt_rad_s[i] = 0.0;
    }
    s->sat_mask = 0;
    s->limit_mask = 0;
    s->n_safe = 0;
}

void jctl_reset(jctl_t *s)
{
    if (s == NULL) {
        return;
    }
    s->have_prev = 0;
    s->latched = 0;
}

void jctl_safe_command(const jctl_config_t *cfg, int64_t seq, int64_t state_seq, hyq_cmd_t *cmd)
{
    if (cmd == NULL) {
        return;
    }
    double kd = JCTL_SAFE_KD_FALLBACK;
    if (cfg != NULL && in(cfg->safe_kd_nm_s_rad, 0.0, 200.0)) {
        kd = cfg->safe_kd_nm_s_rad;
    }
    cmd->seq = seq;
    cmd->state_seq = state_seq;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        cmd->mode[i] = HYQ_MODE_SAFE;
        cmd->q_des_rad[i] = 0.0;
        cmd->qd_des_rad_s[i] = 0.0;
        cmd->tau_ff_nm[i] = 0.0;
        cmd->kp_nm_rad[i] = 0.0;
        cmd->kd_nm_s_rad[i] = kd;
    }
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

uint32_t jctl_check_state(const hyq_state_t *st)
{
    if (st == NULL) {
        return JCTL_R_STATE;
    }
    int ok = all_finite(st->q_rad, HYQ_N_JOINTS) && all_finite(st->qd_rad_s, HYQ_N_JOINTS) &&
             all_finite(st->tau_nm, HYQ_N_JOINTS) && all_finite(st->imu_quat_wxyz, 4) &&
             all_finite(st->imu_gyro_rad_s, 3) && all_finite(st->imu_acc_m_s2, 3);
    uint32_t r = ok ? 0u : JCTL_R_STATE;
    if (st->fault_mask != 0) {
        r |= JCTL_R_FAULT;
    }
    return r;
}

/* Freshness against the previous accepted sample and the controller clock. */
static uint32_t check_time(const jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st,
                           int64_t now_us)
{
    uint32_t r = 0;
    double timeout_us = cfg->timeout_s * 1e6;
    double age_us = (double)now_us - (double)st->t_us;
    if (!(fabs(age_us) <= timeout_us)) {
        r |= JCTL_R_TIMEOUT;
    }
    /* the very same sample again (the backend had nothing new): held while young enough */
    int same = s->have_prev && st->t_us == s->prev_t_us && st->seq == s->prev_seq;
    if (s->have_prev && !same) {
        if (st->t_us <= s->prev_t_us || st->seq <= s->prev_seq) {
            r |= JCTL_R_STALE;
        } else {
            if ((double)st->seq - (double)s->prev_seq > (double)cfg->max_seq_gap) {
                r |= JCTL_R_SEQ_GAP;
            }
            if ((double)st->t_us - (double)s->prev_t_us > timeout_us) {
                r |= JCTL_R_TIMEOUT;
            }
        }
    }
    return r;
}

static uint32_t go_safe(jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st, uint32_t reason,
                        hyq_cmd_t *cmd)
{
    s->cmd_seq++;
    jctl_safe_command(reason & JCTL_R_CONFIG ? NULL : cfg, s->cmd_seq, st ? st->seq : -1, cmd);
    s->safe = 1;
    s->reason = reason;
    s->sat_mask = 0;
    s->limit_mask = 0;
    s->n_safe++;
    /* the filter restarts from the reference when control resumes */
    s->have_prev = s->have_prev && !(reason & (JCTL_R_TIMEOUT | JCTL_R_SEQ_GAP));
    if (cfg != NULL && !(reason & JCTL_R_CONFIG) && cfg->latch_safe) {
        s->latched |= reason & ~(uint32_t)JCTL_R_LATCHED;
    }
    return reason;
}

const char *jctl_reason_text(uint32_t reason)
{
    static const char *const names[] = {
        "invalid config",     "non-finite state", "non-finite reference",
        "non-finite torque",  "joint fault",      "stale state",
        "state sequence gap", "state timeout",    "latched",
    };
    for (unsigned i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (reason & (1u << i)) {
            return names[i];
        }
    }
    return "none";
}

/* Why this state and reference cannot be answered (0: they can). */
static uint32_t refusal(jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st,
                        const jctl_ref_t *ref, int64_t now_us)
{
    uint32_t reason = jctl_check_state(st);
    if (ref == NULL || !all_finite(ref->q_des_rad, HYQ_N_JOINTS) ||
        !all_finite(ref->qd_des_rad_s, HYQ_N_JOINTS) || !all_finite(ref->tau_ff_nm, HYQ_N_JOINTS)) {
        reason |= JCTL_R_REF;
    }
    if (st != NULL) {
        reason |= check_time(s, cfg, st, now_us);
    }
    if (s->latched) {
        reason |= JCTL_R_LATCHED;
    }
    return reason;
}

/* One joint's torque: PD on the reference kept inside the range by the margin (its rate
 * filtered with gain a, within the URDF limit), a spring back from beyond it, saturation.
 * *qdes, *qdf: the position and rate used; sat, lim: its bit set when saturated, at a limit. */
static double joint_torque(const jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st,
                           const jctl_ref_t *ref, int i, double a, double *qdes, double *qdf,
                           uint32_t *sat, uint32_t *lim)
{
    hyq_range_t r = hyq_joint_range(i);
    const double m = cfg->limit_margin_rad;
    double lo = r.lower_rad + m, hi = r.upper_rad - m;
    double f = s->have_prev ? s->qd_filt_rad_s[i] : ref->qd_des_rad_s[i];
    f = (a >= 1.0) ? ref->qd_des_rad_s[i] : f + a * (ref->qd_des_rad_s[i] - f);
    /* never ask for more than the URDF velocity limit */
    f = fmax(-HYQ_VELOCITY_LIMIT_RAD_S, fmin(HYQ_VELOCITY_LIMIT_RAD_S, f));
    *qdf = f;
    double qd_use = f;
    double qt = ref->q_des_rad[i];
    if (qt > hi) {
        qt = hi;
        qd_use = fmin(qd_use, 0.0);
    } else if (qt < lo) {
        qt = lo;
        qd_use = fmax(qd_use, 0.0);
    }
    *qdes = qt;
    double q = st->q_rad[i];
    double t = ref->tau_ff_nm[i] + cfg->kp_nm_rad[i % 3] * (qt - q) +
               cfg->kd_nm_s_rad[i % 3] * (qd_use - st->qd_rad_s[i]);
    if (q > hi) {
        t = fmin(t, 0.0) - cfg->limit_k_nm_rad * (q - hi);
        *lim |= 1u << i;
    } else if (q < lo) {
        t = fmax(t, 0.0) + cfg->limit_k_nm_rad * (lo - q);
        *lim |= 1u << i;
    }
    if (!isfinite(t)) {
        return t; /* an overflow is refused, not saturated: the caller goes safe */
    }
    if (t > cfg->tau_max_nm) {
        t = cfg->tau_max_nm;
        *sat |= 1u << i;
    } else if (t < -cfg->tau_max_nm) {
        t = -cfg->tau_max_nm;
        *sat |= 1u << i;
    }
    return t;
}

uint32_t jctl_step(jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st,
                   const jctl_ref_t *ref, int64_t now_us, hyq_cmd_t *cmd)
{
    if (s == NULL || cmd == NULL) {
        if (cmd != NULL) {
            jctl_safe_command(NULL, 0, st ? st->seq : -1, cmd);
        }
        return JCTL_R_STATE;
    }
    if (jctl_check_config(cfg, NULL, 0) != 0) {
        return go_safe(s, cfg, st, JCTL_R_CONFIG, cmd);
    }
    uint32_t reason = refusal(s, cfg, st, ref, now_us);
    if (reason) {
        return go_safe(s, cfg, st, reason, cmd);
    }

    /* filter gain from the real sample spacing (first sample: take the reference as is) */
    double a = 1.0;
    if (s->have_prev && cfg->qd_filter_s > 0.0) {
        double dt = ((double)st->t_us - (double)s->prev_t_us) * 1e-6;
        a = dt / (cfg->qd_filter_s + dt);
    }
    double tau[HYQ_N_JOINTS], qdes[HYQ_N_JOINTS], qdf[HYQ_N_JOINTS];
    uint32_t sat = 0, lim = 0;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        tau[i] = joint_torque(s, cfg, st, ref, i, a, &qdes[i], &qdf[i], &sat, &lim);
        if (!isfinite(tau[i])) {
            return go_safe(s, cfg, st, JCTL_R_OUTPUT, cmd);
        }
    }

    s->cmd_seq++;
    cmd->seq = s->cmd_seq;
    cmd->state_seq = st->seq;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        s->qd_filt_rad_s[i] = qdf[i];
        cmd->mode[i] = HYQ_MODE_TORQUE;
        cmd->q_des_rad[i] = qdes[i];
        cmd->qd_des_rad_s[i] = qdf[i];
        cmd->tau_ff_nm[i] = tau[i];
        cmd->kp_nm_rad[i] = 0.0;
        cmd->kd_nm_s_rad[i] = 0.0;
    }
    s->have_prev = 1;
    s->prev_t_us = st->t_us;
    s->prev_seq = st->seq;
    s->safe = 0;
    s->reason = 0;
    s->sat_mask = sat;
    s->limit_mask = lim;
    return 0;
}
