/* hyq-lcm-rx: a bare LCM subscriber for tests/lcm/check_lcm_probes.sh. Prints "recv CHANNEL
 * size=N" per message received on the channels matching REGEX. Built twice from this one
 * source: against the project's liblcm (hyq-lcm-rx) and, natively, against Debian's unpatched
 * liblcm.so (hyq-lcm-rx-debian), so the check shows what one hostile datagram does to each.
 * With --mlock it locks its memory like hyqctl (mlockall(MCL_CURRENT | MCL_FUTURE)), so that
 * whatever liblcm allocates shows in VmLck and VmHWM.
 * Exit 0 at the end of --duration or on SIGTERM, 1 if lcm_handle_timeout fails.
 * Usage: hyq-lcm-rx --lcm URL --channel REGEX [--mlock] [--duration S] */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include <lcm/lcm.h>

static volatile sig_atomic_t stop_flag;

static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
}

static long long received;

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)user;
    received++;
    printf("recv %s size=%u\n", channel, rbuf->data_size);
}

static double now_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *channel = NULL;
    int lock = 0;
    double duration_s = 3600.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--lcm") == 0 && i + 1 < argc) {
            url = argv[++i];
        } else if (strcmp(argv[i], "--channel") == 0 && i + 1 < argc) {
            channel = argv[++i];
        } else if (strcmp(argv[i], "--mlock") == 0) {
            lock = 1;
        } else if (strcmp(argv[i], "--duration") == 0 && i + 1 < argc) {
            duration_s = strtod(argv[++i], NULL);
        } else {
            fprintf(stderr,
                    "usage: hyq-lcm-rx --lcm URL --channel REGEX [--mlock] [--duration S]\n");
            return 2;
        }
    }
    if (url == NULL || channel == NULL || !(duration_s > 0.0)) {
        fprintf(stderr, "hyq-lcm-rx: --lcm URL and --channel REGEX are required\n");
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGINT, &sa, NULL);
    const char *mlock_result = "off";
    if (lock) {
        mlock_result = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? "ok" : strerror(errno);
    }
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "hyq-lcm-rx: lcm_create(%s) failed\n", url);
        return 1;
    }
    if (lcm_subscribe(lcm, channel, on_msg, NULL) == NULL) {
        fprintf(stderr, "hyq-lcm-rx: cannot subscribe to %s on %s\n", channel, url);
        lcm_destroy(lcm);
        return 1;
    }
    /* No descriptor (tcpq:// without a server) is not an error here: the loop below then shows
     * what lcm_handle_timeout does with it (Debian's liblcm: FD_SET(-1), abort). */
    printf("listening %s on %s, mlock %s, fileno %d\n", channel, url, mlock_result,
           lcm_get_fileno(lcm));
    int status = 0;
    double end = now_s() + duration_s;
    while (!stop_flag && now_s() < end) {
        if (lcm_handle_timeout(lcm, 100) < 0 && !stop_flag) {
            fprintf(stderr, "hyq-lcm-rx: lcm_handle_timeout failed\n");
            status = 1;
            break;
        }
    }
    printf("received %lld\n", received);
    lcm_destroy(lcm);
    return status;
}
