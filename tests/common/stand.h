/* A standing HyQ as the controller's sensors see it, for the controller's tests: stand pose,
 * level trunk, IMU at rest (1 g up), and the joint torques that hold a quarter of the weight on
 * each foot. */
#ifndef HYQ_TEST_STAND_H
#define HYQ_TEST_STAND_H

#include <stdint.h>

#include "robot/hyq_io.h"

/* State number seq at t = seq ms. noise NULL: exact values. Else sensor noise drawn from that
 * xorshift64 state (a real sensor never repeats itself, and plaus_ takes exact repeats for a
 * dead board): q +-1e-4 rad, qd +-5e-3 rad/s, tau +-0.5 N m, gyro x +-5e-3 rad/s. */
void stand_state(hyq_state_t *s, int64_t seq, uint64_t *noise);

#endif
