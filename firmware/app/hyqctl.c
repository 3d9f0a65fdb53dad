/* hyqctl: the controller binary. The 1 kHz loop hal_wait -> hal_read -> ctl_step -> hal_write,
 * paced by the robot's (or the simulator's) state stream; status and events out on LCM, operator
 * gait commands in from LCM. Usage and the safety rules: firmware/app/README.md.
 *
 * LCM is unauthenticated, so what comes in from it is limited to gait commands, which ctl checks
 * as a whole (out of range: refused, an event, no change). hyqctl never subscribes to HYQ_CMD,
 * and motion needs an explicit start (hyq-gait start, or --autostart for tests and demos).
 * Single-threaded: the LCM handlers run inside hal_wait (sim backend sharing the LCM) or in the
 * loop's own lcm_handle_timeout(0) calls, never concurrently with ctl_step. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include <lcm/lcm.h>

#include "firmware/app/ctl_msg.h"
#include "firmware/ctl.h"
#include "hal/hal.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_msg.h"

enum {
    EXIT_USAGE = 2,     /* bad option or config */
    PERIOD_US = 1000,   /* control period: 1 kHz */
    RT_PRIORITY = 80,   /* SCHED_FIFO priority when permitted (below the kernel's IRQ threads) */
    LCM_DRAIN_MAX = 32, /* own-LCM messages handled per period, so a flood cannot stall the loop */
    ENC_BUF = 2048, /* encoded messages: status 612 B, state 396 B, command 524 B, event 154 B */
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
    const char *lcm_url; /* NULL: the sim backend's LCM, else HYQ_LCM_DEFAULT_URL */
    int autostart;
    int print_config;
    int no_rt;
    double duration_s; /* 0: until a signal */
} opts_t;

/* Non-fatal events, printed at exit. */
typedef struct {
    int64_t ticks;
    int64_t stale_ticks;      /* ticks on the last state because the stream was lost */
    int64_t lost_episodes;    /* times the state stream stopped for longer than the timeout */
    int64_t overruns;         /* ticks whose command went out more than a period after the state */
    int64_t hal_read_errors;  /* hal_read failed after hal_wait said a state was there */
    int64_t hal_wait_errors;  /* hal_wait failed */
    int64_t hal_write_errors; /* hal_write failed (a safe command was tried instead) */
    int64_t gait_cmds;        /* gait commands accepted by ctl */
    int64_t gait_refused;     /* gait commands refused by ctl (an event says why) */
    int64_t gait_malformed;   /* HYQ_GAIT_CMD messages that did not decode exactly */
    int64_t events_dropped;   /* ctl events beyond CTL_MAX_EVENTS in one tick */
    int64_t publish_errors;   /* lcm_publish or encode failed */
    int64_t lcm_errors;       /* lcm_handle_timeout failed on hyqctl's own LCM */
} app_counters_t;

typedef struct {
    opts_t opt;
    hal_t hal;
    lcm_t *lcm;
    int own_lcm; /* 1: the loop drains the LCM (the HAL's hal_wait does not) */
    int echo;    /* 1: publish HYQ_STATE / HYQ_CMD for lcm-spy (HAL is not the sim on this LCM) */
    lcm_subscription_t *gait_sub;
    ctl_t ctl;
    hyq_state_t last_state;
    int have_state;
    int lost;
    int64_t last_state_mono_us; /* when the last new state arrived */
    int64_t last_tick_mono_us;
    int64_t last_malformed; /* sim backend counters already reported */
    hyq_cmd_t cmd;
    ctl_status_t status;
    ctl_events_t events;
    hyq_ctl_status_t status_msg;
    hyq_event_t event_msg;
    hyq_robot_state_t state_msg;
    hyq_joint_cmd_t cmd_msg;
    uint8_t enc[ENC_BUF];
    app_counters_t n;
} app_t;

static int64_t mono_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void usage(FILE *f)
{
    fputs("usage: hyqctl --hal URL [--config FILE] [--lcm URL] [--autostart] [--duration S]\n"
          "              [--no-rt]\n"
          "       hyqctl [--config FILE] --print-config\n"
          "  --hal URL        sim:// | sim://udpm://ADDR:PORT?ttl=0 | sim://memq://\n"
          "                   | socketcan://can0,can1,can2,can3\n"
          "  --config FILE    key = value config (hyqctl --print-config documents every key)\n"
          "  --lcm URL        LCM for status, events and gait commands (default: the sim\n"
          "                   backend's LCM, else " HYQ_LCM_DEFAULT_URL ")\n"
          "  --autostart      start the trot at once (tests, demos); else wait for hyq-gait start\n"
          "  --duration S     stop (safe state, exit 0) after S seconds of wall time\n"
          "  --no-rt          do not try SCHED_FIFO and mlockall\n"
          "  --print-config   print the configuration (defaults, or FILE applied) and exit\n",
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

static int parse_opts(int argc, char **argv, opts_t *o)
{
    static const struct option longopts[] = {
        {"hal", required_argument, NULL, 'H'},
        {"config", required_argument, NULL, 'c'},
        {"lcm", required_argument, NULL, 'l'},
        {"autostart", no_argument, NULL, 'a'},
        {"duration", required_argument, NULL, 'd'},
        {"print-config", no_argument, NULL, 'p'},
        {"no-rt", no_argument, NULL, 'n'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    memset(o, 0, sizeof *o);
    int ch;
    opterr = 0; /* our own messages */
    while ((ch = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
        switch (ch) {
        case 'H': o->hal_url = optarg; break;
        case 'c': o->config_path = optarg; break;
        case 'l': o->lcm_url = optarg; break;
        case 'a': o->autostart = 1; break;
        case 'p': o->print_config = 1; break;
        case 'n': o->no_rt = 1; break;
        case 'h': usage(stdout); exit(0);
        case 'd':
            if (parse_double(optarg, &o->duration_s) != 0 || o->duration_s <= 0.0 ||
                o->duration_s > 1e9) {
                fprintf(stderr, "hyqctl: --duration '%s': expected seconds in (0, 1e9]\n", optarg);
                return -1;
            }
            break;
        default:
            if (optopt != 0) {
                fprintf(stderr, "hyqctl: option '%s' needs a value\n", argv[optind - 1]);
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
    if (o->lcm_url != NULL && strstr(o->lcm_url, "://") == NULL) {
        fprintf(stderr, "hyqctl: --lcm '%s': not an LCM URL (udpm://..., memq://)\n", o->lcm_url);
        return -1;
    }
    return 0;
}

/* Loads FILE on top of the defaults. 0, or -1 with the reason (file, line, key) on stderr. */
static int load_config(const char *path, ctl_config_t *cfg)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "hyqctl: fopen(%s): %s\n", path, strerror(errno));
        return -1;
    }
    size_t cap = 64 * 1024, len = 0;
    char *text = malloc(cap);
    if (text == NULL) {
        fprintf(stderr, "hyqctl: malloc: out of memory\n");
        fclose(f);
        return -1;
    }
    len = fread(text, 1, cap - 1, f);
    int bad = ferror(f);
    int more = !bad && fgetc(f) != EOF;
    if (fclose(f) != 0) {
        bad = 1;
    }
    if (bad || more) {
        fprintf(stderr, "hyqctl: %s: %s\n", path, bad ? "fread failed" : "larger than 64 KiB");
        free(text);
        return -1;
    }
    text[len] = '\0';
    if (memchr(text, '\0', len) != NULL) {
        fprintf(stderr, "hyqctl: %s: not a text file (NUL byte)\n", path);
        free(text);
        return -1;
    }
    char err[160];
    int rc = ctl_config_parse(cfg, text, err, sizeof err);
    free(text);
    if (rc != 0) {
        fprintf(stderr, "hyqctl: %s: %s\n", path, err);
        return -1;
    }
    return 0;
}

static int print_config(const ctl_config_t *cfg)
{
    int need = ctl_config_format(cfg, NULL, 0);
    char *buf = malloc((size_t)need + 1);
    if (buf == NULL) {
        fprintf(stderr, "hyqctl: malloc: out of memory\n");
        return 1;
    }
    ctl_config_format(cfg, buf, (size_t)need + 1);
    int rc = fputs(buf, stdout) == EOF || fflush(stdout) != 0;
    if (rc) {
        fprintf(stderr, "hyqctl: writing the config to stdout failed\n");
    }
    free(buf);
    return rc;
}

/* ---- LCM out ----------------------------------------------------------------------------- */

static void publish_event(app_t *a, const ctl_event_t *e)
{
    hyq_event_t *m = &a->event_msg;
    ctl_msg_from_event(e, m);
    size_t tl = strnlen(e->text, sizeof e->text);
    int len = hyq_event_t_encode(a->enc, 0, (int)sizeof a->enc, m);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_EVENT, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
    /* The 1 kHz loop prints nothing while the robot moves (a blocked terminal would stall a
     * SCHED_FIFO loop): only a fault or the safe state, after which the valves only damp, go to
     * the terminal too; everything else is on LCM (lcm-spy, hyq-gait --wait). */
    if (e->kind == CTL_EV_FAULT || e->kind == CTL_EV_SAFE_STATE) {
        fprintf(stderr, "hyqctl: event %d: %.*s\n", e->kind, (int)tl, e->text);
    }
}

/* An event of hyqctl's own (not from ctl): stream lost/back, signals, start. */
__attribute__((format(printf, 4, 5))) static void app_event(app_t *a, int kind, int32_t code,
                                                            const char *fmt, ...)
{
    ctl_event_t e;
    memset(&e, 0, sizeof e);
    e.t_us = a->last_state.t_us;
    e.kind = kind;
    e.leg = -1;
    e.joint = -1;
    e.code = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e.text, sizeof e.text, fmt, ap);
    va_end(ap);
    publish_event(a, &e);
}

static void publish_status(app_t *a)
{
    const ctl_status_t *s = &a->status;
    hyq_ctl_status_t *m = &a->status_msg;
    ctl_msg_from_status(s, m);
    int len = hyq_ctl_status_t_encode(a->enc, 0, (int)sizeof a->enc, m);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_STATUS, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
}

/* For lcm-spy on the CAN backend: what the controller saw and sent. */
static void echo_state_cmd(app_t *a, const hyq_state_t *s, const hyq_cmd_t *c)
{
    hyq_robot_state_t *sm = &a->state_msg;
    hyq_msg_from_state(s, sm);
    int len = hyq_robot_state_t_encode(a->enc, 0, (int)sizeof a->enc, sm);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_STATE, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
    hyq_joint_cmd_t *cm = &a->cmd_msg;
    hyq_msg_from_cmd(c, s->t_us, cm);
    len = hyq_joint_cmd_t_encode(a->enc, 0, (int)sizeof a->enc, cm);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_CMD, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
}

/* ---- LCM in: operator gait commands ------------------------------------------------------ */

static void on_gait_cmd(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    app_t *a = user;
    hyq_gait_cmd_t m;
    int len = rbuf->data_size > INT32_MAX ? -1 : (int)rbuf->data_size;
    if (len < 0 || hyq_gait_cmd_t_decode(rbuf->data, 0, len, &m) != len) {
        a->n.gait_malformed++;
        return;
    }
    ctl_gait_cmd_t c;
    ctl_msg_to_gait_cmd(&m, &c);
    char err[CTL_EVENT_TEXT];
    /* ctl validates and queues the GAIT_CHANGED or CMD_REFUSED event for the next tick. */
    if (ctl_gait_command(&a->ctl, &c, err, sizeof err) == 0) {
        a->n.gait_cmds++;
    } else {
        a->n.gait_refused++;
    }
}

/* ---- the loop ---------------------------------------------------------------------------- */

static const char *try_realtime(int no_rt, char *why, size_t n)
{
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
    /* Page faults in the loop are the next-worst latency after preemption. */
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(why, n, "SCHED_FIFO %d, but mlockall: %s", RT_PRIORITY, strerror(errno));
        return "real-time loop without locked memory";
    }
    snprintf(why, n, "SCHED_FIFO %d, memory locked", RT_PRIORITY);
    return "real-time loop";
}

/* One controller tick on state s; writes the command and publishes status and events. */
static void tick(app_t *a, const hyq_state_t *s, double dt_s, int64_t t_state_mono_us)
{
    int64_t t0 = mono_us();
    ctl_step(&a->ctl, s, &a->cmd, &a->status, &a->events, dt_s);
    int64_t t1 = mono_us();
    if (hal_write(&a->hal, &a->cmd) < 0) {
        a->n.hal_write_errors++;
        (void)hal_safe(&a->hal); /* the valves' own safe state is the next best */
    }
    a->n.ticks++;
    a->last_tick_mono_us = mono_us();
    if (a->last_tick_mono_us - t_state_mono_us > PERIOD_US) {
        a->n.overruns++;
    }
    a->status.overruns = (int32_t)(a->n.overruns > INT32_MAX ? INT32_MAX : a->n.overruns);
    a->status.step_time_us = (double)(t1 - t0);
    publish_status(a);
    for (int i = 0; i < a->events.n && i < CTL_MAX_EVENTS; i++) {
        publish_event(a, &a->events.ev[i]);
    }
    a->n.events_dropped += a->events.dropped;
    if (a->echo) {
        echo_state_cmd(a, s, &a->cmd);
    }
}

/* The backend's own events (lost node, bus-off, dropped input): on HYQ_EVENT like ctl's. */
static void report_backend(app_t *a)
{
    hal_event_t ev[8];
    int n = hal_events(&a->hal, ev, 8);
    for (int i = 0; i < n; i++) {
        ctl_event_t e;
        memset(&e, 0, sizeof e);
        e.t_us = ev[i].t_us;
        e.kind = ev[i].kind;
        e.leg = ev[i].leg;
        e.joint = ev[i].joint;
        e.code = ev[i].code;
        memcpy(e.text, ev[i].text, sizeof e.text);
        publish_event(a, &e);
    }
}

static void run(app_t *a)
{
    const int64_t stale_us = (int64_t)(a->ctl.cfg.stale_timeout_s * 1e6);
    const int64_t t_start_us = mono_us();
    int64_t t_end_us =
        a->opt.duration_s > 0.0 ? t_start_us + (int64_t)(a->opt.duration_s * 1e6) : INT64_MAX;
    int waiting_said = 0;
    /* Lost = no state for stale_us of wall time AND that many periods of empty waits: a stall
     * of the whole machine (seen here: 100 ms VM pauses) passes the first test alone, and the
     * state that came in meanwhile is then read at the next wait, not taken for a lost stream. */
    int64_t empty_waits = 0;
    while (!stop_signal && mono_us() < t_end_us) {
        int rc = hal_wait(&a->hal, PERIOD_US);
        int64_t now_us = mono_us();
        if (rc > 0) {
            hyq_state_t s;
            if (hal_read(&a->hal, &s) != 0) {
                a->n.hal_read_errors++;
                continue;
            }
            /* dt from the state's clock: simulated time in simulation, so lockstep runs are
             * deterministic; the first tick, or a clock jump, gets the nominal period. */
            double dt_s = a->have_state ? (double)(s.t_us - a->last_state.t_us) * 1e-6 : 0.0;
            if (!(dt_s > 0.0 && dt_s < 0.5)) {
                dt_s = PERIOD_US * 1e-6;
            }
            if (a->lost) {
                a->lost = 0;
                app_event(a, CTL_EV_INFO, 0, "state stream back after %.1f ms",
                          (double)(now_us - a->last_state_mono_us) * 1e-3);
            }
            a->last_state = s;
            a->have_state = 1;
            empty_waits = 0;
            a->last_state_mono_us = now_us;
            tick(a, &s, dt_s, now_us);
            report_backend(a);
        } else {
            if (rc < 0 && rc != -EINTR) {
                a->n.hal_wait_errors++;
                /* Do not spin (SCHED_FIFO) on a persistent error: sleep one period. */
                struct timespec ts = {0, PERIOD_US * 1000L};
                (void)nanosleep(&ts, NULL);
            }
            empty_waits++;
            if (!a->have_state) {
                if (!waiting_said && now_us - t_start_us > 1000000) {
                    fprintf(stderr, "hyqctl: no state from %s yet; waiting\n", a->opt.hal_url);
                    waiting_said = 1;
                }
            } else if (now_us - a->last_state_mono_us > stale_us &&
                       empty_waits * PERIOD_US >= stale_us) {
                if (!a->lost) {
                    a->lost = 1;
                    a->n.lost_episodes++;
                    app_event(a, CTL_EV_FAULT, 0, "state stream lost: no state for %.1f ms",
                              (double)(now_us - a->last_state_mono_us) * 1e-3);
                }
                /* Tick on the last state: ctl sees the same seq again, counts it stale and
                 * answers with the safe command, which goes out every period it can. */
                double dt_s = (double)(now_us - a->last_tick_mono_us) * 1e-6;
                dt_s = dt_s > 0.5 ? 0.5 : dt_s;
                a->n.stale_ticks++;
                tick(a, &a->last_state, dt_s, now_us);
            }
        }
        if (a->own_lcm) {
            for (int i = 0; i < LCM_DRAIN_MAX; i++) {
                int h = lcm_handle_timeout(a->lcm, 0);
                if (h < 0) {
                    a->n.lcm_errors++;
                }
                if (h <= 0) {
                    break;
                }
            }
        }
    }
}

static void print_counters(const app_t *a)
{
    const app_counters_t *n = &a->n;
    fprintf(stderr,
            "hyqctl: %lld ticks (%lld stale), %lld overruns, %lld lost-stream episodes; gait "
            "commands %lld accepted, %lld refused, %lld malformed; errors: hal read %lld, wait "
            "%lld, write %lld, publish %lld, lcm %lld; events dropped %lld\n",
            (long long)n->ticks, (long long)n->stale_ticks, (long long)n->overruns,
            (long long)n->lost_episodes, (long long)n->gait_cmds, (long long)n->gait_refused,
            (long long)n->gait_malformed, (long long)n->hal_read_errors,
            (long long)n->hal_wait_errors, (long long)n->hal_write_errors,
            (long long)n->publish_errors, (long long)n->lcm_errors, (long long)n->events_dropped);
    hal_stats_t st;
    if (hal_stats(&a->hal, &st) == 0) {
        fprintf(stderr, "hyqctl: hal %s:", st.backend);
        for (int i = 0; i < st.n; i++) {
            fprintf(stderr, "%s %s %lld", i ? "," : "", st.c[i].name, (long long)st.c[i].value);
        }
        fputc('\n', stderr);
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

int main(int argc, char **argv)
{
    /* The app state is large (encode buffers, events); one allocation at start, none after. */
    app_t *a = calloc(1, sizeof *a);
    if (a == NULL) {
        fprintf(stderr, "hyqctl: calloc: out of memory\n");
        return 1;
    }
    int status = 1;
    if (parse_opts(argc, argv, &a->opt) != 0) {
        fputs("hyqctl: see hyqctl --help\n", stderr);
        free(a);
        return EXIT_USAGE;
    }
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    if (a->opt.config_path != NULL && load_config(a->opt.config_path, &cfg) != 0) {
        free(a);
        return EXIT_USAGE;
    }
    if (a->opt.print_config) {
        status = print_config(&cfg);
        free(a);
        return status;
    }
    char err[160];
    if (ctl_init(&a->ctl, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hyqctl: config: %s\n", err);
        free(a);
        return EXIT_USAGE;
    }
    if (install_signals() != 0) {
        free(a);
        return 1;
    }

    /* Before any LCM or HAL thread exists: threads inherit the policy (the LCM receive thread
     * the loop waits on must not run below it), and their memory gets locked too. */
    char why[128];
    const char *mode = try_realtime(a->opt.no_rt, why, sizeof why);
    /* One LCM for everything: --lcm, else the one the HAL URL names (sim://URL: hyq-sim's, so
     * that simulator, controller and lcm-spy share it), else the default. A backend on the same
     * URL runs on it too; if its state and command traffic is there, no echo. */
    char url_buf[256];
    const char *url = a->opt.lcm_url;
    if (url == NULL) {
        int urc = hal_lcm_url(a->opt.hal_url, url_buf, sizeof url_buf);
        if (urc == -EINVAL || urc == -ENAMETOOLONG) {
            fprintf(stderr, "hyqctl: --hal '%s': malformed URL\n", a->opt.hal_url);
            free(a);
            return EXIT_USAGE;
        }
        url = urc == 0 ? url_buf : HYQ_LCM_DEFAULT_URL;
    }
    a->lcm = lcm_create(url);
    if (a->lcm == NULL) {
        fprintf(stderr, "hyqctl: lcm_create(%s) failed (no multicast route?)\n", url);
        free(a);
        return 1;
    }
    hal_env_t env = {.lcm = a->lcm, .lcm_url = url};
    int rc = hal_open_env(&a->hal, a->opt.hal_url, &env);
    if (rc < 0) {
        fprintf(stderr, "hyqctl: hal_open(%s): %s%s\n", a->opt.hal_url, strerror(-rc),
                rc == -ENOENT ? " (unknown scheme: sim:// or socketcan://)" : "");
        lcm_destroy(a->lcm);
        free(a);
        return rc == -EINVAL || rc == -ENOENT ? EXIT_USAGE : 1;
    }
    a->own_lcm = !env.lcm_io; /* drain it ourselves: hal_wait does not */
    a->echo = !env.lcm_io;
    a->gait_sub = lcm_subscribe(a->lcm, HYQ_CH_GAIT_CMD, on_gait_cmd, a);
    if (a->gait_sub == NULL) {
        fprintf(stderr, "hyqctl: lcm_subscribe(%s) failed\n", HYQ_CH_GAIT_CMD);
        goto out;
    }
    if (a->opt.autostart) {
        ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
        if (ctl_gait_command(&a->ctl, &start, err, sizeof err) != 0) {
            fprintf(stderr, "hyqctl: --autostart refused: %s\n", err);
            goto out;
        }
    }

    fprintf(stderr, "hyqctl: %s (%s); hal %s, %s%s; %s\n", mode, why, a->opt.hal_url,
            env.lcm_io ? "LCM shared with the HAL's traffic, " : "LCM ", url,
            a->opt.autostart ? "autostart" : "idle until hyq-gait start");

    run(a);

    /* Out of the loop (signal or --duration): valves to their safe state, then say so. */
    if (hal_safe(&a->hal) < 0) {
        fprintf(stderr, "hyqctl: hal_safe failed\n");
    }
    if (a->echo) {
        ctl_safe_command(&a->ctl.cfg, a->have_state ? &a->last_state : NULL, &a->cmd);
        echo_state_cmd(a, &a->last_state, &a->cmd);
    }
    if (stop_signal) {
        app_event(a, CTL_EV_SAFE_STATE, (int32_t)stop_signal, "%s: safe state, exiting",
                  stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
    } else {
        app_event(a, CTL_EV_SAFE_STATE, 0, "--duration %.3g s reached: safe state, exiting",
                  a->opt.duration_s);
    }
    status = 0;
out:
    print_counters(a);
    if (a->gait_sub != NULL && lcm_unsubscribe(a->lcm, a->gait_sub) != 0) {
        fprintf(stderr, "hyqctl: lcm_unsubscribe(%s) failed\n", HYQ_CH_GAIT_CMD);
    }
    hal_close(&a->hal);  /* safe state once more, then the backend's resources */
    lcm_destroy(a->lcm); /* after the HAL: a backend may run on it */
    free(a);
    return status;
}
