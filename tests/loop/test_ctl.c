/* ctl_: config parse/format round trip and refusals, operator commands (a refused command
 * changes nothing), the state machine, determinism of ctl_step, NaN/stale state -> safe. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/ctl.h"
#include "firmware/kin.h"
#include "tests/common/stand.h"

static void init_ctl(ctl_t *c)
{
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    char err[128];
    assert_int_equal(ctl_init(c, &cfg, err, sizeof err), 0);
}

static void test_default_config_valid_and_round_trips(void **st)
{
    (void)st;
    ctl_config_t a, b;
    ctl_default_config(&a);
    char err[128] = "";
    assert_int_equal(ctl_check_config(&a, err, sizeof err), 0);
    int len = ctl_config_format(&a, NULL, 0);
    assert_true(len > 500);
    static char buf[32768];
    assert_true((size_t)len < sizeof buf);
    assert_int_equal(ctl_config_format(&a, buf, sizeof buf), len);
    /* Parse the documented file onto a config that differs everywhere it can. */
    ctl_default_config(&b);
    b.speed_m_s = 0.2;
    b.jctl.kp_nm_rad[2] = 111.0;
    b.contact.beta_lo_rad = -2.0;
    b.reflex_enable = 0;
    assert_int_equal(ctl_config_parse(&b, buf, err, sizeof err), 0);
    assert_memory_equal(&a, &b, sizeof a);
}

static void test_parse_refusals_name_the_key(void **st)
{
    (void)st;
    ctl_config_t cfg, orig;
    ctl_default_config(&cfg);
    orig = cfg;
    char err[160];
    assert_int_equal(
        ctl_config_parse(&cfg, "gait.speed_m_s = 0.2\nbogus.key = 1\n", err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "bogus.key"));
    assert_null(strstr(err, "did you mean"));     /* nothing near it */
    assert_memory_equal(&cfg, &orig, sizeof cfg); /* all or nothing */
    /* a typo names the key it is near (issue 26) */
    assert_int_equal(ctl_config_parse(&cfg, "contact.impact_forse_n = 20\n", err, sizeof err),
                     -EINVAL);
    assert_non_null(strstr(err, "did you mean 'contact.impact_force_n'?"));
    assert_int_equal(ctl_config_parse(&cfg, "gait.frequency_hz = fast\n", err, sizeof err),
                     -EINVAL);
    assert_non_null(strstr(err, "gait.frequency_hz"));
    assert_int_equal(ctl_config_parse(&cfg, "gait.reflex_enable = 2\n", err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "gait.reflex_enable"));
    assert_int_equal(ctl_config_parse(&cfg, "safety.max_seq_gap = 7.5\n", err, sizeof err),
                     -EINVAL);
    assert_non_null(strstr(err, "safety.max_seq_gap"));
    assert_int_equal(ctl_config_parse(&cfg, "reflex.r_max_m = -1\n", err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "reflex.r_max_m"));
    assert_int_equal(ctl_config_parse(&cfg, "gait.speed_m_s 0.1\n", err, sizeof err), -EINVAL);
    assert_int_equal(ctl_config_parse(&cfg, "gait.speed_m_s = 0.1 0.2\n", err, sizeof err),
                     -EINVAL);
    /* consistency: the start-up gait outside its own operator limits */
    assert_int_equal(ctl_config_parse(&cfg, "limits.speed_max_m_s = 0.05\n", err, sizeof err),
                     -EINVAL);
    assert_non_null(strstr(err, "speed"));
    assert_memory_equal(&cfg, &orig, sizeof cfg);
    /* comments, blanks, spaces */
    assert_int_equal(
        ctl_config_parse(&cfg, "# c\n\n  gait.speed_m_s=0.15 # why\r\n", err, sizeof err), 0);
    assert_true(cfg.speed_m_s == 0.15);
    ctl_t c;
    ctl_config_t bad = orig;
    bad.duty_factor = NAN;
    assert_int_equal(ctl_init(&c, &bad, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "gait.duty_factor"));
}

static void test_refused_command_changes_nothing(void **st)
{
    (void)st;
    static ctl_t c, before;
    init_ctl(&c);
    char err[128];
    struct {
        ctl_gait_cmd_t cmd;
        const char *field;
    } bad[] = {
        {{.set_mask = CTL_SET_SPEED | CTL_SET_STEP_HEIGHT, .speed_m_s = 0.2, .step_height_m = 0.5},
         "step_height_m"},
        {{.set_mask = CTL_SET_SPEED, .speed_m_s = -0.1}, "speed_m_s"},
        {{.set_mask = CTL_SET_SPEED, .speed_m_s = NAN}, "speed_m_s"},
        {{.set_mask = CTL_SET_FREQUENCY | CTL_SET_REFLEX, .frequency_hz = 9.0, .reflex_enable = 0},
         "frequency_hz"},
        {{.set_mask = CTL_SET_REFLEX, .reflex_enable = 3}, "reflex_enable"},
        {{.set_mask = CTL_SET_ADAPT | CTL_SET_SPEED, .speed_m_s = 0.1, .adapt_enable = -1},
         "adapt_enable"},
        {{.set_mask = CTL_SET_STEP_LENGTH, .step_length_m = 0.9}, "step_length_m"},
        {{.set_mask = 64}, "set_mask"},
        {{.action = 7}, "action"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        before = c;
        assert_int_equal(ctl_gait_command(&c, &bad[i].cmd, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, bad[i].field));
        assert_true(c.gait.speed_m_s == before.gait.speed_m_s &&
                    c.gait.step_height_m == before.gait.step_height_m &&
                    c.gait.frequency_hz == before.gait.frequency_hz &&
                    c.gait.step_length_m == before.gait.step_length_m &&
                    c.gait.reflex_enable == before.gait.reflex_enable &&
                    c.gait.adapt_enable == before.gait.adapt_enable && c.state == before.state &&
                    c.pending_start == before.pending_start);
    }
    /* the refusals come out of the next tick as events naming the field */
    hyq_state_t s;
    stand_state(&s, 1, NULL);
    hyq_cmd_t out;
    ctl_events_t ev;
    ctl_step(&c, &s, &out, NULL, &ev, 0.001);
    int refused = 0;
    for (int i = 0; i < ev.n; i++) {
        refused += ev.ev[i].kind == CTL_EV_CMD_REFUSED;
    }
    assert_true(refused + ev.dropped == (int)(sizeof bad / sizeof bad[0]));
    assert_int_equal(c.state, CTL_IDLE);

    /* accepted: applied; start only from idle */
    ctl_gait_cmd_t ok = {.action = CTL_ACTION_START,
                         .set_mask = CTL_SET_SPEED | CTL_SET_ADAPT,
                         .speed_m_s = 0.15,
                         .adapt_enable = 1};
    assert_int_equal(ctl_gait_command(&c, &ok, err, sizeof err), 0);
    assert_true(c.gait.speed_m_s == 0.15 && c.gait.adapt_enable == 1);
    stand_state(&s, 2, NULL);
    ctl_step(&c, &s, &out, NULL, &ev, 0.001);
    assert_int_equal(c.state, CTL_TROT);
    ctl_gait_cmd_t again = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&c, &again, err, sizeof err), -EINVAL);
    assert_int_equal(c.state, CTL_TROT);
    ctl_gait_cmd_t stop = {.action = CTL_ACTION_STOP};
    assert_int_equal(ctl_gait_command(&c, &stop, err, sizeof err), 0);
    stand_state(&s, 3, NULL);
    ctl_step(&c, &s, &out, NULL, &ev, 0.001);
    assert_int_equal(c.state, CTL_IDLE);
}

static void run(ctl_t *c, hyq_cmd_t *outs, int n)
{
    init_ctl(c);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    hyq_state_t s;
    ctl_status_t st;
    ctl_events_t ev;
    for (int k = 0; k < n; k++) {
        if (k == 100) {
            assert_int_equal(ctl_gait_command(c, &start, NULL, 0), 0);
        }
        stand_state(&s, k + 1, NULL);
        /* some structured "sensor" motion so that every branch sees changing inputs */
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            s.q_rad[j] += 0.01 * sin(0.01 * k + j);
            s.tau_nm[j] += 20.0 * sin(0.013 * k * (j + 1));
        }
        ctl_step(c, &s, &outs[k], &st, &ev, 0.001);
        for (int j = 0; j < HYQ_N_JOINTS; j++) {
            assert_true(isfinite(outs[k].q_des_rad[j]) && isfinite(outs[k].tau_ff_nm[j]) &&
                        isfinite(outs[k].qd_des_rad_s[j]));
        }
    }
}

static void test_step_deterministic(void **st)
{
    (void)st;
    enum { N = 1500 };
    static ctl_t a, b;
    static hyq_cmd_t oa[N], ob[N];
    run(&a, oa, N);
    run(&b, ob, N);
    assert_memory_equal(oa, ob, sizeof oa);
    assert_int_equal(a.state, CTL_TROT);
    /* it really trots: some swing leg's reference moved away from the stand pose */
    double dmax = 0.0;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        dmax = fmax(dmax, fabs(oa[N - 1].q_des_rad[j] - hyq_stand_pose_rad(j)));
    }
    assert_true(dmax > 0.05);
}

static void test_nan_and_stale_go_safe(void **st)
{
    (void)st;
    static ctl_t c;
    init_ctl(&c);
    hyq_state_t s;
    hyq_cmd_t out;
    ctl_events_t ev;
    ctl_status_t status;
    stand_state(&s, 1, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(out.mode[0], HYQ_MODE_TORQUE);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&c, &start, NULL, 0), 0);
    stand_state(&s, 2, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_TROT);

    stand_state(&s, 3, NULL);
    s.qd_rad_s[5] = NAN;
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
    int safe_ev = 0;
    for (int i = 0; i < ev.n; i++) {
        safe_ev += ev.ev[i].kind == CTL_EV_SAFE_STATE;
    }
    assert_int_equal(safe_ev, 1);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_int_equal(out.mode[j], HYQ_MODE_SAFE);
        assert_true(isfinite(out.q_des_rad[j]) && isfinite(out.tau_ff_nm[j]) &&
                    isfinite(out.kp_nm_rad[j]) && isfinite(out.kd_nm_s_rad[j]));
    }
    /* good data again does not leave safe: only a stop does */
    stand_state(&s, 4, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
    assert_int_equal(out.mode[3], HYQ_MODE_SAFE);
    ctl_gait_cmd_t restart = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&c, &restart, NULL, 0), -EINVAL);
    ctl_gait_cmd_t stop = {.action = CTL_ACTION_STOP};
    assert_int_equal(ctl_gait_command(&c, &stop, NULL, 0), 0);
    stand_state(&s, 5, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_IDLE);
    assert_int_equal(out.mode[3], HYQ_MODE_TORQUE);

    /* the same sample again for less than safety.stale_timeout_s (50 ms): still controlled */
    for (int k = 0; k < 40; k++) {
        ctl_step(&c, &s, &out, &status, &ev, 0.001);
    }
    assert_int_equal(c.state, CTL_IDLE);
    assert_int_equal(out.mode[3], HYQ_MODE_TORQUE);
    /* stale: the same sample over and over */
    for (int k = 0; k < 200; k++) {
        ctl_step(&c, &s, &out, &status, &ev, 0.001);
    }
    assert_int_equal(c.state, CTL_SAFE);
    assert_int_equal(out.mode[0], HYQ_MODE_SAFE);

    /* a sample older than the last one (seq and time going back): safe, jctl says why */
    init_ctl(&c);
    stand_state(&s, 10, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(out.mode[0], HYQ_MODE_TORQUE);
    stand_state(&s, 9, NULL);
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
    assert_int_equal(out.mode[0], HYQ_MODE_SAFE);
    int found = 0;
    for (int i = 0; i < ev.n; i++) {
        found |= ev.ev[i].kind == CTL_EV_SAFE_STATE && strstr(ev.ev[i].text, "stale state");
    }
    assert_true(found);

    /* no state at all, and a zero quaternion */
    init_ctl(&c);
    ctl_step(&c, NULL, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
    init_ctl(&c);
    stand_state(&s, 1, NULL);
    s.imu_quat_wxyz[0] = 0.0;
    ctl_step(&c, &s, &out, &status, &ev, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
    /* the safe command is NaN-free even for garbage */
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    ctl_safe_command(&cfg, NULL, &out);
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        assert_int_equal(out.mode[j], HYQ_MODE_SAFE);
        assert_true(isfinite(out.q_des_rad[j]));
    }
}

static void test_tilt_goes_safe(void **st)
{
    (void)st;
    static ctl_t c;
    init_ctl(&c);
    hyq_state_t s;
    hyq_cmd_t out;
    stand_state(&s, 1, NULL);
    double a = 40.0 * M_PI / 180.0; /* roll 40 deg */
    s.imu_quat_wxyz[0] = cos(a / 2);
    s.imu_quat_wxyz[1] = sin(a / 2);
    ctl_step(&c, &s, &out, NULL, NULL, 0.001);
    assert_int_equal(c.state, CTL_SAFE);
}

/* The contact keys of the config are what the trot uses, also after a start (a restart of the
 * contact module once reset them to its defaults, silently). */
static void test_contact_config_survives_start(void **st)
{
    (void)st;
    static ctl_t c;
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    char err[128];
    assert_int_equal(ctl_config_parse(&cfg,
                                      "contact.td_force_n = 77\n"
                                      "contact.impact_force_n = 33\n"
                                      "contact.beta_lo_deg = -100\n",
                                      err, sizeof err),
                     0);
    assert_int_equal(ctl_init(&c, &cfg, err, sizeof err), 0);
    hyq_state_t s;
    hyq_cmd_t out;
    stand_state(&s, 1, NULL);
    ctl_step(&c, &s, &out, NULL, NULL, 0.001);
    ctl_gait_cmd_t start = {.action = CTL_ACTION_START};
    assert_int_equal(ctl_gait_command(&c, &start, NULL, 0), 0);
    stand_state(&s, 2, NULL);
    ctl_step(&c, &s, &out, NULL, NULL, 0.001);
    assert_int_equal(c.state, CTL_TROT);
    assert_true(c.trot.contact.cfg.td_force_n == 77.0 && c.trot.contact.cfg.impact_force_n == 33.0);
    assert_true(fabs(c.trot.contact.cfg.beta_lo_rad + 100.0 * M_PI / 180.0) < 1e-12);
}

/* More refusals, each naming what is wrong; none changes the config. */
static void test_config_refusals(void **st)
{
    (void)st;
    ctl_config_t cfg, orig;
    ctl_default_config(&cfg);
    orig = cfg;
    char err[160];
    const struct {
        const char *text, *want;
    } bad[] = {
        {"gait.speed_m_s =\n", "missing value"},
        {"limits.speed_min_m_s = 0.2\nlimits.speed_max_m_s = 0.1\n", "limits.speed_min_m_s"},
        {"gait.step_length_m = 0.2\n", "gait.step_length_m"}, /* above limits.step_length_max_m */
        {"reflex.t_rfx_min_s = 1.5\nreflex.t_rfx_max_s = 1.2\n", "reflex.t_rfx_max_s"},
        {"contact.beta_lo_deg = 10\n", "contact.beta_lo_deg"},
        {"stepup.blind = 0.5\n", "stepup.blind"},
        {"gait.speed_m_s = 0x1p-3\n", "a decimal number"}, /* strtod's hex float: 0.125 */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(ctl_config_parse(&cfg, bad[i].text, err, sizeof err), -EINVAL);
        assert_non_null(strstr(err, bad[i].want));
        assert_memory_equal(&cfg, &orig, sizeof cfg);
    }
    static char line[600];
    memset(line, 'x', sizeof line - 1);
    assert_int_equal(ctl_config_parse(&cfg, line, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "too long"));
    assert_int_equal(ctl_config_parse(NULL, "", err, sizeof err), -EINVAL);
    assert_int_equal(ctl_check_config(NULL, err, sizeof err), -EINVAL);
    /* a degree key reads back exactly: -100 deg in, -100 deg out */
    assert_int_equal(ctl_config_parse(&cfg, "contact.beta_lo_deg = -100\n", err, sizeof err), 0);
    static char buf[32768];
    ctl_config_format(&cfg, buf, sizeof buf);
    assert_non_null(strstr(buf, "\ncontact.beta_lo_deg = -100\n"));
}

/* A key given twice is an error naming the key and both lines; nothing changes. */
static void test_duplicate_key(void **st)
{
    (void)st;
    ctl_config_t cfg, orig;
    ctl_default_config(&cfg);
    orig = cfg;
    char err[160];
    assert_int_equal(ctl_config_parse(&cfg,
                                      "reflex.t_rfx_ratio = 0.8\n"
                                      "# a comment\n"
                                      "gait.speed_m_s = 0.2\n"
                                      "  reflex.t_rfx_ratio=0.9\n",
                                      err, sizeof err),
                     -EINVAL);
    assert_non_null(strstr(err, "reflex.t_rfx_ratio"));
    assert_non_null(strstr(err, "line 4"));
    assert_non_null(strstr(err, "line 1"));
    assert_memory_equal(&cfg, &orig, sizeof cfg);
}

/* Each module's config inside ctl_config_t is exactly that module's default (one default per
 * parameter, no overrides in ctl), and a key fills the module's own field: the value reaches
 * the module's state unchanged by ctl_init. */
static void test_keys_fill_the_modules(void **st)
{
    (void)st;
    ctl_config_t cfg;
    ctl_default_config(&cfg);
    contact_config_t kc;
    memset(&kc, 0, sizeof kc); /* padding too */
    contact_default_config(&kc);
    assert_memory_equal(&cfg.contact, &kc, sizeof kc);
    reflex_config_t rc;
    memset(&rc, 0, sizeof rc); /* padding too */
    reflex_default_config(&rc);
    assert_memory_equal(&cfg.reflex, &rc, sizeof rc);
    jctl_config_t jc;
    memset(&jc, 0, sizeof jc); /* padding too */
    jctl_default_config(&jc);
    assert_memory_equal(&cfg.jctl, &jc, sizeof jc);
    trunk_config_t tc;
    memset(&tc, 0, sizeof tc); /* padding too */
    trunk_default_config(&tc);
    assert_memory_equal(&cfg.trunk, &tc, sizeof tc);
    terrain_config_t ec;
    memset(&ec, 0, sizeof ec); /* padding too */
    terrain_default_config(&ec);
    assert_memory_equal(&cfg.terrain, &ec, sizeof ec);
    stepup_config_t sc;
    memset(&sc, 0, sizeof sc); /* padding too */
    stepup_default_config(&sc);
    assert_memory_equal(&cfg.stepup, &sc, sizeof sc);
    /* the documented deviation from the paper: beta_lo -90 deg (docs/closed-loop.md) */
    assert_true(fabs(cfg.contact.beta_lo_rad + M_PI / 2.0) < 1e-15);

    char err[160];
    assert_int_equal(ctl_config_parse(&cfg,
                                      "reflex.t_rfx_ratio = 0.7\n"
                                      "reflex.r_max_m = 0.1\n"
                                      "safety.max_seq_gap = 7\n"
                                      "safety.stale_timeout_s = 0.2\n"
                                      "terrain.load_n = 150\n"
                                      "stepup.delay_m = 0.5\n",
                                      err, sizeof err),
                     0);
    static ctl_t c;
    assert_int_equal(ctl_init(&c, &cfg, err, sizeof err), 0);
    assert_true(c.trot.reflex.leg[3].cfg.t_rfx_ratio == 0.7 &&
                c.trot.reflex.leg[0].cfg.r_max_m == 0.1);
    assert_true(c.cfg.jctl.max_seq_gap == 7 && c.cfg.jctl.timeout_s == 0.2);
    assert_true(c.cfg.terrain.load_n == 150.0 && c.cfg.stepup.delay_m == 0.5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_config_valid_and_round_trips),
        cmocka_unit_test(test_parse_refusals_name_the_key),
        cmocka_unit_test(test_refused_command_changes_nothing),
        cmocka_unit_test(test_step_deterministic),
        cmocka_unit_test(test_nan_and_stale_go_safe),
        cmocka_unit_test(test_tilt_goes_safe),
        cmocka_unit_test(test_contact_config_survives_start),
        cmocka_unit_test(test_duplicate_key),
        cmocka_unit_test(test_config_refusals),
        cmocka_unit_test(test_keys_fill_the_modules),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
