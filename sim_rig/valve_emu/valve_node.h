/* One emulated valve board: its state machine and command watchdog, without any I/O.
 *
 * The emulator (valve_emu.h) feeds it the decoded frames addressed to it and the SYNCs, and
 * sends the frames it produces. Time is passed in (CANopenNode style) so that the same code
 * runs on a real clock and in unit tests. State machine (docs/can-bus.md):
 *
 *   reset -> BOOT (boot-up heartbeat) -> PREOP --NMT start--> OPERATIONAL
 *   OPERATIONAL --NMT enter-preop--> PREOP;  any --NMT reset--> BOOT -> PREOP
 *   OPERATIONAL --watchdog--> FAULT (valve safe, EMCY 0x8250), left only by NMT reset
 *
 * Watchdog: in OPERATIONAL, a command is valid for a cycle when it decodes and its seq6
 * equals the last SYNC counter (mod 64). The first valid command arms it (until then the valve
 * is safe anyway: a slow first cycle must not latch FAULT); it then trips after wd_cycles
 * SYNCs in a row without one, or wd_us of the caller's clock without any valid command (the
 * controller may be dead and send no SYNC at all). Until it trips, the last valid command is
 * held. */
#ifndef VALVE_NODE_H
#define VALVE_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/canbus/canbus.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t wd_cycles; /* SYNCs without a valid command before the valve goes safe */
    int64_t wd_us;      /* clock time without a valid command before the valve goes safe */
    int64_t hb_us;      /* heartbeat period; 0: no periodic heartbeat */
} vnode_config_t;

typedef struct {
    uint64_t cmds_ok;
    uint64_t cmds_refused; /* decoded badly, or arrived outside OPERATIONAL */
    uint64_t cmds_stale;   /* seq6 not the last SYNC's */
    uint64_t wd_trips;
    uint64_t syncs;
    uint64_t left_operational; /* OPERATIONAL -> anything: NMT enter-preop or reset, watchdog */
} vnode_counters_t;

typedef struct {
    canbus_frame_t f[4];
    int n;
} vnode_out_t;

typedef struct {
    uint8_t node_id;
    vnode_config_t cfg;
    uint8_t state;  /* enum canbus_node_state */
    uint8_t faults; /* latched CANBUS_ST_* fault bits */
    bool have_cmd;  /* a valid command arrived since entering OPERATIONAL */
    bool cmd_fresh; /* ... answering the last SYNC */
    canbus_cmd_t cmd;
    uint8_t last_sync;
    uint32_t cycles_without_cmd;
    int64_t last_cmd_us;
    int64_t next_hb_us;
    vnode_counters_t cnt;
} vnode_t;

void vnode_init(vnode_t *n, uint8_t node_id, const vnode_config_t *cfg);
/* Power-on or NMT reset: BOOT, boot-up heartbeat, then PREOP (and EMCY "error reset" if
 * faults were latched). */
void vnode_reset(vnode_t *n, int64_t now_us, vnode_out_t *out);
/* A decoded frame: NMT (for this node or all) and CMD for this node; others ignored. */
void vnode_on_msg(vnode_t *n, const canbus_msg_t *m, int64_t now_us, vnode_out_t *out);
/* A command frame for this node that did not decode. */
void vnode_on_bad_cmd(vnode_t *n);
/* SYNC with counter: runs the cycle watchdog, then says what the valve applies for the
 * coming period (mode SAFE unless OPERATIONAL with a valid command). */
void vnode_on_sync(vnode_t *n, uint8_t counter, int64_t now_us, canbus_cmd_t *applied,
                   vnode_out_t *out);
/* Clock watchdog and heartbeat; call often (every few ms). */
void vnode_poll(vnode_t *n, int64_t now_us, vnode_out_t *out);
/* When vnode_poll next has something to do (the clock watchdog's deadline, the next
 * heartbeat), on the caller's clock; INT64_MAX if nothing. A caller that sleeps until then
 * trips the watchdog on time instead of at its next poll. */
int64_t vnode_next_deadline_us(const vnode_t *n);
/* The state frame answering the last SYNC. Non-finite readings are sent as 0 with
 * CANBUS_ST_SENSOR set. */
void vnode_state_frame(const vnode_t *n, double q_rad, double qd_rad_s, double tau_nm,
                       canbus_frame_t *f);
/* Status byte as the state frame carries it. */
uint8_t vnode_status(const vnode_t *n);

#ifdef __cplusplus
}
#endif

#endif
