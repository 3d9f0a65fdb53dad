/* ctl_config: the controller's text configuration. The file is the concatenation of the key
 * tables: ctl's own (below) and each module's (<module>_params, in the module), each filling
 * its module's config inside ctl_config_t. A key, its field, default, range and comment are
 * declared once, in one table line, so parsing, checking, the defaults and the documented file
 * can never disagree. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/ctl.h"
#include "firmware/ctl_mode.h"
#include "firmware/param.h"

#define D(key, field, def, lo, hi, unit, doc)                                                      \
    PARAM_D(ctl_config_t, key, field, def, lo, hi, unit, doc)
#define B(key, field, def, doc) PARAM_B(ctl_config_t, key, field, def, doc)

static const param_t ctl_params[] = {
    D("gait.speed_m_s", speed_m_s, 0.1, 0.0, 1.0, "m/s", "forward speed at start-up (paper: 0.1)"),
    D("gait.step_height_m", step_height_m, 0.09, CPG_STEP_HEIGHT_MIN_M, CPG_STEP_HEIGHT_MAX_M, "m",
      "step height Hs (paper: 0.09)"),
    D("gait.step_length_m", step_length_m, 0.0, 0.0, 0.40, "m",
      "step length Ls; 0 = derived as speed * duty / frequency (the paper's 5 cm does not fit "
      "0.1 m/s, 1.7 Hz and a trot's duty 0.5: see docs/closed-loop.md)"),
    D("gait.frequency_hz", frequency_hz, 1.7, 0.3, 3.0, "Hz", "step frequency (paper: 1.7)"),
    D("gait.duty_factor", duty_factor, 0.5, 0.3, 0.9, "",
      "stance fraction of the cycle (trot: 0.5)"),
    B("gait.reflex_enable", reflex_enable, 1, "elevator reflex on (1) or off (0) at start-up"),
    B("gait.adapt_enable", adapt_enable, 0,
      "ellipse origins and trunk height follow the terrain elevation estimated blind from the "
      "stance feet (1); 0 = the paper (origins fixed, ellipses cut at touchdown)"),
    D("gait.start_blend_s", start_blend_s, 0.5, 0.0, 5.0, "s",
      "blend from the stand pose into the CPG reference when the trot starts"),
    D("gait.heading_kp_m_s_rad", heading_kp_m_s_rad, 0.3, 0.0, 2.0, "m/s per rad",
      "heading hold: the stance feet of the side the trunk turned towards move back this much "
      "faster (the others slower) per rad of IMU yaw from the heading at the trot start "
      "(without it the trot turned about 85 deg in a minute); 0 = off"),
    D("limits.speed_min_m_s", speed_min_m_s, 0.0, 0.0, 1.0, "m/s",
      "operator speed range, lower end"),
    D("limits.speed_max_m_s", speed_max_m_s, 0.3, 0.0, 1.0, "m/s",
      "operator speed range, upper end"),
    D("limits.step_height_min_m", step_height_min_m, 0.05, CPG_STEP_HEIGHT_MIN_M,
      CPG_STEP_HEIGHT_MAX_M, "m", "operator Hs range, lower (the envelope's: docs/envelope.md)"),
    D("limits.step_height_max_m", step_height_max_m, 0.10, CPG_STEP_HEIGHT_MIN_M,
      CPG_STEP_HEIGHT_MAX_M, "m", "operator Hs range, upper (the envelope's: docs/envelope.md)"),
    D("limits.step_length_min_m", step_length_min_m, 0.0, 0.0, 0.40, "m",
      "operator Ls range, lower (0 is always accepted: derived)"),
    D("limits.step_length_max_m", step_length_max_m, 0.15, 0.0, 0.40, "m",
      "operator Ls range, upper"),
    D("limits.frequency_min_hz", frequency_min_hz, 1.3, 0.3, 3.0, "Hz",
      "operator frequency range, lower (below about 1.08 Hz a duty-0.5 trot fell on flat ground: 6 "
      "of 6 samples; docs/envelope.md)"),
    D("limits.frequency_max_hz", frequency_max_hz, 2.5, 0.3, 3.0, "Hz",
      "operator frequency range, upper"),
    D("posture.stand_height_m", stand_height_m, 0.57, 0.35, 0.70, "m",
      "ellipse origin depth: hip (HAA axis) to foot centre, vertical"),
    D("posture.stand_x_m", stand_x_m, 0.0, -0.2, 0.2, "m", "ellipse origin x relative to the hip"),
    D("posture.stand_y_m", stand_y_m, 0.12, -0.1, 0.3, "m", "foot y outward of the hip"),
    D("posture.stand_ramp_s", stand_ramp_s, 1.0, 0.0, 10.0, "s",
      "time to blend from the measured pose to the stand pose in idle"),
    PARAM_DEG(ctl_config_t, "safety.tilt_deg", safe_tilt_rad, 30.0, 5.0, 90.0,
              "|roll| or |pitch| beyond this: safe state (damping)"),
    PARAM_END,
};
#undef D
#undef B

/* ctl's own rules across keys. */
static int check_ctl(const ctl_config_t *cfg, char *err, size_t n);

/* One group of keys per module: its table, where its config lives in ctl_config_t, its check
 * and its defaults. Adding a module adds one MODULE() and one GROUP() line here (a swing
 * modifier: neither, its line in TROT_MODS, firmware/trot.h, does both). */
#define MODULE(m)                                                                                  \
    static int check_##m(const ctl_config_t *c, char *e, size_t n)                                 \
    {                                                                                              \
        return m##_check_config(&c->m, e, n);                                                      \
    }                                                                                              \
    static void default_##m(ctl_config_t *c)                                                       \
    {                                                                                              \
        m##_default_config(&c->m);                                                                 \
    }
MODULE(cpg)
MODULE(grf)
MODULE(trunk)
MODULE(jctl)
MODULE(contact)
MODULE(plaus)
MODULE(effect)
#define MOD_MODULE(m, type) MODULE(m)
TROT_MODS(MOD_MODULE) /* the trot's swing modifiers (firmware/trot.h) */
#undef MOD_MODULE
#undef MODULE

static void default_ctl(ctl_config_t *c)
{
    param_defaults(c, ctl_params);
}

typedef struct {
    const param_t *params;
    size_t offset; /* of the module's config in ctl_config_t */
    int (*check)(const ctl_config_t *cfg, char *err, size_t n);
    void (*defaults)(ctl_config_t *cfg);
} group_t;

#define GROUP(m)                                                                                   \
    {                                                                                              \
        m##_params, offsetof(ctl_config_t, m), check_##m, default_##m                              \
    }
static const group_t groups[] = {
    {ctl_params, 0, check_ctl, default_ctl},
    GROUP(cpg),
    GROUP(contact),
#define MOD_GROUP(m, type) GROUP(m),
    TROT_MODS(MOD_GROUP)
#undef MOD_GROUP
        GROUP(trunk),
    GROUP(grf),
    GROUP(jctl),
    GROUP(plaus),
    GROUP(effect),
};
#undef GROUP
enum { N_GROUPS = (int)(sizeof groups / sizeof groups[0]), MAX_KEYS = 160 };

/* The module config of group g inside cfg. */
static void *base(ctl_config_t *cfg, const group_t *g)
{
    return (char *)cfg + g->offset;
}

static const void *base_c(const ctl_config_t *cfg, const group_t *g)
{
    return (const char *)cfg + g->offset;
}

void ctl_default_config(ctl_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    for (int g = 0; g < N_GROUPS; g++) {
        groups[g].defaults(cfg);
    }
}

static int check_pair(double lo, double hi, const char *klo, const char *khi, char *err, size_t n)
{
    if (lo > hi) {
        ctl_set_err(err, n, "%s (%g) is above %s (%g)", klo, lo, khi, hi);
        return -EINVAL;
    }
    return 0;
}

static int check_ctl(const ctl_config_t *cfg, char *err, size_t n)
{
    if (param_check(cfg, ctl_params, err, n) ||
        check_pair(cfg->speed_min_m_s, cfg->speed_max_m_s, "limits.speed_min_m_s",
                   "limits.speed_max_m_s", err, n) ||
        check_pair(cfg->step_height_min_m, cfg->step_height_max_m, "limits.step_height_min_m",
                   "limits.step_height_max_m", err, n) ||
        check_pair(cfg->step_length_min_m, cfg->step_length_max_m, "limits.step_length_min_m",
                   "limits.step_length_max_m", err, n) ||
        check_pair(cfg->frequency_min_hz, cfg->frequency_max_hz, "limits.frequency_min_hz",
                   "limits.frequency_max_hz", err, n)) {
        return -EINVAL;
    }
    /* The start-up gait must itself be a command the operator could give. */
    const struct {
        double v, lo, hi;
        const char *key;
    } in_range[] = {
        {cfg->speed_m_s, cfg->speed_min_m_s, cfg->speed_max_m_s, "gait.speed_m_s"},
        {cfg->step_height_m, cfg->step_height_min_m, cfg->step_height_max_m, "gait.step_height_m"},
        {cfg->frequency_hz, cfg->frequency_min_hz, cfg->frequency_max_hz, "gait.frequency_hz"},
    };
    for (size_t i = 0; i < sizeof in_range / sizeof in_range[0]; i++) {
        if (in_range[i].v < in_range[i].lo || in_range[i].v > in_range[i].hi) {
            ctl_set_err(err, n, "%s = %g: outside its limits [%g, %g]", in_range[i].key,
                        in_range[i].v, in_range[i].lo, in_range[i].hi);
            return -EINVAL;
        }
    }
    if (cfg->step_length_m != 0.0 && (cfg->step_length_m < cfg->step_length_min_m ||
                                      cfg->step_length_m > cfg->step_length_max_m)) {
        ctl_set_err(err, n, "gait.step_length_m = %g: outside its limits [%g, %g]",
                    cfg->step_length_m, cfg->step_length_min_m, cfg->step_length_max_m);
        return -EINVAL;
    }
    return 0;
}

int ctl_check_config(const ctl_config_t *cfg, char *err, size_t n)
{
    if (!cfg) {
        ctl_set_err(err, n, "no config");
        return -EINVAL;
    }
    /* every key's range first (so a key out of its range is named as such), then each
     * module's rules across its fields */
    for (int g = 0; g < N_GROUPS; g++) {
        if (param_check(base_c(cfg, &groups[g]), groups[g].params, err, n)) {
            return -EINVAL;
        }
    }
    for (int g = 0; g < N_GROUPS; g++) {
        if (groups[g].check(cfg, err, n)) {
            return -EINVAL;
        }
    }
    return 0;
}

/* The key named by name[0..len), its group in *g and its index among all keys in *idx. */
static const param_t *find_key(const char *name, size_t len, int *g, int *idx)
{
    int k = 0;
    for (int i = 0; i < N_GROUPS; i++) {
        for (const param_t *p = groups[i].params; p->key; p++, k++) {
            if (strlen(p->key) == len && memcmp(p->key, name, len) == 0) {
                *g = i;
                *idx = k;
                return p;
            }
        }
    }
    return NULL;
}

/* Edit distance of a[0..la) and b (at most 63 characters each; longer: "far"). */
static int edit_distance(const char *a, size_t la, const char *b)
{
    enum { W = 64 };
    size_t lb = strlen(b);
    if (la >= W || lb >= W) {
        return W;
    }
    int row[W], prev[W];
    for (size_t j = 0; j <= lb; j++) {
        prev[j] = (int)j;
    }
    for (size_t i = 1; i <= la; i++) {
        row[0] = (int)i;
        for (size_t j = 1; j <= lb; j++) {
            int sub = prev[j - 1] + (a[i - 1] != b[j - 1]);
            int del = prev[j] + 1, ins = row[j - 1] + 1;
            row[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
        }
        memcpy(prev, row, sizeof(int) * (lb + 1));
    }
    return prev[lb];
}

/* The known key nearest to name[0..len) if it is a likely typo (a quarter of it, at least 2
 * edits), else NULL. */
static const char *nearest_key(const char *name, size_t len)
{
    const char *best = NULL;
    int best_d = 1 << 20;
    for (int i = 0; i < N_GROUPS; i++) {
        for (const param_t *p = groups[i].params; p->key; p++) {
            int d = edit_distance(name, len, p->key);
            if (d < best_d) {
                best_d = d;
                best = p->key;
            }
        }
    }
    int limit = (int)len / 4 > 2 ? (int)len / 4 : 2;
    return best_d <= limit ? best : NULL;
}

static int is_space(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r';
}

/* One line's `key = value` (comment and blanks already stripped), onto *cfg; seen[] holds the
 * line each key was given on (0: not yet). */
static int parse_line(ctl_config_t *cfg, char *s, int line_no, int seen[MAX_KEYS], char *err,
                      size_t n)
{
    char *eq = strchr(s, '=');
    if (!eq) {
        ctl_set_err(err, n, "line %d: expected 'key = value', got '%s'", line_no, s);
        return -EINVAL;
    }
    char *kend = eq;
    while (kend > s && is_space(kend[-1])) {
        kend--;
    }
    char *val = eq + 1;
    while (is_space(*val)) {
        val++;
    }
    int g = 0, idx = 0;
    const param_t *k = find_key(s, (size_t)(kend - s), &g, &idx);
    if (!k) {
        const char *near = nearest_key(s, (size_t)(kend - s));
        *kend = '\0';
        if (near) {
            ctl_set_err(err, n, "line %d: unknown key '%s' (did you mean '%s'?)", line_no, s, near);
        } else {
            ctl_set_err(err, n, "line %d: unknown key '%s'", line_no, s);
        }
        return -EINVAL;
    }
    if (idx >= MAX_KEYS) { /* a table grew past MAX_KEYS: raise it */
        ctl_set_err(err, n, "line %d: %s: more than %d keys known", line_no, k->key, MAX_KEYS);
        return -EINVAL;
    }
    if (seen[idx]) {
        ctl_set_err(err, n, "line %d: %s given twice (first on line %d)", line_no, k->key,
                    seen[idx]);
        return -EINVAL;
    }
    seen[idx] = line_no;
    if (*val == '\0') {
        ctl_set_err(err, n, "line %d: %s: missing value", line_no, k->key);
        return -EINVAL;
    }
    errno = 0;
    char *end = NULL;
    double v = strtod(val, &end);
    /* decimal only: strtod also reads hex floats ("0x1p4" is 16), which no config means */
    if (errno != 0 || end == val || *end != '\0' || !isfinite(v) ||
        val[strspn(val, "0123456789+-.eE")] != '\0') {
        ctl_set_err(err, n, "line %d: %s: bad value '%s' (a decimal number)", line_no, k->key, val);
        return -EINVAL;
    }
    if (param_valid(k, v)) {
        if (k->type == PARAM_BOOL) {
            ctl_set_err(err, n, "line %d: %s: bad value '%s' (0 or 1)", line_no, k->key, val);
        } else {
            ctl_set_err(err, n, "line %d: %s: bad value '%s' (range [%g, %g]%s)", line_no, k->key,
                        val, k->min, k->max, k->type == PARAM_INT ? ", whole numbers" : "");
        }
        return -EINVAL;
    }
    param_put(base(cfg, &groups[g]), k, v);
    return 0;
}

int ctl_config_parse(ctl_config_t *cfg, const char *text, char *err, size_t n)
{
    if (!cfg || !text) {
        ctl_set_err(err, n, "no config or no text");
        return -EINVAL;
    }
    ctl_config_t tmp = *cfg; /* all or nothing */
    int seen[MAX_KEYS] = {0};
    int line_no = 0;
    const char *p = text;
    while (*p) {
        line_no++;
        const char *eol = strchr(p, '\n');
        size_t len = eol ? (size_t)(eol - p) : strlen(p);
        char line[512];
        if (len >= sizeof line) {
            ctl_set_err(err, n, "line %d: too long", line_no);
            return -EINVAL;
        }
        memcpy(line, p, len);
        line[len] = '\0';
        p = eol ? eol + 1 : p + len;
        char *hash = strchr(line, '#');
        if (hash) {
            *hash = '\0';
        }
        char *s = line;
        while (is_space(*s)) {
            s++;
        }
        size_t sl = strlen(s);
        while (sl > 0 && is_space(s[sl - 1])) {
            s[--sl] = '\0';
        }
        if (sl > 0 && parse_line(&tmp, s, line_no, seen, err, n)) {
            return -EINVAL;
        }
    }
    int rc = ctl_check_config(&tmp, err, n);
    if (rc) {
        return rc;
    }
    *cfg = tmp;
    return 0;
}

/* snprintf into buf at *used, tracking the total length needed even past n. */
__attribute__((format(printf, 4, 5))) static void emit(char *buf, size_t n, size_t *used,
                                                       const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *dst = (buf && *used < n) ? buf + *used : NULL;
    size_t room = (buf && *used < n) ? n - *used : 0;
    int w = vsnprintf(dst, room, fmt, ap);
    va_end(ap);
    if (w > 0) {
        *used += (size_t)w;
    }
}

static size_t section_len(const char *key)
{
    const char *dot = strchr(key, '.');
    return dot ? (size_t)(dot - key) : 0;
}

static void emit_key(const ctl_config_t *cfg, const group_t *g, const param_t *k, char *buf,
                     size_t n, size_t *used)
{
    const void *mod = base_c(cfg, g);
    if (k->type == PARAM_BOOL) {
        emit(buf, n, used, "# %s (0 or 1)\n%s = %d\n", k->doc, k->key, (int)param_get(mod, k));
        return;
    }
    /* Shortest form that reads back to the same field: a file written from a config parses to
     * exactly that config. */
    double v = param_get(mod, k);
    char num[32];
    snprintf(num, sizeof num, "%.15g", v);
    if (!param_same(mod, k, strtod(num, NULL))) {
        snprintf(num, sizeof num, "%.17g", v);
    }
    emit(buf, n, used, "# %s%s%s [%g, %g]%s\n%s = %s\n", k->doc, k->unit[0] ? ", " : "", k->unit,
         k->min, k->max, k->type == PARAM_INT ? ", whole numbers" : "", k->key, num);
}

int ctl_config_format(const ctl_config_t *cfg, char *buf, size_t n)
{
    size_t used = 0;
    if (buf && n > 0) {
        buf[0] = '\0';
    }
    emit(buf, n, &used,
         "# hyqctl configuration: `key = value`, '#' starts a comment. Unknown keys, keys given\n"
         "# twice and out-of-range values are refused with the key named. Defaults: the paper's\n"
         "# experiment (Focchi et al., trot 0.1 m/s, Hs 9 cm, 1.7 Hz, r_max 13 cm, 135 deg) and\n"
         "# what was measured since (docs/closed-loop.md). Generated: hyqctl --print-config.\n");
    /* Sections in the order they first appear; each with all its keys, whichever module's. */
    for (int g = 0; g < N_GROUPS; g++) {
        for (const param_t *k = groups[g].params; k->key; k++) {
            size_t sl = section_len(k->key);
            int first = 1;
            for (int h = 0; h <= g && first; h++) {
                for (const param_t *q = groups[h].params; q->key && q != k; q++) {
                    if (section_len(q->key) == sl && strncmp(q->key, k->key, sl) == 0) {
                        first = 0;
                        break;
                    }
                }
            }
            if (!first) {
                continue;
            }
            emit(buf, n, &used, "\n# ---- %.*s\n", (int)sl, k->key);
            for (int h = g; h < N_GROUPS; h++) {
                for (const param_t *q = h == g ? k : groups[h].params; q->key; q++) {
                    if (section_len(q->key) == sl && strncmp(q->key, k->key, sl) == 0) {
                        emit_key(cfg, &groups[h], q, buf, n, &used);
                    }
                }
            }
        }
    }
    return used > (size_t)0x7fffffff ? 0x7fffffff : (int)used;
}
