/* HAL mem backend: the robot is a simulator in the same process, reached through a mailbox in
 * the caller's memory. hyq-trial uses it when nothing records the traffic (no --log): the state
 * and the command are handed over as they are, nothing is encoded, copied through LCM or
 * signalled through a pipe (issue 15: that was about 5 us of a 35 us tick).
 *
 * Opened with hal_mem_open(h, box) only: box is the caller's and must outlive h (hal_open of
 * mem:// answers -EINVAL: a URL cannot name a mailbox).
 * The simulator side, each period: box->state = the state, box->state_fresh = 1; after the
 * controller's tick: if box->cmd_fresh, box->cmd answers it (cmd.state_seq = that state's seq).
 * hal_wait never blocks (lockstep in one thread): 1 if a state is fresh, else 0 at once.
 * hal_write refuses what the sim backend refuses (an unknown mode, a number not finite:
 * hal_cmd_ok), and hands nothing over then. hal_safe hands over the all-zero safe command.
 * Counters (hal_stats): states_read, cmds_sent, cmds_refused, cmd_seq_mismatch; nothing is
 * lost, dropped or malformed in a mailbox. */
#ifndef HAL_MEM_H
#define HAL_MEM_H

#include "hal/hal.h"

typedef struct {
    hyq_state_t state; /* in: the simulator's sample */
    int state_fresh;   /* in: 1 = state not yet read (hal_read clears it) */
    hyq_cmd_t cmd;     /* out: the command of the last hal_write or hal_safe */
    int cmd_fresh;     /* out: 1 = cmd not yet taken (the caller clears it) */
} hal_mem_box_t;

extern const hal_ops_t hal_mem_ops;

/* The backend on box. 0, -EINVAL (NULL), -ENOMEM. */
int hal_mem_open(hal_t *h, hal_mem_box_t *box);

#endif
