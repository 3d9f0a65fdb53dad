/* loop_: the control loop on a scripted HAL (a fake backend: states when the test says so, the
 * commands it got, events to hand out), a test clock and a memq:// LCM. Checks that a tick is
 * ctl_step with dt from the state clock (bit for bit against ctl run by hand), the lost stream
 * (and a machine pause that is not one), overruns on the given clock, the backend's events and
 * the loop's own on HYQ_EVENT, gait commands from LCM (accepted, refused, malformed), the echo
 * and the safe end, a failing write and wait, and the refusals of loop_init. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "firmware/app/loop.h"
#include "hyq_gait_cmd_t.h"
#include "lcm_types/hyq_channels.h"

/* ---- a scripted HAL backend ---------------------------------------------------------------- */
typedef struct {
    hyq_state_t next; /* handed out by read when ready */
    int ready;        /* wait returns 1 (and read gives next) */
    int wait_rc;      /* when not ready: 0, or an error */
    int writes, safes, write_rc;
    hyq_cmd_t last_cmd;
    hal_event_t ev[4];
    int n_ev;
    hal_counters_t counters; /* what stats reports */
} fake_t;

static int fake_wait(void *ctx, int64_t timeout_us)
{
    (void)timeout_us;
    fake_t *f = ctx;
    return f->ready ? 1 : f->wait_rc;
}

static int fake_read(void *ctx, hyq_state_t *out)
{
    fake_t *f = ctx;
    if (!f->ready) {
        return -EAGAIN;
    }
    *out = f->next;
    f->ready = 0;
    return 0;
}

static int fake_write(void *ctx, const hyq_cmd_t *cmd)
{
    fake_t *f = ctx;
    f->writes++;
    f->last_cmd = *cmd;
    return f->write_rc;
}

static int fake_safe(void *ctx)
{
    ((fake_t *)ctx)->safes++;
    return 0;
}

static int fake_events(void *ctx, hal_event_t *out, int max)
{
    fake_t *f = ctx;
    int n = f->n_ev < max ? f->n_ev : max;
    memcpy(out, f->ev, (size_t)n * sizeof *out);
    f->n_ev = 0;
    return n;
}

static int fake_stats(void *ctx, hal_stats_t *out)
{
    const fake_t *f = ctx;
    out->c = f->counters;
    hal_stats_show(out, "lost_here", f->counters.states_lost);
    return 0;
}

static const hal_ops_t fake_ops = {
    .scheme = "fake",
    .wait = fake_wait,
    .read = fake_read,
    .write = fake_write,
    .safe = fake_safe,
    .stats = fake_stats,
    .events = fake_events,
};

/* ---- what comes out on LCM ----------------------------------------------------------------- */
typedef struct {
    int status, events, states, cmds;
    hyq_ctl_status_t last_status;
    hyq_event_t ev[64];
    hyq_robot_state_t last_state;
    hyq_joint_cmd_t last_cmd;
} seen_t;

static void on_status(const lcm_recv_buf_t *r, const char *c, const hyq_ctl_status_t *m, void *u)
{
    (void)r;
    (void)c;
    seen_t *s = u;
    s->status++;
    s->last_status = *m;
}

static void on_event(const lcm_recv_buf_t *r, const char *c, const hyq_event_t *m, void *u)
{
    (void)r;
    (void)c;
    seen_t *s = u;
    if (s->events < 64) {
        s->ev[s->events] = *m;
    }
    s->events++;
}

static void on_state(const lcm_recv_buf_t *r, const char *c, const hyq_robot_state_t *m, void *u)
{
    (void)r;
    (void)c;
    seen_t *s = u;
    s->states++;
    s->last_state = *m;
}

static void on_cmd(const lcm_recv_buf_t *r, const char *c, const hyq_joint_cmd_t *m, void *u)
{
    (void)r;
    (void)c;
    seen_t *s = u;
    s->cmds++;
    s->last_cmd = *m;
}

/* ---- fixture -------------------------------------------------------------------------------- */
typedef struct {
    fake_t fake;
    hal_t hal;
    lcm_t *lcm;
    ctl_config_t cfg;
    ctl_t ctl;
    loop_t loop;
    loop_config_t lc;
    int64_t now_us;
    int64_t per_call_us; /* the clock advances this much at every read (overruns) */
    seen_t seen;
    hyq_ctl_status_t_subscription_t *sub_status;
    hyq_event_t_subscription_t *sub_event;
    hyq_robot_state_t_subscription_t *sub_state;
    hyq_joint_cmd_t_subscription_t *sub_cmd;
    int callbacks;
    int last_cb_kind;
} fx_t;

static int64_t test_clock(void *user)
{
    fx_t *f = user;
    int64_t t = f->now_us;
    f->now_us += f->per_call_us;
    return t;
}

static void test_on_event(void *user, const ctl_event_t *e)
{
    fx_t *f = user;
    f->callbacks++;
    f->last_cb_kind = e->kind;
}

static void stand_state(hyq_state_t *s, int64_t seq, int64_t t_us)
{
    memset(s, 0, sizeof *s);
    s->seq = seq;
    s->t_us = t_us;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        s->q_rad[j] = hyq_stand_pose_rad(j);
    }
    s->imu_quat_wxyz[0] = 1.0;
    s->imu_acc_m_s2[2] = 9.81;
}

static void pump(fx_t *f)
{
    while (lcm_handle_timeout(f->lcm, 0) > 0) {
    }
}

/* Opens everything; echo and drain as asked. */
static void fx_open(fx_t *f, int echo, int drain)
{
    memset(f, 0, sizeof *f);
    f->hal.ops = &fake_ops;
    f->hal.ctx = &f->fake;
    f->lcm = lcm_create("memq://");
    assert_non_null(f->lcm);
    ctl_default_config(&f->cfg);
    char err[160];
    assert_int_equal(ctl_init(&f->ctl, &f->cfg, err, sizeof err), 0);
    f->now_us = 5000000;
    f->lc = (loop_config_t){
        .name = "test",
        .source = "the fake",
        .period_us = 1000,
        .stale_timeout_us = 50000,
        .echo = echo,
        .drain_lcm = drain,
        .print_faults = 0,
        .clock_us = test_clock,
        .clock_user = f,
        .on_event = test_on_event,
        .event_user = f,
    };
    assert_int_equal(loop_init(&f->loop, &f->lc, &f->ctl, &f->cfg, &f->hal, f->lcm), 0);
    f->sub_status = hyq_ctl_status_t_subscribe(f->lcm, HYQ_CH_STATUS, on_status, &f->seen);
    f->sub_event = hyq_event_t_subscribe(f->lcm, HYQ_CH_EVENT, on_event, &f->seen);
    f->sub_state = hyq_robot_state_t_subscribe(f->lcm, HYQ_CH_STATE, on_state, &f->seen);
    f->sub_cmd = hyq_joint_cmd_t_subscribe(f->lcm, HYQ_CH_CMD, on_cmd, &f->seen);
    assert_true(f->sub_status && f->sub_event && f->sub_state && f->sub_cmd);
}

static void fx_close(fx_t *f)
{
    loop_close(&f->loop);
    hyq_ctl_status_t_unsubscribe(f->lcm, f->sub_status);
    hyq_event_t_unsubscribe(f->lcm, f->sub_event);
    hyq_robot_state_t_unsubscribe(f->lcm, f->sub_state);
    hyq_joint_cmd_t_unsubscribe(f->lcm, f->sub_cmd);
    lcm_destroy(f->lcm);
}

/* One period with a new state seq at state time t_us; the clock advances one period. */
static int cycle_with_state(fx_t *f, int64_t seq, int64_t t_us)
{
    stand_state(&f->fake.next, seq, t_us);
    f->fake.ready = 1;
    int rc = loop_cycle(&f->loop);
    f->now_us += 1000;
    return rc;
}

static int cycle_without_state(fx_t *f, int64_t advance_us)
{
    int rc = loop_cycle(&f->loop);
    f->now_us += advance_us;
    return rc;
}

static int find_event(const seen_t *s, int kind, const char *text_part)
{
    for (int i = 0; i < s->events && i < 64; i++) {
        if (s->ev[i].kind == kind && strstr((const char *)s->ev[i].text, text_part) != NULL) {
            return i;
        }
    }
    return -1;
}

static fx_t fx; /* large */

/* A tick is ctl_step on the state, with dt from the state clock (the nominal period for the
 * first tick and after a clock jump): the same commands, bit for bit, as ctl stepped by hand. */
static void test_tick_is_ctl_step_with_state_dt(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    static ctl_t ref;
    char err[160];
    assert_int_equal(ctl_init(&ref, &f->cfg, err, sizeof err), 0);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    assert_int_equal(loop_gait_command(&f->loop, &start, err, sizeof err), 0);
    assert_int_equal(ctl_gait_command(&ref, &start, err, sizeof err), 0);
    /* 2 ms apart, then a jump of 2 s (a clock jump: nominal dt), then 3 ms apart. */
    int64_t t_us = 1000;
    for (int64_t k = 1; k <= 300; k++) {
        double dt_s = k == 1 ? 0.001 : 0.002;
        int64_t step_us = 2000;
        if (k == 150) {
            step_us = 2000000;
            dt_s = 0.001;
        } else if (k > 150) {
            step_us = 3000;
            dt_s = 0.003;
        }
        if (k > 1) {
            t_us += step_us;
        }
        assert_int_equal(cycle_with_state(f, k, t_us), 1);
        hyq_state_t s;
        stand_state(&s, k, t_us);
        hyq_cmd_t cmd;
        memset(&cmd, 0, sizeof cmd); /* the padding too, as the loop's */
        ctl_step(&ref, &s, &cmd, NULL, NULL, dt_s);
        assert_int_equal(f->fake.last_cmd.state_seq, k);
        assert_memory_equal(&f->fake.last_cmd, &cmd, sizeof cmd);
    }
    pump(f);
    assert_int_equal(f->fake.writes, 300);
    assert_int_equal(f->loop.n.ticks, 300);
    assert_int_equal(f->seen.status, 300);
    assert_int_equal(f->seen.last_status.utime, t_us);
    assert_int_equal(f->seen.last_status.overruns, 0);
    assert_int_equal(f->seen.states + f->seen.cmds, 0); /* no echo */
    /* The start's GAIT_CHANGED came out with the first tick, through the callback too. */
    assert_true(find_event(&f->seen, CTL_EV_GAIT_CHANGED, "action 1") >= 0);
    assert_true(f->callbacks >= 1);
    assert_int_equal(f->loop.n.gait_cmds, 1);
    fx_close(f);
}

/* No state for the stale timeout AND as many empty periods: lost, once; ticks on the last state
 * (ctl answers safe); a state again: back. A machine pause (the clock jumps, one empty wait) is
 * not a lost stream. */
static void test_lost_stream_and_pause(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    int64_t seq = 1;
    for (; seq <= 10; seq++) {
        assert_int_equal(cycle_with_state(f, seq, seq * 1000), 1);
    }
    /* A 200 ms pause of the whole machine: one empty wait, then the state that waited. */
    f->now_us += 200000;
    assert_int_equal(cycle_without_state(f, 1000), 0);
    assert_int_equal(cycle_with_state(f, seq, seq * 1000), 1);
    seq++;
    pump(f);
    assert_int_equal(find_event(&f->seen, CTL_EV_FAULT, "lost"), -1);
    assert_int_equal(f->loop.n.lost_episodes, 0);
    /* The stream stops: 50 empty periods of 1 ms are not yet more than 50 ms. */
    int writes = f->fake.writes;
    for (int i = 0; i < 50; i++) {
        assert_int_equal(cycle_without_state(f, 1000), 0);
    }
    assert_int_equal(f->fake.writes, writes);
    assert_int_equal(f->loop.n.lost_episodes, 0);
    for (int i = 0; i < 200; i++) {
        assert_int_equal(cycle_without_state(f, 1000), 0);
    }
    pump(f);
    assert_int_equal(f->loop.n.lost_episodes, 1);
    int lost = find_event(&f->seen, CTL_EV_FAULT, "state stream lost: no state for");
    assert_true(lost >= 0);
    assert_int_equal(f->seen.ev[lost].utime, (seq - 1) * 1000); /* the last state's time */
    /* A tick every period on the last state, ctl in its safe state with the safe command. */
    assert_true(f->loop.n.stale_ticks >= 195);
    assert_int_equal(f->fake.writes - writes, f->loop.n.stale_ticks);
    assert_true(find_event(&f->seen, CTL_EV_SAFE_STATE, "safe state") >= 0);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_int_equal(f->fake.last_cmd.mode[j], HYQ_MODE_SAFE);
    }
    assert_int_equal(f->seen.last_status.ctl_state, CTL_SAFE);
    /* Back. */
    assert_int_equal(cycle_with_state(f, seq, seq * 1000 + 300000), 1);
    pump(f);
    assert_true(find_event(&f->seen, CTL_EV_INFO, "state stream back after") >= 0);
    assert_int_equal(f->loop.n.lost_episodes, 1);
    fx_close(f);
}

/* Overruns on the loop's clock: a tick that ends more than a period after its state arrived. */
static void test_overruns_counted_and_published(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    assert_int_equal(cycle_with_state(f, 1, 1000), 1);
    f->per_call_us = 400; /* arrival, ctl start, ctl end, tick end: 1.2 ms */
    assert_int_equal(cycle_with_state(f, 2, 2000), 1);
    assert_int_equal(cycle_with_state(f, 3, 3000), 1);
    f->per_call_us = 300; /* 0.9 ms: in time */
    assert_int_equal(cycle_with_state(f, 4, 4000), 1);
    pump(f);
    assert_int_equal(f->loop.n.overruns, 2);
    assert_int_equal(f->seen.last_status.overruns, 2);
    assert_true(f->seen.last_status.step_time_us == 300.0); /* the clock's, around ctl_step */
    fx_close(f);
}

/* The backend's events come out on HYQ_EVENT every period, with or without a state. */
static void test_backend_events_published(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    assert_int_equal(cycle_with_state(f, 1, 1000), 1);
    hal_event_t *e = &f->fake.ev[0];
    *e = (hal_event_t){.t_us = 1000, .kind = HAL_EV_FAULT, .leg = 1, .joint = 4, .code = 0x42};
    snprintf(e->text, sizeof e->text, "node 5 (rf_hfe on vcan1) lost");
    f->fake.ev[1] = (hal_event_t){.t_us = 1000, .kind = HAL_EV_SAFE_STATE, .leg = -1, .joint = -1};
    snprintf(f->fake.ev[1].text, sizeof f->fake.ev[1].text, "safe state: bus-off");
    f->fake.n_ev = 2;
    int cb = f->callbacks;
    assert_int_equal(cycle_without_state(f, 1000), 0);
    pump(f);
    int i = find_event(&f->seen, HAL_EV_FAULT, "node 5 (rf_hfe on vcan1) lost");
    assert_true(i >= 0);
    assert_int_equal(f->seen.ev[i].joint, 4);
    assert_int_equal(f->seen.ev[i].leg, 1);
    assert_int_equal(f->seen.ev[i].code, 0x42);
    assert_int_equal(f->seen.ev[i].utime, 1000);
    assert_true(find_event(&f->seen, HAL_EV_SAFE_STATE, "bus-off") > i);
    assert_int_equal(f->callbacks - cb, 2);
    assert_int_equal(f->last_cb_kind, HAL_EV_SAFE_STATE);
    fx_close(f);
}

static void publish_gait(lcm_t *lcm, int action, int32_t mask, double speed)
{
    hyq_gait_cmd_t m;
    memset(&m, 0, sizeof m);
    m.action = (int8_t)action;
    m.set_mask = mask;
    m.speed_m_s = speed;
    assert_int_equal(hyq_gait_cmd_t_publish(lcm, HYQ_CH_GAIT_CMD, &m), 0);
}

/* Gait commands from LCM, handled by the loop's drain: accepted, refused (an event names the
 * field, nothing changes), malformed (counted, dropped). */
static void test_gait_commands_from_lcm(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 1);
    assert_int_equal(cycle_with_state(f, 1, 1000), 1); /* the drain takes the command */
    publish_gait(f->lcm, HYQ_GAIT_CMD_T_ACTION_NONE, HYQ_GAIT_CMD_T_SET_SPEED, 5.0);
    assert_int_equal(cycle_with_state(f, 2, 2000), 1);
    publish_gait(f->lcm, HYQ_GAIT_CMD_T_ACTION_START, 0, 0.0);
    uint8_t junk[7] = {1, 2, 3, 4, 5, 6, 7};
    assert_int_equal(lcm_publish(f->lcm, HYQ_CH_GAIT_CMD, junk, sizeof junk), 0);
    assert_int_equal(cycle_with_state(f, 3, 3000), 1);
    assert_int_equal(cycle_with_state(f, 4, 4000), 1);
    pump(f);
    assert_int_equal(f->loop.n.gait_refused, 1);
    assert_int_equal(f->loop.n.gait_cmds, 1);
    assert_int_equal(f->loop.n.gait_malformed, 1);
    int r = find_event(&f->seen, CTL_EV_CMD_REFUSED, "speed");
    assert_true(r >= 0);
    assert_int_equal(f->seen.ev[r].code, HYQ_GAIT_CMD_T_SET_SPEED);
    assert_true(find_event(&f->seen, CTL_EV_GAIT_CHANGED, "action 1") > r);
    assert_int_equal(f->seen.last_status.gait_running, 1);
    assert_true(f->seen.last_status.speed_m_s == f->cfg.speed_m_s); /* 5 m/s not taken */
    fx_close(f);
}

/* Echo on: what the controller saw and sent, per tick; the end: hal_safe and the safe command
 * echoed; the caller's SAFE_STATE event. */
/* HYQ_STOP (loop_attach_stop) is drained first: a stop behind a queue of gait commands is the
 * period's first command; its answer carries its request_id; anything but a stop there is
 * counted and dropped. */
static void test_stop_first(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 1);
    lcm_t *stop = lcm_create("memq://"); /* memq: what a handle publishes, it receives */
    assert_non_null(stop);
    assert_int_equal(loop_attach_stop(&f->loop, stop), 0);
    assert_int_equal(loop_attach_stop(&f->loop, stop), -EINVAL); /* once */
    for (int i = 0; i < 5; i++) {
        publish_gait(f->lcm, HYQ_GAIT_CMD_T_ACTION_NONE, HYQ_GAIT_CMD_T_SET_SPEED, 0.05 + 0.01 * i);
    }
    hyq_gait_cmd_t m;
    memset(&m, 0, sizeof m);
    m.action = HYQ_GAIT_CMD_T_ACTION_STOP;
    m.request_id = 77;
    assert_int_equal(hyq_gait_cmd_t_publish(stop, HYQ_CH_STOP, &m), 0);
    m.action = HYQ_GAIT_CMD_T_ACTION_START; /* not a stop: refused there */
    assert_int_equal(hyq_gait_cmd_t_publish(stop, HYQ_CH_STOP, &m), 0);
    assert_int_equal(cycle_with_state(f, 1, 1000), 1);
    assert_int_equal(cycle_with_state(f, 2, 2000), 1);
    pump(f);
    assert_int_equal(f->loop.n.stops, 1);
    assert_int_equal(f->loop.n.stops_bad, 1);
    int s = find_event(&f->seen, CTL_EV_GAIT_CHANGED, "action 2");
    int g = find_event(&f->seen, CTL_EV_GAIT_CHANGED, "action 0");
    assert_true(s >= 0 && g > s);
    assert_true(f->seen.ev[s].value[0] == 77.0);
    assert_true(f->seen.ev[g].value[0] == 0.0);
    loop_close(&f->loop);
    lcm_destroy(stop);
    fx_close(f);
}

static void test_echo_and_safe_end(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 1, 1);
    for (int64_t k = 1; k <= 5; k++) {
        assert_int_equal(cycle_with_state(f, k, k * 1000), 1);
    }
    pump(f);
    assert_int_equal(f->seen.states, 5);
    assert_int_equal(f->seen.cmds, 5);
    assert_int_equal(f->seen.last_state.seq, 5);
    assert_int_equal(f->seen.last_cmd.state_seq, 5);
    assert_int_equal(f->seen.last_cmd.utime, 5000);
    assert_memory_equal(f->seen.last_cmd.tau_ff_nm, f->fake.last_cmd.tau_ff_nm,
                        sizeof f->fake.last_cmd.tau_ff_nm);
    assert_int_equal(loop_finish(&f->loop), 0);
    loop_event(&f->loop, CTL_EV_SAFE_STATE, 15, "SIGTERM: safe state, exiting");
    pump(f);
    assert_int_equal(f->fake.safes, 1);
    assert_int_equal(f->seen.cmds, 6);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_int_equal(f->seen.last_cmd.mode[j], HYQ_JOINT_CMD_T_MODE_SAFE);
    }
    int e = find_event(&f->seen, CTL_EV_SAFE_STATE, "SIGTERM");
    assert_true(e >= 0);
    assert_int_equal(f->seen.ev[e].code, 15);
    assert_int_equal(f->seen.ev[e].utime, 5000);
    fx_close(f);
}

/* A failing write: counted, hal_safe instead. A failing wait: returned and counted (EINTR is
 * returned, not counted). */
static void test_hal_errors(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    f->fake.write_rc = -EIO;
    assert_int_equal(cycle_with_state(f, 1, 1000), 1);
    assert_int_equal(f->loop.n.hal_write_errors, 1);
    assert_int_equal(f->fake.safes, 1);
    f->fake.wait_rc = -EIO;
    assert_int_equal(cycle_without_state(f, 1000), -EIO);
    f->fake.wait_rc = -EINTR;
    assert_int_equal(cycle_without_state(f, 1000), -EINTR);
    assert_int_equal(f->loop.n.hal_wait_errors, 1);
    assert_int_equal(f->loop.n.empty_waits, 2);
    fx_close(f);
}

static void test_init_refusals(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    static loop_t other;
    loop_config_t c = f->lc;
    c.clock_us = NULL;
    assert_int_equal(loop_init(&other, &c, &f->ctl, &f->cfg, &f->hal, f->lcm), -EINVAL);
    c = f->lc;
    c.period_us = 0;
    assert_int_equal(loop_init(&other, &c, &f->ctl, &f->cfg, &f->hal, f->lcm), -EINVAL);
    c = f->lc;
    c.stale_timeout_us = -1;
    assert_int_equal(loop_init(&other, &c, &f->ctl, &f->cfg, &f->hal, f->lcm), -EINVAL);
    /* No LCM: fine without echo and drain (hyq-trial without a log), refused with either. */
    assert_int_equal(loop_init(&other, &f->lc, &f->ctl, &f->cfg, &f->hal, NULL), 0);
    assert_null(other.gait_sub);
    loop_close(&other);
    c = f->lc;
    c.echo = 1;
    assert_int_equal(loop_init(&other, &c, &f->ctl, &f->cfg, &f->hal, NULL), -EINVAL);
    c = f->lc;
    c.drain_lcm = 1;
    assert_int_equal(loop_init(&other, &c, &f->ctl, &f->cfg, &f->hal, NULL), -EINVAL);
    assert_int_equal(loop_init(&other, &f->lc, NULL, &f->cfg, &f->hal, f->lcm), -EINVAL);
    fx_close(f);
}

/* The status carries the HAL's typed counters (states_lost, states_dropped), read every
 * LOOP_HAL_STATS_EVERY ticks; the counter lines show the backend's own by name, the key=value
 * line (hyqctl's result line) the typed ones as hal.FIELD and the backend's as hal.BACKEND.NAME. */
static void test_hal_counters_in_status(void **unused)
{
    (void)unused;
    fx_t *f = &fx;
    fx_open(f, 0, 0);
    f->fake.counters.states_lost = 7;
    f->fake.counters.states_dropped = 11;
    f->fake.counters.malformed = 1000; /* not in the status: only its share in states_dropped */
    assert_int_equal(cycle_with_state(f, 1, 1000), 1);
    pump(f);
    assert_int_equal(f->seen.last_status.states_lost, 7);
    assert_int_equal(f->seen.last_status.states_dropped, 11);
    f->fake.counters.states_lost = 8;
    f->fake.counters.states_dropped = 12;
    for (int64_t k = 2; k <= LOOP_HAL_STATS_EVERY; k++) {
        assert_int_equal(cycle_with_state(f, k, 1000 * k), 1);
    }
    pump(f);
    assert_int_equal(f->seen.last_status.states_lost, 7); /* not read again yet */
    assert_int_equal(
        cycle_with_state(f, LOOP_HAL_STATS_EVERY + 1, 1000 * (LOOP_HAL_STATS_EVERY + 1)), 1);
    pump(f);
    assert_int_equal(f->seen.last_status.states_lost, 8);
    assert_int_equal(f->seen.last_status.states_dropped, 12);
    char buf[1024] = "";
    FILE *m = fmemopen(buf, sizeof buf - 1, "w");
    assert_non_null(m);
    loop_print_counters(&f->loop, m);
    fclose(m);
    assert_non_null(strstr(buf, "test: hal fake: lost_here 8\n"));
    /* the line for scripts (hyqctl's result line): every typed counter as hal.FIELD, the
     * backend's own as hal.BACKEND.NAME */
    memset(buf, 0, sizeof buf);
    m = fmemopen(buf, sizeof buf - 1, "w");
    assert_non_null(m);
    loop_print_counters_kv(&f->loop, m);
    fclose(m);
    assert_non_null(strstr(buf, " hal=fake hal.states_read="));
    assert_non_null(strstr(buf, " hal.states_lost=8 hal.states_dropped=12 hal.malformed=1000 "));
    assert_non_null(strstr(buf, " hal.cmd_seq_mismatch="));
    assert_non_null(strstr(buf, " hal.events_dropped="));
    assert_non_null(strstr(buf, " hal.fake.lost_here=8"));
    assert_null(strstr(buf, " hal.lost_here="));
    fx_close(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tick_is_ctl_step_with_state_dt),
        cmocka_unit_test(test_lost_stream_and_pause),
        cmocka_unit_test(test_overruns_counted_and_published),
        cmocka_unit_test(test_backend_events_published),
        cmocka_unit_test(test_gait_commands_from_lcm),
        cmocka_unit_test(test_stop_first),
        cmocka_unit_test(test_echo_and_safe_end),
        cmocka_unit_test(test_hal_errors),
        cmocka_unit_test(test_hal_counters_in_status),
        cmocka_unit_test(test_init_refusals),
    };
    return cmocka_run_group_tests_name("loop", tests, NULL, NULL);
}
