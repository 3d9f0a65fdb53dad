/* ctl_cmd: operator commands of ctl_ (ctl_gait_command), validated as a whole. See ctl.h. */
#include <errno.h>
#include <stdio.h>

#include "firmware/ctl_mode.h"

/* ---- operator commands ------------------------------------------------------------------- */
/* The answer to a command carries its request_id in value[0] (hyq-gait --wait matches it). */
static int refuse(ctl_t *c, const ctl_gait_cmd_t *cmd, uint32_t field, char *err, size_t n,
                  const char *what)
{
    ctl_set_err(err, n, "%s", what);
    ctl_event_t *e =
        ctl_push_event(&c->pending, c->last_t_us, CTL_EV_CMD_REFUSED, -1, "refused: %s", what);
    if (e) {
        e->code = (int32_t)field;
        e->value[0] = cmd ? (double)cmd->request_id : 0.0;
    }
    return -EINVAL;
}

/* 0 if every field named in set_mask and the action are acceptable; else the refused field's
 * set_mask bit (or -1 for the action, the mask itself) with why filled in. */
static int64_t check_fields(const ctl_t *c, const ctl_gait_cmd_t *cmd, char *why, size_t n)
{
    const ctl_config_t *f = &c->cfg;
    const uint32_t known = CTL_SET_SPEED | CTL_SET_STEP_HEIGHT | CTL_SET_STEP_LENGTH |
                           CTL_SET_FREQUENCY | CTL_SET_REFLEX | CTL_SET_ADAPT;
    const uint32_t m = cmd->set_mask;
    if (m & ~known) {
        snprintf(why, n, "set_mask: unknown bits 0x%x", m & ~known);
        return m & ~known;
    }
    if (cmd->action != CTL_ACTION_NONE && cmd->action != CTL_ACTION_START &&
        cmd->action != CTL_ACTION_STOP) {
        snprintf(why, n, "action = %d: unknown", cmd->action);
        return -1;
    }
    if (cmd->action == CTL_ACTION_START && (c->state != CTL_IDLE || c->pending_start)) {
        snprintf(why, n, "action = start: only from idle (now %s)",
                 c->state == CTL_SAFE ? "safe; stop first" : "trotting");
        return -1;
    }
    const struct {
        uint32_t bit;
        double v, lo, hi;
        const char *name;
    } range[] = {
        {CTL_SET_SPEED, cmd->speed_m_s, f->speed_min_m_s, f->speed_max_m_s, "speed_m_s"},
        {CTL_SET_STEP_HEIGHT, cmd->step_height_m, f->step_height_min_m, f->step_height_max_m,
         "step_height_m"},
        {CTL_SET_FREQUENCY, cmd->frequency_hz, f->frequency_min_hz, f->frequency_max_hz,
         "frequency_hz"},
    };
    for (size_t i = 0; i < sizeof range / sizeof range[0]; i++) {
        if ((m & range[i].bit) && !(range[i].v >= range[i].lo && range[i].v <= range[i].hi)) {
            snprintf(why, n, "%s = %g: outside [%g, %g]", range[i].name, range[i].v, range[i].lo,
                     range[i].hi);
            return range[i].bit;
        }
    }
    if ((m & CTL_SET_STEP_LENGTH) && cmd->step_length_m != 0.0 &&
        !(cmd->step_length_m >= f->step_length_min_m &&
          cmd->step_length_m <= f->step_length_max_m)) {
        snprintf(why, n, "step_length_m = %g: outside [%g, %g] (or 0: derived)", cmd->step_length_m,
                 f->step_length_min_m, f->step_length_max_m);
        return CTL_SET_STEP_LENGTH;
    }
    if ((m & CTL_SET_REFLEX) && cmd->reflex_enable != 0 && cmd->reflex_enable != 1) {
        snprintf(why, n, "reflex_enable = %d: must be 0 or 1", cmd->reflex_enable);
        return CTL_SET_REFLEX;
    }
    if ((m & CTL_SET_ADAPT) && cmd->adapt_enable != 0 && cmd->adapt_enable != 1) {
        snprintf(why, n, "adapt_enable = %d: must be 0 or 1", cmd->adapt_enable);
        return CTL_SET_ADAPT;
    }
    return 0;
}

int ctl_gait_command(ctl_t *c, const ctl_gait_cmd_t *cmd, char *err, size_t n)
{
    char why[CTL_EVENT_TEXT];
    if (!cmd) {
        return refuse(c, NULL, 0, err, n, "no command");
    }
    int64_t bad = check_fields(c, cmd, why, sizeof why);
    if (bad) {
        return refuse(c, cmd, bad > 0 ? (uint32_t)bad : 0, err, n, why);
    }
    /* The resulting CPG parameters must be valid too (e.g. a step length the CPG refuses). */
    ctl_gait_t g = c->gait;
    const uint32_t m = cmd->set_mask;
    g.speed_m_s = m & CTL_SET_SPEED ? cmd->speed_m_s : g.speed_m_s;
    g.step_height_m = m & CTL_SET_STEP_HEIGHT ? cmd->step_height_m : g.step_height_m;
    g.step_length_m = m & CTL_SET_STEP_LENGTH ? cmd->step_length_m : g.step_length_m;
    g.frequency_hz = m & CTL_SET_FREQUENCY ? cmd->frequency_hz : g.frequency_hz;
    g.reflex_enable = m & CTL_SET_REFLEX ? cmd->reflex_enable : g.reflex_enable;
    g.adapt_enable = m & CTL_SET_ADAPT ? cmd->adapt_enable : g.adapt_enable;
    cpg_config_t cc;
    ctl_gait_cpg_config(c, &g, &cc);
    char sub[80];
    if (cpg_check_config(&cc, sub, sizeof sub)) {
        snprintf(why, sizeof why, "gait: %s", sub);
        return refuse(c, cmd, m, err, n, why);
    }

    /* All checked: apply. */
    c->gait = g;
    if (c->state == CTL_TROT) {
        cpg_set_config(&c->trot.cpg, &cc, NULL, 0); /* checked above: cannot fail */
    }
    if (cmd->action == CTL_ACTION_START) {
        c->pending_start = 1;
    } else if (cmd->action == CTL_ACTION_STOP) {
        c->pending_stop = 1;
        c->pending_start = 0;
    }
    ctl_event_t *e = ctl_push_event(&c->pending, c->last_t_us, CTL_EV_GAIT_CHANGED, -1,
                                    "gait: action %d v %.3f Hs %.3f Ls %.3f f %.2f rfx %d adapt %d",
                                    cmd->action, g.speed_m_s, g.step_height_m, cc.step_length_m,
                                    g.frequency_hz, g.reflex_enable, g.adapt_enable);
    if (e) {
        e->code = (int32_t)m;
        e->value[0] = (double)cmd->request_id;
    }
    if (err && n) {
        err[0] = '\0';
    }
    return 0;
}
