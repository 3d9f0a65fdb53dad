/* ctl: the controller tick. See ctl.h for the contract and docs/closed-loop.md for the design.
 * Build-up stage: idle holds the stand pose (PD, ramped from the measured pose); the trot and
 * the module pipeline grow in as kin, grf, contact, cpg, reflex, jctl and trunk land. */
#include "firmware/ctl.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

__attribute__((format(printf, 3, 4))) static void set_err(char *err, size_t n, const char *fmt, ...)
{
    if (!err || n == 0) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
}

__attribute__((format(printf, 5, 6))) static void
push_event(ctl_events_t *evs, int64_t t_us, int kind, int leg, const char *fmt, ...)
{
    if (!evs) {
        return;
    }
    if (evs->n >= CTL_MAX_EVENTS) {
        evs->dropped++;
        return;
    }
    ctl_event_t *e = &evs->ev[evs->n++];
    memset(e, 0, sizeof *e);
    e->t_us = t_us;
    e->kind = kind;
    e->leg = (int8_t)leg;
    e->joint = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->text, sizeof e->text, fmt, ap);
    va_end(ap);
}

int ctl_init(ctl_t *c, const ctl_config_t *cfg, char *err, size_t n)
{
    int rc = ctl_check_config(cfg, err, n);
    if (rc) {
        return rc;
    }
    memset(c, 0, sizeof *c);
    c->cfg = *cfg;
    c->state = CTL_IDLE;
    c->speed_m_s = cfg->speed_m_s;
    c->step_height_m = cfg->step_height_m;
    c->step_length_m = cfg->step_length_m;
    c->frequency_hz = cfg->frequency_hz;
    c->reflex_enable = cfg->reflex_enable;
    c->adapt_enable = cfg->adapt_enable;
    return 0;
}

static int refuse(ctl_t *c, uint32_t field, char *err, size_t n, const char *what)
{
    set_err(err, n, "%s", what);
    ctl_event_t *e = NULL;
    push_event(&c->pending, c->last_t_us, CTL_EV_CMD_REFUSED, -1, "refused: %s", what);
    if (c->pending.n > 0) {
        e = &c->pending.ev[c->pending.n - 1];
        if (e->kind == CTL_EV_CMD_REFUSED) {
            e->code = (int32_t)field;
        }
    }
    return -EINVAL;
}

int ctl_gait_command(ctl_t *c, const ctl_gait_cmd_t *cmd, char *err, size_t n)
{
    const ctl_config_t *f = &c->cfg;
    char why[CTL_EVENT_TEXT];
    const uint32_t known = CTL_SET_SPEED | CTL_SET_STEP_HEIGHT | CTL_SET_STEP_LENGTH |
                           CTL_SET_FREQUENCY | CTL_SET_REFLEX | CTL_SET_ADAPT;
    if (!cmd) {
        return refuse(c, 0, err, n, "no command");
    }
    if (cmd->set_mask & ~known) {
        snprintf(why, sizeof why, "set_mask: unknown bits 0x%x", cmd->set_mask & ~known);
        return refuse(c, cmd->set_mask & ~known, err, n, why);
    }
    if (cmd->action != CTL_ACTION_NONE && cmd->action != CTL_ACTION_START &&
        cmd->action != CTL_ACTION_STOP) {
        snprintf(why, sizeof why, "action = %d: unknown", cmd->action);
        return refuse(c, 0, err, n, why);
    }
    if (cmd->action == CTL_ACTION_START && c->state != CTL_IDLE) {
        snprintf(why, sizeof why, "action = start: only from idle (now %s)",
                 c->state == CTL_TROT ? "trotting" : "safe; stop first");
        return refuse(c, 0, err, n, why);
    }
#define RANGE(bit, field, name, lo, hi)                                                            \
    if ((cmd->set_mask & (bit)) && !(cmd->field >= (lo) && cmd->field <= (hi))) {                  \
        snprintf(why, sizeof why, name " = %g: outside [%g, %g]", cmd->field, lo, hi);             \
        return refuse(c, bit, err, n, why);                                                        \
    }
    RANGE(CTL_SET_SPEED, speed_m_s, "speed_m_s", f->speed_min_m_s, f->speed_max_m_s)
    RANGE(CTL_SET_STEP_HEIGHT, step_height_m, "step_height_m", f->step_height_min_m,
          f->step_height_max_m)
    RANGE(CTL_SET_FREQUENCY, frequency_hz, "frequency_hz", f->frequency_min_hz, f->frequency_max_hz)
#undef RANGE
    if ((cmd->set_mask & CTL_SET_STEP_LENGTH) && cmd->step_length_m != 0.0 &&
        !(cmd->step_length_m >= f->step_length_min_m &&
          cmd->step_length_m <= f->step_length_max_m)) {
        snprintf(why, sizeof why, "step_length_m = %g: outside [%g, %g] (or 0: derived)",
                 cmd->step_length_m, f->step_length_min_m, f->step_length_max_m);
        return refuse(c, CTL_SET_STEP_LENGTH, err, n, why);
    }
    if ((cmd->set_mask & CTL_SET_REFLEX) && cmd->reflex_enable != 0 && cmd->reflex_enable != 1) {
        snprintf(why, sizeof why, "reflex_enable = %d: must be 0 or 1", cmd->reflex_enable);
        return refuse(c, CTL_SET_REFLEX, err, n, why);
    }
    if ((cmd->set_mask & CTL_SET_ADAPT) && cmd->adapt_enable != 0 && cmd->adapt_enable != 1) {
        snprintf(why, sizeof why, "adapt_enable = %d: must be 0 or 1", cmd->adapt_enable);
        return refuse(c, CTL_SET_ADAPT, err, n, why);
    }

    /* All checked: apply. */
    if (cmd->set_mask & CTL_SET_SPEED) {
        c->speed_m_s = cmd->speed_m_s;
    }
    if (cmd->set_mask & CTL_SET_STEP_HEIGHT) {
        c->step_height_m = cmd->step_height_m;
    }
    if (cmd->set_mask & CTL_SET_STEP_LENGTH) {
        c->step_length_m = cmd->step_length_m;
    }
    if (cmd->set_mask & CTL_SET_FREQUENCY) {
        c->frequency_hz = cmd->frequency_hz;
    }
    if (cmd->set_mask & CTL_SET_REFLEX) {
        c->reflex_enable = cmd->reflex_enable;
    }
    if (cmd->set_mask & CTL_SET_ADAPT) {
        c->adapt_enable = cmd->adapt_enable;
    }
    if (cmd->action == CTL_ACTION_START) {
        c->pending_start = 1;
    } else if (cmd->action == CTL_ACTION_STOP) {
        c->pending_stop = 1;
    }
    push_event(&c->pending, c->last_t_us, CTL_EV_GAIT_CHANGED, -1,
               "gait: action %d mask 0x%x v %.3f Hs %.3f f %.2f rfx %d adapt %d", cmd->action,
               cmd->set_mask, c->speed_m_s, c->step_height_m, c->frequency_hz, c->reflex_enable,
               c->adapt_enable);
    if (err && n) {
        err[0] = '\0';
    }
    return 0;
}

static int state_ok(const hyq_state_t *in)
{
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        if (!isfinite(in->q_rad[j]) || !isfinite(in->qd_rad_s[j]) || !isfinite(in->tau_nm[j])) {
            return 0;
        }
    }
    for (int i = 0; i < 4; i++) {
        if (!isfinite(in->imu_quat_wxyz[i])) {
            return 0;
        }
    }
    for (int i = 0; i < 3; i++) {
        if (!isfinite(in->imu_gyro_rad_s[i]) || !isfinite(in->imu_acc_m_s2[i])) {
            return 0;
        }
    }
    return 1;
}

void ctl_safe_command(const ctl_config_t *cfg, const hyq_state_t *in, hyq_cmd_t *out)
{
    (void)cfg;
    memset(out, 0, sizeof *out);
    if (in) {
        out->state_seq = in->seq;
    }
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        out->mode[j] = HYQ_MODE_SAFE;
        out->q_des_rad[j] = hyq_stand_pose_rad(j);
    }
}

static void enter_safe(ctl_t *c, ctl_events_t *ev, const char *why)
{
    if (c->state != CTL_SAFE) {
        c->state = CTL_SAFE;
        push_event(ev, c->last_t_us, CTL_EV_SAFE_STATE, -1, "safe state: %s", why);
    }
}

void ctl_step(ctl_t *c, const hyq_state_t *in, hyq_cmd_t *out, ctl_status_t *status,
              ctl_events_t *events, double dt_s)
{
    ctl_events_t local_ev;
    ctl_events_t *ev = events ? events : &local_ev;
    *ev = c->pending; /* events raised by commands since the last tick come out first */
    c->pending.n = 0;
    c->pending.dropped = 0;
    if (!isfinite(dt_s) || dt_s <= 0.0 || dt_s > 1.0) {
        dt_s = 0.001;
    }

    int ok = in && state_ok(in);
    if (ok) {
        if (c->have_state && in->seq == c->last_seq) {
            c->stale_s += dt_s; /* the same sample again: the backend has nothing new */
        } else {
            c->stale_s = 0.0;
        }
        c->have_state = 1;
        c->last_seq = in->seq;
        c->last_t_us = in->t_us;
    }

    if (c->pending_stop) {
        c->pending_stop = 0;
        c->state = CTL_IDLE;
        c->ramp_s = 0.0;
        c->have_ramp0 = 0;
    }
    if (c->pending_start) {
        c->pending_start = 0;
        if (c->state == CTL_IDLE) {
            c->state = CTL_TROT;
        }
    }
    if (!ok) {
        enter_safe(c, ev, in ? "non-finite state" : "no state");
    } else if (c->stale_s > c->cfg.stale_timeout_s) {
        enter_safe(c, ev, "stale state");
    } else if (in->fault_mask) {
        enter_safe(c, ev, "joint fault");
    }

    if (c->state == CTL_SAFE || !ok) {
        ctl_safe_command(&c->cfg, ok ? in : NULL, out);
    } else {
        if (!c->have_ramp0) {
            memcpy(c->q_ramp0_rad, in->q_rad, sizeof c->q_ramp0_rad);
            c->have_ramp0 = 1;
            c->ramp_s = 0.0;
        }
        c->ramp_s += dt_s;
        double s = c->cfg.stand_ramp_s > 0.0 ? c->ramp_s / c->cfg.stand_ramp_s : 1.0;
        s = s > 1.0 ? 1.0 : s;
        s = s * s * (3.0 - 2.0 * s); /* smooth start and end: no velocity step */
        memset(out, 0, sizeof *out);
        out->state_seq = in->seq;
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            double q_stand = hyq_stand_pose_rad(j);
            out->mode[j] = HYQ_MODE_PD;
            out->q_des_rad[j] = c->q_ramp0_rad[j] + s * (q_stand - c->q_ramp0_rad[j]);
            out->kp_nm_rad[j] = c->cfg.kp_nm_rad[j % 3];
            out->kd_nm_s_rad[j] = c->cfg.kd_nm_s_rad[j % 3];
        }
    }
    out->seq = ++c->cmd_seq;
    c->t_s += dt_s;

    if (status) {
        memset(status, 0, sizeof *status);
        status->t_us = ok ? in->t_us : c->last_t_us;
        status->ctl_state = (int8_t)c->state;
        status->gait_running = c->state == CTL_TROT;
        status->reflex_enabled = (int8_t)c->reflex_enable;
        status->adapt_enabled = (int8_t)c->adapt_enable;
        status->speed_m_s = c->speed_m_s;
        status->step_height_m = c->step_height_m;
        status->step_length_m = c->step_length_m;
        status->frequency_hz = c->frequency_hz;
    }
}
