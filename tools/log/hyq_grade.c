/* hyq-grade: the reflexes and touchdowns of an LCM log graded against the simulator's truth, with
 * the sim rig's grader (sim_rig/event_grade.h, the one a trial uses): one JSON line per graded
 * event, then one with the summary. hyq-log events marks a log's events with it. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "sim_rig/event_grade.h"

static void usage(FILE *f)
{
    fputs(
        "usage: hyq-grade [--summary-only] LOG\n"
        "The controller's reflexes and touchdowns in an LCM log (hyq-trial --log, or a\n"
        "simulator run recorded with lcm-logger) graded against the simulator's truth\n"
        "(HYQ_SIM_TRUTH), as hyq-trial grades them (docs/grading.md): one JSON line per\n"
        "REFLEX_START and TOUCHDOWN event, {\"utime\", \"t_s\", \"leg\", \"kind\", \"ok\"} (ok: a\n"
        "true trigger, a touchdown with ground contact), then one {\"summary\": {...}} line.\n"
        "  --summary-only   only the summary line\n"
        "  -h, --help       this help    --version   the version\n"
        "Exit status: 0 graded, 1 the log cannot be read, 2 a bad option, 3 no truth in it.\n",
        f);
}

/* A message of the log as its type, or 0 if it does not decode whole. */
#define DECODE(type, e, m) (type##_decode((e)->data, 0, (e)->datalen, (m)) == (e)->datalen)

static int channel_is(const lcm_eventlog_event_t *e, const char *name)
{
    return (size_t)e->channellen == strlen(name) && memcmp(e->channel, name, strlen(name)) == 0;
}

static void one_event(evg_t *g, const hyq_event_t *m, int quiet)
{
    int ok = evg_event(g, m->utime, m->kind, m->leg);
    if (ok < 0 || quiet) {
        return;
    }
    printf("{\"utime\": %lld, \"t_s\": %.3f, \"leg\": \"%s\", \"kind\": \"%s\", \"ok\": %s}\n",
           (long long)m->utime, (double)m->utime * 1e-6, hyq_leg_name(m->leg),
           m->kind == HYQ_EVENT_T_KIND_REFLEX_START ? "REFLEX_START" : "TOUCHDOWN",
           ok ? "true" : "false");
}

static void one_truth(evg_t *g, const hyq_sim_truth_t *t)
{
    double z[HYQ_N_LEGS], f[HYQ_N_LEGS];
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const double *v = &t->foot_force_n[3 * l];
        z[l] = t->foot_pos_m[3 * l + 2];
        f[l] = __builtin_sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    evg_truth(g, t->utime, t->foot_contact, t->foot_face, t->foot_wall, z, f);
}

/* Feeds the log to the grader in its order (the order the trial fed it). -1: unreadable. */
static int grade_log(const char *path, evg_t *g, int quiet, long *n_truth)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (!log) {
        return -1;
    }
    lcm_eventlog_event_t *e;
    while ((e = lcm_eventlog_read_next_event(log)) != NULL) {
        if (channel_is(e, HYQ_CH_SIM_TRUTH)) {
            hyq_sim_truth_t t;
            if (DECODE(hyq_sim_truth_t, e, &t)) {
                one_truth(g, &t);
                (*n_truth)++;
            }
        } else if (channel_is(e, HYQ_CH_STATUS)) {
            hyq_ctl_status_t s;
            if (DECODE(hyq_ctl_status_t, e, &s)) {
                evg_status(g, s.utime, s.swing, s.alpha_rad, s.reflex_active);
            }
        } else if (channel_is(e, HYQ_CH_EVENT) && *n_truth > 0) {
            hyq_event_t m;
            if (DECODE(hyq_event_t, e, &m)) {
                one_event(g, &m, quiet);
            }
        }
        lcm_eventlog_free_event(e);
    }
    lcm_eventlog_destroy(log);
    return 0;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"summary-only", no_argument, NULL, 's'},
                                         {"help", no_argument, NULL, 'h'},
                                         {"version", no_argument, NULL, 'V'},
                                         {NULL, 0, NULL, 0}};
    int quiet = 0, c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 's': quiet = 1; break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("hyq-grade %s\n", HYQ_VERSION); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "hyq-grade: one LOG expected\n");
        usage(stderr);
        return 2;
    }
    static evg_t g;
    evg_init(&g);
    long n_truth = 0;
    if (grade_log(argv[optind], &g, quiet, &n_truth) < 0) {
        fprintf(stderr, "hyq-grade: cannot read %s\n", argv[optind]);
        return 1;
    }
    if (n_truth == 0) {
        fprintf(stderr, "hyq-grade: %s has no %s: nothing to grade against\n", argv[optind],
                HYQ_CH_SIM_TRUTH);
        return 3;
    }
    evg_finish(&g);
    char buf[16384];
    jw_t w;
    jw_begin(&w, buf, sizeof buf);
    jw_obj(&w, "summary");
    evg_json(&g, &w);
    jw_obj_end(&w);
    if (jw_end(&w) != 0) {
        fprintf(stderr, "hyq-grade: the summary does not fit its buffer\n");
        return 1;
    }
    printf("%s\n", buf);
    return 0;
}
