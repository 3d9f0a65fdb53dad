/* hyq-lcm-probe: the integration checks' eyes (and, with --feed, a fake robot) on one LCM.
 *
 *   hyq-lcm-probe --lcm URL --duration S [--feed] [--feed-for S] [--junk CHANNEL]
 *
 * Listens to HYQ_EVENT, HYQ_STATUS, HYQ_CMD, HYQ_STATE and HYQ_BUS_STATS for S seconds of wall
 * time (or until SIGTERM). Prints each event as it comes ("event kind=K code=C leg=L text=..."),
 * then a summary: status n=N ctl_state=S running=R speed=V step_height=H reflex=X adapt=A
 * latency_p99_us=P latency_max_us=M (the controller's tick latency)
 * cmd n=N active_seen=P last_all_safe=Z last_state_seq=Q state n=N ...; bus_stats n=N
 * max_load_pct=L (the bus statistics of the SocketCAN backend); last_state t_s=T
 * q_err_max_rad=E qd_max_rad_s=V imu_roll_rad=R imu_gyro_x=G imu_acc_y=Y imu_acc_z=Z (the last
 * HYQ_STATE heard, e.g. hyqctl's echo of the joint bus: E the largest |q - stand pose|, V the
 * largest |qd|; only if one was heard)
 * --feed: be a lockstep robot standing still at the stand pose: publish state k+1 when the
 * command answering state k has arrived and 1 ms has passed, or after 20 ms without one (so a
 * controller that starts late, or misses a message, still gets a stream). --feed-for S: stop
 * feeding after S seconds (the lost-stream check) but keep listening. Malformed messages are
 * counted and dropped. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "robot/hyq_model.h"
#include "hyq_bus_stats_t.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"

/* The fake robot runs at the real 1 kHz: unpaced lockstep went at 10-15 kHz here, and that
 * flood of LCM traffic (every socket on the group receives every message) made receivers drop
 * messages under load. */
enum { FEED_PERIOD_US = 1000, FEED_RESEND_US = 20000 };

/* SIGTERM/SIGINT end the listening early (the summary is still printed). */
static volatile sig_atomic_t stop_signal;

static void on_signal(int sig)
{
    stop_signal = sig;
}

typedef struct {
    lcm_t *lcm;
    int feed;
    int64_t seq;     /* last state fed */
    int64_t sent_us; /* when it was fed */
    int answered;    /* the command answering it came */
    int64_t n_status, n_cmd, n_event, n_state, malformed;
    int active_seen;
    int last_all_safe;
    int64_t last_state_seq;
    hyq_ctl_status_t last_status;
    int64_t n_bus_stats;
    double max_load_pct;
    int have_state;
    hyq_robot_state_t last_state;
} probe_t;

static int64_t mono_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Sensor noise (uniform, the sim rig's sizes): a real sensor never repeats itself exactly, and
 * the controller's plaus_ takes a joint that does for a dead board. */
static double noise(void)
{
    static uint64_t x = 88172645463325252ull;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return (double)(x >> 11) / (double)(1ull << 52) - 1.0;
}

static void feed_state(probe_t *p)
{
    hyq_robot_state_t m;
    memset(&m, 0, sizeof m);
    p->seq++;
    m.seq = p->seq;
    m.utime = p->seq * 1000; /* 1 kHz simulated clock */
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        m.q_rad[j] = hyq_stand_pose_rad(j) + 1e-4 * noise();
        m.qd_rad_s[j] = 5e-3 * noise();
        m.tau_nm[j] = 0.5 * noise();
    }
    m.imu_quat_wxyz[0] = 1.0;
    m.imu_acc_m_s2[2] = 9.81;
    if (hyq_robot_state_t_publish(p->lcm, HYQ_CH_STATE, &m) != 0) {
        fprintf(stderr, "hyq-lcm-probe: publishing %s failed\n", HYQ_CH_STATE);
    }
    p->sent_us = mono_us();
    p->answered = 0;
}

static void publish_raw(lcm_t *lcm, const char *ch, const uint8_t *buf, int len)
{
    if (len < 0 || lcm_publish(lcm, ch, buf, (unsigned)len) != 0) {
        fprintf(stderr, "hyq-lcm-probe: publishing junk on %s failed\n", ch);
    }
}

static void publish_junk(lcm_t *lcm, const char *ch)
{
    uint8_t buf[1024];
    const uint8_t garbage[5] = {0xde, 0xad, 0xbe, 0xef, 0x00};
    publish_raw(lcm, ch, garbage, (int)sizeof garbage);
    int n;
    if (strcmp(ch, HYQ_CH_STATE) == 0) {
        hyq_robot_state_t m;
        memset(&m, 0, sizeof m);
        m.imu_quat_wxyz[0] = 1.0;
        m.seq = INT64_MAX / 2;
        n = hyq_robot_state_t_encode(buf, 0, (int)sizeof buf - 1, &m);
        publish_raw(lcm, ch, buf, n < 0 ? n : n + 1); /* trailing byte */
        m.q_rad[4] = NAN;
        n = hyq_robot_state_t_encode(buf, 0, (int)sizeof buf, &m);
        publish_raw(lcm, ch, buf, n);
    } else {
        hyq_gait_cmd_t m;
        memset(&m, 0, sizeof m);
        m.action = HYQ_GAIT_CMD_T_ACTION_STOP;
        n = hyq_gait_cmd_t_encode(buf, 0, (int)sizeof buf - 1, &m);
        publish_raw(lcm, ch, buf, n < 0 ? n : n + 1); /* trailing byte */
    }
    hyq_event_t e; /* another type on the channel: the fingerprint differs */
    memset(&e, 0, sizeof e);
    n = hyq_event_t_encode(buf, 0, (int)sizeof buf, &e);
    publish_raw(lcm, ch, buf, n);
}

static int exact_len(const lcm_recv_buf_t *rbuf)
{
    return rbuf->data_size > 1000000 ? -1 : (int)rbuf->data_size;
}

static void on_event(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)ch;
    probe_t *p = user;
    hyq_event_t m;
    int len = exact_len(rbuf);
    if (len < 0 || hyq_event_t_decode(rbuf->data, 0, len, &m) != len) {
        p->malformed++;
        return;
    }
    p->n_event++;
    char text[sizeof m.text + 1];
    memcpy(text, m.text, sizeof m.text);
    text[sizeof m.text] = '\0';
    printf("event kind=%d code=%d leg=%d text=%s\n", m.kind, m.code, m.leg, text);
    fflush(stdout);
}

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)ch;
    probe_t *p = user;
    int len = exact_len(rbuf);
    if (len < 0 || hyq_ctl_status_t_decode(rbuf->data, 0, len, &p->last_status) != len) {
        p->malformed++;
        return;
    }
    p->n_status++;
}

static void on_cmd(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)ch;
    probe_t *p = user;
    hyq_joint_cmd_t m;
    int len = exact_len(rbuf);
    if (len < 0 || hyq_joint_cmd_t_decode(rbuf->data, 0, len, &m) != len) {
        p->malformed++;
        return;
    }
    p->n_cmd++;
    int all_safe = 1;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        if (m.mode[j] != HYQ_JOINT_CMD_T_MODE_SAFE) {
            all_safe = 0;
        }
        if (m.mode[j] == HYQ_JOINT_CMD_T_MODE_PD || m.mode[j] == HYQ_JOINT_CMD_T_MODE_TORQUE) {
            p->active_seen = 1;
        }
    }
    p->last_all_safe = all_safe;
    p->last_state_seq = m.state_seq;
    if (p->feed && m.state_seq == p->seq) {
        p->answered = 1; /* lockstep: the answer to the last state steps the "robot" */
    }
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)ch;
    probe_t *p = user;
    p->n_state++;
    int len = exact_len(rbuf);
    if (len >= 0 && hyq_robot_state_t_decode(rbuf->data, 0, len, &p->last_state) == len) {
        p->have_state = 1;
    }
}

static void on_bus_stats(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)ch;
    probe_t *p = user;
    hyq_bus_stats_t m;
    int len = exact_len(rbuf);
    if (len < 0 || hyq_bus_stats_t_decode(rbuf->data, 0, len, &m) != len) {
        p->malformed++;
        return;
    }
    p->n_bus_stats++;
    for (int b = 0; b < m.n_buses && b < 8; b++) {
        p->max_load_pct = m.load_pct[b] > p->max_load_pct ? m.load_pct[b] : p->max_load_pct;
    }
}

/* The last state heard, as the HIL checks grade it. */
static void print_last_state(const probe_t *p)
{
    const hyq_robot_state_t *m = &p->last_state;
    double q_err = 0.0, qd_max = 0.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double e = fabs(m->q_rad[j] - hyq_stand_pose_rad(j));
        q_err = e > q_err ? e : q_err;
        qd_max = fabs(m->qd_rad_s[j]) > qd_max ? fabs(m->qd_rad_s[j]) : qd_max;
    }
    printf("last_state t_s=%.3f q_err_max_rad=%.4f qd_max_rad_s=%.4f imu_roll_rad=%.5f "
           "imu_gyro_x=%.4f imu_acc_y=%.3f imu_acc_z=%.3f\n",
           (double)m->utime * 1e-6, q_err, qd_max,
           2.0 * atan2(m->imu_quat_wxyz[1], m->imu_quat_wxyz[0]), m->imu_gyro_rad_s[0],
           m->imu_acc_m_s2[1], m->imu_acc_m_s2[2]);
}

int main(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"lcm", required_argument, NULL, 'l'},  {"duration", required_argument, NULL, 'd'},
        {"feed", no_argument, NULL, 'f'},       {"feed-for", required_argument, NULL, 'F'},
        {"junk", required_argument, NULL, 'j'}, {NULL, 0, NULL, 0},
    };
    const char *url = NULL, *junk = NULL;
    double duration_s = 0.0, feed_for_s = INFINITY;
    probe_t p;
    memset(&p, 0, sizeof p);
    int ch;
    while ((ch = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
        switch (ch) {
        case 'l': url = optarg; break;
        case 'd': duration_s = strtod(optarg, NULL); break;
        case 'f': p.feed = 1; break;
        case 'F': feed_for_s = strtod(optarg, NULL); break;
        case 'j': junk = optarg; break;
        default:
            fprintf(stderr, "usage: hyq-lcm-probe --lcm URL --duration S [--feed] [--feed-for S] "
                            "[--junk CHANNEL]\n");
            return 2;
        }
    }
    if (url == NULL || !(duration_s > 0.0)) {
        fprintf(stderr, "hyq-lcm-probe: --lcm URL and --duration S > 0 are required\n");
        return 2;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    if (sigemptyset(&sa.sa_mask) != 0 || sigaction(SIGINT, &sa, NULL) != 0 ||
        sigaction(SIGTERM, &sa, NULL) != 0) {
        perror("hyq-lcm-probe: sigaction");
        return 1;
    }
    p.lcm = lcm_create(url);
    if (p.lcm == NULL) {
        fprintf(stderr, "hyq-lcm-probe: lcm_create(%s) failed\n", url);
        return 1;
    }
    if (!lcm_subscribe(p.lcm, HYQ_CH_EVENT, on_event, &p) ||
        !lcm_subscribe(p.lcm, HYQ_CH_STATUS, on_status, &p) ||
        !lcm_subscribe(p.lcm, HYQ_CH_CMD, on_cmd, &p) ||
        !lcm_subscribe(p.lcm, HYQ_CH_STATE, on_state, &p) ||
        !lcm_subscribe(p.lcm, HYQ_CH_BUS_STATS, on_bus_stats, &p)) {
        fprintf(stderr, "hyq-lcm-probe: lcm_subscribe failed\n");
        return 1;
    }
    /* Receive socket open now (udpm opens it lazily), then say so: the checks start the
     * programs under test only after this line. */
    if (lcm_get_fileno(p.lcm) < 0) {
        fprintf(stderr, "hyq-lcm-probe: lcm_get_fileno failed\n");
        return 1;
    }
    printf("listening on %s\n", url);
    fflush(stdout);
    if (junk != NULL) {
        publish_junk(p.lcm, junk);
    }
    int64_t t0 = mono_us();
    int64_t t_end = t0 + (int64_t)(duration_s * 1e6);
    int64_t t_feed_end = isfinite(feed_for_s) ? t0 + (int64_t)(feed_for_s * 1e6) : INT64_MAX;
    if (p.feed) {
        feed_state(&p);
    }
    while (!stop_signal && mono_us() < t_end) {
        int64_t wait_ms = 5;
        if (p.feed && p.answered) {
            int64_t due_us = p.sent_us + FEED_PERIOD_US - mono_us();
            wait_ms = due_us <= 0 ? 0 : (due_us + 999) / 1000;
        }
        if (lcm_handle_timeout(p.lcm, (int)wait_ms) < 0 && !stop_signal) {
            fprintf(stderr, "hyq-lcm-probe: lcm_handle_timeout failed\n");
            return 1;
        }
        int64_t now = mono_us();
        if (p.feed && now >= t_feed_end) {
            p.feed = 0;
            printf("feed stopped at seq=%lld\n", (long long)p.seq);
            fflush(stdout);
        }
        if (p.feed && ((p.answered && now - p.sent_us >= FEED_PERIOD_US) ||
                       now - p.sent_us > FEED_RESEND_US)) {
            feed_state(&p);
        }
    }
    const hyq_ctl_status_t *s = &p.last_status;
    printf("status n=%lld ctl_state=%d running=%d speed=%.6g step_height=%.6g reflex=%d "
           "adapt=%d latency_p99_us=%d latency_max_us=%d\n",
           (long long)p.n_status, s->ctl_state, s->gait_running, s->speed_m_s, s->step_height_m,
           s->reflex_enabled, s->adapt_enabled, s->latency_p99_us, s->latency_max_us);
    printf("cmd n=%lld active_seen=%d last_all_safe=%d last_state_seq=%lld\n", (long long)p.n_cmd,
           p.active_seen, p.last_all_safe, (long long)p.last_state_seq);
    printf("state n=%lld fed=%lld malformed=%lld events=%lld\n", (long long)p.n_state,
           (long long)p.seq, (long long)p.malformed, (long long)p.n_event);
    printf("bus_stats n=%lld max_load_pct=%.1f\n", (long long)p.n_bus_stats, p.max_load_pct);
    if (p.have_state) {
        print_last_state(&p);
    }
    lcm_destroy(p.lcm);
    return 0;
}
