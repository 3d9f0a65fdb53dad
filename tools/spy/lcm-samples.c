/* lcm-samples: publishes one message of every project type on its channel, with values
 * derived from a seed, repeatedly, so that a listener (the jar decode check, lcm-spy) sees
 * real traffic. Prints "CHANNEL utime" per type once. Usage: lcm-samples URL SEED COUNT */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "hyq_bus_stats_t.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"

static int publish_all(lcm_t *lcm, int64_t base, int print)
{
    int rc = 0;
    hyq_robot_state_t st;
    memset(&st, 0, sizeof st);
    st.utime = base + 1;
    st.seq = base;
    st.q_rad[0] = 0.25;
    rc |= hyq_robot_state_t_publish(lcm, HYQ_CH_STATE, &st);
    hyq_joint_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.utime = base + 2;
    cmd.tau_ff_nm[0] = 12.5;
    rc |= hyq_joint_cmd_t_publish(lcm, HYQ_CH_CMD, &cmd);
    hyq_ctl_status_t cs;
    memset(&cs, 0, sizeof cs);
    cs.utime = base + 3;
    cs.alpha_rad[0] = 1.5;
    rc |= hyq_ctl_status_t_publish(lcm, HYQ_CH_STATUS, &cs);
    hyq_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.utime = base + 4;
    ev.kind = HYQ_EVENT_T_KIND_INFO;
    snprintf((char *)ev.text, sizeof ev.text, "sample %lld", (long long)base);
    rc |= hyq_event_t_publish(lcm, HYQ_CH_EVENT, &ev);
    hyq_gait_cmd_t gc;
    memset(&gc, 0, sizeof gc);
    gc.utime = base + 5;
    rc |= hyq_gait_cmd_t_publish(lcm, HYQ_CH_GAIT_CMD, &gc);
    hyq_bus_stats_t bs;
    memset(&bs, 0, sizeof bs);
    bs.utime = base + 6;
    bs.n_buses = 4;
    rc |= hyq_bus_stats_t_publish(lcm, HYQ_CH_BUS_STATS, &bs);
    hyq_sim_truth_t tr;
    memset(&tr, 0, sizeof tr);
    tr.utime = base + 7;
    rc |= hyq_sim_truth_t_publish(lcm, HYQ_CH_SIM_TRUTH, &tr);
    if (print) {
        const char *ch[] = {HYQ_CH_STATE,    HYQ_CH_CMD,       HYQ_CH_STATUS,   HYQ_CH_EVENT,
                            HYQ_CH_GAIT_CMD, HYQ_CH_BUS_STATS, HYQ_CH_SIM_TRUTH};
        for (int i = 0; i < 7; i++) {
            printf("%s utime=%lld\n", ch[i], (long long)(base + 1 + i));
        }
    }
    return rc;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: lcm-samples URL SEED COUNT\n");
        return 2;
    }
    char *end;
    long long seed = strtoll(argv[2], &end, 10);
    long count = strtol(argv[3], &end, 10);
    if (*end != '\0' || count <= 0) {
        fprintf(stderr, "lcm-samples: COUNT must be a positive integer\n");
        return 2;
    }
    lcm_t *lcm = lcm_create(argv[1]);
    if (lcm == NULL) {
        fprintf(stderr, "lcm-samples: lcm_create(%s) failed\n", argv[1]);
        return 1;
    }
    int rc = 0;
    for (long i = 0; i < count; i++) {
        rc |= publish_all(lcm, (int64_t)seed * 1000, i == 0);
        struct timespec ts = {0, 50 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    lcm_destroy(lcm);
    if (rc != 0) {
        fprintf(stderr, "lcm-samples: a publish failed\n");
        return 1;
    }
    return 0;
}
