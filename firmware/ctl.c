/* ctl: the controller tick. See ctl.h for the contract and docs/closed-loop.md for the design.
 *
 * Per tick (trot):
 *   kin (feet, Jacobians, attitude) -> grf (foot forces) -> contact (touchdown, impact; with the
 *   CPG phase of the previous tick, as the force was measured with that reference commanded)
 *   -> cpg (cut at touchdown) -> reflex (on a frontal impact) -> foot reference in the
 *   horizontal frame = ellipse origin + terrain shift + CPG + reflex + step-up + held offsets
 *   -> IK -> joint PD with gravity and trunk virtual-model feed-forward.
 * Offsets that the CPG does not know about (reflex, hind step-up) are captured at touchdown and
 * held through the stance, so that the stance foot does not get pushed into the ground when the
 * reflex decays; they fade out over the first half of the next swing, while the ellipse origin
 * moves to the elevation the foot found (terrain shift). */
#include "firmware/ctl.h"
#include "firmware/jctl.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "firmware/kin.h"
#include "firmware/trunk.h"

#define CTL_PI     3.14159265358979323846
#define DEG2RAD(d) ((d) * (CTL_PI / 180.0))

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

__attribute__((format(printf, 5, 6))) static ctl_event_t *
push_event(ctl_events_t *evs, int64_t t_us, int kind, int leg, const char *fmt, ...)
{
    if (!evs) {
        return NULL;
    }
    if (evs->n >= CTL_MAX_EVENTS) {
        evs->dropped++;
        return NULL;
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
    return e;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static double smooth01(double t)
{
    t = clampd(t, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

/* ---- module configs from ours ----------------------------------------------------------- */
/* The gait frequency in use: the operator's, or hind.freq_hz (if lower) while the hind legs
 * step up (longer swings for the high lift). */
static double freq_of(const ctl_t *c)
{
    return stepup_freq_hz(&c->stepup, &c->cfg.stepup, c->frequency_hz);
}

static double duty_of(const ctl_t *c)
{
    return stepup_duty(&c->stepup, &c->cfg.stepup, c->cfg.duty_factor);
}

static double step_length_of(const ctl_t *c)
{
    if (c->step_length_m > 0.0) {
        return c->step_length_m;
    }
    double ls = cpg_step_length_for_speed(c->speed_m_s, duty_of(c), freq_of(c));
    /* Zero speed is a trot in place: the oscillator needs a (tiny) ellipse width. */
    return ls > 0.002 ? ls : 0.002;
}

static void make_cpg_config(const ctl_t *c, cpg_config_t *cc)
{
    cpg_default_config(cc);
    cc->step_length_m = step_length_of(c);
    cc->step_height_m = c->step_height_m;
    cc->step_freq_hz = freq_of(c);
    cc->duty_factor = duty_of(c);
    cc->soft_landing = c->cfg.soft_landing;
}

static void make_contact_config(const ctl_config_t *f, contact_config_t *cc)
{
    contact_default_config(cc);
    cc->td_force_n = f->touchdown_force_n;
    cc->impact_force_n = f->impact_force_n;
    cc->beta_hi_rad = DEG2RAD(f->reflex_beta_hi_deg);
    cc->beta_lo_rad = DEG2RAD(f->reflex_beta_lo_deg);
    cc->liftoff_blank_s = f->liftoff_blank_s;
}

static void make_reflex_config(const ctl_config_t *f, reflex_config_t *rc)
{
    reflex_default_config(rc);
    rc->t_rfx_swing_ratio = f->reflex_t_rfx_ratio;
    rc->t_rfx_min_s = f->reflex_t_rfx_min_s;
    rc->t_rfx_max_s = f->reflex_t_rfx_max_s;
    rc->r_max_per_hs = f->reflex_r_max_m / f->step_height_m;
    rc->theta0_rad = DEG2RAD(f->reflex_theta0_deg);
    rc->t_ret_frac = f->reflex_t_ret_frac;
}

/* Nominal ellipse origin of a leg, hip-relative, horizontal frame: the stand pose's foot
 * (x, y) and the configured depth. */
static void stand_origin(const ctl_config_t *f, int leg, double o[3])
{
    double q[3], p[3], hip[3];
    for (int j = 0; j < 3; j++) {
        q[j] = hyq_stand_pose_rad(3 * leg + j);
    }
    kin_fk(leg, q, p);
    kin_hip_position(leg, hip);
    o[0] = p[0] - hip[0] + f->stand_x_m;
    o[1] = p[1] - hip[1] + (hyq_is_left(leg) ? f->stand_y_m : -f->stand_y_m);
    o[2] = -f->stand_height_m;
}

/* jctl's settings from the controller's config (one source for both). */
static void make_jctl_config(const ctl_config_t *f, jctl_config_t *jc)
{
    jctl_default_config(jc);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        jc->kp_nm_rad[j] = f->kp_nm_rad[j % 3];
        jc->kd_nm_s_rad[j] = f->kd_nm_s_rad[j % 3];
    }
    jc->tau_max_nm = f->joint_tau_max_nm;
    jc->limit_margin_rad = f->joint_limit_margin_rad;
    jc->qd_filter_s = f->qd_filter_s;
    jc->timeout_s = f->stale_timeout_s;
    jc->max_seq_gap = (int)f->max_seq_gap;
    jc->latch_safe = 1; /* as ctl's own safe state: only a stop leaves it */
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
    terrain_init(&c->terrain);
    stepup_init(&c->stepup);
    grf_default_config(&c->grf_cfg);
    trunk_default_config(&c->trunk_cfg);
    c->trunk_cfg.mass_kg = cfg->trunk_mass_kg;
    c->trunk_cfg.kp_height_n_m = 0.0;
    c->trunk_cfg.kd_height_n_s_m = cfg->trunk_height_kd_n_s_m;
    c->trunk_cfg.kp_roll_nm_rad = cfg->trunk_roll_kp_nm_rad;
    c->trunk_cfg.kd_roll_nm_s_rad = cfg->trunk_roll_kd_nm_s_rad;
    c->trunk_cfg.kp_pitch_nm_rad = cfg->trunk_pitch_kp_nm_rad;
    c->trunk_cfg.kd_pitch_nm_s_rad = cfg->trunk_pitch_kd_nm_s_rad;
    c->trunk_cfg.moment_lever_m = cfg->trunk_moment_lever_m;
    make_jctl_config(cfg, &c->jctl_cfg);
    jctl_init(&c->jctl);

    char sub[128];
    cpg_config_t cc;
    make_cpg_config(c, &cc);
    contact_config_t kc;
    make_contact_config(cfg, &kc);
    reflex_config_t rfc;
    make_reflex_config(cfg, &rfc);
    if (cpg_init(&c->cpg, &cc, sub, sizeof sub) ||
        contact_init(&c->contact, &kc, sub, sizeof sub) ||
        trunk_check_config(&c->trunk_cfg, sub, sizeof sub) ||
        jctl_check_config(&c->jctl_cfg, sub, sizeof sub)) {
        set_err(err, n, "config: %s", sub);
        return -EINVAL;
    }
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (reflex_init(&c->reflex[l], &rfc, sub, sizeof sub)) {
            set_err(err, n, "config: %s", sub);
            return -EINVAL;
        }
    }
    return 0;
}

/* ---- operator commands ------------------------------------------------------------------- */
static int refuse(ctl_t *c, uint32_t field, char *err, size_t n, const char *what)
{
    set_err(err, n, "%s", what);
    ctl_event_t *e =
        push_event(&c->pending, c->last_t_us, CTL_EV_CMD_REFUSED, -1, "refused: %s", what);
    if (e) {
        e->code = (int32_t)field;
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
    if (cmd->action == CTL_ACTION_START && (c->state != CTL_IDLE || c->pending_start)) {
        snprintf(why, sizeof why, "action = start: only from idle (now %s)",
                 c->state == CTL_SAFE ? "safe; stop first" : "trotting");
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
    /* The resulting CPG parameters must be valid too (e.g. a step length the CPG refuses). */
    ctl_t probe_gait = *c;
    if (cmd->set_mask & CTL_SET_SPEED) {
        probe_gait.speed_m_s = cmd->speed_m_s;
    }
    if (cmd->set_mask & CTL_SET_STEP_HEIGHT) {
        probe_gait.step_height_m = cmd->step_height_m;
    }
    if (cmd->set_mask & CTL_SET_STEP_LENGTH) {
        probe_gait.step_length_m = cmd->step_length_m;
    }
    if (cmd->set_mask & CTL_SET_FREQUENCY) {
        probe_gait.frequency_hz = cmd->frequency_hz;
    }
    cpg_config_t cc;
    make_cpg_config(&probe_gait, &cc);
    char sub[80];
    if (cpg_check_config(&cc, sub, sizeof sub)) {
        snprintf(why, sizeof why, "gait: %s", sub);
        return refuse(c, cmd->set_mask, err, n, why);
    }

    /* All checked: apply. */
    c->speed_m_s = probe_gait.speed_m_s;
    c->step_height_m = probe_gait.step_height_m;
    c->step_length_m = probe_gait.step_length_m;
    c->frequency_hz = probe_gait.frequency_hz;
    if (cmd->set_mask & CTL_SET_REFLEX) {
        c->reflex_enable = cmd->reflex_enable;
    }
    if (cmd->set_mask & CTL_SET_ADAPT) {
        c->adapt_enable = cmd->adapt_enable;
    }
    if (c->state == CTL_TROT) {
        cpg_set_config(&c->cpg, &cc, NULL, 0); /* checked above: cannot fail */
    }
    if (cmd->action == CTL_ACTION_START) {
        c->pending_start = 1;
    } else if (cmd->action == CTL_ACTION_STOP) {
        c->pending_stop = 1;
        c->pending_start = 0;
    }
    ctl_event_t *e = push_event(&c->pending, c->last_t_us, CTL_EV_GAIT_CHANGED, -1,
                                "gait: action %d v %.3f Hs %.3f Ls %.3f f %.2f rfx %d adapt %d",
                                cmd->action, c->speed_m_s, c->step_height_m, cc.step_length_m,
                                c->frequency_hz, c->reflex_enable, c->adapt_enable);
    if (e) {
        e->code = (int32_t)cmd->set_mask;
    }
    if (err && n) {
        err[0] = '\0';
    }
    return 0;
}

/* ---- safety ----------------------------------------------------------------------------- */
void ctl_safe_command(const ctl_config_t *cfg, const hyq_state_t *in, hyq_cmd_t *out)
{
    jctl_config_t jc;
    if (cfg) {
        make_jctl_config(cfg, &jc);
    }
    jctl_safe_command(cfg ? &jc : NULL, 0, in ? in->seq : -1, out);
}

static void enter_safe(ctl_t *c, ctl_events_t *ev, const char *why)
{
    if (c->state != CTL_SAFE) {
        c->state = CTL_SAFE;
        push_event(ev, c->last_t_us, CTL_EV_SAFE_STATE, -1, "safe state: %s", why);
    }
}

/* Ellipse origin height of a leg above its nominal one: the terrain's, or the hind
 * transition's. */
static double shift_target(const ctl_t *c, int leg)
{
    const terrain_est_t *e = &c->terrain.est;
    double tz =
        terrain_origin_z(e, &c->cfg.terrain, leg, c->adapt_enable, c->cpg_out.step_height_m);
    return stepup_origin_z(&c->stepup, &c->cfg.stepup, leg, e, c->adapt_enable, tz);
}

/* ---- the tick ----------------------------------------------------------------------------- */
typedef struct {
    kin_att_t att;
    kin_leg_t legs[HYQ_N_LEGS];
    double hip_t[HYQ_N_LEGS][3];
    double tau_g[HYQ_N_LEGS][3];
    grf_out_t grf;
    double foot_h[HYQ_N_LEGS][3]; /* hip-relative, horizontal frame */
    double vel_h[HYQ_N_LEGS][3];  /* foot velocity, horizontal frame */
} sense_t;

static int sense(const ctl_t *c, const hyq_state_t *in, sense_t *s)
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
    grf_estimate_kin(&c->grf_cfg, s->legs, tau_g, in->tau_nm, &s->att, in->fault_mask, &s->grf);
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
        kin_mul_jv(&s->legs[l].jac, &in->qd_rad_s[3 * l], v_t);
        kin_trunk_to_h(&s->att, v_t, s->vel_h[l]);
    }
    return 0;
}

static void start_trot(ctl_t *c, double yaw_rad, ctl_events_t *ev)
{
    stepup_reset(&c->stepup);
    terrain_reset(&c->terrain);
    cpg_config_t cc;
    make_cpg_config(c, &cc);
    cpg_init(&c->cpg, &cc, NULL, 0); /* validated with every gait change */
    cpg_in_t none = {{0}};
    cpg_step(&c->cpg, &none, &c->cpg_out, 1e-6);
    contact_reset(&c->contact);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        reflex_reset(&c->reflex[l]);
        memset(&c->rfx_out[l], 0, sizeof c->rfx_out[l]);
        c->td_pending[l] = 0;
        c->shift_z_m[l] = 0.0;
        c->zs_m[l] = 0.0;
        c->hold_m[l][0] = c->hold_m[l][1] = 0.0;
        c->hold_fade_m[l][0] = c->hold_fade_m[l][1] = 0.0;
        c->swing_t_s[l] = 0.0;
        c->load[l] = c->cpg_out.leg[l].swing ? 0.0 : 1.0;
    }
    c->yaw0_rad = yaw_rad;
    c->blend_s = 0.0;
    c->state = CTL_TROT;
    push_event(ev, c->last_t_us, CTL_EV_INFO, -1, "trot started (Ls %.3f m, Hs %.3f m, %.2f Hz)",
               cc.step_length_m, cc.step_height_m, cc.step_freq_hz);
}

/* A hind swing planned at lift-off from what the front feet found. */
static void plan_swing(ctl_t *c, int leg, ctl_events_t *ev)
{
    stepup_in_t in = {.ter = &c->terrain.est,
                      .speed_m_s = c->cpg_out.speed_m_s,
                      .step_freq_hz = c->cpg_out.step_freq_hz,
                      .zs_m = c->zs_m[leg],
                      .foot_x_m = c->foot_body_h_m[leg][0]};
    stepup_out_t out;
    stepup_liftoff(&c->stepup, &c->cfg.stepup, leg, &in, &out);
    const stepup_swing_t *su = &c->stepup.leg[leg];
    if (out.plan == STEPUP_HIGH) {
        push_event(ev, c->last_t_us, CTL_EV_INFO, leg,
                   "%s high swing: step %.3f m, apex %.3f m, reach +%.3f m", hyq_leg_name(leg),
                   su->land_m, su->bump_m, su->ext_m);
    } else if (out.plan == STEPUP_ODO) {
        ctl_event_t *e =
            push_event(ev, c->last_t_us, CTL_EV_INFO, leg,
                       "%s step-up swing: face %.3f m ahead, step %.3f m, reach +%.3f m",
                       hyq_leg_name(leg), out.face_m, su->land_m, su->ext_m);
        if (e) {
            e->value[0] = out.face_m;
            e->value[1] = su->land_m;
            e->value[2] = su->ext_m;
        }
    }
}

/* Foot references of the trot, hip-relative in the horizontal frame. */
static void trot_refs(ctl_t *c, const sense_t *s, ctl_status_t *status, ctl_events_t *ev,
                      double dt_s, double ref[HYQ_N_LEGS][3])
{
    const ctl_config_t *f = &c->cfg;
    contact_in_t ci;
    memset(&ci, 0, sizeof ci);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        ci.alpha_rad[l] = c->cpg_out.leg[l].alpha_rad;
        /* Only a real swing is examined; the start blend is not one yet. */
        ci.swing[l] = c->cpg_out.leg[l].swing && c->blend_s >= f->start_blend_s;
        for (int i = 0; i < 3; i++) {
            ci.grf_n[l][i] = s->grf.f_h_n[l][i];
        }
        ci.grf_valid[l] = s->grf.valid[l];
    }
    contact_out_t co;
    contact_step(&c->contact, &ci, &co, dt_s);

    /* A touchdown high in the ellipse would become a stance line the oscillator never climbs
     * back over (no lift-off). The foot is held where it touched, and the CPG hears of the
     * touchdown only once its own reference is down to td_max. */
    const double td_max = 0.5 * c->cpg_out.step_height_m;
    cpg_in_t cin;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &c->cpg_out.leg[l];
        /* a high swing is in the air until it comes down to land: a force read before that
         * is the swing's own dynamics (or the corner under the foot) */
        int early =
            stepup_early(&c->stepup, &f->stepup, l, c->swing_t_s[l], c->cpg_out.swing_time_s);
        if (co.touchdown[l] && o->swing && !c->td_pending[l] && !early) {
            c->td_pending[l] = 1;
            /* held at the reference of the previous tick (the force was felt with it
             * commanded); a hold at the measured foot would ratchet the trunk down by its sag */
            for (int i = 0; i < 3; i++) {
                c->td_ref_m[l][i] = c->ref_prev_h_m[l][i];
            }
            if (c->reflex[l].active) {
                reflex_reset(&c->reflex[l]);
                push_event(ev, c->last_t_us, CTL_EV_REFLEX_END, l, "%s reflex end (touchdown)",
                           hyq_leg_name(l));
            }
            memset(&c->rfx_out[l], 0, sizeof c->rfx_out[l]);
        }
        cin.touchdown[l] = c->td_pending[l] && (o->z_m <= td_max || !o->swing);
    }
    cpg_step(&c->cpg, &cin, &c->cpg_out, dt_s);
    const cpg_out_t *cp = &c->cpg_out;

    int stance[HYQ_N_LEGS];
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        stance[l] = !cp->leg[l].swing && !cp->leg[l].touchdown;
    }
    terrain_in_t tin;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        tin.stance[l] = stance[l];
        tin.loaded[l] = c->load[l] >= 1.0;
        tin.fz_n[l] = s->grf.valid[l] ? s->grf.f_h_n[l][2] : 0.0;
        tin.vz_m_s[l] = s->vel_h[l][2];
        for (int i = 0; i < 3; i++) {
            tin.foot_m[l][i] = c->foot_body_h_m[l][i];
        }
    }
    tin.hind_rules = f->stepup.blind;
    tin.adapt = c->adapt_enable;
    tin.speed_m_s = cp->speed_m_s;
    terrain_out_t tout;
    terrain_sense(&c->terrain, &f->terrain, &tin, &tout);
    const terrain_est_t *te = &c->terrain.est;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (tout.elev_changed[l]) {
            ctl_event_t *e = push_event(ev, c->last_t_us, CTL_EV_INFO, l,
                                        "%s foothold elevation %.3f m (was %.3f)", hyq_leg_name(l),
                                        te->elev_m[l], tout.elev_before_m[l]);
            if (e) {
                e->value[0] = te->elev_m[l];
                e->value[1] = tout.elev_before_m[l];
            }
        }
    }

    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &cp->leg[l];
        double org[3];
        stand_origin(f, l, org);
        if (o->touchdown) {
            /* Stance starts where the foot was held; from there its height settles to the
             * terrain target (kinematic trunk height control, below). */
            c->hold_m[l][0] = c->td_ref_m[l][0] - (org[0] + o->x_m);
            c->zs_m[l] = c->td_ref_m[l][2] - org[2];
            c->hold_fade_m[l][0] = c->hold_fade_m[l][1] = 0.0;
            c->td_pending[l] = 0;
            int unsure;
            double up_m;
            stepup_touchdown(&c->stepup, l, s->foot_h[l][2] - org[2], &unsure, &up_m);
            terrain_touchdown(&c->terrain, l, unsure, up_m);
            c->load[l] = 0.0;
            push_event(ev, c->last_t_us, CTL_EV_TOUCHDOWN, l, "%s touchdown", hyq_leg_name(l));
        }
        if (o->liftoff) {
            /* The swing's ellipse is centred on the terrain target; the gap from the stance
             * height (and the held x) fades out over the first half of the swing. */
            c->shift_z_m[l] = shift_target(c, l);
            c->hold_fade_m[l][0] = c->hold_m[l][0];
            c->hold_fade_m[l][1] = c->zs_m[l] - (c->shift_z_m[l] - te->body_z_m + o->z_m);
            c->hold_m[l][0] = 0.0;
            c->swing_t_s[l] = 0.0;
            c->load[l] = 0.0;
            plan_swing(c, l, ev);
            push_event(ev, c->last_t_us, CTL_EV_LIFTOFF, l, "%s lift-off", hyq_leg_name(l));
        }
    }

    terrain_step(&c->terrain, &f->terrain, &tin, &tout, dt_s);
    if (tout.front_up_now) {
        ctl_event_t *e = push_event(ev, c->last_t_us, CTL_EV_INFO, -1,
                                    "front feet up a %.3f m step, face at odometry x %.3f m",
                                    te->step_h_m, te->face_x_m);
        if (e) {
            e->value[0] = te->step_h_m;
            e->value[1] = te->face_x_m;
        }
    }
    stepup_in_t sin = {.ter = te, .speed_m_s = cp->speed_m_s};
    stepup_out_t sout;
    stepup_step(&c->stepup, &f->stepup, &sin, &sout, dt_s);
    if (sout.changed) {
        cpg_config_t cc;
        make_cpg_config(c, &cc);
        if (cpg_set_config(&c->cpg, &cc, NULL, 0) == 0) {
            push_event(ev, c->last_t_us, CTL_EV_INFO, -1, "hind transition %s: %.2f Hz",
                       c->stepup.trans ? "on" : "off", cc.step_freq_hz);
        }
    }

    double blend = f->start_blend_s > 0.0 ? smooth01(c->blend_s / f->start_blend_s) : 1.0;
    c->blend_s += dt_s;
    double t_sw = cp->swing_time_s > 1e-3 ? cp->swing_time_s : 1e-3;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &cp->leg[l];
        double org[3];
        stand_origin(f, l, org);
        /* Reflex: a frontal impact in the ascending swing. */
        /* A frontal obstacle stops the foot: it lags its reference. Swing dynamics read as
         * 40-60 N "impacts" too, but the foot follows its reference then. */
        double lag = c->ref_prev_h_m[l][0] - s->foot_h[l][0];
        /* a step-up swing reaches far ahead on purpose (it lags), and is the swing-over */
        int blocked = lag > f->reflex_min_lag_m && !c->stepup.leg[l].active;
        reflex_in_t ri = {.trigger = co.impact[l] && blocked && c->reflex_enable && o->swing &&
                                     !c->td_pending[l],
                          .alpha_rad = o->alpha_rad,
                          .swing_time_s = cp->swing_time_s,
                          .step_height_m = cp->step_height_m};
        reflex_step(&c->reflex[l], &ri, &c->rfx_out[l], dt_s);
        if (c->rfx_out[l].started) {
            double fx = s->grf.f_h_n[l][0], fz = s->grf.f_h_n[l][2];
            ctl_event_t *e =
                push_event(ev, c->last_t_us, CTL_EV_REFLEX_START, l,
                           "%s reflex: alpha %.0f beta %.0f deg, t_rfx %.2f s, %.0f N",
                           hyq_leg_name(l), o->alpha_rad * 180.0 / CTL_PI,
                           co.beta_rad[l] * 180.0 / CTL_PI, c->rfx_out[l].t_rfx_s, hypot(fx, fz));
            if (e) {
                e->value[0] = o->alpha_rad;
                e->value[1] = co.beta_rad[l];
                e->value[2] = c->rfx_out[l].t_rfx_s;
                e->value[3] = hypot(fx, fz);
            }
            terrain_impact(&c->terrain, l, c->foot_body_h_m[l][0]);
        }
        if (c->rfx_out[l].ended) {
            push_event(ev, c->last_t_us, CTL_EV_REFLEX_END, l, "%s reflex end", hyq_leg_name(l));
        }

        if (o->swing) {
            double sw = c->swing_t_s[l] / t_sw; /* swing progress */
            c->swing_t_s[l] += dt_s;
            double fade = 1.0 - smooth01(sw / 0.5);
            double sx, sz;
            /* the swing's height without step-up, relative to the origin (as zs) */
            double z_sw = c->shift_z_m[l] - te->body_z_m + o->z_m + fade * c->hold_fade_m[l][1];
            stepup_offset(&c->stepup, l, sw, z_sw, &sx, &sz);
            c->extra_m[l][0] = c->rfx_out[l].x_m + sx;
            c->extra_m[l][1] = c->rfx_out[l].z_m + sz;
            ref[l][0] = org[0] + o->x_m + c->extra_m[l][0] + fade * c->hold_fade_m[l][0];
            ref[l][2] = org[2] + c->shift_z_m[l] - te->body_z_m + o->z_m + c->extra_m[l][1] +
                        fade * c->hold_fade_m[l][1];
            if (c->td_pending[l]) {
                /* touched down, the CPG not told yet: the foot stays, the trunk moves on */
                c->td_ref_m[l][0] -= cp->speed_m_s * dt_s;
                ref[l][0] = c->td_ref_m[l][0];
                ref[l][2] = c->td_ref_m[l][2];
            }
        } else {
            c->extra_m[l][0] = c->extra_m[l][1] = 0.0;
            double target = shift_target(c, l) - te->body_z_m;
            double k = dt_s / (f->terrain.stance_tau_s + dt_s);
            c->zs_m[l] += k * (target - c->zs_m[l]);
            /* Heading hold: the trot has no yaw control of its own (it turned ~85 deg in a
             * minute); the side it turned towards steps back faster in stance, the other
             * slower. The extra shift rides on the stance hold, faded out in the next swing. */
            double yaw_err = clampd(kin_wrap_pi(s->att.yaw_rad - c->yaw0_rad), -0.3, 0.3);
            double side = hyq_is_left(l) ? 1.0 : -1.0;
            c->hold_m[l][0] -= side * f->heading_kp_m_s_rad * yaw_err * dt_s;
            ref[l][0] = org[0] + o->x_m + c->hold_m[l][0];
            ref[l][2] = org[2] + c->zs_m[l];
            /* Load the leg in over 30 ms: no step in the virtual-model forces. */
            c->load[l] = c->load[l] + dt_s / 0.03 > 1.0 ? 1.0 : c->load[l] + dt_s / 0.03;
        }
        ref[l][1] = org[1];
        /* Start: blend from the stand pose into the oscillators. */
        for (int i = 0; i < 3; i++) {
            ref[l][i] = org[i] + blend * (ref[l][i] - org[i]);
            c->ref_prev_h_m[l][i] = ref[l][i];
        }
        if (status) {
            status->alpha_rad[l] = o->alpha_rad;
            status->swing[l] = (int8_t)o->swing;
            status->touchdown[l] = (int8_t)o->touchdown;
            status->impact[l] = (int8_t)co.impact_window[l];
            status->reflex_active[l] = (int8_t)c->rfx_out[l].active;
            status->reflex_offset_m[3 * l] = c->rfx_out[l].x_m;
            status->reflex_offset_m[3 * l + 2] = c->rfx_out[l].z_m;
        }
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
    if (status) {
        memset(status, 0, sizeof *status);
    }

    /* The controller clock for jctl's freshness checks: each new sample sets it (ctl_step has
     * no wall clock of its own); the same sample again only advances it by dt, so a state that
     * stops coming ages until jctl's timeout. */
    uint32_t st_bits = jctl_check_state(in);
    int ok = !(st_bits & JCTL_R_STATE);
    if (ok && (!c->have_state || in->seq != c->last_seq || in->t_us != c->last_t_us)) {
        c->clock_us = in->t_us;
    } else {
        c->clock_us += (int64_t)llround(dt_s * 1e6);
    }
    if (ok) {
        c->have_state = 1;
        c->last_seq = in->seq;
        c->last_t_us = in->t_us;
    }

    if (c->pending_stop) {
        c->pending_stop = 0;
        if (c->state != CTL_IDLE) {
            push_event(ev, c->last_t_us, CTL_EV_INFO, -1, "stop: standing");
        }
        c->state = CTL_IDLE;
        c->have_ramp0 = 0;
        jctl_reset(&c->jctl); /* a stop is the way out of the safe state */
    }
    sense_t s;
    if (ok && sense(c, in, &s) != 0) {
        ok = 0;
    }
    if (!ok) {
        enter_safe(c, ev, in ? "non-finite or invalid state" : "no state");
    } else if (st_bits & JCTL_R_FAULT) {
        enter_safe(c, ev, "joint fault");
    } else if (fabs(s.att.roll_rad) > DEG2RAD(c->cfg.safe_tilt_deg) ||
               fabs(s.att.pitch_rad) > DEG2RAD(c->cfg.safe_tilt_deg)) {
        char why[64];
        snprintf(why, sizeof why, "tilt beyond the limit (roll %.1f, pitch %.1f deg)",
                 s.att.roll_rad * 180.0 / CTL_PI, s.att.pitch_rad * 180.0 / CTL_PI);
        enter_safe(c, ev, why);
    }
    if (ok && c->state != CTL_SAFE) {
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            double p_t[3];
            for (int i = 0; i < 3; i++) {
                p_t[i] = s.legs[l].p_m[i];
            }
            kin_trunk_to_h(&s.att, p_t, c->foot_body_h_m[l]);
        }
    }
    if (c->pending_start) {
        c->pending_start = 0;
        if (c->state == CTL_IDLE && ok) {
            start_trot(c, s.att.yaw_rad, ev);
        }
    }

    if (c->state == CTL_SAFE || !ok) {
        ctl_safe_command(&c->cfg, ok ? in : NULL, out);
        c->have_q_prev = 0;
    } else {
        const ctl_config_t *f = &c->cfg;
        jctl_ref_t jr;
        double *q_des = jr.q_des_rad;
        double load[HYQ_N_LEGS];
        if (c->state == CTL_IDLE) {
            /* Stand: blend in joint space from the pose found to the stand pose. */
            if (!c->have_ramp0) {
                memcpy(c->q_ramp0_rad, in->q_rad, sizeof c->q_ramp0_rad);
                c->have_ramp0 = 1;
                c->ramp_s = 0.0;
            }
            c->ramp_s += dt_s;
            double w = f->stand_ramp_s > 0.0 ? smooth01(c->ramp_s / f->stand_ramp_s) : 1.0;
            for (int j = 0; j < HYQ_N_JOINTS; j++) {
                q_des[j] = c->q_ramp0_rad[j] + w * (hyq_stand_pose_rad(j) - c->q_ramp0_rad[j]);
            }
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                load[l] = 1.0;
                c->load[l] = 1.0;
            }
        } else {
            double ref[HYQ_N_LEGS][3];
            trot_refs(c, &s, status, ev, dt_s, ref);
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                double p_t[3], rel_t[3];
                kin_h_to_trunk(&s.att, ref[l], rel_t);
                for (int i = 0; i < 3; i++) {
                    p_t[i] = s.hip_t[l][i] + rel_t[i];
                }
                double q[3];
                int rc = kin_ik(l, p_t, q, NULL);
                for (int j = 0; j < 3; j++) {
                    q_des[3 * l + j] =
                        rc == KIN_EINVAL
                            ? (c->have_q_prev ? c->q_des_prev_rad[3 * l + j] : in->q_rad[3 * l + j])
                            : q[j];
                }
                load[l] = c->load[l];
                if (status) {
                    for (int i = 0; i < 3; i++) {
                        status->foot_ref_m[3 * l + i] = ref[l][i];
                    }
                }
            }
        }
        /* trunk_: attitude virtual model over the stance legs; the height is held by the
         * kinematic stance references, so the model only damps vertical motion (kp_height 0).
         * A leg whose load ramps in gets its share scaled (no force step at touchdown). */
        trunk_in_t ti = {{0}, 0.0, 0.0};
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            ti.stance[l] = load[l] > 0.0;
        }
        trunk_out_t to;
        int trc = trunk_step_kin(&c->trunk_cfg, &ti, s.legs, in->qd_rad_s, in->imu_gyro_rad_s,
                                 &s.att, &to);
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            for (int jj = 0; jj < 3; jj++) {
                int j = 3 * l + jj;
                /* gravity of the leg plus its share of the trunk (0 if trunk_ had nothing) */
                double tt = trc == TRUNK_OK ? to.tau_nm[j] * load[l] : 0.0;
                jr.tau_ff_nm[j] = s.tau_g[l][jj] + tt;
                /* the reference's own rate; jctl low-passes it and keeps it in range */
                jr.qd_des_rad_s[j] =
                    c->have_q_prev ? (q_des[j] - c->q_des_prev_rad[j]) / dt_s : 0.0;
                c->q_des_prev_rad[j] = q_des[j];
            }
        }
        c->have_q_prev = 1;
        uint32_t why = jctl_step(&c->jctl, &c->jctl_cfg, in, &jr, c->clock_us, out);
        if (why) {
            char text[64];
            snprintf(text, sizeof text, "joint control: %s", jctl_reason_text(why));
            enter_safe(c, ev, text);
            ctl_safe_command(&c->cfg, in, out);
            c->have_q_prev = 0;
        }
    }
    out->seq = ++c->cmd_seq;
    c->t_s += dt_s;

    if (status) {
        status->t_us = ok ? in->t_us : c->last_t_us;
        status->ctl_state = (int8_t)c->state;
        status->gait_running = c->state == CTL_TROT;
        status->reflex_enabled = (int8_t)c->reflex_enable;
        status->adapt_enabled = (int8_t)c->adapt_enable;
        status->speed_m_s = c->speed_m_s;
        status->step_height_m = c->step_height_m;
        status->step_length_m = step_length_of(c);
        status->frequency_hz = c->frequency_hz;
        if (ok) {
            status->roll_rad = s.att.roll_rad;
            status->pitch_rad = s.att.pitch_rad;
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                status->grf_valid[l] = (int8_t)s.grf.valid[l];
                for (int i = 0; i < 3; i++) {
                    status->grf_trunk_n[3 * l + i] = s.grf.f_trunk_n[l][i];
                    status->grf_horiz_n[3 * l + i] = s.grf.f_h_n[l][i];
                    status->foot_meas_m[3 * l + i] = s.foot_h[l][i];
                }
            }
        }
    }
}
