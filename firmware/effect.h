/* effect: do the commands take effect? A monitor of the measured motion against what the
 * controller asked for, in the trot, for any HAL backend: a joint that stays far from its
 * reference, or a trunk that sinks below a height no gait reaches, for longer than any gait
 * holds it, means the valves are not doing what the controller says (a simulator that ignores
 * the commands, a board in its safe state, a forged or stale command path). Then a fault: ctl_
 * goes safe with the reason (issue 27: hyq-sim ignored every command after a forged one and the
 * robot collapsed to 0.13 m while the controller went on trotting, no event).
 *   joint j: |q_des_prev[j] - q[j]| > joint_err_rad for joint_hold_s without a break;
 *   trunk:   the longest leg's foot below the trunk origin (the stance legs carry it) under
 *            min_height_m for height_hold_s.
 * q_des_prev is the reference of the tick before (what the command in effect asked for).
 * Units: rad, m, s. Pure: no I/O, no globals, no allocation. */
#ifndef EFFECT_H
#define EFFECT_H

#include <stddef.h>

#include "firmware/param.h"
#include "robot/hyq_model.h"

typedef struct {
    int enable;
    double joint_err_rad; /* a joint this far from its reference ... */
    double joint_hold_s;  /* ... this long without a break: a fault */
    double min_height_m;  /* the trunk origin lower than this above the lowest foot ... */
    double height_hold_s; /* ... this long: a fault */
} effect_config_t;

/* Keys, defaults and ranges: effect_params (effect.c; docs/hyqctl.conf). */
extern const param_t effect_params[];

typedef struct {
    double over_s[HYQ_N_JOINTS]; /* time the joint has been past joint_err_rad, this run */
    double low_s;                /* time the trunk has been below min_height_m */
} effect_t;

typedef struct {
    const double *q_des_prev_rad; /* [HYQ_N_JOINTS], the last tick's references; NULL: none */
    const double *q_rad;          /* [HYQ_N_JOINTS], measured */
    double height_m;              /* the longest leg's foot below the trunk origin */
    int active;                   /* the trot is running (else the monitor rests and resets) */
} effect_in_t;

typedef struct {
    int fault;     /* the commands have no effect: go safe */
    int joint;     /* the joint that tripped, -1: the trunk height (or none) */
    double value;  /* its error (rad) or the height (m) */
    double held_s; /* for this long */
} effect_out_t;

void effect_default_config(effect_config_t *cfg);
/* 0, or -EINVAL with err naming the key. */
int effect_check_config(const effect_config_t *cfg, char *err, size_t n);
void effect_init(effect_t *s);
void effect_reset(effect_t *s);
void effect_step(effect_t *s, const effect_config_t *cfg, const effect_in_t *in, effect_out_t *out,
                 double dt_s);

#endif
