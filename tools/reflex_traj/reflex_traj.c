/* reflex-traj: prints the elevator-reflex trajectory computed by firmware/reflex.c as CSV.
 *
 *   reflex-traj --t-rfx S --r-max M --theta0 DEG --t-ret S --dt S [--duration S] [--r-end M]
 *
 * Header `t,r,theta_deg,x,z`, then one row per dt from t = 0 to the duration (default
 * 3 t_rfx) inclusive; x, z is P_rfx in the horizontal frame (m). The reflex ends as in the
 * controller, once r falls below r_end (default the firmware's) after the peak; later rows are
 * zero. Bad or missing values, unknown options: message naming the option on stderr, exit 2. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/reflex.h"

#define PI 3.14159265358979323846

static const char usage[] =
    "usage: reflex-traj --t-rfx S --r-max M --theta0 DEG --t-ret S --dt S [--duration S] "
    "[--r-end M]\n"
    "  --t-rfx S      settling time t_rfx, > 0\n"
    "  --r-max M      maximum retraction, > 0\n"
    "  --theta0 DEG   retraction direction from +x, in (0, 180]\n"
    "  --t-ret S      length of the retraction pulse, > 0\n"
    "  --dt S         sample period, > 0\n"
    "  --duration S   length of the output, >= dt (default 3 t_rfx)\n"
    "  --r-end M      end threshold on r, in (0, 0.01] (default the firmware's 1e-4)\n"
    "  -h, --help     this help, exit 0\n"
    "  --version      the version (git describe at build time), exit 0\n"
    "prints CSV t,r,theta_deg,x,z (s, m, deg, m, m), one row per dt from t = 0\n";

static int fail(const char *opt, const char *why)
{
    fprintf(stderr, "reflex-traj: %s: %s\n", opt, why);
    return 2;
}

/* Whole-string finite number, else 0. */
static int parse(const char *s, double *v)
{
    if (!s || !*s) {
        return 0;
    }
    char *end = NULL;
    errno = 0;
    double d = strtod(s, &end);
    if (errno || *end || !isfinite(d)) {
        return 0;
    }
    *v = d;
    return 1;
}

enum { T_RFX, R_MAX, THETA0, T_RET, DT, DURATION, R_END, N_OPT };
static const char *const names[N_OPT] = {"--t-rfx", "--r-max",    "--theta0", "--t-ret",
                                         "--dt",    "--duration", "--r-end"};

/* The options into val (have: given). -1: go on; otherwise the exit status (help, version:
 * 0; a bad or missing option: 2). */
static int parse_args(int argc, char **argv, double val[N_OPT], int have[N_OPT])
{
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            fputs(usage, stdout);
            return 0;
        }
        if (!strcmp(argv[i], "--version")) {
            printf("reflex-traj %s\n", HYQ_VERSION);
            return 0;
        }
        int k = -1;
        for (int j = 0; j < N_OPT; j++) {
            if (!strcmp(argv[i], names[j])) {
                k = j;
            }
        }
        if (k < 0) {
            fputs(usage, stderr);
            return fail(argv[i], "unknown option");
        }
        if (i + 1 >= argc) {
            return fail(names[k], "missing value");
        }
        if (!parse(argv[++i], &val[k])) {
            return fail(names[k], "not a finite number");
        }
        have[k] = 1;
    }
    for (int j = 0; j <= DT; j++) {
        if (!have[j]) {
            fputs(usage, stderr);
            return fail(names[j], "required");
        }
    }
    return -1;
}

/* The ranges of the values, and the number of rows past the first into *steps. -1: go on;
 * otherwise the exit status (2). */
static int check_values(const double val[N_OPT], const int have[N_OPT], double *steps)
{
    if (!(val[T_RFX] > 0)) {
        return fail(names[T_RFX], "must be > 0");
    }
    if (!(val[R_MAX] > 0)) {
        return fail(names[R_MAX], "must be > 0");
    }
    if (!(val[THETA0] > 0 && val[THETA0] <= 180)) {
        return fail(names[THETA0], "must be in (0, 180] degrees");
    }
    if (!(val[T_RET] > 0)) {
        return fail(names[T_RET], "must be > 0");
    }
    if (!(val[DT] > 0)) {
        return fail(names[DT], "must be > 0");
    }
    double duration = have[DURATION] ? val[DURATION] : 3.0 * val[T_RFX];
    if (have[DURATION] && !(duration >= val[DT])) {
        return fail(names[DURATION], "must be >= dt");
    }
    *steps = floor(duration / val[DT] + 1e-9);
    if (*steps > 1e7) {
        return fail(names[DT], "more than 1e7 rows: use a larger dt or a shorter duration");
    }
    return -1;
}

int main(int argc, char **argv)
{
    double val[N_OPT] = {0};
    int have[N_OPT] = {0};
    double steps = 0;
    int rc = parse_args(argc, argv, val, have);
    if (rc < 0) {
        rc = check_values(val, have, &steps);
    }
    if (rc >= 0) {
        return rc;
    }

    reflex_config_t cfg;
    reflex_default_config(&cfg);
    if (have[R_END]) {
        cfg.r_end_m = val[R_END];
    }
    char err[160];
    reflex_t s;
    if (reflex_init(&s, &cfg, err, sizeof err)) {
        return fail(names[R_END], err);
    }
    if (reflex_start(&s, val[T_RFX], val[R_MAX], val[THETA0] * PI / 180.0, val[T_RET], err,
                     sizeof err)) {
        return fail("reflex", err); /* e.g. a pulse far too long for t_rfx */
    }

    reflex_out_t o;
    reflex_in_t in = {0};
    reflex_output(&s, &o);
    printf("t,r,theta_deg,x,z\n");
    long n = (long)steps;
    for (long k = 0; k <= n; k++) {
        if (k > 0) {
            reflex_step(&s, &in, &o, val[DT]);
        }
        /* + 0.0 prints -0 (r = 0 times cos theta0 < 0) as 0 */
        printf("%.9g,%.9g,%.9g,%.9g,%.9g\n", (double)k * val[DT], o.r_m + 0.0,
               o.theta_rad * 180.0 / PI + 0.0, o.x_m + 0.0, o.z_m + 0.0);
    }
    return fflush(stdout) ? 1 : 0;
}
