/* hyq-canrec: records CAN interfaces in candump -L format ("(sec.usec) IF ID#DATA"), like
 * `candump -L IF...`, at a fraction of its cost under User-mode Linux.
 *
 *   hyq-canrec [-e] [-b BATCH_US] IF[,IF...] > LOG     (SIGINT/SIGTERM: drain, flush, exit)
 *     -e          record error frames too (CAN_ERR_FLAG ids, as candump IF,#FFFFFFFF)
 *     -b BATCH_US sleep between batches (default 5000)
 *
 * candump wakes up, selects and reads once per frame: in UML, where a system call costs about
 * 50-110 us, that is 5 ms per 1 ms cycle of the 5 HyQ buses (32 frames), as much as the
 * controller and the simulator together. This reads up to 256 frames per recvmmsg call and
 * sleeps BATCH_US between batches; the kernel's receive timestamps (SO_TIMESTAMP) keep the
 * times exact, a 16 MiB receive buffer holds the frames meanwhile, and kernel drops
 * (SO_RXQ_OVFL) are reported on stderr at the end ("hyq-canrec: N frames, M dropped"). */

#include <errno.h>
#include <getopt.h>
#include <net/if.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#include "tools/can/iflist.h"

enum { BATCH = 256, MAX_IF = 16 };

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

typedef struct {
    struct can_frame frame[BATCH];
    struct sockaddr_can addr[BATCH];
    char ctrl[BATCH][CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t))];
    struct iovec iov[BATCH];
    struct mmsghdr msg[BATCH];
} batch_t;

static void batch_arm(batch_t *b)
{
    for (int i = 0; i < BATCH; i++) {
        b->iov[i].iov_base = &b->frame[i];
        b->iov[i].iov_len = sizeof b->frame[i];
        memset(&b->msg[i], 0, sizeof b->msg[i]);
        b->msg[i].msg_hdr.msg_name = &b->addr[i];
        b->msg[i].msg_hdr.msg_namelen = sizeof b->addr[i];
        b->msg[i].msg_hdr.msg_iov = &b->iov[i];
        b->msg[i].msg_hdr.msg_iovlen = 1;
        b->msg[i].msg_hdr.msg_control = b->ctrl[i];
        b->msg[i].msg_hdr.msg_controllen = sizeof b->ctrl[i];
    }
}

static void usage(FILE *f)
{
    fputs("usage: hyq-canrec [-e] [-b BATCH_US] IF[,IF...] > LOG\n"
          "       hyq-canrec -h|--help | --version\n"
          "Records CAN interfaces in candump -L format, (sec.usec) IF ID#DATA, with batched\n"
          "reads (cheap under User-mode Linux). SIGINT or SIGTERM: drain, flush, exit 0.\n"
          "  IF[,IF...]            CAN interfaces, one comma-separated argument (as in the HAL\n"
          "                        URL socketcan://can0,can1,...)\n"
          "  -e, --error-frames    record error frames too (as candump -e)\n"
          "  -b, --batch-us US     sleep between batches, microseconds (default 5000)\n"
          "  -h, --help            this help, exit 0\n"
          "  --version             the version (git describe at build time), exit 0\n"
          "On stderr at the end: frames recorded, frames the kernel dropped.\n",
          f);
}

/* The options into *errors and *batch_us. -1: go on; otherwise the exit status (help,
 * version: 0; a bad option: 2). */
static int parse_args(int argc, char **argv, int *errors, long *batch_us)
{
    static const struct option longopts[] = {
        {"error-frames", no_argument, NULL, 'e'},
        {"batch-us", required_argument, NULL, 'b'},
        {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0},
    };
    int opt;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":eb:h", longopts, NULL)) != -1) {
        switch (opt) {
        case 'e': *errors = 1; break;
        case 'b': {
            char *end = NULL;
            errno = 0;
            *batch_us = strtol(optarg, &end, 10);
            if (errno != 0 || end == optarg || *end != '\0' || *batch_us < 0 ||
                *batch_us > 1000000) {
                fprintf(stderr, "hyq-canrec: -b '%s': expected microseconds, 0 to 1000000\n",
                        optarg);
                return 2;
            }
            break;
        }
        case 'h': usage(stdout); return 0;
        case 'V': printf("hyq-canrec %s\n", HYQ_VERSION); return 0;
        case ':':
            fprintf(stderr, "hyq-canrec: option '%s' needs a value\n", argv[optind - 1]);
            return 2;
        default:
            if (optopt != 0) {
                fprintf(stderr, "hyq-canrec: unknown option '-%c' (see hyq-canrec --help)\n",
                        optopt);
            } else {
                fprintf(stderr, "hyq-canrec: unknown option '%s' (see hyq-canrec --help)\n",
                        argv[optind - 1]);
            }
            return 2;
        }
    }
    return -1;
}

/* One raw socket on every CAN interface (the ones asked for are picked by index), with
 * timestamps, drop counts and a large buffer. The socket, or -1 (said on stderr). */
static int open_socket(int errors)
{
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        fprintf(stderr, "hyq-canrec: socket(PF_CAN): %s\n", strerror(errno));
        return -1;
    }
    int one = 1, rcvbuf = 16 * 1024 * 1024;
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0) {
        (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
    (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
    if (errors) {
        can_err_mask_t mask = CAN_ERR_MASK;
        (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask);
    }
    struct sockaddr_can sa;
    memset(&sa, 0, sizeof sa);
    sa.can_family = AF_CAN;
    sa.can_ifindex = 0; /* every CAN interface; the ones asked for are kept below */
    if (bind(fd, (struct sockaddr *)&sa, sizeof sa) < 0) {
        fprintf(stderr, "hyq-canrec: bind: %s\n", strerror(errno));
        return -1;
    }
    return fd;
}

/* Message i of the batch as one log line, if it is a frame from one of the n_if interfaces;
 * *dropped: the kernel's drop count, if the message carries it. 1 if printed, else 0. */
static int print_frame(batch_t *b, int i, const int *ifindex, const char *const *ifname, int n_if,
                       uint32_t *dropped)
{
    const struct can_frame *f = &b->frame[i];
    int k = 0;
    while (k < n_if && ifindex[k] != b->addr[i].can_ifindex) {
        k++;
    }
    if (k == n_if || b->msg[i].msg_len < sizeof *f) {
        return 0;
    }
    struct timeval tv = {0, 0};
    struct msghdr *h = &b->msg[i].msg_hdr; /* not const: CMSG_NXTHDR takes none */
    for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c != NULL; c = CMSG_NXTHDR(h, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
            memcpy(&tv, CMSG_DATA(c), sizeof tv);
        } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
            memcpy(dropped, CMSG_DATA(c), sizeof *dropped);
        }
    }
    printf("(%lld.%06ld) %s ", (long long)tv.tv_sec, (long)tv.tv_usec, ifname[k]);
    if (f->can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) {
        printf("%08X#", f->can_id & (CAN_EFF_MASK | CAN_ERR_FLAG));
    } else {
        printf("%03X#", f->can_id & CAN_SFF_MASK);
    }
    if (f->can_id & CAN_RTR_FLAG) {
        printf("R");
    } else {
        for (int d = 0; d < f->can_dlc && d < 8; d++) {
            printf("%02X", f->data[d]);
        }
    }
    printf("\n");
    return 1;
}

int main(int argc, char **argv)
{
    int errors = 0;
    long batch_us = 5000;
    int rc = parse_args(argc, argv, &errors, &batch_us);
    if (rc >= 0) {
        return rc;
    }
    const char *ifname[MAX_IF];
    char if_buf[512];
    int n_if = iflist_from_args("hyq-canrec", argc - optind, argv + optind, if_buf, sizeof if_buf,
                                ifname, MAX_IF);
    if (n_if < 0) {
        fputs("hyq-canrec: see hyq-canrec --help\n", stderr);
        return 2;
    }
    int ifindex[MAX_IF];
    for (int i = 0; i < n_if; i++) {
        ifindex[i] = (int)if_nametoindex(ifname[i]);
        if (ifindex[i] == 0) {
            fprintf(stderr, "hyq-canrec: %s: %s\n", ifname[i], strerror(errno));
            return 1;
        }
    }
    int fd = open_socket(errors);
    if (fd < 0) {
        return 1;
    }
    struct sigaction act;
    memset(&act, 0, sizeof act);
    act.sa_handler = on_signal; /* no SA_RESTART: recvmmsg returns EINTR */
    sigaction(SIGINT, &act, NULL);
    sigaction(SIGTERM, &act, NULL);
    static char outbuf[1 << 20];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);
    static batch_t b;
    unsigned long long frames = 0;
    uint32_t dropped = 0;
    for (;;) {
        batch_arm(&b);
        int n = recvmmsg(fd, b.msg, BATCH, stop ? MSG_DONTWAIT : MSG_WAITFORONE, NULL);
        if (n < 0) {
            if (errno == EINTR) {
                continue; /* stop is set: drain without waiting */
            }
            if (errno == EAGAIN || errno == EWOULDBLOCK) {
                break; /* drained after the signal */
            }
            fprintf(stderr, "hyq-canrec: recvmmsg: %s\n", strerror(errno));
            break;
        }
        for (int i = 0; i < n; i++) {
            frames += (unsigned long long)print_frame(&b, i, ifindex, ifname, n_if, &dropped);
        }
        if (!stop && batch_us > 0) {
            struct timespec ts = {.tv_sec = batch_us / 1000000,
                                  .tv_nsec = (batch_us % 1000000) * 1000};
            nanosleep(&ts, NULL);
        }
    }
    fflush(stdout);
    fprintf(stderr, "hyq-canrec: %llu frames, %u dropped by the kernel\n", frames, dropped);
    close(fd);
    return 0;
}
