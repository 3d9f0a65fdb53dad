/* HAL sim backend: the robot is hyq-sim (or the in-process sim), reached over LCM.
 *
 * URL (hal_open): sim://            LCM on HYQ_LCM_DEFAULT_URL (multicast, ttl=0: this host)
 *                 sim://udpm://...  LCM on that URL
 *                 sim://memq://     an in-process LCM of its own (hyqctl: nothing else on it)
 * The backend opens an LCM of its own on that URL. hal_sim_open_shared runs it on the caller's
 * LCM instead (borrowed: hal_close leaves it open): that is how the in-process trial shares one
 * memq:// LCM between simulator and controller. Either way hal_wait handles every message on
 * the LCM it runs on (including other subscribers' on a shared one).
 * Traffic: subscribes to HYQ_STATE (hyq_robot_state_t), publishes HYQ_CMD (hyq_joint_cmd_t)
 * with state_seq and utime of the state hal_read returned last, so that a lockstep simulator
 * (hyq-sim --lockstep) can pair each command with the state it answers.
 * A state is accepted only if it decodes to exactly its buffer's size, every number in it is
 * finite, its quaternion is close to unit length and its seq is greater than the last accepted
 * one; anything else is dropped and counted (hal_sim_counters; in hal_stats: states_dropped,
 * malformed), and hal_events says so (KIND_FAULT "hal sim: dropped N malformed, M stale, ...",
 * at most once a second).
 * hal_wait returns 1 as soon as an accepted state newer than the last one read is there; it
 * uses lcm_handle_timeout, so it never blocks past its timeout, even in one thread with memq://.
 * Single-threaded: all calls from the thread that runs the loop. */
#ifndef HAL_SIM_H
#define HAL_SIM_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "hal/hal.h"

extern const hal_ops_t hal_sim_ops;

/* The backend on lcm (memq:// or any other; it must outlive h). 0, -EINVAL, -ENOMEM, -EIO. */
int hal_sim_open_shared(hal_t *h, lcm_t *lcm);

/* Non-fatal events since open; never reset (hyqctl prints them by these names). */
typedef struct {
    int64_t states_accepted;  /* states taken in (the latest one wins until read) */
    int64_t states_read;      /* states handed out by hal_read */
    int64_t states_skipped;   /* accepted but replaced by a newer one before hal_read */
    int64_t malformed;        /* dropped: bad size or fingerprint, NaN/Inf, not a unit quaternion */
    int64_t stale;            /* dropped: seq or utime not greater than the last accepted one */
    int64_t foreign;          /* dropped: another stream id while the current one is alive */
    int64_t jumps;            /* dropped: seq or utime jumped too far ahead (forged, corrupt) */
    int64_t conflicts;        /* dropped: the same seq and utime as the last, other content */
    int64_t resends;          /* the last state again (lockstep resend): answered again */
    int64_t switches;         /* times the HAL followed a new stream (restart, resync) */
    int64_t seq_lost;         /* seq gaps between accepted states: states never received */
    int64_t cmds_sent;        /* HYQ_CMD published (commands and safe commands) */
    int64_t cmds_refused;     /* hal_write refused: NaN/Inf field or unknown mode (nothing sent) */
    int64_t cmd_seq_mismatch; /* hal_write with a state_seq other than the state last read */
    int64_t publish_errors;   /* lcm_publish failed */
    int64_t lcm_errors;       /* lcm_handle_timeout failed */
    int64_t events_dropped;   /* stream-change events beyond the queue (not shown) */
} hal_sim_counters_t;

/* h: open on the sim backend. 0, or -EINVAL (another backend). */
int hal_sim_counters(const hal_t *h, hal_sim_counters_t *out);

#endif
