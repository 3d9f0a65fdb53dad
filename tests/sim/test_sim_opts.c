/* cmocka tests of the option tables (sim_rig/sim_opts.h): the shipped tables are consistent and
 * their defaults are hyq_sim_config_default()'s; parsing stores values, refuses what is out of
 * range (open and closed bounds), names the option; --help and --list-options print every
 * option; recorded values read back to the same double. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "sim_rig/sim.h"
#include "sim_rig/sim_opts.h"

typedef struct {
    double x_m;
    double rate_hz;
    int n;
    int64_t big;
    uint64_t seed;
    int sw;
    const char *path;
    int flag;
} demo_t;

enum { ACT_DEMO = 7 };

#define D(f) offsetof(demo_t, f)
static const sim_opt_t demo_opts[] = {
    {"x", SIM_OPT_NUMBER, D(x_m), 0.5, -1.0, 2.0, 0, "M", "a length", "x_m", 0},
    {"rate", SIM_OPT_NUMBER, D(rate_hz), NAN, 0.0, 10.0, SIM_OPT_MIN_OPEN | SIM_OPT_MAX_OPEN, "HZ",
     "a rate", "rate_hz", 0},
    {"n", SIM_OPT_INT, D(n), 3.0, 1.0, 100.0, 0, "N", "a count", "n", 0},
    {"big", SIM_OPT_I64, D(big), NAN, 0.0, INFINITY, 0, "SEQ", "a big one", NULL, 0},
    {"seed", SIM_OPT_U64, D(seed), 1.0, 0.0, INFINITY, 0, "N", "a seed", "seed", 0},
    {"switch", SIM_OPT_ONOFF, D(sw), NAN, 0.0, 0.0, 0, "on|off", "a switch", NULL, 0},
    {"path", SIM_OPT_STRING, D(path), NAN, 0.0, 0.0, 0, "FILE", "a file", NULL, 0},
    {"flag", SIM_OPT_FLAG, D(flag), NAN, 0.0, 0.0, 0, NULL, "a flag", NULL, 0},
    {"demo", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, NULL, "an action", NULL,
     ACT_DEMO},
};
#undef D
#define DEMO_N (sizeof demo_opts / sizeof demo_opts[0])

/* Runs sim_opt_parse over the words of line (at most 31), into *d from its defaults. */
static int parse_line(const char *line, demo_t *d, unsigned char *given)
{
    static char buf[512];
    char *argv[32];
    int argc = 0;
    snprintf(buf, sizeof buf, "prog %s", line);
    for (char *t = strtok(buf, " "); t && argc < 31; t = strtok(NULL, " ")) {
        argv[argc++] = t;
    }
    argv[argc] = NULL;
    memset(d, 0, sizeof *d);
    const sim_opt_group_t g = {demo_opts, DEMO_N, d, given, "Demo:"};
    sim_opt_set_defaults(&g);
    return sim_opt_parse("prog", &g, 1, argc, argv);
}

static double value_at(const sim_opt_t *o, const void *base)
{
    const char *p = (const char *)base + o->offset;
    switch (o->type) {
    case SIM_OPT_NUMBER: return *(const double *)(const void *)p;
    case SIM_OPT_INT: return (double)*(const int *)(const void *)p;
    case SIM_OPT_U64: return (double)*(const uint64_t *)(const void *)p;
    default: return NAN;
    }
}

static void test_shipped_tables(void **st)
{
    (void)st;
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    const sim_opt_group_t groups[] = {
        {sim_opt_rig, sim_opt_rig_n, &c, NULL, NULL},
        {sim_opt_domain, sim_opt_domain_n, &c, NULL, NULL},
    };
    char msg[160];
    assert_int_equal(sim_opt_check(groups, 2, msg, sizeof msg), 0);
    /* The table's defaults are the rig's: the help shows what runs. */
    for (size_t g = 0; g < 2; g++) {
        for (size_t i = 0; i < groups[g].n; i++) {
            const sim_opt_t *o = &groups[g].opts[i];
            const double v = value_at(o, &c);
            if (v != o->def) {
                print_message("--%s: table default %g, config default %g\n", o->name, o->def, v);
            }
            assert_true(v == o->def);
        }
    }
    /* Every domain option is recorded, under its config field's name, and its range is inside
     * what hyq_sim_config_check accepts (both ends of every range pass it). */
    for (size_t i = 0; i < sim_opt_domain_n; i++) {
        const sim_opt_t *o = &sim_opt_domain[i];
        assert_non_null(o->json);
        for (int end = 0; end < 2; end++) {
            hyq_sim_config_t t = c;
            *(double *)(void *)((char *)&t + o->offset) = end ? o->max : o->min;
            if (hyq_sim_config_check(&t, msg, sizeof msg) != 0) {
                print_message("--%s = %g: %s\n", o->name, end ? o->max : o->min, msg);
            }
            assert_int_equal(hyq_sim_config_check(&t, msg, sizeof msg), 0);
        }
    }
    const int i_mu = sim_opt_find(sim_opt_domain, sim_opt_domain_n, "friction");
    assert_true(i_mu >= 0);
    assert_int_equal(sim_opt_domain[i_mu].offset, offsetof(hyq_sim_config_t, friction_mu));
    assert_string_equal(sim_opt_domain[i_mu].json, "friction_mu");
    assert_int_equal(sim_opt_find(sim_opt_domain, sim_opt_domain_n, "fiction"), -1);
}

static void test_check_finds_mistakes(void **st)
{
    (void)st;
    demo_t d;
    char msg[160];
    sim_opt_t bad[2] = {demo_opts[0], demo_opts[0]};
    sim_opt_group_t g = {bad, 2, &d, NULL, NULL};
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), -1); /* same name twice */
    assert_non_null(strstr(msg, "--x"));
    assert_non_null(strstr(msg, "twice"));
    bad[1].name = "y";
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), -1); /* same JSON key */
    assert_non_null(strstr(msg, "JSON key"));
    bad[1].json = "y_m";
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), 0);
    bad[1].def = 3.0; /* outside [-1, 2] */
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "--y: the default is outside"));
    bad[1] = demo_opts[8];
    bad[1].offset = 0; /* an action with storage */
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), -1);
    bad[1] = demo_opts[1];
    bad[1].unit = NULL;
    assert_int_equal(sim_opt_check(&g, 1, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "unit"));
    /* Names unique over groups too: the domain twice. */
    hyq_sim_config_t c;
    const sim_opt_group_t two[] = {{sim_opt_domain, sim_opt_domain_n, &c, NULL, NULL},
                                   {sim_opt_domain, sim_opt_domain_n, &c, NULL, NULL}};
    assert_int_equal(sim_opt_check(two, 2, msg, sizeof msg), -1);
}

static void test_parse_values(void **st)
{
    (void)st;
    demo_t d;
    unsigned char given[DEMO_N];
    assert_int_equal(parse_line("", &d, given), 0);
    assert_true(d.x_m == 0.5 && isnan(d.rate_hz) && d.n == 3 && d.seed == 1 && d.sw == -1);
    assert_null(d.path);
    for (size_t i = 0; i < DEMO_N; i++) {
        assert_int_equal(given[i], 0);
    }
    assert_int_equal(parse_line("--x -1 --rate 9.5 --n 100 --big 9000000000 --seed "
                                "18446744073709551615 --switch off --path a.csv --flag",
                                &d, given),
                     0);
    assert_true(d.x_m == -1.0 && d.rate_hz == 9.5 && d.n == 100 && d.big == 9000000000LL);
    assert_true(d.seed == UINT64_MAX && d.sw == 0 && d.flag == 1);
    assert_string_equal(d.path, "a.csv");
    assert_int_equal(given[0], 1);
    assert_int_equal(given[8], 0);
    assert_int_equal(parse_line("--x=2 --switch 1", &d, given), 0);
    assert_true(d.x_m == 2.0 && d.sw == 1);
    assert_int_equal(parse_line("--x 0.25 --demo --x bad", &d, given), ACT_DEMO);
    assert_true(d.x_m == 0.25);

    /* Refused: out of range (closed bounds inclusive, open ones not), not a number, junk, a
     * sign on the seed, an int too big, unknown, missing value, positional. */
    const char *bad[] = {"--x 2.0001", "--x -1.5",  "--rate 0",  "--rate 10",  "--rate nan",
                         "--x inf",    "--x 1e999", "--x 0.5m",  "--x 0,5",    "--n 0",
                         "--n 1.5",    "--n 101",   "--seed -3", "--seed +3",  "--big -1",
                         "--switch 2", "--bogus",   "--x",       "--x 1 stray"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        if (parse_line(bad[i], &d, given) != -1) {
            print_message("accepted: %s\n", bad[i]);
            fail();
        }
    }
    /* -h: the action called help, if a table has one; else unknown. */
    assert_int_equal(parse_line("-h", &d, given), -1);
    static const sim_opt_t help_opt[] = {
        {"help", SIM_OPT_ACTION, SIM_OPT_NO_OFFSET, NAN, 0.0, 0.0, 0, NULL, "help", NULL, 9}};
    const sim_opt_group_t hg[] = {{demo_opts, DEMO_N, &d, NULL, NULL},
                                  {help_opt, 1, NULL, NULL, NULL}};
    char a0[] = "prog", a1[] = "-h", a2[] = "--x", a3[] = "1";
    char *av[] = {a0, a2, a3, a1, NULL};
    assert_int_equal(sim_opt_parse("prog", hg, 2, 4, av), 9);
    assert_true(d.x_m == 1.0);

    char msg[120];
    demo_t e;
    assert_int_equal(sim_opt_parse_value(&demo_opts[1], "10", &e, msg, sizeof msg), -1);
    assert_string_equal(msg, "a number in (0, 10)");
    assert_int_equal(sim_opt_parse_value(&demo_opts[4], "-3", &e, msg, sizeof msg), -1);
    assert_string_equal(msg, "an integer >= 0");
    assert_int_equal(sim_opt_parse_value(&demo_opts[0], "3", &e, msg, sizeof msg), -1);
    assert_string_equal(msg, "a number in [-1, 2]");
    assert_int_equal(sim_opt_parse_value(&demo_opts[6], "", &e, msg, sizeof msg), -1);
    assert_string_equal(msg, "a non-empty string");
}

static void test_numbers_round_trip(void **st)
{
    (void)st;
    const double v[] = {0.8,
                        1e-4,
                        5e5,
                        2e3,
                        0.005,
                        1.0 / 3.0,
                        -0.1,
                        20.0,
                        3.6e3,
                        1e8,
                        1e-7,
                        0.0,
                        -0.0,
                        1e300,
                        0.65,
                        0.11,
                        0.3 - 0.1,
                        123456.5,
                        9007199254740993.0};
    char buf[40];
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        sim_opt_format_number(v[i], buf, sizeof buf);
        assert_true(strtod(buf, NULL) == v[i]);
    }
    sim_opt_format_number(20.0, buf, sizeof buf);
    assert_string_equal(buf, "20");
    sim_opt_format_number(5e5, buf, sizeof buf);
    assert_string_equal(buf, "500000");
    sim_opt_format_number(0.8, buf, sizeof buf);
    assert_string_equal(buf, "0.8");
    sim_opt_format_number(NAN, buf, sizeof buf);
    assert_string_equal(buf, "null");
}

static void test_values_json(void **st)
{
    (void)st;
    demo_t d = {.x_m = 0.1, .rate_hz = 1.0 / 3.0, .n = 7, .seed = 42};
    char buf[256];
    jw_t w;
    jw_begin(&w, buf, sizeof buf);
    sim_opt_values_jw(demo_opts, DEMO_N, &d, &w);
    assert_int_equal(jw_end(&w), 0);
    assert_string_equal(buf, "{\"x_m\": 0.1, \"rate_hz\": 0.3333333333333333, \"n\": 7, "
                             "\"seed\": 42}");
    char small[12];
    jw_begin(&w, small, sizeof small);
    sim_opt_values_jw(demo_opts, DEMO_N, &d, &w);
    assert_int_equal(jw_end(&w), -1);
    assert_true(strlen(small) < sizeof small); /* cut, terminated */
}

static void test_help_and_list(void **st)
{
    (void)st;
    hyq_sim_config_t c;
    hyq_sim_config_default(&c);
    demo_t d;
    const sim_opt_group_t groups[] = {
        {demo_opts, DEMO_N, &d, NULL, "Demo:"},
        {sim_opt_domain, sim_opt_domain_n, &c, NULL, "Domain:"},
    };
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    sim_opt_print_help(f, groups, 2);
    fclose(f);
    assert_non_null(strstr(text, "Demo:\n  --x M "));
    assert_non_null(strstr(text, "(default 0.8; [0, 3])"));
    assert_non_null(strstr(text, "  --flag "));
    /* Lines fit, continuation lines never start with '-' (hyq-campaign reads the help). */
    int lines = 0, options = 0;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        lines++;
        assert_true(strlen(line) <= 99);
        const char *p = line + strspn(line, " ");
        if (line[0] == ' ' && p[0] == '-') {
            assert_true(p - line == 2 && p[1] == '-');
            options++;
        }
    }
    assert_int_equal(options, (int)(DEMO_N + sim_opt_domain_n));
    assert_true(lines > options);
    free(text);

    f = open_memstream(&text, &len);
    assert_int_equal(sim_opt_print_list(f, groups, 2), 0);
    fclose(f);
    assert_true(text[0] == '[');
    int entries = 0;
    for (const char *p = text; (p = strstr(p, "{\"name\": ")) != NULL; p++) {
        entries++;
    }
    assert_int_equal(entries, (int)(DEMO_N + sim_opt_domain_n));
    assert_non_null(strstr(text, "{\"name\": \"rate\", \"type\": \"number\", \"min\": 0, "
                                 "\"min_open\": true, \"max\": 10, \"max_open\": true"));
    assert_non_null(strstr(text, "{\"name\": \"switch\", \"type\": \"choice\", \"choices\": "
                                 "[\"on\", \"off\"]"));
    assert_non_null(strstr(text, "\"name\": \"friction\", \"type\": \"number\", \"default\": "
                                 "0.8, \"min\": 0, \"max\": 3, \"unit\": \"MU\""));
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_tables), cmocka_unit_test(test_check_finds_mistakes),
        cmocka_unit_test(test_parse_values),   cmocka_unit_test(test_numbers_round_trip),
        cmocka_unit_test(test_values_json),    cmocka_unit_test(test_help_and_list),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
