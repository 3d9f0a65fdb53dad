/* Hardware abstraction layer: the controller's only way to the robot.
 *
 * A backend is a small ops struct chosen by the URL's scheme:
 *   sim://[LCM-URL]                  hyq-sim (or the in-process sim) over LCM; lockstep-aware.
 *                                    sim:// alone uses HYQ_LCM_DEFAULT_URL.
 *   socketcan://can0,can1,can2,can3  the valve boards on SocketCAN (any number of buses).
 *   mem://                           a simulator in the same process, through a mailbox
 *                                    (hal_env_t.mem_box; hal/mem/hal_mem.h).
 * The cycle, as the control loop (firmware/app/loop.h) runs it:
 *   hal_wait(h, timeout_us)  -> 1: a new state is ready, 0: timeout, <0: -errno
 *   hal_read(h, &state)      -> 0 or -errno (the state of this cycle)
 *   ... ctl_step ...
 *   hal_write(h, &cmd)       -> 0 or -errno (the command answering that state)
 *   hal_events(h, ev, max)   -> what the backend has to say (lost node, bus-off, dropped input)
 *   hal_safe(h)              -> every joint to its safe state now (also done by hal_close)
 * hal_stats() gives the backend's counters by name, for logs and tests.
 * Return values: 0 or a positive count on success, a negative errno on failure. Optional ops
 * may be NULL; the wrappers then answer -ENOSYS.
 *
 * LCM: a caller that publishes on an LCM (status, events) offers it at open (hal_env_t). A
 * backend that would open an LCM on the same URL uses the caller's instead, so that one LCM
 * carries everything, and says whether its own state and command traffic is there. */
#ifndef HAL_H
#define HAL_H

#include <stddef.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "hal/hyq_io.h"

/* A backend's event; kinds as hyq_event_t's KIND_*. The loop publishes them on HYQ_EVENT. */
enum hal_event_kind {
    HAL_EV_FAULT = 5,
    HAL_EV_CMD_REFUSED = 6,
    HAL_EV_SAFE_STATE = 7,
    HAL_EV_INFO = 9,
};
enum { HAL_EVENT_TEXT = 96, HAL_STATS_MAX = 32 };
typedef struct {
    int64_t t_us; /* state time at the event */
    int32_t kind; /* enum hal_event_kind */
    int8_t leg;   /* -1 if none */
    int8_t joint; /* -1 if none */
    int32_t code;
    char text[HAL_EVENT_TEXT];
} hal_event_t;

/* Counters by name (static strings), in the backend's order. Never reset while open. */
typedef struct {
    const char *name;
    int64_t value;
} hal_counter_t;
typedef struct {
    const char *backend; /* the scheme */
    int n;
    hal_counter_t c[HAL_STATS_MAX];
} hal_stats_t;

typedef struct {
    lcm_t *lcm;          /* in: an LCM the caller publishes on (NULL: none); must outlive h */
    const char *lcm_url; /* in: the URL lcm was created with */
    int lcm_shared;      /* out: 1 if the backend uses lcm rather than an LCM of its own */
    int lcm_io;          /* out: 1 if the backend's state and command traffic (HYQ_STATE,
                            HYQ_CMD) is on lcm and hal_wait handles every message there */
    void *mem_box;       /* in: the mem:// backend's mailbox (hal_mem_box_t); else NULL */
} hal_env_t;

typedef struct hal_ops {
    const char *scheme; /* "sim", "socketcan" */
    /* rest: the URL after "scheme://"; ctx receives the backend's state; env may be NULL. */
    int (*open)(void **ctx, const char *rest, hal_env_t *env);
    int (*wait)(void *ctx, int64_t timeout_us);
    int (*read)(void *ctx, hyq_state_t *out);
    int (*write)(void *ctx, const hyq_cmd_t *cmd);
    int (*safe)(void *ctx);
    void (*close)(void *ctx);
    /* optional: */
    int (*stats)(void *ctx, hal_stats_t *out);
    int (*events)(void *ctx, hal_event_t *out, int max);
    int (*lcm_url)(const char *rest, char *out, size_t n);
} hal_ops_t;

typedef struct {
    const hal_ops_t *ops;
    void *ctx;
} hal_t;

/* Opens the backend named by url's scheme. -EINVAL on a malformed URL, -ENOENT on an unknown
 * scheme; otherwise what the backend's open returns. On failure *h is left closed. */
int hal_open(hal_t *h, const char *url);
/* The same with an LCM on offer (env->lcm_shared and env->lcm_io are set; 0 on failure). */
int hal_open_env(hal_t *h, const char *url, hal_env_t *env);
int hal_wait(hal_t *h, int64_t timeout_us);
int hal_read(hal_t *h, hyq_state_t *out);
int hal_write(hal_t *h, const hyq_cmd_t *cmd);
int hal_safe(hal_t *h);
void hal_close(hal_t *h);
/* Moves up to max pending events into out (oldest first): their number, or -ENOSYS. A backend
 * keeps a few; beyond that it counts them as dropped (stat "events_dropped"). */
int hal_events(hal_t *h, hal_event_t *out, int max);
/* 0, or -ENOSYS if the backend keeps no counters. */
int hal_stats(const hal_t *h, hal_stats_t *out);
/* The value of the counter called name: 0, or -ENOENT. */
int hal_stats_find(const hal_stats_t *st, const char *name, int64_t *value);
/* For backends: 1 if every joint's mode is known and every number finite, i.e. the command
 * may reach the valves; 0: it must be refused whole. */
int hal_cmd_ok(const hyq_cmd_t *cmd);
/* For backends: 1 if all n numbers of v are finite. */
int hal_all_finite(const double *v, int n);
/* For backends: appends a counter (silently ignored beyond HAL_STATS_MAX). */
void hal_stats_add(hal_stats_t *st, const char *name, int64_t value);
/* The LCM URL a HAL URL names (sim://URL, socketcan://...?lcm=URL), without opening anything:
 * 0 and the URL in out, -ENOENT if it names none, -EINVAL (malformed), -ENOSYS (no such notion),
 * -ENAMETOOLONG (n too small). */
int hal_lcm_url(const char *url, char *out, size_t n);

#endif
