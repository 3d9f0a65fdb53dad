/* Link-time shim for the ODE settings evaluation (tools/bench/ode_eval.py): linked into copies
 * of hyq-trial and bench_sim with -Wl,--wrap=hyq_sim_config_default,--wrap=hyq_sim_step,
 * --wrap=hyq_sim_destroy, so that the programs themselves stay as they are.
 *
 * HYQ_ODE_OPTS (environment) sets the ODE fields of every config the program makes, e.g.
 *   HYQ_ODE_OPTS="solver=quick,iters=20,sor=1.3,space=hash,contacts=2"
 * keys: solver=step|quick, iters=N, sor=W, space=simple|hash|quadtree, contacts=N. A bad value
 * stops the program (exit 2) with a message naming it. After every step the shim tracks the
 * largest hinge error (hyq_sim_get_joint_error); at destroy it prints one JSON line to stderr:
 * {"ode_eval": {...}} with that error, the deepest foot penetration and the steps. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_rig/sim.h"

void __real_hyq_sim_config_default(hyq_sim_config_t *cfg);
int __real_hyq_sim_step(hyq_sim_t *sim, const hyq_cmd_t *cmd);
void __real_hyq_sim_destroy(hyq_sim_t *sim);
void __wrap_hyq_sim_config_default(hyq_sim_config_t *cfg);
int __wrap_hyq_sim_step(hyq_sim_t *sim, const hyq_cmd_t *cmd);
void __wrap_hyq_sim_destroy(hyq_sim_t *sim);

/* One sim at a time in these programs: the maxima of the current one. */
static double max_anchor_m, max_axis_rad;

static void bad(const char *what, const char *val)
{
    fprintf(stderr, "ode_opts: bad HYQ_ODE_OPTS %s: '%s'\n", what, val);
    exit(2);
}

static long parse_long(const char *key, const char *v, long lo, long hi)
{
    char *end = NULL;
    errno = 0;
    long n = strtol(v, &end, 10);
    if (errno || end == v || *end || n < lo || n > hi) {
        bad(key, v);
    }
    return n;
}

void __wrap_hyq_sim_config_default(hyq_sim_config_t *cfg)
{
    __real_hyq_sim_config_default(cfg);
    const char *env = getenv("HYQ_ODE_OPTS");
    if (!env || !*env) {
        return;
    }
    char buf[256];
    if (strlen(env) >= sizeof buf) {
        bad("(too long)", env);
    }
    strcpy(buf, env);
    for (char *save = NULL, *kv = strtok_r(buf, ",", &save); kv; kv = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(kv, '=');
        if (!eq) {
            bad("item (key=value)", kv);
        }
        *eq = '\0';
        const char *v = eq + 1;
        if (!strcmp(kv, "solver")) {
            if (!strcmp(v, "step")) {
                cfg->ode_solver = HYQ_SIM_SOLVER_STEP;
            } else if (!strcmp(v, "quick")) {
                cfg->ode_solver = HYQ_SIM_SOLVER_QUICKSTEP;
            } else {
                bad("solver (step|quick)", v);
            }
        } else if (!strcmp(kv, "iters")) {
            cfg->quickstep_iterations = (int)parse_long("iters", v, 1, 1000);
        } else if (!strcmp(kv, "sor")) {
            char *end = NULL;
            double w = strtod(v, &end);
            if (end == v || *end || !isfinite(w) || w <= 0.0 || w >= 2.0) {
                bad("sor (0 < w < 2)", v);
            }
            cfg->quickstep_sor = w;
        } else if (!strcmp(kv, "space")) {
            if (!strcmp(v, "simple")) {
                cfg->ode_space = HYQ_SIM_SPACE_SIMPLE;
            } else if (!strcmp(v, "hash")) {
                cfg->ode_space = HYQ_SIM_SPACE_HASH;
            } else if (!strcmp(v, "quadtree")) {
                cfg->ode_space = HYQ_SIM_SPACE_QUADTREE;
            } else {
                bad("space (simple|hash|quadtree)", v);
            }
        } else if (!strcmp(kv, "contacts")) {
            cfg->max_contacts_per_pair = (int)parse_long("contacts", v, 1, 4);
        } else {
            bad("key", kv);
        }
    }
}

int __wrap_hyq_sim_step(hyq_sim_t *sim, const hyq_cmd_t *cmd)
{
    int r = __real_hyq_sim_step(sim, cmd);
    double a, x;
    hyq_sim_get_joint_error(sim, &a, &x);
    max_anchor_m = fmax(max_anchor_m, a);
    max_axis_rad = fmax(max_axis_rad, x);
    return r;
}

void __wrap_hyq_sim_destroy(hyq_sim_t *sim)
{
    if (sim) {
        hyq_sim_stats_t st;
        hyq_sim_get_stats(sim, &st);
        fprintf(stderr,
                "{\"ode_eval\": {\"steps\": %lld, \"max_foot_penetration_m\": %.6f, "
                "\"max_joint_anchor_error_m\": %.3e, \"max_joint_axis_error_rad\": %.3e}}\n",
                (long long)st.steps, st.max_foot_penetration_m, max_anchor_m, max_axis_rad);
        max_anchor_m = max_axis_rad = 0.0;
    }
    __real_hyq_sim_destroy(sim);
}
