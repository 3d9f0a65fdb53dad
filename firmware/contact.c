#include "firmware/contact.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define CONTACT_PI 3.14159265358979323846

static int refuse(char *err, size_t n, const char *what)
{
    if (err && n) {
        snprintf(err, n, "%s", what);
    }
    return -EINVAL;
}

#define P(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(contact_config_t, key, field, def, lo, hi, unit, doc)
const param_t contact_params[] = {
    P("contact.td_force_n", td_force_n, 50.0, 5.0, 1000.0, "N",
      "estimated normal foot force that means touchdown (locosim's 50 N)"),
    P("contact.impact_force_n", impact_force_n, 18.0, 5.0, 1000.0, "N",
      "front legs: estimated foot force magnitude that counts as an impact in the reflex area "
      "(with the legs' own dynamics out of the estimate, grf.leg_dynamics, a free front foot "
      "reads under 18 N at p99 and over it with a frontal direction 1-2 samples in 1000; a "
      "foot sliding up a face 10-60 N: at 25 N 3 % of the front impacts were missed)"),
    P("contact.impact_force_hind_n", impact_force_hind_n, 25.0, 5.0, 1000.0, "N",
      "hind legs: the same (a free hind foot in a high swing reads over 18 N with a frontal "
      "direction 4-5 times as often as a front one: at 18 N every false reflex of the "
      "envelope was a hind one, 7 in 500 trials, 0 at 25 N)"),
    PARAM_DEG(contact_config_t, "contact.beta_lo_deg", beta_lo_rad, -90.0, -180.0, -1.0,
              "frontal impact if the force direction beta = atan2(Fz, Fx) < beta_lo (the paper: "
              "-150; -90 here: a front foot that starts its swing against the face slides up "
              "it and the force reads back and down, about -135 deg with friction, which the "
              "ground never gives; the prototype's friction gave -120 to -145 deg)"),
    PARAM_DEG(contact_config_t, "contact.beta_hi_deg", beta_hi_rad, 135.0, 1.0, 180.0,
              "... or beta > beta_hi (the paper: 120; 135 here: a rising foot that meets a face "
              "feels friction downwards, beta < beta_lo; above 120 came mostly feet scuffing or "
              "dragged on what they stand on, whose friction reads back and up at 120-135)"),
    P("contact.liftoff_blank_s", liftoff_blank_s, 0.01, 0.0, 0.3, "s",
      "no impact detection this long after lift-off (the lift-off transient read 75-108 N "
      "before the legs' dynamics and the free-foot rule; 0.05 then)"),
    P("contact.free_force_n", free_force_n, 25.0, 1.0, 500.0, "N",
      "an impact is detected only on a foot that has been free in this swing, its force below "
      "this for 3 samples (a late lift-off still pushing back on the ground read as an impact: "
      "most of the false reflexes; in the air the estimate reads under 24 N at p99)"),
    P("contact.impact_rise_m", impact_rise_m, 0.02, 0.0, 0.2, "m",
      "an impact is detected only on a foot at least this far above where it lifted off "
      "(lower it touches the ground it walks on: a hind foot dragged, a scuff, read 40-50 N "
      "backwards and gave most of the remaining false reflexes)"),
    P("contact.slide_rise_m", slide_rise_m, 0.025, 0.0, 0.2, "m",
      "a foot still loaded from its stance but this far above where it lifted off counts as "
      "free for its swing's first impact: it slides up a face it stood against, or is wedged "
      "at its foot (150 envelope trials: recall 84 % without, 93 % at 0.04, 97 % at 0.025; "
      "0.02 gave a false reflex); 0: off"),
    PARAM_END,
};
#undef P

void contact_default_config(contact_config_t *cfg)
{
    param_defaults(cfg, contact_params);
    cfg->td_alpha_min_rad = -CONTACT_PI / 2.0;
    cfg->td_alpha_max_rad = CONTACT_PI / 2.0;
    cfg->td_min_samples = 2;
    cfg->impact_alpha_min_rad = CONTACT_PI / 2.0;
    cfg->impact_min_samples = 2;
    cfg->free_min_samples = 3;
}

int contact_check_config(const contact_config_t *c, char *err, size_t n)
{
    if (!c) {
        return refuse(err, n, "contact config: NULL");
    }
    if (param_check(c, contact_params, err, n)) {
        return -EINVAL;
    }
    if (!(isfinite(c->td_alpha_min_rad) && c->td_alpha_min_rad >= -CONTACT_PI)) {
        return refuse(err, n, "contact td_alpha_min_rad: must be >= -pi");
    }
    if (!(isfinite(c->td_alpha_max_rad) && c->td_alpha_max_rad > c->td_alpha_min_rad)) {
        return refuse(err, n, "contact td_alpha_max_rad: must be > td_alpha_min_rad");
    }
    if (c->td_min_samples < 1) {
        return refuse(err, n, "contact td_min_samples: must be >= 1");
    }
    if (!(isfinite(c->impact_alpha_min_rad) && c->impact_alpha_min_rad >= 0.0 &&
          c->impact_alpha_min_rad < CONTACT_PI)) {
        return refuse(err, n, "contact impact_alpha_min_rad: must be in [0, pi)");
    }
    if (c->td_alpha_max_rad > c->impact_alpha_min_rad) {
        return refuse(err, n,
                      "contact td_alpha_max_rad: must be <= impact_alpha_min_rad (the touchdown "
                      "and reflex areas must not overlap)");
    }
    if (c->impact_min_samples < 1) {
        return refuse(err, n, "contact impact_min_samples: must be >= 1");
    }
    if (c->free_min_samples < 1) {
        return refuse(err, n, "contact free_min_samples: must be >= 1");
    }
    return 0;
}

int contact_init(contact_t *s, const contact_config_t *cfg, char *err, size_t n)
{
    /* cfg may be &s->cfg (a restart keeping the config): copy it before clearing s */
    contact_config_t want;
    if (cfg) {
        want = *cfg;
    } else {
        contact_default_config(&want);
    }
    int rc = contact_check_config(cfg ? &want : NULL, err, n);
    memset(s, 0, sizeof *s);
    contact_default_config(&s->cfg);
    if (rc == 0) {
        s->cfg = want;
    }
    return rc;
}

void contact_reset(contact_t *s)
{
    contact_config_t keep = s->cfg;
    memset(s, 0, sizeof *s);
    s->cfg = keep;
}

int contact_step(contact_t *s, const contact_in_t *in, contact_out_t *out, double dt_s)
{
    memset(out, 0, sizeof *out);
    if (!in) {
        return -EINVAL;
    }
    int ok = isfinite(dt_s) && dt_s > 0.0;
    const contact_config_t *c = &s->cfg;
    for (int i = 0; i < HYQ_N_LEGS; i++) {
        int swing = in->swing[i] != 0;
        if (swing && !s->was_swing[i]) { /* a new swing: restart the clock */
            s->swing_time_s[i] = 0.0;
            s->td_count[i] = s->impact_count[i] = 0;
            s->free_count[i] = s->was_free[i] = s->had_impact[i] = 0;
        } else if (swing && ok) {
            s->swing_time_s[i] += dt_s;
        }
        s->was_swing[i] = swing;

        double fx = in->grf_n[i][0], fz = in->grf_n[i][2], a = in->alpha_rad[i];
        int valid = ok && swing && in->grf_valid[i] && isfinite(fx) && isfinite(fz) && isfinite(a);
        if (!valid) {
            s->td_count[i] = s->impact_count[i] = 0;
            continue;
        }

        double f2 = fx * fx + fz * fz;
        s->free_count[i] = f2 < c->free_force_n * c->free_force_n ? s->free_count[i] + 1 : 0;
        if (s->free_count[i] >= c->free_min_samples) {
            s->was_free[i] = 1;
        }
        out->free[i] = s->was_free[i];

        int td_win = a > c->td_alpha_min_rad && a < c->td_alpha_max_rad;
        out->td_window[i] = td_win;
        s->td_count[i] = (td_win && fz > c->td_force_n) ? s->td_count[i] + 1 : 0;
        if (s->td_count[i] >= c->td_min_samples) {
            out->touchdown[i] = 1;
            s->td_count[i] = 0;
        }

        /* Blanking measured from the first swing tick (swing time 0 there); the 1 ns slack
         * keeps a window of N ticks from depending on how dt sums up. */
        int imp_win =
            a > c->impact_alpha_min_rad && s->swing_time_s[i] >= c->liftoff_blank_s - 1e-9;
        out->impact_window[i] = imp_win;
        int hit = 0;
        double f_imp = hyq_is_front(i) ? c->impact_force_n : c->impact_force_hind_n;
        int sliding = c->slide_rise_m > 0.0 && !s->had_impact[i] && in->rise_m[i] > c->slide_rise_m;
        if (imp_win && (s->was_free[i] || sliding) && !in->at_limit[i] &&
            in->rise_m[i] > c->impact_rise_m && f2 > f_imp * f_imp) {
            double beta = atan2(fz, fx); /* only here: atan2 is most of this module's cost */
            out->beta_rad[i] = beta;
            hit = beta > c->beta_hi_rad || beta < c->beta_lo_rad;
        }
        s->impact_count[i] = hit ? s->impact_count[i] + 1 : 0;
        if (s->impact_count[i] >= c->impact_min_samples) {
            out->impact[i] = 1;
            s->had_impact[i] = 1;
            s->was_free[i] = 0; /* the next impact only after the foot is free again */
            s->free_count[i] = 0;
            s->impact_count[i] = 0;
        }
    }
    return ok ? 0 : -EINVAL;
}
