/* The SocketCAN adapter: the one file that includes the Linux CAN headers (Zephyr's
 * can_native_linux style). A raw socket per interface, non-blocking, with kernel filters,
 * error frames, receive-overflow counting (SO_RXQ_OVFL) and receive timestamps (SO_TIMESTAMP).
 *
 * Every failing syscall prints "can_sock: IFACE: SYSCALL: strerror" on stderr and returns
 * -errno, so that a tool or the HAL can pass the figure on. */
#ifndef CAN_SOCK_H
#define CAN_SOCK_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/canbus/canbus.h"

/* The values of hyq_bus_stats_t BUS_*. */
enum can_sock_bus_state {
    CAN_SOCK_BUS_ACTIVE = 0,
    CAN_SOCK_BUS_WARNING = 1,
    CAN_SOCK_BUS_PASSIVE = 2,
    CAN_SOCK_BUS_OFF = 3,
    CAN_SOCK_BUS_DOWN = 4,
};

typedef struct {
    uint32_t id;
    uint32_t mask;
} can_sock_filter_t;

typedef struct {
    uint64_t rx_frames;
    uint64_t tx_frames;
    uint64_t tx_errors;     /* failed writes (ENOBUFS, EAGAIN, ENETDOWN...) */
    uint64_t rx_overflow;   /* frames the kernel dropped for this socket (SO_RXQ_OVFL) */
    uint64_t error_frames;  /* CAN error frames received */
    uint64_t ctrl_overflow; /* controller rx/tx overflow reported in error frames */
    uint64_t rx_bits;       /* exact bits of received + sent frames, for the load meter */
    uint64_t tx_bits;
} can_sock_counters_t;

typedef struct {
    int fd;
    char ifname[16];
    uint32_t kernel_drops; /* last SO_RXQ_OVFL value (cumulative per socket) */
    int bus_state;         /* enum can_sock_bus_state, from error frames */
    can_sock_counters_t cnt;
} can_sock_t;

/* Opens a raw socket bound to ifname with the given filters (n_filters 0: receive all) and, if
 * err_frames, every error class. Non-blocking. */
int can_sock_open(can_sock_t *s, const char *ifname, const can_sock_filter_t *filters,
                  int n_filters, bool err_frames);
void can_sock_close(can_sock_t *s);
/* 0 sent; -errno (counted in tx_errors; ENETDOWN/ENXIO also set the bus DOWN). */
int can_sock_send(can_sock_t *s, const canbus_frame_t *f);
/* 1: a frame (error frames too, flag CANBUS_F_ERR, already applied to bus_state), 0: none
 * waiting, -errno. t_us: kernel receive time (CLOCK_REALTIME, us). */
int can_sock_recv(can_sock_t *s, canbus_frame_t *f, int64_t *t_us);
/* After poll said POLLERR: takes the socket's pending error (SO_ERROR, which clears it, so that
 * poll stops reporting it) and returns it as -errno, 0 if none. ENETDOWN (the interface went
 * down), ENODEV and ENXIO set the bus DOWN. */
int can_sock_take_error(can_sock_t *s);

/* Pure: the bus state after an error frame (CANBUS_F_ERR set; id = error class bits,
 * data = the kernel's error frame payload). *ctrl_overflow set if the controller lost
 * frames. Not an error frame: prev_state. */
int can_sock_error_state(const canbus_frame_t *f, int prev_state, bool *ctrl_overflow);
const char *can_sock_bus_state_name(int bus_state);
/* CLOCK_REALTIME in us (the clock of SO_TIMESTAMP). */
int64_t can_sock_now_us(void);

#endif
