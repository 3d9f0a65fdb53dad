/* hyq_msg: the robot's I/O types (robot/hyq_io.h) to and from their LCM messages, in one place for
 * the sim backend, the controller's echo, the in-process trial and hyq-sim. Pure copies: no
 * checks (the receiver checks what it takes in: hal/sim/), no I/O, no allocation.
 * hyq_joint_cmd_t carries a utime that hyq_cmd_t has not: the caller gives it (the time of the
 * state the command answers). */
#ifndef HYQ_MSG_H
#define HYQ_MSG_H

#include <stdint.h>

#include "robot/hyq_io.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"

#ifdef __cplusplus
extern "C" {
#endif

void hyq_msg_from_state(const hyq_state_t *s, hyq_robot_state_t *m);
void hyq_msg_to_state(const hyq_robot_state_t *m, hyq_state_t *s);
void hyq_msg_from_cmd(const hyq_cmd_t *c, int64_t utime, hyq_joint_cmd_t *m);
void hyq_msg_to_cmd(const hyq_joint_cmd_t *m, hyq_cmd_t *c);

#ifdef __cplusplus
}
#endif

#endif
