#include "firmware/app/loop.h"

#include <errno.h>
#include <stdarg.h>
#include <string.h>

#include "firmware/app/ctl_msg.h"
#include "hyq_gait_cmd_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_msg.h"

/* A dt beyond this is a clock jump, not a period: the tick gets the nominal period. */
#define LOOP_DT_MAX_S 0.5

static int64_t now_us(const loop_t *lp)
{
    return lp->cfg.clock_us(lp->cfg.clock_user);
}

static void publish(loop_t *lp, const char *channel, int len)
{
    if (len < 0 || lcm_publish(lp->lcm, channel, lp->enc, (unsigned)len) != 0) {
        lp->n.publish_errors++;
    }
}

static void publish_event(loop_t *lp, const ctl_event_t *e)
{
    if (lp->lcm != NULL) {
        ctl_msg_from_event(e, &lp->event_msg);
        publish(lp, HYQ_CH_EVENT,
                hyq_event_t_encode(lp->enc, 0, (int)sizeof lp->enc, &lp->event_msg));
    }
    /* Only a fault or the safe state, after which the valves only damp, go to the terminal
     * too: a blocked terminal must not stall a SCHED_FIFO loop while the robot moves. */
    if (lp->cfg.print_faults && (e->kind == CTL_EV_FAULT || e->kind == CTL_EV_SAFE_STATE)) {
        fprintf(stderr, "%s: event %d: %.*s\n", lp->cfg.name, e->kind,
                (int)strnlen(e->text, sizeof e->text), e->text);
    }
    if (lp->cfg.on_event != NULL) {
        lp->cfg.on_event(lp->cfg.event_user, e);
    }
}

void loop_event(loop_t *lp, int kind, int32_t code, const char *fmt, ...)
{
    ctl_event_t e;
    memset(&e, 0, sizeof e);
    e.t_us = lp->last_state.t_us;
    e.kind = kind;
    e.leg = -1;
    e.joint = -1;
    e.code = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e.text, sizeof e.text, fmt, ap);
    va_end(ap);
    publish_event(lp, &e);
}

static void echo_state_cmd(loop_t *lp, const hyq_state_t *s, const hyq_cmd_t *c)
{
    hyq_msg_from_state(s, &lp->state_msg);
    publish(lp, HYQ_CH_STATE,
            hyq_robot_state_t_encode(lp->enc, 0, (int)sizeof lp->enc, &lp->state_msg));
    hyq_msg_from_cmd(c, s->t_us, &lp->cmd_msg);
    publish(lp, HYQ_CH_CMD, hyq_joint_cmd_t_encode(lp->enc, 0, (int)sizeof lp->enc, &lp->cmd_msg));
}

int loop_gait_command(loop_t *lp, const ctl_gait_cmd_t *cmd, char *err, size_t n)
{
    /* ctl validates and queues the GAIT_CHANGED or CMD_REFUSED event for the next tick. */
    int rc = ctl_gait_command(lp->ctl, cmd, err, n);
    if (rc == 0) {
        lp->n.gait_cmds++;
    } else {
        lp->n.gait_refused++;
    }
    return rc;
}

static void on_gait_cmd(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    loop_t *lp = user;
    hyq_gait_cmd_t m;
    int len = rbuf->data_size > INT32_MAX ? -1 : (int)rbuf->data_size;
    if (len < 0 || hyq_gait_cmd_t_decode(rbuf->data, 0, len, &m) != len) {
        lp->n.gait_malformed++;
        return;
    }
    ctl_gait_cmd_t c;
    ctl_msg_to_gait_cmd(&m, &c);
    char err[CTL_EVENT_TEXT];
    (void)loop_gait_command(lp, &c, err, sizeof err);
}

/* HYQ_STOP: a stop and nothing else (any other action there is refused and counted). */
static void on_stop_cmd(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    loop_t *lp = user;
    hyq_gait_cmd_t m;
    int len = rbuf->data_size > INT32_MAX ? -1 : (int)rbuf->data_size;
    if (len < 0 || hyq_gait_cmd_t_decode(rbuf->data, 0, len, &m) != len ||
        m.action != HYQ_GAIT_CMD_T_ACTION_STOP || m.set_mask != 0) {
        lp->n.stops_bad++;
        return;
    }
    ctl_gait_cmd_t c;
    ctl_msg_to_gait_cmd(&m, &c);
    char err[CTL_EVENT_TEXT];
    lp->n.stops++;
    (void)loop_gait_command(lp, &c, err, sizeof err);
}

int loop_attach_stop(loop_t *lp, lcm_t *stop_lcm)
{
    if (lp == NULL || stop_lcm == NULL || lp->stop_lcm != NULL) {
        return -EINVAL;
    }
    lp->stop_sub = lcm_subscribe(stop_lcm, HYQ_CH_STOP, on_stop_cmd, lp);
    if (lp->stop_sub == NULL) {
        return -EIO;
    }
    lp->stop_lcm = stop_lcm;
    return 0;
}

static void drain(loop_t *lp, lcm_t *lcm, int max)
{
    for (int i = 0; i < max; i++) {
        int h = lcm_handle_timeout(lcm, 0);
        if (h < 0) {
            lp->n.lcm_errors++;
        }
        if (h <= 0) {
            break;
        }
    }
}

int loop_init(loop_t *lp, const loop_config_t *cfg, ctl_t *ctl, const ctl_config_t *ctl_cfg,
              hal_t *hal, lcm_t *lcm)
{
    if (lp == NULL || cfg == NULL || ctl == NULL || ctl_cfg == NULL || hal == NULL ||
        cfg->clock_us == NULL || cfg->period_us <= 0 || cfg->stale_timeout_us <= 0 ||
        (lcm == NULL && (cfg->echo || cfg->drain_lcm))) {
        return -EINVAL;
    }
    memset(lp, 0, sizeof *lp);
    lp->cfg = *cfg;
    if (lp->cfg.name == NULL) {
        lp->cfg.name = "loop";
    }
    if (lp->cfg.source == NULL) {
        lp->cfg.source = "the HAL";
    }
    lp->ctl = ctl;
    lp->ctl_cfg = ctl_cfg;
    lp->hal = hal;
    lp->lcm = lcm;
    lp->start_us = now_us(lp);
    if (lcm == NULL) {
        return 0;
    }
    lp->gait_sub = lcm_subscribe(lcm, HYQ_CH_GAIT_CMD, on_gait_cmd, lp);
    return lp->gait_sub != NULL ? 0 : -EIO;
}

static int32_t clamp32(int64_t v)
{
    return (int32_t)(v > INT32_MAX ? INT32_MAX : v < 0 ? 0 : v);
}

/* What was lost or dropped, for the status message (lcm-spy, hyq-log stats). */
static void status_counters(loop_t *lp)
{
    hal_stats_t st;
    if (lp->n.ticks % LOOP_HAL_STATS_EVERY == 1 && hal_stats(lp->hal, &st) == 0) {
        lp->n.hal_states_lost = st.c.states_lost;
        lp->n.hal_states_dropped = st.c.states_dropped;
    }
    hyq_ctl_status_t *m = &lp->status_msg;
    m->late_wakeups = clamp32(lp->n.late_wakeups);
    m->states_lost = clamp32(lp->n.hal_states_lost);
    m->states_dropped = clamp32(lp->n.hal_states_dropped);
    m->gait_cmds_dropped = clamp32(lp->n.gait_malformed + lp->n.gait_refused);
    m->events_dropped = clamp32(lp->n.events_dropped);
    m->latency_p99_us = clamp32(lp->n.latency_p99_us);
    m->latency_max_us = clamp32(lp->n.latency_max_us);
}

/* One tick's latency into the histogram; the p99 every LOOP_LAT_EVERY ticks (a scan of the
 * bins, not of the ticks: constant time, no allocation). */
static void latency_add(loop_t *lp, int64_t lat_us)
{
    lat_us = lat_us < 0 ? 0 : lat_us;
    int64_t bin = lat_us / LOOP_LAT_BIN_US;
    lp->lat_hist[bin >= LOOP_LAT_BINS ? LOOP_LAT_BINS - 1 : bin]++;
    if (lat_us > lp->n.latency_max_us) {
        lp->n.latency_max_us = lat_us;
    }
    if (lp->n.ticks % LOOP_LAT_EVERY != 1) {
        return;
    }
    int64_t want = lp->n.ticks - lp->n.ticks / 100, sum = 0; /* the p99's rank */
    for (int i = 0; i < LOOP_LAT_BINS; i++) {
        sum += lp->lat_hist[i];
        if (sum >= want) {
            int64_t edge = (int64_t)(i + 1) * LOOP_LAT_BIN_US; /* the bin's upper edge */
            lp->n.latency_p99_us = edge < lp->n.latency_max_us ? edge : lp->n.latency_max_us;
            break;
        }
    }
}

/* One controller tick on state s: command out, status and events published. t_state_us: when
 * the state arrived (or was taken in). */
static void tick(loop_t *lp, const hyq_state_t *s, double dt_s, int64_t t_state_us)
{
    int64_t t0 = now_us(lp);
    ctl_step(lp->ctl, s, &lp->cmd, &lp->status, &lp->events, dt_s);
    int64_t t1 = now_us(lp);
    if (hal_write(lp->hal, &lp->cmd) < 0) {
        lp->n.hal_write_errors++;
        (void)hal_safe(lp->hal); /* the valves' own safe state is the next best */
    }
    lp->n.ticks++;
    lp->last_tick_us = now_us(lp);
    if (lp->last_tick_us - t_state_us > lp->cfg.period_us) {
        lp->n.overruns++;
    }
    latency_add(lp, lp->last_tick_us - t_state_us);
    lp->status.overruns = (int32_t)(lp->n.overruns > INT32_MAX ? INT32_MAX : lp->n.overruns);
    lp->status.step_time_us = (double)(t1 - t0);
    lp->n.events_dropped += lp->events.dropped;
    if (lp->lcm != NULL) {
        ctl_msg_from_status(&lp->status, &lp->status_msg);
        status_counters(lp);
        publish(lp, HYQ_CH_STATUS,
                hyq_ctl_status_t_encode(lp->enc, 0, (int)sizeof lp->enc, &lp->status_msg));
    }
    for (int i = 0; i < lp->events.n && i < CTL_MAX_EVENTS; i++) {
        publish_event(lp, &lp->events.ev[i]);
    }
    if (lp->cfg.echo) {
        echo_state_cmd(lp, s, &lp->cmd);
    }
}

/* A new state is there: read it and tick. 1, or 0 if the read failed. */
static int on_state(loop_t *lp, int64_t t_us)
{
    hyq_state_t s;
    if (hal_read(lp->hal, &s) != 0) {
        lp->n.hal_read_errors++;
        return 0;
    }
    /* dt from the state's clock: simulated time in simulation, so lockstep runs are
     * deterministic; the first tick, or a clock jump, gets the nominal period. */
    /* in doubles: a forged t_us near INT64_MIN/MAX must not overflow (the state is checked,
     * and refused, by ctl; the difference only has to be a number) */
    double dt_s = lp->have_state ? ((double)s.t_us - (double)lp->last_state.t_us) * 1e-6 : 0.0;
    if (!(dt_s > 0.0 && dt_s < LOOP_DT_MAX_S)) {
        dt_s = (double)lp->cfg.period_us * 1e-6;
    }
    if (lp->lost) {
        lp->lost = 0;
        loop_event(lp, CTL_EV_INFO, 0, "state stream back after %.1f ms",
                   (double)(t_us - lp->last_state_us) * 1e-3);
    }
    int had_state = lp->have_state;
    int64_t prev_t_us = lp->last_state.t_us;
    lp->last_state = s;
    lp->have_state = 1;
    lp->empty_run = 0;
    lp->last_state_us = t_us;
    /* When the state this tick should have answered came: the first unread one's arrival
     * (rx_mono_us), or, when states are missing (a stall of ours with the kernel dropping what
     * came meanwhile, seen here with SIGSTOP), one period after the last state read, by the
     * states' own clock. Lockstep sources never skip, so this only counts in real time. */
    int64_t t_in_us = t_us;
    if (lp->cfg.rx_time && s.rx_mono_us > 0 && s.rx_mono_us <= t_us) {
        t_in_us = s.rx_mono_us;
        if (t_us - t_in_us > lp->cfg.period_us) {
            lp->n.late_wakeups++;
        }
        double missed_us = ((double)s.t_us - (double)prev_t_us) - (double)lp->cfg.period_us;
        if (had_state && missed_us > 0.5 * (double)lp->cfg.period_us && missed_us < 1e7 &&
            t_us - (int64_t)missed_us < t_in_us) {
            t_in_us = t_us - (int64_t)missed_us;
        }
    }
    tick(lp, &s, dt_s, t_in_us);
    return 1;
}

/* No new state this period. Lost = no state for stale_timeout_us of the clock AND that many
 * periods of empty waits: a stall of the whole machine (seen here: 100 ms VM pauses) passes the
 * first test alone, and the state that came in meanwhile is read at the next wait. */
static void on_no_state(loop_t *lp, int64_t t_us)
{
    lp->n.empty_waits++;
    lp->empty_run++;
    if (!lp->have_state) {
        if (!lp->waiting_said && t_us - lp->start_us > 1000000) {
            fprintf(stderr, "%s: no state from %s yet; waiting\n", lp->cfg.name, lp->cfg.source);
            lp->waiting_said = 1;
        }
        return;
    }
    if (t_us - lp->last_state_us <= lp->cfg.stale_timeout_us ||
        lp->empty_run * lp->cfg.period_us < lp->cfg.stale_timeout_us) {
        return;
    }
    if (!lp->lost) {
        lp->lost = 1;
        lp->n.lost_episodes++;
        loop_event(lp, CTL_EV_FAULT, 0, "state stream lost: no state for %.1f ms",
                   (double)(t_us - lp->last_state_us) * 1e-3);
    }
    /* Tick on the last state: ctl sees the same seq again, counts it stale and answers with
     * the safe command, which goes out every period it can. */
    double dt_s = (double)(t_us - lp->last_tick_us) * 1e-6;
    dt_s = dt_s > LOOP_DT_MAX_S ? LOOP_DT_MAX_S : dt_s;
    lp->n.stale_ticks++;
    tick(lp, &lp->last_state, dt_s, t_us);
}

static void backend_events(loop_t *lp)
{
    int n = hal_events(lp->hal, lp->hal_ev, LOOP_HAL_EVENTS);
    for (int i = 0; i < n; i++) {
        const hal_event_t *h = &lp->hal_ev[i];
        ctl_event_t e;
        memset(&e, 0, sizeof e);
        e.t_us = h->t_us;
        e.kind = h->kind;
        e.leg = h->leg;
        e.joint = h->joint;
        e.code = h->code;
        memcpy(e.text, h->text, sizeof e.text < sizeof h->text ? sizeof e.text : sizeof h->text);
        e.text[sizeof e.text - 1] = '\0';
        publish_event(lp, &e);
    }
}

int loop_cycle(loop_t *lp)
{
    int rc = hal_wait(lp->hal, lp->cfg.period_us);
    if (lp->stop_lcm != NULL) {
        drain(lp, lp->stop_lcm, LOOP_STOP_DRAIN_MAX); /* a stop first: this tick takes it */
    }
    int64_t t_us = now_us(lp);
    int ticked = 0;
    if (rc > 0) {
        ticked = on_state(lp, t_us);
    } else {
        if (rc < 0 && rc != -EINTR) {
            lp->n.hal_wait_errors++;
        }
        on_no_state(lp, t_us);
    }
    backend_events(lp);
    if (lp->cfg.drain_lcm) {
        drain(lp, lp->lcm, LOOP_DRAIN_MAX);
    }
    return rc < 0 ? rc : ticked;
}

int loop_finish(loop_t *lp)
{
    int rc = hal_safe(lp->hal);
    if (lp->cfg.echo) {
        ctl_safe_command(lp->ctl_cfg, lp->have_state ? &lp->last_state : NULL, &lp->cmd);
        echo_state_cmd(lp, &lp->last_state, &lp->cmd);
    }
    return rc < 0 ? rc : 0;
}

void loop_close(loop_t *lp)
{
    if (lp->gait_sub != NULL && lcm_unsubscribe(lp->lcm, lp->gait_sub) != 0) {
        fprintf(stderr, "%s: lcm_unsubscribe(%s) failed\n", lp->cfg.name, HYQ_CH_GAIT_CMD);
    }
    lp->gait_sub = NULL;
    if (lp->stop_sub != NULL && lcm_unsubscribe(lp->stop_lcm, lp->stop_sub) != 0) {
        fprintf(stderr, "%s: lcm_unsubscribe(%s) failed\n", lp->cfg.name, HYQ_CH_STOP);
    }
    lp->stop_sub = NULL;
    lp->stop_lcm = NULL;
}

void loop_print_counters(const loop_t *lp, FILE *f)
{
    const loop_counters_t *n = &lp->n;
    fprintf(f,
            "%s: %lld ticks (%lld stale), %lld overruns, %lld late wake-ups, latency p99 %lld us "
            "max %lld us, %lld lost-stream episodes; gait "
            "commands %lld accepted, %lld refused, %lld malformed; stops %lld (%lld bad); errors: "
            "hal read %lld, wait %lld, write %lld, publish %lld, lcm %lld; events dropped %lld\n",
            lp->cfg.name, (long long)n->ticks, (long long)n->stale_ticks, (long long)n->overruns,
            (long long)n->late_wakeups, (long long)n->latency_p99_us, (long long)n->latency_max_us,
            (long long)n->lost_episodes, (long long)n->gait_cmds, (long long)n->gait_refused,
            (long long)n->gait_malformed, (long long)n->stops, (long long)n->stops_bad,
            (long long)n->hal_read_errors, (long long)n->hal_wait_errors,
            (long long)n->hal_write_errors, (long long)n->publish_errors, (long long)n->lcm_errors,
            (long long)n->events_dropped);
    hal_stats_t st;
    if (hal_stats(lp->hal, &st) == 0) {
        fprintf(f, "%s: hal %s:", lp->cfg.name, st.backend);
        for (int i = 0; i < st.n; i++) {
            fprintf(f, "%s %s %lld", i ? "," : "", st.shown[i].name, (long long)st.shown[i].value);
        }
        fputc('\n', f);
    }
}

void loop_print_counters_kv(const loop_t *lp, FILE *f)
{
    const loop_counters_t *n = &lp->n;
    fprintf(f,
            " ticks=%lld stale_ticks=%lld overruns=%lld late_wakeups=%lld latency_p99_us=%lld "
            "latency_max_us=%lld lost_episodes=%lld gait_accepted=%lld gait_refused=%lld "
            "gait_malformed=%lld stops=%lld stops_bad=%lld "
            "hal_read_errors=%lld hal_wait_errors=%lld hal_write_errors=%lld publish_errors=%lld "
            "lcm_errors=%lld events_dropped=%lld",
            (long long)n->ticks, (long long)n->stale_ticks, (long long)n->overruns,
            (long long)n->late_wakeups, (long long)n->latency_p99_us, (long long)n->latency_max_us,
            (long long)n->lost_episodes, (long long)n->gait_cmds, (long long)n->gait_refused,
            (long long)n->gait_malformed, (long long)n->stops, (long long)n->stops_bad,
            (long long)n->hal_read_errors, (long long)n->hal_wait_errors,
            (long long)n->hal_write_errors, (long long)n->publish_errors, (long long)n->lcm_errors,
            (long long)n->events_dropped);
    hal_stats_t st;
    if (hal_stats(lp->hal, &st) == 0) {
        const hal_counters_t *c = &st.c; /* what every backend counts, by type */
        fprintf(f,
                " hal=%s hal.states_read=%lld hal.states_lost=%lld hal.states_dropped=%lld "
                "hal.malformed=%lld hal.cmds_sent=%lld hal.cmds_refused=%lld "
                "hal.cmd_seq_mismatch=%lld hal.events_dropped=%lld",
                st.backend, (long long)c->states_read, (long long)c->states_lost,
                (long long)c->states_dropped, (long long)c->malformed, (long long)c->cmds_sent,
                (long long)c->cmds_refused, (long long)c->cmd_seq_mismatch,
                (long long)c->events_dropped);
        for (int i = 0; i < st.n; i++) { /* the backend's own, as shown: its name first */
            fprintf(f, " hal.%s.%s=%lld", st.backend, st.shown[i].name,
                    (long long)st.shown[i].value);
        }
    }
}
