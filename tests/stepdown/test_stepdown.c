/* stepdown_: nothing before the nominal touchdown or when disabled; then down at the rate up
 * to the reach; a felt touchdown holds the depth; lift-off and touchdown restart. Driven
 * through its swing-modifier hooks, as the trot drives it. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/stepdown.h"

typedef struct {
    stepdown_t s;
    stepdown_config_t c;
    cpg_out_t cpg;
    swing_ctx_t x;
} rig_t;

static void rig_init(rig_t *r, int enable)
{
    memset(r, 0, sizeof *r);
    stepdown_default_config(&r->c);
    r->c.enable = enable;
    stepdown_swing.reset(&r->s, &r->c);
    r->cpg.swing_time_s = 0.3;
    r->cpg.leg[0].swing = 1;
    r->x.cpg = &r->cpg;
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        r->x.leg[l].cpg = &r->cpg.leg[l];
    }
}

/* One tick at swing time t_s (leg 0 in swing); the offset of leg 0 after it. */
static swing_offset_t step(rig_t *r, double t_s)
{
    r->x.leg[0].swing_t_s = t_s;
    stepdown_swing.tick(&r->s, &r->c, &r->x, 0.001);
    swing_offset_t o = {{0, 0}, {0, 0}};
    stepdown_swing.offset(&r->s, &r->c, 0, &r->x, &o);
    return o;
}

static void test_reach_down(void **unused)
{
    (void)unused;
    rig_t r;
    rig_init(&r, 1);
    double t = 0.0;
    for (; t < 0.3; t += 0.001) {
        swing_offset_t o = step(&r, t);
        assert_true(o.p_m[1] == 0.0 && o.v_m_s[1] == 0.0); /* a normal swing: nothing */
    }
    swing_offset_t o = {{0, 0}, {0, 0}};
    for (int k = 0; k < 100; k++, t += 0.001) {
        o = step(&r, t);
    }
    /* 100 ms past the nominal end at 0.3 m/s: 3 cm down, still reaching */
    assert_true(fabs(o.p_m[1] + 0.03) < 1.5e-3);
    assert_true(o.v_m_s[1] == -r.c.rate_m_s);
    for (int k = 0; k < 1000; k++, t += 0.001) {
        o = step(&r, t);
    }
    assert_true(o.p_m[1] == -r.c.reach_m && o.v_m_s[1] == 0.0); /* the leg's reach */
}

static void test_touchdown_holds_and_restarts(void **unused)
{
    (void)unused;
    rig_t r;
    rig_init(&r, 1);
    double t = 0.3;
    swing_offset_t o = step(&r, t);
    for (int k = 0; k < 50; k++) {
        o = step(&r, t += 0.001);
    }
    stepdown_swing.td_felt(&r.s, &r.c, 0, &r.x);
    double held = o.p_m[1];
    for (int k = 0; k < 50; k++) {
        o = step(&r, t += 0.001);
    }
    assert_true(o.p_m[1] == held && held < -0.01 && o.v_m_s[1] == 0.0);
    stepdown_swing.touchdown(&r.s, &r.c, 0, &r.x);
    stepdown_swing.liftoff(&r.s, &r.c, 0, &r.x);
    o = step(&r, 0.0);
    assert_true(o.p_m[1] == 0.0);
}

static void test_disabled_does_nothing(void **unused)
{
    (void)unused;
    rig_t r;
    rig_init(&r, 0);
    swing_offset_t o = {{0, 0}, {0, 0}};
    for (double t = 0.0; t < 1.0; t += 0.001) {
        o = step(&r, t);
    }
    assert_true(o.p_m[1] == 0.0 && o.v_m_s[1] == 0.0);
    char err[96];
    r.c.reach_m = 0.5;
    assert_true(stepdown_check_config(&r.c, err, sizeof err) != 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reach_down),
        cmocka_unit_test(test_touchdown_holds_and_restarts),
        cmocka_unit_test(test_disabled_does_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
