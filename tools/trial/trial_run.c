/* hyq-trial's run: the controller and the sim rig in lockstep in one process.
 *
 * The controller side is the robot's own control loop (firmware/app/loop.h, as in hyqctl) on
 * the simulator's clock. Between the two sides: the HAL mem backend's mailbox (nothing
 * encoded), or, with --log or --transport lcm, one in-process LCM (memq://): the sim side
 * publishes HYQ_STATE and HYQ_SIM_TRUTH, the HAL sim backend reads the state, the loop answers
 * with HYQ_CMD, which the sim side decodes and applies for one period; HYQ_STATUS and
 * HYQ_EVENT go on the same LCM and --log records every message (lcm-logplayer replays it). The
 * two give the same trial, bit for bit. Deterministic per seed: no threads, no wall clock in
 * the loop. Graded by the sim rig's grader (sim_rig/grade.h). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "firmware/app/ctl_msg.h"
#include "firmware/app/loop.h"
#include "hal/hal.h"
#include "hal/mem/hal_mem.h"
#include "hal/sim/hal_sim.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_msg.h"
#include "tools/trial/trial.h"

/* ---- sim side of the LCM ----------------------------------------------------------------- */
typedef struct {
    hyq_cmd_t cmd;
    int have_cmd;
    int64_t bad_cmds;
    lcm_eventlog_t *log;
    int64_t log_events;
    int64_t log_t_us;
    int64_t publish_errors; /* state or truth not encoded or not published */
    uint8_t enc[2048];      /* encoded: state 404 B, truth 345 B */
} rig_t;

static void on_cmd(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    rig_t *r = user;
    hyq_joint_cmd_t m;
    if (rbuf->data_size > INT32_MAX ||
        hyq_joint_cmd_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) != (int)rbuf->data_size) {
        r->bad_cmds++;
        return;
    }
    hyq_msg_to_cmd(&m, &r->cmd);
    r->have_cmd = 1;
}

static void on_any(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rig_t *r = user;
    if (!r->log) {
        return;
    }
    lcm_eventlog_event_t e = {0};
    e.eventnum = r->log_events++;
    e.timestamp = r->log_t_us; /* simulated time: a replay runs at simulated speed */
    e.channellen = (int32_t)strlen(channel);
    e.datalen = (int32_t)rbuf->data_size;
    e.channel = (char *)(uintptr_t)channel;
    e.data = rbuf->data;
    lcm_eventlog_write_event(r->log, &e);
}

/* Encoded into the rig's buffer: the generated *_publish allocates one per message. */
static void publish_enc(lcm_t *lcm, rig_t *r, const char *channel, int len)
{
    if (len < 0 || lcm_publish(lcm, channel, r->enc, (unsigned)len) != 0) {
        r->publish_errors++;
    }
}

static void publish_state(lcm_t *lcm, rig_t *r, const hyq_state_t *s, int64_t stream_id)
{
    hyq_robot_state_t m;
    hyq_msg_from_state(s, &m);
    m.stream_id = stream_id; /* from the seed: a trial's log is the same every run */
    publish_enc(lcm, r, HYQ_CH_STATE, hyq_robot_state_t_encode(r->enc, 0, (int)sizeof r->enc, &m));
}

/* ---- the run ---------------------------------------------------------------------------- */
typedef struct {
    const trial_setup_t *t;
    hyq_sim_t *sim;
    lcm_t *lcm; /* NULL: the mem backend */
    rig_t rig;
    hal_t hal;
    int hal_open;
    hal_mem_box_t box;
    FILE *trace;
    hyq_grade_t *grade;
    int64_t t_us; /* the time of the state of this step: the loop's clock */
    int started;
    double success_since_s; /* --stop-settled: success without a break since then */
} run_t;

static int64_t run_clock_us(void *user)
{
    return ((const run_t *)user)->t_us;
}

static void run_event(void *user, const ctl_event_t *e)
{
    const run_t *r = user;
    hyq_grade_event(r->grade, e->t_us, e->kind, e->leg);
    if (!r->t->o.quiet && e->kind != CTL_EV_TOUCHDOWN && e->kind != CTL_EV_LIFTOFF) {
        printf("%8.3f %s\n", (double)r->t_us * 1e-6, e->text);
    }
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The sim, its LCM (if any), the log and the trace. 0, 1 (could not run) or 2 (a file). */
static int open_sim_side(run_t *r)
{
    const trial_setup_t *t = r->t;
    r->sim = hyq_sim_create(&t->sc);
    if (!r->sim) {
        fprintf(stderr, "hyq-trial: hyq_sim_create failed\n");
        return 1;
    }
    r->lcm = t->use_lcm ? lcm_create("memq://") : NULL;
    if (t->use_lcm && !r->lcm) {
        fprintf(stderr, "hyq-trial: lcm_create(memq://) failed\n");
        return 1;
    }
    hyq_grade_init(r->grade, r->sim);
    if (t->o.log_path) {
        r->rig.log = lcm_eventlog_create(t->o.log_path, "w");
        if (!r->rig.log) {
            fprintf(stderr, "hyq-trial: cannot write %s\n", t->o.log_path);
            return 2;
        }
    }
    if (r->lcm) {
        lcm_subscribe(r->lcm, HYQ_CH_CMD, on_cmd, &r->rig);
        lcm_subscribe(r->lcm, ".*", on_any, &r->rig);
    }
    if (t->o.trace_path) {
        r->trace = fopen(t->o.trace_path, "w");
        if (!r->trace) {
            fprintf(stderr, "hyq-trial: cannot write %s\n", t->o.trace_path);
            return 2;
        }
        trial_trace_header(r->trace);
    }
    return 0;
}

/* The controller side: the HAL (sim backend on the same LCM, or the mem backend's mailbox),
 * ctl and the loop. 0, 1 or 2. */
static int open_ctl_side(run_t *r, ctl_t *ctl, loop_t *loop)
{
    const trial_setup_t *t = r->t;
    /* The backends' own opens: a URL can name neither this process's LCM nor its mailbox. */
    int rc = r->lcm ? hal_sim_open_shared(&r->hal, r->lcm) : hal_mem_open(&r->hal, &r->box);
    if (rc) {
        fprintf(stderr, "hyq-trial: hal_open(%s): %s\n", r->lcm ? "sim://memq://" : "mem://",
                strerror(-rc));
        return 1;
    }
    r->hal_open = 1;
    char err[256] = "";
    if (ctl_init(ctl, &t->cfg, err, sizeof err)) {
        fprintf(stderr, "hyq-trial: ctl_init: %s\n", err);
        return 2;
    }
    loop_config_t lc = {
        .name = "hyq-trial",
        .source = "the sim rig",
        .period_us = (int64_t)llround(t->sc.control_period_s * 1e6),
        .stale_timeout_us = (int64_t)(t->cfg.jctl.timeout_s * 1e6),
        .echo = 0,      /* the HAL's own traffic is on this LCM */
        .drain_lcm = 0, /* hal_wait handles it */
        .print_faults = 0,
        .clock_us = run_clock_us,
        .clock_user = r,
        .on_event = run_event,
        .event_user = r,
    };
    if (loop_init(loop, &lc, ctl, &t->cfg, &r->hal, r->lcm)) {
        fprintf(stderr, "hyq-trial: loop_init failed\n");
        return 1;
    }
    return 0;
}

/* The state of this step to the controller side. */
static void offer_state(run_t *r, const hyq_state_t *s, const hyq_sim_truth_t *truth)
{
    r->rig.log_t_us = s->t_us;
    r->t_us = s->t_us;
    if (r->lcm) {
        publish_state(r->lcm, &r->rig, s, (int64_t)(r->t->o.seed | 0x7472000000000000ull));
        publish_enc(r->lcm, &r->rig, HYQ_CH_SIM_TRUTH,
                    hyq_sim_truth_t_encode(r->rig.enc, 0, (int)sizeof r->rig.enc, truth));
    } else {
        r->box.state = *s;
        r->box.state_fresh = 1;
    }
}

/* The command answering state s, then one physics period with it (or with none). */
static void step_sim(run_t *r, const hyq_state_t *s, trial_result_t *res)
{
    r->rig.have_cmd = 0;
    for (int i = 0; r->lcm && i < 64 && !r->rig.have_cmd; i++) {
        if (lcm_handle_timeout(r->lcm, 0) < 0) {
            break;
        }
    }
    if (!r->lcm && r->box.cmd_fresh) {
        r->rig.cmd = r->box.cmd;
        r->rig.have_cmd = 1;
        r->box.cmd_fresh = 0;
    }
    if (!r->rig.have_cmd || r->rig.cmd.state_seq != s->seq) {
        res->lockstep_errors++;
        hyq_sim_step(r->sim, NULL);
    } else {
        hyq_sim_step(r->sim, &r->rig.cmd);
    }
    hyq_grade_update(r->grade, r->sim);
}

/* After the step at time t_s: 1 to end the trial (a second after a fall; --stop-settled). */
static int should_end(run_t *r, double t_s, trial_result_t *res)
{
    double fell_t = hyq_grade_fell_time_s(r->grade);
    if (fell_t >= 0.0 && t_s > fell_t + 1.0) {
        return 1; /* a second after a fall there is nothing more to learn */
    }
    if (!(r->t->o.duration_s > 0.0) && !(r->t->o.stop_settled_s > 0.0) &&
        hyq_grade_walked_on(r->grade)) {
        return 1; /* the step-up's verdict is in: walked on (see sim_rig/grade.h) */
    }
    if (!(r->t->o.stop_settled_s > 0.0)) {
        return 0;
    }
    /* What the JSON would say if the trial ended here: all four feet last on the top, no
     * fall, no safe state. A late fall after the hold is not seen: the option's price
     * (docs/performance.md measures how often that changes a verdict). */
    if (!hyq_grade_success(r->grade) || r->grade->safe_state) {
        r->success_since_s = -1.0;
    } else if (r->success_since_s < 0.0) {
        r->success_since_s = t_s;
    } else if (t_s - r->success_since_s >= r->t->o.stop_settled_s) {
        res->stopped_settled = 1;
        return 1;
    }
    return 0;
}

/* The lockstep loop (it ends early if the start is refused). */
static void run_loop(run_t *r, loop_t *loop, trial_result_t *res)
{
    const trial_setup_t *t = r->t;
    const double dt_s = t->sc.control_period_s;
    const int64_t n_steps = (int64_t)llround(t->duration_s / dt_s);
    for (int64_t k = 0; k < n_steps; k++) {
        hyq_state_t s;
        hyq_sim_get_state(r->sim, &s);
        hyq_sim_truth_t truth;
        hyq_sim_get_truth(r->sim, &truth);
        offer_state(r, &s, &truth);
        /* Controller: one period of the robot's loop (it reads the state just offered). */
        if (!r->started && (double)k * dt_s >= t->o.settle_s) {
            ctl_gait_cmd_t gc = {.action = CTL_ACTION_START};
            char err[256] = "";
            if (loop_gait_command(loop, &gc, err, sizeof err)) {
                fprintf(stderr, "hyq-trial: start refused: %s\n", err);
                res->start_refused = 1;
                return;
            }
            r->started = 1;
        }
        if (loop_cycle(loop) != 1) {
            res->lockstep_errors++; /* no state, or no tick on it */
        }
        hyq_ctl_status_t m;
        ctl_msg_from_status(&loop->status, &m);
        hyq_grade_status(r->grade, &m);
        step_sim(r, &s, res);
        if (r->trace && k % 5 == 0) {
            trial_trace_row(r->trace, &s, &loop->status, &truth, r->grade);
        }
        if (should_end(r, (double)s.t_us * 1e-6, res)) {
            break;
        }
    }
}

/* The counts the report prints, then everything closed. */
static void close_run(run_t *r, loop_t *loop, int loop_open, trial_result_t *res)
{
    if (r->sim) {
        hyq_sim_stats_t st;
        hyq_sim_get_stats(r->sim, &st);
        res->sim_refused_joint_cmds = st.refused_joint_cmds;
    }
    if (r->trace) {
        fclose(r->trace);
    }
    res->lockstep_errors += r->rig.publish_errors;
    if (loop_open) {
        res->lockstep_errors += loop->n.hal_write_errors;
        loop_close(loop);
    }
    res->hal_read = res->hal_malformed = res->hal_refused = -1;
    if (r->hal_open) {
        hal_stats_t hs;
        if (hal_stats(&r->hal, &hs) == 0) {
            res->hal_read = hs.c.states_read;
            res->hal_malformed = hs.c.malformed;
            res->hal_refused = hs.c.cmds_refused;
        }
        hal_close(&r->hal);
    }
    if (r->rig.log) {
        lcm_eventlog_destroy(r->rig.log);
    }
    if (r->lcm) {
        lcm_destroy(r->lcm);
    }
    if (r->sim) {
        hyq_sim_destroy(r->sim);
    }
}

int trial_run(const trial_setup_t *t, trial_result_t *res)
{
    static ctl_t ctl;   /* large: keep it off the stack */
    static loop_t loop; /* large: keep it off the stack */
    static run_t r;     /* holds the rig's encode buffer */
    memset(res, 0, sizeof *res);
    memset(&r, 0, sizeof r);
    r.t = t;
    r.grade = &res->grade;
    r.success_since_s = -1.0;
    int rc = open_sim_side(&r);
    int loop_open = 0;
    if (rc == 0) {
        rc = open_ctl_side(&r, &ctl, &loop);
        loop_open = rc == 0;
    }
    const double t0 = wall_s();
    if (rc == 0) {
        run_loop(&r, &loop, res);
    }
    close_run(&r, &loop, loop_open, res);
    res->wall_s = wall_s() - t0;
    return rc;
}
