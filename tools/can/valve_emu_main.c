/* valve-emu: the 12 HyQ valve boards on SocketCAN, with a toy joint model, for testing the
 * HAL backend end to end (hyq-sim --bus does the same with the real physics).
 *
 *   valve-emu [options] IF[,IF...]
 *   valve-emu [options] socketcan://IF[,IF...][?imu=IF...]   (the HAL's URL; imu= used)
 *     --wd-cycles N   command watchdog in SYNC cycles (default 20)
 *     --wd-ms N       command watchdog in clock ms (default 50)
 *     --hb-ms N       heartbeat period (default 100, 0: off)
 *     --gather-ms N   wait for the other buses' SYNC (default 20; raise under UML)
 *     --mute J@C      joint J's board goes silent at cycle C (fault injection; repeatable)
 *     --freeze J@C[=Q]  joint J's board freezes at cycle C: valid frames, but q stays (at Q
 *                     rad if given), qd 0, tau as at cycle C (fault injection; repeatable)
 *     --cycles N      exit after N cycles
 *     --idle-exit-ms N  exit after N ms without a SYNC once cycles ran (default 0: never);
 *                       the bus must also have been quiet (no frame at all) for half of N
 *                       of actual polling, so that a host stall (the whole guest paused for
 *                       seconds, then a stray frame before the controller's next SYNC) is
 *                       not taken for the end of the run
 *     --imu IF        the IMU board (node 13) on its own bus IF
 *     --quiet
 * Model per joint: J qdd = tau - b qd (J 0.2 kg m^2, b 2 N m s/rad), the valve's safe state
 * is damping (tau = -20 qd), hard stops at the URDF range. IMU: the trunk rolls as
 * 0.05 sin(1.3 t) rad (t simulated), so that a check can verify what arrives. Prints the
 * counters at exit. */
#include <errno.h>
#include <stdbool.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "robot/hyq_model.h"
#include "sim_rig/valve_emu/valve_emu.h"
#include "tools/can/iflist.h"

enum { MAX_MUTES = 16 };

typedef struct {
    double q_rad[HYQ_N_JOINTS];
    double qd_rad_s[HYQ_N_JOINTS];
    double dt_s;
    int64_t max_cycles;
    int64_t cycles;
} toy_model_t;

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static int toy_step(void *user, const hyq_cmd_t *cmd, hyq_state_t *st)
{
    toy_model_t *m = user;
    const double inertia = 0.2, damping = 2.0, kd_safe = 20.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double tau =
            cmd->mode[j] == HYQ_MODE_TORQUE ? cmd->tau_ff_nm[j] : -kd_safe * m->qd_rad_s[j];
        m->qd_rad_s[j] += m->dt_s * (tau - damping * m->qd_rad_s[j]) / inertia;
        m->q_rad[j] += m->dt_s * m->qd_rad_s[j];
        hyq_range_t r = hyq_joint_range(j);
        if (m->q_rad[j] < r.lower_rad || m->q_rad[j] > r.upper_rad) {
            m->q_rad[j] = m->q_rad[j] < r.lower_rad ? r.lower_rad : r.upper_rad;
            m->qd_rad_s[j] = 0.0;
        }
        st->q_rad[j] = m->q_rad[j];
        st->qd_rad_s[j] = m->qd_rad_s[j];
        st->tau_nm[j] = tau;
    }
    /* IMU of a trunk rolling 0.05 sin(1.3 t): orientation, rate, gravity in the trunk frame */
    double t_s = (double)st->t_us * 1e-6, w_rad_s = 1.3;
    double roll = 0.05 * sin(w_rad_s * t_s);
    st->imu_quat_wxyz[0] = cos(roll / 2.0);
    st->imu_quat_wxyz[1] = sin(roll / 2.0);
    st->imu_quat_wxyz[2] = st->imu_quat_wxyz[3] = 0.0;
    st->imu_gyro_rad_s[0] = 0.05 * w_rad_s * cos(w_rad_s * t_s);
    st->imu_gyro_rad_s[1] = st->imu_gyro_rad_s[2] = 0.0;
    st->imu_acc_m_s2[0] = 0.0;
    st->imu_acc_m_s2[1] = 9.81 * sin(roll);
    st->imu_acc_m_s2[2] = 9.81 * cos(roll);
    m->cycles++;
    return (m->max_cycles > 0 && m->cycles >= m->max_cycles) ? 1 : 0;
}

static void log_event(void *user, int joint, uint16_t code, const char *text)
{
    (void)user;
    (void)joint;
    (void)code;
    fprintf(stderr, "valve-emu: %s\n", text);
}

static int64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void print_usage(FILE *f)
{
    fputs("usage: valve-emu [options] IF[,IF...]\n"
          "       valve-emu [options] socketcan://IF[,IF...][?imu=IF&...]   (the HAL's URL)\n"
          "       valve-emu -h|--help | --version\n"
          "The 12 HyQ valve boards (and with --imu the IMU board) on SocketCAN, with a toy\n"
          "joint model, for testing the controller's bus side end to end.\n"
          "  IF[,IF...]         CAN interfaces, one comma-separated argument, as in the URL\n"
          "  --wd-cycles N      command watchdog in SYNC cycles (default 20)\n"
          "  --wd-ms N          command watchdog in clock ms (default 50)\n"
          "  --hb-ms N          heartbeat period, ms (default 100; 0: off)\n"
          "  --gather-ms N      wait for the other buses' SYNC, ms (default 20; raise under UML)\n"
          "  --mute J@C         joint J's board goes silent at cycle C (fault injection;\n"
          "                     repeatable, up to 12)\n"
          "  --freeze J@C[=Q]   joint J's board freezes at cycle C: frames stay valid (seq,\n"
          "                     status), the readings stop: q as at C (or Q rad), qd 0, tau\n"
          "                     as at C (fault injection; repeatable, up to 12)\n"
          "  --cycles N         exit after N cycles\n"
          "  --idle-exit-ms N   exit after N ms without a SYNC once cycles ran (default 0: never)\n"
          "  --imu IF           the IMU board (node 13) on its own bus IF (wins over ?imu=)\n"
          "  --quiet            no board events on stderr\n"
          "  -h, --help         this help, exit 0\n"
          "  --version          the version (git describe at build time), exit 0\n"
          "Prints the counters and the node states at exit (SIGINT, SIGTERM, --cycles).\n",
          f);
}

static int usage(void)
{
    fputs("usage: valve-emu [options] IF[,IF...] | socketcan://URL (valve-emu --help)\n", stderr);
    return 2;
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

/* The fault injections of the command line (--mute, --freeze), applied at their cycle. */
typedef struct {
    int mute_joint[MAX_MUTES], n_mutes;
    long mute_cycle[MAX_MUTES];
    int freeze_joint[MAX_MUTES], n_freezes;
    long freeze_cycle[MAX_MUTES];
    double freeze_q[MAX_MUTES];
} faults_t;

enum { MAX_POS = 8 };

/* What the command line sets besides the emulator's config and the model. */
typedef struct {
    faults_t faults;
    long idle_exit_ms;
    int quiet;
    char *pos[MAX_POS]; /* positional arguments: one is right, more are refused (setup_buses) */
    int n_pos;
} opts_t;

/* --mute J@C into f. 0, or usage()'s 2. */
static int parse_mute(const char *next, faults_t *f)
{
    int j;
    long c;
    if (sscanf(next, "%d@%ld", &j, &c) != 2 || j < 0 || j >= HYQ_N_JOINTS || c < 0) {
        fprintf(stderr, "valve-emu: --mute '%s': expected J@CYCLE, J 0..%d\n", next,
                HYQ_N_JOINTS - 1);
        return usage();
    }
    f->mute_joint[f->n_mutes] = j;
    f->mute_cycle[f->n_mutes++] = c;
    return 0;
}

/* --freeze J@C[=Q] into f (NAN: no Q). 0, or usage()'s 2. */
static int parse_freeze(const char *next, faults_t *f)
{
    int j, used = 0;
    long c;
    double q = NAN;
    int nf = sscanf(next, "%d@%ld%n", &j, &c, &used);
    bool ok = nf == 2 && j >= 0 && j < HYQ_N_JOINTS && c >= 0;
    if (ok && next[used] == '=') {
        char *end;
        q = strtod(next + used + 1, &end);
        ok = end != next + used + 1 && *end == '\0' && isfinite(q) && fabs(q) < 3.2;
    } else if (ok && next[used] != '\0') {
        ok = false;
    }
    if (!ok) {
        fprintf(stderr,
                "valve-emu: --freeze '%s': expected J@CYCLE or J@CYCLE=Q, J 0..%d, "
                "|Q| < 3.2 rad\n",
                next, HYQ_N_JOINTS - 1);
        return usage();
    }
    f->freeze_joint[f->n_freezes] = j;
    f->freeze_cycle[f->n_freezes] = c;
    f->freeze_q[f->n_freezes++] = q;
    return 0;
}

/* The options into cfg, model and o. -1: go on; otherwise the exit status (help, version: 0;
 * a bad option: 2). */
static int parse_args(int argc, char **argv, vemu_config_t *cfg, toy_model_t *model, opts_t *o)
{
    faults_t *f = &o->faults;
    for (int i = 1; i < argc; i++) {
        long v;
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            print_usage(stdout);
            return 0;
        } else if (strcmp(a, "--version") == 0) {
            printf("valve-emu %s\n", HYQ_VERSION);
            return 0;
        } else if (next == NULL && a[0] == '-') {
            fprintf(stderr, "valve-emu: %s: unknown, or its value is missing\n", a);
            return usage();
        } else if (strcmp(a, "--wd-cycles") == 0 && parse_long(next, 1, 100000, &v) == 0) {
            cfg->node.wd_cycles = (uint32_t)v;
            i++;
        } else if (strcmp(a, "--wd-ms") == 0 && parse_long(next, 1, 100000, &v) == 0) {
            cfg->node.wd_us = v * 1000;
            i++;
        } else if (strcmp(a, "--hb-ms") == 0 && parse_long(next, 0, 100000, &v) == 0) {
            cfg->node.hb_us = v * 1000;
            i++;
        } else if (strcmp(a, "--imu") == 0) {
            cfg->imu_bus = next;
            i++;
        } else if (strcmp(a, "--gather-ms") == 0 && parse_long(next, 1, 100000, &v) == 0) {
            cfg->sync_gather_us = v * 1000;
            i++;
        } else if (strcmp(a, "--cycles") == 0 && parse_long(next, 1, 1000000000, &v) == 0) {
            model->max_cycles = v;
            i++;
        } else if (strcmp(a, "--idle-exit-ms") == 0 && parse_long(next, 0, 1000000, &v) == 0) {
            o->idle_exit_ms = v;
            i++;
        } else if (strcmp(a, "--mute") == 0 && f->n_mutes < MAX_MUTES) {
            int rc = parse_mute(next, f);
            if (rc != 0) {
                return rc;
            }
            i++;
        } else if (strcmp(a, "--freeze") == 0 && f->n_freezes < MAX_MUTES) {
            int rc = parse_freeze(next, f);
            if (rc != 0) {
                return rc;
            }
            i++;
        } else if (a[0] != '-' && o->n_pos < MAX_POS) {
            o->pos[o->n_pos++] = argv[i];
        } else {
            fprintf(stderr, "valve-emu: bad option or value: %s\n", a);
            return usage();
        }
    }
    return -1;
}

/* The buses into cfg: from the URL (copied into *buses, parsed in place) or from the interface
 * list (names kept in if_buf). -1: go on; otherwise the exit status. */
static int setup_buses(vemu_config_t *cfg, opts_t *o, char *if_buf, size_t if_size, char **buses)
{
    if (o->n_pos == 1 && strncmp(o->pos[0], "socketcan://", 12) == 0) {
        *buses = strdup(o->pos[0]);
        if (*buses == NULL) {
            fprintf(stderr, "valve-emu: out of memory\n");
            return 1;
        }
    }
    if (*buses != NULL) {
        const char *imu = cfg->imu_bus; /* --imu wins over the URL's */
        if (vemu_config_parse_url(cfg, *buses) < 0) {
            return usage();
        }
        cfg->imu_bus = imu ? imu : cfg->imu_bus;
    } else {
        cfg->n_buses = iflist_from_args("valve-emu", o->n_pos, o->pos, if_buf, if_size, cfg->buses,
                                        CANBUS_MAX_BUSES);
        if (cfg->n_buses < 0) {
            return usage();
        }
    }
    return -1;
}

/* The faults due at this cycle, switched on. */
static void apply_faults(vemu_t *e, const faults_t *f, int64_t cycle)
{
    for (int k = 0; k < f->n_mutes; k++) {
        if (cycle == f->mute_cycle[k]) {
            vemu_set_mute(e, f->mute_joint[k], true);
            fprintf(stderr, "valve-emu: joint %d (%s) muted at cycle %lld\n", f->mute_joint[k],
                    hyq_joint_name(f->mute_joint[k]), (long long)cycle);
        }
    }
    for (int k = 0; k < f->n_freezes; k++) {
        if (cycle == f->freeze_cycle[k]) {
            int j = f->freeze_joint[k];
            vemu_set_freeze(e, j, true, f->freeze_q[k]);
            if (isfinite(f->freeze_q[k])) {
                fprintf(stderr, "valve-emu: joint %d (%s) frozen after cycle %lld at %.4f rad\n", j,
                        hyq_joint_name(j), (long long)cycle, f->freeze_q[k]);
            } else {
                fprintf(stderr, "valve-emu: joint %d (%s) frozen after cycle %lld\n", j,
                        hyq_joint_name(j), (long long)cycle);
            }
        }
    }
}

/* The boards until a signal, --cycles, --idle-exit-ms or a bus error. The exit status. */
static int run_loop(vemu_t *e, const toy_model_t *model, const opts_t *o)
{
    int64_t last_sync_ms = mono_ms();
    int64_t quiet_polls = 0; /* polls in a row that received no frame at all */
    uint64_t rx_seen = 0;
    while (!stop_requested) {
        int rc = vemu_poll(e, 5000);
        if (rc == -ECANCELED) {
            break;
        }
        if (rc < 0) {
            return 1;
        }
        int64_t now = mono_ms();
        vemu_stats_t q;
        vemu_get_stats(e, &q);
        quiet_polls = q.rx_frames == rx_seen ? quiet_polls + 1 : 0;
        rx_seen = q.rx_frames;
        if (rc > 0) {
            last_sync_ms = now;
            apply_faults(e, &o->faults, model->cycles);
        } else if (o->idle_exit_ms > 0 && model->cycles > 0 &&
                   now - last_sync_ms > o->idle_exit_ms && quiet_polls * 5 >= o->idle_exit_ms / 2) {
            break;
        }
    }
    return 0;
}

/* The counters and the node states, on stdout. */
static void print_stats(const vemu_t *e, const vemu_config_t *cfg)
{
    vemu_stats_t s;
    vemu_get_stats(e, &s);
    printf("valve-emu: cycles %llu partial %llu rx %llu tx %llu tx_errors %llu rx_overflow %llu "
           "ok %llu unknown %llu bad_len %llu bad_value %llu foreign %llu cmds_ok %llu "
           "stale %llu refused %llu wd_trips %llu left_operational %llu bus_errors %llu\n",
           (unsigned long long)s.cycles, (unsigned long long)s.partial_cycles,
           (unsigned long long)s.rx_frames, (unsigned long long)s.tx_frames,
           (unsigned long long)s.tx_errors, (unsigned long long)s.rx_overflow,
           (unsigned long long)s.decode.ok, (unsigned long long)s.decode.unknown_id,
           (unsigned long long)s.decode.bad_len, (unsigned long long)s.decode.bad_value,
           (unsigned long long)s.foreign_node, (unsigned long long)s.cmds_ok,
           (unsigned long long)s.cmds_stale, (unsigned long long)s.cmds_refused,
           (unsigned long long)s.wd_trips, (unsigned long long)s.left_operational,
           (unsigned long long)s.bus_errors);
    printf("valve-emu: node states");
    for (int j = 0; j < HYQ_N_JOINTS + (cfg->imu_bus ? 1 : 0); j++) {
        printf(" %s", canbus_node_state_name(vemu_node_state(e, j)));
    }
    printf("\n");
    fflush(stdout);
}

int main(int argc, char **argv)
{
    vemu_config_t cfg;
    vemu_config_default(&cfg);
    toy_model_t model;
    memset(&model, 0, sizeof model);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        model.q_rad[j] = hyq_stand_pose_rad(j);
    }
    opts_t o;
    memset(&o, 0, sizeof o);
    char *buses = NULL; /* the URL, parsed in place */
    char if_buf[256];
    int rc = parse_args(argc, argv, &cfg, &model, &o);
    if (rc < 0) {
        rc = setup_buses(&cfg, &o, if_buf, sizeof if_buf, &buses);
    }
    if (rc >= 0) {
        return rc;
    }
    model.dt_s = (double)cfg.period_us * 1e-6;
    cfg.step = toy_step;
    cfg.user = &model;
    cfg.log = o.quiet ? NULL : log_event;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    if (sigaction(SIGINT, &sa, NULL) < 0 || sigaction(SIGTERM, &sa, NULL) < 0) {
        perror("valve-emu: sigaction");
        return 1;
    }
    vemu_t *e;
    rc = vemu_open(&e, &cfg);
    if (rc < 0) {
        fprintf(stderr, "valve-emu: vemu_open: %s\n", strerror(-rc));
        return 1;
    }
    if (!o.quiet) {
        fprintf(stderr, "valve-emu: 12 boards on %d bus(es)%s%s, watchdog %u cycles / %lld ms\n",
                cfg.n_buses, cfg.imu_bus ? ", IMU on " : "", cfg.imu_bus ? cfg.imu_bus : "",
                cfg.node.wd_cycles, (long long)(cfg.node.wd_us / 1000));
    }
    int status = run_loop(e, &model, &o);
    print_stats(e, &cfg);
    vemu_close(e);
    free(buses);
    return status;
}
