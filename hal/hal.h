/* Hardware abstraction layer: the controller's only way to the robot.
 *
 * A backend is a small ops struct chosen by the URL's scheme:
 *   sim://[LCM-URL]                  hyq-sim (or the in-process sim) over LCM; lockstep-aware.
 *                                    sim:// alone uses HYQ_LCM_DEFAULT_URL.
 *   socketcan://can0,can1,can2,can3  the valve boards on SocketCAN (any number of buses).
 *   mem://                           a simulator in the same process, through a mailbox: only
 *                                    with hal_mem_open (hal/mem/hal_mem.h), never by URL.
 * The cycle, as the control loop (firmware/app/loop.h) runs it:
 *   hal_wait(h, timeout_us)  -> 1: a new state is ready, 0: timeout, <0: -errno
 *   hal_read(h, &state)      -> 0 or -errno (the state of this cycle)
 *   ... ctl_step ...
 *   hal_write(h, &cmd)       -> 0 or -errno (the command answering that state)
 *   hal_events(h, ev, max)   -> what the backend has to say (lost node, bus-off, dropped input)
 *   hal_safe(h)              -> every joint to its safe state now (also done by hal_close)
 * hal_stats() gives the counters every backend keeps as typed fields (hal_counters_t), and all
 * of the backend's own by name, for display only. Return values: 0 or a positive count on
 * success, a negative errno on failure. Optional ops may be NULL; the wrappers then answer
 * -ENOSYS.
 *
 * No transport here: a backend owns its LCM, sockets or mailbox. A program that must hand a
 * backend something of its own (hyq-trial: its in-process LCM, or the mailbox) calls that
 * backend's own open (hal/sim/hal_sim.h: hal_sim_open_shared, hal/mem/hal_mem.h:
 * hal_mem_open); hal_lcm_url says, without opening anything, which LCM a URL's backend would
 * use. */
#ifndef HAL_H
#define HAL_H

#include <stddef.h>
#include <stdint.h>

#include "robot/hyq_io.h"

/* A backend's event; kinds as hyq_event_t's KIND_*. The loop publishes them on HYQ_EVENT. */
enum hal_event_kind {
    HAL_EV_FAULT = 5,
    HAL_EV_CMD_REFUSED = 6,
    HAL_EV_SAFE_STATE = 7,
    HAL_EV_INFO = 9,
};
enum { HAL_EVENT_TEXT = 96, HAL_STATS_MAX = 32, HAL_URL_MAX = 256, HAL_WHY_MAX = 320 };
typedef struct {
    int64_t t_us; /* state time at the event */
    int32_t kind; /* enum hal_event_kind */
    int8_t leg;   /* -1 if none */
    int8_t joint; /* -1 if none */
    int32_t code;
    char text[HAL_EVENT_TEXT];
} hal_event_t;

/* What every backend counts (0 where a backend cannot have it), since open; never reset. */
typedef struct {
    int64_t states_read;      /* new states handed out by hal_read */
    int64_t states_lost;      /* states never received: gaps in the stream's seq (sim) */
    int64_t states_dropped;   /* input refused: malformed, stale, foreign, forged states (sim);
                                 frames of a node on another bus or of another master (CAN) */
    int64_t malformed;        /* input that did not decode or held a non-finite number */
    int64_t cmds_sent;        /* commands and safe commands handed on */
    int64_t cmds_refused;     /* hal_write refused as a whole (NaN, unknown mode) */
    int64_t cmd_seq_mismatch; /* hal_write with a state_seq other than the state last read */
    int64_t events_dropped;   /* events beyond the backend's queue */
} hal_counters_t;

/* One of a backend's own counters, for display (a static name). */
typedef struct {
    const char *name;
    int64_t value;
} hal_counter_t;
typedef struct {
    const char *backend; /* the scheme */
    hal_counters_t c;    /* what programs and tests read */
    int n;
    hal_counter_t shown[HAL_STATS_MAX]; /* every counter of the backend, in its order, as hyqctl
                                           prints them; display only, never looked up */
} hal_stats_t;

/* What a HAL URL says about LCM (hal_lcm_url). */
typedef struct {
    char url[HAL_URL_MAX]; /* the LCM URL the backend would open */
    int carries_io;        /* 1: its state and command traffic (HYQ_STATE, HYQ_CMD) is there
                              (sim://); 0: only its own reports (socketcan's bus statistics) */
    char why[HAL_WHY_MAX]; /* after -EINVAL: what is wrong with the URL, or "" */
} hal_lcm_info_t;

typedef struct hal_ops {
    const char *scheme; /* "sim", "socketcan" */
    /* rest: the URL after "scheme://"; ctx receives the backend's state. */
    int (*open)(void **ctx, const char *rest);
    int (*wait)(void *ctx, int64_t timeout_us);
    int (*read)(void *ctx, hyq_state_t *out);
    int (*write)(void *ctx, const hyq_cmd_t *cmd);
    int (*safe)(void *ctx);
    void (*close)(void *ctx);
    /* optional: */
    int (*stats)(void *ctx, hal_stats_t *out);
    int (*events)(void *ctx, hal_event_t *out, int max);
    int (*lcm_url)(const char *rest, hal_lcm_info_t *out);
} hal_ops_t;

typedef struct {
    const hal_ops_t *ops;
    void *ctx;
} hal_t;

/* Opens the backend named by url's scheme. -EINVAL on a malformed URL, -ENOENT on an unknown
 * scheme; otherwise what the backend's open returns. On failure *h is left closed. */
int hal_open(hal_t *h, const char *url);
int hal_wait(hal_t *h, int64_t timeout_us);
int hal_read(hal_t *h, hyq_state_t *out);
int hal_write(hal_t *h, const hyq_cmd_t *cmd);
int hal_safe(hal_t *h);
void hal_close(hal_t *h);
/* Moves up to max pending events into out (oldest first): their number, or -ENOSYS. A backend
 * keeps a few; beyond that it counts them as dropped (events_dropped). */
int hal_events(hal_t *h, hal_event_t *out, int max);
/* 0, or -ENOSYS if the backend keeps no counters. */
int hal_stats(const hal_t *h, hal_stats_t *out);
/* The LCM a HAL URL names (sim://URL, socketcan://...?lcm=URL), without opening anything: 0 and
 * out filled, -ENOENT if it names none, -EINVAL (malformed; out->why may say why), -ENOSYS (no
 * such notion), -ENAMETOOLONG. */
int hal_lcm_url(const char *url, hal_lcm_info_t *out);
/* For backends: 1 if every joint's mode is known and every number finite, i.e. the command
 * may reach the valves; 0: it must be refused whole. */
int hal_cmd_ok(const hyq_cmd_t *cmd);
/* For backends: 1 if all n numbers of v are finite. */
int hal_all_finite(const double *v, int n);
/* For backends: appends a counter to the shown list (ignored beyond HAL_STATS_MAX). */
void hal_stats_show(hal_stats_t *st, const char *name, int64_t value);

#endif
