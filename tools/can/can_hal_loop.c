/* hyq-canhal: drives the SocketCAN HAL backend like hyqctl does (wait, read, write), without
 * the controller, and reports what the HIL checks grade: cycles, missed cycles, latency,
 * safe state, and the LCM events and bus statistics it received. The backend's events
 * (hal_events) are printed on stderr and published on HYQ_EVENT on the URL's lcm= LCM, as the
 * control loop does; the bus statistics come from the backend itself.
 *
 *   hyq-canhal [--cycles N] [--timeout-us N] [--nan-at C] [--stop-cmds-at C]
 *              [--stale-cmds-at C] [--hang-at C] [--seconds S] URL
 * --seconds S: stop after S s of wall time even if the cycles are not done (a bus fault can
 * slow the emulator's cycle to its gather time).
 * Command: PD towards the stand pose (kp 300, kd 8) plus a 5 N*m, 2 Hz feed-forward wave, so
 * that the HAL closes PD and every joint moves. --nan-at C: cycle C's command holds a NaN
 * (must be refused as a whole). Controller faults for the boards' command watchdog (cycles
 * count from 0): --stop-cmds-at C: from cycle C on no command is written, SYNC goes on;
 * --stale-cmds-at C: from cycle C on the commands go out on raw sockets of our own with the
 * previous cycle's counter (seq6 stale by one), the HAL writes none; --hang-at C: at cycle C,
 * after the SYNC went out and the states came in, the process stops (pause() until killed).
 * Each says on stderr when it begins. Last stdout line: key=value figures; after_loss_* count the
 * cycles after the first node was declared lost and, over the nodes still live, the fewest
 * of them each answered in time (-1 if no node was lost). Exit 0 unless the HAL failed to
 * open or returned an error. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include <unistd.h>

#include "hal/canbus/can_sock.h"
#include "robot/hyq_model.h"
#include "hal/socketcan/socketcan.h"
#include "hal/socketcan/sc_url.h"
#include "hyq_bus_stats_t.h"
#include "hyq_event_t.h"
#include "lcm_types/hyq_channels.h"

typedef struct {
    long events;
    long safe_events;
    long stats;
    double max_load_pct;
} lcm_seen_t;

static void on_event(const lcm_recv_buf_t *rbuf, const char *ch, const hyq_event_t *ev, void *u)
{
    (void)rbuf;
    (void)ch;
    lcm_seen_t *s = u;
    s->events++;
    if (ev->kind == HYQ_EVENT_T_KIND_SAFE_STATE) {
        s->safe_events++;
    }
}

static void on_stats(const lcm_recv_buf_t *rbuf, const char *ch, const hyq_bus_stats_t *m, void *u)
{
    (void)rbuf;
    (void)ch;
    lcm_seen_t *s = u;
    s->stats++;
    for (int b = 0; b < m->n_buses && b < 8; b++) {
        if (m->load_pct[b] > s->max_load_pct) {
            s->max_load_pct = m->load_pct[b];
        }
    }
}

/* The backend's pending events: on stderr and, if there is an LCM, on HYQ_EVENT. */
static void drain_events(hal_t *h, lcm_t *lcm)
{
    hal_event_t ev[16];
    int n;
    while ((n = hal_events(h, ev, 16)) > 0) {
        for (int i = 0; i < n; i++) {
            fprintf(stderr, "hyq-canhal: event %d: %s\n", ev[i].kind, ev[i].text);
            if (lcm == NULL) {
                continue;
            }
            hyq_event_t m;
            memset(&m, 0, sizeof m);
            m.utime = ev[i].t_us;
            m.kind = ev[i].kind;
            m.leg = ev[i].leg;
            m.joint = ev[i].joint;
            m.code = ev[i].code;
            memcpy(m.text, ev[i].text, sizeof m.text - 1);
            if (hyq_event_t_publish(lcm, HYQ_CH_EVENT, &m) < 0) {
                fprintf(stderr, "hyq-canhal: lcm publish %s failed\n", HYQ_CH_EVENT);
            }
        }
    }
}

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int main(int argc, char **argv)
{
    long cycles = 1000, timeout_us = 200000, nan_at = -1, stop_at = -1, stale_at = -1, hang_at = -1;
    double seconds = 0.0;
    const char *url = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
            cycles = atol(argv[++i]);
        } else if (strcmp(argv[i], "--timeout-us") == 0 && i + 1 < argc) {
            timeout_us = atol(argv[++i]);
        } else if (strcmp(argv[i], "--nan-at") == 0 && i + 1 < argc) {
            nan_at = atol(argv[++i]);
        } else if (strcmp(argv[i], "--stop-cmds-at") == 0 && i + 1 < argc) {
            stop_at = atol(argv[++i]);
        } else if (strcmp(argv[i], "--stale-cmds-at") == 0 && i + 1 < argc) {
            stale_at = atol(argv[++i]);
        } else if (strcmp(argv[i], "--hang-at") == 0 && i + 1 < argc) {
            hang_at = atol(argv[++i]);
        } else if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
            seconds = atof(argv[++i]);
        } else if (argv[i][0] != '-' && url == NULL) {
            url = argv[i];
        } else {
            url = NULL;
            break;
        }
    }
    if (url == NULL || strncmp(url, "socketcan://", 12) != 0 || cycles < 1) {
        fprintf(stderr, "usage: hyq-canhal [--cycles N] [--timeout-us N] [--nan-at C] "
                        "[--stop-cmds-at C] [--stale-cmds-at C] [--hang-at C] [--seconds S] "
                        "socketcan://IF[,IF...][?opts]\n");
        return 2;
    }
    /* Our own LCM on the backend's URL, to see what it publishes. */
    sc_url_t u;
    if (sc_url_parse(url + 12, &u) < 0) {
        return 2;
    }
    lcm_seen_t seen = {0, 0, 0, 0.0};
    lcm_t *lcm = NULL;
    if (u.lcm_url[0] != '\0') {
        lcm = lcm_create(u.lcm_url);
        if (lcm == NULL) {
            fprintf(stderr, "hyq-canhal: lcm_create(%s) failed\n", u.lcm_url);
            return 1;
        }
        hyq_event_t_subscribe(lcm, HYQ_CH_EVENT, on_event, &seen);
        hyq_bus_stats_t_subscribe(lcm, HYQ_CH_BUS_STATS, on_stats, &seen);
    }
    /* --stale-cmds-at: our own senders, one per joint bus (a filter that passes nothing we
     * would have to read: data frames at id 0x7ff, which the protocol does not use) */
    can_sock_t raw[CANBUS_MAX_BUSES];
    const can_sock_filter_t none = {0x7ff, 0x7ff};
    for (int b = 0; b < u.n_buses && stale_at >= 0; b++) {
        if (can_sock_open(&raw[b], u.ifname[b], &none, 1, false) < 0) {
            return 1;
        }
    }
    hal_t h;
    int64_t t_open = mono_us();
    int rc = hal_open(&h, url);
    if (rc < 0) {
        fprintf(stderr, "hyq-canhal: open %s: %s\n", url, strerror(-rc));
        return 1;
    }
    fprintf(stderr, "hyq-canhal: open took %.1f ms\n", (double)(mono_us() - t_open) * 1e-3);
    hyq_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    hyq_state_t st;
    long timeouts = 0, errors = 0, refused = 0;
    /* The counters at the cycle the first node was declared lost. */
    hal_socketcan_info_t at_loss;
    bool lost_seen = false;
    int64_t t0 = mono_us();
    for (long c = 0; c < cycles; c++) {
        if (seconds > 0.0 && (double)(mono_us() - t0) > seconds * 1e6) {
            fprintf(stderr, "hyq-canhal: %.1f s reached at cycle %ld\n", seconds, c);
            break;
        }
        rc = hal_wait(&h, timeout_us);
        if (!lost_seen && rc >= 0) {
            hal_socketcan_info_t now;
            hal_socketcan_info(&h, &now);
            if (now.lost_mask != 0) {
                at_loss = now;
                lost_seen = true;
            }
        }
        if (rc < 0) {
            fprintf(stderr, "hyq-canhal: hal_wait: %s\n", strerror(-rc));
            errors++;
            break;
        }
        if (rc == 0) {
            timeouts++;
            drain_events(&h, lcm);
            continue;
        }
        if (hal_read(&h, &st) < 0) {
            errors++;
            break;
        }
        cmd.seq = c;
        cmd.state_seq = st.seq;
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            cmd.mode[j] = HYQ_MODE_PD;
            cmd.q_des_rad[j] = hyq_stand_pose_rad(j);
            cmd.qd_des_rad_s[j] = 0.0;
            cmd.kp_nm_rad[j] = 300.0;
            cmd.kd_nm_s_rad[j] = 8.0;
            cmd.tau_ff_nm[j] = 5.0 * sin(2.0 * M_PI * 2.0 * (double)st.t_us * 1e-6 + j);
        }
        if (c == nan_at) {
            cmd.tau_ff_nm[4] = NAN;
        }
        if (c == hang_at) {
            fprintf(stderr, "hyq-canhal: hanging at cycle %ld (SYNC sent, states read)\n", c);
            for (;;) {
                pause();
            }
        }
        if (c == stop_at) {
            fprintf(stderr, "hyq-canhal: no more commands from cycle %ld; SYNC goes on\n", c);
        }
        if (stop_at >= 0 && c >= stop_at) {
            drain_events(&h, lcm);
            continue;
        }
        if (stale_at >= 0 && c >= stale_at) {
            if (c == stale_at) {
                fprintf(stderr,
                        "hyq-canhal: stale commands (the previous cycle's counter) from "
                        "cycle %ld\n",
                        c);
            }
            hal_socketcan_info_t now;
            hal_socketcan_info(&h, &now);
            /* the SYNC counter of this cycle is cycles mod 256 (the first SYNC carries 1) */
            canbus_cmd_t sc = {.mode = CANBUS_MODE_TORQUE,
                               .seq6 = (uint8_t)((now.cycles - 1) & 0x3f)};
            for (int j = 0; j < HYQ_N_JOINTS; j++) {
                sc.tau_ff_nm = cmd.tau_ff_nm[j] +
                               cmd.kp_nm_rad[j] * (cmd.q_des_rad[j] - st.q_rad[j]) -
                               cmd.kd_nm_s_rad[j] * st.qd_rad_s[j];
                canbus_frame_t f;
                if (canbus_encode_cmd((uint8_t)canbus_node_of_joint(j), &sc, &f) >= 0) {
                    (void)can_sock_send(&raw[canbus_bus_of_joint(j, u.n_buses)], &f);
                }
            }
            drain_events(&h, lcm);
            continue;
        }
        rc = hal_write(&h, &cmd);
        if (rc == -EDOM || rc == -EINVAL) {
            refused++;
        } else if (rc < 0) {
            fprintf(stderr, "hyq-canhal: hal_write: %s\n", strerror(-rc));
            errors++;
            break;
        }
        drain_events(&h, lcm);
        if (lcm != NULL) {
            lcm_handle_timeout(lcm, 0);
        }
    }
    drain_events(&h, lcm);
    double wall_us = (double)(mono_us() - t0);
    hal_socketcan_info_t info;
    hal_socketcan_info(&h, &info);
    long long after_cycles = -1, after_min = -1;
    if (lost_seen) {
        after_cycles = (long long)(info.cycles - at_loss.cycles);
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            long long a = (long long)(info.answered[j] - at_loss.answered[j]);
            if (!(info.lost_mask & (1u << j)) && (after_min < 0 || a < after_min)) {
                after_min = a;
            }
        }
    }
    double q_err = 0.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        double e = fabs(st.q_rad[j] - hyq_stand_pose_rad(j));
        q_err = e > q_err ? e : q_err;
    }
    hal_close(&h);
    for (int b = 0; b < u.n_buses && stale_at >= 0; b++) {
        can_sock_close(&raw[b]);
    }
    if (lcm != NULL) {
        int64_t until = mono_us() + 200000; /* events published in close, late stats */
        while (mono_us() < until) {
            lcm_handle_timeout(lcm, 20);
        }
        lcm_destroy(lcm);
    }
    printf("cycles=%lld missed=%lld timeouts=%ld errors=%ld refused=%ld hal_refused=%lld "
           "saturated=%lld rx_overflow=%lld seq_errors=%lld foreign=%lld ok=%llu unknown=%llu "
           "bad_len=%llu "
           "bad_value=%llu lat_mean_us=%.0f lat_max_us=%lld wall_per_cycle_us=%.0f "
           "safe=%d lost_mask=0x%03x fault_mask=0x%03x q_err_max_rad=%.4f lcm_events=%ld "
           "lcm_safe_events=%ld lcm_stats=%ld max_load_pct=%.1f t_s=%.3f imu_roll_rad=%.5f "
           "imu_gyro_x=%.4f imu_acc_y=%.3f imu_acc_z=%.3f after_loss_cycles=%lld "
           "after_loss_min_answered=%lld tx_errors=%lld tx_retry_ok=%lld tx_dropped=%lld "
           "tx_missed_cycles=%lld passive_cycles=%lld socket_errors=%lld\n",
           (long long)info.cycles, (long long)info.missed_cycles, timeouts, errors, refused,
           (long long)info.cmd_refused, (long long)info.cmd_saturated, (long long)info.rx_overflow,
           (long long)info.seq_errors, (long long)info.foreign, (unsigned long long)info.decode.ok,
           (unsigned long long)info.decode.unknown_id, (unsigned long long)info.decode.bad_len,
           (unsigned long long)info.decode.bad_value, info.mean_latency_us,
           (long long)info.max_latency_us, wall_us / (double)cycles, info.safe_latched ? 1 : 0,
           info.lost_mask, st.fault_mask, q_err, seen.events, seen.safe_events, seen.stats,
           seen.max_load_pct, (double)st.t_us * 1e-6,
           2.0 * atan2(st.imu_quat_wxyz[1], st.imu_quat_wxyz[0]), st.imu_gyro_rad_s[0],
           st.imu_acc_m_s2[1], st.imu_acc_m_s2[2], after_cycles, after_min,
           (long long)info.tx_errors, (long long)info.tx_retry_ok, (long long)info.tx_dropped,
           (long long)info.tx_missed_cycles, (long long)info.passive_cycles,
           (long long)info.socket_errors);
    return errors ? 1 : 0;
}
