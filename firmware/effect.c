/* effect: are the commands taking effect? See effect.h. */
#include "firmware/effect.h"

#include <math.h>
#include <string.h>

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(effect_config_t, key, field, def, lo, hi, unit, doc)
const param_t effect_params[] = {
    PARAM_B(effect_config_t, "effect.enable", enable, 1,
            "the trot goes safe when its commands have no effect (a joint far from its reference, "
            "the trunk sunk, for longer than any gait holds either) (1)"),
    P("effect.joint_err_rad", joint_err_rad, 0.6, 0.05, 3.0, "rad",
      "a joint this far from its reference ... (a swing blocked by the face or a reflex lags "
      "its reference for a part of one swing, under 0.4 s)"),
    P("effect.joint_hold_s", joint_hold_s, 1.0, 0.05, 10.0, "s",
      "... this long without a break is a fault"),
    P("effect.min_height_m", min_height_m, 0.38, 0.1, 0.6, "m",
      "the trunk origin lower than this above its lowest foot ... (standing 0.60 m; the "
      "step-ups' lowest 0.50 m; a robot whose valves went safe folds to 0.32 m)"),
    P("effect.height_hold_s", height_hold_s, 0.3, 0.01, 10.0, "s", "... this long is a fault"),
    PARAM_END,
};
#undef P

void effect_default_config(effect_config_t *cfg)
{
    param_defaults(cfg, effect_params);
}

int effect_check_config(const effect_config_t *cfg, char *err, size_t n)
{
    return param_check(cfg, effect_params, err, n);
}

void effect_init(effect_t *s)
{
    memset(s, 0, sizeof *s);
}

void effect_reset(effect_t *s)
{
    effect_init(s);
}

void effect_step(effect_t *s, const effect_config_t *cfg, const effect_in_t *in, effect_out_t *out,
                 double dt_s)
{
    memset(out, 0, sizeof *out);
    out->joint = -1;
    if (!cfg->enable || !in->active || in->q_des_prev_rad == NULL || in->q_rad == NULL) {
        effect_reset(s);
        return;
    }
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double e = fabs(in->q_des_prev_rad[j] - in->q_rad[j]);
        s->over_s[j] = e > cfg->joint_err_rad ? s->over_s[j] + dt_s : 0.0;
        if (!out->fault && s->over_s[j] >= cfg->joint_hold_s) {
            *out = (effect_out_t){.fault = 1, .joint = j, .value = e, .held_s = s->over_s[j]};
        }
    }
    /* NaN (no estimate) counts as low: a monitor that a bad estimate switches off is none */
    s->low_s = !(in->height_m >= cfg->min_height_m) ? s->low_s + dt_s : 0.0;
    if (!out->fault && s->low_s >= cfg->height_hold_s) {
        *out = (effect_out_t){.fault = 1, .joint = -1, .value = in->height_m, .held_s = s->low_s};
    }
}
