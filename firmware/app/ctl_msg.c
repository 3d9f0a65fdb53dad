#include "firmware/app/ctl_msg.h"

#include <string.h>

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
}
