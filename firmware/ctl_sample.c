/* ctl_sample: the sample of a tick before ctl uses it (ctl_mode.h): the freshness clock, the
 * plausibility check, the reasons to go safe. */
#include <math.h>
#include <stdio.h>

#include "firmware/ctl_mode.h"

/* The controller clock for jctl's freshness checks: each new sample sets it (ctl_step has no
 * wall clock of its own); the same sample again only advances it by dt, so a state that stops
 * coming ages until jctl's timeout. Returns jctl_check_state's bits. */
uint32_t ctl_take_sample(ctl_t *c, const hyq_state_t *in, double dt_s)
{
    uint32_t bits = jctl_check_state(in);
    int ok = !(bits & JCTL_R_STATE);
    if (ok && (!c->have_state || in->seq != c->last_seq || in->t_us != c->last_t_us)) {
        c->clock_us = in->t_us;
    } else {
        /* saturating: a forged t_us near INT64_MAX must not overflow the clock (it is refused
         * as stale by jctl_ either way) */
        int64_t step = (int64_t)llround(dt_s * 1e6);
        c->clock_us = c->clock_us > INT64_MAX - step ? INT64_MAX : c->clock_us + step;
    }
    if (ok) {
        c->have_state = 1;
        c->last_seq = in->seq;
        c->last_t_us = in->t_us;
    }
    return bits;
}

/* plaus_ on a finite sample: a dropped one is replaced by the last good sample (the same sample
 * again: jctl_ ages it, so a run of them ends in the safe state by the stale timeout, or by
 * plaus.drop_max); no good one yet: no state. *fault: the stream itself is wrong (frozen board or
 * IMU, too many drops): the reason, for the safe state. */
const hyq_state_t *ctl_plausible(ctl_t *c, const hyq_state_t *in, ctl_events_t *ev, char *fault,
                                 size_t n)
{
    plaus_in_t pin = {in, c->tau_cmd_prev_nm};
    plaus_out_t po;
    uint32_t r = plaus_step(&c->plaus, &c->cfg.plaus, &pin, &po);
    const char *joint = po.joint >= 0 ? hyq_joint_name(po.joint) : "IMU";
    if (po.fault) {
        snprintf(fault, n, "implausible state: %s (%s)", plaus_reason_text(r), joint);
    }
    if (!po.drop) {
        c->last_good = *in;
        c->have_good = 1;
        return in;
    }
    double since_us = (double)in->t_us - (double)c->plaus_said_us; /* no overflow */
    if (c->plaus_said_us == 0 || since_us > 1e6 || since_us < 0.0) {
        ctl_event_t *e = ctl_push_event(ev, c->last_t_us, CTL_EV_FAULT, -1,
                                        "state dropped: %s (%s); %u dropped so far",
                                        plaus_reason_text(r), joint, c->plaus.n_dropped);
        if (e) {
            e->joint = (int8_t)po.joint;
            e->code = (int32_t)r;
        }
        c->plaus_said_us = in->t_us == 0 ? 1 : in->t_us;
    }
    return c->have_good ? &c->last_good : NULL;
}

/* Why this sample sends the controller to the safe state (NULL: it does not). */
const char *ctl_unsafe(const ctl_t *c, const hyq_state_t *in, int ok, uint32_t bits,
                       const ctl_sense_t *s, char *buf, size_t n)
{
    double tilt = c->cfg.safe_tilt_rad;
    if (!ok) {
        return in ? "non-finite or invalid state" : "no state";
    }
    if (bits & JCTL_R_FAULT) {
        return "joint fault";
    }
    if (fabs(s->att.roll_rad) > tilt || fabs(s->att.pitch_rad) > tilt) {
        snprintf(buf, n, "tilt beyond the limit (roll %.1f, pitch %.1f deg)",
                 s->att.roll_rad * 180.0 / CTL_PI, s->att.pitch_rad * 180.0 / CTL_PI);
        return buf;
    }
    return NULL;
}
