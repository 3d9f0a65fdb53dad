/* LCM channel names and the type each carries. One place, so that hyqctl, hyq-sim, the tests
 * and lcm-spy users agree. */
#ifndef HYQ_CHANNELS_H
#define HYQ_CHANNELS_H

#define HYQ_CH_STATE     "HYQ_STATE"     /* hyq_robot_state_t, HAL backend -> controller */
#define HYQ_CH_CMD       "HYQ_CMD"       /* hyq_joint_cmd_t, controller -> HAL backend */
#define HYQ_CH_STATUS    "HYQ_STATUS"    /* hyq_ctl_status_t, controller, every period */
#define HYQ_CH_EVENT     "HYQ_EVENT"     /* hyq_event_t, controller and emulator */
#define HYQ_CH_GAIT_CMD  "HYQ_GAIT_CMD"  /* hyq_gait_cmd_t, operator -> controller */
#define HYQ_CH_STOP      "HYQ_STOP"      /* hyq_gait_cmd_t, a stop alone, operator -> ctl */
#define HYQ_CH_BUS_STATS "HYQ_BUS_STATS" /* hyq_bus_stats_t, SocketCAN backend */
#define HYQ_CH_SIM_TRUTH "HYQ_SIM_TRUTH" /* hyq_sim_truth_t, simulator only (grading) */

/* Default LCM URL: multicast with ttl=0 keeps all traffic on this host. */
#define HYQ_LCM_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

#endif
