#include "lcm_types/hyq_lcm_url.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcm_types/hyq_channels.h"

#define URL_MAX_LEN 255

typedef struct {
    char *err;
    size_t err_len;
    const char *what; /* "LCM URL" or "$LCM_DEFAULT_URL" */
    const char *url;
} ctx_t;

__attribute__((format(printf, 2, 3))) static const char *bad(const ctx_t *c, const char *fmt, ...)
{
    if (c->err == NULL || c->err_len == 0) {
        return NULL;
    }
    char why[160];
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    (void)snprintf(c->err, c->err_len, "%s '%.*s': %s", c->what, URL_MAX_LEN, c->url, why);
    return NULL;
}

/* Decimal in [lo, hi], the whole of [s, s + n): digits only, no sign, no leading zero (liblcm
 * reads "010" as octal). */
static int parse_dec(const char *s, size_t n, unsigned long long lo, unsigned long long hi,
                     unsigned long long *out)
{
    if (n == 0 || n > 19 || (n > 1 && s[0] == '0')) {
        return -1;
    }
    unsigned long long v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9') {
            return -1;
        }
        v = v * 10u + (unsigned long long)(s[i] - '0');
    }
    if (v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

/* "A.B.C.D" in [s, s + n), each a decimal 0..255; the first octet is returned. */
static int parse_ipv4(const char *s, size_t n, unsigned *first_octet)
{
    const char *end = s + n;
    for (int i = 0; i < 4; i++) {
        const char *dot = i < 3 ? memchr(s, '.', (size_t)(end - s)) : end;
        unsigned long long octet;
        if (dot == NULL || parse_dec(s, (size_t)(dot - s), 0, 255, &octet) != 0) {
            return -1;
        }
        if (i == 0) {
            *first_octet = (unsigned)octet;
        }
        s = dot + 1;
    }
    return 0;
}

typedef enum { OPT_DEC, OPT_MODE, OPT_SPEED } opt_kind_t;

typedef struct {
    const char *key;
    opt_kind_t kind;
    unsigned long long lo, hi;
} opt_spec_t;

/* Options "k=v&k=v" in [s, s + n) against the table; each key at most once. */
static int check_opts(const ctx_t *c, const char *s, size_t n, const opt_spec_t *spec,
                      size_t n_spec)
{
    unsigned seen = 0;
    const char *end = s + n;
    while (s < end) {
        const char *amp = memchr(s, '&', (size_t)(end - s));
        const char *e = amp ? amp : end;
        const char *eq = memchr(s, '=', (size_t)(e - s));
        if (eq == NULL || eq == s || eq + 1 == e) {
            bad(c, "option '%.*s' is not KEY=VALUE", (int)(e - s), s);
            return -1;
        }
        size_t klen = (size_t)(eq - s), vlen = (size_t)(e - eq - 1);
        const char *v = eq + 1;
        size_t i = 0;
        while (i < n_spec && (strlen(spec[i].key) != klen || memcmp(spec[i].key, s, klen) != 0)) {
            i++;
        }
        if (i == n_spec) {
            bad(c, "unknown option '%.*s'", (int)klen, s);
            return -1;
        }
        if (seen & (1u << i)) {
            bad(c, "option '%s' given twice", spec[i].key);
            return -1;
        }
        seen |= 1u << i;
        unsigned long long u;
        int ok = 0;
        if (spec[i].kind == OPT_DEC) {
            ok = parse_dec(v, vlen, spec[i].lo, spec[i].hi, &u) == 0;
        } else if (spec[i].kind == OPT_MODE) {
            ok = vlen == 1 && (v[0] == 'r' || v[0] == 'w' || v[0] == 'a');
        } else {
            char num[32];
            if (vlen < sizeof num) {
                memcpy(num, v, vlen);
                num[vlen] = '\0';
                char *stop = NULL;
                double x = strtod(num, &stop);
                ok = stop == num + vlen && isfinite(x) && x >= 0.0;
            }
        }
        if (!ok) {
            if (spec[i].kind == OPT_DEC) {
                bad(c, "option %s='%.*s': expected a decimal in [%llu, %llu]", spec[i].key,
                    (int)vlen, v, spec[i].lo, spec[i].hi);
            } else if (spec[i].kind == OPT_MODE) {
                bad(c, "option mode='%.*s': expected r, w or a", (int)vlen, v);
            } else {
                bad(c, "option %s='%.*s': expected a finite number >= 0", spec[i].key, (int)vlen,
                    v);
            }
            return -1;
        }
        s = amp ? amp + 1 : end;
        if (amp != NULL && s == end) {
            bad(c, "empty option after '&'");
            return -1;
        }
    }
    return 0;
}

/* The options after '?' at q (NULL: none) up to end. */
static int check_query(const ctx_t *c, const char *q, const char *end, const opt_spec_t *spec,
                       size_t n_spec)
{
    if (q == NULL) {
        return 0;
    }
    if (q + 1 == end) {
        bad(c, "empty options after '?'");
        return -1;
    }
    return check_opts(c, q + 1, (size_t)(end - q - 1), spec, n_spec);
}

static int check_udpm(const ctx_t *c, const char *net, size_t n)
{
    static const opt_spec_t opts[] = {
        {"ttl", OPT_DEC, 0, 255},
        {"recv_buf_size", OPT_DEC, 1, 1ull << 30},
    };
    const char *q = memchr(net, '?', n);
    size_t hp_len = q ? (size_t)(q - net) : n;
    const char *colon = memchr(net, ':', hp_len);
    if (colon == NULL) {
        bad(c, "expected udpm://A.B.C.D:PORT (the port is required)");
        return -1;
    }
    unsigned first = 0;
    if (parse_ipv4(net, (size_t)(colon - net), &first) != 0) {
        bad(c, "address '%.*s' is not a dotted-quad IPv4 address", (int)(colon - net), net);
        return -1;
    }
    if (first < 224 || first > 239) {
        bad(c, "address '%.*s' is not multicast (224.0.0.0 to 239.255.255.255)", (int)(colon - net),
            net);
        return -1;
    }
    unsigned long long port;
    const char *p = colon + 1;
    if (parse_dec(p, (size_t)(net + hp_len - p), 1, 65535, &port) != 0) {
        bad(c, "port '%.*s' is not a decimal in [1, 65535]", (int)(net + hp_len - p), p);
        return -1;
    }
    return check_query(c, q, net + n, opts, sizeof opts / sizeof opts[0]);
}

static int check_file(const ctx_t *c, const char *net, size_t n)
{
    static const opt_spec_t opts[] = {
        {"mode", OPT_MODE, 0, 0},
        {"speed", OPT_SPEED, 0, 0},
        {"start_timestamp", OPT_DEC, 0, 1ull << 62},
    };
    const char *q = memchr(net, '?', n);
    if (q == net || n == 0) {
        bad(c, "expected file://PATH");
        return -1;
    }
    return check_query(c, q, net + n, opts, sizeof opts / sizeof opts[0]);
}

const char *hyq_lcm_url(const char *url, unsigned flags, char *err, size_t err_len)
{
    ctx_t c = {err, err_len, "LCM URL", url};
    if (url == NULL || url[0] == '\0') {
        const char *env = getenv("LCM_DEFAULT_URL");
        if (env != NULL && env[0] != '\0') {
            c.what = "$LCM_DEFAULT_URL";
            url = env;
        } else {
            url = HYQ_LCM_DEFAULT_URL;
        }
        c.url = url;
    }
    size_t n = strlen(url);
    if (n > URL_MAX_LEN) {
        return bad(&c, "longer than %d characters", URL_MAX_LEN);
    }
    for (size_t i = 0; i < n; i++) {
        if (url[i] <= ' ' || url[i] > '~') {
            return bad(&c, "character %zu is not printable ASCII", i + 1);
        }
    }
    const char *sep = strstr(url, "://");
    if (sep == NULL) {
        return bad(&c, "not an LCM URL (expected udpm://A.B.C.D:PORT?ttl=0 or memq://)");
    }
    size_t scheme_len = (size_t)(sep - url);
    const char *net = sep + 3;
    size_t net_len = n - scheme_len - 3;
    int rc;
    if (scheme_len == 4 && memcmp(url, "udpm", 4) == 0) {
        rc = check_udpm(&c, net, net_len);
    } else if (scheme_len == 4 && memcmp(url, "memq", 4) == 0) {
        rc = net_len == 0 ? 0 : -1;
        if (rc != 0) {
            bad(&c, "memq:// takes nothing after the scheme");
        }
    } else if (scheme_len == 4 && memcmp(url, "file", 4) == 0 && (flags & HYQ_LCM_URL_LOG)) {
        rc = check_file(&c, net, net_len);
    } else {
        return bad(&c,
                   "scheme '%.*s://' is not supported here (udpm://A.B.C.D:PORT?ttl=0, memq://%s)",
                   (int)(scheme_len > 16 ? 16 : scheme_len), url,
                   (flags & HYQ_LCM_URL_LOG) ? ", file://PATH" : "");
    }
    return rc == 0 ? url : NULL;
}
