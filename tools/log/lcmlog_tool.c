/* lcmlog-tool: a test helper that reads LCM logs with liblcm's eventlog API, so the checks of
 * hyq-log compare against a reader that is not hyq-log's own.
 *   lcmlog-tool count LOG                 "CHANNEL N" per channel (sorted), then "total N"
 *   lcmlog-tool drop IN OUT CHANNEL A-B,C  copy IN to OUT without CHANNEL's messages number
 *                                          A..B and C (0-based, counted on CHANNEL only)
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

enum { MAX_CHANNELS = 256, MAX_RANGES = 64 };

typedef struct {
    char name[256];
    long count;
} chan_count_t;

static int cmp_chan(const void *a, const void *b)
{
    return strcmp(((const chan_count_t *)a)->name, ((const chan_count_t *)b)->name);
}

static int count(const char *path)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (log == NULL) {
        fprintf(stderr, "lcmlog-tool: cannot read %s: %s\n", path, strerror(errno));
        return 1;
    }
    static chan_count_t ch[MAX_CHANNELS];
    int n = 0;
    long total = 0;
    lcm_eventlog_event_t *e;
    while ((e = lcm_eventlog_read_next_event(log)) != NULL) {
        int i = 0;
        while (i < n && (strlen(ch[i].name) != (size_t)e->channellen ||
                         memcmp(ch[i].name, e->channel, (size_t)e->channellen) != 0)) {
            i++;
        }
        if (i == n) {
            if (n == MAX_CHANNELS || e->channellen <= 0 || e->channellen >= 256) {
                fprintf(stderr, "lcmlog-tool: %s: too many channels or a bad channel name\n", path);
                lcm_eventlog_free_event(e);
                lcm_eventlog_destroy(log);
                return 1;
            }
            memcpy(ch[n].name, e->channel, (size_t)e->channellen);
            ch[n].name[e->channellen] = '\0';
            ch[n].count = 0;
            n++;
        }
        ch[i].count++;
        total++;
        lcm_eventlog_free_event(e);
    }
    lcm_eventlog_destroy(log);
    qsort(ch, (size_t)n, sizeof ch[0], cmp_chan);
    for (int i = 0; i < n; i++) {
        printf("%s %ld\n", ch[i].name, ch[i].count);
    }
    printf("total %ld\n", total);
    return 0;
}

static int parse_ranges(const char *spec, long lo[], long hi[], int *n)
{
    *n = 0;
    const char *p = spec;
    while (*p != '\0') {
        char *end;
        long a = strtol(p, &end, 10);
        long b = a;
        if (end == p || a < 0) {
            return -1;
        }
        if (*end == '-') {
            p = end + 1;
            b = strtol(p, &end, 10);
            if (end == p || b < a) {
                return -1;
            }
        }
        if (*n == MAX_RANGES) {
            return -1;
        }
        lo[*n] = a;
        hi[*n] = b;
        (*n)++;
        if (*end == ',') {
            end++;
        } else if (*end != '\0') {
            return -1;
        }
        p = end;
    }
    return *n > 0 ? 0 : -1;
}

static int drop(const char *in, const char *out, const char *channel, const char *spec)
{
    long lo[MAX_RANGES], hi[MAX_RANGES];
    int nr;
    if (parse_ranges(spec, lo, hi, &nr) != 0) {
        fprintf(stderr, "lcmlog-tool: bad range list '%s' (want A-B,C,...)\n", spec);
        return 2;
    }
    lcm_eventlog_t *src = lcm_eventlog_create(in, "r");
    if (src == NULL) {
        fprintf(stderr, "lcmlog-tool: cannot read %s: %s\n", in, strerror(errno));
        return 1;
    }
    lcm_eventlog_t *dst = lcm_eventlog_create(out, "w");
    if (dst == NULL) {
        fprintf(stderr, "lcmlog-tool: cannot write %s: %s\n", out, strerror(errno));
        lcm_eventlog_destroy(src);
        return 1;
    }
    long index = 0, dropped = 0;
    int rc = 0;
    lcm_eventlog_event_t *e;
    while ((e = lcm_eventlog_read_next_event(src)) != NULL) {
        int skip = 0;
        if (strlen(channel) == (size_t)e->channellen &&
            memcmp(channel, e->channel, (size_t)e->channellen) == 0) {
            for (int r = 0; r < nr; r++) {
                skip |= index >= lo[r] && index <= hi[r];
            }
            index++;
        }
        if (skip) {
            dropped++;
        } else if (lcm_eventlog_write_event(dst, e) != 0) {
            fprintf(stderr, "lcmlog-tool: write to %s failed\n", out);
            rc = 1;
        }
        lcm_eventlog_free_event(e);
        if (rc) {
            break;
        }
    }
    lcm_eventlog_destroy(src);
    lcm_eventlog_destroy(dst);
    printf("dropped %ld of %ld %s messages\n", dropped, index, channel);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "count") == 0) {
        return count(argv[2]);
    }
    if (argc == 6 && strcmp(argv[1], "drop") == 0) {
        return drop(argv[2], argv[3], argv[4], argv[5]);
    }
    fprintf(stderr, "usage: lcmlog-tool count LOG\n"
                    "       lcmlog-tool drop IN OUT CHANNEL A-B,C,...\n");
    return 2;
}
