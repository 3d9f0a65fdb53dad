/* HAL sim backend: the robot is hyq-sim (or the in-process sim), reached over LCM.
 *
 * URL (hal_open): sim://            LCM on HYQ_LCM_DEFAULT_URL (multicast, ttl=0: this host)
 *                 sim://udpm://...  LCM on that URL
 *                 sim://memq://     in-process LCM (with hal_open_env: the caller's memq LCM)
 * hal_open_env with an LCM on the same URL: the backend runs on that one (borrowed: hal_close
 * leaves it open) and says lcm_shared = lcm_io = 1; that is how the in-process trial shares one
 * memq:// LCM between simulator and controller, and hyqctl one LCM with hyq-sim and lcm-spy.
 * Traffic: subscribes to HYQ_STATE (hyq_robot_state_t), publishes HYQ_CMD (hyq_joint_cmd_t)
 * with state_seq and utime of the state hal_read returned last, so that a lockstep simulator
 * (hyq-sim --lockstep) can pair each command with the state it answers.
 * A state is accepted only if it decodes to exactly its buffer's size, every number in it is
 * finite, its quaternion is close to unit length and its seq is greater than the last accepted
 * one; anything else is dropped and counted (hal_stats: malformed, stale), and hal_events says
 * so (KIND_FAULT "hal sim: N malformed, M stale states dropped", at most once a second).
 * hal_wait returns 1 as soon as an accepted state newer than the last one read is there; it
 * handles every message on the LCM it runs on (including other subscribers' on a shared LCM)
 * with lcm_handle_timeout, so it never blocks past its timeout, even in one thread with memq://.
 * Single-threaded: all calls from the thread that runs the loop. */
#ifndef HAL_SIM_H
#define HAL_SIM_H

#include "hal/hal.h"

extern const hal_ops_t hal_sim_ops;

#endif
