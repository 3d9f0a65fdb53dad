/* HAL sim backend: the robot is hyq-sim (or the in-process sim), reached over LCM.
 *
 * URL (hal_open): sim://            LCM on HYQ_LCM_DEFAULT_URL (multicast, ttl=0: this host)
 *                 sim://udpm://...  LCM on that URL
 *                 sim://memq://     in-process LCM (only useful with hal_sim_get_lcm)
 * Traffic: subscribes to HYQ_STATE (hyq_robot_state_t), publishes HYQ_CMD (hyq_joint_cmd_t)
 * with state_seq and utime of the state hal_read returned last, so that a lockstep simulator
 * (hyq-sim --lockstep) can pair each command with the state it answers.
 * A state is accepted only if it decodes to exactly its buffer's size, every number in it is
 * finite, its quaternion is close to unit length and its seq is greater than the last accepted
 * one; anything else is dropped and counted (hal_sim_get_counters).
 * hal_wait returns 1 as soon as an accepted state newer than the last one read is there; it
 * handles every message on the LCM it runs on (including other subscribers' on a shared LCM)
 * with lcm_handle_timeout, so it never blocks past its timeout, even in one thread with memq://.
 * Single-threaded: all calls from the thread that runs the loop. */
#ifndef HAL_SIM_H
#define HAL_SIM_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "hal/hal.h"

extern const hal_ops_t hal_sim_ops;

/* Non-fatal events since open; never reset. */
typedef struct {
    int64_t states_accepted;  /* states taken in (the latest one wins until read) */
    int64_t states_read;      /* states handed out by hal_read */
    int64_t states_skipped;   /* accepted but replaced by a newer one before hal_read */
    int64_t malformed;        /* dropped: bad size or fingerprint, NaN/Inf, not a unit quaternion */
    int64_t stale;            /* dropped: seq not greater than the last accepted one */
    int64_t cmds_sent;        /* HYQ_CMD published (commands and safe commands) */
    int64_t cmds_refused;     /* hal_write refused: NaN/Inf field or unknown mode (nothing sent) */
    int64_t cmd_seq_mismatch; /* hal_write with a state_seq other than the state last read */
    int64_t publish_errors;   /* lcm_publish failed */
    int64_t lcm_errors;       /* lcm_handle_timeout failed */
} hal_sim_counters_t;

/* Opens the sim backend on an existing LCM (borrowed: hal_close leaves it open; it must outlive
 * h). For the in-process trial, where simulator and controller share one memq:// LCM.
 * 0, -EINVAL (NULL argument) or -ENOMEM / -EIO (subscription failed). */
int hal_sim_open_lcm(hal_t *h, lcm_t *lcm);

/* The LCM an open sim backend runs on (its own or the borrowed one); NULL if h is not the sim
 * backend. hyqctl publishes its status there, so that sim, controller and lcm-spy share it. */
lcm_t *hal_sim_get_lcm(const hal_t *h);

/* Copies the counters. 0, or -EINVAL if h is not the sim backend. */
int hal_sim_get_counters(const hal_t *h, hal_sim_counters_t *out);

#endif
