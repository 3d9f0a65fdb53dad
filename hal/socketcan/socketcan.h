/* SocketCAN HAL backend: the 12 valve boards on 1..8 SocketCAN buses.
 *
 *   socketcan://can0,can1,can2,can3[?opts]     (URL options: hal/socketcan/sc_url.h)
 *
 * open:  raw socket per bus (filters: EMCY, STATE, heartbeat; all error classes), NMT reset
 *        of every node, waits for the boot-up heartbeats, NMT start, waits until every node
 *        says OPERATIONAL. A node missing at open: -EHOSTUNREACH, and the message names it.
 * wait:  sends SYNC (counter c) on every bus, collects the state frames answering c until
 *        every live node answered or the timeout; 1 if any node answered, 0 if none did.
 *        A node that misses a cycle has its fault_mask bit set for that cycle; after `lost`
 *        cycles in a row it is LOST.
 * write: one command frame per joint (MODE_PD is closed here, on this cycle's state, and sent
 *        as torque: the bus budget has no room for PD frames). A command holding a non-finite
 *        value or an unknown mode is refused as a whole (-EDOM/-EINVAL) and every joint gets
 *        a SAFE command for the cycle instead.
 * safe:  a SAFE command for every joint now.
 * Lost node, bus-off, interface down (ENETDOWN, POLLERR: at once), a node in FAULT, a bus
 * error-passive for `passive` cycles, unsent frames (ENOBUFS after one retry) in `txfail` cycles
 * within 100: the backend latches the safe state (NMT enter-preop to every node, SAFE commands
 * from then on, fault_mask bits set) and queues a HAL_EV_FAULT and a HAL_EV_SAFE_STATE event
 * for hal_events (the control loop publishes them on HYQ_EVENT and prints them); it stays safe
 * until closed, also when a bus that was down is back (a HAL_EV_INFO says so). The nodes of a
 * bus that is down, or whose SYNC could not be sent, are not waited for. docs/can-bus.md
 * section 6 has the policies and their reasons. Bus statistics (hyq_bus_stats_t)
 * go on HYQ_BUS_STATS every 100 cycles, on an LCM of the backend's own on the URL's lcm=
 * option. hal_stats: the typed counters, and those of hal_socketcan_info shown by name.
 * The joint bus carries no IMU: the state's IMU fields read identity / +9.81 z. */
#ifndef HAL_SOCKETCAN_H
#define HAL_SOCKETCAN_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/canbus/canbus.h"
#include "hal/hal.h"

extern const hal_ops_t hal_socketcan_ops;

/* What the bus tools and tests read beyond the HAL interface (hyqctl prints it by name). */
typedef struct {
    int64_t cycles;           /* hal_wait calls that sent a SYNC */
    int64_t missed_cycles;    /* cycles in which some live node did not answer in time */
    int64_t overruns;         /* paced cycles that started late */
    int64_t cmd_refused;      /* commands refused as a whole (NaN, bad mode) */
    int64_t cmd_saturated;    /* joint commands clamped to the torque limit */
    int64_t seq_errors;       /* state frames with a stale seq, and missed answers */
    int64_t foreign;          /* frames of a node that is not on that bus */
    int64_t rx_overflow;      /* frames the kernel or a controller dropped, all buses */
    canbus_counters_t decode; /* all buses */
    int64_t last_latency_us;  /* SYNC sent -> last state frame received (kernel stamps) */
    int64_t max_latency_us;
    double mean_latency_us;
    int64_t tx_errors;        /* failed writes, all buses (a retry that failed counts again) */
    int64_t tx_retry_ok;      /* frames that went out on the retry after ENOBUFS/EAGAIN */
    int64_t tx_dropped;       /* frames not sent even after the retry */
    int64_t tx_missed_cycles; /* cycles in which some frame was not sent */
    int64_t passive_cycles;   /* cycles with some bus error-passive */
    int64_t socket_errors;    /* POLLERR on a bus socket (the interface went down) */
    bool safe_latched;
    uint32_t lost_mask;               /* bit j: joint j lost */
    int64_t answered[CANBUS_N_NODES]; /* per joint: cycles whose state arrived in time */
    char safe_reason[96];
} hal_socketcan_info_t;

/* h: open on the socketcan backend. 0, or -EINVAL (another backend). */
int hal_socketcan_info(const hal_t *h, hal_socketcan_info_t *out);

#endif
