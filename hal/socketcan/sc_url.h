/* URL of the SocketCAN backend (pure parsing, unit-tested):
 *   socketcan://IF[,IF...][?opt=value&...]
 * IF: 1..8 interface names; joint j is on bus floor(j * n / 12) (canbus_bus_of_joint).
 * Options:
 *   period_us=1000   nominal cycle; state t_us = (seq + 1) * period_us
 *   pace=1           1: SYNC on an absolute 1/period clock (real robot); 0: as fast as the
 *                    nodes answer (lockstep with the emulator)
 *   lost=3           cycles without a state frame before a node is declared lost
 *   passive=100      cycles a bus may stay error-passive before the safe state (0: never,
 *                    the event only); docs/can-bus.md section 6 says why 100
 *   txfail=3         1..16: cycles with a frame that could not be sent on a bus (queue
 *                    full, ENOBUFS, after one retry) within 100 cycles: the safe state
 *   boot_ms=1000     how long open waits for every node's boot-up and operational heartbeat
 *   bitrate=1000000  for the bus-load figure
 *   imu=IF           the IMU board (node 13) on its own bus IF; without it the state's IMU
 *                    fields read identity / +9.81 z (the joint buses carry no IMU)
 *   wait_us=0        lower bound on hal_wait's timeout: a lockstep emulator under User-mode
 *                    Linux answers in 1-3 ms, later than a 1 kHz controller's own timeout
 *   lcm=URL          where the bus statistics go; must be last (takes the rest of the
 *                    string, so that the LCM URL may hold '?' and '&'); "none": nowhere.
 *                    Default HYQ_LCM_DEFAULT_URL. */
#ifndef SC_URL_H
#define SC_URL_H

#include <stdint.h>

#include "hal/canbus/canbus.h"

typedef struct {
    int n_buses;
    char ifname[CANBUS_MAX_BUSES][16];
    int64_t period_us;
    int pace;
    int lost_cycles;
    int passive_limit; /* passive= */
    int txfail_limit;  /* txfail= */
    int boot_ms;
    int64_t bitrate;
    int64_t wait_us;
    char imu_ifname[16]; /* "" means no IMU board */
    char lcm_url[256];   /* "" means none */
} sc_url_t;

/* 0, or -EINVAL (bad interface list or option; a message on stderr says which). */
int sc_url_parse(const char *rest, sc_url_t *out);

#endif
