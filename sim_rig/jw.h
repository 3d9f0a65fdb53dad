/* jw: a JSON object written member by member into the caller's buffer (no allocation), so
 * that the grading, the domain's values and a tool's own fields go out as one object through
 * one writer. The layout is the project's one-line form: {"a": 1, "b": [1, 2], "c": {"x": 0}}.
 * Numbers are formatted with the printf format given (the grading's precision is part of its
 * output); a non-finite number is written as null (JSON has no NaN). A key of NULL writes an
 * array element. Overflow, a bad nesting or a format error is sticky: jw_end returns -1. */
#ifndef SIM_JW_H
#define SIM_JW_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { JW_MAX_DEPTH = 8 };

typedef struct {
    char *buf;
    size_t cap, len;
    int depth;
    int count[JW_MAX_DEPTH]; /* members written at each open level */
    int failed;
} jw_t;

/* Starts the top-level object in buf (cap bytes, NUL-terminated as it goes). */
void jw_begin(jw_t *w, char *buf, size_t cap);
/* Closes the top-level object; 0, or -1 if anything failed (w->buf then holds a prefix). */
int jw_end(jw_t *w);

void jw_num(jw_t *w, const char *key, const char *fmt, double v);
void jw_int(jw_t *w, const char *key, long long v);
void jw_uint(jw_t *w, const char *key, unsigned long long v);
void jw_bool(jw_t *w, const char *key, int v);
void jw_null(jw_t *w, const char *key);
/* A string value, escaped (", \ and control characters). */
void jw_str(jw_t *w, const char *key, const char *s);
/* A value already formatted as JSON (a number from sim_opt_format_number, say). */
void jw_raw(jw_t *w, const char *key, const char *json);
void jw_obj(jw_t *w, const char *key);
void jw_obj_end(jw_t *w);
void jw_arr(jw_t *w, const char *key);
void jw_arr_end(jw_t *w);

#ifdef __cplusplus
}
#endif

#endif
