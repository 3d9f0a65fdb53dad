/* hyq-sim: the simulation rig as an LCM server (sim_rig/README.md).
 * Publishes hyq_robot_state_t on HYQ_STATE every control period and ground truth on
 * HYQ_SIM_TRUTH, takes hyq_joint_cmd_t on HYQ_CMD, counts reflex starts on HYQ_EVENT.
 * With --duration it exits after that much simulated time and prints the grading JSON as the
 * last line of stdout. */
#include <signal.h>
#include <sys/select.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/lcm.h>

#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"
#include "lcm_types/hyq_msg.h"
#include "sim_rig/grade.h"
#include "sim_rig/sim.h"
#include "sim_rig/sim_opts.h"
#include "sim_rig/valve_emu/valve_emu.h"

namespace
{

constexpr double kRepublish_s = 0.02; /* lockstep: resend the state while waiting (a lost
                                       * answer costs 20 ms, inside the stale timeout) */

struct options {
    hyq_sim_config_t cfg;
    std::string url; /* "": $LCM_DEFAULT_URL, else HYQ_LCM_DEFAULT_URL (hyq_lcm_url) */
    std::string bus; /* --bus socketcan://...: the valve boards on SocketCAN, not LCM */
    bool lockstep = true;
    double duration_s = 0.0; /* 0: run until a signal */
    bool seed_given = false;
    bool start_x_given = false;
    double start_x_span_m = 0.05; /* the paper's step length Ls */
    double cmd_timeout_s = -1.0;  /* < 0: the mode's default */
    double wait_first_s = 0.0;    /* lockstep: 0 = wait for the first command forever */
    int truth_every = 1;
    int64_t drop_cmd_seq = -1; /* fault injection: the command answering this state is lost */
    bool quiet = false;
    bool no_rt = false; /* --realtime without SCHED_FIFO and locked memory */
};

double now_s()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/* --realtime: the robot is a real-time process, as its controller is (hyqctl: SCHED_FIFO 80).
 * Under `stress-ng --cpu 2` at normal priority it applied commands late or lost them (1 143
 * lost, the valves safe 57 times) and the robot fell; at SCHED_FIFO 70 it trotted through
 * (issue 27). What it got goes into why (stderr and the JSON's link.rt). */
constexpr int kRtPriority = 70;

bool try_realtime(bool no_rt, std::string *why)
{
    if (no_rt) {
        *why = "normal priority (--no-rt)";
        return false;
    }
    sched_param sp{};
    sp.sched_priority = kRtPriority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        *why = std::string("normal priority: sched_setscheduler(SCHED_FIFO): ") + strerror(errno);
        return false;
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        *why = std::string("SCHED_FIFO 70, memory not locked: mlockall: ") + strerror(errno);
        return true;
    }
    *why = "SCHED_FIFO 70, memory locked";
    return true;
}

/* hyq-sim's own options (the rig's terrain and start are sim_opt_rig, the physical domain
 * sim_opt_domain: one table each, in sim_rig/sim_opts.c). Values from the command line, before
 * they go into `options`. */
struct cli_t {
    const char *lcm;
    const char *bus;
    int lockstep;
    int realtime;
    double duration_s;
    double start_x_span_m;
    int no_noise;
    double cmd_timeout_s; /* NAN: the mode's default */
    double wait_first_s;
    int truth_every;
    int64_t drop_cmd_seq; /* -1: none */
    int quiet;
    int no_rt;
};

enum { ACT_HELP = 1, ACT_LIST = 2, ACT_VERSION = 3 };

#define C(f) offsetof(cli_t, f)
const sim_opt_t sim_main_opts[] = {
    {"lcm", SIM_OPT_STRING, C(lcm), NAN, 0.0, 0.0, 0, "URL",
     "LCM URL (also -l, --lcm-url; default $LCM_DEFAULT_URL, else " HYQ_LCM_DEFAULT_URL ")",
     nullptr, 0},
    {"bus", SIM_OPT_STRING, C(bus), NAN, 0.0, 0.0, 0, "URL",
     "pose as the 12 valve boards (and the IMU with ?imu=IF) on SocketCAN, URL "
     "socketcan://IF[,IF...][?imu=IF], the controller's HAL URL; steps on each SYNC (lockstep)",
     nullptr, 0},
    {"lockstep", SIM_OPT_FLAG, C(lockstep), NAN, 0.0, 0.0, 0, nullptr,
     "step when the command answering the last state arrives (the default)", nullptr, 0},
    {"realtime", SIM_OPT_FLAG, C(realtime), NAN, 0.0, 0.0, 0, nullptr,
     "pace to the wall clock, use the latest command", nullptr, 0},
    {"duration", SIM_OPT_NUMBER, C(duration_s), 0.0, 0.0, INFINITY, 0, "S",
     "stop after S simulated seconds and print the JSON result; 0 = until a signal", nullptr, 0},
    {"start-x-span", SIM_OPT_NUMBER, C(start_x_span_m), 0.05, 0.0, 10.0, 0, "M",
     "span of the seeded start offset (one step length)", nullptr, 0},
    {"no-noise", SIM_OPT_FLAG, C(no_noise), NAN, 0.0, 0.0, 0, nullptr,
     "every noise sd 0 (as --noise-scale 0)", nullptr, 0},
    {"cmd-timeout", SIM_OPT_NUMBER, C(cmd_timeout_s), NAN, 0.0, 3600.0, SIM_OPT_MIN_OPEN, "S",
     "lockstep: wall time without an answer before the joints go safe (default 1.0); realtime: "
     "simulated time since the state the latest command answers (default 0.02)",
     nullptr, 0},
    {"wait-first", SIM_OPT_NUMBER, C(wait_first_s), 0.0, 0.0, INFINITY, 0, "S",
     "wall time to wait for the first command before the clock starts, 0 = forever (realtime "
     "too: the robot does not sag unpowered while its controller starts)",
     nullptr, 0},
    {"truth-every", SIM_OPT_INT, C(truth_every), 1.0, 1.0, 1e6, 0, "N",
     "publish ground truth every N periods", nullptr, 0},
    {"drop-cmd", SIM_OPT_I64, C(drop_cmd_seq), NAN, 0.0, INFINITY, 0, "SEQ",
     "fault injection: lose the (first) command answering state SEQ, as a lost datagram would "
     "(lockstep then resends)",
     nullptr, 0},
    {"quiet", SIM_OPT_FLAG, C(quiet), NAN, 0.0, 0.0, 0, nullptr, "no progress messages on stderr",
     nullptr, 0},
    {"no-rt", SIM_OPT_FLAG, C(no_rt), NAN, 0.0, 0.0, 0, nullptr,
     "realtime: stay a normal process (by default SCHED_FIFO 70, below hyqctl's 80, and memory "
     "locked, where permitted: at normal priority a loaded machine delayed the robot's steps)",
     nullptr, 0},
    {"list-options", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, nullptr,
     "print every option (name, type, default, range, unit, JSON key) as JSON, exit", nullptr,
     ACT_LIST},
    {"help", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, nullptr, "this help, exit",
     nullptr, ACT_HELP},
    {"version", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, nullptr,
     "the version (git describe at build time), exit", nullptr, ACT_VERSION},
};
#undef C

options parse_options(int argc, char **argv)
{
    options o;
    hyq_sim_config_default(&o.cfg);
    hyq_sim_config_t &c = o.cfg;
    cli_t cli{};
    cli.drop_cmd_seq = -1;
    unsigned char rig_given[SIM_OPT_MAX] = {};
    const sim_opt_group_t groups[] = {
        {sim_main_opts, sizeof sim_main_opts / sizeof sim_main_opts[0], &cli, nullptr, "hyq-sim:"},
        {sim_opt_rig, sim_opt_rig_n, &c, rig_given, "Terrain, start, timing:"},
        {sim_opt_domain, sim_opt_domain_n, &c, nullptr,
         "Physical domain (as in hyq-trial; recorded in the JSON):"},
    };
    const size_t n_groups = sizeof groups / sizeof groups[0];
    sim_opt_set_defaults(&groups[0]);
    const int rc = sim_opt_parse("hyq-sim", groups, n_groups, argc, argv);
    if (rc == ACT_VERSION) {
        std::printf("hyq-sim %s\n", HYQ_VERSION);
        std::exit(0);
    }
    if (rc == ACT_HELP) {
        std::printf("usage: hyq-sim [options]\n"
                    "HyQ simulated in ODE, served over LCM (HYQ_STATE out, HYQ_CMD in) or, with "
                    "--bus,\nas the valve boards on SocketCAN. Options (all optional):\n");
        sim_opt_print_help(stdout, groups, n_groups);
        std::printf(
            "The result, on stdout at the end: one JSON line, the grading (sim_rig/README.md)\n"
            "and \"link\": {cmds, cmds_lost, cmds_late, cmds_dropped (--drop-cmd),\n"
            "periods_stale, safe_episodes, max_safe_lag_ms, free_runs, rejoins, and with\n"
            "--bus \"bus\": {cycles, partial_cycles, dropped, wd_trips}}: what stderr says.\n");
        std::exit(0);
    }
    if (rc == ACT_LIST) {
        std::exit(sim_opt_print_list(stdout, groups, n_groups) ? 1 : 0);
    }
    if (rc != 0) {
        std::exit(2);
    }
    if (cli.lockstep && cli.realtime) {
        std::fprintf(stderr, "hyq-sim: --lockstep and --realtime exclude each other\n");
        std::exit(2);
    }
    o.url = cli.lcm ? cli.lcm : "";
    o.bus = cli.bus ? cli.bus : "";
    o.lockstep = !cli.realtime;
    o.duration_s = cli.duration_s;
    o.seed_given = rig_given[sim_opt_find(sim_opt_rig, sim_opt_rig_n, "seed")] != 0;
    o.start_x_given = rig_given[sim_opt_find(sim_opt_rig, sim_opt_rig_n, "start-x")] != 0;
    o.start_x_span_m = cli.start_x_span_m;
    o.cmd_timeout_s = std::isnan(cli.cmd_timeout_s) ? -1.0 : cli.cmd_timeout_s;
    o.wait_first_s = cli.wait_first_s;
    o.truth_every = cli.truth_every;
    o.drop_cmd_seq = cli.drop_cmd_seq;
    o.quiet = cli.quiet != 0;
    o.no_rt = cli.no_rt != 0;
    if (cli.no_noise) {
        c.noise_q_rad = c.noise_qd_rad_s = c.noise_tau_nm = 0.0;
        c.noise_imu_angle_rad = c.noise_gyro_rad_s = c.noise_acc_m_s2 = 0.0;
    }
    /* The seeded start offset varies the phase at which the feet meet the step. */
    c.start_x_jitter_m = (o.seed_given && !o.start_x_given) ? o.start_x_span_m : 0.0;
    if (o.cmd_timeout_s < 0.0) {
        o.cmd_timeout_s = o.lockstep ? 1.0 : 0.02;
    }
    char msg[160];
    if (hyq_sim_config_check(&c, msg, sizeof msg) != 0) {
        /* The tables' ranges are inside the config's; this is a combination they cannot see. */
        std::fprintf(stderr, "hyq-sim: bad settings: %s\n", msg);
        std::exit(2);
    }
    return o;
}

/* A command may answer a state at most this far past the last one published (none can, but
 * this is no race to lose). */
constexpr int64_t kCmdAheadMax = 2;

struct server {
    options opt;
    int64_t stream_id = 0; /* robot_state_t.stream_id: new at every start (hal/sim follows it) */
    lcm_t *lcm = nullptr;
    int sig_fd = -1;
    hyq_sim_t *sim = nullptr;
    hyq_grade_t grade{};
    hyq_state_t state{};
    hyq_cmd_t cmd{};
    bool have_cmd = false;
    bool ever_cmd = false;
    double cmd_wall_s = 0.0;
    int64_t cmds_received = 0;
    int64_t cmds_lost = 0;       /* seq gaps between the commands taken */
    int64_t cmds_old = 0;        /* answering an older state than the command in use: ignored */
    int64_t cmds_future = 0;     /* answering a state not published yet: dropped */
    int64_t cmds_stale = 0;      /* periods stepped without a fresh command (joints safe) */
    int64_t cmds_dropped = 0;    /* --drop-cmd */
    bool was_fresh = false;      /* realtime: the last step had a fresh command */
    int64_t safe_episodes = 0;   /* realtime: times the valves went safe for want of commands */
    double max_safe_lag_s = 0.0; /* ... that long (simulated) after the answered state */
    int64_t free_runs = 0;       /* lockstep: times it went free-running (no command in time) */
    int64_t rejoins = 0;         /* ... and came back to lockstep */
    bool have_bus_stats = false; /* --bus: the emulated boards' counters at the end */
    std::string rt = "lockstep (no real-time scheduling)"; /* what --realtime got */
    vemu_stats_t bus_stats{};
    bool stop = false;
};

void on_cmd(const lcm_recv_buf_t *, const char *, const hyq_joint_cmd_t *m, void *user)
{
    server *s = static_cast<server *>(user);
    if (m->state_seq == s->opt.drop_cmd_seq) {
        s->opt.drop_cmd_seq = -1; /* once */
        ++s->cmds_dropped;
        return;
    }
    /* Latest wins, but not an answer to an older state than the one in use (late, reordered or
     * replayed); the state, not the command seq, orders them, so a restarted controller (seq
     * from 1 again) is taken at once. */
    if (s->have_cmd && m->state_seq < s->cmd.state_seq) {
        ++s->cmds_old;
        return;
    }
    /* Nor one that answers a state not published yet (forged, or another sim's): taken as the
     * newest, one such command (state_seq 2^62) had every genuine one after it ignored as late,
     * and the robot collapsed while the controller trotted on. */
    if (m->state_seq > s->state.seq + kCmdAheadMax) {
        ++s->cmds_future;
        return;
    }
    if (s->have_cmd && m->seq > s->cmd.seq + 1 && m->seq - s->cmd.seq <= 1000) {
        s->cmds_lost += m->seq - s->cmd.seq - 1;
    }
    hyq_msg_to_cmd(m, &s->cmd);
    s->have_cmd = true;
    s->ever_cmd = true;
    s->cmd_wall_s = now_s();
    ++s->cmds_received;
}

void on_event(const lcm_recv_buf_t *, const char *, const hyq_event_t *m, void *user)
{
    hyq_grade_event(&static_cast<server *>(user)->grade, m->utime, m->kind, m->leg);
}

/* The controller's status: its swing phases, for grading impacts against the truth. */
void on_status(const lcm_recv_buf_t *, const char *, const hyq_ctl_status_t *m, void *user)
{
    hyq_grade_status(&static_cast<server *>(user)->grade, m);
}

/* Waits up to timeout_s for LCM traffic or a signal and handles what arrived. */
void poll_once(server *s, double timeout_s)
{
    const int lfd = lcm_get_fileno(s->lcm);
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(lfd, &fds);
    FD_SET(s->sig_fd, &fds);
    if (timeout_s < 0.0) {
        timeout_s = 0.0;
    }
    timeval tv;
    tv.tv_sec = static_cast<time_t>(timeout_s);
    tv.tv_usec = static_cast<suseconds_t>((timeout_s - static_cast<double>(tv.tv_sec)) * 1e6);
    const int n = select((lfd > s->sig_fd ? lfd : s->sig_fd) + 1, &fds, nullptr, nullptr, &tv);
    if (n <= 0) {
        return;
    }
    if (FD_ISSET(s->sig_fd, &fds)) {
        signalfd_siginfo si;
        if (read(s->sig_fd, &si, sizeof si) > 0) {
            s->stop = true;
        }
    }
    if (FD_ISSET(lfd, &fds)) {
        lcm_handle(s->lcm);
    }
}

void publish_state(server *s)
{
    hyq_robot_state_t m;
    hyq_msg_from_state(&s->state, &m);
    m.stream_id = s->stream_id;
    hyq_robot_state_t_publish(s->lcm, HYQ_CH_STATE, &m);
}

void step_and_publish(server *s, const hyq_cmd_t *cmd)
{
    if (cmd == nullptr) {
        ++s->cmds_stale;
    }
    hyq_sim_step(s->sim, cmd);
    hyq_grade_update(&s->grade, s->sim);
    hyq_sim_get_state(s->sim, &s->state);
    publish_state(s);
    if (s->state.seq % s->opt.truth_every == 0) {
        hyq_sim_truth_t t;
        hyq_sim_get_truth(s->sim, &t);
        t.cmds_lost = static_cast<int32_t>(std::min<int64_t>(s->cmds_lost, INT32_MAX));
        t.cmds_stale = static_cast<int32_t>(std::min<int64_t>(s->cmds_stale, INT32_MAX));
        hyq_sim_truth_t_publish(s->lcm, HYQ_CH_SIM_TRUTH, &t);
    }
}

bool answered(const server *s)
{
    return s->have_cmd && s->cmd.state_seq == s->state.seq;
}

bool duration_done(const server *s)
{
    hyq_sim_stats_t st;
    hyq_sim_get_stats(s->sim, &st);
    /* Half a period of slack: sim time is steps * period, summed in floating point. */
    return s->opt.duration_s > 0.0 &&
           st.sim_time_s >= s->opt.duration_s - 0.5 * s->opt.cfg.control_period_s;
}

/* Lockstep: a state, then the command answering it, then one step. If no answer comes within
 * cmd_timeout_s of wall time (wait_first_s before the first command ever), the robot goes on
 * in the safe mode, paced to the wall clock, until a command arrives that answers a state
 * published since (not necessarily the latest: at 1 kHz the latest has moved on by the time
 * an answer is back); that command is applied and lockstep resumes. */
void run_lockstep(server *s)
{
    const double dt = s->opt.cfg.control_period_s;
    bool free_run = false;
    double next_tick = 0.0;
    int64_t free_run_seq = 0;
    int64_t free_run_cmds = 0;
    while (!s->stop && !duration_done(s)) {
        const hyq_cmd_t *use = nullptr;
        if (!free_run) {
            const double t_pub = now_s();
            double last_pub = t_pub;
            while (!s->stop && !answered(s)) {
                poll_once(s, 0.005);
                const double t = now_s();
                if (t - last_pub >= kRepublish_s) {
                    publish_state(s);
                    last_pub = t;
                }
                const double timeout = s->ever_cmd ? s->opt.cmd_timeout_s : s->opt.wait_first_s;
                if (timeout > 0.0 && t - t_pub >= timeout) {
                    free_run = true;
                    next_tick = t;
                    free_run_seq = s->state.seq;
                    free_run_cmds = s->cmds_received;
                    ++s->free_runs;
                    if (!s->opt.quiet) {
                        std::fprintf(stderr,
                                     "hyq-sim: no command for %.2f s at t = %.3f s: joints "
                                     "safe, free-running in real time\n",
                                     timeout, 1e-6 * static_cast<double>(s->state.t_us));
                    }
                    break;
                }
            }
            if (s->stop) {
                break;
            }
            if (!free_run) {
                use = &s->cmd;
            }
        }
        if (free_run) {
            auto rejoined = [s, free_run_seq, free_run_cmds] {
                return s->cmds_received > free_run_cmds && s->cmd.state_seq >= free_run_seq;
            };
            while (!s->stop && !rejoined() && now_s() < next_tick) {
                poll_once(s, next_tick - now_s());
            }
            next_tick += dt;
            if (rejoined()) {
                use = &s->cmd;
                free_run = false;
                ++s->rejoins;
                if (!s->opt.quiet) {
                    std::fprintf(stderr,
                                 "hyq-sim: commands again at t = %.3f s, back to "
                                 "lockstep\n",
                                 1e-6 * static_cast<double>(s->state.t_us));
                }
            }
        }
        step_and_publish(s, use);
    }
}

/* Real time: one step per period of wall time with the latest command, safe if it is older
 * than cmd_timeout_s. Falling behind by more than 0.1 s resets the schedule (no catch-up). */
void run_realtime(server *s)
{
    const double dt = s->opt.cfg.control_period_s;
    /* The clock (and the grading) start with the first command: started before its
     * controller, the robot would otherwise sag unpowered (to 0.34 m in a second) and be graded
     * as fallen. Meanwhile the first state is offered again every kRepublish_s, as in lockstep. */
    const double t_wait = now_s();
    double last_pub = t_wait;
    while (!s->stop && !s->have_cmd &&
           (s->opt.wait_first_s <= 0.0 || now_s() - t_wait < s->opt.wait_first_s)) {
        poll_once(s, 0.005);
        if (now_s() - last_pub >= kRepublish_s) {
            publish_state(s);
            last_pub = now_s();
        }
    }
    double next_tick = now_s() + dt;
    while (!s->stop && !duration_done(s)) {
        for (double t = now_s(); !s->stop && t < next_tick; t = now_s()) {
            poll_once(s, next_tick - t);
        }
        const double t = now_s();
        /* Fresh = answering one of the last cmd_timeout_s of states: the simulator's own time,
         * so a pause of this process (a loaded host) is not taken for a silent controller, and
         * a controller that stops answering (or answers its last state over and over: its
         * stream is lost) has the joints safe after cmd_timeout_s of simulated time. */
        const double lag_s =
            static_cast<double>(s->state.seq - s->cmd.state_seq) * s->opt.cfg.control_period_s;
        const bool fresh = s->have_cmd && lag_s < s->opt.cmd_timeout_s - 1e-9;
        if (!fresh && s->ever_cmd && s->was_fresh) {
            /* the valves go safe: how long after the state the last command answered */
            ++s->safe_episodes;
            s->max_safe_lag_s = std::max(s->max_safe_lag_s, lag_s);
        }
        s->was_fresh = fresh;
        step_and_publish(s, fresh ? &s->cmd : nullptr);
        next_tick += dt;
        if (t > next_tick + 0.1) {
            next_tick = t + dt;
        }
    }
}

/* --bus: the valve-board emulator (sim_rig/valve_emu/valve_emu.h) drives the loop. On each SYNC it
 * hands over what the boards apply (their watchdogs included) and sends back this state; the
 * controller's HAL reads it from the bus. HYQ_STATE is not published (the controller is not
 * listening on LCM for it), ground truth and grading are as in lockstep. */
int bus_step(void *user, const hyq_cmd_t *cmd, hyq_state_t *state)
{
    server *s = static_cast<server *>(user);
    hyq_sim_step(s->sim, cmd);
    hyq_grade_update(&s->grade, s->sim);
    hyq_sim_get_state(s->sim, &s->state);
    *state = s->state;
    if (s->state.seq % s->opt.truth_every == 0) {
        hyq_sim_truth_t t;
        hyq_sim_get_truth(s->sim, &t);
        hyq_sim_truth_t_publish(s->lcm, HYQ_CH_SIM_TRUTH, &t);
    }
    ++s->cmds_received;
    return duration_done(s) ? 1 : 0;
}

void bus_log(void *, int, uint16_t, const char *text)
{
    std::fprintf(stderr, "hyq-sim: %s\n", text);
}

int run_bus(server *s)
{
    vemu_config_t cfg;
    vemu_config_default(&cfg);
    if (vemu_config_parse_url(&cfg, s->opt.bus.c_str()) < 0) {
        return -1;
    }
    cfg.period_us = static_cast<int64_t>(std::lround(s->opt.cfg.control_period_s * 1e6));
    cfg.node.wd_us = static_cast<int64_t>(s->opt.cmd_timeout_s * 1e6); /* default 1 s lockstep */
    cfg.sync_gather_us = 1000000; /* lockstep: a slow host must not split a cycle */
    cfg.step = bus_step;
    cfg.log = s->opt.quiet ? nullptr : bus_log;
    cfg.user = s;
    vemu_t *e = nullptr;
    if (vemu_open(&e, &cfg) < 0) {
        return -1;
    }
    while (!s->stop) {
        const int rc = vemu_poll(e, 5000);
        if (rc == -ECANCELED) {
            break; /* duration reached */
        }
        if (rc < 0) {
            vemu_close(e);
            return -1;
        }
        poll_once(s, 0.0); /* signals, reflex events from the controller */
    }
    vemu_stats_t st;
    vemu_get_stats(e, &st);
    s->bus_stats = st;
    s->have_bus_stats = true;
    if (!s->opt.quiet) {
        std::fprintf(stderr,
                     "hyq-sim: bus: %llu cycles (%llu partial), %llu frames dropped as unknown or "
                     "malformed, %llu watchdog trips\n",
                     static_cast<unsigned long long>(st.cycles),
                     static_cast<unsigned long long>(st.partial_cycles),
                     static_cast<unsigned long long>(st.decode.unknown_id + st.decode.bad_len +
                                                     st.decode.bad_value),
                     static_cast<unsigned long long>(st.wd_trips));
    }
    vemu_close(e);
    return 0;
}

/* The result: the grader's JSON, then "link": how the commands came (what stderr says in words),
 * with "bus" (the emulated boards' counters) under --bus. */
int write_json(const server *s, double wall_s)
{
    char buf[16384];
    jw_t w;
    jw_begin(&w, buf, sizeof buf);
    hyq_grade_json(&s->grade, wall_s, &w);
    jw_obj(&w, "link");
    jw_int(&w, "cmds", s->cmds_received);
    jw_int(&w, "cmds_lost", s->cmds_lost);
    jw_int(&w, "cmds_late", s->cmds_old);
    jw_int(&w, "cmds_future", s->cmds_future);
    jw_int(&w, "cmds_dropped", s->cmds_dropped);
    jw_int(&w, "periods_stale", s->cmds_stale);
    jw_int(&w, "safe_episodes", s->safe_episodes);
    jw_num(&w, "max_safe_lag_ms", "%.3f", s->max_safe_lag_s * 1e3);
    jw_int(&w, "free_runs", s->free_runs);
    jw_int(&w, "rejoins", s->rejoins);
    jw_str(&w, "rt", s->rt.c_str());
    if (s->have_bus_stats) {
        const vemu_stats_t &b = s->bus_stats;
        jw_obj(&w, "bus");
        jw_uint(&w, "cycles", b.cycles);
        jw_uint(&w, "partial_cycles", b.partial_cycles);
        jw_uint(&w, "dropped", b.decode.unknown_id + b.decode.bad_len + b.decode.bad_value);
        jw_uint(&w, "wd_trips", b.wd_trips);
        jw_obj_end(&w);
    }
    jw_obj_end(&w);
    if (jw_end(&w) != 0) {
        return -1;
    }
    return std::printf("%s\n", buf) < 0 ? -1 : 0;
}

/* Signals, the LCM URL, the stream id, the LCM and the simulation into s. 0, or the exit
 * status (1; 2: a bad LCM URL). */
int open_server(server *s)
{
    /* Signals arrive through a file descriptor, so the loop can stop cleanly and still print
     * the result. */
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigprocmask(SIG_BLOCK, &mask, nullptr);
    s->sig_fd = signalfd(-1, &mask, SFD_CLOEXEC);
    if (s->sig_fd < 0) {
        std::perror("hyq-sim: signalfd");
        return 1;
    }
    char why[320];
    const char *url = hyq_lcm_url(s->opt.url.c_str(), 0, why, sizeof why);
    if (!url) {
        std::fprintf(stderr, "hyq-sim: %s\n", why);
        return 2;
    }
    s->opt.url = url;
    /* A stream id of its own: the controller's HAL tells a restart (or a second simulator)
     * from a stream gone back in time. Not from the seed: two runs of one seed are two. */
    if (getrandom(&s->stream_id, sizeof s->stream_id, 0) != sizeof s->stream_id) {
        timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        s->stream_id = static_cast<int64_t>(ts.tv_nsec) ^ (static_cast<int64_t>(getpid()) << 32);
    }
    /* realtime: before the LCM exists, so that its receive thread inherits the policy (with
     * the main thread alone at SCHED_FIFO the stepping preempted its own receiver, and a flood
     * on the group cost more commands than at normal priority) */
    if (!s->opt.lockstep && s->opt.bus.empty()) {
        (void)try_realtime(s->opt.no_rt, &s->rt);
    }
    s->lcm = lcm_create(url);
    if (!s->lcm) {
        std::fprintf(stderr, "hyq-sim: cannot create LCM for %s\n", s->opt.url.c_str());
        return 1;
    }
    s->sim = hyq_sim_create(&s->opt.cfg);
    if (!s->sim) {
        std::fprintf(stderr, "hyq-sim: cannot create the simulation\n");
        return 1;
    }
    return 0;
}

/* The run's counts on stderr (unless --quiet), wall_s of wall time. */
void print_summary(const server *s, double wall_s)
{
    hyq_sim_stats_t st;
    hyq_sim_get_stats(s->sim, &st);
    if (!s->opt.quiet) {
        std::fprintf(stderr,
                     "hyq-sim: %.3f s simulated in %.3f s wall, %lld commands (%lld lost, %lld "
                     "late ignored, %lld ahead of the states dropped, %lld dropped on purpose), "
                     "%lld periods without a fresh one, "
                     "%lld joint commands refused; valves safe %lld times, at most %.1f ms of "
                     "simulated time after the last answered state\n",
                     st.sim_time_s, wall_s, static_cast<long long>(s->cmds_received),
                     static_cast<long long>(s->cmds_lost), static_cast<long long>(s->cmds_old),
                     static_cast<long long>(s->cmds_future),
                     static_cast<long long>(s->cmds_dropped), static_cast<long long>(s->cmds_stale),
                     static_cast<long long>(st.refused_joint_cmds),
                     static_cast<long long>(s->safe_episodes), s->max_safe_lag_s * 1e3);
    }
}

} // namespace

int main(int argc, char **argv)
{
    server s;
    s.opt = parse_options(argc, argv);
    const int rc = open_server(&s);
    if (rc != 0) {
        return rc;
    }
    hyq_grade_init(&s.grade, s.sim);
    hyq_joint_cmd_t_subscription_t *sub_cmd =
        hyq_joint_cmd_t_subscribe(s.lcm, HYQ_CH_CMD, on_cmd, &s);
    hyq_event_t_subscription_t *sub_event =
        hyq_event_t_subscribe(s.lcm, HYQ_CH_EVENT, on_event, &s);
    hyq_ctl_status_t_subscription_t *sub_status =
        hyq_ctl_status_t_subscribe(s.lcm, HYQ_CH_STATUS, on_status, &s);
    hyq_sim_stats_t st;
    hyq_sim_get_stats(s.sim, &st);
    if (!s.opt.quiet) {
        std::fprintf(stderr,
                     "hyq-sim: %s, %s, obstacle %.3f m at x %.3f m, start x %.4f m, seed %llu, "
                     "duration %g s\n",
                     s.opt.lockstep ? "lockstep" : "realtime", s.opt.url.c_str(),
                     s.opt.cfg.obstacle_height_m, s.opt.cfg.obstacle_distance_m, st.start_x_m,
                     static_cast<unsigned long long>(s.opt.cfg.seed), s.opt.duration_s);
    }
    const double wall0 = now_s();
    hyq_sim_get_state(s.sim, &s.state);
    if (!s.opt.bus.empty()) {
        if (run_bus(&s) < 0) {
            return 1;
        }
    } else {
        publish_state(&s);
        if (s.opt.lockstep) {
            run_lockstep(&s);
        } else {
            if (!s.opt.quiet) {
                std::fprintf(stderr, "hyq-sim: realtime: %s\n", s.rt.c_str());
            }
            run_realtime(&s);
        }
    }
    const double wall = now_s() - wall0;
    print_summary(&s, wall);
    std::fflush(stderr);
    if (write_json(&s, wall) != 0) {
        std::fprintf(stderr, "hyq-sim: the result does not fit its JSON buffer\n");
        return 1;
    }
    std::fflush(stdout);
    hyq_sim_destroy(s.sim);
    hyq_joint_cmd_t_unsubscribe(s.lcm, sub_cmd);
    hyq_event_t_unsubscribe(s.lcm, sub_event);
    hyq_ctl_status_t_unsubscribe(s.lcm, sub_status);
    lcm_destroy(s.lcm);
    close(s.sig_fd);
    return 0;
}
