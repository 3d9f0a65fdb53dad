/* hyq-sim: the simulation rig as an LCM server (sim_rig/README.md).
 * Publishes hyq_robot_state_t on HYQ_STATE every control period and ground truth on
 * HYQ_SIM_TRUTH, takes hyq_joint_cmd_t on HYQ_CMD, counts reflex starts on HYQ_EVENT.
 * With --duration it exits after that much simulated time and prints the grading JSON as the
 * last line of stdout. */
#include <getopt.h>
#include <signal.h>
#include <sys/select.h>
#include <sys/random.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/lcm.h>

#include "hal/valve_emu/valve_emu.h"
#include "hyq_event_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"
#include "lcm_types/hyq_msg.h"
#include "sim_rig/grade.h"
#include "sim_rig/sim.h"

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
};

double now_s()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void usage(FILE *f)
{
    std::fprintf(
        f, "usage: hyq-sim [options]\n"
           "HyQ simulated in ODE, served over LCM (HYQ_STATE out, HYQ_CMD in) or, with --bus,\n"
           "as the valve boards on SocketCAN. Options (all optional):\n"
           "  --lcm URL                LCM URL (default $LCM_DEFAULT_URL, else\n"
           "                           " HYQ_LCM_DEFAULT_URL ")\n"
           "  --bus URL                pose as the 12 valve boards (and the IMU with ?imu=IF)\n"
           "                           on SocketCAN, URL socketcan://IF[,IF...][?imu=IF], the\n"
           "                           controller's HAL URL; steps on each SYNC (lockstep)\n"
           "  --lockstep               step when the command answering the last state arrives "
           "(default)\n"
           "  --realtime               pace to the wall clock, use the latest command\n"
           "  --duration S             stop after S simulated seconds, print the JSON result\n"
           "  --obstacle-height M      platform height (0 = flat, default 0)\n"
           "  --obstacle-distance M    world x of the platform's front face (default 1.0)\n"
           "  --obstacle-width M       platform width (default 2.0)\n"
           "  --obstacle-length M      platform length (default 5.0)\n"
           "  --friction MU            friction coefficient (default 0.8)\n"
           "  --seed N                 noise seed; also a random start offset in [0, span)\n"
           "  --start-x M              trunk start x (default 0; disables the seeded offset)\n"
           "  --start-x-span M         span of the seeded start offset (default 0.05, one step)\n"
           "  --drop M                 start M above the standing height (default 0)\n"
           "  --noise-q RAD            joint position noise sd (default 1e-4)\n"
           "  --noise-qd RAD_S         joint velocity noise sd (default 5e-3)\n"
           "  --noise-tau NM           joint torque noise sd (default 0.5)\n"
           "  --noise-imu-angle RAD    orientation noise sd (default 1e-3)\n"
           "  --noise-gyro RAD_S       angular rate noise sd (default 5e-3)\n"
           "  --noise-acc M_S2         acceleration noise sd (default 0.05)\n"
           "  --no-noise               all noise 0\n"
           "  --contact-stiffness N_M  contact spring (default 5e5)\n"
           "  --contact-damping N_S_M  contact damper (default 2e3)\n"
           "  --valve-tau S            valve torque lag time constant (default 0.005)\n"
           "  --safe-damping NM_S_RAD  safe-mode damping (default 50)\n"
           "  --substeps N             physics steps per control period (default 1)\n"
           "  --period S               control period (default 0.001)\n"
           "  --cmd-timeout S          lockstep: wall time without an answer before the joints\n"
           "                           go safe (default 1.0); realtime: simulated time since the\n"
           "                           state the latest command answers (default 0.02)\n"
           "  --wait-first S           wall time to wait for the first command before the "
           "clock\n"
           "                           starts (default 0 = forever; realtime too: the robot "
           "does not\n"
           "                           sag unpowered while its controller starts)\n"
           "  --truth-every N          publish ground truth every N periods (default 1)\n"
           "  --drop-cmd SEQ           fault injection: lose the (first) command answering state\n"
           "                           SEQ, as a lost datagram would (lockstep then resends)\n"
           "  --quiet                  no progress messages on stderr\n"
           "  -h, --help               this help, exit 0\n"
           "  --version                the version (git describe at build time), exit 0\n");
}

[[noreturn]] void bad_option(const char *opt, const char *why)
{
    std::fprintf(stderr, "hyq-sim: bad option --%s: %s\n", opt, why);
    std::exit(2);
}

double parse_double(const char *opt, const char *arg)
{
    char *end = nullptr;
    errno = 0;
    const double v = std::strtod(arg, &end);
    if (errno != 0 || end == arg || *end != '\0' || !std::isfinite(v)) {
        bad_option(opt, "not a finite number");
    }
    return v;
}

long long parse_int(const char *opt, const char *arg, long long lo, long long hi)
{
    char *end = nullptr;
    errno = 0;
    const long long v = std::strtoll(arg, &end, 10);
    if (errno != 0 || end == arg || *end != '\0' || v < lo || v > hi) {
        bad_option(opt, "not an integer in range");
    }
    return v;
}

options parse_options(int argc, char **argv)
{
    options o;
    hyq_sim_config_default(&o.cfg);
    enum {
        O_LCM = 256,
        O_BUS,
        O_LOCKSTEP,
        O_REALTIME,
        O_DURATION,
        O_OH,
        O_OD,
        O_OW,
        O_OL,
        O_MU,
        O_SEED,
        O_X,
        O_XSPAN,
        O_DROP,
        O_NQ,
        O_NQD,
        O_NTAU,
        O_NANG,
        O_NGYRO,
        O_NACC,
        O_NONOISE,
        O_KC,
        O_DC,
        O_VTAU,
        O_SAFE,
        O_SUB,
        O_PERIOD,
        O_TIMEOUT,
        O_WAIT,
        O_TRUTH,
        O_DROPCMD,
        O_QUIET,
        O_HELP,
        O_VERSION
    };
    static const option longopts[] = {
        {"lcm", required_argument, nullptr, O_LCM},
        {"bus", required_argument, nullptr, O_BUS},
        {"lockstep", no_argument, nullptr, O_LOCKSTEP},
        {"realtime", no_argument, nullptr, O_REALTIME},
        {"duration", required_argument, nullptr, O_DURATION},
        {"obstacle-height", required_argument, nullptr, O_OH},
        {"obstacle-distance", required_argument, nullptr, O_OD},
        {"obstacle-width", required_argument, nullptr, O_OW},
        {"obstacle-length", required_argument, nullptr, O_OL},
        {"friction", required_argument, nullptr, O_MU},
        {"seed", required_argument, nullptr, O_SEED},
        {"start-x", required_argument, nullptr, O_X},
        {"start-x-span", required_argument, nullptr, O_XSPAN},
        {"drop", required_argument, nullptr, O_DROP},
        {"noise-q", required_argument, nullptr, O_NQ},
        {"noise-qd", required_argument, nullptr, O_NQD},
        {"noise-tau", required_argument, nullptr, O_NTAU},
        {"noise-imu-angle", required_argument, nullptr, O_NANG},
        {"noise-gyro", required_argument, nullptr, O_NGYRO},
        {"noise-acc", required_argument, nullptr, O_NACC},
        {"no-noise", no_argument, nullptr, O_NONOISE},
        {"contact-stiffness", required_argument, nullptr, O_KC},
        {"contact-damping", required_argument, nullptr, O_DC},
        {"valve-tau", required_argument, nullptr, O_VTAU},
        {"safe-damping", required_argument, nullptr, O_SAFE},
        {"substeps", required_argument, nullptr, O_SUB},
        {"period", required_argument, nullptr, O_PERIOD},
        {"cmd-timeout", required_argument, nullptr, O_TIMEOUT},
        {"wait-first", required_argument, nullptr, O_WAIT},
        {"drop-cmd", required_argument, nullptr, O_DROPCMD},
        {"truth-every", required_argument, nullptr, O_TRUTH},
        {"quiet", no_argument, nullptr, O_QUIET},
        {"help", no_argument, nullptr, O_HELP},
        {"version", no_argument, nullptr, O_VERSION},
        {nullptr, 0, nullptr, 0},
    };
    hyq_sim_config_t &c = o.cfg;
    opterr = 0;
    int idx = 0;
    for (;;) {
        idx = -1;
        const int ch = getopt_long(argc, argv, "h", longopts, &idx);
        if (ch == -1) {
            break;
        }
        const char *name = idx >= 0 ? longopts[idx].name : "?";
        const char *a = optarg;
        switch (ch) {
        case O_LCM: o.url = a; break;
        case O_BUS: o.bus = a; break;
        case O_LOCKSTEP: o.lockstep = true; break;
        case O_REALTIME: o.lockstep = false; break;
        case O_DURATION:
            o.duration_s = parse_double(name, a);
            if (o.duration_s < 0.0) {
                bad_option(name, "must be >= 0");
            }
            break;
        case O_OH: c.obstacle_height_m = parse_double(name, a); break;
        case O_OD: c.obstacle_distance_m = parse_double(name, a); break;
        case O_OW: c.obstacle_width_m = parse_double(name, a); break;
        case O_OL: c.obstacle_length_m = parse_double(name, a); break;
        case O_MU: c.friction_mu = parse_double(name, a); break;
        case O_SEED:
            c.seed = static_cast<uint64_t>(parse_int(name, a, 0, INT64_MAX));
            o.seed_given = true;
            break;
        case O_X:
            c.start_x_m = parse_double(name, a);
            o.start_x_given = true;
            break;
        case O_XSPAN: o.start_x_span_m = parse_double(name, a); break;
        case O_DROP: c.start_drop_m = parse_double(name, a); break;
        case O_NQ: c.noise_q_rad = parse_double(name, a); break;
        case O_NQD: c.noise_qd_rad_s = parse_double(name, a); break;
        case O_NTAU: c.noise_tau_nm = parse_double(name, a); break;
        case O_NANG: c.noise_imu_angle_rad = parse_double(name, a); break;
        case O_NGYRO: c.noise_gyro_rad_s = parse_double(name, a); break;
        case O_NACC: c.noise_acc_m_s2 = parse_double(name, a); break;
        case O_NONOISE:
            c.noise_q_rad = c.noise_qd_rad_s = c.noise_tau_nm = 0.0;
            c.noise_imu_angle_rad = c.noise_gyro_rad_s = c.noise_acc_m_s2 = 0.0;
            break;
        case O_KC: c.contact_stiffness_n_m = parse_double(name, a); break;
        case O_DC: c.contact_damping_n_s_m = parse_double(name, a); break;
        case O_VTAU: c.valve_time_constant_s = parse_double(name, a); break;
        case O_SAFE: c.safe_damping_nm_s_rad = parse_double(name, a); break;
        case O_SUB: c.physics_substeps = static_cast<int>(parse_int(name, a, 1, 100)); break;
        case O_PERIOD: c.control_period_s = parse_double(name, a); break;
        case O_TIMEOUT:
            o.cmd_timeout_s = parse_double(name, a);
            if (o.cmd_timeout_s <= 0.0) {
                bad_option(name, "must be > 0");
            }
            break;
        case O_WAIT:
            o.wait_first_s = parse_double(name, a);
            if (o.wait_first_s < 0.0) {
                bad_option(name, "must be >= 0");
            }
            break;
        case O_TRUTH: o.truth_every = static_cast<int>(parse_int(name, a, 1, 1000000)); break;
        case O_DROPCMD: o.drop_cmd_seq = parse_int(name, a, 0, INT64_MAX); break;
        case O_QUIET: o.quiet = true; break;
        case 'h':
        case O_HELP: usage(stdout); std::exit(0);
        case O_VERSION: std::printf("hyq-sim %s\n", HYQ_VERSION); std::exit(0);
        default: {
            const char *bad = optind > 0 && optind <= argc ? argv[optind - 1] : "?";
            std::fprintf(stderr, "hyq-sim: bad option %s (unknown or missing its value)\n", bad);
            usage(stderr);
            std::exit(2);
        }
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "hyq-sim: bad argument %s (no positional arguments)\n", argv[optind]);
        std::exit(2);
    }
    if (o.start_x_span_m < 0.0) {
        bad_option("start-x-span", "must be >= 0");
    }
    /* The seeded start offset varies the phase at which the feet meet the step. */
    c.start_x_jitter_m = (o.seed_given && !o.start_x_given) ? o.start_x_span_m : 0.0;
    if (o.cmd_timeout_s < 0.0) {
        o.cmd_timeout_s = o.lockstep ? 1.0 : 0.02;
    }
    char msg[160];
    if (hyq_sim_config_check(&c, msg, sizeof msg) != 0) {
        /* The check names the config field; say which option sets it. */
        static const char *const field_option[][2] = {
            {"control_period_s", "period"},
            {"physics_substeps", "substeps"},
            {"obstacle_height_m", "obstacle-height"},
            {"obstacle_distance_m", "obstacle-distance"},
            {"obstacle_width_m", "obstacle-width"},
            {"obstacle_length_m", "obstacle-length"},
            {"friction_mu", "friction"},
            {"contact_stiffness_n_m", "contact-stiffness"},
            {"contact_damping_n_s_m", "contact-damping"},
            {"valve_time_constant_s", "valve-tau"},
            {"safe_damping_nm_s_rad", "safe-damping"},
            {"start_x_m", "start-x"},
            {"start_x_jitter_m", "start-x-span"},
            {"start_drop_m", "drop"},
            {"noise_q_rad", "noise-q"},
            {"noise_qd_rad_s", "noise-qd"},
            {"noise_tau_nm", "noise-tau"},
            {"noise_imu_angle_rad", "noise-imu-angle"},
            {"noise_gyro_rad_s", "noise-gyro"},
            {"noise_acc_m_s2", "noise-acc"},
        };
        const char *opt_name = "?";
        for (const auto &fo : field_option) {
            const size_t n = std::strlen(fo[0]);
            if (std::strncmp(msg, fo[0], n) == 0 && msg[n] == ' ') {
                opt_name = fo[1];
            }
        }
        bad_option(opt_name, msg);
    }
    return o;
}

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
    int reflex_triggers = 0;
    int64_t cmds_received = 0;
    int64_t cmds_lost = 0;       /* seq gaps between the commands taken */
    int64_t cmds_old = 0;        /* answering an older state than the command in use: ignored */
    int64_t cmds_stale = 0;      /* periods stepped without a fresh command (joints safe) */
    int64_t cmds_dropped = 0;    /* --drop-cmd */
    bool was_fresh = false;      /* realtime: the last step had a fresh command */
    int64_t safe_episodes = 0;   /* realtime: times the valves went safe for want of commands */
    double max_safe_lag_s = 0.0; /* ... that long (simulated) after the answered state */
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
    if (m->kind == HYQ_EVENT_T_KIND_REFLEX_START) {
        ++static_cast<server *>(user)->reflex_triggers;
    }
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

/* --bus: the valve-board emulator (hal/valve_emu/valve_emu.h) drives the loop. On each SYNC it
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

} // namespace

int main(int argc, char **argv)
{
    server s;
    s.opt = parse_options(argc, argv);

    /* Signals arrive through a file descriptor, so the loop can stop cleanly and still print
     * the result. */
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigprocmask(SIG_BLOCK, &mask, nullptr);
    s.sig_fd = signalfd(-1, &mask, SFD_CLOEXEC);
    if (s.sig_fd < 0) {
        std::perror("hyq-sim: signalfd");
        return 1;
    }
    char why[320];
    const char *url = hyq_lcm_url(s.opt.url.c_str(), 0, why, sizeof why);
    if (!url) {
        std::fprintf(stderr, "hyq-sim: %s\n", why);
        return 2;
    }
    s.opt.url = url;
    /* A stream id of its own: the controller's HAL tells a restart (or a second simulator)
     * from a stream gone back in time. Not from the seed: two runs of one seed are two. */
    if (getrandom(&s.stream_id, sizeof s.stream_id, 0) != sizeof s.stream_id) {
        timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        s.stream_id = static_cast<int64_t>(ts.tv_nsec) ^ (static_cast<int64_t>(getpid()) << 32);
    }
    s.lcm = lcm_create(url);
    if (!s.lcm) {
        std::fprintf(stderr, "hyq-sim: cannot create LCM for %s\n", s.opt.url.c_str());
        return 1;
    }
    s.sim = hyq_sim_create(&s.opt.cfg);
    if (!s.sim) {
        std::fprintf(stderr, "hyq-sim: cannot create the simulation\n");
        return 1;
    }
    hyq_grade_init(&s.grade, s.sim);
    hyq_joint_cmd_t_subscription_t *sub_cmd =
        hyq_joint_cmd_t_subscribe(s.lcm, HYQ_CH_CMD, on_cmd, &s);
    hyq_event_t_subscription_t *sub_event =
        hyq_event_t_subscribe(s.lcm, HYQ_CH_EVENT, on_event, &s);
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
            run_realtime(&s);
        }
    }
    const double wall = now_s() - wall0;
    hyq_sim_get_stats(s.sim, &st);
    if (!s.opt.quiet) {
        std::fprintf(stderr,
                     "hyq-sim: %.3f s simulated in %.3f s wall, %lld commands (%lld lost, %lld "
                     "late ignored, %lld dropped on purpose), %lld periods without a fresh one, "
                     "%lld joint commands refused; valves safe %lld times, at most %.1f ms of "
                     "simulated time after the last answered state\n",
                     st.sim_time_s, wall, static_cast<long long>(s.cmds_received),
                     static_cast<long long>(s.cmds_lost), static_cast<long long>(s.cmds_old),
                     static_cast<long long>(s.cmds_dropped), static_cast<long long>(s.cmds_stale),
                     static_cast<long long>(st.refused_joint_cmds),
                     static_cast<long long>(s.safe_episodes), s.max_safe_lag_s * 1e3);
    }
    std::fflush(stderr);
    hyq_grade_write_json(&s.grade, s.reflex_triggers, wall, stdout);
    std::fflush(stdout);
    hyq_sim_destroy(s.sim);
    hyq_joint_cmd_t_unsubscribe(s.lcm, sub_cmd);
    hyq_event_t_unsubscribe(s.lcm, sub_event);
    lcm_destroy(s.lcm);
    close(s.sig_fd);
    return 0;
}
