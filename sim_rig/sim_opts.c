/* Option tables: getopt, --help, --list-options and recorded values from one table. See
 * sim_rig/sim_opts.h. */
#include "sim_rig/sim_opts.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sim_rig/sim.h"

#define DOMAIN(field) offsetof(hyq_sim_config_t, field)

/* The physical domain. Defaults are hyq_sim_config_default()'s (test_sim_opts checks that they
 * agree); the ranges are what the rig is meant for, wider than any envelope of the controller.
 * JSON keys are the config field names. */
const sim_opt_t sim_opt_domain[] = {
    {"friction", SIM_OPT_NUMBER, DOMAIN(friction_mu), 0.8, 0.0, 3.0, 0, "MU",
     "Coulomb friction coefficient of every contact (ground and platform)", "friction_mu", 0},
    {"payload", SIM_OPT_NUMBER, DOMAIN(payload_kg), 0.0, 0.0, 40.0, 0, "KG",
     "mass of a rigid box fixed to the trunk (0.3 x 0.3 x 0.15 m, its inertia added; no "
     "collision shape)",
     "payload_kg", 0},
    {"payload-x", SIM_OPT_NUMBER, DOMAIN(payload_x_m), 0.0, -0.5, 0.5, 0, "M",
     "payload centre from the trunk's COM along the trunk's x (forward)", "payload_x_m", 0},
    {"payload-y", SIM_OPT_NUMBER, DOMAIN(payload_y_m), 0.0, -0.2, 0.2, 0, "M",
     "payload centre from the trunk's COM along the trunk's y (left)", "payload_y_m", 0},
    {"payload-z", SIM_OPT_NUMBER, DOMAIN(payload_z_m), 0.0, -0.1, 0.3, 0, "M",
     "payload centre from the trunk's COM along the trunk's z (up)", "payload_z_m", 0},
    {"obstacle-yaw", SIM_OPT_NUMBER, DOMAIN(obstacle_yaw_deg), 0.0, -45.0, 45.0, 0, "DEG",
     "platform turned about the vertical through the point where the trunk's path (y = 0) "
     "meets its face; positive counter-clockwise seen from above (the face's left end comes "
     "nearer)",
     "obstacle_yaw_deg", 0},
    {"noise-scale", SIM_OPT_NUMBER, DOMAIN(noise_scale), 1.0, 0.0, 10.0, 0, "X",
     "factor on every sensor noise standard deviation (0: exact sensors)", "noise_scale", 0},
    {"noise-q", SIM_OPT_NUMBER, DOMAIN(noise_q_rad), 1e-4, 0.0, 0.1, 0, "RAD",
     "joint position noise sd", "noise_q_rad", 0},
    {"noise-qd", SIM_OPT_NUMBER, DOMAIN(noise_qd_rad_s), 5e-3, 0.0, 1.0, 0, "RAD/S",
     "joint velocity noise sd", "noise_qd_rad_s", 0},
    {"noise-tau", SIM_OPT_NUMBER, DOMAIN(noise_tau_nm), 0.5, 0.0, 20.0, 0, "NM",
     "joint torque noise sd", "noise_tau_nm", 0},
    {"noise-imu-angle", SIM_OPT_NUMBER, DOMAIN(noise_imu_angle_rad), 1e-3, 0.0, 0.1, 0, "RAD",
     "IMU orientation noise sd, per axis", "noise_imu_angle_rad", 0},
    {"noise-gyro", SIM_OPT_NUMBER, DOMAIN(noise_gyro_rad_s), 5e-3, 0.0, 1.0, 0, "RAD/S",
     "IMU angular rate noise sd", "noise_gyro_rad_s", 0},
    {"noise-acc", SIM_OPT_NUMBER, DOMAIN(noise_acc_m_s2), 0.05, 0.0, 5.0, 0, "M/S2",
     "IMU acceleration noise sd", "noise_acc_m_s2", 0},
    {"valve-tau", SIM_OPT_NUMBER, DOMAIN(valve_time_constant_s), 0.005, 0.0, 0.1, 0, "S",
     "valve lag: time constant of the first-order lag from commanded to applied torque",
     "valve_time_constant_s", 0},
    {"contact-stiffness", SIM_OPT_NUMBER, DOMAIN(contact_stiffness_n_m), 5e5, 1e3, 1e8, 0, "N/M",
     "contact spring, per contact point", "contact_stiffness_n_m", 0},
    {"contact-damping", SIM_OPT_NUMBER, DOMAIN(contact_damping_n_s_m), 2e3, 0.0, 1e5, 0, "N.S/M",
     "contact damper, per contact point", "contact_damping_n_s_m", 0},
};
const size_t sim_opt_domain_n = sizeof sim_opt_domain / sizeof sim_opt_domain[0];

/* The rig's terrain, start and timing, as hyq-sim takes them (hyq-trial sets these itself, with
 * defaults of its own). Not recorded through the table: the grading's JSON has the obstacle and
 * the start. */
const sim_opt_t sim_opt_rig[] = {
    {"obstacle-height", SIM_OPT_NUMBER, DOMAIN(obstacle_height_m), 0.0, 0.0,
     HYQ_SIM_OBSTACLE_HEIGHT_MAX_M, 0, "M", "platform height, 0 = flat ground", NULL, 0},
    {"obstacle-distance", SIM_OPT_NUMBER, DOMAIN(obstacle_distance_m), 1.0, -100.0, 100.0, 0, "M",
     "world x of the platform's front face", NULL, 0},
    {"obstacle-width", SIM_OPT_NUMBER, DOMAIN(obstacle_width_m), 2.0, 0.0, 100.0, SIM_OPT_MIN_OPEN,
     "M", "platform width", NULL, 0},
    {"obstacle-length", SIM_OPT_NUMBER, DOMAIN(obstacle_length_m), 5.0, 0.0, 1000.0,
     SIM_OPT_MIN_OPEN, "M", "platform length", NULL, 0},
    {"seed", SIM_OPT_U64, DOMAIN(seed), 1.0, 0.0, INFINITY, 0, "N",
     "noise seed; given, it also draws a start offset in [0, start-x-span)", NULL, 0},
    {"start-x", SIM_OPT_NUMBER, DOMAIN(start_x_m), 0.0, -100.0, 100.0, 0, "M",
     "trunk start x (given, no seeded offset)", NULL, 0},
    {"drop", SIM_OPT_NUMBER, DOMAIN(start_drop_m), 0.0, 0.0, 2.0, 0, "M",
     "start this much above the standing height", NULL, 0},
    {"safe-damping", SIM_OPT_NUMBER, DOMAIN(safe_damping_nm_s_rad), 50.0, 0.0, 1e4, 0, "NM.S/RAD",
     "valve safe-state damping", NULL, 0},
    {"substeps", SIM_OPT_INT, DOMAIN(physics_substeps), 1.0, 1.0, 100.0, 0, "N",
     "physics steps per control period", NULL, 0},
    {"period", SIM_OPT_NUMBER, DOMAIN(control_period_s), 0.001, 0.0, 0.1, SIM_OPT_MIN_OPEN, "S",
     "control period", NULL, 0},
};
const size_t sim_opt_rig_n = sizeof sim_opt_rig / sizeof sim_opt_rig[0];

int sim_opt_find(const sim_opt_t *opts, size_t n, const char *name)
{
    for (size_t i = 0; i < n; i++) {
        if (!strcmp(opts[i].name, name)) {
            return (int)i;
        }
    }
    return -1;
}

static void *field(void *base, const sim_opt_t *o)
{
    return (char *)base + o->offset;
}

static const void *cfield(const void *base, const sim_opt_t *o)
{
    return (const char *)base + o->offset;
}

static int has_value(const sim_opt_t *o)
{
    return o->type != SIM_OPT_FLAG && o->type != SIM_OPT_ACTION;
}

static int is_numeric(const sim_opt_t *o)
{
    return o->type == SIM_OPT_NUMBER || o->type == SIM_OPT_INT || o->type == SIM_OPT_I64 ||
           o->type == SIM_OPT_U64;
}

void sim_opt_format_number(double v, char *buf, size_t len)
{
    if (!isfinite(v)) {
        snprintf(buf, len, "null");
        return;
    }
    /* Plain decimals for everyday magnitudes (20, not 2e+01), exponents beyond them. */
    const double a = fabs(v);
    const int plain = a == 0.0 || (a >= 1e-4 && a < 1e6);
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, len, "%.*g", p, v);
        if (strtod(buf, NULL) == v && (!plain || !strchr(buf, 'e') || p == 17)) {
            return;
        }
    }
}

static int in_range(const sim_opt_t *o, double v)
{
    const int lo_ok = (o->bounds & SIM_OPT_MIN_OPEN) ? v > o->min : v >= o->min;
    const int hi_ok = (o->bounds & SIM_OPT_MAX_OPEN) ? v < o->max : v <= o->max;
    return lo_ok && hi_ok;
}

/* "[0, 3]", "(0, 0.1]", ">= 0", "> 0", "<= 5" or "" (unbounded). */
static void range_text(const sim_opt_t *o, char *buf, size_t len)
{
    char lo[32], hi[32];
    sim_opt_format_number(o->min, lo, sizeof lo);
    sim_opt_format_number(o->max, hi, sizeof hi);
    const int lo_open = (o->bounds & SIM_OPT_MIN_OPEN) != 0;
    const int hi_open = (o->bounds & SIM_OPT_MAX_OPEN) != 0;
    if (isfinite(o->min) && isfinite(o->max)) {
        snprintf(buf, len, "%c%s, %s%c", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
    } else if (isfinite(o->min)) {
        snprintf(buf, len, "%s %s", lo_open ? ">" : ">=", lo);
    } else if (isfinite(o->max)) {
        snprintf(buf, len, "%s %s", hi_open ? "<" : "<=", hi);
    } else {
        buf[0] = '\0';
    }
}

/* What a value must be, for error messages: "a number in [0, 3]". */
static void expect_text(const sim_opt_t *o, char *buf, size_t len)
{
    char r[80];
    range_text(o, r, sizeof r);
    const char *what = o->type == SIM_OPT_NUMBER ? "a number" : "an integer";
    switch (o->type) {
    case SIM_OPT_ONOFF: snprintf(buf, len, "on or off"); break;
    case SIM_OPT_STRING: snprintf(buf, len, "a non-empty string"); break;
    default:
        if (r[0] == '\0') {
            snprintf(buf, len, "%s", what);
        } else if (r[0] == '[' || r[0] == '(') {
            snprintf(buf, len, "%s in %s", what, r);
        } else {
            snprintf(buf, len, "%s %s", what, r);
        }
        break;
    }
}

int sim_opt_parse_value(const sim_opt_t *o, const char *arg, void *base, char *msg, size_t msg_len)
{
    int ok = 0;
    char *end = NULL;
    errno = 0;
    switch (o->type) {
    case SIM_OPT_NUMBER: {
        const double v = strtod(arg, &end);
        ok = errno == 0 && end != arg && *end == '\0' && isfinite(v) && in_range(o, v);
        if (ok) {
            *(double *)field(base, o) = v;
        }
        break;
    }
    case SIM_OPT_INT:
    case SIM_OPT_I64: {
        const long long v = strtoll(arg, &end, 10);
        ok = errno == 0 && end != arg && *end == '\0' && in_range(o, (double)v);
        if (ok && o->type == SIM_OPT_INT) {
            ok = v >= INT32_MIN && v <= INT32_MAX;
            if (ok) {
                *(int *)field(base, o) = (int)v;
            }
        } else if (ok) {
            *(int64_t *)field(base, o) = (int64_t)v;
        }
        break;
    }
    case SIM_OPT_U64: {
        /* strtoull takes "-3" as a huge number: a sign is refused outright. */
        const unsigned long long v = strtoull(arg, &end, 10);
        ok = errno == 0 && end != arg && *end == '\0' && arg[0] >= '0' && arg[0] <= '9' &&
             in_range(o, (double)v);
        if (ok) {
            *(uint64_t *)field(base, o) = (uint64_t)v;
        }
        break;
    }
    case SIM_OPT_ONOFF:
        if (!strcmp(arg, "on") || !strcmp(arg, "1")) {
            *(int *)field(base, o) = 1;
            ok = 1;
        } else if (!strcmp(arg, "off") || !strcmp(arg, "0")) {
            *(int *)field(base, o) = 0;
            ok = 1;
        }
        break;
    case SIM_OPT_STRING:
        ok = arg[0] != '\0';
        if (ok) {
            *(const char **)field(base, o) = arg;
        }
        break;
    case SIM_OPT_FLAG:
    case SIM_OPT_ACTION: ok = 1; break;
    }
    if (!ok && msg && msg_len > 0) {
        expect_text(o, msg, msg_len);
    }
    return ok ? 0 : -1;
}

int sim_opt_check(const sim_opt_group_t *groups, size_t n_groups, char *msg, size_t msg_len)
{
    const char *bad = NULL;
    const char *who = "";
    size_t total = 0;
    for (size_t g = 0; g < n_groups && !bad; g++) {
        total += groups[g].n;
        for (size_t i = 0; i < groups[g].n && !bad; i++) {
            const sim_opt_t *o = &groups[g].opts[i];
            who = o->name ? o->name : "(no name)";
            if (!o->name || !o->name[0] || o->name[0] == '-' || strchr(o->name, '=')) {
                bad = "a name without dashes or '=' is needed";
            } else if (!o->help) {
                bad = "no help text";
            } else if (o->type == SIM_OPT_ACTION &&
                       (o->action <= 0 || o->offset != SIM_OPT_NO_OFFSET)) {
                bad = "an action needs a code > 0 and no storage";
            } else if (o->type != SIM_OPT_ACTION &&
                       (o->offset == SIM_OPT_NO_OFFSET || !groups[g].base)) {
                bad = "no storage for its value";
            } else if (has_value(o) && (!o->unit || !o->unit[0])) {
                bad = "a value needs a unit or word for --help";
            } else if (is_numeric(o) && (isnan(o->min) || isnan(o->max) || o->min > o->max)) {
                bad = "min > max";
            } else if (is_numeric(o) && !isnan(o->def) && !in_range(o, o->def)) {
                bad = "the default is outside the range";
            } else if (o->type == SIM_OPT_ONOFF && !isnan(o->def) && o->def != 0.0 &&
                       o->def != 1.0) {
                bad = "an on|off default is 0 or 1";
            }
            for (size_t h = 0; h <= g && !bad; h++) {
                const size_t end = h == g ? i : groups[h].n;
                for (size_t k = 0; k < end && !bad; k++) {
                    const sim_opt_t *p = &groups[h].opts[k];
                    if (!strcmp(p->name, o->name)) {
                        bad = "the name is used twice";
                    } else if (o->json && p->json && !strcmp(p->json, o->json)) {
                        bad = "the JSON key is used twice";
                    }
                }
            }
        }
    }
    if (!bad && total > SIM_OPT_MAX) {
        bad = "more options than SIM_OPT_MAX";
        who = "(all)";
    }
    if (msg && msg_len > 0) {
        if (bad) {
            snprintf(msg, msg_len, "option table: --%s: %s", who, bad);
        } else {
            snprintf(msg, msg_len, "ok");
        }
    }
    return bad ? -1 : 0;
}

void sim_opt_set_defaults(const sim_opt_group_t *g)
{
    for (size_t i = 0; i < g->n; i++) {
        const sim_opt_t *o = &g->opts[i];
        if (o->offset == SIM_OPT_NO_OFFSET || !g->base) {
            continue;
        }
        void *p = field(g->base, o);
        switch (o->type) {
        case SIM_OPT_NUMBER: *(double *)p = o->def; break;
        case SIM_OPT_INT:
            if (!isnan(o->def)) {
                *(int *)p = (int)o->def;
            }
            break;
        case SIM_OPT_I64:
            if (!isnan(o->def)) {
                *(int64_t *)p = (int64_t)o->def;
            }
            break;
        case SIM_OPT_U64:
            if (!isnan(o->def)) {
                *(uint64_t *)p = (uint64_t)o->def;
            }
            break;
        case SIM_OPT_ONOFF: *(int *)p = isnan(o->def) ? -1 : (int)o->def; break;
        case SIM_OPT_STRING: *(const char **)p = NULL; break;
        case SIM_OPT_FLAG: *(int *)p = 0; break;
        case SIM_OPT_ACTION: break;
        }
    }
}

/* getopt's table over every group's options: long option k is groups[grp[k]].opts[ent[k]],
 * returned as 1000 + k. -h is --help, when a group has an action called help; --lcm is also LCM's
 * own tools' -l/--lcm-url (the two short options). */
typedef struct {
    struct option lo[SIM_OPT_MAX + 2];
    size_t grp[SIM_OPT_MAX], ent[SIM_OPT_MAX];
    size_t n;
    int help_k, lcm_k;
    char shorts[8];
} getopt_table_t;

static void build_table(getopt_table_t *t, const sim_opt_group_t *groups, size_t n_groups)
{
    t->n = 0;
    t->help_k = t->lcm_k = -1;
    for (size_t g = 0; g < n_groups; g++) {
        for (size_t i = 0; i < groups[g].n; i++) {
            const sim_opt_t *o = &groups[g].opts[i];
            const int k = (int)t->n;
            t->lo[k] = (struct option){o->name, has_value(o) ? required_argument : no_argument,
                                       NULL, 1000 + k};
            t->grp[k] = g;
            t->ent[k] = i;
            t->help_k = !strcmp(o->name, "help") && o->type == SIM_OPT_ACTION ? k : t->help_k;
            t->lcm_k = !strcmp(o->name, "lcm") && has_value(o) ? k : t->lcm_k;
            t->n++;
        }
    }
    size_t n_lo = t->n;
    if (t->lcm_k >= 0) {
        t->lo[n_lo++] = (struct option){"lcm-url", required_argument, NULL, 1000 + t->lcm_k};
    }
    t->lo[n_lo] = (struct option){NULL, 0, NULL, 0};
    snprintf(t->shorts, sizeof t->shorts, "%s%s", t->help_k >= 0 ? "h" : "",
             t->lcm_k >= 0 ? "l:" : "");
}

int sim_opt_parse(const char *prog, const sim_opt_group_t *groups, size_t n_groups, int argc,
                  char **argv)
{
    char msg[200];
    if (sim_opt_check(groups, n_groups, msg, sizeof msg) != 0) {
        fprintf(stderr, "%s: %s\n", prog, msg);
        return -1;
    }
    getopt_table_t t;
    build_table(&t, groups, n_groups);
    struct option *lo = t.lo;
    size_t *grp = t.grp, *ent = t.ent;
    const size_t n = t.n;
    const int help_k = t.help_k, lcm_k = t.lcm_k;
    const char *shorts = t.shorts;
    for (size_t g = 0; g < n_groups; g++) {
        if (groups[g].given) {
            memset(groups[g].given, 0, groups[g].n);
        }
    }
    opterr = 0;
    optind = 0; /* glibc: start over (a second parse in one process) */
    for (;;) {
        int ch = getopt_long(argc, argv, shorts, lo, NULL);
        if (ch == -1) {
            break;
        }
        if (ch == 'h' && help_k >= 0) {
            ch = 1000 + help_k;
        }
        if (ch == 'l' && lcm_k >= 0) {
            ch = 1000 + lcm_k;
        }
        if (ch < 1000 || ch >= 1000 + (int)n) {
            if (optopt >= 1000 && optopt < 1000 + (int)n) {
                fprintf(stderr, "%s: --%s needs a value\n", prog, lo[optopt - 1000].name);
            } else {
                fprintf(stderr, "%s: unknown or ambiguous option %s (see --help)\n", prog,
                        optind > 0 && optind <= argc ? argv[optind - 1] : "?");
            }
            return -1;
        }
        const size_t k = (size_t)(ch - 1000);
        const sim_opt_group_t *g = &groups[grp[k]];
        const sim_opt_t *o = &g->opts[ent[k]];
        if (g->given) {
            g->given[ent[k]] = 1;
        }
        if (o->type == SIM_OPT_ACTION) {
            return o->action;
        }
        if (o->type == SIM_OPT_FLAG) {
            *(int *)field(g->base, o) = 1;
            continue;
        }
        if (sim_opt_parse_value(o, optarg, g->base, msg, sizeof msg) != 0) {
            fprintf(stderr, "%s: bad value for --%s: '%s' (%s)\n", prog, o->name, optarg, msg);
            return -1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (no positional arguments)\n", prog,
                argv[optind]);
        return -1;
    }
    return 0;
}

static void default_text(const sim_opt_t *o, char *buf, size_t len)
{
    buf[0] = '\0';
    if (isnan(o->def)) {
        return;
    }
    if (o->type == SIM_OPT_NUMBER || o->type == SIM_OPT_INT || o->type == SIM_OPT_I64 ||
        o->type == SIM_OPT_U64) {
        sim_opt_format_number(o->def, buf, len);
    } else if (o->type == SIM_OPT_ONOFF) {
        snprintf(buf, len, "%s", o->def != 0.0 ? "on" : "off");
    }
}

/* Help column and width: "  --contact-stiffness N/M  " fits in 28. */
enum { HELP_COL = 28, HELP_WIDTH = 99 };

void sim_opt_print_help(FILE *f, const sim_opt_group_t *groups, size_t n_groups)
{
    for (size_t g = 0; g < n_groups; g++) {
        if (groups[g].title) {
            fprintf(f, "%s\n", groups[g].title);
        }
        for (size_t i = 0; i < groups[g].n; i++) {
            const sim_opt_t *o = &groups[g].opts[i];
            char head[96];
            int col = snprintf(head, sizeof head, "  --%s%s%s", o->name, has_value(o) ? " " : "",
                               has_value(o) ? o->unit : "");
            fputs(head, f);
            char d[40], r[80], text[600];
            default_text(o, d, sizeof d);
            range_text(o, r, sizeof r);
            if (!is_numeric(o)) {
                r[0] = '\0';
            }
            if (d[0] && r[0]) {
                snprintf(text, sizeof text, "%s (default %s; %s)", o->help, d, r);
            } else if (d[0]) {
                snprintf(text, sizeof text, "%s (default %s)", o->help, d);
            } else if (r[0]) {
                snprintf(text, sizeof text, "%s (%s)", o->help, r);
            } else {
                snprintf(text, sizeof text, "%s", o->help);
            }
            /* The help starts at HELP_COL, at least two spaces after the option; words wrap at
             * HELP_WIDTH onto lines indented to HELP_COL (never starting with '-'). */
            if (col + 2 > HELP_COL) {
                fprintf(f, "\n%*s", HELP_COL, "");
            } else {
                fprintf(f, "%*s", HELP_COL - col, "");
            }
            col = HELP_COL;
            const char *w = text;
            int first = 1;
            while (*w) {
                const char *e = strchr(w, ' ');
                const int wl = e ? (int)(e - w) : (int)strlen(w);
                if (!first && col + 1 + wl > HELP_WIDTH && w[0] != '-') {
                    fprintf(f, "\n%*s", HELP_COL, "");
                    col = HELP_COL;
                    first = 1;
                }
                if (!first) {
                    fputc(' ', f);
                    col++;
                }
                fprintf(f, "%.*s", wl, w);
                col += wl;
                first = 0;
                w += wl;
                while (*w == ' ') {
                    w++;
                }
            }
            fputc('\n', f);
        }
    }
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        const unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') {
            fprintf(f, "\\%c", c);
        } else if (c < 0x20) {
            fprintf(f, "\\u%04x", c);
        } else {
            fputc(c, f);
        }
    }
    fputc('"', f);
}

static const char *json_type(const sim_opt_t *o)
{
    switch (o->type) {
    case SIM_OPT_NUMBER: return "number";
    case SIM_OPT_INT:
    case SIM_OPT_I64:
    case SIM_OPT_U64: return "int";
    case SIM_OPT_ONOFF: return "choice";
    case SIM_OPT_STRING: return "string";
    default: return "flag";
    }
}

int sim_opt_print_list(FILE *f, const sim_opt_group_t *groups, size_t n_groups)
{
    int first = 1;
    fputc('[', f);
    for (size_t g = 0; g < n_groups; g++) {
        for (size_t i = 0; i < groups[g].n; i++) {
            const sim_opt_t *o = &groups[g].opts[i];
            char num[40];
            fprintf(f, "%s\n {\"name\": ", first ? "" : ",");
            first = 0;
            json_string(f, o->name);
            fprintf(f, ", \"type\": \"%s\"", json_type(o));
            if (o->type == SIM_OPT_ONOFF) {
                fprintf(f, ", \"choices\": [\"on\", \"off\"]");
                if (!isnan(o->def)) {
                    fprintf(f, ", \"default\": \"%s\"", o->def != 0.0 ? "on" : "off");
                }
            }
            if (is_numeric(o)) {
                if (!isnan(o->def)) {
                    sim_opt_format_number(o->def, num, sizeof num);
                    fprintf(f, ", \"default\": %s", num);
                }
                if (isfinite(o->min)) {
                    sim_opt_format_number(o->min, num, sizeof num);
                    fprintf(f, ", \"min\": %s", num);
                    if (o->bounds & SIM_OPT_MIN_OPEN) {
                        fprintf(f, ", \"min_open\": true");
                    }
                }
                if (isfinite(o->max)) {
                    sim_opt_format_number(o->max, num, sizeof num);
                    fprintf(f, ", \"max\": %s", num);
                    if (o->bounds & SIM_OPT_MAX_OPEN) {
                        fprintf(f, ", \"max_open\": true");
                    }
                }
            }
            if (has_value(o)) {
                fprintf(f, ", \"unit\": ");
                json_string(f, o->unit);
            }
            fprintf(f, ", \"help\": ");
            json_string(f, o->help);
            if (o->json) {
                fprintf(f, ", \"json\": ");
                json_string(f, o->json);
            }
            if (groups[g].title) {
                fprintf(f, ", \"group\": ");
                json_string(f, groups[g].title);
            }
            fputc('}', f);
        }
    }
    fprintf(f, "\n]\n");
    return ferror(f) ? -1 : 0;
}

void sim_opt_values_jw(const sim_opt_t *opts, size_t n, const void *base, jw_t *w)
{
    for (size_t i = 0; i < n; i++) {
        const sim_opt_t *o = &opts[i];
        if (!o->json || o->offset == SIM_OPT_NO_OFFSET) {
            continue;
        }
        const void *p = cfield(base, o);
        char v[64];
        switch (o->type) {
        case SIM_OPT_NUMBER: sim_opt_format_number(*(const double *)p, v, sizeof v); break;
        case SIM_OPT_INT:
        case SIM_OPT_ONOFF:
        case SIM_OPT_FLAG: snprintf(v, sizeof v, "%d", *(const int *)p); break;
        case SIM_OPT_I64: snprintf(v, sizeof v, "%" PRId64, *(const int64_t *)p); break;
        case SIM_OPT_U64: snprintf(v, sizeof v, "%" PRIu64, *(const uint64_t *)p); break;
        default: snprintf(v, sizeof v, "null"); break; /* strings are not recorded this way */
        }
        jw_raw(w, o->json, v);
    }
}
