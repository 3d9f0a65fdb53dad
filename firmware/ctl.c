/* ctl: the controller tick, a composition of the modules. See ctl.h for the contract and
 * docs/closed-loop.md for the design.
 *
 * Per tick: the sample (freshness clock) -> sense (kin: attitude, feet, Jacobians, leg gravity;
 * grf: foot forces) -> mode changes (ctl_go: stop, safety, start) -> the mode's joint references
 * (idle: the stand ramp; trot: ctl_trot.c; safe: the safe command) -> trunk_ (virtual model over
 * the stance legs) + jctl_ (PD, saturation, freshness) -> command and status. */
#include "firmware/ctl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware/ctl_mode.h"

int ctl_init(ctl_t *c, const ctl_config_t *cfg, char *err, size_t n)
{
    int rc = ctl_check_config(cfg, err, n);
    if (rc) {
        return rc;
    }
    memset(c, 0, sizeof *c);
    c->cfg = *cfg;
    c->state = CTL_IDLE;
    c->gait = (ctl_gait_t){cfg->speed_m_s,    cfg->step_height_m, cfg->step_length_m,
                           cfg->frequency_hz, cfg->reflex_enable, cfg->adapt_enable};
    /* the CPG's parameters of the start-up gait must be valid too (a step length it refuses) */
    char sub[128];
    cpg_config_t cc;
    ctl_gait_cpg_config(c, &c->gait, &cc);
    if (cpg_init(&c->trot.cpg, &cc, sub, sizeof sub)) {
        ctl_set_err(err, n, "config: gait: %s", sub);
        return -EINVAL;
    }
    /* the other configs were checked above; contact_ keeps a copy of its own. The trot's
     * modules start fresh again at each trot start (ctl_trot_start). */
    contact_init(&c->trot.contact, &c->cfg.contact, NULL, 0);
    ctl_trot_reset_mods(c);
    jctl_init(&c->jctl);
    plaus_init(&c->plaus);
    effect_init(&c->effect);
    dyn_model_init(&c->dyn);
    return 0;
}

void ctl_safe_command(const ctl_config_t *cfg, const hyq_state_t *in, hyq_cmd_t *out)
{
    jctl_safe_command(cfg ? &cfg->jctl : NULL, 0, in ? in->seq : -1, out);
}

/* ---- the modes: every transition is here -------------------------------------------------- */
enum ctl_go { CTL_GO_STOP, CTL_GO_START, CTL_GO_SAFE };

/*   any   --stop-->  idle   (the stand ramp restarts; jctl's latch clears: the way out of safe)
 *   idle  --start--> trot   (s: this tick's sense, for the heading to hold)
 *   any   --fault--> safe   (why: the reason, one event) */
static void ctl_go(ctl_t *c, enum ctl_go go, const ctl_sense_t *s, const char *why,
                   ctl_events_t *ev)
{
    switch (go) {
    case CTL_GO_STOP:
        if (c->state != CTL_IDLE) {
            ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, -1, "stop: standing");
        }
        c->state = CTL_IDLE;
        c->have_ramp0 = 0;
        jctl_reset(&c->jctl);
        plaus_reset(&c->plaus); /* a frozen board's history starts over too */
        break;
    case CTL_GO_START:
        if (c->state == CTL_IDLE) {
            ctl_trot_start(c, s->att.yaw_rad, ev);
            c->state = CTL_TROT;
        }
        break;
    case CTL_GO_SAFE:
        if (c->state != CTL_SAFE) {
            c->state = CTL_SAFE;
            ctl_push_event(ev, c->last_t_us, CTL_EV_SAFE_STATE, -1, "safe state: %s", why);
        }
        break;
    }
}

/* Idle: blend in joint space from the pose found to the stand pose. */
static void mode_idle(ctl_t *c, const hyq_state_t *in, double dt_s, double q_des[HYQ_N_JOINTS],
                      double load[HYQ_N_LEGS])
{
    if (!c->have_ramp0) {
        memcpy(c->q_ramp0_rad, in->q_rad, sizeof c->q_ramp0_rad);
        c->have_ramp0 = 1;
        c->ramp_s = 0.0;
    }
    c->ramp_s += dt_s;
    double tr = c->cfg.stand_ramp_s;
    double w = tr > 0.0 ? ctl_smooth01(c->ramp_s / tr) : 1.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        q_des[j] = c->q_ramp0_rad[j] + w * (hyq_stand_pose_rad(j) - c->q_ramp0_rad[j]);
    }
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        load[l] = 1.0;
    }
}

/* Safe: every joint damped (the valve safe state). */
static void mode_safe(ctl_t *c, const hyq_state_t *in, hyq_cmd_t *out)
{
    ctl_safe_command(&c->cfg, in, out);
    c->have_q_prev = 0;
}

/* ---- the tick ----------------------------------------------------------------------------- */
/* The torques the legs' own motion needs: their inverse dynamics at the measured angles, rates
 * and low-passed accelerations on the trunk turning at the gyro's rate (and its low-passed
 * derivative; a pitching trunk swings a hind hip 0.37 m from the origin), or gravity alone. */
static void leg_model_torques(ctl_t *c, const hyq_state_t *in, const ctl_sense_t *s,
                              const double tau_g[HYQ_N_JOINTS], double dt_s,
                              double tau[HYQ_N_JOINTS])
{
    const grf_config_t *g = &c->cfg.grf;
    double k = c->have_qd ? dt_s / (g->accel_tau_s + dt_s) : 0.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double raw = c->have_qd ? (in->qd_rad_s[j] - c->qd_prev_rad_s[j]) / dt_s : 0.0;
        c->qdd_rad_s2[j] += k * (raw - c->qdd_rad_s2[j]);
        c->qd_prev_rad_s[j] = in->qd_rad_s[j];
    }
    for (int i = 0; i < 3; i++) {
        double raw = c->have_qd ? (in->imu_gyro_rad_s[i] - c->gyro_prev_rad_s[i]) / dt_s : 0.0;
        c->dw_rad_s2[i] += k * (raw - c->dw_rad_s2[i]);
        c->gyro_prev_rad_s[i] = in->imu_gyro_rad_s[i];
    }
    c->have_qd = 1;
    if (!g->leg_dynamics) {
        memcpy(tau, tau_g, sizeof(double) * HYQ_N_JOINTS);
        return;
    }
    /* the trunk origin's acceleration minus gravity: what the accelerometer (at the trunk's
     * COM, 1 cm from the origin) reads; the attitude's gravity alone missed the trunk heaving
     * over a step (a hind foot in the air read 35 N) */
    const double *a0 = in->imu_acc_m_s2;
    (void)s;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        dyn_leg_id(&c->dyn.leg[l], &in->q_rad[3 * l], &in->qd_rad_s[3 * l], &c->qdd_rad_s2[3 * l],
                   in->imu_gyro_rad_s, c->dw_rad_s2, a0, &tau[3 * l]);
    }
}

static int sense(ctl_t *c, const hyq_state_t *in, double dt_s, ctl_sense_t *s)
{
    if (kin_attitude(in->imu_quat_wxyz, KIN_G_M_S2, &s->att) != KIN_OK) {
        return -1;
    }
    /* feet, Jacobians and leg gravity from one pass of the leg trigonometry (the GRF reuses
     * them: computing each on its own tripled the sin/cos, a third of the tick) */
    double tau_g[HYQ_N_JOINTS];
    if (kin_legs_full(in->q_rad, s->att.g_trunk_m_s2, s->legs, tau_g) != KIN_OK) {
        return -1;
    }
    double tau_model[HYQ_N_JOINTS];
    leg_model_torques(c, in, s, tau_g, dt_s, tau_model);
    grf_estimate_kin(&c->cfg.grf, s->legs, tau_model, in->tau_nm, &s->att, in->fault_mask, &s->grf);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        kin_hip_position(l, s->hip_t[l]);
        for (int j = 0; j < 3; j++) {
            s->tau_g[l][j] = tau_g[3 * l + j];
        }
        double rel[3], v_t[3];
        for (int i = 0; i < 3; i++) {
            rel[i] = s->legs[l].p_m[i] - s->hip_t[l][i];
        }
        kin_trunk_to_h(&s->att, rel, s->foot_h[l]);
        kin_trunk_to_h(&s->att, s->legs[l].p_m, s->foot_body[l]);
        kin_mul_jv(&s->legs[l].jac, &in->qd_rad_s[3 * l], v_t);
        kin_trunk_to_h(&s->att, v_t, s->vel_h[l]);
    }
    return 0;
}

/* The joint references to a command: trunk_'s attitude virtual model over the stance legs (the
 * height is held by the kinematic stance references, so it only damps vertical motion; a leg
 * whose load ramps in gets its share scaled: no force step at touchdown), leg gravity, the
 * references' own rate, then jctl_. A jctl_ refusal is a fault: safe. */
static void drive(ctl_t *c, const hyq_state_t *in, const ctl_sense_t *s, jctl_ref_t *jr,
                  const double load[HYQ_N_LEGS], double dt_s, hyq_cmd_t *out, ctl_events_t *ev)
{
    trunk_in_t ti = {{0}, 0.0, 0.0};
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        ti.stance[l] = load[l] > 0.0;
    }
    trunk_out_t to;
    int trc =
        trunk_step_kin(&c->cfg.trunk, &ti, s->legs, in->qd_rad_s, in->imu_gyro_rad_s, &s->att, &to);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        int l = j / 3;
        /* gravity of the leg plus its share of the trunk (0 if trunk_ had nothing) */
        double tt = trc == TRUNK_OK ? to.tau_nm[j] * load[l] : 0.0;
        jr->tau_ff_nm[j] = s->tau_g[l][j % 3] + tt;
        /* the reference's own rate; jctl low-passes it and keeps it in range */
        jr->qd_des_rad_s[j] =
            c->have_q_prev ? (jr->q_des_rad[j] - c->q_des_prev_rad[j]) / dt_s : 0.0;
        c->q_des_prev_rad[j] = jr->q_des_rad[j];
    }
    c->have_q_prev = 1;
    uint32_t why = jctl_step(&c->jctl, &c->cfg.jctl, in, jr, c->clock_us, out);
    if (why) {
        char text[64];
        snprintf(text, sizeof text, "joint control: %s", jctl_reason_text(why));
        ctl_go(c, CTL_GO_SAFE, s, text, ev);
        mode_safe(c, in, out);
    }
}

static void fill_status(const ctl_t *c, const hyq_state_t *in, const ctl_sense_t *s, int ok,
                        ctl_status_t *status)
{
    status->t_us = ok ? in->t_us : c->last_t_us;
    status->ctl_state = (int8_t)c->state;
    status->gait_running = c->state == CTL_TROT;
    status->reflex_enabled = (int8_t)c->gait.reflex_enable;
    status->adapt_enabled = (int8_t)c->gait.adapt_enable;
    status->speed_m_s = c->gait.speed_m_s;
    status->step_height_m = c->gait.step_height_m;
    status->step_length_m = ctl_gait_step_length_m(c, &c->gait);
    status->frequency_hz = c->gait.frequency_hz;
    if (c->state == CTL_TROT) {
        status->freq_in_use_hz = c->trot.cpg_out.step_freq_hz;
        status->speed_in_use_m_s = c->trot.cpg_out.speed_m_s;
        status->stepup_active = (int8_t)(c->trot.stepup.trans || c->trot.stepup.negot);
    }
    if (!ok) {
        return;
    }
    status->roll_rad = s->att.roll_rad;
    status->pitch_rad = s->att.pitch_rad;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        status->grf_valid[l] = (int8_t)s->grf.valid[l];
        for (int i = 0; i < 3; i++) {
            status->grf_trunk_n[3 * l + i] = s->grf.f_trunk_n[l][i];
            status->grf_horiz_n[3 * l + i] = s->grf.f_h_n[l][i];
            status->foot_meas_m[3 * l + i] = s->foot_h[l][i];
        }
    }
}

/* effect_ on this sample against the trot's last references: why the commands look to have no
 * effect (NULL: they do, or the trot is not running). */
static const char *no_effect(ctl_t *c, const hyq_state_t *in, const ctl_sense_t *s, double dt_s,
                             char *buf, size_t n)
{
    double h = 0.0;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        h = fmax(h, -s->foot_body[l][2]);
    }
    effect_in_t ei = {.q_des_prev_rad = c->have_q_prev ? c->q_des_prev_rad : NULL,
                      .q_rad = in->q_rad,
                      .height_m = h,
                      .active = c->state == CTL_TROT};
    effect_out_t eo;
    effect_step(&c->effect, &c->cfg.effect, &ei, &eo, dt_s);
    if (!eo.fault) {
        return NULL;
    }
    if (eo.joint >= 0) {
        snprintf(buf, n, "commands without effect: %s %.2f rad off for %.1f s",
                 hyq_joint_name(eo.joint), eo.value, eo.held_s);
    } else {
        snprintf(buf, n, "commands without effect: trunk %.2f m above its feet for %.1f s",
                 eo.value, eo.held_s);
    }
    return buf;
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
    if (status) {
        memset(status, 0, sizeof *status);
    }
    char fault[96] = "";
    if (!(jctl_check_state(in) & JCTL_R_STATE)) {
        in = ctl_plausible(c, in, ev, fault, sizeof fault);
    }
    uint32_t bits = ctl_take_sample(c, in, dt_s);
    int ok = !(bits & JCTL_R_STATE);
    if (c->pending_stop) {
        c->pending_stop = 0;
        ctl_go(c, CTL_GO_STOP, NULL, NULL, ev);
    }
    ctl_sense_t s;
    if (ok && sense(c, in, dt_s, &s) != 0) {
        ok = 0;
    }
    char buf[96];
    const char *why = fault[0] ? fault : ctl_unsafe(c, in, ok, bits, &s, buf, sizeof buf);
    if (!why && ok) {
        why = no_effect(c, in, &s, dt_s, buf, sizeof buf);
    }
    if (why) {
        ctl_go(c, CTL_GO_SAFE, NULL, why, ev);
    }
    if (c->pending_start) {
        c->pending_start = 0;
        if (ok) {
            ctl_go(c, CTL_GO_START, &s, NULL, ev);
        }
    }

    jctl_ref_t jr;
    double load[HYQ_N_LEGS];
    switch (ok ? c->state : CTL_SAFE) {
    case CTL_IDLE:
        mode_idle(c, in, dt_s, jr.q_des_rad, load);
        drive(c, in, &s, &jr, load, dt_s, out, ev);
        break;
    case CTL_TROT:
        ctl_trot_step(c, &s, in, status, ev, dt_s, jr.q_des_rad, load);
        drive(c, in, &s, &jr, load, dt_s, out, ev);
        break;
    default: mode_safe(c, ok ? in : NULL, out); break;
    }
    out->seq = ++c->cmd_seq;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        c->tau_cmd_prev_nm[j] = out->mode[j] == HYQ_MODE_TORQUE ? out->tau_ff_nm[j] : 0.0;
    }
    if (status) {
        fill_status(c, in, &s, ok, status);
    }
}
