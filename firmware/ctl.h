/* ctl: one controller tick for all 12 joints. Ties the modules together:
 *   state -> kin (feet) -> grf (forces) -> contact (touchdown, impact) -> cpg (+ reflex)
 *         -> kin IK -> jctl (PD + feed-forward, trunk virtual model) -> command
 * Pure: no I/O, no globals, no allocation; time comes in as dt_s and the state's t_us.
 * Deterministic: the same inputs give the same outputs, bit for bit.
 *
 * The operator talks to it through ctl_gait_command() (validated as a whole: an out-of-range
 * field refuses the command and changes nothing). Events (reflex start/end, touchdown,
 * lift-off, faults, refused commands, safe state) come out of ctl_step() in ctl_events_t.
 *
 * OWNERSHIP NOTE (during the build-up): the struct bodies and the config keys are filled by the
 * closed-loop work; the function signatures below are the contract the controller binary and
 * the trial program build against. */
#ifndef CTL_H
#define CTL_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/hyq_io.h"

enum ctl_state { CTL_IDLE = 0, CTL_TROT = 1, CTL_SAFE = 2 }; /* as hyq_ctl_status_t STATE_* */
enum ctl_action { CTL_ACTION_NONE = 0, CTL_ACTION_START = 1, CTL_ACTION_STOP = 2 };
enum ctl_set {
    CTL_SET_SPEED = 1,
    CTL_SET_STEP_HEIGHT = 2,
    CTL_SET_STEP_LENGTH = 4,
    CTL_SET_FREQUENCY = 8,
    CTL_SET_REFLEX = 16,
    CTL_SET_ADAPT = 32,
}; /* as hyq_gait_cmd_t SET_* */
enum ctl_event_kind {
    CTL_EV_REFLEX_START = 1,
    CTL_EV_REFLEX_END = 2,
    CTL_EV_TOUCHDOWN = 3,
    CTL_EV_LIFTOFF = 4,
    CTL_EV_FAULT = 5,
    CTL_EV_CMD_REFUSED = 6,
    CTL_EV_SAFE_STATE = 7,
    CTL_EV_GAIT_CHANGED = 8,
    CTL_EV_INFO = 9,
}; /* as hyq_event_t KIND_* */

typedef struct {
    int action;        /* enum ctl_action */
    uint32_t set_mask; /* enum ctl_set bits: which fields below apply */
    double speed_m_s;
    double step_height_m;
    double step_length_m;
    double frequency_hz;
    int reflex_enable;
    int adapt_enable;
} ctl_gait_cmd_t;

enum { CTL_EVENT_TEXT = 96, CTL_MAX_EVENTS = 16 };
typedef struct {
    int64_t t_us;
    int32_t kind; /* enum ctl_event_kind */
    int8_t leg;   /* -1 if none */
    int8_t joint; /* -1 if none */
    int32_t code;
    double value[4];
    char text[CTL_EVENT_TEXT];
} ctl_event_t;

typedef struct {
    int n; /* events of this tick (at most CTL_MAX_EVENTS; more are dropped and counted) */
    int dropped;
    ctl_event_t ev[CTL_MAX_EVENTS];
} ctl_events_t;

#endif
