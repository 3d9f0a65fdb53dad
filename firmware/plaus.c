/* plaus: physical plausibility of a state sample. See plaus.h. */
#include "firmware/plaus.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int in_range(double v, double lo, double hi)
{
    return v >= lo && v <= hi; /* false for NaN */
}

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(plaus_config_t, key, field, def, lo, hi, unit, doc)
#define I(key, field, def, lo, hi, doc) PARAM_I(plaus_config_t, key, field, def, lo, hi, "", doc)
const param_t plaus_params[] = {
    P("plaus.q_margin_rad", q_margin_rad, 0.2, 0.0, 1.0, "rad",
      "a joint angle this far outside its URDF range is not a reading (dropped)"),
    P("plaus.qd_max_rad_s", qd_max_rad_s, 30.0, 0.1, 100.0, "rad/s",
      "a joint velocity beyond this is not a reading (the URDF limit is 12; impacts read higher)"),
    P("plaus.tau_max_nm", tau_max_nm, 400.0, 1.0, 1000.0, "N m",
      "a measured torque beyond this is not a reading (the valves give at most 150)"),
    P("plaus.quat_norm_tol", quat_norm_tol, 0.02, 0.001, 0.5, "",
      "the IMU quaternion's norm must be within 1 +- this"),
    P("plaus.gyro_max_rad_s", gyro_max_rad_s, 35.0, 0.1, 100.0, "rad/s",
      "an angular rate beyond this (2000 deg/s, a common IMU range) is not a reading"),
    P("plaus.acc_max_m_s2", acc_max_m_s2, 160.0, 1.0, 1000.0, "m/s^2",
      "a specific force beyond this (16 g) is not a reading"),
    P("plaus.q_jump_rad", q_jump_rad, 0.03, 0.001, 1.0, "rad",
      "a joint's angle may differ from what its velocity says by this per sample"),
    P("plaus.imu_jump_rad", imu_jump_rad, 0.05, 0.001, 1.0, "rad",
      "the orientation may turn by this more per sample than the gyro says"),
    I("plaus.stuck_ticks", stuck_ticks, 50, 2, 10000,
      "samples with a joint's q, qd and tau exactly repeated (while its command moved by "
      "plaus.stuck_cmd_nm) before the board counts as frozen: a fault"),
    P("plaus.stuck_cmd_nm", stuck_cmd_nm, 5.0, 0.0, 1000.0, "N m",
      "how far the commanded torque must move meanwhile for a repeat to count as frozen"),
    P("plaus.imu_stuck_q_rad", imu_stuck_q_rad, 0.02, 0.0, 1.0, "rad",
      "an IMU repeating itself for plaus.stuck_ticks while a joint moved this far: frozen"),
    I("plaus.drop_max", drop_max, 20, 1, 1000,
      "implausible samples in a row before that is a fault (fewer: each dropped, the last good "
      "one used)"),
    PARAM_END,
};
#undef P
#undef I

void plaus_default_config(plaus_config_t *cfg)
{
    param_defaults(cfg, plaus_params);
}

int plaus_check_config(const plaus_config_t *cfg, char *err, size_t n)
{
    if (!cfg) {
        if (err && n) {
            snprintf(err, n, "plaus: no config");
        }
        return -EINVAL;
    }
    return param_check(cfg, plaus_params, err, n);
}

void plaus_init(plaus_t *s)
{
    memset(s, 0, sizeof *s);
}

void plaus_reset(plaus_t *s)
{
    uint32_t dropped = s->n_dropped, faults = s->n_faults;
    plaus_init(s);
    s->n_dropped = dropped;
    s->n_faults = faults;
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static double quat_norm(const double q[4])
{
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

/* The instant checks. *joint: the first joint out of range. */
static uint32_t check_sample(const plaus_config_t *cfg, const hyq_state_t *st, int *joint)
{
    uint32_t r = 0;
    for (int j = HYQ_N_JOINTS - 1; j >= 0; j--) {
        hyq_range_t rg = hyq_joint_range(j);
        uint32_t rj = 0;
        if (!in_range(st->q_rad[j], rg.lower_rad - cfg->q_margin_rad,
                      rg.upper_rad + cfg->q_margin_rad)) {
            rj |= PLAUS_R_Q_RANGE;
        }
        if (!(fabs(st->qd_rad_s[j]) <= cfg->qd_max_rad_s)) {
            rj |= PLAUS_R_QD_RANGE;
        }
        if (!(fabs(st->tau_nm[j]) <= cfg->tau_max_nm)) {
            rj |= PLAUS_R_TAU_RANGE;
        }
        if (rj) {
            r |= rj;
            *joint = j; /* scanning down: ends on the lowest */
        }
    }
    if (!(fabs(quat_norm(st->imu_quat_wxyz) - 1.0) <= cfg->quat_norm_tol)) {
        r |= PLAUS_R_QUAT;
    }
    if (!(norm3(st->imu_gyro_rad_s) <= cfg->gyro_max_rad_s) ||
        !(norm3(st->imu_acc_m_s2) <= cfg->acc_max_m_s2)) {
        r |= PLAUS_R_IMU_RANGE;
    }
    return r;
}

/* Against the last accepted sample, dt apart. */
static uint32_t check_jumps(const plaus_config_t *cfg, const hyq_state_t *p, const hyq_state_t *st,
                            double dt_s, int *joint)
{
    uint32_t r = 0;
    for (int j = HYQ_N_JOINTS - 1; j >= 0; j--) {
        double moved = st->q_rad[j] - p->q_rad[j];
        double expect = 0.5 * (st->qd_rad_s[j] + p->qd_rad_s[j]) * dt_s;
        if (!(fabs(moved - expect) <= cfg->q_jump_rad)) {
            r |= PLAUS_R_Q_JUMP;
            *joint = j;
        }
    }
    /* rotation angle between the two orientations vs the largest rate seen times dt */
    const double *a = p->imu_quat_wxyz, *b = st->imu_quat_wxyz;
    double dot =
        fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) / (quat_norm(a) * quat_norm(b));
    double angle = 2.0 * acos(dot < 1.0 ? dot : 1.0);
    double rate = fmax(norm3(p->imu_gyro_rad_s), norm3(st->imu_gyro_rad_s));
    if (!(angle <= rate * dt_s + cfg->imu_jump_rad)) {
        r |= PLAUS_R_IMU_JUMP;
    }
    return r;
}

/* Exact repeats while the commands (joints) or the legs (IMU) move: frozen sources. */
static uint32_t check_stuck(plaus_t *s, const plaus_config_t *cfg, const plaus_in_t *in, int *joint)
{
    const hyq_state_t *st = in->state, *p = &s->prev;
    uint32_t r = 0;
    for (int j = HYQ_N_JOINTS - 1; j >= 0; j--) {
        double cmd = in->cmd_tau_nm ? in->cmd_tau_nm[j] : 0.0;
        if (st->q_rad[j] == p->q_rad[j] && st->qd_rad_s[j] == p->qd_rad_s[j] &&
            st->tau_nm[j] == p->tau_nm[j]) {
            s->same_n[j]++;
            s->cmd_lo_nm[j] = fmin(s->cmd_lo_nm[j], cmd);
            s->cmd_hi_nm[j] = fmax(s->cmd_hi_nm[j], cmd);
        } else {
            s->same_n[j] = 0;
            s->cmd_lo_nm[j] = s->cmd_hi_nm[j] = cmd;
        }
        if (s->same_n[j] + 1 >= cfg->stuck_ticks &&
            s->cmd_hi_nm[j] - s->cmd_lo_nm[j] > cfg->stuck_cmd_nm) {
            r |= PLAUS_R_JOINT_STUCK;
            *joint = j;
        }
    }
    if (memcmp(st->imu_quat_wxyz, p->imu_quat_wxyz, sizeof st->imu_quat_wxyz) == 0 &&
        memcmp(st->imu_gyro_rad_s, p->imu_gyro_rad_s, sizeof st->imu_gyro_rad_s) == 0) {
        if (s->imu_same_n++ == 0) {
            memcpy(s->q_run0_rad, p->q_rad, sizeof s->q_run0_rad); /* the run began at p */
        }
    } else {
        s->imu_same_n = 0;
    }
    if (s->imu_same_n + 1 >= cfg->stuck_ticks) {
        double moved = 0.0;
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            moved = fmax(moved, fabs(st->q_rad[j] - s->q_run0_rad[j]));
        }
        if (moved > cfg->imu_stuck_q_rad) {
            r |= PLAUS_R_IMU_STUCK;
        }
    }
    return r;
}

uint32_t plaus_step(plaus_t *s, const plaus_config_t *cfg, const plaus_in_t *in, plaus_out_t *out)
{
    plaus_out_t none;
    out = out ? out : &none;
    memset(out, 0, sizeof *out);
    out->joint = -1;
    if (!s || !cfg || !in || !in->state) {
        out->reason = PLAUS_R_QUAT;
        out->drop = out->fault = 1;
        return out->reason;
    }
    const hyq_state_t *st = in->state;
    /* The very same sample again (nothing new this period) carries no new evidence. */
    if (s->have_prev && st->t_us == s->prev.t_us && st->seq == s->prev.seq) {
        return 0;
    }
    uint32_t r = check_sample(cfg, st, &out->joint);
    /* in doubles: forged t_us near INT64_MIN/MAX must not overflow */
    double dt_s = s->have_prev ? ((double)st->t_us - (double)s->prev.t_us) * 1e-6 : 0.0;
    if (!r && s->have_prev && dt_s > 0.0 && dt_s <= 0.1) {
        r |= check_jumps(cfg, &s->prev, st, dt_s, &out->joint);
    }
    if (r) {
        out->drop = 1;
        s->n_dropped++;
        if (++s->drops_in_row >= cfg->drop_max) {
            r |= PLAUS_R_DROPS;
        }
    } else {
        s->drops_in_row = 0;
        if (s->have_prev) {
            r |= check_stuck(s, cfg, in, &out->joint);
        }
        s->prev = *st;
        s->have_prev = 1;
    }
    out->reason = r;
    out->fault = (r & ~PLAUS_R_DROP_MASK) != 0;
    if (out->fault) {
        s->n_faults++;
    }
    return r;
}

const char *plaus_reason_text(uint32_t reason)
{
    static const char *const names[] = {
        "joint angle out of range",
        "joint velocity out of range",
        "joint torque out of range",
        "IMU quaternion not unit",
        "IMU rate or acceleration out of range",
        "joint angle and velocity disagree",
        "IMU orientation jumped",
        "joint values frozen",
        "IMU values frozen",
        "too many implausible samples in a row",
    };
    for (unsigned i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (reason & (1u << i)) {
            return names[i];
        }
    }
    return "none";
}
