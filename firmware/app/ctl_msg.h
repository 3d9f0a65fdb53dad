/* ctl_msg: the controller's own types (firmware/ctl.h) to and from their LCM messages: status
 * and events out, operator gait commands in. The controller-side half of the conversions (the
 * HAL's I/O types are in lcm_types/hyq_msg.h, which the sim rig shares). Pure copies, no checks:
 * ctl_gait_command() checks a command as a whole. */
#ifndef CTL_MSG_H
#define CTL_MSG_H

#include "firmware/ctl.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"

void ctl_msg_from_status(const ctl_status_t *s, hyq_ctl_status_t *m);
/* text: NUL-padded; a text filling the whole field is cut by one byte to keep a NUL. */
void ctl_msg_from_event(const ctl_event_t *e, hyq_event_t *m);
void ctl_msg_to_gait_cmd(const hyq_gait_cmd_t *m, ctl_gait_cmd_t *c);

#endif
