/* jw: JSON object writer. See jw.h. */
#include "sim_rig/jw.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

__attribute__((format(printf, 2, 3))) static void put(jw_t *w, const char *fmt, ...)
{
    if (w->failed) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(w->buf + w->len, w->cap - w->len, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= w->cap - w->len) {
        w->failed = 1;
        w->buf[w->len] = '\0';
        return;
    }
    w->len += (size_t)n;
}

/* The separator and the key of the next member (or element, key NULL). */
static void next(jw_t *w, const char *key)
{
    if (w->depth < 1) {
        w->failed = 1;
        return;
    }
    if (w->count[w->depth - 1]++ > 0) {
        put(w, ", ");
    }
    if (key) {
        put(w, "\"%s\": ", key);
    }
}

void jw_begin(jw_t *w, char *buf, size_t cap)
{
    memset(w, 0, sizeof *w);
    w->buf = buf;
    w->cap = cap;
    if (!buf || cap == 0) {
        w->failed = 1;
        return;
    }
    buf[0] = '\0';
    put(w, "{");
    w->depth = 1;
}

int jw_end(jw_t *w)
{
    if (w->depth != 1) {
        w->failed = 1;
    }
    put(w, "}");
    w->depth = 0;
    return w->failed ? -1 : 0;
}

void jw_num(jw_t *w, const char *key, const char *fmt, double v)
{
    next(w, key);
    if (!isfinite(v)) {
        put(w, "null");
        return;
    }
    char tmp[64];
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
    int n = snprintf(tmp, sizeof tmp, fmt, v);
#pragma GCC diagnostic pop
    if (n < 0 || (size_t)n >= sizeof tmp) {
        w->failed = 1;
        return;
    }
    put(w, "%s", tmp);
}

void jw_int(jw_t *w, const char *key, long long v)
{
    next(w, key);
    put(w, "%lld", v);
}

void jw_uint(jw_t *w, const char *key, unsigned long long v)
{
    next(w, key);
    put(w, "%llu", v);
}

void jw_bool(jw_t *w, const char *key, int v)
{
    next(w, key);
    put(w, "%s", v ? "true" : "false");
}

void jw_null(jw_t *w, const char *key)
{
    next(w, key);
    put(w, "null");
}

void jw_str(jw_t *w, const char *key, const char *s)
{
    next(w, key);
    put(w, "\"");
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        if (*p == '"' || *p == '\\') {
            put(w, "\\%c", *p);
        } else if (*p < 0x20) {
            put(w, "\\u%04x", *p);
        } else {
            put(w, "%c", *p);
        }
    }
    put(w, "\"");
}

void jw_raw(jw_t *w, const char *key, const char *json)
{
    next(w, key);
    put(w, "%s", json);
}

static void open_level(jw_t *w, const char *key, char c)
{
    next(w, key);
    put(w, "%c", c);
    if (w->depth >= JW_MAX_DEPTH) {
        w->failed = 1;
        return;
    }
    w->count[w->depth++] = 0;
}

static void close_level(jw_t *w, char c)
{
    if (w->depth < 2) {
        w->failed = 1;
        return;
    }
    w->depth--;
    put(w, "%c", c);
}

void jw_obj(jw_t *w, const char *key)
{
    open_level(w, key, '{');
}

void jw_obj_end(jw_t *w)
{
    close_level(w, '}');
}

void jw_arr(jw_t *w, const char *key)
{
    open_level(w, key, '[');
}

void jw_arr_end(jw_t *w)
{
    close_level(w, ']');
}
