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

#include "firmware/ctl.h"
#include "hal/hal.h"
#include "hal/sim/hal_sim.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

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
    int own_lcm; /* 1: created here (not the sim backend's) */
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
          "                   backend's LCM, else $LCM_DEFAULT_URL or " HYQ_LCM_DEFAULT_URL ")\n"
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
    char why[320];
    if (o->lcm_url != NULL && hyq_lcm_url(o->lcm_url, 0, why, sizeof why) == NULL) {
        fprintf(stderr, "hyqctl: --lcm: %s\n", why);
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
    m->utime = e->t_us;
    m->kind = e->kind;
    m->leg = e->leg;
    m->joint = e->joint;
    m->code = e->code;
    memcpy(m->value, e->value, sizeof m->value);
    memset(m->text, 0, sizeof m->text);
    size_t tl = strnlen(e->text, sizeof e->text);
    memcpy(m->text, e->text, tl < sizeof m->text ? tl : sizeof m->text - 1);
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
    m->utime = s->t_us;
    m->ctl_state = s->ctl_state;
    m->gait_running = s->gait_running;
    m->reflex_enabled = s->reflex_enabled;
    m->adapt_enabled = s->adapt_enabled;
    m->speed_m_s = s->speed_m_s;
    m->step_height_m = s->step_height_m;
    m->step_length_m = s->step_length_m;
    m->frequency_hz = s->frequency_hz;
    memcpy(m->alpha_rad, s->alpha_rad, sizeof m->alpha_rad);
    memcpy(m->swing, s->swing, sizeof m->swing);
    memcpy(m->grf_trunk_n, s->grf_trunk_n, sizeof m->grf_trunk_n);
    memcpy(m->grf_horiz_n, s->grf_horiz_n, sizeof m->grf_horiz_n);
    memcpy(m->grf_valid, s->grf_valid, sizeof m->grf_valid);
    memcpy(m->touchdown, s->touchdown, sizeof m->touchdown);
    memcpy(m->impact, s->impact, sizeof m->impact);
    memcpy(m->reflex_active, s->reflex_active, sizeof m->reflex_active);
    memcpy(m->reflex_offset_m, s->reflex_offset_m, sizeof m->reflex_offset_m);
    memcpy(m->foot_ref_m, s->foot_ref_m, sizeof m->foot_ref_m);
    memcpy(m->foot_meas_m, s->foot_meas_m, sizeof m->foot_meas_m);
    m->roll_rad = s->roll_rad;
    m->pitch_rad = s->pitch_rad;
    m->overruns = s->overruns;
    m->step_time_us = s->step_time_us;
    int len = hyq_ctl_status_t_encode(a->enc, 0, (int)sizeof a->enc, m);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_STATUS, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
}

/* For lcm-spy on the CAN backend: what the controller saw and sent. */
static void echo_state_cmd(app_t *a, const hyq_state_t *s, const hyq_cmd_t *c)
{
    hyq_robot_state_t *sm = &a->state_msg;
    sm->utime = s->t_us;
    sm->seq = s->seq;
    memcpy(sm->q_rad, s->q_rad, sizeof sm->q_rad);
    memcpy(sm->qd_rad_s, s->qd_rad_s, sizeof sm->qd_rad_s);
    memcpy(sm->tau_nm, s->tau_nm, sizeof sm->tau_nm);
    memcpy(sm->imu_quat_wxyz, s->imu_quat_wxyz, sizeof sm->imu_quat_wxyz);
    memcpy(sm->imu_gyro_rad_s, s->imu_gyro_rad_s, sizeof sm->imu_gyro_rad_s);
    memcpy(sm->imu_acc_m_s2, s->imu_acc_m_s2, sizeof sm->imu_acc_m_s2);
    sm->joint_fault_mask = (int32_t)s->fault_mask;
    int len = hyq_robot_state_t_encode(a->enc, 0, (int)sizeof a->enc, sm);
    if (len < 0 || lcm_publish(a->lcm, HYQ_CH_STATE, a->enc, (unsigned)len) != 0) {
        a->n.publish_errors++;
    }
    hyq_joint_cmd_t *cm = &a->cmd_msg;
    cm->utime = s->t_us;
    cm->seq = c->seq;
    cm->state_seq = c->state_seq;
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        cm->mode[i] = (int8_t)c->mode[i];
    }
    memcpy(cm->q_des_rad, c->q_des_rad, sizeof cm->q_des_rad);
    memcpy(cm->qd_des_rad_s, c->qd_des_rad_s, sizeof cm->qd_des_rad_s);
    memcpy(cm->tau_ff_nm, c->tau_ff_nm, sizeof cm->tau_ff_nm);
    memcpy(cm->kp_nm_rad, c->kp_nm_rad, sizeof cm->kp_nm_rad);
    memcpy(cm->kd_nm_s_rad, c->kd_nm_s_rad, sizeof cm->kd_nm_s_rad);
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
    memset(&c, 0, sizeof c);
    c.action = m.action;
    c.set_mask = (uint32_t)m.set_mask;
    c.speed_m_s = m.speed_m_s;
    c.step_height_m = m.step_height_m;
    c.step_length_m = m.step_length_m;
    c.frequency_hz = m.frequency_hz;
    c.reflex_enable = m.reflex_enable;
    c.adapt_enable = m.adapt_enable;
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

/* Malformed states are dropped by the backend; say so at most once a second of state time. */
static void report_backend(app_t *a)
{
    hal_sim_counters_t c;
    if (hal_sim_get_counters(&a->hal, &c) != 0) {
        return;
    }
    int64_t bad = c.malformed + c.stale;
    if (bad != a->last_malformed && a->n.ticks % 1000 == 0) {
        app_event(a, CTL_EV_FAULT, 0, "hal sim: %lld malformed, %lld stale states dropped",
                  (long long)c.malformed, (long long)c.stale);
        a->last_malformed = bad;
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
    hal_sim_counters_t c;
    if (hal_sim_get_counters(&a->hal, &c) == 0) {
        fprintf(stderr,
                "hyqctl: hal sim: %lld states accepted, %lld read, %lld skipped, %lld malformed, "
                "%lld stale; %lld commands sent, %lld refused, %lld publish errors\n",
                (long long)c.states_accepted, (long long)c.states_read, (long long)c.states_skipped,
                (long long)c.malformed, (long long)c.stale, (long long)c.cmds_sent,
                (long long)c.cmds_refused, (long long)c.publish_errors);
    }
}

/* "sim://" and "sim://URL": the LCM URL the sim backend opens; NULL for other backends. */
static const char *sim_lcm_url(const char *hal_url)
{
    if (strncmp(hal_url, "sim://", 6) != 0) {
        return NULL;
    }
    return hyq_lcm_url(hal_url + 6, 0, NULL, 0); /* as the sim backend resolves it */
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
    int rc = hal_open(&a->hal, a->opt.hal_url);
    if (rc < 0) {
        fprintf(stderr, "hyqctl: hal_open(%s): %s%s\n", a->opt.hal_url, strerror(-rc),
                rc == -ENOENT ? " (unknown scheme: sim:// or socketcan://)" : "");
        free(a);
        return rc == -EINVAL || rc == -ENOENT ? EXIT_USAGE : 1;
    }
    /* One LCM with the sim backend when it runs on the status URL: its HYQ_STATE/HYQ_CMD are
     * already there, so no echo. Any other HAL (the robot): own LCM, echo for lcm-spy. */
    const char *sim_url = sim_lcm_url(a->opt.hal_url);
    lcm_t *sim_lcm = hal_sim_get_lcm(&a->hal);
    if (sim_lcm != NULL && (a->opt.lcm_url == NULL || strcmp(a->opt.lcm_url, sim_url) == 0)) {
        a->lcm = sim_lcm;
    } else {
        char url_err[320];
        const char *url = hyq_lcm_url(a->opt.lcm_url, 0, url_err, sizeof url_err); /* or default */
        if (url == NULL) {
            fprintf(stderr, "hyqctl: %s\n", url_err);
            hal_close(&a->hal);
            free(a);
            return EXIT_USAGE;
        }
        a->lcm = lcm_create(url);
        if (a->lcm == NULL) {
            fprintf(stderr, "hyqctl: lcm_create(%s) failed (no multicast route?)\n", url);
            hal_close(&a->hal);
            free(a);
            return 1;
        }
        a->own_lcm = 1;
        a->echo = 1;
    }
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
            a->own_lcm ? "LCM " : "LCM shared with the sim backend",
            a->own_lcm ? hyq_lcm_url(a->opt.lcm_url, 0, NULL, 0) : "",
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
    if (a->own_lcm) {
        lcm_destroy(a->lcm);
    }
    hal_close(&a->hal); /* safe state once more, then the backend's resources */
    free(a);
    return status;
}
