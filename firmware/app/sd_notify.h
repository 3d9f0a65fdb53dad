/* sd_notify: systemd's readiness and watchdog protocol, without libsystemd (one datagram to
 * $NOTIFY_SOCKET; sd_notify(3)). Under a unit with Type=notify and WatchdogSec=, hyqctl says
 * READY=1 once its loop runs and WATCHDOG=1 from the loop itself: a loop that hangs stops the
 * pings, systemd kills hyqctl, and the boards' command watchdog takes the valves safe.
 * Outside systemd ($NOTIFY_SOCKET unset) everything here does nothing. No allocation. */
#ifndef FIRMWARE_APP_SD_NOTIFY_H
#define FIRMWARE_APP_SD_NOTIFY_H

#include <stdint.h>
#include <sys/socket.h>
#include <sys/un.h>

typedef struct {
    int fd; /* -1: not under systemd (or the socket was refused) */
    struct sockaddr_un addr;
    socklen_t addr_len;
    int64_t watchdog_us;  /* WATCHDOG_USEC for this process, 0: no watchdog */
    int64_t next_ping_us; /* the next WATCHDOG=1 is due then */
    int64_t pings, send_errors;
} sdn_t;

/* Reads $NOTIFY_SOCKET, $WATCHDOG_USEC and $WATCHDOG_PID. 0 (also when not under systemd), or
 * -EINVAL with err naming the variable that is malformed (the unit is then broken: said, not
 * ignored). */
int sdn_init(sdn_t *s, char *err, size_t n);
/* A state line ("READY=1", "STOPPING=1", "STATUS=..."). 0, or a negative errno. */
int sdn_send(sdn_t *s, const char *msg);
/* From the control loop, every period: WATCHDOG=1 at a quarter of the watchdog time. */
void sdn_tick(sdn_t *s, int64_t now_us);
void sdn_close(sdn_t *s);

#endif
