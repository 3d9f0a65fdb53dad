/* hyqctl: the controller binary. Option parsing, real-time setup, one LCM, and the wall-clock
 * wait around the control loop (firmware/app/loop.h: hal_wait -> hal_read -> ctl_step ->
 * hal_write, paced by the robot's or the simulator's state stream; status and events out on
 * LCM, operator gait commands in). Usage and the safety rules: firmware/app/README.md.
 *
 * LCM is unauthenticated, so what comes in from it is limited to gait commands, which ctl checks
 * as a whole (out of range: refused, an event, no change). hyqctl never subscribes to HYQ_CMD,
 * and motion needs an explicit start (hyq-gait start, or --autostart for tests and demos). */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include <lcm/lcm.h>

#include "firmware/app/conf_file.h"
#include "firmware/app/loop.h"
#include "firmware/app/sd_notify.h"
#include "firmware/ctl.h"
#include "hal/hal.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

enum {
    EXIT_USAGE = 2,   /* bad option or config */
    PERIOD_US = 1000, /* control period: 1 kHz */
    RT_PRIORITY = 80, /* SCHED_FIFO priority when permitted (below the kernel's IRQ threads) */
};

/* Set by the signal handler, read by the loop: the signal number, 0 while running. */
static volatile sig_atomic_t stop_signal;

static void on_signal(int sig)
{
    stop_signal = sig;
}

typedef struct {
    const char *hal_url;
    const char *config_path;
    const char *lcm_url; /* NULL: the HAL URL's, else $LCM_DEFAULT_URL or HYQ_LCM_DEFAULT_URL */
    int autostart;
    int print_config;
    int no_rt;
    double duration_s; /* 0: until a signal */
    long long cycles;  /* 0: no limit; else the ticks on a new state to run */
} opts_t;

typedef struct {
    opts_t opt;
    ctl_config_t cfg;
    ctl_t ctl;
    hal_t hal;
    lcm_t *lcm;
    lcm_t *stop_lcm; /* HYQ_STOP alone (loop_attach_stop) */
    loop_t loop;
    int rt_priority; /* SCHED_FIFO priority got, 0: none */
    int mem_locked;  /* mlockall succeeded */
    int cycles_done; /* the run ended at --cycles */
    sdn_t sdn;       /* systemd's READY and WATCHDOG (nothing outside systemd) */
} app_t;

static void usage(FILE *f)
{
    fputs("usage: hyqctl --hal URL [--config FILE] [--lcm URL] [--autostart] [--duration S]\n"
          "              [--cycles N] [--no-rt]\n"
          "       hyqctl [--config FILE] --print-config\n"
          "       hyqctl -h|--help | --version\n"
          "The HyQ controller: the 1 kHz loop between the robot (or hyq-sim) and LCM.\n"
          "  --hal URL        the robot: sim:// (hyq-sim on the default LCM URL)\n"
          "                   | sim://udpm://ADDR:PORT?ttl=0 | sim://memq://\n"
          "                   | socketcan://can0,can1,can2,can3[?imu=can4&...] (one bus per leg)\n"
          "  --config FILE    key = value config (hyqctl --print-config documents every key)\n"
          "  --lcm URL        LCM for status, events and gait commands (also -l, --lcm-url;\n"
          "                   default: the one the HAL URL names, else $LCM_DEFAULT_URL, else\n"
          "                   " HYQ_LCM_DEFAULT_URL ")\n"
          "  --autostart      start the trot at once (tests, demos); else wait for hyq-gait start\n"
          "  --duration S     stop (safe state, exit 0) after S seconds of wall time\n"
          "  --cycles N       stop (safe state, exit 0) after N ticks on a new state (periods\n"
          "                   without one do not count): N ms of the robot's time, so with a\n"
          "                   lockstep robot (hyq-sim --lockstep, the bus with pace=0) a run of\n"
          "                   fixed simulated length however slow the host; with --duration,\n"
          "                   whichever comes first\n"
          "  --no-rt          do not try SCHED_FIFO and mlockall\n"
          "  --print-config   print the configuration (defaults, or FILE applied) and exit\n"
          "  -h, --help       this help, exit 0\n"
          "  --version        the version (git describe at build time), exit 0\n"
          "No new state for safety.stale_timeout_s of the config (0.05 s), with as many empty\n"
          "periods: the stream is lost, the safe state (stop, then start, leaves it).\n"
          "SIGINT or SIGTERM: every valve to its safe state, exit 0. Exit status 2: a bad\n"
          "option, URL or config; 1: the HAL or LCM could not be opened.\n"
          "At exit stderr ends with the counters, and a line of them for scripts:\n"
          "  hyqctl: result stop=SIGTERM|SIGINT|duration|cycles|error safe=1|0\n"
          "  sched_fifo=PRIO|0 mem_locked=0|1 ticks=N stale_ticks=N overruns=N late_wakeups=N\n"
          "  latency_p99_us=N latency_max_us=N\n"
          "  lost_episodes=N gait_accepted=N gait_refused=N gait_malformed=N ... hal=BACKEND\n"
          "  hal.states_read=N hal.states_lost=N ... (every backend's typed counters)\n"
          "  hal.BACKEND.NAME=N ... (the backend's own, as it shows them)\n",
          f);
}

/* Strict number: the whole string, finite. */
static int parse_double(const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (errno != 0 || end == s || *end != '\0' || !isfinite(v)) {
        return -1;
    }
    *out = v;
    return 0;
}

/* Strict count: the whole string, decimal, in [1, 1e12]. */
static int parse_count(const char *s, long long *out)
{
    char *end = NULL;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < 1 || v > 1000000000000LL) {
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_opts(int argc, char **argv, opts_t *o)
{
    static const struct option longopts[] = {
        {"hal", required_argument, NULL, 'H'},
        {"config", required_argument, NULL, 'c'},
        {"lcm", required_argument, NULL, 'l'},
        {"lcm-url", required_argument, NULL, 'l'}, /* LCM's own tools' spelling, and -l */
        {"autostart", no_argument, NULL, 'a'},
        {"duration", required_argument, NULL, 'd'},
        {"cycles", required_argument, NULL, 'C'},
        {"lost-after", required_argument, NULL, 'L'},
        {"print-config", no_argument, NULL, 'p'},
        {"no-rt", no_argument, NULL, 'n'},
        {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0},
    };
    memset(o, 0, sizeof *o);
    int ch;
    opterr = 0; /* our own messages */
    while ((ch = getopt_long(argc, argv, ":hl:", longopts, NULL)) != -1) {
        switch (ch) {
        case 'H': o->hal_url = optarg; break;
        case 'c': o->config_path = optarg; break;
        case 'l': o->lcm_url = optarg; break;
        case 'a': o->autostart = 1; break;
        case 'p': o->print_config = 1; break;
        case 'n': o->no_rt = 1; break;
        case 'h': usage(stdout); exit(0);
        case 'L': /* one setting with one meaning (issue 27): said, not silently ignored */
            fprintf(stderr, "hyqctl: --lost-after is gone: the state stream counts as lost after "
                            "safety.stale_timeout_s of the config (default 0.05 s), the timeout "
                            "of the safe state; set that key instead\n");
            return -1;
        case 'V': printf("hyqctl %s\n", HYQ_VERSION); exit(0);
        case 'd':
            if (parse_double(optarg, &o->duration_s) != 0 || o->duration_s <= 0.0 ||
                o->duration_s > 1e9) {
                fprintf(stderr, "hyqctl: --duration '%s': expected seconds in (0, 1e9]\n", optarg);
                return -1;
            }
            break;
        case 'C':
            if (parse_count(optarg, &o->cycles) != 0) {
                fprintf(stderr, "hyqctl: --cycles '%s': expected a count in [1, 1e12]\n", optarg);
                return -1;
            }
            break;
        case ':': /* ":" first in optstring: a missing value is told apart from a bad option */
            fprintf(stderr, "hyqctl: option '%s' needs a value\n", argv[optind - 1]);
            return -1;
        default:
            if (optopt != 0) { /* an unknown short option: optopt is its letter */
                fprintf(stderr, "hyqctl: unknown option '-%c'\n", optopt);
            } else {
                fprintf(stderr, "hyqctl: unknown option '%s'\n", argv[optind - 1]);
            }
            return -1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "hyqctl: unexpected argument '%s'\n", argv[optind]);
        return -1;
    }
    if (!o->print_config && o->hal_url == NULL) {
        fprintf(stderr, "hyqctl: --hal URL is required (e.g. --hal sim://)\n");
        return -1;
    }
    char why[320];
    if (o->lcm_url != NULL && hyq_lcm_url(o->lcm_url, 0, why, sizeof why) == NULL) {
        fprintf(stderr, "hyqctl: --lcm: %s\n", why);
        return -1;
    }
    return 0;
}

static const char *try_realtime(app_t *a, char *why, size_t n)
{
    const int no_rt = a->opt.no_rt;
    if (no_rt) {
        snprintf(why, n, "--no-rt");
        return "plain loop";
    }
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = RT_PRIORITY;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        snprintf(why, n, "sched_setscheduler(SCHED_FIFO): %s", strerror(errno));
        return "plain loop";
    }
    a->rt_priority = RT_PRIORITY;
    /* Page faults in the loop are the next-worst latency after preemption. */
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(why, n, "SCHED_FIFO %d, but mlockall: %s", RT_PRIORITY, strerror(errno));
        return "real-time loop without locked memory";
    }
    a->mem_locked = 1;
    snprintf(why, n, "SCHED_FIFO %d, memory locked", RT_PRIORITY);
    return "real-time loop";
}

static int64_t mono_us(void *unused)
{
    (void)unused;
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* The wall-clock wait around the loop: until a signal, --duration or --cycles (ticks on a new
 * state: the robot's time, which a lockstep robot advances only as we answer). */
static void run(app_t *a)
{
    const int64_t t_end_us =
        a->opt.duration_s > 0.0 ? mono_us(NULL) + (int64_t)(a->opt.duration_s * 1e6) : INT64_MAX;
    long long ticks = 0;
    while (!stop_signal && mono_us(NULL) < t_end_us) {
        if (a->opt.cycles > 0 && ticks >= a->opt.cycles) {
            a->cycles_done = 1;
            break;
        }
        int rc = loop_cycle(&a->loop);
        ticks += rc == 1;
        sdn_tick(&a->sdn, mono_us(NULL)); /* fed by the loop: a hung loop is killed */
        if (rc < 0 && rc != -EINTR) {
            /* Do not spin (SCHED_FIFO) on a persistent HAL error: pause one period. */
            struct timespec ts = {0, PERIOD_US * 1000L};
            (void)nanosleep(&ts, NULL);
        }
    }
}

static int install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    if (sigemptyset(&sa.sa_mask) != 0 || sigaction(SIGINT, &sa, NULL) != 0 ||
        sigaction(SIGTERM, &sa, NULL) != 0) {
        fprintf(stderr, "hyqctl: sigaction: %s\n", strerror(errno));
        return -1;
    }
    return 0;
}

/* The LCM for status, events and gait commands: --lcm, else the one the HAL URL names
 * (sim://URL: hyq-sim's, so that simulator, controller and lcm-spy share it), else the default.
 * hal: what the HAL URL says about LCM (hal_lcm_url), rc its answer. NULL (a message said why)
 * if the HAL URL is malformed. */
static const char *lcm_url(const app_t *a, const hal_lcm_info_t *hal, int rc)
{
    if (a->opt.lcm_url != NULL) {
        return a->opt.lcm_url; /* checked with the options; a bad --hal: hal_open says so */
    }
    if (rc == -EINVAL && hal->why[0] != '\0') {
        fprintf(stderr, "hyqctl: --hal: %s\n", hal->why); /* the LCM URL's own reason */
        return NULL;
    }
    if (rc == -EINVAL || rc == -ENAMETOOLONG) {
        fprintf(stderr, "hyqctl: --hal '%s': malformed URL (sim://LCM-URL, socketcan://IF,...)\n",
                a->opt.hal_url);
        return NULL;
    }
    char why[320];
    const char *url = hyq_lcm_url(rc == 0 ? hal->url : NULL, 0, why, sizeof why);
    if (url == NULL) {
        fprintf(stderr, "hyqctl: %s\n", why);
    }
    return url;
}

/* Config, ctl, LCM, HAL, loop. 0: run; -1: nothing to run (--print-config done); else the
 * exit status (a message said why). */
/* The loop on the open HAL and LCM, the stop channel, --autostart. 0 or an exit status. */
static int start_loop(app_t *a, const char *url, int same_bus)
{
    char err[160];
    loop_config_t lc = {
        .name = "hyqctl",
        .source = a->opt.hal_url,
        .period_us = PERIOD_US,
        .stale_timeout_us = (int64_t)(a->cfg.jctl.timeout_s * 1e6), /* one timeout, one meaning */
        .echo = !same_bus,
        .drain_lcm = 1, /* the HAL's wait never handles our LCM */
        .rx_time = 1,   /* the HAL's arrival times are on our clock (CLOCK_MONOTONIC) */
        .print_faults = 1,
        .clock_us = mono_us,
    };
    if (loop_init(&a->loop, &lc, &a->ctl, &a->cfg, &a->hal, a->lcm) != 0) {
        fprintf(stderr, "hyqctl: lcm_subscribe(%s) failed\n", HYQ_CH_GAIT_CMD);
        return 1;
    }
    /* A stop on a socket of its own: a flood of gait commands on ours lost it (issue 27). */
    a->stop_lcm = lcm_create(url);
    if (a->stop_lcm == NULL || loop_attach_stop(&a->loop, a->stop_lcm) != 0) {
        fprintf(stderr, "hyqctl: the stop channel %s on %s failed\n", HYQ_CH_STOP, url);
        return 1;
    }
    if (a->opt.autostart) {
        ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
        if (loop_gait_command(&a->loop, &start, err, sizeof err) != 0) {
            fprintf(stderr, "hyqctl: --autostart refused: %s\n", err);
            return 1;
        }
    }
    return 0;
}

static int setup(app_t *a, int argc, char **argv)
{
    if (parse_opts(argc, argv, &a->opt) != 0) {
        fputs("hyqctl: see hyqctl --help\n", stderr);
        return EXIT_USAGE;
    }
    ctl_default_config(&a->cfg);
    if (a->opt.config_path != NULL && conf_file_load("hyqctl", a->opt.config_path, &a->cfg) != 0) {
        return EXIT_USAGE;
    }
    if (a->opt.print_config) {
        return conf_file_print("hyqctl", &a->cfg, stdout) != 0 ? 1 : -1;
    }
    char err[160];
    if (ctl_init(&a->ctl, &a->cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hyqctl: config: %s\n", err);
        return EXIT_USAGE;
    }
    if (sdn_init(&a->sdn, err, sizeof err) != 0) {
        fprintf(stderr, "hyqctl: systemd notification: %s\n", err);
        return EXIT_USAGE;
    }
    if (install_signals() != 0) {
        return 1;
    }
    /* Before any LCM or HAL thread exists: threads inherit the policy (the LCM receive thread
     * the loop waits on must not run below it), and their memory gets locked too. */
    char why[128];
    const char *mode = try_realtime(a, why, sizeof why);
    hal_lcm_info_t hal_lcm;
    int lcm_rc = hal_lcm_url(a->opt.hal_url, &hal_lcm);
    const char *url = lcm_url(a, &hal_lcm, lcm_rc);
    if (url == NULL) {
        return EXIT_USAGE;
    }
    a->lcm = lcm_create(url);
    if (a->lcm == NULL) {
        fprintf(stderr,
                "hyqctl: lcm_create(%s) failed (no multicast route? as root: ip route add "
                "224.0.0.0/4 dev lo)\n",
                url);
        return 1;
    }
    /* The HAL has an LCM of its own even on the same URL: operator input (a flood of gait
     * commands, issue 13) then queues on ours, drained a few per period after the tick, and
     * never delays a state (liblcm drops channels without a handler in the HAL's receive
     * thread). The echo is for a HAL whose traffic is not on our URL (the joint bus). */
    int rc = hal_open(&a->hal, a->opt.hal_url);
    int same_bus = lcm_rc == 0 && hal_lcm.carries_io && strcmp(hal_lcm.url, url) == 0;
    if (rc < 0) {
        fprintf(stderr, "hyqctl: hal_open(%s): %s%s\n", a->opt.hal_url, strerror(-rc),
                rc == -ENOENT ? " (unknown scheme: sim:// or socketcan://)" : "");
        return rc == -EINVAL || rc == -ENOENT ? EXIT_USAGE : 1;
    }
    rc = start_loop(a, url, same_bus);
    if (rc != 0) {
        return rc;
    }
    fprintf(stderr, "hyqctl: %s (%s); hal %s, LCM %s; %s\n", mode, why, a->opt.hal_url, url,
            a->opt.autostart ? "autostart" : "idle until hyq-gait start");
    if (a->sdn.fd >= 0) {
        int r = sdn_send(&a->sdn, "READY=1");
        fprintf(stderr, "hyqctl: systemd: READY%s, watchdog %s\n", r == 0 ? "" : " not sent",
                a->sdn.watchdog_us > 0 ? "fed from the loop" : "off");
    }
    return 0;
}

int main(int argc, char **argv)
{
    /* The app state is large (ctl, the loop's buffers); one allocation at start, none after. */
    app_t *a = calloc(1, sizeof *a);
    if (a == NULL) {
        fprintf(stderr, "hyqctl: calloc: out of memory\n");
        return 1;
    }
    a->sdn.fd = -1; /* before setup, which may stop before sdn_init */
    int status = setup(a, argc, argv);
    int safe = 0; /* the valves commanded safe at the end (hal_safe succeeded) */
    if (status == 0) {
        run(a);
        (void)sdn_send(&a->sdn, "STOPPING=1");
        /* Out of the loop (signal or --duration): valves to their safe state, then say so. */
        if (loop_finish(&a->loop) < 0) {
            fprintf(stderr, "hyqctl: hal_safe failed\n");
        } else {
            safe = 1;
        }
        if (stop_signal) {
            loop_event(&a->loop, CTL_EV_SAFE_STATE, (int32_t)stop_signal, "%s: safe state, exiting",
                       stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
        } else if (a->cycles_done) {
            loop_event(&a->loop, CTL_EV_SAFE_STATE, 0, "--cycles %lld done: safe state, exiting",
                       a->opt.cycles);
        } else {
            loop_event(&a->loop, CTL_EV_SAFE_STATE, 0,
                       "--duration %.3g s reached: safe state, exiting", a->opt.duration_s);
        }
    }
    if (a->loop.gait_sub != NULL) { /* the loop ran, or --autostart was refused */
        loop_print_counters(&a->loop, stderr);
        fprintf(stderr, "hyqctl: result stop=%s safe=%d sched_fifo=%d mem_locked=%d",
                status != 0             ? "error"
                : !stop_signal          ? (a->cycles_done ? "cycles" : "duration")
                : stop_signal == SIGINT ? "SIGINT"
                                        : "SIGTERM",
                safe, a->rt_priority, a->mem_locked);
        loop_print_counters_kv(&a->loop, stderr);
        fputc('\n', stderr);
        loop_close(&a->loop);
    }
    hal_close(&a->hal); /* safe state once more, then the backend's resources */
    if (a->stop_lcm != NULL) {
        lcm_destroy(a->stop_lcm);
    }
    if (a->lcm != NULL) {
        lcm_destroy(a->lcm); /* after the HAL: a backend may run on it */
    }
    sdn_close(&a->sdn);
    free(a);
    return status < 0 ? 0 : status; /* -1: --print-config done */
}
