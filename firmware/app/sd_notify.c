/* sd_notify: see sd_notify.h. */
#include "firmware/app/sd_notify.h"

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int parse_ll(const char *s, long long *v)
{
    char *end = NULL;
    errno = 0;
    long long x = strtoll(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || x <= 0) {
        return -1;
    }
    *v = x;
    return 0;
}

static int refuse(char *err, size_t n, const char *what, const char *value)
{
    if (err != NULL && n > 0) {
        snprintf(err, n, "%s='%s': malformed", what, value);
    }
    return -EINVAL;
}

int sdn_init(sdn_t *s, char *err, size_t n)
{
    memset(s, 0, sizeof *s);
    s->fd = -1;
    const char *path = getenv("NOTIFY_SOCKET");
    if (path == NULL || path[0] == '\0') {
        return 0;
    }
    size_t len = strlen(path);
    if ((path[0] != '/' && path[0] != '@') || len >= sizeof s->addr.sun_path) {
        return refuse(err, n, "NOTIFY_SOCKET", path);
    }
    const char *wd = getenv("WATCHDOG_USEC"), *pid = getenv("WATCHDOG_PID");
    long long us = 0, p = 0;
    if (wd != NULL && parse_ll(wd, &us) != 0) {
        return refuse(err, n, "WATCHDOG_USEC", wd);
    }
    if (pid != NULL && parse_ll(pid, &p) != 0) {
        return refuse(err, n, "WATCHDOG_PID", pid);
    }
    /* the watchdog is for the process it names (none named: for us) */
    s->watchdog_us = wd != NULL && (pid == NULL || p == (long long)getpid()) ? us : 0;
    s->addr.sun_family = AF_UNIX;
    memcpy(s->addr.sun_path, path, len);
    if (path[0] == '@') {
        s->addr.sun_path[0] = '\0'; /* the abstract namespace */
    }
    s->addr_len = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + len);
    s->fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    return s->fd < 0 ? -errno : 0;
}

int sdn_send(sdn_t *s, const char *msg)
{
    if (s->fd < 0) {
        return 0;
    }
    ssize_t r = sendto(s->fd, msg, strlen(msg), MSG_NOSIGNAL, (const struct sockaddr *)&s->addr,
                       s->addr_len);
    if (r < 0) {
        s->send_errors++;
        return -errno;
    }
    return 0;
}

void sdn_tick(sdn_t *s, int64_t now_us)
{
    if (s->fd < 0 || s->watchdog_us <= 0 || now_us < s->next_ping_us) {
        return;
    }
    s->next_ping_us = now_us + s->watchdog_us / 4;
    if (sdn_send(s, "WATCHDOG=1") == 0) {
        s->pings++;
    }
}

void sdn_close(sdn_t *s)
{
    if (s->fd >= 0) {
        (void)close(s->fd);
    }
    s->fd = -1;
}
