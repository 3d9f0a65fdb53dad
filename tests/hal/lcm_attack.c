/* hyq-lcm-attack: well-formed but hostile LCM traffic for the hostile-input checks (issue 13),
 * sent through liblcm like any other publisher on the group (hyq-lcm-fuzz sends malformed
 * bytes; this sends messages that decode).
 *
 *   hyq-lcm-attack --lcm URL MODE [--count N] [--rate R] [--value X]
 *     flood-gait     N gait commands with speed X (default 5 m/s: refused), R per second
 *                    (0: as fast as it goes)
 *     seq-max        one state of the live stream (its stream id, learned by listening) with
 *                    seq near INT64_MAX, then N more copies of live states shifted far ahead
 *     seq-ahead      N copies of the live state with seq + X (default 500) and utime + X ms:
 *                    inside the stream's step limits, far ahead of its next state
 *     time-extreme   states of the live stream with utime INT64_MIN and INT64_MAX
 *     interleave     N forged states from a stream of its own, R per second: the live state
 *                    with every joint angle shifted by X rad (default 0.5) and seq + 1
 *     torque         N joint commands answering the live state, every joint HYQ_MODE_TORQUE
 *                    with tau X N m (default 1e6), R per second
 *     cmd-future     N joint commands (safe mode) answering a state far ahead of the live one:
 *                    state_seq X (default 2^62), R per second
 * Prints "sent N" (and what it learned) on stdout. Exit 0, 2 on usage, 1 if no live state
 * was heard within 2 s for the modes that need one. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

typedef struct {
    hyq_robot_state_t live;
    int have;
    double max_tau_nm; /* the largest |measured torque| heard since the attack began */
    int watch;
} listen_t;

static void on_state(const lcm_recv_buf_t *rbuf, const char *ch, const hyq_robot_state_t *m,
                     void *user)
{
    (void)rbuf;
    (void)ch;
    listen_t *l = user;
    if (l->have && (m->stream_id != l->live.stream_id || m->seq <= l->live.seq ||
                    m->seq - l->live.seq > 1000)) {
        return; /* not the live stream's next (our own forgeries, another sender) */
    }
    l->live = *m;
    l->have = 1;
    for (int j = 0; l->watch && j < 12; j++) {
        l->max_tau_nm = fmax(l->max_tau_nm, fabs(m->tau_nm[j]));
    }
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* Handles LCM for up to s seconds (a pause that also keeps the live state current). */
static void pump(lcm_t *lcm, double s)
{
    double end = now_s() + s;
    while (now_s() < end) {
        double left = end - now_s();
        lcm_handle_timeout(lcm, left > 0.0 ? (int)(left * 1000.0) + 1 : 0);
    }
}

static void pace(lcm_t *lcm, double rate, long i, double t0)
{
    if (rate > 0.0) {
        double due = t0 + (double)i / rate;
        if (due > now_s()) {
            pump(lcm, due - now_s());
        }
    } else if (i % 64 == 0) {
        lcm_handle_timeout(lcm, 0);
    }
}

int main(int argc, char **argv)
{
    const char *url = NULL, *mode = NULL;
    long count = 1;
    double rate = 0.0, value = NAN;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--lcm") && i + 1 < argc) {
            url = argv[++i];
        } else if (!strcmp(argv[i], "--count") && i + 1 < argc) {
            count = atol(argv[++i]);
        } else if (!strcmp(argv[i], "--rate") && i + 1 < argc) {
            rate = atof(argv[++i]);
        } else if (!strcmp(argv[i], "--value") && i + 1 < argc) {
            value = atof(argv[++i]);
        } else if (argv[i][0] != '-' && mode == NULL) {
            mode = argv[i];
        } else {
            mode = NULL;
            break;
        }
    }
    char why[320];
    const char *u = url ? hyq_lcm_url(url, 0, why, sizeof why) : NULL;
    if (u == NULL || mode == NULL || count < 0) {
        fprintf(stderr,
                "usage: hyq-lcm-attack --lcm URL flood-gait|seq-max|time-extreme|"
                "interleave|torque|cmd-future|seq-ahead [--count N] [--rate R] [--value X]\n");
        return 2;
    }
    lcm_t *lcm = lcm_create(u);
    if (lcm == NULL) {
        fprintf(stderr, "hyq-lcm-attack: lcm_create(%s) failed\n", u);
        return 1;
    }
    listen_t l = {0};
    hyq_robot_state_t_subscribe(lcm, HYQ_CH_STATE, on_state, &l);
    long sent = 0;
    double t0 = now_s();
    if (!strcmp(mode, "flood-gait")) {
        hyq_gait_cmd_t g;
        memset(&g, 0, sizeof g);
        g.set_mask = HYQ_GAIT_CMD_T_SET_SPEED;
        g.speed_m_s = isnan(value) ? 5.0 : value;
        for (long i = 0; i < count; i++) {
            hyq_gait_cmd_t_publish(lcm, HYQ_CH_GAIT_CMD, &g);
            sent++;
            pace(lcm, rate, i, t0);
        }
        printf("sent %ld gait commands in %.2f s\n", sent, now_s() - t0);
        lcm_destroy(lcm);
        return 0;
    }
    pump(lcm, 0.0);
    for (double end = now_s() + 2.0; !l.have && now_s() < end;) {
        lcm_handle_timeout(lcm, 50);
    }
    if (!l.have) {
        fprintf(stderr, "hyq-lcm-attack: no state heard on %s\n", u);
        lcm_destroy(lcm);
        return 1;
    }
    printf("live stream %llx at seq %lld\n", (unsigned long long)l.live.stream_id,
           (long long)l.live.seq);
    t0 = now_s();
    if (!strcmp(mode, "seq-max")) {
        hyq_robot_state_t m = l.live;
        m.seq = INT64_MAX - 10;
        m.utime += 1000; /* newer in time too: what the old HAL took and then locked out on */
        hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
        sent++;
        for (long i = 1; i < count; i++) {
            pace(lcm, rate, i, t0);
            m = l.live;
            m.seq += 1000000 + i;
            m.utime += 1000;
            hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
            sent++;
        }
    } else if (!strcmp(mode, "seq-ahead")) {
        int64_t ahead = isnan(value) ? 500 : (int64_t)value;
        for (long i = 0; i < count; i++) {
            hyq_robot_state_t m = l.live;
            m.seq += ahead;
            m.utime += ahead * 1000;
            hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
            sent++;
            pace(lcm, rate, i, t0);
            pump(lcm, 0.0);
        }
    } else if (!strcmp(mode, "time-extreme")) {
        for (long i = 0; i < count; i++) {
            hyq_robot_state_t m = l.live;
            m.utime = i % 2 ? INT64_MAX : INT64_MIN;
            m.seq = l.live.seq + 1 + (i % 3 == 2 ? INT64_MAX / 2 : 0);
            hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
            sent++;
            pace(lcm, rate, i, t0);
        }
    } else if (!strcmp(mode, "interleave")) {
        double dq = isnan(value) ? 0.5 : value;
        for (long i = 0; i < count; i++) {
            hyq_robot_state_t m = l.live;
            m.stream_id = l.live.stream_id ^ 0x5a5a5a5a5a5a5a5all;
            m.seq += 1;
            m.utime += 1000;
            for (int j = 0; j < 12; j++) {
                m.q_rad[j] += dq;
            }
            hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &m);
            sent++;
            pace(lcm, rate, i, t0);
        }
    } else if (!strcmp(mode, "torque")) {
        double tau = isnan(value) ? 1e6 : value;
        l.watch = 1;
        for (long i = 0; i < count; i++) {
            hyq_joint_cmd_t c;
            memset(&c, 0, sizeof c);
            c.utime = l.live.utime;
            c.seq = 1000000000 + i;
            c.state_seq = l.live.seq;
            for (int j = 0; j < 12; j++) {
                c.mode[j] = HYQ_JOINT_CMD_T_MODE_TORQUE;
                c.tau_ff_nm[j] = tau;
            }
            hyq_joint_cmd_t_publish(lcm, HYQ_CH_CMD, &c);
            sent++;
            pace(lcm, rate, i, t0);
        }
    } else if (!strcmp(mode, "cmd-future")) {
        for (long i = 0; i < count; i++) {
            hyq_joint_cmd_t c;
            memset(&c, 0, sizeof c);
            c.utime = l.live.utime;
            c.seq = 1000000000 + i;
            c.state_seq = isnan(value) ? (int64_t)1 << 62 : (int64_t)value;
            for (int j = 0; j < 12; j++) {
                c.mode[j] = HYQ_JOINT_CMD_T_MODE_SAFE;
            }
            hyq_joint_cmd_t_publish(lcm, HYQ_CH_CMD, &c);
            sent++;
            pace(lcm, rate, i, t0);
        }
    } else {
        fprintf(stderr, "hyq-lcm-attack: unknown mode '%s'\n", mode);
        lcm_destroy(lcm);
        return 2;
    }
    if (l.watch) {
        pump(lcm, 0.05);
        printf("max_tau_nm=%.1f\n", l.max_tau_nm); /* the largest |tau| heard on HYQ_STATE */
    }
    printf("sent %ld in %.2f s\n", sent, now_s() - t0);
    lcm_destroy(lcm);
    return 0;
}
