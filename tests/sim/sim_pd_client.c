/* A tiny joint-PD controller over LCM for the hyq-sim checks: answers every HYQ_STATE with a
 * HYQ_CMD holding the standing pose (kp 500, kd 10), paired by state_seq.
 * usage: hyq-sim-pdclient --lcm URL [--until S] [--stall-at S --stall-for S] [--fake-reflex N]
 * Exits 0 after answering a state with utime >= until, 1 if no state came for 5 s of wall
 * time. --stall-at/--stall-for stop answering for a while (to exercise the sim's timeout);
 * --fake-reflex N publishes N KIND_REFLEX_START events on HYQ_EVENT (hyq-sim counts them). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>

#include <lcm/lcm.h>

#include "robot/hyq_model.h"
#include "hyq_event_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"

typedef struct {
    lcm_t *lcm;
    double until_s;
    double stall_at_s;
    double stall_for_s;
    double stall_wall_end_s;
    int stalled;
    int done;
    long answered;
    int fake_reflex;
} client_t;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *ch, const hyq_robot_state_t *m,
                     void *user)
{
    (void)rbuf;
    (void)ch;
    client_t *c = user;
    const double t_s = (double)m->utime * 1e-6;
    if (c->stall_for_s > 0.0 && !c->stalled && t_s >= c->stall_at_s) {
        c->stalled = 1;
        c->stall_wall_end_s = now_s() + c->stall_for_s;
    }
    if (c->stalled == 1) {
        if (now_s() < c->stall_wall_end_s) {
            return;
        }
        c->stalled = 2;
    }
    hyq_joint_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.utime = m->utime;
    cmd.seq = c->answered;
    cmd.state_seq = m->seq;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        cmd.mode[j] = HYQ_JOINT_CMD_T_MODE_PD;
        cmd.q_des_rad[j] = hyq_stand_pose_rad(j);
        cmd.kp_nm_rad[j] = 500.0;
        cmd.kd_nm_s_rad[j] = 10.0;
    }
    hyq_joint_cmd_t_publish(c->lcm, HYQ_CH_CMD, &cmd);
    ++c->answered;
    if (c->fake_reflex > 0 && c->answered % 100 == 50) {
        hyq_event_t ev;
        memset(&ev, 0, sizeof ev);
        ev.utime = m->utime;
        ev.kind = HYQ_EVENT_T_KIND_REFLEX_START;
        ev.leg = (int8_t)(c->fake_reflex % 4);
        ev.joint = -1;
        hyq_event_t_publish(c->lcm, HYQ_CH_EVENT, &ev);
        --c->fake_reflex;
    }
    if (c->until_s > 0.0 && t_s >= c->until_s) {
        c->done = 1;
    }
}

int main(int argc, char **argv)
{
    const char *url = HYQ_LCM_DEFAULT_URL;
    client_t c = {0};
    static const struct option opts[] = {
        {"lcm", required_argument, NULL, 'l'},         {"until", required_argument, NULL, 'u'},
        {"stall-at", required_argument, NULL, 'a'},    {"stall-for", required_argument, NULL, 'f'},
        {"fake-reflex", required_argument, NULL, 'r'}, {NULL, 0, NULL, 0}};
    int ch;
    while ((ch = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (ch) {
        case 'l': url = optarg; break;
        case 'u': c.until_s = atof(optarg); break;
        case 'a': c.stall_at_s = atof(optarg); break;
        case 'f': c.stall_for_s = atof(optarg); break;
        case 'r': c.fake_reflex = atoi(optarg); break;
        default: fprintf(stderr, "hyq-sim-pdclient: bad option\n"); return 2;
        }
    }
    c.lcm = lcm_create(url);
    if (!c.lcm) {
        fprintf(stderr, "hyq-sim-pdclient: cannot create LCM for %s\n", url);
        return 1;
    }
    hyq_robot_state_t_subscription_t *sub =
        hyq_robot_state_t_subscribe(c.lcm, HYQ_CH_STATE, on_state, &c);
    double last = now_s();
    while (!c.done) {
        const int fd = lcm_get_fileno(c.lcm);
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(fd, &fds);
        struct timeval tv = {0, 100000};
        if (select(fd + 1, &fds, NULL, NULL, &tv) > 0) {
            lcm_handle(c.lcm);
            last = now_s();
        } else if (now_s() - last > 5.0) {
            fprintf(stderr, "hyq-sim-pdclient: no state for 5 s, %ld answered\n", c.answered);
            hyq_robot_state_t_unsubscribe(c.lcm, sub);
            lcm_destroy(c.lcm);
            return 1;
        }
    }
    fprintf(stderr, "hyq-sim-pdclient: %ld commands sent\n", c.answered);
    hyq_robot_state_t_unsubscribe(c.lcm, sub);
    lcm_destroy(c.lcm);
    return 0;
}
