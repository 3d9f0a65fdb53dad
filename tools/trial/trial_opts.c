/* hyq-trial's options: its own table and the physical domain's (sim_rig/sim_opts.h), the
 * controller config they override, the checks across them, the default duration. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "firmware/app/conf_file.h"
#include "sim_rig/sim_opts.h"
#include "tools/trial/trial.h"

enum { ACT_HELP = 1, ACT_LIST = 2, ACT_VERSION = 3 };

#define T(f) offsetof(trial_opts_t, f)
/* hyq-trial's own options; the physical domain (friction, payload, ...) is sim_opt_domain,
 * shared with hyq-sim. The gait's values and the obstacle are recorded in the JSON
 * (trial_report.c). */
static const sim_opt_t trial_opts[] = {
    {"obstacle-height", SIM_OPT_NUMBER, T(obstacle_height_m), 0.11, 0.0,
     HYQ_SIM_OBSTACLE_HEIGHT_MAX_M, 0, "M", "platform height, 0 = flat ground", NULL, 0},
    {"obstacle-distance", SIM_OPT_NUMBER, T(obstacle_distance_m), 0.65, 0.45, 20.0, 0, "M",
     "world x of the platform face (the trunk starts near x = 0)", NULL, 0},
    {"obstacle-length", SIM_OPT_NUMBER, T(obstacle_length_m), 6.0, 1.0, 100.0, 0, "M",
     "platform length along x", NULL, 0},
    {"step-height", SIM_OPT_NUMBER, T(step_height_m), NAN, CPG_STEP_HEIGHT_MIN_M,
     CPG_STEP_HEIGHT_MAX_M, 0, "M",
     "CPG step height Hs (default: the controller config's; within its limits.step_height_*)", NULL,
     0},
    {"step-length", SIM_OPT_NUMBER, T(step_length_m), NAN, 0.0, INFINITY, 0, "M",
     "step length Ls, 0 = derived from speed, duty, frequency (default: the config's)", NULL, 0},
    {"speed", SIM_OPT_NUMBER, T(speed_m_s), NAN, 0.0, INFINITY, 0, "M/S",
     "forward speed (default: the config's)", NULL, 0},
    {"frequency", SIM_OPT_NUMBER, T(frequency_hz), NAN, 0.0, INFINITY, SIM_OPT_MIN_OPEN, "HZ",
     "step frequency (default: the config's)", NULL, 0},
    {"reflex", SIM_OPT_ONOFF, T(reflex), NAN, 0.0, 0.0, 0, "on|off",
     "elevator reflex (default: the config's)", NULL, 0},
    {"adapt", SIM_OPT_ONOFF, T(adapt), NAN, 0.0, 0.0, 0, "on|off",
     "ellipse origins follow the terrain (default: the config's)", NULL, 0},
    {"duration", SIM_OPT_NUMBER, T(duration_s), NAN, 0.0, 3600.0, SIM_OPT_MIN_OPEN, "S",
     "simulated time (default: a step-up runs until it has walked on 10 s and 1 m in the "
     "operator's trot after the fourth foot up, the verdict's end; flat ground 1 m)",
     NULL, 0},
    {"settle", SIM_OPT_NUMBER, T(settle_s), 1.0, 0.2, 60.0, 0, "S",
     "stand time before the trot starts", NULL, 0},
    {"stop-settled", SIM_OPT_NUMBER, T(stop_settled_s), NAN, 0.5, 60.0, 0, "S",
     "end the trial once its verdict, were it to end then, has been success for this long "
     "(default: run the whole duration)",
     NULL, 0},
    {"seed", SIM_OPT_U64, T(seed), 0.0, 0.0, INFINITY, 0, "N",
     "seeds the start position (CPG phase at the step) and the sensor noise", NULL, 0},
    {"jitter", SIM_OPT_NUMBER, T(jitter_m), 0.12, 0.0, 1.0, 0, "M",
     "start x jitter range for the seed", NULL, 0},
    {"log", SIM_OPT_STRING, T(log_path), NAN, 0.0, 0.0, 0, "FILE",
     "LCM log of every channel (lcm-logplayer replays it)", NULL, 0},
    {"trace", SIM_OPT_STRING, T(trace_path), NAN, 0.0, 0.0, 0, "FILE",
     "CSV trace for the Fig. 4 script", NULL, 0},
    {"config", SIM_OPT_STRING, T(config_path), NAN, 0.0, 0.0, 0, "FILE",
     "controller config (docs/hyqctl.conf format)", NULL, 0},
    {"print-config", SIM_OPT_FLAG, T(print_config), NAN, 0.0, 0.0, 0, NULL,
     "print the documented config (after --config and options; all options checked), exit", NULL,
     0},
    {"quiet", SIM_OPT_FLAG, T(quiet), NAN, 0.0, 0.0, 0, NULL, "only the JSON line", NULL, 0},
    {"transport", SIM_OPT_STRING, T(transport), NAN, 0.0, 0.0, 0, "lcm|mem",
     "state and command over LCM (memq://, the HAL sim backend; needed by --log) or through the "
     "HAL mem backend's mailbox (nothing encoded); the same trial either way (default: lcm with "
     "--log, else mem)",
     NULL, 0},
    {"list-options", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, NULL,
     "print every option (name, type, default, range, unit, JSON key) as JSON, exit", NULL,
     ACT_LIST},
    {"help", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, NULL, "this help, exit", NULL,
     ACT_HELP},
    {"version", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, NULL,
     "the version (git describe at build time), exit", NULL, ACT_VERSION},
};
#undef T

static void usage(FILE *f, const sim_opt_group_t *groups, size_t n_groups)
{
    fprintf(f, "usage: hyq-trial [options]\n"
               "One closed-loop trial: hyqctl's loop and the ODE HyQ in one process, in lockstep\n"
               "on simulated time (through the HAL's in-process mailbox; over memq:// LCM with\n"
               "--log or --transport lcm). Options (all optional):\n");
    sim_opt_print_help(f, groups, n_groups);
    fprintf(f, "Exit status: 0 the trial ran (success or not: see the JSON), 2 a bad option or\n"
               "config, 1 the trial could not run.\n");
    fprintf(f, "Last stdout line: JSON {success, fell, feet_on_platform, reflex_triggers, "
               "shank_contacts, max_abs_pitch_deg, max_abs_roll_deg, distance_m, sim_time_s, "
               "wall_time_s, ..., the physical domain's values by their JSON keys}\n");
}

/* Options into o (the trial) and sc (the sim's physical domain). 0: go on; 1: done (help or
 * list printed), exit 0; -1: bad option (named on stderr), exit 2. */
static int parse_opts(int argc, char **argv, const char *version, trial_opts_t *o,
                      hyq_sim_config_t *sc)
{
    const sim_opt_group_t groups[] = {
        {trial_opts, sizeof trial_opts / sizeof trial_opts[0], o, NULL, "Trial:"},
        {sim_opt_domain, sim_opt_domain_n, sc, NULL,
         "Physical domain (as in hyq-sim; recorded in the JSON):"},
    };
    const size_t n_groups = sizeof groups / sizeof groups[0];
    sim_opt_set_defaults(&groups[0]);
    hyq_sim_config_default(sc);
    const int rc = sim_opt_parse("hyq-trial", groups, n_groups, argc, argv);
    if (rc == ACT_HELP) {
        usage(stdout, groups, n_groups);
        return 1;
    }
    if (rc == ACT_LIST) {
        return sim_opt_print_list(stdout, groups, n_groups) ? -1 : 1;
    }
    if (rc == ACT_VERSION) {
        printf("hyq-trial %s\n", version);
        return 1;
    }
    return rc < 0 ? -1 : 0;
}

/* The gait options over the controller's config (NAN or -1: the config's). */
static void override_gait(const trial_opts_t *o, ctl_config_t *cfg)
{
    if (!isnan(o->step_height_m)) {
        cfg->step_height_m = o->step_height_m;
    }
    if (!isnan(o->step_length_m)) {
        cfg->step_length_m = o->step_length_m;
    }
    if (!isnan(o->speed_m_s)) {
        cfg->speed_m_s = o->speed_m_s;
    }
    if (!isnan(o->frequency_hz)) {
        cfg->frequency_hz = o->frequency_hz;
    }
    if (o->reflex >= 0) {
        cfg->reflex_enable = o->reflex;
    }
    if (o->adapt >= 0) {
        cfg->adapt_enable = o->adapt;
    }
}

/* The platform and the start into the sim's config, and the checks across options. 0 or 2. */
static int setup_sim(trial_setup_t *t)
{
    const trial_opts_t *o = &t->o;
    hyq_sim_config_t *sc = &t->sc;
    sc->obstacle_height_m = o->obstacle_height_m;
    sc->obstacle_distance_m = o->obstacle_distance_m;
    sc->obstacle_length_m = o->obstacle_length_m;
    if (sc->obstacle_width_m < 3.0) {
        sc->obstacle_width_m = 3.0;
    }
    sc->seed = o->seed;
    sc->start_x_m = 0.0;
    sc->start_x_jitter_m = o->jitter_m;
    /* The front feet stand about 0.37 m ahead of the trunk, which starts up to --jitter ahead
     * of x = 0: with a face nearer than that (+ 5 cm) a seed could start them in the platform
     * (one did: safe state before the start, at 0.457 m with the default jitter). */
    if (o->obstacle_height_m > 0.0 && o->obstacle_distance_m < 0.37 + o->jitter_m + 0.05) {
        fprintf(stderr,
                "hyq-trial: --obstacle-distance %.3f: the front feet may start within 5 cm of "
                "the face (0.37 m + --jitter %.3f m); at least %.3f\n",
                o->obstacle_distance_m, o->jitter_m, 0.37 + o->jitter_m + 0.05);
        return 2;
    }
    if (o->transport && strcmp(o->transport, "lcm") != 0 && strcmp(o->transport, "mem") != 0) {
        fprintf(stderr, "hyq-trial: --transport '%s': lcm or mem\n", o->transport);
        return 2;
    }
    if (o->transport && strcmp(o->transport, "mem") == 0 && o->log_path) {
        fprintf(stderr, "hyq-trial: --log records the LCM traffic: not with --transport mem\n");
        return 2;
    }
    if (o->stop_settled_s > 0.0 && !(o->obstacle_height_m > 0.0)) {
        fprintf(stderr, "hyq-trial: --stop-settled needs a platform (--obstacle-height > 0): on "
                        "flat ground the verdict is that of the whole run\n");
        return 2;
    }
    char err[256] = "";
    if (hyq_sim_config_check(sc, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: sim config: %s\n", err);
        return 2;
    }
    /* Over LCM when the traffic is recorded (or asked for); else through the HAL's mailbox. */
    t->use_lcm = o->transport ? strcmp(o->transport, "lcm") == 0 : o->log_path != NULL;
    return 0;
}

/* Long enough for all four feet at the speed asked, unless --duration says. */
static double default_duration_s(const trial_setup_t *t)
{
    const trial_opts_t *o = &t->o;
    if (o->duration_s > 0.0) {
        return o->duration_s;
    }
    /* The hind feet start about 0.37 m behind the trunk origin and must end past the face;
     * allow for a walking speed well below the one asked (slip, treading at the step). */
    double v = t->cfg.speed_m_s > 0.02 ? t->cfg.speed_m_s : 0.02;
    if (!(o->obstacle_height_m > 0.0)) {
        return o->settle_s + 1.6 * 1.0 / v + 2.0;
    }
    /* to the face (the front feet 0.37 m ahead of the trunk) at the speed asked, then over it
     * at the negotiation speed (stepup.speed_*_m_s: slower than a fast trot) */
    double vn = v;
    if (t->cfg.stepup.speed_max_m_s > 0.0 && vn > t->cfg.stepup.speed_max_m_s) {
        vn = t->cfg.stepup.speed_max_m_s;
    }
    if (vn < t->cfg.stepup.speed_min_m_s) {
        vn = t->cfg.stepup.speed_min_m_s;
    }
    double to_face_m = o->obstacle_distance_m - 0.37;
    /* the negotiation's end (stepup.hold_m past the hind feet up), then the walk-on in the
     * operator's trot (sim_rig/grade.h); the trial ends when it is complete, so this is a
     * bound, not the usual length */
    double hold_s = 1.6 * t->cfg.stepup.hold_m / vn;
    double walk_s =
        HYQ_GRADE_WALK_M / v > HYQ_GRADE_WALK_S ? HYQ_GRADE_WALK_M / v : HYQ_GRADE_WALK_S;
    return o->settle_s + 1.6 * (to_face_m / v + (0.37 + 0.37 + 0.25) / vn) + hold_s + 2.0 +
           1.5 * walk_s;
}

int trial_setup(int argc, char **argv, const char *version, trial_setup_t *t, int *status)
{
    memset(t, 0, sizeof *t);
    const int prc = parse_opts(argc, argv, version, &t->o, &t->sc);
    if (prc != 0) {
        *status = prc > 0 ? 0 : 2;
        return 0;
    }
    ctl_default_config(&t->cfg);
    if (t->o.config_path && conf_file_load("hyq-trial", t->o.config_path, &t->cfg)) {
        *status = 2;
        return 0;
    }
    override_gait(&t->o, &t->cfg);
    char err[256] = "";
    if (ctl_check_config(&t->cfg, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: bad controller settings: %s\n", err);
        *status = 2;
        return 0;
    }
    *status = setup_sim(t);
    if (*status) {
        return 0;
    }
    if (t->o.print_config) {
        *status = conf_file_print("hyq-trial", &t->cfg, stdout) ? 1 : 0;
        return 0;
    }
    t->duration_s = default_duration_s(t);
    return 1;
}
