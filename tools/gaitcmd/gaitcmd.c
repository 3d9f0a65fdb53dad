/* hyq-gait: publishes one operator gait command (hyq_gait_cmd_t on HYQ_GAIT_CMD) for hyqctl.
 *
 *   hyq-gait start|stop|set [--speed M/S] [--step-height M] [--step-length M] [--frequency HZ]
 *                           [--reflex on|off] [--adapt on|off] [--lcm URL] [--wait]
 *
 * Only the syntax is checked here. The ranges are the controller's (its config sets them), so
 * any number, even nan or 5 m/s, is sent as given: hyqctl refuses what is out of its range with
 * a KIND_CMD_REFUSED event on HYQ_EVENT that names the field, and changes nothing.
 * --wait: listen for that answer (the GAIT_CHANGED or CMD_REFUSED event within 1 s whose value[0]
 * is this command's request_id, a random 52-bit number), print it, and exit 0 (accepted), 1
 * (refused) or 3 (no answer): another operator's answer, or a flood's, is not taken for ours.
 * A stop without parameters goes on HYQ_STOP, which hyqctl reads first on a socket of its own. */
#include <errno.h>
#include <stdint.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

enum { EXIT_USAGE = 2, EXIT_NO_ANSWER = 3, WAIT_MS = 1000 };

typedef struct {
    int64_t request_id; /* ours: the answer carries it in value[0] */
    int answered;       /* 0 none yet, 1 accepted, 2 refused */
    char text[sizeof((hyq_event_t *)0)->text + 1];
} answer_t;

static void on_event(const lcm_recv_buf_t *rbuf, const char *channel, const hyq_event_t *m,
                     void *user)
{
    (void)rbuf;
    (void)channel;
    answer_t *a = user;
    if (a->answered ||
        (m->kind != HYQ_EVENT_T_KIND_GAIT_CHANGED && m->kind != HYQ_EVENT_T_KIND_CMD_REFUSED) ||
        m->value[0] != (double)a->request_id) {
        return;
    }
    a->answered = m->kind == HYQ_EVENT_T_KIND_GAIT_CHANGED ? 1 : 2;
    memcpy(a->text, m->text, sizeof m->text);
    a->text[sizeof m->text] = '\0';
}

static int64_t mono_ms(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void usage(FILE *f)
{
    fputs("usage: hyq-gait start|stop|set [--speed M/S] [--step-height M] [--step-length M]\n"
          "                [--frequency HZ] [--reflex on|off] [--adapt on|off] [--lcm URL]\n"
          "                [--wait]\n"
          "       hyq-gait -h|--help | --version\n"
          "Sends one gait command to hyqctl (hyq_gait_cmd_t on HYQ_GAIT_CMD; a stop without\n"
          "parameters on HYQ_STOP, which hyqctl reads first).\n"
          "  start               begin trotting (from idle)\n"
          "  stop                stand (also the way out of the safe state: stop, then start)\n"
          "  set                 change only the parameters given, keep trotting or standing\n"
          "  --speed M/S         forward speed\n"
          "  --step-height M     swing height of the foot (CPG Hs)\n"
          "  --step-length M     step length (CPG Ls); 0: derived from the speed\n"
          "  --frequency HZ      step frequency\n"
          "  --reflex on|off     the elevator reflex\n"
          "  --adapt on|off      the ellipse origins follow the terrain\n"
          "  --lcm URL           (also -l, --lcm-url) default $LCM_DEFAULT_URL, else\n"
          "                      " HYQ_LCM_DEFAULT_URL " (this host only)\n"
          "  --wait              print the controller's answer to this command (matched by\n"
          "                      its request id; 1 s): exit 0 accepted, 1 refused, 3 no answer\n"
          "  -h, --help          this help, exit 0\n"
          "  --version           the version (git describe at build time), exit 0\n"
          "Numbers are sent as given: hyqctl checks the ranges (its config) and answers on\n"
          "HYQ_EVENT with GAIT_CHANGED or CMD_REFUSED (naming the field). Exit 2: bad usage.\n",
          f);
}

/* Any number strtod reads, the whole argument (nan and inf included: the controller judges). */
static int parse_number(const char *opt, const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (errno == ERANGE || end == s || *end != '\0') {
        fprintf(stderr, "hyq-gait: %s '%s': not a number\n", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_onoff(const char *opt, const char *s, int8_t *out)
{
    if (strcmp(s, "on") == 0 || strcmp(s, "1") == 0) {
        *out = 1;
    } else if (strcmp(s, "off") == 0 || strcmp(s, "0") == 0) {
        *out = 0;
    } else {
        fprintf(stderr, "hyq-gait: %s '%s': expected on or off\n", opt, s);
        return -1;
    }
    return 0;
}

/* The options into m, *url and *wait; *bad set on a bad one (said on stderr, parsing goes on).
 * 1 if help or the version was printed (exit 0), else 0. */
static int parse_opts(int argc, char **argv, hyq_gait_cmd_t *m, const char **url, int *wait,
                      int *bad)
{
    static const struct option longopts[] = {
        {"speed", required_argument, NULL, 's'},
        {"step-height", required_argument, NULL, 'H'},
        {"step-length", required_argument, NULL, 'L'},
        {"frequency", required_argument, NULL, 'f'},
        {"reflex", required_argument, NULL, 'r'},
        {"adapt", required_argument, NULL, 'a'},
        {"lcm", required_argument, NULL, 'l'},
        {"lcm-url", required_argument, NULL, 'l'}, /* LCM's own tools' spelling, and -l */
        {"help", no_argument, NULL, 'h'},
        {"wait", no_argument, NULL, 'w'},
        {"version", no_argument, NULL, 'V'},
        {NULL, 0, NULL, 0},
    };
    int ch;
    opterr = 0;
    while ((ch = getopt_long(argc, argv, ":hl:", longopts, NULL)) != -1) {
        const char *opt = argv[optind - 1];
        switch (ch) {
        case 's':
            *bad |= parse_number(opt, optarg, &m->speed_m_s);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_SPEED;
            break;
        case 'H':
            *bad |= parse_number(opt, optarg, &m->step_height_m);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_STEP_HEIGHT;
            break;
        case 'L':
            *bad |= parse_number(opt, optarg, &m->step_length_m);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_STEP_LENGTH;
            break;
        case 'f':
            *bad |= parse_number(opt, optarg, &m->frequency_hz);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_FREQUENCY;
            break;
        case 'r':
            *bad |= parse_onoff(opt, optarg, &m->reflex_enable);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_REFLEX;
            break;
        case 'a':
            *bad |= parse_onoff(opt, optarg, &m->adapt_enable);
            m->set_mask |= HYQ_GAIT_CMD_T_SET_ADAPT;
            break;
        case 'l': *url = optarg; break;
        case 'w': *wait = 1; break;
        case 'h': usage(stdout); return 1;
        case 'V': printf("hyq-gait %s\n", HYQ_VERSION); return 1;
        case ':':
            fprintf(stderr, "hyq-gait: missing value for '%s'\n", opt);
            *bad = 1;
            break;
        default:
            if (optopt != 0) {
                fprintf(stderr, "hyq-gait: unknown option '-%c'\n", optopt);
            } else {
                fprintf(stderr, "hyq-gait: unknown option '%s'\n", opt);
            }
            *bad = 1;
        }
    }
    return 0;
}

/* The one positional argument (start, stop, set) into m->action. 0, or 1 if missing or bad. */
static int parse_action(int argc, char **argv, hyq_gait_cmd_t *m)
{
    if (optind != argc - 1) {
        fprintf(stderr, "hyq-gait: expected one of start, stop, set\n");
        return 1;
    } else if (strcmp(argv[optind], "start") == 0) {
        m->action = HYQ_GAIT_CMD_T_ACTION_START;
    } else if (strcmp(argv[optind], "stop") == 0) {
        m->action = HYQ_GAIT_CMD_T_ACTION_STOP;
    } else if (strcmp(argv[optind], "set") == 0) {
        m->action = HYQ_GAIT_CMD_T_ACTION_NONE;
    } else {
        fprintf(stderr, "hyq-gait: '%s': expected start, stop or set\n", argv[optind]);
        return 1;
    }
    return 0;
}

/* --wait: the controller's answer within WAIT_MS, printed. The exit status: 0 accepted,
 * 1 refused, EXIT_NO_ANSWER. */
static int await_answer(lcm_t *lcm, const answer_t *ans)
{
    int64_t deadline_ms = mono_ms() + WAIT_MS;
    while (!ans->answered) {
        int64_t left_ms = deadline_ms - mono_ms();
        if (left_ms <= 0) {
            break;
        }
        if (lcm_handle_timeout(lcm, (int)left_ms) < 0) {
            fprintf(stderr, "hyq-gait: lcm_handle_timeout failed\n");
            break;
        }
    }
    if (ans->answered) {
        printf("%s: %s\n", ans->answered == 1 ? "accepted" : "refused", ans->text);
        return ans->answered == 1 ? 0 : 1;
    }
    fprintf(stderr, "hyq-gait: no answer in %d ms (hyqctl running, state stream up?)\n", WAIT_MS);
    return EXIT_NO_ANSWER;
}

int main(int argc, char **argv)
{
    hyq_gait_cmd_t m;
    memset(&m, 0, sizeof m);
    const char *url = NULL; /* the default: $LCM_DEFAULT_URL, else HYQ_LCM_DEFAULT_URL */
    int bad = 0, wait = 0;
    if (parse_opts(argc, argv, &m, &url, &wait, &bad)) {
        return 0;
    }
    bad |= parse_action(argc, argv, &m);
    char why[320];
    if (!bad && (url = hyq_lcm_url(url, 0, why, sizeof why)) == NULL) {
        fprintf(stderr, "hyq-gait: %s\n", why);
        bad = 1;
    }
    if (bad) {
        usage(stderr);
        return EXIT_USAGE;
    }
    struct timespec ts;
    if (clock_gettime(CLOCK_REALTIME, &ts) != 0) {
        perror("hyq-gait: clock_gettime");
        return 1;
    }
    m.utime = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    /* 52 bits: the answer's value[0] is a double, exact below 2^53 */
    uint64_t rnd = 0;
    if (getrandom(&rnd, sizeof rnd, 0) != (ssize_t)sizeof rnd) {
        rnd = (uint64_t)ts.tv_nsec * 2654435761u ^ (uint64_t)getpid() << 32;
    }
    m.request_id = (int64_t)(rnd & ((UINT64_C(1) << 52) - 1)) | 1;
    const char *channel =
        m.action == HYQ_GAIT_CMD_T_ACTION_STOP && m.set_mask == 0 ? HYQ_CH_STOP : HYQ_CH_GAIT_CMD;
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "hyq-gait: lcm_create(%s) failed\n", url);
        return 1;
    }
    answer_t ans;
    memset(&ans, 0, sizeof ans);
    ans.request_id = m.request_id;
    hyq_event_t_subscription_t *sub = NULL;
    if (wait) {
        /* Subscribed before publishing, so a fast answer is not missed. */
        sub = hyq_event_t_subscribe(lcm, HYQ_CH_EVENT, on_event, &ans);
        if (sub == NULL) {
            fprintf(stderr, "hyq-gait: subscribing to %s failed\n", HYQ_CH_EVENT);
            lcm_destroy(lcm);
            return 1;
        }
        /* LCM's udpm opens its receive socket lazily, on the first fileno/handle: do it now,
         * or a fast answer arrives before anyone listens. */
        if (lcm_get_fileno(lcm) < 0) {
            fprintf(stderr, "hyq-gait: lcm_get_fileno failed\n");
            lcm_destroy(lcm);
            return 1;
        }
    }
    int rc = hyq_gait_cmd_t_publish(lcm, channel, &m) == 0 ? 0 : 1;
    if (rc != 0) {
        fprintf(stderr, "hyq-gait: publishing on %s failed\n", channel);
    } else if (wait) {
        rc = await_answer(lcm, &ans);
    } else { /* not silent: sent is not accepted, and only hyqctl knows its limits */
        fprintf(stderr,
                "hyq-gait: sent on %s (request %lld); hyqctl answers on %s: --wait "
                "prints that answer\n",
                channel, (long long)m.request_id, HYQ_CH_EVENT);
    }
    if (sub != NULL) {
        hyq_event_t_unsubscribe(lcm, sub);
    }
    lcm_destroy(lcm);
    return rc;
}
