#include "firmware/app/ctl_msg.h"

#include <string.h>

#include "hal/hal.h"

/* The mirrored types, checked where they meet (ctl.h and hal.h against the .lcm types): a field
 * whose size differs would be cut by the copies below, a kind or bit numbered differently would
 * be read as another. */
#define SAME_SIZE(a, b, fa, fb)                                                                    \
    _Static_assert(sizeof(((const a *)0)->fa) == sizeof(((const b *)0)->fb),                       \
                   #a "." #fa " vs " #b "." #fb)
#define SAME_STATUS(f) SAME_SIZE(ctl_status_t, hyq_ctl_status_t, f, f)
SAME_SIZE(ctl_status_t, hyq_ctl_status_t, t_us, utime);
SAME_STATUS(ctl_state);
SAME_STATUS(gait_running);
SAME_STATUS(reflex_enabled);
SAME_STATUS(adapt_enabled);
SAME_STATUS(speed_m_s);
SAME_STATUS(step_height_m);
SAME_STATUS(step_length_m);
SAME_STATUS(frequency_hz);
SAME_STATUS(alpha_rad);
SAME_STATUS(swing);
SAME_STATUS(grf_trunk_n);
SAME_STATUS(grf_horiz_n);
SAME_STATUS(grf_valid);
SAME_STATUS(touchdown);
SAME_STATUS(impact);
SAME_STATUS(reflex_active);
SAME_STATUS(reflex_offset_m);
SAME_STATUS(foot_ref_m);
SAME_STATUS(foot_meas_m);
SAME_STATUS(freq_in_use_hz);
SAME_STATUS(speed_in_use_m_s);
SAME_STATUS(stepup_active);
SAME_STATUS(roll_rad);
SAME_STATUS(pitch_rad);
SAME_STATUS(overruns);
SAME_STATUS(step_time_us);
#undef SAME_STATUS
SAME_SIZE(ctl_event_t, hyq_event_t, t_us, utime);
SAME_SIZE(ctl_event_t, hyq_event_t, kind, kind);
SAME_SIZE(ctl_event_t, hyq_event_t, leg, leg);
SAME_SIZE(ctl_event_t, hyq_event_t, joint, joint);
SAME_SIZE(ctl_event_t, hyq_event_t, code, code);
SAME_SIZE(ctl_event_t, hyq_event_t, value, value);
SAME_SIZE(ctl_event_t, hyq_event_t, text, text);
SAME_SIZE(hal_event_t, hyq_event_t, text, text);
#undef SAME_SIZE
#define SAME_VALUE(a, b) _Static_assert((a) == (b), #a " vs " #b)
SAME_VALUE(CTL_EV_REFLEX_START, HYQ_EVENT_T_KIND_REFLEX_START);
SAME_VALUE(CTL_EV_REFLEX_END, HYQ_EVENT_T_KIND_REFLEX_END);
SAME_VALUE(CTL_EV_TOUCHDOWN, HYQ_EVENT_T_KIND_TOUCHDOWN);
SAME_VALUE(CTL_EV_LIFTOFF, HYQ_EVENT_T_KIND_LIFTOFF);
SAME_VALUE(CTL_EV_FAULT, HYQ_EVENT_T_KIND_FAULT);
SAME_VALUE(CTL_EV_CMD_REFUSED, HYQ_EVENT_T_KIND_CMD_REFUSED);
SAME_VALUE(CTL_EV_SAFE_STATE, HYQ_EVENT_T_KIND_SAFE_STATE);
SAME_VALUE(CTL_EV_GAIT_CHANGED, HYQ_EVENT_T_KIND_GAIT_CHANGED);
SAME_VALUE(CTL_EV_INFO, HYQ_EVENT_T_KIND_INFO);
SAME_VALUE(HAL_EV_FAULT, HYQ_EVENT_T_KIND_FAULT);
SAME_VALUE(HAL_EV_CMD_REFUSED, HYQ_EVENT_T_KIND_CMD_REFUSED);
SAME_VALUE(HAL_EV_SAFE_STATE, HYQ_EVENT_T_KIND_SAFE_STATE);
SAME_VALUE(HAL_EV_INFO, HYQ_EVENT_T_KIND_INFO);
SAME_VALUE(CTL_IDLE, HYQ_CTL_STATUS_T_STATE_IDLE);
SAME_VALUE(CTL_TROT, HYQ_CTL_STATUS_T_STATE_TROT);
SAME_VALUE(CTL_SAFE, HYQ_CTL_STATUS_T_STATE_SAFE);
SAME_VALUE(CTL_ACTION_NONE, HYQ_GAIT_CMD_T_ACTION_NONE);
SAME_VALUE(CTL_ACTION_START, HYQ_GAIT_CMD_T_ACTION_START);
SAME_VALUE(CTL_ACTION_STOP, HYQ_GAIT_CMD_T_ACTION_STOP);
SAME_VALUE(CTL_SET_SPEED, HYQ_GAIT_CMD_T_SET_SPEED);
SAME_VALUE(CTL_SET_STEP_HEIGHT, HYQ_GAIT_CMD_T_SET_STEP_HEIGHT);
SAME_VALUE(CTL_SET_STEP_LENGTH, HYQ_GAIT_CMD_T_SET_STEP_LENGTH);
SAME_VALUE(CTL_SET_FREQUENCY, HYQ_GAIT_CMD_T_SET_FREQUENCY);
SAME_VALUE(CTL_SET_REFLEX, HYQ_GAIT_CMD_T_SET_REFLEX);
SAME_VALUE(CTL_SET_ADAPT, HYQ_GAIT_CMD_T_SET_ADAPT);
#undef SAME_VALUE

void ctl_msg_from_status(const ctl_status_t *s, hyq_ctl_status_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = s->t_us;
    m->ctl_state = s->ctl_state;
    m->gait_running = s->gait_running;
    m->reflex_enabled = s->reflex_enabled;
    m->adapt_enabled = s->adapt_enabled;
    m->speed_m_s = s->speed_m_s;
    m->step_height_m = s->step_height_m;
    m->step_length_m = s->step_length_m;
    m->frequency_hz = s->frequency_hz;
    memcpy(m->alpha_rad, s->alpha_rad, sizeof m->alpha_rad);
    memcpy(m->swing, s->swing, sizeof m->swing);
    memcpy(m->grf_trunk_n, s->grf_trunk_n, sizeof m->grf_trunk_n);
    memcpy(m->grf_horiz_n, s->grf_horiz_n, sizeof m->grf_horiz_n);
    memcpy(m->grf_valid, s->grf_valid, sizeof m->grf_valid);
    memcpy(m->touchdown, s->touchdown, sizeof m->touchdown);
    memcpy(m->impact, s->impact, sizeof m->impact);
    memcpy(m->reflex_active, s->reflex_active, sizeof m->reflex_active);
    memcpy(m->reflex_offset_m, s->reflex_offset_m, sizeof m->reflex_offset_m);
    memcpy(m->foot_ref_m, s->foot_ref_m, sizeof m->foot_ref_m);
    memcpy(m->foot_meas_m, s->foot_meas_m, sizeof m->foot_meas_m);
    m->freq_in_use_hz = s->freq_in_use_hz;
    m->speed_in_use_m_s = s->speed_in_use_m_s;
    m->stepup_active = s->stepup_active;
    m->roll_rad = s->roll_rad;
    m->pitch_rad = s->pitch_rad;
    m->overruns = s->overruns;
    m->step_time_us = s->step_time_us;
}

void ctl_msg_from_event(const ctl_event_t *e, hyq_event_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = e->t_us;
    m->kind = e->kind;
    m->leg = e->leg;
    m->joint = e->joint;
    m->code = e->code;
    memcpy(m->value, e->value, sizeof m->value);
    size_t tl = strnlen(e->text, sizeof e->text);
    memcpy(m->text, e->text, tl < sizeof m->text ? tl : sizeof m->text - 1);
}

void ctl_msg_to_gait_cmd(const hyq_gait_cmd_t *m, ctl_gait_cmd_t *c)
{
    memset(c, 0, sizeof *c);
    c->action = m->action;
    c->set_mask = (uint32_t)m->set_mask;
    c->speed_m_s = m->speed_m_s;
    c->step_height_m = m->step_height_m;
    c->step_length_m = m->step_length_m;
    c->frequency_hz = m->frequency_hz;
    c->reflex_enable = m->reflex_enable;
    c->adapt_enable = m->adapt_enable;
    c->request_id = m->request_id;
}
