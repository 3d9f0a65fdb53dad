/* hyq-trial: one closed-loop trial, controller and sim rig in lockstep in one process.
 *
 * Both sides talk through the same path as on the robot bench: the sim side publishes
 * HYQ_STATE on an in-process LCM (memq://); the controller side is the robot's own control
 * loop (firmware/app/loop.h, as in hyqctl), which reads it through the HAL sim backend opened
 * on that LCM, runs ctl_step and answers with HYQ_CMD, which the sim side decodes and applies
 * for one period. HYQ_STATUS, HYQ_EVENT and HYQ_SIM_TRUTH go on the same LCM, and --log writes
 * every message to an LCM log (lcm-logplayer replays it). Deterministic per seed: the loop's
 * clock is the simulator's, no threads, no wall clock in the loop.
 *
 * The last stdout line is one JSON object with the grading (see usage()). */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "firmware/app/conf_file.h"
#include "firmware/app/loop.h"
#include "firmware/ctl.h"
#include "hal/hal.h"
#include "hal/mem/hal_mem.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_msg.h"
#include "sim_rig/grade.h"
#include "sim_rig/sim.h"
#include "sim_rig/sim_opts.h"
#include "tools/trial/grade.h"

typedef struct {
    double obstacle_height_m;
    double obstacle_distance_m;
    double obstacle_length_m;
    double duration_s;     /* NAN: long enough for all four feet at the speed asked */
    double settle_s;       /* idle (stand) time before the trot starts */
    double stop_settled_s; /* NAN: run the whole duration */
    double jitter_m;
    uint64_t seed;
    const char *log_path;
    const char *trace_path;
    const char *config_path;
    int print_config;
    int quiet;
    const char *transport; /* "lcm", "mem"; NULL: lcm with --log, else mem */
    /* gait overrides (NAN: keep the config's) */
    double step_height_m, step_length_m, speed_m_s, frequency_hz;
    int reflex, adapt; /* -1: keep */
} opts_t;

enum { ACT_HELP = 1, ACT_LIST = 2, ACT_VERSION = 3 };

#define T(f) offsetof(opts_t, f)
/* hyq-trial's own options; the physical domain (friction, payload, ...) is sim_opt_domain,
 * shared with hyq-sim. The gait's values and the obstacle are recorded in the JSON by main(). */
static const sim_opt_t trial_opts[] = {
    {"obstacle-height", SIM_OPT_NUMBER, T(obstacle_height_m), 0.11, 0.0, 0.4, 0, "M",
     "platform height, 0 = flat ground", NULL, 0},
    {"obstacle-distance", SIM_OPT_NUMBER, T(obstacle_distance_m), 0.65, 0.45, 20.0, 0, "M",
     "world x of the platform face (the trunk starts near x = 0)", NULL, 0},
    {"obstacle-length", SIM_OPT_NUMBER, T(obstacle_length_m), 6.0, 1.0, 100.0, 0, "M",
     "platform length along x", NULL, 0},
    {"step-height", SIM_OPT_NUMBER, T(step_height_m), NAN, 0.0, INFINITY, SIM_OPT_MIN_OPEN, "M",
     "CPG step height Hs (default: the controller config's)", NULL, 0},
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
     "simulated time (default: enough for all four feet)", NULL, 0},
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
               "on simulated time (LCM memq://). Options (all optional):\n");
    sim_opt_print_help(f, groups, n_groups);
    fprintf(f, "Exit status: 0 the trial ran (success or not: see the JSON), 2 a bad option or\n"
               "config, 1 the trial could not run.\n");
    fprintf(f, "Last stdout line: JSON {success, fell, feet_on_platform, reflex_triggers, "
               "shank_contacts, max_abs_pitch_deg, max_abs_roll_deg, distance_m, sim_time_s, "
               "wall_time_s, ..., the physical domain's values by their JSON keys}\n");
}

/* Options into o (the trial) and sc (the sim's physical domain). 0: go on; 1: done (help or
 * list printed), exit 0; -1: bad option (named on stderr), exit 2. */
static int parse_opts(int argc, char **argv, opts_t *o, hyq_sim_config_t *sc)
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
        printf("hyq-trial %s\n", HYQ_VERSION);
        return 1;
    }
    return rc < 0 ? -1 : 0;
}

/* ---- sim side of the LCM ----------------------------------------------------------------- */
typedef struct {
    hyq_cmd_t cmd;
    int have_cmd;
    int64_t bad_cmds;
    lcm_eventlog_t *log;
    int64_t log_events;
    int64_t log_t_us;
    grade_t *grade;
    int64_t publish_errors; /* state or truth not encoded or not published */
    uint8_t enc[2048];      /* encoded: state 404 B, truth 345 B */
} rig_t;

static void on_cmd(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    rig_t *r = user;
    hyq_joint_cmd_t m;
    if (rbuf->data_size > INT32_MAX ||
        hyq_joint_cmd_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) != (int)rbuf->data_size) {
        r->bad_cmds++;
        return;
    }
    hyq_msg_to_cmd(&m, &r->cmd);
    r->have_cmd = 1;
}

static void on_any(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rig_t *r = user;
    if (!r->log) {
        return;
    }
    lcm_eventlog_event_t e = {0};
    e.eventnum = r->log_events++;
    e.timestamp = r->log_t_us; /* simulated time: a replay runs at simulated speed */
    e.channellen = (int32_t)strlen(channel);
    e.datalen = (int32_t)rbuf->data_size;
    e.channel = (char *)(uintptr_t)channel;
    e.data = rbuf->data;
    lcm_eventlog_write_event(r->log, &e);
}

/* Encoded into the rig's buffer: the generated *_publish allocates one per message. */
static void publish_enc(lcm_t *lcm, rig_t *r, const char *channel, int len)
{
    if (len < 0 || lcm_publish(lcm, channel, r->enc, (unsigned)len) != 0) {
        r->publish_errors++;
    }
}

static void publish_state(lcm_t *lcm, rig_t *r, const hyq_state_t *s, int64_t stream_id)
{
    hyq_robot_state_t m;
    hyq_msg_from_state(s, &m);
    m.stream_id = stream_id; /* from the seed: a trial's log is the same every run */
    publish_enc(lcm, r, HYQ_CH_STATE, hyq_robot_state_t_encode(r->enc, 0, (int)sizeof r->enc, &m));
}

/* ---- controller side: the robot's own loop (firmware/app/loop.h) on simulated time ------ */
typedef struct {
    int64_t t_us; /* the time of the state of this step: the loop's clock */
    grade_t *grade;
    int quiet;
} trial_t;

static int64_t trial_clock_us(void *user)
{
    return ((const trial_t *)user)->t_us;
}

static void trial_event(void *user, const ctl_event_t *e)
{
    const trial_t *t = user;
    grade_event(t->grade, e);
    if (!t->quiet && e->kind != CTL_EV_TOUCHDOWN && e->kind != CTL_EV_LIFTOFF) {
        printf("%8.3f %s\n", (double)t->t_us * 1e-6, e->text);
    }
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    opts_t o;
    hyq_sim_config_t sc;
    const int prc = parse_opts(argc, argv, &o, &sc);
    if (prc != 0) {
        return prc > 0 ? 0 : 2;
    }
    char err[256] = "";
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    if (o.config_path && conf_file_load("hyq-trial", o.config_path, &cfg)) {
        return 2;
    }
    if (!isnan(o.step_height_m)) {
        cfg.step_height_m = o.step_height_m;
    }
    if (!isnan(o.step_length_m)) {
        cfg.step_length_m = o.step_length_m;
    }
    if (!isnan(o.speed_m_s)) {
        cfg.speed_m_s = o.speed_m_s;
    }
    if (!isnan(o.frequency_hz)) {
        cfg.frequency_hz = o.frequency_hz;
    }
    if (o.reflex >= 0) {
        cfg.reflex_enable = o.reflex;
    }
    if (o.adapt >= 0) {
        cfg.adapt_enable = o.adapt;
    }
    if (ctl_check_config(&cfg, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: bad controller settings: %s\n", err);
        return 2;
    }

    /* Sim rig: the domain options are in sc already. */
    sc.obstacle_height_m = o.obstacle_height_m;
    sc.obstacle_distance_m = o.obstacle_distance_m;
    sc.obstacle_length_m = o.obstacle_length_m;
    if (sc.obstacle_width_m < 3.0) {
        sc.obstacle_width_m = 3.0;
    }
    sc.seed = o.seed;
    sc.start_x_m = 0.0;
    sc.start_x_jitter_m = o.jitter_m;
    /* The front feet stand about 0.37 m ahead of the trunk, which starts up to --jitter ahead
     * of x = 0: with a face nearer than that (+ 5 cm) a seed could start them in the platform
     * (one did: safe state before the start, at 0.457 m with the default jitter). */
    if (o.obstacle_height_m > 0.0 && o.obstacle_distance_m < 0.37 + o.jitter_m + 0.05) {
        fprintf(stderr,
                "hyq-trial: --obstacle-distance %.3f: the front feet may start within 5 cm of "
                "the face (0.37 m + --jitter %.3f m); at least %.3f\n",
                o.obstacle_distance_m, o.jitter_m, 0.37 + o.jitter_m + 0.05);
        return 2;
    }
    if (o.transport && strcmp(o.transport, "lcm") != 0 && strcmp(o.transport, "mem") != 0) {
        fprintf(stderr, "hyq-trial: --transport '%s': lcm or mem\n", o.transport);
        return 2;
    }
    if (o.transport && strcmp(o.transport, "mem") == 0 && o.log_path) {
        fprintf(stderr, "hyq-trial: --log records the LCM traffic: not with --transport mem\n");
        return 2;
    }
    if (o.stop_settled_s > 0.0 && !(o.obstacle_height_m > 0.0)) {
        fprintf(stderr, "hyq-trial: --stop-settled needs a platform (--obstacle-height > 0): on "
                        "flat ground the verdict is that of the whole run\n");
        return 2;
    }
    if (hyq_sim_config_check(&sc, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: sim config: %s\n", err);
        return 2;
    }
    if (o.print_config) {
        return conf_file_print("hyq-trial", &cfg, stdout) ? 1 : 0;
    }
    const double dt_s = sc.control_period_s;
    double duration_s = o.duration_s;
    if (!(duration_s > 0.0)) { /* NAN: not given */
        /* The hind feet start about 0.37 m behind the trunk origin and must end past the face;
         * allow for a walking speed well below the one asked (slip, treading at the step). */
        double v = cfg.speed_m_s > 0.02 ? cfg.speed_m_s : 0.02;
        if (o.obstacle_height_m > 0.0) {
            /* to the face (the front feet 0.37 m ahead of the trunk) at the speed asked, then
             * over it at the negotiation speed (stepup.speed_*_m_s: slower than a fast trot) */
            double vn = v;
            if (cfg.stepup.speed_max_m_s > 0.0 && vn > cfg.stepup.speed_max_m_s) {
                vn = cfg.stepup.speed_max_m_s;
            }
            if (vn < cfg.stepup.speed_min_m_s) {
                vn = cfg.stepup.speed_min_m_s;
            }
            double to_face_m = o.obstacle_distance_m - 0.37;
            duration_s = o.settle_s + 1.6 * (to_face_m / v + (0.37 + 0.37 + 0.25) / vn) + 2.0;
        } else {
            duration_s = o.settle_s + 1.6 * 1.0 / v + 2.0;
        }
    }

    hyq_sim_t *sim = hyq_sim_create(&sc);
    if (!sim) {
        fprintf(stderr, "hyq-trial: hyq_sim_create failed\n");
        return 1;
    }
    /* Over LCM when the traffic is recorded (or asked for); else through the HAL's mailbox. */
    const int use_lcm = o.transport ? strcmp(o.transport, "lcm") == 0 : o.log_path != NULL;
    lcm_t *lcm = use_lcm ? lcm_create("memq://") : NULL;
    if (use_lcm && !lcm) {
        fprintf(stderr, "hyq-trial: lcm_create(memq://) failed\n");
        hyq_sim_destroy(sim);
        return 1;
    }
    hyq_grade_t hg;
    hyq_grade_init(&hg, sim);
    grade_t grade;
    grade_init(&grade, &sc);
    rig_t rig = {.grade = &grade};
    if (o.log_path) {
        rig.log = lcm_eventlog_create(o.log_path, "w");
        if (!rig.log) {
            fprintf(stderr, "hyq-trial: cannot write %s\n", o.log_path);
            return 2;
        }
    }
    if (use_lcm) {
        lcm_subscribe(lcm, HYQ_CH_CMD, on_cmd, &rig);
        lcm_subscribe(lcm, ".*", on_any, &rig);
    }
    FILE *trace = NULL;
    if (o.trace_path) {
        trace = fopen(o.trace_path, "w");
        if (!trace) {
            fprintf(stderr, "hyq-trial: cannot write %s\n", o.trace_path);
            return 2;
        }
        fprintf(trace, "t_s,state");
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            const char *n = hyq_leg_name(l);
            fprintf(trace,
                    ",%s_ref_x,%s_ref_z,%s_meas_x,%s_meas_z,%s_rfx_x,%s_rfx_z,%s_rfx,%s_swing,"
                    "%s_td,%s_alpha,%s_world_x,%s_world_z,%s_fz",
                    n, n, n, n, n, n, n, n, n, n, n, n, n);
        }
        fprintf(trace, ",trunk_x,trunk_z,pitch_deg,roll_deg\n");
    }

    /* Controller side: the HAL sim backend on the same LCM, or the mem backend's mailbox. */
    hal_t hal;
    hal_mem_box_t box;
    memset(&box, 0, sizeof box);
    hal_env_t env = {.lcm = lcm, .lcm_url = "memq://", .mem_box = &box};
    const char *hal_url = use_lcm ? "sim://memq://" : "mem://";
    int rc = hal_open_env(&hal, hal_url, &env);
    if (rc || (use_lcm && !env.lcm_io)) {
        fprintf(stderr, "hyq-trial: hal_open(%s): %s\n", hal_url,
                rc ? strerror(-rc) : "the LCM is not shared");
        return 1;
    }
    static ctl_t ctl; /* large: keep it off the stack */
    if (ctl_init(&ctl, &cfg, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: ctl_init: %s\n", err);
        return 2;
    }
    trial_t tr = {.t_us = 0, .grade = &grade, .quiet = o.quiet};
    static loop_t loop; /* large: keep it off the stack */
    loop_config_t lc = {
        .name = "hyq-trial",
        .source = "the sim rig",
        .period_us = (int64_t)llround(dt_s * 1e6),
        .stale_timeout_us = (int64_t)(cfg.jctl.timeout_s * 1e6),
        .echo = 0,      /* the HAL's own traffic is on this LCM */
        .drain_lcm = 0, /* hal_wait handles it */
        .print_faults = 0,
        .clock_us = trial_clock_us,
        .clock_user = &tr,
        .on_event = trial_event,
        .event_user = &tr,
    };
    if (loop_init(&loop, &lc, &ctl, &cfg, &hal, lcm)) {
        fprintf(stderr, "hyq-trial: loop_init failed\n");
        return 1;
    }

    const double t0_wall = wall_s();
    const int64_t n_steps = (int64_t)llround(duration_s / dt_s);
    int started = 0, exit_code = 0, stopped_settled = 0;
    double success_since_s = -1.0; /* --stop-settled: success without a break since then */
    int64_t lockstep_errors = 0;
    for (int64_t k = 0; k < n_steps; k++) {
        hyq_state_t s;
        hyq_sim_get_state(sim, &s);
        hyq_sim_truth_t truth;
        hyq_sim_get_truth(sim, &truth);
        hyq_sim_contacts_t contacts;
        hyq_sim_get_contacts(sim, &contacts);
        rig.log_t_us = s.t_us;
        tr.t_us = s.t_us;
        if (use_lcm) {
            publish_state(lcm, &rig, &s, (int64_t)(o.seed | 0x7472000000000000ull));
            publish_enc(lcm, &rig, HYQ_CH_SIM_TRUTH,
                        hyq_sim_truth_t_encode(rig.enc, 0, (int)sizeof rig.enc, &truth));
        } else {
            box.state = s;
            box.state_fresh = 1;
        }

        /* Controller: one period of the robot's loop (it reads the state just published). */
        if (!started && (double)k * dt_s >= o.settle_s) {
            ctl_gait_cmd_t gc = {.action = CTL_ACTION_START};
            if (loop_gait_command(&loop, &gc, err, sizeof err)) {
                fprintf(stderr, "hyq-trial: start refused: %s\n", err);
                exit_code = 1;
                break;
            }
            started = 1;
        }
        if (loop_cycle(&loop) != 1) {
            lockstep_errors++; /* no state, or no tick on it */
        }
        const ctl_status_t *status = &loop.status; /* of this tick */

        /* Sim side: take the command that answers this state, step. */
        rig.have_cmd = 0;
        for (int i = 0; use_lcm && i < 64 && !rig.have_cmd; i++) {
            if (lcm_handle_timeout(lcm, 0) < 0) {
                break;
            }
        }
        if (!use_lcm && box.cmd_fresh) {
            rig.cmd = box.cmd;
            rig.have_cmd = 1;
            box.cmd_fresh = 0;
        }
        if (!rig.have_cmd || rig.cmd.state_seq != s.seq) {
            lockstep_errors++;
            hyq_sim_step(sim, NULL);
        } else {
            hyq_sim_step(sim, &rig.cmd);
        }
        hyq_grade_update(&hg, sim);
        grade_sample(&grade, &truth, &contacts, (double)s.t_us * 1e-6, started);
        if (trace && k % 5 == 0) {
            fprintf(trace, "%.4f,%d", (double)s.t_us * 1e-6, status->ctl_state);
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                fprintf(trace, ",%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%d,%d,%.4f,%.5f,%.5f,%.1f",
                        status->foot_ref_m[3 * l], status->foot_ref_m[3 * l + 2],
                        status->foot_meas_m[3 * l], status->foot_meas_m[3 * l + 2],
                        status->reflex_offset_m[3 * l], status->reflex_offset_m[3 * l + 2],
                        status->reflex_active[l], status->swing[l], status->touchdown[l],
                        status->alpha_rad[l], truth.foot_pos_m[3 * l], truth.foot_pos_m[3 * l + 2],
                        truth.foot_force_n[3 * l + 2]);
            }
            fprintf(trace, ",%.5f,%.5f,%.3f,%.3f\n", truth.trunk_pos_m[0], truth.trunk_pos_m[2],
                    grade.pitch_deg, grade.roll_deg);
        }
        if (hyq_grade_fell(&hg) && !grade.fell) {
            grade.fell = 1;
            grade.fell_t_s = (double)s.t_us * 1e-6;
        }
        if (grade.fell && (double)s.t_us * 1e-6 > grade.fell_t_s + 1.0) {
            break; /* a second after a fall there is nothing more to learn */
        }
        if (o.stop_settled_s > 0.0) {
            /* What the JSON would say if the trial ended here: all four feet last on the
             * top, no fall, no safe state. A late fall after the hold is not seen: the
             * option's price (docs/performance.md measures how often that changes a verdict). */
            double t_s = (double)s.t_us * 1e-6;
            if (!hyq_grade_success(&hg) || grade.safe_state) {
                success_since_s = -1.0;
            } else if (success_since_s < 0.0) {
                success_since_s = t_s;
            } else if (t_s - success_since_s >= o.stop_settled_s) {
                stopped_settled = 1;
                break;
            }
        }
    }
    hyq_sim_truth_t truth;
    hyq_sim_get_truth(sim, &truth);
    hyq_sim_contacts_t contacts;
    hyq_sim_get_contacts(sim, &contacts);
    hyq_sim_stats_t st;
    hyq_sim_get_stats(sim, &st);
    grade_finish(&grade, &truth, &contacts);

    if (trace) {
        fclose(trace);
    }
    lockstep_errors += loop.n.hal_write_errors + rig.publish_errors;
    loop_close(&loop);
    hal_stats_t hs;
    int64_t hs_read = -1, hs_malformed = -1, hs_refused = -1;
    if (hal_stats(&hal, &hs) == 0) {
        (void)hal_stats_find(&hs, "states_read", &hs_read);
        (void)hal_stats_find(&hs, "malformed", &hs_malformed);
        (void)hal_stats_find(&hs, "cmds_refused", &hs_refused);
    }
    hal_close(&hal);
    if (rig.log) {
        lcm_eventlog_destroy(rig.log);
    }
    if (lcm) {
        lcm_destroy(lcm);
    }
    hyq_sim_destroy(sim);

    /* The JSON line: the sim rig's grading, then what it does not know. */
    char *hj = NULL;
    size_t hj_len = 0;
    FILE *mf = open_memstream(&hj, &hj_len);
    if (!mf || hyq_grade_write_json(&hg, grade.reflex_triggers, wall_s() - t0_wall, mf) != 0) {
        fprintf(stderr, "hyq-trial: grading output failed\n");
        return 1;
    }
    fclose(mf);
    /* Reopen the grade's object: drop its newline and exactly one closing brace. */
    while (hj_len > 0 && hj[hj_len - 1] == '\n') {
        hj[--hj_len] = '\0';
    }
    if (hj_len == 0 || hj[hj_len - 1] != '}') {
        fprintf(stderr, "hyq-trial: grading output is not a JSON object\n");
        free(hj);
        return 1;
    }
    hj[--hj_len] = '\0';
    char extra[1024];
    grade_json(&grade, extra, sizeof extra);
    char stop_json[96] = ""; /* only with the option */
    if (o.stop_settled_s > 0.0) {
        snprintf(stop_json, sizeof stop_json, ", \"stop_settled_s\": %.3f, \"stopped_settled\": %s",
                 o.stop_settled_s, stopped_settled ? "true" : "false");
    }
    if (!o.quiet) {
        printf("lockstep errors %" PRId64 ", hal: read %" PRId64 " malformed %" PRId64
               " refused %" PRId64 ", sim refused joint cmds %" PRId64 "\n",
               lockstep_errors, hs_read, hs_malformed, hs_refused, st.refused_joint_cmds);
    }
    printf("%s, %s, \"seed\": %" PRIu64 ", \"obstacle_distance_m\": %.4f, "
           "\"step_height_m\": %.4f, \"step_length_m\": %.4f, \"speed_m_s\": %.4f, "
           "\"frequency_hz\": %.3f, \"reflex\": %d, \"adapt\": %d, "
           "\"obstacle_length_m\": %.3f, \"obstacle_width_m\": %.3f, "
           "\"lockstep_errors\": %" PRId64 ", \"transport\": \"%s\"%s}\n",
           hj, extra, o.seed, o.obstacle_distance_m, cfg.step_height_m, cfg.step_length_m,
           cfg.speed_m_s, cfg.frequency_hz, cfg.reflex_enable, cfg.adapt_enable,
           sc.obstacle_length_m, sc.obstacle_width_m, lockstep_errors, use_lcm ? "lcm" : "mem",
           stop_json);
    free(hj);
    return exit_code;
}
