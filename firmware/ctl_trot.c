/* ctl_trot: the trot mode of ctl_. See ctl.h and docs/closed-loop.md.
 *
 * Per tick: contact (touchdown, impact; with the CPG phase of the previous tick, as the force was
 * measured with that reference commanded) -> touchdown hold -> cpg (cut at touchdown) ->
 * terrain_sense (odometry, footholds) -> touchdown / lift-off bookkeeping (stepup_ plans the hind
 * swings) -> terrain_step (step, stall, body height) -> stepup_step (transition gait) -> reflex
 * (on a frontal impact) -> foot reference in the horizontal frame = ellipse origin + terrain
 * shift + CPG + reflex + step-up + held offsets -> IK.
 * Offsets that the CPG does not know about (reflex, hind step-up) are captured at touchdown and
 * held through the stance, so that the stance foot does not get pushed into the ground when the
 * reflex decays; they fade out over the first half of the next swing, while the ellipse origin
 * moves to the elevation the foot found (terrain shift). */
#include <math.h>
#include <string.h>

#include "firmware/ctl_mode.h"

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* ---- the gait in use -------------------------------------------------------------------- */
/* Frequency and duty: the operator's, or the hind transition's (longer swings for the high
 * lift). */
static double freq_of(const ctl_t *c, const ctl_gait_t *g)
{
    return stepup_freq_hz(&c->stepup, &c->cfg.stepup, g->frequency_hz);
}

static double duty_of(const ctl_t *c)
{
    return stepup_duty(&c->stepup, &c->cfg.stepup, c->cfg.duty_factor);
}

double ctl_gait_step_length_m(const ctl_t *c, const ctl_gait_t *g)
{
    if (g->step_length_m > 0.0) {
        /* an explicit Ls walks Ls * f / duty: the negotiation speed scales it the same way */
        double per_m_s = cpg_step_length_for_speed(1.0, duty_of(c), freq_of(c, g));
        double v = per_m_s > 0.0 ? g->step_length_m / per_m_s : 0.0;
        double vn = stepup_speed_m_s(&c->stepup, &c->cfg.stepup, v);
        return v > 0.0 && vn != v ? g->step_length_m * vn / v : g->step_length_m;
    }
    double v = stepup_speed_m_s(&c->stepup, &c->cfg.stepup, g->speed_m_s);
    double ls = cpg_step_length_for_speed(v, duty_of(c), freq_of(c, g));
    /* Zero speed is a trot in place: the oscillator needs a (tiny) ellipse width. */
    return ls > 0.002 ? ls : 0.002;
}

void ctl_gait_cpg_config(const ctl_t *c, const ctl_gait_t *g, cpg_config_t *cc)
{
    *cc = c->cfg.cpg;
    cc->step_length_m = ctl_gait_step_length_m(c, g);
    cc->step_height_m = g->step_height_m;
    cc->step_freq_hz = freq_of(c, g);
    cc->duty_factor = duty_of(c);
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

/* Ellipse origin height of a leg above its nominal one: the terrain's, or the hind
 * transition's. */
static double shift_target(const ctl_t *c, int leg)
{
    const terrain_est_t *e = &c->terrain.est;
    double tz =
        terrain_origin_z(e, &c->cfg.terrain, leg, c->gait.adapt_enable, c->cpg_out.step_height_m);
    return stepup_origin_z(&c->stepup, &c->cfg.stepup, leg, e, c->gait.adapt_enable, tz);
}

/* Every module of the trot starts fresh here (reset keeps the configs). */
void ctl_trot_start(ctl_t *c, double yaw_rad, ctl_events_t *ev)
{
    /* The nominal origins are the config's and the stand pose's alone: once per trot, not
     * every tick (4 forward kinematics a tick were 6 % of ctl_step's instructions). */
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        stand_origin(&c->cfg, l, c->stand_org_m[l]);
    }
    stepup_reset(&c->stepup);
    terrain_reset(&c->terrain);
    cpg_config_t cc;
    ctl_gait_cpg_config(c, &c->gait, &cc);
    cpg_init(&c->cpg, &cc, NULL, 0); /* validated with every gait change */
    cpg_in_t none = {{0}};
    cpg_step(&c->cpg, &none, &c->cpg_out, 1e-6);
    contact_reset(&c->contact);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        reflex_reset(&c->reflex[l]);
        memset(&c->rfx_out[l], 0, sizeof c->rfx_out[l]);
        double keep[3];
        memcpy(keep, c->leg[l].ref_prev_m, sizeof keep);
        memset(&c->leg[l], 0, sizeof c->leg[l]);
        memcpy(c->leg[l].ref_prev_m, keep, sizeof keep);
        c->leg[l].load = c->cpg_out.leg[l].swing ? 0.0 : 1.0;
    }
    c->yaw0_rad = yaw_rad;
    c->blend_s = 0.0;
    ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, -1,
                   "trot started (Ls %.3f m, Hs %.3f m, %.2f Hz)", cc.step_length_m,
                   cc.step_height_m, cc.step_freq_hz);
}

/* ---- touchdown and lift-off ------------------------------------------------------------- */
/* Contact detection, then the touchdown hold: a touchdown high in the ellipse would become a
 * stance line the oscillator never climbs back over (no lift-off). The foot is held where it
 * touched, and the CPG hears of the touchdown only once its own reference is down to td_max. */
static void touchdowns(ctl_t *c, const ctl_sense_t *s, contact_out_t *co, cpg_in_t *cin,
                       ctl_events_t *ev, double dt_s)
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
    contact_step(&c->contact, &ci, co, dt_s);

    const double td_max = 0.5 * c->cpg_out.step_height_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &c->cpg_out.leg[l];
        ctl_leg_t *lg = &c->leg[l];
        /* a high swing is in the air until it comes down to land: a force read before that
         * is the swing's own dynamics (or the corner under the foot) */
        int early = stepup_early(&c->stepup, &f->stepup, l, lg->swing_t_s, c->cpg_out.swing_time_s);
        if (co->touchdown[l] && o->swing && !lg->td_pending && !early) {
            lg->td_pending = 1;
            /* held at the reference of the previous tick (the force was felt with it
             * commanded); a hold at the measured foot would ratchet the trunk down by its sag */
            memcpy(lg->td_ref_m, lg->ref_prev_m, sizeof lg->td_ref_m);
            if (c->reflex[l].active) {
                reflex_reset(&c->reflex[l]);
                ctl_push_event(ev, c->last_t_us, CTL_EV_REFLEX_END, l, "%s reflex end (touchdown)",
                               hyq_leg_name(l));
            }
            memset(&c->rfx_out[l], 0, sizeof c->rfx_out[l]);
        }
        cin->touchdown[l] = lg->td_pending && (o->z_m <= td_max || !o->swing);
    }
}

/* terrain_sense over the stance feet; its elevation changes as events. */
static void sense_terrain(ctl_t *c, const ctl_sense_t *s, terrain_in_t *tin, ctl_events_t *ev)
{
    const cpg_out_t *cp = &c->cpg_out;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        tin->stance[l] = !cp->leg[l].swing && !cp->leg[l].touchdown;
        tin->loaded[l] = c->leg[l].load >= 1.0;
        tin->fz_n[l] = s->grf.valid[l] ? s->grf.f_h_n[l][2] : 0.0;
        tin->vz_m_s[l] = s->vel_h[l][2];
        memcpy(tin->foot_m[l], s->foot_body[l], sizeof tin->foot_m[l]);
    }
    tin->hind_rules = c->cfg.stepup.blind;
    tin->adapt = c->gait.adapt_enable;
    tin->speed_m_s = cp->speed_m_s;
    terrain_out_t tout;
    terrain_sense(&c->terrain, &c->cfg.terrain, tin, &tout);
    const double *el = c->terrain.est.elev_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (tout.elev_changed[l]) {
            ctl_event_t *e = ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, l,
                                            "%s foothold elevation %.3f m (was %.3f)",
                                            hyq_leg_name(l), el[l], tout.elev_before_m[l]);
            if (e) {
                e->value[0] = el[l];
                e->value[1] = tout.elev_before_m[l];
            }
        }
    }
}

/* A hind swing planned at lift-off from what the front feet found. */
static void plan_swing(ctl_t *c, const ctl_sense_t *s, int leg, ctl_events_t *ev)
{
    stepup_in_t in = {.ter = &c->terrain.est,
                      .speed_m_s = c->cpg_out.speed_m_s,
                      .step_freq_hz = c->cpg_out.step_freq_hz,
                      .zs_m = c->leg[leg].zs_m,
                      .foot_x_m = s->foot_body[leg][0]};
    stepup_out_t out;
    stepup_liftoff(&c->stepup, &c->cfg.stepup, leg, &in, &out);
    const stepup_swing_t *su = &c->stepup.leg[leg];
    if (out.plan == STEPUP_HIGH) {
        ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, leg,
                       "%s high swing: step %.3f m, apex %.3f m, reach +%.3f m", hyq_leg_name(leg),
                       su->land_m, su->bump_m, su->ext_m);
    } else if (out.plan == STEPUP_ODO) {
        ctl_event_t *e =
            ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, leg,
                           "%s step-up swing: face %.3f m ahead, step %.3f m, reach +%.3f m",
                           hyq_leg_name(leg), out.face_m, su->land_m, su->ext_m);
        if (e) {
            e->value[0] = out.face_m;
            e->value[1] = su->land_m;
            e->value[2] = su->ext_m;
        }
    }
}

/* Stance starts where the foot was held; a swing's ellipse is centred on the terrain target,
 * the gap from the stance height (and the held x) fading out over the first half of it. */
static void phase_changes(ctl_t *c, const ctl_sense_t *s, double org[HYQ_N_LEGS][3],
                          ctl_events_t *ev)
{
    const double body_z = c->terrain.est.body_z_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &c->cpg_out.leg[l];
        ctl_leg_t *lg = &c->leg[l];
        if (o->touchdown) {
            lg->hold_m[0] = lg->td_ref_m[0] - (org[l][0] + o->x_m);
            lg->zs_m = lg->td_ref_m[2] - org[l][2];
            lg->hold_fade_m[0] = lg->hold_fade_m[1] = 0.0;
            lg->td_pending = 0;
            int unsure;
            double up_m;
            stepup_touchdown(&c->stepup, l, s->foot_h[l][2] - org[l][2], &unsure, &up_m);
            terrain_touchdown(&c->terrain, l, unsure, up_m);
            lg->load = 0.0;
            ctl_push_event(ev, c->last_t_us, CTL_EV_TOUCHDOWN, l, "%s touchdown", hyq_leg_name(l));
        }
        if (o->liftoff) {
            lg->shift_z_m = shift_target(c, l);
            lg->hold_fade_m[0] = lg->hold_m[0];
            lg->hold_fade_m[1] = lg->zs_m - (lg->shift_z_m - body_z + o->z_m);
            lg->hold_m[0] = 0.0;
            lg->swing_t_s = 0.0;
            lg->load = 0.0;
            plan_swing(c, s, l, ev);
            ctl_push_event(ev, c->last_t_us, CTL_EV_LIFTOFF, l, "%s lift-off", hyq_leg_name(l));
        }
    }
}

/* terrain_step (step, stall, body) and stepup_step (the transition gait, which changes the
 * CPG's frequency and duty). */
static void terrain_and_transition(ctl_t *c, const terrain_in_t *tin, ctl_events_t *ev, double dt_s)
{
    const terrain_est_t *te = &c->terrain.est;
    terrain_out_t tout;
    terrain_step(&c->terrain, &c->cfg.terrain, tin, &tout, dt_s);
    if (tout.front_up_now) {
        ctl_event_t *e = ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, -1,
                                        "front feet up a %.3f m step, face at odometry x %.3f m",
                                        te->step_h_m, te->face_x_m);
        if (e) {
            e->value[0] = te->step_h_m;
            e->value[1] = te->face_x_m;
        }
    }
    stepup_in_t sin = {
        .ter = te, .speed_m_s = c->cpg_out.speed_m_s, .speed_cmd_m_s = c->gait.speed_m_s};
    stepup_out_t sout;
    stepup_step(&c->stepup, &c->cfg.stepup, &sin, &sout, dt_s);
    if (sout.changed) {
        cpg_config_t cc;
        ctl_gait_cpg_config(c, &c->gait, &cc);
        if (cpg_set_config(&c->cpg, &cc, NULL, 0) == 0) {
            ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, -1,
                           "step: hind transition %s, %.2f Hz, %.3f m/s%s",
                           c->stepup.trans ? "on" : "off", cc.step_freq_hz,
                           stepup_speed_m_s(&c->stepup, &c->cfg.stepup, c->gait.speed_m_s),
                           c->stepup.negot ? " (negotiating)" : "");
        }
    }
}

/* ---- the reflex and the foot references ------------------------------------------------- */
/* A frontal impact in the ascending swing of a foot that is blocked: it lags its reference.
 * Swing dynamics read as 40-60 N "impacts" too, but the foot follows its reference then. */
static void leg_reflex(ctl_t *c, const ctl_sense_t *s, const contact_out_t *co, int l,
                       ctl_events_t *ev, double dt_s)
{
    const cpg_out_t *cp = &c->cpg_out;
    const cpg_leg_out_t *o = &cp->leg[l];
    double lag = c->leg[l].ref_prev_m[0] - s->foot_h[l][0];
    /* a step-up swing reaches far ahead on purpose (it lags), and is the swing-over; r_max
     * follows the step height in use (the operator's, from the start-up one) */
    reflex_in_t ri = {.trigger = co->impact[l] && !c->stepup.leg[l].active &&
                                 c->gait.reflex_enable && o->swing && !c->leg[l].td_pending,
                      .alpha_rad = o->alpha_rad,
                      .swing_time_s = cp->swing_time_s,
                      .r_scale = cp->step_height_m / c->cfg.step_height_m,
                      .lag_m = lag};
    reflex_out_t *ro = &c->rfx_out[l];
    reflex_step(&c->reflex[l], &ri, ro, dt_s);
    if (ro->started) {
        double fx = s->grf.f_h_n[l][0], fz = s->grf.f_h_n[l][2];
        ctl_event_t *e =
            ctl_push_event(ev, c->last_t_us, CTL_EV_REFLEX_START, l,
                           "%s reflex: alpha %.0f beta %.0f deg, t_rfx %.2f s, %.0f N",
                           hyq_leg_name(l), o->alpha_rad * 180.0 / CTL_PI,
                           co->beta_rad[l] * 180.0 / CTL_PI, ro->t_rfx_s, hypot(fx, fz));
        if (e) {
            e->value[0] = o->alpha_rad;
            e->value[1] = co->beta_rad[l];
            e->value[2] = ro->t_rfx_s;
            e->value[3] = hypot(fx, fz);
        }
        terrain_impact(&c->terrain, l, s->foot_body[l][0]);
        /* every front impact slows the trot for the step (the first one may have been a false
         * one on flat ground, long before the face: seen at 0.28 m/s) */
        if (stepup_impact(&c->stepup, &c->cfg.stepup, l, c->gait.speed_m_s)) {
            cpg_config_t cc;
            ctl_gait_cpg_config(c, &c->gait, &cc);
            (void)cpg_set_config(&c->cpg, &cc, NULL, 0); /* a valid gait, slower */
        }
    }
    if (ro->ended) {
        ctl_push_event(ev, c->last_t_us, CTL_EV_REFLEX_END, l, "%s reflex end", hyq_leg_name(l));
    }
}

/* A swing foot: ellipse on its shifted origin + reflex + step-up + the fading hold; held in
 * place after a touchdown the CPG has not been told of yet. */
static void swing_ref(ctl_t *c, int l, const double org[3], double dt_s, double ref[3])
{
    const cpg_out_t *cp = &c->cpg_out;
    const cpg_leg_out_t *o = &cp->leg[l];
    ctl_leg_t *lg = &c->leg[l];
    const double body_z = c->terrain.est.body_z_m;
    double t_sw = cp->swing_time_s > 1e-3 ? cp->swing_time_s : 1e-3;
    double sw = lg->swing_t_s / t_sw; /* swing progress */
    lg->swing_t_s += dt_s;
    double fade = 1.0 - ctl_smooth01(sw / 0.5);
    double sx, sz;
    /* the swing's height without step-up, relative to the origin (as zs) */
    double z_sw = lg->shift_z_m - body_z + o->z_m + fade * lg->hold_fade_m[1];
    stepup_offset(&c->stepup, l, sw, z_sw, &sx, &sz);
    double extra_x = c->rfx_out[l].x_m + sx, extra_z = c->rfx_out[l].z_m + sz;
    ref[0] = org[0] + o->x_m + extra_x + fade * lg->hold_fade_m[0];
    ref[2] = org[2] + lg->shift_z_m - body_z + o->z_m + extra_z + fade * lg->hold_fade_m[1];
    if (lg->td_pending) {
        /* touched down, the CPG not told yet: the foot stays, the trunk moves on */
        lg->td_ref_m[0] -= cp->speed_m_s * dt_s;
        ref[0] = lg->td_ref_m[0];
        ref[2] = lg->td_ref_m[2];
    }
}

/* A stance foot: its height settles to the terrain target (kinematic trunk height control),
 * the heading hold rides on its x hold, its load ramps in. */
static void stance_ref(ctl_t *c, const ctl_sense_t *s, int l, const double org[3], double dt_s,
                       double ref[3])
{
    const ctl_config_t *f = &c->cfg;
    ctl_leg_t *lg = &c->leg[l];
    double target = shift_target(c, l) - c->terrain.est.body_z_m;
    double k = dt_s / (f->terrain.stance_tau_s + dt_s);
    lg->zs_m += k * (target - lg->zs_m);
    /* Heading hold: the trot has no yaw control of its own (it turned ~85 deg in a minute); the
     * side it turned towards steps back faster in stance, the other slower. The extra shift
     * rides on the stance hold, faded out in the next swing. */
    double yaw_err = clampd(kin_wrap_pi(s->att.yaw_rad - c->yaw0_rad), -0.3, 0.3);
    double side = hyq_is_left(l) ? 1.0 : -1.0;
    lg->hold_m[0] -= side * f->heading_kp_m_s_rad * yaw_err * dt_s;
    ref[0] = org[0] + c->cpg_out.leg[l].x_m + lg->hold_m[0];
    ref[2] = org[2] + lg->zs_m;
    /* Load the leg in over 30 ms: no step in the virtual-model forces. */
    lg->load = lg->load + dt_s / 0.03 > 1.0 ? 1.0 : lg->load + dt_s / 0.03;
}

/* The foot references of all legs, hip-relative in the horizontal frame. */
static void foot_refs(ctl_t *c, const ctl_sense_t *s, ctl_status_t *status, ctl_events_t *ev,
                      double dt_s, double ref[HYQ_N_LEGS][3])
{
    double(*org)[3] = c->stand_org_m; /* read only */
    contact_out_t co;
    cpg_in_t cin;
    touchdowns(c, s, &co, &cin, ev, dt_s);
    cpg_step(&c->cpg, &cin, &c->cpg_out, dt_s);
    terrain_in_t tin;
    sense_terrain(c, s, &tin, ev);
    phase_changes(c, s, org, ev);
    terrain_and_transition(c, &tin, ev, dt_s);

    const double sb = c->cfg.start_blend_s;
    double blend = sb > 0.0 ? ctl_smooth01(c->blend_s / sb) : 1.0;
    c->blend_s += dt_s;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &c->cpg_out.leg[l];
        leg_reflex(c, s, &co, l, ev, dt_s);
        if (o->swing) {
            swing_ref(c, l, org[l], dt_s, ref[l]);
        } else {
            stance_ref(c, s, l, org[l], dt_s, ref[l]);
        }
        ref[l][1] = org[l][1];
        /* Start: blend from the stand pose into the oscillators. */
        for (int i = 0; i < 3; i++) {
            ref[l][i] = org[l][i] + blend * (ref[l][i] - org[l][i]);
            c->leg[l].ref_prev_m[i] = ref[l][i];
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

void ctl_trot_step(ctl_t *c, const ctl_sense_t *s, const hyq_state_t *in, ctl_status_t *status,
                   ctl_events_t *ev, double dt_s, double q_des[HYQ_N_JOINTS],
                   double load[HYQ_N_LEGS])
{
    double ref[HYQ_N_LEGS][3];
    foot_refs(c, s, status, ev, dt_s, ref);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        double p_t[3], rel_t[3];
        kin_h_to_trunk(&s->att, ref[l], rel_t);
        for (int i = 0; i < 3; i++) {
            p_t[i] = s->hip_t[l][i] + rel_t[i];
        }
        double q[3];
        int rc = kin_ik(l, p_t, q, NULL);
        for (int j = 0; j < 3; j++) {
            /* out of reach: the last reference (or the measured joint at the very start) */
            q_des[3 * l + j] = rc == KIN_EINVAL ? (c->have_q_prev ? c->q_des_prev_rad[3 * l + j]
                                                                  : in->q_rad[3 * l + j])
                                                : q[j];
        }
        load[l] = c->leg[l].load;
        if (status) {
            for (int i = 0; i < 3; i++) {
                status->foot_ref_m[3 * l + i] = ref[l][i];
            }
        }
    }
}
