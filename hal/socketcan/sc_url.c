#include "hal/socketcan/sc_url.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcm_types/hyq_channels.h"

/* Parses a decimal in [lo, hi] from [p, end). */
static int parse_int(const char *p, const char *end, int64_t lo, int64_t hi, int64_t *out)
{
    if (p == end || end - p > 18) {
        return -EINVAL;
    }
    int64_t v = 0;
    for (; p < end; p++) {
        if (*p < '0' || *p > '9') {
            return -EINVAL;
        }
        v = v * 10 + (*p - '0');
    }
    if (v < lo || v > hi) {
        return -EINVAL;
    }
    *out = v;
    return 0;
}

static int bad(const char *what, const char *rest)
{
    fprintf(stderr, "hal_socketcan: bad URL \"socketcan://%s\": %s\n", rest, what);
    return -EINVAL;
}

/* The interface list [rest, ifs_end) into out->ifname. 0, or bad()'s -EINVAL. */
static int parse_ifs(const char *rest, const char *ifs_end, sc_url_t *out)
{
    const char *p = rest;
    while (p < ifs_end) {
        const char *c = memchr(p, ',', (size_t)(ifs_end - p));
        const char *e = c ? c : ifs_end;
        size_t n = (size_t)(e - p);
        if (n == 0 || n >= sizeof out->ifname[0]) {
            return bad("empty or too long interface name", rest);
        }
        if (out->n_buses == CANBUS_MAX_BUSES) {
            return bad("more than 8 interfaces", rest);
        }
        for (size_t i = 0; i < n; i++) {
            if (p[i] == '/' || p[i] == ' ' || p[i] == '&' || p[i] == '=') {
                return bad("bad character in interface name", rest);
            }
        }
        memcpy(out->ifname[out->n_buses++], p, n);
        p = c ? c + 1 : e;
        if (c && p == ifs_end) {
            return bad("empty interface name", rest);
        }
    }
    if (out->n_buses == 0) {
        return bad("no interface", rest);
    }
    return 0;
}

/* One option, KEY=VALUE in [p, e) with eq at the '=', into out (lcm= is the caller's). 0, or
 * bad()'s -EINVAL. */
static int parse_option(const char *p, const char *eq, const char *e, sc_url_t *out,
                        const char *rest)
{
    size_t klen = (size_t)(eq - p);
    int64_t v = 0;
    int rc = -EINVAL;
    if (klen == 9 && strncmp(p, "period_us", 9) == 0) {
        rc = parse_int(eq + 1, e, 100, 1000000, &out->period_us);
    } else if (klen == 4 && strncmp(p, "pace", 4) == 0) {
        rc = parse_int(eq + 1, e, 0, 1, &v);
        out->pace = (int)v;
    } else if (klen == 4 && strncmp(p, "lost", 4) == 0) {
        rc = parse_int(eq + 1, e, 1, 1000, &v);
        out->lost_cycles = (int)v;
    } else if (klen == 7 && strncmp(p, "passive", 7) == 0) {
        rc = parse_int(eq + 1, e, 0, 100000, &v);
        out->passive_limit = (int)v;
    } else if (klen == 6 && strncmp(p, "txfail", 6) == 0) {
        rc = parse_int(eq + 1, e, 1, 16, &v); /* SC_TXFAIL_MAX of socketcan.c */
        out->txfail_limit = (int)v;
    } else if (klen == 7 && strncmp(p, "boot_ms", 7) == 0) {
        rc = parse_int(eq + 1, e, 1, 60000, &v);
        out->boot_ms = (int)v;
    } else if (klen == 7 && strncmp(p, "bitrate", 7) == 0) {
        rc = parse_int(eq + 1, e, 10000, 8000000, &out->bitrate);
    } else if (klen == 3 && strncmp(p, "imu", 3) == 0) {
        size_t n = (size_t)(e - eq - 1);
        if (n == 0 || n >= sizeof out->imu_ifname || out->n_buses == CANBUS_MAX_BUSES) {
            return bad("bad imu interface (or 8 joint buses already)", rest);
        }
        memcpy(out->imu_ifname, eq + 1, n);
        out->imu_ifname[n] = '\0';
        rc = 0;
    } else if (klen == 7 && strncmp(p, "wait_us", 7) == 0) {
        rc = parse_int(eq + 1, e, 0, 10000000, &out->wait_us);
    } else {
        return bad("unknown option", rest);
    }
    if (rc < 0) {
        return bad("option value out of range", rest);
    }
    return 0;
}

int sc_url_parse(const char *rest, sc_url_t *out)
{
    memset(out, 0, sizeof *out);
    out->period_us = 1000;
    out->pace = 1;
    out->lost_cycles = 3;
    out->passive_limit = 100;
    out->txfail_limit = 3;
    out->boot_ms = 1000;
    out->bitrate = 1000000;
    snprintf(out->lcm_url, sizeof out->lcm_url, "%s", HYQ_LCM_DEFAULT_URL);
    if (rest == NULL) {
        return -EINVAL;
    }
    const char *q = strchr(rest, '?');
    int rc = parse_ifs(rest, q ? q : rest + strlen(rest), out);
    if (rc < 0 || q == NULL) {
        return rc;
    }
    const char *p = q + 1;
    while (*p != '\0') {
        if (strncmp(p, "lcm=", 4) == 0) {
            const char *u = p + 4;
            if (strlen(u) >= sizeof out->lcm_url) {
                return bad("lcm URL too long", rest);
            }
            snprintf(out->lcm_url, sizeof out->lcm_url, "%s", strcmp(u, "none") == 0 ? "" : u);
            return 0;
        }
        const char *amp = strchr(p, '&');
        const char *e = amp ? amp : p + strlen(p);
        const char *eq = memchr(p, '=', (size_t)(e - p));
        if (eq == NULL) {
            return bad("option without '='", rest);
        }
        if ((rc = parse_option(p, eq, e, out, rest)) < 0) {
            return rc;
        }
        p = amp ? amp + 1 : e;
    }
    return 0;
}
