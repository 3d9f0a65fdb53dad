/* param: a configuration parameter declared once. A module exports a table of its keys
 * (<module>_params, ended by PARAM_END): the key of the config file, the field of the module's
 * own config struct it fills, its default, range, unit and comment. The module's
 * _default_config and _check_config use the table; ctl_config concatenates the tables into the
 * config file (docs/hyqctl.conf), so the key, the field, the default and the range cannot
 * disagree anywhere.
 *
 * Values are in the file's unit: a field kept in another unit has a scale (field = value *
 * scale; degrees in the file, radians in the field). Ranges are closed. Pure: no I/O, no
 * globals, no allocation. */
#ifndef PARAM_H
#define PARAM_H

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>

enum param_type {
    PARAM_DOUBLE = 0,
    PARAM_BOOL = 1, /* an int field, 0 or 1 */
    PARAM_INT = 2,  /* an int field, whole numbers */
};

typedef struct {
    const char *key;  /* "section.name" as in the config file (NULL: end of the table) */
    int type;         /* enum param_type */
    size_t offset;    /* of the field in the module's config struct */
    double def;       /* default (file unit) */
    double min, max;  /* range (file unit) */
    double scale;     /* field = file value * scale */
    const char *unit; /* the file's unit: "m", "s", "deg", ... ("" if none) */
    const char *doc;  /* what it does, and why it has this default where that is not obvious */
} param_t;

#define PARAM_RAD_PER_DEG (3.14159265358979323846 / 180.0)
#define PARAM_D(type, key, field, def, lo, hi, unit, doc)                                          \
    {                                                                                              \
        key, PARAM_DOUBLE, offsetof(type, field), def, lo, hi, 1.0, unit, doc                      \
    }
#define PARAM_DEG(type, key, field, def, lo, hi, doc)                                              \
    {                                                                                              \
        key, PARAM_DOUBLE, offsetof(type, field), def, lo, hi, PARAM_RAD_PER_DEG, "deg", doc       \
    }
#define PARAM_B(type, key, field, def, doc)                                                        \
    {                                                                                              \
        key, PARAM_BOOL, offsetof(type, field), def, 0, 1, 1.0, "", doc                            \
    }
#define PARAM_I(type, key, field, def, lo, hi, unit, doc)                                          \
    {                                                                                              \
        key, PARAM_INT, offsetof(type, field), def, lo, hi, 1.0, unit, doc                         \
    }
#define PARAM_END                                                                                  \
    {                                                                                              \
        NULL, 0, 0, 0.0, 0.0, 0.0, 0.0, NULL, NULL                                                 \
    }

/* The functions are inline, so that a module linked on its own (its tests, tools) needs no
 * other source. */
/* The field of p inside cfg. */
static inline double *param_dfield_(void *cfg, const param_t *p)
{
    return (double *)(void *)((char *)cfg + p->offset);
}

static inline const double *param_dfield_c_(const void *cfg, const param_t *p)
{
    return (const double *)(const void *)((const char *)cfg + p->offset);
}

static inline int *param_ifield_(void *cfg, const param_t *p)
{
    return (int *)(void *)((char *)cfg + p->offset);
}

static inline const int *param_ifield_c_(const void *cfg, const param_t *p)
{
    return (const int *)(const void *)((const char *)cfg + p->offset);
}

/* Number of entries before PARAM_END. */
static inline int param_count(const param_t *t)
{
    int n = 0;
    while (t[n].key) {
        n++;
    }
    return n;
}

/* Stores v (file unit) into cfg's field, unchecked. */
static inline void param_put(void *cfg, const param_t *p, double v)
{
    if (p->type == PARAM_DOUBLE) {
        *param_dfield_(cfg, p) = v * p->scale;
    } else {
        *param_ifield_(cfg, p) = (int)v;
    }
}

/* 1 if storing v (file unit) would leave cfg's field exactly as it is. */
static inline int param_same(const void *cfg, const param_t *p, double v)
{
    if (p->type == PARAM_DOUBLE) {
        return v * p->scale == *param_dfield_c_(cfg, p);
    }
    return (int)v == *param_ifield_c_(cfg, p);
}

/* Writes every table default into cfg (the module's config struct). */
static inline void param_defaults(void *cfg, const param_t *t)
{
    for (; t->key; t++) {
        param_put(cfg, t, t->def);
    }
}

/* The field of p in cfg, in the file's unit. */
static inline double param_get(const void *cfg, const param_t *p)
{
    if (p->type == PARAM_DOUBLE) {
        return *param_dfield_c_(cfg, p) / p->scale;
    }
    return (double)*param_ifield_c_(cfg, p);
}

/* 0 if v (file unit) is a valid value of p: finite, in range, whole for BOOL and INT. */
static inline int param_valid(const param_t *p, double v)
{
    if (!(isfinite(v) && v >= p->min && v <= p->max)) {
        return -EINVAL;
    }
    return p->type != PARAM_DOUBLE && v != floor(v) ? -EINVAL : 0;
}

/* 0 if every field of the table is valid; else -EINVAL, err (may be NULL) names the key, its
 * value and its range. */
static inline int param_check(const void *cfg, const param_t *t, char *err, size_t n)
{
    for (; t->key; t++) {
        int ok;
        if (t->type == PARAM_DOUBLE) {
            /* compared in the field's unit: a value set from the range's end is in range */
            double f = *param_dfield_c_(cfg, t);
            ok = isfinite(f) && f >= t->min * t->scale && f <= t->max * t->scale;
        } else {
            int v = *param_ifield_c_(cfg, t);
            ok = v >= t->min && v <= t->max;
        }
        if (!ok) {
            if (err && n) {
                if (t->type == PARAM_BOOL) {
                    snprintf(err, n, "%s = %d: must be 0 or 1", t->key, *param_ifield_c_(cfg, t));
                } else {
                    snprintf(err, n, "%s = %g: out of range [%g, %g]", t->key, param_get(cfg, t),
                             t->min, t->max);
                }
            }
            return -EINVAL;
        }
    }
    return 0;
}

#endif
