/* hyq-canfault: a faulty controller on the joint bus, for the HIL checks of what the boards'
 * command watchdog and the SocketCAN backend do about it. It is hyqctl's loop
 * (firmware/app/loop.h, ctl idle: its stand) over the backend, with one fault injected in the
 * HAL's write from a given cycle on. These are the faults hyqctl cannot and must not produce
 * (a NaN command, commands that stop while SYNC goes on, commands out of sequence), so they are
 * no options of hyqctl; everything else a HIL check runs is hyqctl itself. No loop of its own:
 * only a shim hal_t around the opened backend, whose write injects the fault.
 *
 *   hyq-canfault --cycles N [--nan-at C] [--stop-cmds-at C] [--stale-cmds-at C] URL
 *
 * URL: socketcan://... (hal/socketcan/sc_url.h). --cycles N: N ticks on a new state, as
 * hyqctl's. Cycles count from 0 (the cycle of the first SYNC, counter 1). --nan-at C: cycle C's
 * command holds a NaN (the backend must refuse it as a whole); --stop-cmds-at C: from cycle C on
 * no command is written, SYNC goes on; --stale-cmds-at C: from cycle C on the commands go out on
 * raw sockets of our own with the previous cycle's counter (seq6 stale by one), the HAL writes
 * none. Each fault says on stderr when it begins. At the end, as hyqctl: the safe state, then the
 * loop's and the backend's counters on stderr ("hyq-canfault: hal socketcan: cycles N, ..."),
 * and the line for scripts, hyqctl's result line: "hyq-canfault: result stop=cycles safe=1|0
 * ticks=N ... hal=socketcan hal.states_read=N ... hal.socketcan.cycles=N ...".
 * Exit 0, 1 (the HAL could not be opened), 2 (usage). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/app/loop.h"
#include "firmware/ctl.h"
#include "hal/canbus/can_sock.h"
#include "hal/hal.h"
#include "hal/socketcan/sc_url.h"
#include "hal/socketcan/socketcan.h"

typedef struct {
    hal_t inner;   /* the socketcan backend */
    long nan_at;   /* -1: no such fault */
    long stop_at;  /* -1: no such fault */
    long stale_at; /* -1: no such fault */
    int said;      /* the fault's first cycle was said */
    int n_raw;
    can_sock_t raw[CANBUS_MAX_BUSES];
} fault_t;

/* The cycle of this write: the SYNCs sent so far, less one. */
static long cycle_now(const fault_t *f)
{
    hal_socketcan_info_t i;
    return hal_socketcan_info(&f->inner, &i) == 0 ? (long)i.cycles - 1 : -1;
}

static void say_once(fault_t *f, long c, const char *what)
{
    if (!f->said) {
        f->said = 1;
        fprintf(stderr, "hyq-canfault: %s from cycle %ld\n", what, c);
    }
}

/* The command with the previous cycle's counter, on our own sockets (ctl commands torque:
 * jctl closes PD itself; anything else goes out as SAFE). */
static void send_stale(fault_t *f, long c, const hyq_cmd_t *cmd)
{
    canbus_cmd_t sc = {.mode = CANBUS_MODE_TORQUE, .seq6 = (uint8_t)((unsigned long)c & 0x3fu)};
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        int torque = cmd->mode[j] == HYQ_MODE_TORQUE;
        sc.mode = torque ? CANBUS_MODE_TORQUE : CANBUS_MODE_SAFE;
        sc.tau_ff_nm = torque ? cmd->tau_ff_nm[j] : 0.0;
        canbus_frame_t fr;
        if (canbus_encode_cmd((uint8_t)canbus_node_of_joint(j), &sc, &fr) >= 0) {
            (void)can_sock_send(&f->raw[canbus_bus_of_joint(j, f->n_raw)], &fr);
        }
    }
}

static int fault_write(void *ctx, const hyq_cmd_t *cmd)
{
    fault_t *f = ctx;
    long c = cycle_now(f);
    if (f->stop_at >= 0 && c >= f->stop_at) {
        say_once(f, c, "no more commands (SYNC goes on)");
        return 0; /* as if written: the loop must not answer with hal_safe's SAFE commands */
    }
    if (f->stale_at >= 0 && c >= f->stale_at) {
        say_once(f, c, "stale commands (the previous cycle's counter)");
        send_stale(f, c, cmd);
        return 0;
    }
    if (c == f->nan_at) {
        hyq_cmd_t bad = *cmd;
        bad.tau_ff_nm[4] = NAN;
        say_once(f, c, "a NaN command (tau_ff of joint 4)");
        return hal_write(&f->inner, &bad);
    }
    return hal_write(&f->inner, cmd);
}

/* The rest of the shim: the backend's own ops. */
static int fault_wait(void *ctx, int64_t timeout_us)
{
    return hal_wait(&((fault_t *)ctx)->inner, timeout_us);
}
static int fault_read(void *ctx, hyq_state_t *out)
{
    return hal_read(&((fault_t *)ctx)->inner, out);
}
static int fault_safe(void *ctx)
{
    return hal_safe(&((fault_t *)ctx)->inner);
}
static void fault_close(void *ctx)
{
    const hal_t *in = &((fault_t *)ctx)->inner;
    in->ops->close(in->ctx); /* hal_close of the shim sent the safe commands already */
}
static int fault_stats(void *ctx, hal_stats_t *out)
{
    return hal_stats(&((fault_t *)ctx)->inner, out);
}
static int fault_events(void *ctx, hal_event_t *out, int max)
{
    return hal_events(&((fault_t *)ctx)->inner, out, max);
}

static const hal_ops_t fault_ops = {
    .scheme = "socketcan", /* what the counter lines name: the backend's */
    .wait = fault_wait,
    .read = fault_read,
    .write = fault_write,
    .safe = fault_safe,
    .close = fault_close,
    .stats = fault_stats,
    .events = fault_events,
};

static int64_t mono_us(void *unused)
{
    (void)unused;
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int parse_args(int argc, char **argv, long *cycles, fault_t *f, const char **url)
{
    for (int i = 1; i < argc; i++) {
        long *v = strcmp(argv[i], "--cycles") == 0          ? cycles
                  : strcmp(argv[i], "--nan-at") == 0        ? &f->nan_at
                  : strcmp(argv[i], "--stop-cmds-at") == 0  ? &f->stop_at
                  : strcmp(argv[i], "--stale-cmds-at") == 0 ? &f->stale_at
                                                            : NULL;
        char *end = NULL;
        if (v != NULL && i + 1 < argc) {
            *v = strtol(argv[++i], &end, 10);
            if (*end != '\0' || *v < 0) {
                return -1;
            }
        } else if (strncmp(argv[i], "socketcan://", 12) == 0 && *url == NULL) {
            *url = argv[i];
        } else {
            return -1;
        }
    }
    return *url != NULL && *cycles > 0 ? 0 : -1;
}

/* Our own senders for --stale-cmds-at, one per joint bus (a filter that passes nothing we
 * would have to read: data frames at id 0x7ff, which the protocol does not use). */
static int open_raw(fault_t *f, const char *url)
{
    sc_url_t u;
    if (sc_url_parse(url + 12, &u) < 0) {
        return -1;
    }
    const can_sock_filter_t none = {0x7ff, 0x7ff};
    for (int b = 0; b < u.n_buses; b++) {
        if (can_sock_open(&f->raw[b], u.ifname[b], &none, 1, false) < 0) {
            return -1;
        }
        f->n_raw = b + 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static fault_t f = {.nan_at = -1, .stop_at = -1, .stale_at = -1};
    static ctl_config_t cfg;
    static ctl_t ctl;
    static loop_t loop;
    long cycles = 0;
    const char *url = NULL;
    if (parse_args(argc, argv, &cycles, &f, &url) != 0) {
        fprintf(stderr, "usage: hyq-canfault --cycles N [--nan-at C] [--stop-cmds-at C] "
                        "[--stale-cmds-at C] socketcan://IF[,IF...][?opts]\n");
        return 2;
    }
    if (f.stale_at >= 0 && open_raw(&f, url) != 0) {
        return 1;
    }
    ctl_default_config(&cfg);
    char err[160];
    if (ctl_init(&ctl, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hyq-canfault: config: %s\n", err);
        return 1;
    }
    int rc = hal_open(&f.inner, url);
    if (rc < 0) {
        fprintf(stderr, "hyq-canfault: hal_open(%s): %s\n", url, strerror(-rc));
        return 1;
    }
    hal_t shim = {&fault_ops, &f};
    loop_config_t lc = {
        .name = "hyq-canfault",
        .source = url,
        .period_us = 1000,
        .stale_timeout_us = (int64_t)(cfg.jctl.timeout_s * 1e6), /* as hyqctl */
        .print_faults = 1,
        .rx_time = 1,
        .clock_us = mono_us,
    };
    if (loop_init(&loop, &lc, &ctl, &cfg, &shim, NULL) != 0) {
        fprintf(stderr, "hyq-canfault: loop_init failed\n");
        return 1;
    }
    for (long ticks = 0; ticks < cycles;) {
        rc = loop_cycle(&loop);
        ticks += rc == 1;
        if (rc < 0 && rc != -EINTR) {
            struct timespec ts = {0, 1000000L}; /* a persistent HAL error: do not spin */
            (void)nanosleep(&ts, NULL);
        }
    }
    int safe = loop_finish(&loop) == 0;
    loop_print_counters(&loop, stderr);
    fprintf(stderr, "hyq-canfault: result stop=cycles safe=%d", safe); /* as hyqctl's */
    loop_print_counters_kv(&loop, stderr);
    fputc('\n', stderr);
    loop_close(&loop);
    hal_close(&shim);
    for (int b = 0; b < f.n_raw; b++) {
        can_sock_close(&f.raw[b]);
    }
    return 0;
}
