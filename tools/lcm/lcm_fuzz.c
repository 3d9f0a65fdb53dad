/* hyq-lcm-fuzz: hostile LCM datagrams over real UDP multicast, written byte by byte (not through
 * liblcm, which would only send well-formed ones).
 *
 *   hyq-lcm-fuzz --lcm URL --probe NAME [--valid]   one probe of issue 13 (--list names them),
 *                                                   then (--valid) one well-formed gait command
 *   hyq-lcm-fuzz --lcm URL --count N [--rate R] [--seed S] [--sockets K]
 *       N datagrams at R per second (default 20000) from K sockets (default 8: distinct source
 *       ports, so several reassembly buffers at once), a mix of
 *         lc02-struct   LC02 on a project channel, the type's fingerprint, random field bytes
 *         lc02-random   LC02 on a project channel, random payload of random length
 *         lc03          LC03 fragments: random seq/size/offset/numbering, near-valid and wild
 *         truncated     a well-formed LC02/LC03 datagram cut short
 *         oversized     LC02 with trailing bytes after the type, or a 65507-byte datagram
 *         garbage       random bytes, sometimes behind an LC02/LC03 magic
 *       and prints "sent N datagrams: class=count ...; send errors E; T s".
 * URL is a udpm:// URL (hyq_lcm_url checks it); ttl=0 keeps everything on this host. */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hyq_bus_stats_t.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

#define MAGIC_SHORT   0x4c433032u /* "LC02" */
#define MAGIC_LONG    0x4c433033u /* "LC03" */
#define DGRAM_MAX     65507       /* largest IPv4 UDP payload */
#define FRAG_PAYLOAD  65487       /* liblcm's LCM_FRAGMENT_MAX_PAYLOAD */
#define MAX_SOCKETS   64
#define PROBE_CHANNEL HYQ_CH_GAIT_CMD

typedef struct {
    int fd[MAX_SOCKETS];
    int n_fd;
    struct sockaddr_in dest;
    uint64_t rng;
    uint32_t seqno;
    long long errors;
    double pace_s; /* probes: a pause after each datagram (the default socket buffer of the
                      receiver holds ~3 full-size fragments) */
} fuzz_t;

/* One project type: its channel and a zero message encoded (fingerprint + size). */
typedef struct {
    const char *channel;
    uint8_t enc[4096];
    int size;
} type_sample_t;

static type_sample_t types[7];
static int n_types;

static uint64_t rnd(fuzz_t *f)
{
    /* xorshift64*: reproducible from --seed, good enough to pick bytes */
    f->rng ^= f->rng >> 12;
    f->rng ^= f->rng << 25;
    f->rng ^= f->rng >> 27;
    return f->rng * 2685821657736338717ull;
}

static uint32_t rnd_below(fuzz_t *f, uint32_t n)
{
    return n == 0 ? 0 : (uint32_t)(rnd(f) % n);
}

static void rnd_bytes(fuzz_t *f, uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        p[i] = (uint8_t)rnd(f);
    }
}

static void put32(uint8_t *p, uint32_t v)
{
    v = htonl(v);
    memcpy(p, &v, 4);
}

static void put16(uint8_t *p, uint16_t v)
{
    v = htons(v);
    memcpy(p, &v, 2);
}

static void sleep_s(double s);

static void send_dgram(fuzz_t *f, const uint8_t *buf, size_t n)
{
    int fd = f->fd[rnd_below(f, (uint32_t)f->n_fd)];
    if (sendto(fd, buf, n, 0, (const struct sockaddr *)&f->dest, sizeof f->dest) != (ssize_t)n) {
        f->errors++;
    }
    if (f->pace_s > 0.0) {
        sleep_s(f->pace_s);
    }
}

/* LC02 datagram: header, channel (with its NUL unless nul == 0), payload. Returns its size. */
static size_t make_short(uint8_t *buf, uint32_t seq, const char *ch, int nul, const uint8_t *data,
                         size_t len)
{
    put32(buf, MAGIC_SHORT);
    put32(buf + 4, seq);
    size_t n = strlen(ch);
    memcpy(buf + 8, ch, n);
    size_t off = 8 + n + (nul ? 1u : 0u);
    if (nul) {
        buf[8 + n] = 0;
    }
    if (len > DGRAM_MAX - off) {
        len = DGRAM_MAX - off;
    }
    if (len > 0) {
        memcpy(buf + off, data, len);
    }
    return off + len;
}

/* LC03 datagram: header, then for fragment 0 the channel (NUL unless nul == 0), payload. */
static size_t make_frag(uint8_t *buf, uint32_t seq, uint32_t msg_size, uint32_t offset, uint16_t no,
                        uint16_t n_frags, const char *ch, int nul, const uint8_t *data, size_t len)
{
    put32(buf, MAGIC_LONG);
    put32(buf + 4, seq);
    put32(buf + 8, msg_size);
    put32(buf + 12, offset);
    put16(buf + 16, no);
    put16(buf + 18, n_frags);
    size_t off = 20;
    if (ch != NULL) {
        size_t n = strlen(ch);
        memcpy(buf + off, ch, n);
        off += n;
        if (nul) {
            buf[off++] = 0;
        }
    }
    if (len > DGRAM_MAX - off) {
        len = DGRAM_MAX - off;
    }
    if (len > 0) {
        memcpy(buf + off, data, len);
    }
    return off + len;
}

static void init_types(void)
{
    hyq_robot_state_t st;
    hyq_joint_cmd_t jc;
    hyq_ctl_status_t cs;
    hyq_event_t ev;
    hyq_gait_cmd_t gc;
    hyq_bus_stats_t bs;
    hyq_sim_truth_t tr;
    memset(&st, 0, sizeof st);
    memset(&jc, 0, sizeof jc);
    memset(&cs, 0, sizeof cs);
    memset(&ev, 0, sizeof ev);
    memset(&gc, 0, sizeof gc);
    memset(&bs, 0, sizeof bs);
    memset(&tr, 0, sizeof tr);
    n_types = 0;
#define ADD(CH, T, V)                                                                              \
    do {                                                                                           \
        type_sample_t *t = &types[n_types++];                                                      \
        t->channel = (CH);                                                                         \
        t->size = T##_encode(t->enc, 0, (int)sizeof t->enc, &(V));                                 \
    } while (0)
    ADD(HYQ_CH_STATE, hyq_robot_state_t, st);
    ADD(HYQ_CH_CMD, hyq_joint_cmd_t, jc);
    ADD(HYQ_CH_STATUS, hyq_ctl_status_t, cs);
    ADD(HYQ_CH_EVENT, hyq_event_t, ev);
    ADD(HYQ_CH_GAIT_CMD, hyq_gait_cmd_t, gc);
    ADD(HYQ_CH_BUS_STATS, hyq_bus_stats_t, bs);
    ADD(HYQ_CH_SIM_TRUTH, hyq_sim_truth_t, tr);
#undef ADD
}

/* The well-formed gait command sent after a probe: "set" with nothing set (changes nothing). */
static void send_valid(fuzz_t *f, uint8_t *buf)
{
    hyq_gait_cmd_t gc;
    memset(&gc, 0, sizeof gc);
    gc.action = HYQ_GAIT_CMD_T_ACTION_NONE;
    uint8_t enc[256];
    int n = hyq_gait_cmd_t_encode(enc, 0, (int)sizeof enc, &gc);
    send_dgram(f, buf, make_short(buf, f->seqno++, PROBE_CHANNEL, 1, enc, (size_t)n));
}

/* ---- probes ------------------------------------------------------------------------------ */
/* A 70000-byte message (2 fragments, like liblcm's own sender) for the reassembly probes. */
#define BIG     70000u
#define FIRST_N (FRAG_PAYLOAD - (sizeof PROBE_CHANNEL)) /* payload bytes in fragment 0 */

/* A datagram on a channel nobody subscribes to, of zeros: liblcm drops it and receives the next
 * datagram into the same buffer, so bytes past the end of that one read as zeros (an unpatched
 * strlen then ends the channel name right after it). */
static void primer(fuzz_t *f, uint8_t *buf, uint8_t *data)
{
    memset(data, 0, 2048);
    send_dgram(f, buf, make_short(buf, f->seqno++, "P", 1, data, 2048));
    sleep_s(0.005);
}

static void probe(fuzz_t *f, const char *name, uint8_t *buf, uint8_t *data)
{
    uint32_t s = f->seqno++;
    const char *ch = PROBE_CHANNEL;
    primer(f, buf, data);
    memset(data, 0x5a, DGRAM_MAX);
    if (strcmp(name, "frag-wrap") == 0) { /* issue 13 probe 1, byte for byte */
        send_dgram(f, buf, make_frag(buf, s, 1024, 0xFFFFFFF0u, 0, 2, ch, 1, data, 32));
    } else if (strcmp(name, "frag-200mb") == 0) { /* probe 2: a first fragment of 200 MB */
        uint32_t size = 200u * 1000u * 1000u;
        send_dgram(
            f, buf,
            make_frag(buf, s, size, 0, 0, (uint16_t)(size / FRAG_PAYLOAD + 1), ch, 1, data, 1000));
    } else if (strcmp(name, "lc03-short") == 0) { /* LC03 headers cut at 4..19 bytes */
        for (size_t n = 4; n < 20; n++) {
            make_frag(buf, s, 1024, 16, 1, 2, NULL, 0, NULL, 0);
            send_dgram(f, buf, n);
        }
    } else if (strcmp(name, "lc02-short") == 0) { /* 0..8 bytes: no channel at all */
        make_short(buf, s, "", 0, NULL, 0);
        for (size_t n = 0; n <= 8; n++) {
            send_dgram(f, buf, n);
        }
    } else if (strcmp(name, "lc02-nonul") == 0) { /* the name runs to the end of the datagram */
        send_dgram(f, buf, make_short(buf, s, ch, 0, NULL, 0));
    } else if (strcmp(name, "lc02-longname") == 0) { /* a 200-character name */
        char longname[201];
        memset(longname, 'A', 200);
        longname[200] = '\0';
        send_dgram(f, buf, make_short(buf, s, longname, 1, data, 64));
    } else if (strcmp(name, "lc03-nonul") == 0) { /* first fragment, name without its NUL */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 0, NULL, 0));
    } else if (strcmp(name, "lc03-nonul-wrap") == 0) { /* ... at offset 1: frag_size wraps */
        send_dgram(f, buf, make_frag(buf, s, BIG, 1, 0, 2, ch, 0, NULL, 0));
    } else if (strcmp(name, "fragno-ge-n") == 0) { /* fragment 5 of a 2-fragment message */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
        send_dgram(f, buf,
                   make_frag(buf, s, BIG, (uint32_t)FIRST_N, 5, 2, NULL, 0, data, BIG - FIRST_N));
    } else if (strcmp(name, "zero-frags") == 0) { /* a message in 0 fragments */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 0, ch, 1, data, FIRST_N));
    } else if (strcmp(name, "overlap") == 0) { /* fragment 1 written over fragment 0 */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 1, 2, NULL, 0, data, BIG - FIRST_N));
    } else if (strcmp(name, "dup") == 0) { /* fragment 0 twice */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
    } else if (strcmp(name, "past-end") == 0) { /* fragment 1 runs 1 byte past the message */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
        send_dgram(
            f, buf,
            make_frag(buf, s, BIG, (uint32_t)FIRST_N, 1, 2, NULL, 0, data, BIG - FIRST_N + 1));
    } else if (strcmp(name, "lc03-valid") == 0) { /* control: a well-formed 70000-byte message */
        send_dgram(f, buf, make_frag(buf, s, BIG, 0, 0, 2, ch, 1, data, FIRST_N));
        send_dgram(f, buf,
                   make_frag(buf, s, BIG, (uint32_t)FIRST_N, 1, 2, NULL, 0, data, BIG - FIRST_N));
    } else if (strcmp(name, "lc03-over-cap") == 0) { /* control: well-formed, 200000 bytes */
        uint32_t size = 200000, off = 0;
        uint16_t n = (uint16_t)((size + sizeof PROBE_CHANNEL) / FRAG_PAYLOAD + 1);
        for (uint16_t i = 0; i < n; i++) {
            size_t len = i == 0 ? FIRST_N : FRAG_PAYLOAD;
            if (len > size - off) {
                len = size - off;
            }
            send_dgram(f, buf,
                       make_frag(buf, s, size, off, i, n, i == 0 ? ch : NULL, 1, data, len));
            off += (uint32_t)len;
        }
    } else {
        fprintf(stderr, "hyq-lcm-fuzz: unknown probe '%s' (see --list)\n", name);
        exit(2);
    }
}

static const char *const probe_names[] = {
    "frag-wrap",     "frag-200mb", "lc03-short",      "lc02-short",  "lc02-nonul",
    "lc02-longname", "lc03-nonul", "lc03-nonul-wrap", "fragno-ge-n", "zero-frags",
    "overlap",       "dup",        "past-end",        "lc03-valid",  "lc03-over-cap",
};

/* ---- fuzz -------------------------------------------------------------------------------- */
enum { C_STRUCT, C_RANDOM, C_LC03, C_TRUNC, C_OVER, C_GARBAGE, N_CLASSES };
static const char *const class_names[N_CLASSES] = {"lc02-struct", "lc02-random", "lc03",
                                                   "truncated",   "oversized",   "garbage"};

/* Some value that is interesting for a 32-bit length or offset field. */
static uint32_t rnd_len32(fuzz_t *f)
{
    switch (rnd_below(f, 6)) {
    case 0: return rnd_below(f, 2048);
    case 1: return 65000u + rnd_below(f, 200000);             /* around the cap */
    case 2: return 0xFFFFFFFFu - rnd_below(f, 65536);         /* wraps when added to */
    case 3: return (uint32_t)rnd(f);                          /* anything */
    case 4: return 200u * 1000u * 1000u;                      /* probe 2's size */
    default: return (uint32_t)rnd_below(f, 4) * FRAG_PAYLOAD; /* where fragments start */
    }
}

static size_t fuzz_one(fuzz_t *f, int cls, uint8_t *buf, uint8_t *data)
{
    const type_sample_t *t = &types[rnd_below(f, (uint32_t)n_types)];
    uint32_t seq = f->seqno++;
    switch (cls) {
    case C_STRUCT: {
        memcpy(data, t->enc, (size_t)t->size);
        rnd_bytes(f, data + 8, (size_t)t->size - 8); /* keep the fingerprint */
        return make_short(buf, seq, t->channel, 1, data, (size_t)t->size);
    }
    case C_RANDOM: {
        size_t len = rnd_below(f, 8) == 0 ? rnd_below(f, 65000) : rnd_below(f, 2000);
        rnd_bytes(f, data, len);
        if (len >= 8 && rnd_below(f, 2) == 0) {
            memcpy(data, t->enc, 8); /* right fingerprint, wrong body */
        }
        return make_short(buf, seq, t->channel, 1, data, len);
    }
    case C_LC03: {
        /* few seqnos and sizes, so that fragments of one "message" meet in a buffer */
        uint32_t mseq = rnd_below(f, 4);
        uint32_t size = rnd_below(f, 3) == 0 ? rnd_len32(f) : 70000u + rnd_below(f, 3) * 1000u;
        uint16_t n_frags = rnd_below(f, 4) == 0 ? (uint16_t)rnd(f) : (uint16_t)rnd_below(f, 4);
        uint16_t no = rnd_below(f, 3) == 0 ? (uint16_t)rnd(f) : (uint16_t)rnd_below(f, 4);
        uint32_t offset = rnd_below(f, 2) == 0 ? no * (uint32_t)FRAG_PAYLOAD : rnd_len32(f);
        size_t len = rnd_below(f, 4) == 0 ? rnd_below(f, 65400) : rnd_below(f, 2048);
        rnd_bytes(f, data, len);
        const char *ch = no == 0 ? t->channel : NULL;
        return make_frag(buf, mseq, size, offset, no, n_frags, ch, (int)(rnd_below(f, 8) != 0),
                         data, len);
    }
    case C_TRUNC: {
        size_t n = rnd_below(f, 2) == 0
                       ? make_short(buf, seq, t->channel, 1, t->enc, (size_t)t->size)
                       : make_frag(buf, seq, 70000, 0, 0, 2, t->channel, 1, data, 1000);
        return rnd_below(f, (uint32_t)n);
    }
    case C_OVER: {
        if (rnd_below(f, 2) == 0) {
            size_t extra = 1 + rnd_below(f, 4000);
            memcpy(data, t->enc, (size_t)t->size);
            rnd_bytes(f, data + t->size, extra);
            return make_short(buf, seq, t->channel, 1, data, (size_t)t->size + extra);
        }
        rnd_bytes(f, data, DGRAM_MAX);
        return make_short(buf, seq, t->channel, 1, data, DGRAM_MAX);
    }
    default: {
        size_t len = rnd_below(f, 1500);
        rnd_bytes(f, buf, len);
        if (len >= 4 && rnd_below(f, 2) == 0) {
            put32(buf, rnd_below(f, 2) ? MAGIC_SHORT : MAGIC_LONG);
        }
        return len;
    }
    }
}

static double now_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_s(double s)
{
    if (s <= 0.0) {
        return;
    }
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    (void)nanosleep(&ts, NULL);
}

static void fuzz(fuzz_t *f, long long count, double rate, uint8_t *buf, uint8_t *data)
{
    /* weights of the classes, in percent */
    static const unsigned weight[N_CLASSES] = {25, 20, 25, 10, 5, 15};
    long long sent[N_CLASSES] = {0};
    double t0 = now_s();
    for (long long i = 0; i < count; i++) {
        unsigned r = rnd_below(f, 100), cls = 0;
        while (r >= weight[cls]) {
            r -= weight[cls++];
        }
        size_t n = fuzz_one(f, (int)cls, buf, data);
        send_dgram(f, buf, n);
        sent[cls]++;
        if ((i & 63) == 63) { /* pace in batches: sleeping per datagram costs more than it sends */
            sleep_s(t0 + (double)(i + 1) / rate - now_s());
        }
    }
    double dt = now_s() - t0;
    printf("sent %lld datagrams:", count);
    for (int c = 0; c < N_CLASSES; c++) {
        printf(" %s=%lld", class_names[c], sent[c]);
    }
    printf("; send errors %lld; %.1f s (%.0f/s)\n", f->errors, dt, (double)count / dt);
}

/* udpm://A.B.C.D:PORT?... checked by hyq_lcm_url, so the parse here cannot fail on syntax. */
static int parse_dest(const char *url, struct sockaddr_in *dest)
{
    char err[256];
    if (hyq_lcm_url(url, 0, err, sizeof err) == NULL) {
        fprintf(stderr, "hyq-lcm-fuzz: %s\n", err);
        return -1;
    }
    if (strncmp(url, "udpm://", 7) != 0) {
        fprintf(stderr, "hyq-lcm-fuzz: '%s': need a udpm:// URL\n", url);
        return -1;
    }
    char host[64];
    const char *colon = strchr(url + 7, ':');
    size_t n = (size_t)(colon - (url + 7));
    if (n >= sizeof host) {
        return -1;
    }
    memcpy(host, url + 7, n);
    host[n] = '\0';
    memset(dest, 0, sizeof *dest);
    dest->sin_family = AF_INET;
    dest->sin_port = htons((uint16_t)strtoul(colon + 1, NULL, 10));
    return inet_pton(AF_INET, host, &dest->sin_addr) == 1 ? 0 : -1;
}

static void usage(FILE *f)
{
    fputs("usage: hyq-lcm-fuzz --lcm URL --probe NAME [--valid]\n"
          "       hyq-lcm-fuzz --lcm URL --count N [--rate R] [--seed S] [--sockets K]\n"
          "       hyq-lcm-fuzz --list | -h|--help | --version\n"
          "Hostile LCM datagrams over UDP multicast, written byte by byte (not through liblcm).\n"
          "  --lcm URL       udpm://ADDR:PORT?ttl=0 (ttl=0 keeps everything on this host)\n"
          "  --probe NAME    send one probe of issue 13 (--list names them)\n"
          "  --valid         after the probe, one well-formed gait command\n"
          "  --count N       send N random datagrams: LC02 with random fields or payloads,\n"
          "                  LC03 fragments, truncated, oversized, garbage\n"
          "  --rate R        datagrams per second (default 20000)\n"
          "  --seed S        random seed (default 1)\n"
          "  --sockets K     distinct source ports, 1..",
          f);
    fprintf(f, "%d (default 8)\n", MAX_SOCKETS);
    fputs("  --list          print the probe names, exit 0\n"
          "  -h, --help      this help, exit 0\n"
          "  --version       the version (git describe at build time), exit 0\n"
          "Prints what it sent; exit 0, 1 a send error (probe), 2 bad usage.\n",
          f);
}

/* The command line's settings. */
typedef struct {
    const char *url, *probe_name;
    long long count;
    double rate;
    unsigned long long seed;
    int n_sockets, valid;
} opts_t;

/* The options into o. -1: go on; otherwise the exit status (help, version, --list: 0; a bad
 * option: 2). */
static int parse_args(int argc, char **argv, opts_t *o)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--version") == 0) {
            printf("hyq-lcm-fuzz %s\n", HYQ_VERSION);
            return 0;
        } else if (strcmp(a, "--list") == 0) {
            for (size_t k = 0; k < sizeof probe_names / sizeof probe_names[0]; k++) {
                printf("%s\n", probe_names[k]);
            }
            return 0;
        } else if (strcmp(a, "--valid") == 0) {
            o->valid = 1;
        } else if (v == NULL) {
            fprintf(stderr, "hyq-lcm-fuzz: '%s' needs a value (or is unknown)\n", a);
            return 2;
        } else if (strcmp(a, "--lcm") == 0) {
            o->url = v, i++;
        } else if (strcmp(a, "--probe") == 0) {
            o->probe_name = v, i++;
        } else if (strcmp(a, "--count") == 0) {
            o->count = strtoll(v, NULL, 10), i++;
        } else if (strcmp(a, "--rate") == 0) {
            o->rate = strtod(v, NULL), i++;
        } else if (strcmp(a, "--seed") == 0) {
            o->seed = strtoull(v, NULL, 10), i++;
        } else if (strcmp(a, "--sockets") == 0) {
            o->n_sockets = atoi(v), i++;
        } else {
            fprintf(stderr, "hyq-lcm-fuzz: unknown option '%s'\n", a);
            return 2;
        }
    }
    if (o->url == NULL || (o->probe_name == NULL && o->count <= 0) || !(o->rate > 0.0) ||
        o->n_sockets < 1 || o->n_sockets > MAX_SOCKETS) {
        usage(stderr);
        return 2;
    }
    return -1;
}

/* n sending sockets into f (each its own source port), multicast kept on this host. 0, or 1
 * (said on stderr). */
static int open_sockets(fuzz_t *f, int n)
{
    f->n_fd = n;
    for (int i = 0; i < n; i++) {
        f->fd[i] = socket(AF_INET, SOCK_DGRAM, 0);
        unsigned char ttl = 0, loop = 1;
        if (f->fd[i] < 0 ||
            setsockopt(f->fd[i], IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
            setsockopt(f->fd[i], IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
            fprintf(stderr, "hyq-lcm-fuzz: socket: %s\n", strerror(errno));
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    opts_t o = {.rate = 20000.0, .seed = 1, .n_sockets = 8};
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) {
        return rc;
    }
    static fuzz_t f;
    if (parse_dest(o.url, &f.dest) != 0) {
        return 2;
    }
    f.rng = o.seed * 0x9E3779B97F4A7C15ull + 1; /* never 0 */
    if (open_sockets(&f, o.n_sockets) != 0) {
        return 1;
    }
    init_types();
    static uint8_t buf[DGRAM_MAX + 16], data[DGRAM_MAX + 16];
    if (o.probe_name != NULL) {
        /* one source port, like one sender: the probe's fragments meet in one buffer */
        f.n_fd = 1;
        f.pace_s = 0.005;
        probe(&f, o.probe_name, buf, data);
        if (o.valid) {
            sleep_s(0.02);
            send_valid(&f, buf);
        }
        printf("probe %s sent%s; send errors %lld\n", o.probe_name,
               o.valid ? ", then a valid one" : "", f.errors);
    } else {
        fuzz(&f, o.count, o.rate, buf, data);
    }
    for (int i = 0; i < o.n_sockets; i++) {
        close(f.fd[i]);
    }
    return f.errors == 0 || o.probe_name == NULL ? 0 : 1;
}
