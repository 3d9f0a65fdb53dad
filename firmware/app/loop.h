/* loop: the control loop, one period at a time. The same code runs in hyqctl (wall clock, the
 * robot or hyq-sim over LCM, or the joint bus) and in hyq-trial (simulated time, the sim rig
 * in the same process over memq://), so every trial exercises the robot's own loop.
 *
 * One loop_cycle():
 *   hal_wait(period) -> a new state: hal_read -> ctl_step(dt from the state clock) -> hal_write
 *                       (a failing write: hal_safe) -> HYQ_STATUS, the tick's HYQ_EVENTs
 *                       [-> HYQ_STATE, HYQ_CMD echo when the HAL's traffic is not on this LCM]
 *                    -> none: after stale_timeout_us of the clock AND as many periods of empty
 *                       waits, the stream is lost: a FAULT event, then a tick on the last state
 *                       every period (ctl sees it stale and answers with its safe command)
 *   -> the backend's events (hal_events) on HYQ_EVENT
 *   -> up to LOOP_DRAIN_MAX messages of the LCM when hal_wait does not handle it (gait commands)
 * Operator gait commands come in on HYQ_GAIT_CMD (decoded exactly or counted as malformed) and
 * from the caller (loop_gait_command); ctl checks them as a whole.
 *
 * Time is passed in: cfg.clock_us is CLOCK_MONOTONIC in hyqctl, the simulator's clock in
 * hyq-trial (which makes the trial deterministic per seed: overruns and step times read 0
 * there). The loop never sleeps and never allocates: the caller owns loop_t (large: keep it off
 * the stack) and the wait around it (signals, --duration, a pause after a HAL error).
 * Single-threaded: LCM handlers run inside hal_wait or the loop's own drain, never
 * concurrently with ctl_step. */
#ifndef LOOP_H
#define LOOP_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <lcm/lcm.h>

#include "firmware/ctl.h"
#include "hal/hal.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"

enum {
    LOOP_DRAIN_MAX = 2,         /* operator messages handled per period, after the tick: a flood of
                                 * them can neither stall the loop nor crowd the events of a tick */
    LOOP_STOP_DRAIN_MAX = 16,   /* HYQ_STOP messages handled per period, before the gait commands */
    LOOP_HAL_EVENTS = 8,        /* backend events taken per period (the rest wait for the next) */
    LOOP_HAL_STATS_EVERY = 100, /* ticks between reads of the HAL's counters for the status */
    LOOP_ENC_BUF = 2048, /* encoded messages: status 640 B, state 404 B, cmd 524 B, event 154 B */
};

typedef int64_t (*loop_clock_fn)(void *user);
/* Every event the loop publishes (ctl's, the backend's, its own), after publishing it. */
typedef void (*loop_event_fn)(void *user, const ctl_event_t *e);

typedef struct {
    const char *name;         /* prefix of the loop's stderr lines ("hyqctl") */
    const char *source;       /* what the states come from, for messages (the HAL URL) */
    int64_t period_us;        /* control period: hal_wait's timeout, the first tick's dt */
    int64_t stale_timeout_us; /* no state for this long: the stream is lost */
    int echo;                 /* 1: publish HYQ_STATE / HYQ_CMD after each tick (lcm-spy) */
    int drain_lcm;            /* 1: the loop handles the LCM (hal_wait does not) */
    int print_faults;         /* 1: FAULT and SAFE_STATE events also on stderr */
    int rx_time;              /* 1: the HAL's hyq_state_t.rx_mono_us is on clock_us's clock:
                                 overruns and late wake-ups count from the state's arrival */
    loop_clock_fn clock_us;   /* monotonic microseconds */
    void *clock_user;
    loop_event_fn on_event; /* optional */
    void *event_user;
} loop_config_t;

/* Non-fatal events since init; never reset. */
typedef struct {
    int64_t ticks;
    int64_t stale_ticks;      /* ticks on the last state because the stream was lost */
    int64_t empty_waits;      /* periods without a new state */
    int64_t lost_episodes;    /* times the stream stopped for longer than the timeout */
    int64_t overruns;         /* ticks whose command went out more than a period after the state
                                 arrived (with rx_time; else after hal_wait returned it) */
    int64_t late_wakeups;     /* states taken in more than a period after they arrived (rx_time) */
    int64_t hal_read_errors;  /* hal_read failed after hal_wait said a state was there */
    int64_t hal_wait_errors;  /* hal_wait failed (not counting EINTR) */
    int64_t hal_write_errors; /* hal_write failed (hal_safe was tried instead) */
    int64_t gait_cmds;        /* gait commands accepted by ctl */
    int64_t gait_refused;     /* gait commands refused by ctl (an event says why) */
    int64_t gait_malformed;   /* HYQ_GAIT_CMD messages that did not decode exactly */
    int64_t stops;            /* HYQ_STOP messages taken (a stop) */
    int64_t stops_bad;        /* HYQ_STOP messages that did not decode, or were not a stop */
    int64_t events_dropped;   /* ctl events beyond CTL_MAX_EVENTS in one tick */
    int64_t hal_states_lost;  /* the HAL's states_lost (refreshed every LOOP_HAL_STATS_EVERY) */
    int64_t hal_states_dropped; /* the HAL's states_dropped (malformed, stale, foreign, ...) */
    int64_t publish_errors;     /* encode or lcm_publish failed */
    int64_t lcm_errors;         /* lcm_handle_timeout failed in the loop's drain */
    int64_t latency_p99_us;     /* a state's arrival to its command written (the tick's jitter) */
    int64_t latency_max_us;     /* ... p99 refreshed every LOOP_LAT_EVERY ticks; max exact */
} loop_counters_t;

/* The latency histogram: LOOP_LAT_BINS bins of LOOP_LAT_BIN_US, the last one takes the rest. */
enum { LOOP_LAT_BIN_US = 10, LOOP_LAT_BINS = 2000, LOOP_LAT_EVERY = 100 };

typedef struct {
    loop_config_t cfg;
    ctl_t *ctl;
    const ctl_config_t *ctl_cfg; /* for the safe command at the end */
    hal_t *hal;
    lcm_t *lcm;
    lcm_subscription_t *gait_sub;
    lcm_t *stop_lcm; /* loop_attach_stop: HYQ_STOP on a socket of its own */
    lcm_subscription_t *stop_sub;
    hyq_state_t last_state;
    int have_state;
    int lost;
    int waiting_said;
    int64_t empty_run; /* periods without a new state since the last one */
    int64_t start_us;
    int64_t last_state_us; /* clock when the last new state arrived */
    int64_t last_tick_us;  /* clock when the last tick ended */
    hyq_cmd_t cmd;
    ctl_status_t status; /* of the last tick (hyq-trial traces it) */
    ctl_events_t events;
    hal_event_t hal_ev[LOOP_HAL_EVENTS];
    hyq_ctl_status_t status_msg;
    hyq_event_t event_msg;
    hyq_robot_state_t state_msg;
    hyq_joint_cmd_t cmd_msg;
    uint8_t enc[LOOP_ENC_BUF];
    loop_counters_t n;
    int32_t lat_hist[LOOP_LAT_BINS];
} loop_t;

/* ctl: initialised (ctl_init) with *ctl_cfg; hal: open; lcm: where status and events go and
 * gait commands come from (subscribes to HYQ_GAIT_CMD), or NULL: no LCM at all, the caller
 * takes status and events from lp->status and cfg.on_event (hyq-trial without a log; echo and
 * drain_lcm need an LCM). All borrowed: they must outlive lp. 0, -EINVAL (a NULL argument
 * other than lcm, no clock, a period or timeout <= 0) or -EIO (subscribe). */
int loop_init(loop_t *lp, const loop_config_t *cfg, ctl_t *ctl, const ctl_config_t *ctl_cfg,
              hal_t *hal, lcm_t *lcm);
/* stop_lcm: a second LCM on the operator's URL for HYQ_STOP alone (liblcm's receive thread
 * drops the channels a handle has no subscription for, so a flood of gait commands neither
 * delays a stop nor fills its queue); every period it is drained first, up to
 * LOOP_STOP_DRAIN_MAX, and a stop is handled before anything else. Borrowed. 0, -EINVAL, -EIO. */
int loop_attach_stop(loop_t *lp, lcm_t *stop_lcm);
/* One period (above). 1: ticked on a new state; 0: no tick, or a tick on the last state (the
 * stream is lost); a negative errno: hal_wait failed (counted; the caller should pause a
 * period rather than spin on a persistent error); -EINTR: a signal, the caller looks. */
int loop_cycle(loop_t *lp);
/* An operator command from the caller (--autostart, a trial's start): as one from LCM. */
int loop_gait_command(loop_t *lp, const ctl_gait_cmd_t *cmd, char *err, size_t n);
/* An event of the caller's own (kind: enum ctl_event_kind), stamped with the last state's time. */
__attribute__((format(printf, 4, 5))) void loop_event(loop_t *lp, int kind, int32_t code,
                                                      const char *fmt, ...);
/* The end: every joint to its safe state (hal_safe), the safe command echoed if echo is on.
 * 0, or hal_safe's error. The caller then says why (loop_event CTL_EV_SAFE_STATE). */
int loop_finish(loop_t *lp);
/* Unsubscribes from the LCM. The HAL, ctl and LCM are the caller's to close. */
void loop_close(loop_t *lp);
/* The counters, and the HAL's (hal_stats: every counter it shows), as two lines on f. */
void loop_print_counters(const loop_t *lp, FILE *f);
/* The same counters as " KEY=VALUE" pairs (a space before each, no newline), for scripts: ticks,
 * stale_ticks, overruns, late_wakeups, latency_p99_us, latency_max_us, lost_episodes,
 * gait_accepted, gait_refused,
 * gait_malformed, stops, stops_bad, hal_read_errors, hal_wait_errors, hal_write_errors,
 * publish_errors, lcm_errors, events_dropped; then hal=BACKEND, the typed counters of every backend
 * (hal_counters_t) as hal.FIELD (states_read, states_lost, states_dropped, malformed, cmds_sent,
 * cmds_refused, cmd_seq_mismatch, events_dropped), and the backend's own, as it shows them, as
 * hal.BACKEND.NAME (hal.socketcan.safe_latched, hal.sim.states_skipped, ...). */
void loop_print_counters_kv(const loop_t *lp, FILE *f);

#endif
