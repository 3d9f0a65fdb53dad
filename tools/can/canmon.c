/* hyq-canmon: per-joint state of the HyQ joint bus, live or from a candump -l log.
 *
 *   hyq-canmon [-p N] [--dump] IF[,IF...]       live (Ctrl-C ends)
 *   hyq-canmon [-p N] [--dump] -I FILE          candump -l log ("-" = stdin)
 * -p N: print the joint table every N SYNCs (default 1000; 0: only at the end).
 * --dump: one line per decoded frame, physical units (what tests/can/dbc_check.py compares
 * with cantools' decoding of the same log).
 * At the end: frame counts per kind, and the frames dropped as unknown or malformed.
 * Option names follow can-utils where they meet: -I reads a log as canplayer -I does (candump
 * -l writes one; the old -l is refused), and -e, candump's error-frame switch, is not the table
 * period any more (-p). */
#include <errno.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot/hyq_model.h"
#include "hal/canbus/can_sock.h"
#include "hal/canbus/canbus.h"
#include "tools/can/iflist.h"

typedef struct {
    bool have[CANBUS_N_NODES];
    canbus_state_t st[CANBUS_N_NODES];
    int node_state[CANBUS_N_NODES + 1]; /* + the IMU board */
    uint16_t last_emcy[CANBUS_N_NODES + 1];
    bool have_imu;
    canbus_imu_t imu[3]; /* quat, gyro, acc */
    canbus_cmd_t cmd[CANBUS_N_NODES];
    uint64_t kinds[6];
    uint64_t error_frames;
    canbus_counters_t cnt;
    uint64_t syncs;
    long every;
    bool dump;
} mon_t;

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void print_table(const mon_t *m, double t_s)
{
    printf("t=%.6f syncs=%llu\n", t_s, (unsigned long long)m->syncs);
    printf("  joint   node state        q_rad   qd_rad_s   tau_nm status seq  cmd_mode tau_ff_nm "
           "emcy\n");
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        const canbus_state_t *s = &m->st[j];
        if (!m->have[j]) {
            printf("  %-7s %4d %-11s (no state frame)\n", hyq_joint_name(j), j + 1,
                   canbus_node_state_name(m->node_state[j]));
            continue;
        }
        printf("  %-7s %4d %-11s %8.4f %10.3f %8.2f   0x%02x %3u  %-8s %9.2f 0x%04x\n",
               hyq_joint_name(j), j + 1, canbus_node_state_name(s->status & CANBUS_ST_NODE_MASK),
               s->q_rad, s->qd_rad_s, s->tau_nm, s->status, s->seq,
               m->cmd[j].mode == CANBUS_MODE_TORQUE ? "torque" : "safe", m->cmd[j].tau_ff_nm,
               m->last_emcy[j]);
    }
    if (m->have_imu) {
        printf(
            "  imu       13 %-11s quat_wxyz %.4f %.4f %.4f %.4f gyro %.3f %.3f %.3f acc %.2f %.2f "
            "%.2f emcy 0x%04x\n",
            canbus_node_state_name(m->node_state[CANBUS_N_NODES]), m->imu[0].v[0], m->imu[0].v[1],
            m->imu[0].v[2], m->imu[0].v[3], m->imu[1].v[0], m->imu[1].v[1], m->imu[1].v[2],
            m->imu[2].v[0], m->imu[2].v[1], m->imu[2].v[2], m->last_emcy[CANBUS_N_NODES]);
    }
    fflush(stdout);
}

/* --dump: one line for a decoded frame, in physical units. */
static void dump_msg(const canbus_msg_t *msg, const char *ifname, double t_s)
{
    switch (msg->kind) {
    case CANBUS_MSG_SYNC:
        printf("%.6f %s SYNC counter=%u\n", t_s, ifname, msg->u.sync_counter);
        break;
    case CANBUS_MSG_NMT:
        printf("%.6f %s NMT cmd=0x%02x node=%u\n", t_s, ifname, msg->u.nmt.cmd, msg->node);
        break;
    case CANBUS_MSG_STATE:
        printf("%.6f %s STATE node=%u q_rad=%.4f qd_rad_s=%.3f tau_nm=%.2f status=%u "
               "seq=%u\n",
               t_s, ifname, msg->node, msg->u.state.q_rad, msg->u.state.qd_rad_s,
               msg->u.state.tau_nm, msg->u.state.status, msg->u.state.seq);
        break;
    case CANBUS_MSG_CMD:
        printf("%.6f %s CMD node=%u mode=%u seq6=%u tau_ff_nm=%.2f\n", t_s, ifname, msg->node,
               msg->u.cmd.mode, msg->u.cmd.seq6, msg->u.cmd.tau_ff_nm);
        break;
    case CANBUS_MSG_HB:
        printf("%.6f %s HB node=%u state=%u\n", t_s, ifname, msg->node, msg->u.hb_state);
        break;
    case CANBUS_MSG_IMU_QUAT:
    case CANBUS_MSG_IMU_GYRO:
    case CANBUS_MSG_IMU_ACC: {
        static const char *const names[] = {"IMU_QUAT", "IMU_GYRO", "IMU_ACC"};
        int k = msg->kind == CANBUS_MSG_IMU_QUAT ? 0 : msg->kind == CANBUS_MSG_IMU_GYRO ? 1 : 2;
        printf("%.6f %s %s node=13 v0=%.5f v1=%.5f v2=%.5f v3=%.5f status=%u seq=%u\n", t_s, ifname,
               names[k], msg->u.imu.v[0], msg->u.imu.v[1], msg->u.imu.v[2], msg->u.imu.v[3],
               msg->u.imu.status, msg->u.imu.seq);
        break;
    }
    case CANBUS_MSG_EMCY:
        printf("%.6f %s EMCY node=%u code=0x%04x err_reg=%u state=%u detail=%u\n", t_s, ifname,
               msg->node, msg->u.emcy.code, msg->u.emcy.err_reg, msg->u.emcy.node_state,
               msg->u.emcy.detail);
        break;
    }
}

static void handle(mon_t *m, const canbus_frame_t *f, const char *ifname, double t_s)
{
    if (f->flags & CANBUS_F_ERR) {
        m->error_frames++;
        if (m->dump) {
            printf("%.6f %s ERROR class=0x%03x\n", t_s, ifname, (unsigned)f->id);
        }
        return;
    }
    canbus_msg_t msg;
    int rc = canbus_decode(f, &msg);
    canbus_count(&m->cnt, rc);
    if (rc != 0) {
        if (m->dump) {
            printf("%.6f %s DROP id=0x%03x len=%u (%s)\n", t_s, ifname, (unsigned)f->id, f->len,
                   strerror(-rc));
        }
        return;
    }
    m->kinds[msg.kind < 6 ? msg.kind : CANBUS_MSG_STATE]++; /* IMU frames count as states */
    if (m->dump) {
        dump_msg(&msg, ifname, t_s); /* before a SYNC's table */
    }
    int j = msg.node - 1;
    switch (msg.kind) {
    case CANBUS_MSG_SYNC:
        m->syncs++;
        if (m->every > 0 && m->syncs % (uint64_t)m->every == 0) {
            print_table(m, t_s);
        }
        break;
    case CANBUS_MSG_NMT: break;
    case CANBUS_MSG_STATE:
        m->have[j] = true;
        m->st[j] = msg.u.state;
        m->node_state[j] = msg.u.state.status & CANBUS_ST_NODE_MASK;
        break;
    case CANBUS_MSG_CMD: m->cmd[j] = msg.u.cmd; break;
    case CANBUS_MSG_HB: m->node_state[j] = msg.u.hb_state; break;
    case CANBUS_MSG_IMU_QUAT:
    case CANBUS_MSG_IMU_GYRO:
    case CANBUS_MSG_IMU_ACC: {
        int k = msg.kind == CANBUS_MSG_IMU_QUAT ? 0 : msg.kind == CANBUS_MSG_IMU_GYRO ? 1 : 2;
        m->have_imu = true;
        m->imu[k] = msg.u.imu;
        if (k == 0) {
            m->node_state[CANBUS_N_NODES] = msg.u.imu.status & CANBUS_ST_NODE_MASK;
        }
        break;
    }
    case CANBUS_MSG_EMCY:
        m->last_emcy[j] = msg.u.emcy.code;
        m->node_state[j] = msg.u.emcy.node_state;
        break;
    }
}

static int run_log(mon_t *m, const char *path)
{
    FILE *fp = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
    if (fp == NULL) {
        fprintf(stderr, "hyq-canmon: fopen %s: %s\n", path, strerror(errno));
        return 1;
    }
    char line[512];
    uint64_t bad_lines = 0;
    double t_s = 0.0;
    while (fgets(line, sizeof line, fp) != NULL) {
        canbus_frame_t f;
        char ifname[32];
        if (canbus_parse_log_line(line, &f, ifname, (int)sizeof ifname, &t_s) < 0) {
            bad_lines++;
            continue;
        }
        handle(m, &f, ifname, t_s);
    }
    if (ferror(fp)) {
        fprintf(stderr, "hyq-canmon: read %s: %s\n", path, strerror(errno));
    }
    if (fp != stdin) {
        fclose(fp);
    }
    if (bad_lines) {
        printf("lines not in candump -l classic format: %llu\n", (unsigned long long)bad_lines);
    }
    print_table(m, t_s);
    return 0;
}

static int run_live(mon_t *m, const char *const *ifs, int n)
{
    can_sock_t s[CANBUS_MAX_BUSES];
    struct pollfd pfd[CANBUS_MAX_BUSES];
    for (int b = 0; b < n; b++) {
        if (can_sock_open(&s[b], ifs[b], NULL, 0, true) < 0) {
            return 1;
        }
        pfd[b].fd = s[b].fd;
        pfd[b].events = POLLIN;
    }
    double t_s = 0.0;
    while (!stop_requested) {
        int pr = poll(pfd, (nfds_t)n, 200);
        if (pr < 0) {
            if (errno == EINTR) {
                continue;
            }
            fprintf(stderr, "hyq-canmon: poll: %s\n", strerror(errno));
            return 1;
        }
        for (int b = 0; b < n; b++) {
            canbus_frame_t f;
            int64_t t_us;
            while ((pfd[b].revents & POLLIN) && can_sock_recv(&s[b], &f, &t_us) > 0) {
                t_s = (double)t_us * 1e-6;
                handle(m, &f, s[b].ifname, t_s);
            }
        }
    }
    print_table(m, t_s);
    for (int b = 0; b < n; b++) {
        printf("bus %s: rx %llu, kernel drops %llu, error frames %llu, state %s\n", s[b].ifname,
               (unsigned long long)s[b].cnt.rx_frames, (unsigned long long)s[b].cnt.rx_overflow,
               (unsigned long long)s[b].cnt.error_frames, can_sock_bus_state_name(s[b].bus_state));
        can_sock_close(&s[b]);
    }
    return 0;
}

static void usage(FILE *f)
{
    fputs("usage: hyq-canmon [-p N] [--dump] IF[,IF...]     live, until Ctrl-C\n"
          "       hyq-canmon [-p N] [--dump] -I FILE        a candump -l / -L log (- = stdin)\n"
          "       hyq-canmon -h|--help | --version\n"
          "Per-joint state of the HyQ joint bus (docs/can-bus.md): position, velocity, torque,\n"
          "status and the last command of each of the 12 boards, and the IMU board.\n"
          "  IF[,IF...]            CAN interfaces, one comma-separated argument (as in the HAL\n"
          "                        URL socketcan://can0,can1,...), at most 8\n"
          "  -I, --infile FILE     read a log in candump -l format instead (as canplayer -I)\n"
          "  -p, --print-every N   print the joint table every N SYNCs (default 1000; 0: only\n"
          "                        at the end)\n"
          "  --dump                one line per decoded frame, in physical units\n"
          "  -h, --help            this help, exit 0\n"
          "  --version             the version (git describe at build time), exit 0\n"
          "At the end: the table, frame counts per kind and the frames dropped as unknown or\n"
          "malformed (live: also each bus's counters). Exit 0, 1 an I/O error, 2 bad usage.\n",
          f);
}

/* The old spellings, refused with the new ones (exit status 2). */
static int refuse_renamed(int opt)
{
    if (opt == 'l') {
        fputs("hyq-canmon: -l is now -I FILE (--infile FILE): a log is read with -I, as canplayer "
              "-I does (candump -l writes one)\n",
              stderr);
    } else {
        fputs("hyq-canmon: -e N is now -p N (--print-every N): -e is candump's error-frame "
              "option\n",
              stderr);
    }
    return 2;
}

/* The options into m and *log. -1: go on; otherwise the exit status (help, version: 0; a bad
 * option: 2). */
static int parse_args(int argc, char **argv, mon_t *m, const char **log)
{
    static const struct option longopts[] = {
        {"print-every", required_argument, NULL, 'p'},
        {"infile", required_argument, NULL, 'I'},
        {"dump", no_argument, NULL, 'd'},
        {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0},
    };
    int ch;
    opterr = 0;
    /* "el" are here only to be refused with the new spelling (they take a value). */
    while ((ch = getopt_long(argc, argv, ":p:I:e:l:h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'p': {
            char *end = NULL;
            errno = 0;
            long v = strtol(optarg, &end, 10);
            if (errno != 0 || end == optarg || *end != '\0' || v < 0 || v > 1000000000L) {
                fprintf(stderr, "hyq-canmon: -p '%s': expected a count of SYNCs, 0 to 1e9\n",
                        optarg);
                return 2;
            }
            m->every = v;
            break;
        }
        case 'I': *log = optarg; break;
        case 'd': m->dump = true; break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("hyq-canmon %s\n", HYQ_VERSION); return 0;
        case 'l':
        case 'e': return refuse_renamed(ch);
        case ':':
            if (optopt == 'l' || optopt == 'e') {
                return refuse_renamed(optopt);
            }
            fprintf(stderr, "hyq-canmon: option '%s' needs a value\n", argv[optind - 1]);
            return 2;
        default:
            if (optopt != 0) {
                fprintf(stderr, "hyq-canmon: unknown option '-%c' (see hyq-canmon --help)\n",
                        optopt);
            } else {
                fprintf(stderr, "hyq-canmon: unknown option '%s' (see hyq-canmon --help)\n",
                        argv[optind - 1]);
            }
            return 2;
        }
    }
    return -1;
}

/* The frame counts per kind and the frames dropped, on stdout. */
static void print_counts(const mon_t *m)
{
    printf(
        "frames: sync %llu nmt %llu state %llu cmd %llu heartbeat %llu emcy %llu "
        "error %llu; dropped: unknown %llu bad_len %llu bad_value %llu\n",
        (unsigned long long)m->kinds[CANBUS_MSG_SYNC], (unsigned long long)m->kinds[CANBUS_MSG_NMT],
        (unsigned long long)m->kinds[CANBUS_MSG_STATE],
        (unsigned long long)m->kinds[CANBUS_MSG_CMD], (unsigned long long)m->kinds[CANBUS_MSG_HB],
        (unsigned long long)m->kinds[CANBUS_MSG_EMCY], (unsigned long long)m->error_frames,
        (unsigned long long)m->cnt.unknown_id, (unsigned long long)m->cnt.bad_len,
        (unsigned long long)m->cnt.bad_value);
}

int main(int argc, char **argv)
{
    mon_t m;
    memset(&m, 0, sizeof m);
    m.every = 1000;
    const char *log = NULL;
    int rc = parse_args(argc, argv, &m, &log);
    if (rc >= 0) {
        return rc;
    }
    const char *ifs[CANBUS_MAX_BUSES];
    char if_buf[256];
    int n_ifs = 0;
    if (log != NULL && optind < argc) {
        fprintf(stderr, "hyq-canmon: -I FILE or interfaces, not both ('%s')\n", argv[optind]);
        return 2;
    }
    if (log == NULL) {
        n_ifs = iflist_from_args("hyq-canmon", argc - optind, argv + optind, if_buf, sizeof if_buf,
                                 ifs, CANBUS_MAX_BUSES);
        if (n_ifs < 0) {
            fputs("hyq-canmon: see hyq-canmon --help\n", stderr);
            return 2;
        }
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    if (sigaction(SIGINT, &sa, NULL) < 0 || sigaction(SIGTERM, &sa, NULL) < 0) {
        perror("hyq-canmon: sigaction");
        return 1;
    }
    rc = log ? run_log(&m, log) : run_live(&m, ifs, n_ifs);
    print_counts(&m);
    return rc;
}
