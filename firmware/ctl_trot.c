/* ctl_trot: the trot mode of ctl_. See ctl.h, firmware/swing.h and docs/closed-loop.md.
 *
 * One tick, stage by stage; within a stage the swing modifiers' hooks run in the order of
 * TROT_MODS (firmware/trot.h), the one list of them:
 *   contact_ (touchdown, impact; with the CPG phase of the previous tick, as the force was
 *   measured with that reference commanded) -> felt touchdowns (td_ignore, td_felt: the
 *   touchdown hold) -> cpg_ (cut at touchdown) -> sense -> per leg: touchdown | liftoff (the
 *   ellipse origin folded over origin_z first) -> tick -> impact -> the gait in use (folded over
 *   the gait hooks) -> per leg: the foot reference = ellipse origin + CPG + the sum of the
 *   offset hooks + the held offsets -> IK.
 * Offsets that the CPG does not know about (reflex, hind step-up) are captured at touchdown and
 * held through the stance, so that the stance foot does not get pushed into the ground when the
 * reflex decays; they fade out over the first half of the next swing, while the ellipse origin
 * moves to the elevation the foot found (terrain shift). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "firmware/ctl_mode.h"

/* ---- the swing modifiers: where each one's state and config live -------------------------- */
typedef struct {
    const swing_mod_t *mod;
    size_t state_off; /* in trot_t */
    size_t cfg_off;   /* in ctl_config_t */
} mod_slot_t;

#define MOD_SLOT(m, type) {&m##_swing, offsetof(trot_t, m), offsetof(ctl_config_t, m)},
static const mod_slot_t mods[] = {TROT_MODS(MOD_SLOT)};
#undef MOD_SLOT
enum { N_MODS = (int)(sizeof mods / sizeof mods[0]) };

static void *mod_state(ctl_t *c, int i)
{
    return (char *)&c->trot + mods[i].state_off;
}

static const void *mod_state_c(const ctl_t *c, int i)
{
    return (const char *)&c->trot + mods[i].state_off;
}

static const void *mod_cfg(const ctl_t *c, int i)
{
    return (const char *)&c->cfg + mods[i].cfg_off;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

double ctl_smooth01(double t)
{
    t = clampd(t, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

static double ctl_dsmooth01(double t)
{
    return t > 0.0 && t < 1.0 ? 6.0 * t * (1.0 - t) : 0.0;
}

/* ---- the gait in use -------------------------------------------------------------------- */
/* g folded over the gait hooks, in ascending gait_priority (list order among equals). */
static void fold_gait(const ctl_t *c, swing_gait_t *g)
{
    int done[N_MODS] = {0};
    for (int k = 0; k < N_MODS; k++) {
        int next = -1;
        for (int i = 0; i < N_MODS; i++) {
            if (!done[i] &&
                (next < 0 || mods[i].mod->gait_priority < mods[next].mod->gait_priority)) {
                next = i;
            }
        }
        done[next] = 1;
        if (mods[next].mod->gait) {
            mods[next].mod->gait(mod_state_c(c, next), mod_cfg(c, next), g);
        }
    }
}

/* The operator's gait g (frequency, duty, speed) and the one in use. */
static swing_gait_t gait_cmd(const ctl_t *c, const ctl_gait_t *g)
{
    swing_gait_t sg = {g->frequency_hz, c->cfg.duty_factor, g->speed_m_s};
    return sg;
}

double ctl_gait_step_length_m(const ctl_t *c, const ctl_gait_t *g)
{
    swing_gait_t use = gait_cmd(c, g);
    fold_gait(c, &use);
    if (g->step_length_m > 0.0) {
        /* an explicit Ls walks Ls * f / duty: a speed override scales it the same way */
        double per_m_s = cpg_step_length_for_speed(1.0, use.duty, use.freq_hz);
        double v = per_m_s > 0.0 ? g->step_length_m / per_m_s : 0.0;
        swing_gait_t at_v = gait_cmd(c, g);
        at_v.speed_m_s = v;
        fold_gait(c, &at_v);
        double vn = at_v.speed_m_s;
        return v > 0.0 && vn != v ? g->step_length_m * vn / v : g->step_length_m;
    }
    double ls = cpg_step_length_for_speed(use.speed_m_s, use.duty, use.freq_hz);
    /* Zero speed is a trot in place: the oscillator needs a (tiny) ellipse width. */
    return ls > 0.002 ? ls : 0.002;
}

void ctl_gait_cpg_config(const ctl_t *c, const ctl_gait_t *g, cpg_config_t *cc)
{
    swing_gait_t use = gait_cmd(c, g);
    fold_gait(c, &use);
    *cc = c->cfg.cpg;
    cc->step_length_m = ctl_gait_step_length_m(c, g);
    cc->step_height_m = g->step_height_m;
    cc->step_freq_hz = use.freq_hz;
    cc->duty_factor = use.duty;
}

/* The CPG follows the gait in use (the modifiers' overrides change it within a tick). */
static void follow_gait(ctl_t *c)
{
    cpg_config_t cc;
    ctl_gait_cpg_config(c, &c->gait, &cc);
    const cpg_config_t *now = &c->trot.cpg.cfg;
    if (cc.step_length_m != now->step_length_m || cc.step_height_m != now->step_height_m ||
        cc.step_freq_hz != now->step_freq_hz || cc.duty_factor != now->duty_factor) {
        (void)cpg_set_config(&c->trot.cpg, &cc, NULL, 0); /* a valid gait, slower */
    }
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

/* Ellipse origin height of a leg above its nominal one, folded over the origin_z hooks. */
static double shift_target(const ctl_t *c, const swing_ctx_t *x, int leg)
{
    double z = 0.0;
    for (int i = 0; i < N_MODS; i++) {
        if (mods[i].mod->origin_z) {
            z = mods[i].mod->origin_z(mod_state_c(c, i), mod_cfg(c, i), leg, x, z);
        }
    }
    return z;
}

/* Every module of the trot starts fresh here (reset keeps the configs). */
void ctl_trot_reset_mods(ctl_t *c)
{
    for (int i = 0; i < N_MODS; i++) {
        if (mods[i].mod->reset) {
            mods[i].mod->reset(mod_state(c, i), mod_cfg(c, i));
        }
    }
}

void ctl_trot_start(ctl_t *c, double yaw_rad, ctl_events_t *ev)
{
    trot_t *t = &c->trot;
    /* The nominal origins are the config's and the stand pose's alone: once per trot, not
     * every tick (4 forward kinematics a tick were 6 % of ctl_step's instructions). */
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        stand_origin(&c->cfg, l, t->stand_org_m[l]);
    }
    ctl_trot_reset_mods(c);
    cpg_config_t cc;
    ctl_gait_cpg_config(c, &c->gait, &cc);
    cpg_init(&t->cpg, &cc, NULL, 0); /* validated with every gait change */
    cpg_in_t none = {{0}};
    cpg_step(&t->cpg, &none, &t->cpg_out, 1e-6);
    contact_reset(&t->contact);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        double keep[3];
        memcpy(keep, t->leg[l].ref_prev_m, sizeof keep);
        memset(&t->leg[l], 0, sizeof t->leg[l]);
        memcpy(t->leg[l].ref_prev_m, keep, sizeof keep);
        t->leg[l].load = t->cpg_out.leg[l].swing ? 0.0 : 1.0;
    }
    t->yaw0_rad = yaw_rad;
    t->blend_s = 0.0;
    ctl_push_event(ev, c->last_t_us, CTL_EV_INFO, -1,
                   "trot started (Ls %.3f m, Hs %.3f m, %.2f Hz)", cc.step_length_m,
                   cc.step_height_m, cc.step_freq_hz);
}

/* ---- the context the hooks see ------------------------------------------------------------ */
/* A joint of the leg within this of its URDF range's end. */
#define AT_LIMIT_RAD 0.02

static void ctx_init(ctl_t *c, const ctl_sense_t *s, const hyq_state_t *in, ctl_events_t *ev,
                     swing_ctx_t *x)
{
    trot_t *t = &c->trot;
    memset(x, 0, sizeof *x);
    x->cpg = &t->cpg_out; /* current: cpg_step updates it mid-tick */
    x->ter = &t->terrain.est;
    x->speed_cmd_m_s = c->gait.speed_m_s;
    x->freq_cmd_hz = c->gait.frequency_hz;
    x->duty_cmd = c->cfg.duty_factor;
    x->reflex_enable = c->gait.reflex_enable;
    x->adapt_enable = c->gait.adapt_enable;
    x->hind_rules = c->cfg.stepup.blind;
    x->t_us = c->last_t_us;
    x->ev = ev;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        swing_leg_t *g = &x->leg[l];
        g->cpg = &t->cpg_out.leg[l];
        memcpy(g->foot_h_m, s->foot_h[l], sizeof g->foot_h_m);
        memcpy(g->foot_body_m, s->foot_body[l], sizeof g->foot_body_m);
        memcpy(g->vel_h_m_s, s->vel_h[l], sizeof g->vel_h_m_s);
        for (int i = 0; i < 3; i++) {
            g->grf_h_n[i] = s->grf.f_h_n[l][i];
        }
        g->grf_valid = s->grf.valid[l];
        g->intent = &t->leg[l].intent;
        for (int j = 0; j < 3; j++) {
            hyq_range_t r = hyq_joint_range(3 * l + j);
            double q = in->q_rad[3 * l + j];
            g->at_limit |= q < r.lower_rad + AT_LIMIT_RAD || q > r.upper_rad - AT_LIMIT_RAD;
        }
    }
}

/* What changes per leg during the tick, as it is now. */
static void ctx_legs(const ctl_t *c, swing_ctx_t *x)
{
    const trot_t *t = &c->trot;
    x->r_scale = t->cpg_out.step_height_m / c->cfg.step_height_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        swing_leg_t *g = &x->leg[l];
        const trot_leg_t *lg = &t->leg[l];
        g->zs_m = lg->zs_m;
        g->swing_t_s = lg->swing_t_s;
        g->td_pending = lg->td_pending;
        g->lag_m = lg->ref_prev_m[0] - g->foot_h_m[0];
    }
}

/* ---- touchdown and lift-off ------------------------------------------------------------- */
/* Contact detection, then the touchdown hold: a touchdown high in the ellipse would become a
 * stance line the oscillator never climbs back over (no lift-off). The foot is held where it
 * touched, and the CPG hears of the touchdown only once its own reference is down to td_max. */
static void touchdowns(ctl_t *c, swing_ctx_t *x, contact_out_t *co, cpg_in_t *cin, double dt_s)
{
    trot_t *t = &c->trot;
    contact_in_t ci;
    memset(&ci, 0, sizeof ci);
    /* the ground the robot stands on: its lowest stance foot (trunk origin, horizontal frame;
     * not the hip: a pitching trunk moves a hind hip by centimetres) */
    double ground_z = INFINITY;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (!t->cpg_out.leg[l].swing && x->leg[l].foot_body_m[2] < ground_z) {
            ground_z = x->leg[l].foot_body_m[2];
        }
    }
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        ci.alpha_rad[l] = t->cpg_out.leg[l].alpha_rad;
        /* Only a real swing is examined; the start blend is not one yet. */
        ci.swing[l] = t->cpg_out.leg[l].swing && t->blend_s >= c->cfg.start_blend_s;
        for (int i = 0; i < 3; i++) {
            ci.grf_n[l][i] = x->leg[l].grf_h_n[i];
        }
        ci.grf_valid[l] = x->leg[l].grf_valid;
        /* above the lowest stance foot, at the same instant (a heaving trunk moves both alike);
         * a foot that lifted off from a step's top (hind feet below) above that level */
        double up = t->leg[l].liftoff_z_m > 0.04 ? t->leg[l].liftoff_z_m : 0.0;
        ci.rise_m[l] = isfinite(ground_z) ? x->leg[l].foot_body_m[2] - ground_z - up : 0.0;
        /* a joint on its stop reads as a force the foot does not feel (the stop's torque is not
         * in the measured one): no impact from it */
        ci.at_limit[l] = x->leg[l].at_limit;
    }
    contact_step(&t->contact, &ci, co, dt_s);

    ctx_legs(c, x);
    const double td_max = 0.5 * t->cpg_out.step_height_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &t->cpg_out.leg[l];
        trot_leg_t *lg = &t->leg[l];
        int ignore = 0;
        for (int i = 0; i < N_MODS && !ignore; i++) {
            const swing_mod_t *m = mods[i].mod;
            ignore = m->td_ignore && m->td_ignore(mod_state_c(c, i), mod_cfg(c, i), l, x);
        }
        if (co->touchdown[l] && o->swing && !lg->td_pending && !ignore) {
            lg->td_pending = 1;
            /* held at the reference of the previous tick (the force was felt with it
             * commanded); a hold at the measured foot would ratchet the trunk down by its sag */
            memcpy(lg->td_ref_m, lg->ref_prev_m, sizeof lg->td_ref_m);
            /* the event when it is felt (its latency is graded against the truth); the CPG's
             * stance may start a few ticks later */
            ctl_event_t *e = ctl_push_event(x->ev, x->t_us, CTL_EV_TOUCHDOWN, l, "%s touchdown",
                                            hyq_leg_name(l));
            if (e) {
                e->value[0] = x->leg[l].grf_h_n[2];
            }
            for (int i = 0; i < N_MODS; i++) {
                if (mods[i].mod->td_felt) {
                    mods[i].mod->td_felt(mod_state(c, i), mod_cfg(c, i), l, x);
                }
            }
        }
        cin->touchdown[l] = lg->td_pending && (o->z_m <= td_max || !o->swing);
    }
}

/* How far a foot lifting off stands above the lowest other stance foot (trunk origin, horizontal
 * frame: differences at one instant, so the trunk's heave and pitch drop out). */
static double lift_above_ground(const ctl_t *c, const swing_ctx_t *x, int leg)
{
    double low = INFINITY;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        if (l != leg && !c->trot.cpg_out.leg[l].swing && x->leg[l].foot_body_m[2] < low) {
            low = x->leg[l].foot_body_m[2];
        }
    }
    return isfinite(low) ? x->leg[leg].foot_body_m[2] - low : 0.0;
}

/* Stance starts where the foot was held; a swing's ellipse is centred on the terrain target,
 * the gap from the stance height (and the held x) fading out over the first half of it. */
static void phase_changes(ctl_t *c, swing_ctx_t *x, ctl_events_t *ev)
{
    trot_t *t = &c->trot;
    const double(*org)[3] = (const double(*)[3])t->stand_org_m;
    const double body_z = t->terrain.est.body_z_m;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &t->cpg_out.leg[l];
        trot_leg_t *lg = &t->leg[l];
        swing_leg_t *g = &x->leg[l];
        if (o->touchdown) {
            lg->hold_m[0] = lg->td_ref_m[0] - (org[l][0] + o->x_m);
            lg->zs_m = lg->td_ref_m[2] - org[l][2];
            lg->hold_fade_m[0] = lg->hold_fade_m[1] = 0.0;
            lg->td_pending = 0;
            ctx_legs(c, x);
            g->td_z_m = g->foot_h_m[2] - org[l][2];
            for (int i = 0; i < N_MODS; i++) {
                if (mods[i].mod->touchdown) {
                    mods[i].mod->touchdown(mod_state(c, i), mod_cfg(c, i), l, x);
                }
            }
            memset(&lg->intent, 0, sizeof lg->intent);
            lg->load = 0.0;
        }
        if (o->liftoff) {
            memset(&lg->intent, 0, sizeof lg->intent);
            lg->shift_z_m = shift_target(c, x, l);
            lg->hold_fade_m[0] = lg->hold_m[0];
            lg->hold_fade_m[1] = lg->zs_m - (lg->shift_z_m - body_z + o->z_m);
            lg->hold_m[0] = 0.0;
            lg->swing_t_s = 0.0;
            lg->liftoff_z_m = lift_above_ground(c, x, l);
            lg->load = 0.0;
            ctx_legs(c, x);
            for (int i = 0; i < N_MODS; i++) {
                if (mods[i].mod->liftoff) {
                    mods[i].mod->liftoff(mod_state(c, i), mod_cfg(c, i), l, x);
                }
            }
            ctl_push_event(ev, c->last_t_us, CTL_EV_LIFTOFF, l, "%s lift-off", hyq_leg_name(l));
        }
    }
}

/* The tick hooks (terrain's step, the transition gait, the reflex), then the impacts they took,
 * then the gait in use. */
static void ticks(ctl_t *c, swing_ctx_t *x, const contact_out_t *co, double dt_s)
{
    ctx_legs(c, x);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        x->leg[l].impact = co->impact[l];
        x->leg[l].beta_rad = co->beta_rad[l];
        x->leg[l].impact_taken = 0;
    }
    for (int i = 0; i < N_MODS; i++) {
        if (mods[i].mod->tick) {
            mods[i].mod->tick(mod_state(c, i), mod_cfg(c, i), x, dt_s);
        }
    }
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        for (int i = 0; x->leg[l].impact_taken && i < N_MODS; i++) {
            if (mods[i].mod->impact) {
                mods[i].mod->impact(mod_state(c, i), mod_cfg(c, i), l, x);
            }
        }
    }
    follow_gait(c);
}

/* ---- the foot references ---------------------------------------------------------------- */
/* A swing foot: ellipse on its shifted origin + the modifiers' offsets + the fading hold; held
 * in place after a touchdown the CPG has not been told of yet. */
static void swing_ref(ctl_t *c, swing_ctx_t *x, int l, const double org[3], double dt_s,
                      double ref[3])
{
    trot_t *t = &c->trot;
    const cpg_out_t *cp = &t->cpg_out;
    const cpg_leg_out_t *o = &cp->leg[l];
    trot_leg_t *lg = &t->leg[l];
    const double body_z = t->terrain.est.body_z_m;
    double t_sw = cp->swing_time_s > 1e-3 ? cp->swing_time_s : 1e-3;
    double sw = lg->swing_t_s / t_sw; /* swing progress */
    lg->swing_t_s += dt_s;
    double fade = 1.0 - ctl_smooth01(sw / 0.5);
    double dfade = -ctl_dsmooth01(sw / 0.5) / (0.5 * t_sw);
    /* the swing without the modifiers, relative to the origin (as zs) */
    swing_leg_t *g = &x->leg[l];
    g->progress = sw;
    g->base.p_m[0] = o->x_m + fade * lg->hold_fade_m[0];
    g->base.p_m[1] = lg->shift_z_m - body_z + o->z_m + fade * lg->hold_fade_m[1];
    g->base.v_m_s[0] = o->xd_m_s + dfade * lg->hold_fade_m[0];
    g->base.v_m_s[1] = o->zd_m_s + dfade * lg->hold_fade_m[1];
    swing_offset_t sum = {{0.0, 0.0}, {0.0, 0.0}};
    for (int i = 0; i < N_MODS; i++) {
        if (mods[i].mod->offset) {
            mods[i].mod->offset(mod_state_c(c, i), mod_cfg(c, i), l, x, &sum);
        }
    }
    ref[0] = org[0] + o->x_m + sum.p_m[0] + fade * lg->hold_fade_m[0];
    ref[2] = org[2] + lg->shift_z_m - body_z + o->z_m + sum.p_m[1] + fade * lg->hold_fade_m[1];
    if (lg->td_pending) {
        /* touched down, the CPG not told yet: the foot stays, the trunk moves on */
        lg->td_ref_m[0] -= cp->speed_m_s * dt_s;
        ref[0] = lg->td_ref_m[0];
        ref[2] = lg->td_ref_m[2];
    }
}

/* A stance foot: its height settles to the terrain target (kinematic trunk height control),
 * the heading hold rides on its x hold, its load ramps in. */
static void stance_ref(ctl_t *c, const ctl_sense_t *s, const swing_ctx_t *x, int l,
                       const double org[3], double dt_s, double ref[3])
{
    const ctl_config_t *f = &c->cfg;
    trot_t *t = &c->trot;
    trot_leg_t *lg = &t->leg[l];
    double target = shift_target(c, x, l) - t->terrain.est.body_z_m;
    double k = dt_s / (f->terrain.stance_tau_s + dt_s);
    lg->zs_m += k * (target - lg->zs_m);
    /* Heading hold: the trot has no yaw control of its own (it turned ~85 deg in a minute); the
     * side it turned towards steps back faster in stance, the other slower. The extra shift
     * rides on the stance hold, faded out in the next swing. */
    double yaw_err = clampd(kin_wrap_pi(s->att.yaw_rad - t->yaw0_rad), -0.3, 0.3);
    double side = hyq_is_left(l) ? 1.0 : -1.0;
    lg->hold_m[0] -= side * f->heading_kp_m_s_rad * yaw_err * dt_s;
    ref[0] = org[0] + t->cpg_out.leg[l].x_m + lg->hold_m[0];
    ref[2] = org[2] + lg->zs_m;
    /* Load the leg in over 30 ms: no step in the virtual-model forces. */
    lg->load = lg->load + dt_s / 0.03 > 1.0 ? 1.0 : lg->load + dt_s / 0.03;
}

/* The foot references of all legs, hip-relative in the horizontal frame. */
static void foot_refs(ctl_t *c, const ctl_sense_t *s, const hyq_state_t *in, ctl_status_t *status,
                      ctl_events_t *ev, double dt_s, double ref[HYQ_N_LEGS][3])
{
    trot_t *t = &c->trot;
    const double(*org)[3] = (const double(*)[3])t->stand_org_m;
    swing_ctx_t x;
    ctx_init(c, s, in, ev, &x);
    contact_out_t co;
    cpg_in_t cin;
    touchdowns(c, &x, &co, &cin, dt_s);
    cpg_step(&t->cpg, &cin, &t->cpg_out, dt_s);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &t->cpg_out.leg[l];
        x.leg[l].stance = !o->swing && !o->touchdown;
        x.leg[l].loaded = t->leg[l].load >= 1.0;
    }
    ctx_legs(c, &x);
    for (int i = 0; i < N_MODS; i++) {
        if (mods[i].mod->sense) {
            mods[i].mod->sense(mod_state(c, i), mod_cfg(c, i), &x);
        }
    }
    phase_changes(c, &x, ev);
    ticks(c, &x, &co, dt_s);

    const double sb = c->cfg.start_blend_s;
    double blend = sb > 0.0 ? ctl_smooth01(t->blend_s / sb) : 1.0;
    t->blend_s += dt_s;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const cpg_leg_out_t *o = &t->cpg_out.leg[l];
        if (o->swing) {
            swing_ref(c, &x, l, org[l], dt_s, ref[l]);
        } else {
            stance_ref(c, s, &x, l, org[l], dt_s, ref[l]);
        }
        ref[l][1] = org[l][1];
        /* Start: blend from the stand pose into the oscillators. */
        for (int i = 0; i < 3; i++) {
            ref[l][i] = org[l][i] + blend * (ref[l][i] - org[l][i]);
            t->leg[l].ref_prev_m[i] = ref[l][i];
        }
        if (status) {
            const reflex_out_t *ro = &t->reflex.out[l];
            status->alpha_rad[l] = o->alpha_rad;
            status->swing[l] = (int8_t)o->swing;
            status->touchdown[l] = (int8_t)o->touchdown;
            status->impact[l] = (int8_t)co.impact_window[l];
            status->reflex_active[l] = (int8_t)ro->active;
            status->reflex_offset_m[3 * l] = ro->x_m;
            status->reflex_offset_m[3 * l + 2] = ro->z_m;
        }
    }
}

void ctl_trot_step(ctl_t *c, const ctl_sense_t *s, const hyq_state_t *in, ctl_status_t *status,
                   ctl_events_t *ev, double dt_s, double q_des[HYQ_N_JOINTS],
                   double load[HYQ_N_LEGS])
{
    double ref[HYQ_N_LEGS][3];
    foot_refs(c, s, in, status, ev, dt_s, ref);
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
        load[l] = c->trot.leg[l].load;
        if (status) {
            for (int i = 0; i < 3; i++) {
                status->foot_ref_m[3 * l + i] = ref[l][i];
            }
        }
    }
}
