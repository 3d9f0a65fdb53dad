/* Valve-board emulator: the 12 joint boards on real SocketCAN interfaces (vcan in tests).
 *
 * Each board runs the state machine and command watchdog of valve_node.h. The cycle is driven
 * by the controller's SYNC: when the SYNC with a new counter has arrived on every bus (or
 * sync_gather_us after the first one, if a bus stays silent), the emulator hands the commands
 * the boards apply to the step callback, which advances the physics by period_us, and answers
 * with the state frames. Simulated time therefore follows the controller (lockstep): the
 * emulator never runs ahead and never needs a wall-clock deadline, except the boards' clock
 * watchdog (wd_us), which catches a controller that died and sends no SYNC at all.
 *
 * With imu_bus, a 13th board (the IMU, node 13) on that bus answers each SYNC with the
 * orientation, rate and specific force step() wrote into the state.
 * hyq-sim hooks its physics in through step(); valve-emu (tools/can/) has a toy model.
 * Returns: 0 or counts on success, -errno on failure (messages on stderr name the call). */
#ifndef VALVE_EMU_H
#define VALVE_EMU_H

#include <stdbool.h>
#include <stdint.h>

#include "robot/hyq_io.h"
#include "hal/canbus/canbus.h"
#include "sim_rig/valve_emu/valve_node.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One period of physics. cmd: what each valve applies (mode HYQ_MODE_SAFE or
 * HYQ_MODE_TORQUE, tau_ff_nm; seq = cycle). state: t_us and seq preset; fill q_rad,
 * qd_rad_s, tau_nm (a non-finite value is reported as a sensor fault). Nonzero return: the
 * emulator stops (vemu_poll returns -ECANCELED). */
typedef int (*vemu_step_fn)(void *user, const hyq_cmd_t *cmd, hyq_state_t *state);
/* A board event (emergency, reset, state change), for logs or LCM. joint -1: the emulator. */
typedef void (*vemu_log_fn)(void *user, int joint, uint16_t emcy_code, const char *text);

typedef struct {
    const char *buses[CANBUS_MAX_BUSES];
    int n_buses;            /* joint j on bus canbus_bus_of_joint(j, n_buses) */
    const char *imu_bus;    /* NULL, or the IMU board's own bus: it sends state->imu_* */
    int64_t period_us;      /* simulated time per SYNC (1000) */
    vnode_config_t node;    /* watchdog and heartbeat of every board */
    int64_t sync_gather_us; /* how long to wait for the other buses' SYNC (clock time) */
    vemu_step_fn step;
    vemu_log_fn log; /* may be NULL */
    void *user;
    char name_store[CANBUS_MAX_BUSES + 1][16]; /* vemu_config_parse_url keeps the names here */
} vemu_config_t;

typedef struct {
    uint64_t cycles;         /* physics steps */
    uint64_t partial_cycles; /* steps taken without every bus's SYNC */
    uint64_t rx_frames;
    uint64_t tx_frames;
    uint64_t tx_errors;
    uint64_t rx_overflow;
    uint64_t bus_errors;      /* socket errors (an interface that went down), taken and cleared */
    canbus_counters_t decode; /* unknown / malformed frames, counted and dropped */
    uint64_t foreign_node;    /* a command for a node that is not on that bus */
    uint64_t wd_trips;
    uint64_t cmds_ok;
    uint64_t cmds_stale;
    uint64_t cmds_refused;
    uint64_t left_operational; /* joint boards' OPERATIONAL exits (NMT, watchdog), all boards */
} vemu_stats_t;

typedef struct vemu vemu_t;

/* Defaults: period 1000 us, watchdog 20 cycles / 50 ms, heartbeat 100 ms, gather 20 ms. */
void vemu_config_default(vemu_config_t *cfg);
/* Sets buses, n_buses and imu_bus from the HAL's URL syntax, "socketcan://IF[,IF...][?...]"
 * (hal/socketcan/sc_url.h; imu=IF is used, the controller-side options are ignored), so that
 * the emulator and the controller take the same URL. 0, or -EINVAL with a message. */
int vemu_config_parse_url(vemu_config_t *cfg, const char *url);
/* Opens the buses and boots every board (boot-up heartbeats on the bus). */
int vemu_open(vemu_t **out, const vemu_config_t *cfg);
/* Waits up to timeout_us for frames and handles them. Returns the number of physics steps
 * taken (0 or 1), -ECANCELED if step() asked to stop, or -errno of a failed poll/recv. */
int vemu_poll(vemu_t *e, int64_t timeout_us);
/* Fault injection: a muted board sends nothing (a dead or unplugged node). */
void vemu_set_mute(vemu_t *e, int joint, bool mute);
/* Fault injection: a frozen board keeps answering with valid seq and status, but its readings
 * stop: q_rad (NaN: the q it measured at the first frozen cycle), qd 0, tau as at that cycle. */
void vemu_set_freeze(vemu_t *e, int joint, bool freeze, double q_rad);
/* Board state of a joint (enum canbus_node_state), -1 if out of range. */
int vemu_node_state(const vemu_t *e, int joint);
void vemu_get_stats(const vemu_t *e, vemu_stats_t *out);
void vemu_close(vemu_t *e);

#ifdef __cplusplus
}
#endif

#endif
