/* stepdown: reach down past the nominal touchdown. See stepdown.h. */
#include "firmware/stepdown.h"

#include <string.h>

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(stepdown_config_t, key, field, def, lo, hi, unit, doc)
const param_t stepdown_params[] = {
    PARAM_B(stepdown_config_t, "stepdown.enable", enable, 0,
            "a swing that has found no ground by its nominal end reaches further down (1); 0: "
            "the CPG's ellipse alone keeps searching"),
    P("stepdown.rate_m_s", rate_m_s, 0.3, 0.01, 2.0, "m/s",
      "stepdown.enable: how fast the foot goes down past the nominal touchdown"),
    P("stepdown.reach_m", reach_m, 0.12, 0.0, 0.3, "m",
      "stepdown.enable: at most this far below the swing's nominal end (the leg's reach)"),
    PARAM_END,
};
#undef P

void stepdown_default_config(stepdown_config_t *cfg)
{
    param_defaults(cfg, stepdown_params);
}

int stepdown_check_config(const stepdown_config_t *cfg, char *err, size_t n)
{
    return param_check(cfg, stepdown_params, err, n);
}

void stepdown_reset(stepdown_t *s)
{
    memset(s, 0, sizeof *s);
}

double stepdown_depth_m(const stepdown_t *s, const stepdown_config_t *cfg, int leg,
                        double *rate_m_s)
{
    double d = cfg->enable ? cfg->rate_m_s * s->over_s[leg] : 0.0;
    int reaching = cfg->enable && !s->held[leg] && s->over_s[leg] > 0.0 && d < cfg->reach_m;
    if (rate_m_s) {
        *rate_m_s = reaching ? cfg->rate_m_s : 0.0;
    }
    return d < cfg->reach_m ? d : cfg->reach_m;
}

/* ---- the swing modifier (swing.h) ------------------------------------------------------ */
static void sw_reset(void *self, const void *cfg)
{
    (void)cfg;
    stepdown_reset(self);
}

static void sw_leg_restart(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    (void)x;
    stepdown_t *s = self;
    s->over_s[leg] = 0.0;
    s->held[leg] = 0;
}

static void sw_td_felt(void *self, const void *cfg, int leg, swing_ctx_t *x)
{
    (void)cfg;
    (void)x;
    ((stepdown_t *)self)->held[leg] = 1;
}

static void sw_tick(void *self, const void *cfg, swing_ctx_t *x, double dt_s)
{
    stepdown_t *s = self;
    const stepdown_config_t *c = cfg;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const swing_leg_t *g = &x->leg[l];
        if (c->enable && g->cpg->swing && !s->held[l] && g->swing_t_s > x->cpg->swing_time_s) {
            s->over_s[l] += dt_s;
        }
    }
}

static void sw_offset(const void *self, const void *cfg, int leg, const swing_ctx_t *x,
                      swing_offset_t *sum)
{
    (void)x;
    double rate;
    double d = stepdown_depth_m(self, cfg, leg, &rate);
    sum->p_m[1] -= d;
    sum->v_m_s[1] -= rate;
}

const swing_mod_t stepdown_swing = {
    .name = "stepdown",
    .reset = sw_reset,
    .td_felt = sw_td_felt,
    .touchdown = sw_leg_restart,
    .liftoff = sw_leg_restart,
    .tick = sw_tick,
    .offset = sw_offset,
};
