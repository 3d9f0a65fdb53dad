/* ctl_event: the controller's events, what ctl_step reports besides the command (reflex
 * start/end, touchdown, lift-off, faults, refused commands, the safe state, information). Its
 * own header so that the trot's swing modifiers (firmware/swing.h) can raise events without
 * including ctl.h. The kinds are hyq_event_t's KIND_* (lcm_types/event_t.lcm; checked at
 * compile time in lcm_types/hyq_msg.c). */
#ifndef CTL_EVENT_H
#define CTL_EVENT_H

#include <stddef.h>
#include <stdint.h>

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
};

/* CTL_SAFETY_SLOTS of the CTL_MAX_EVENTS of a tick are for FAULT and SAFE_STATE events only. */
enum { CTL_EVENT_TEXT = 96, CTL_MAX_EVENTS = 16, CTL_SAFETY_SLOTS = 4 };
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

/* Appends an event (NULL if evs is NULL or full: then counted in evs->dropped). */
__attribute__((format(printf, 5, 6))) ctl_event_t *
ctl_push_event(ctl_events_t *evs, int64_t t_us, int kind, int leg, const char *fmt, ...);
/* snprintf into err (nothing if err is NULL or n is 0). */
__attribute__((format(printf, 3, 4))) void ctl_set_err(char *err, size_t n, const char *fmt, ...);

#endif
