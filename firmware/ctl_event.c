/* ctl_event: the event queue and error strings of ctl_ (ctl_event.h). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "firmware/ctl_event.h"

void ctl_set_err(char *err, size_t n, const char *fmt, ...)
{
    if (!err || n == 0) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
}

ctl_event_t *ctl_push_event(ctl_events_t *evs, int64_t t_us, int kind, int leg, const char *fmt,
                            ...)
{
    if (!evs) {
        return NULL;
    }
    /* The last CTL_SAFETY_SLOTS are kept for faults and the safe state: a flood of operator
     * commands (each refused one an event) must not crowd out the one event that matters. */
    int safety = kind == CTL_EV_FAULT || kind == CTL_EV_SAFE_STATE;
    if (evs->n >= (safety ? CTL_MAX_EVENTS : CTL_MAX_EVENTS - CTL_SAFETY_SLOTS)) {
        evs->dropped++;
        return NULL;
    }
    ctl_event_t *e = &evs->ev[evs->n++];
    memset(e, 0, sizeof *e);
    e->t_us = t_us;
    e->kind = kind;
    e->leg = (int8_t)leg;
    e->joint = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->text, sizeof e->text, fmt, ap);
    va_end(ap);
    return e;
}
