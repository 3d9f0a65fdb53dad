/* effect_: a joint far from its reference for joint_hold_s without a break, or the trunk under
 * min_height_m for height_hold_s, is a fault; a break restarts the count; inactive or disabled,
 * nothing (and the counts start over); no reference yet, nothing. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/effect.h"

static double q_des[HYQ_N_JOINTS], q[HYQ_N_JOINTS];

/* ticks of 1 ms until a fault (at most max); -1 if none */
static int ticks_to_fault(effect_t *s, const effect_config_t *c, effect_in_t *in, int max,
                          effect_out_t *out)
{
    for (int k = 1; k <= max; k++) {
        effect_step(s, c, in, out, 0.001);
        if (out->fault) {
            return k;
        }
    }
    return -1;
}

static void test_joint(void **st)
{
    (void)st;
    effect_config_t c;
    effect_default_config(&c);
    effect_t s;
    effect_init(&s);
    memset(q_des, 0, sizeof q_des);
    memset(q, 0, sizeof q);
    effect_in_t in = {.q_des_prev_rad = q_des, .q_rad = q, .height_m = 0.55, .active = 1};
    effect_out_t o;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 3000, &o), -1); /* tracking: nothing */
    q[7] = c.joint_err_rad + 0.05;
    int k = ticks_to_fault(&s, &c, &in, 3000, &o);
    assert_true(abs(k - (int)lround(c.joint_hold_s * 1000)) <= 1);
    assert_int_equal(o.joint, 7);
    assert_true(fabs(o.value - (c.joint_err_rad + 0.05)) < 1e-12);
    /* a break of one tick restarts the count */
    effect_init(&s);
    assert_int_equal(ticks_to_fault(&s, &c, &in, 900, &o), -1);
    q[7] = 0.0;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 1, &o), -1);
    q[7] = c.joint_err_rad + 0.05;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 900, &o), -1);
    /* not trotting, no reference, disabled: never, and the count starts over */
    in.active = 0;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 3000, &o), -1);
    assert_true(s.over_s[7] == 0.0);
    in.active = 1;
    in.q_des_prev_rad = NULL;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 3000, &o), -1);
    in.q_des_prev_rad = q_des;
    c.enable = 0;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 3000, &o), -1);
}

static void test_height(void **st)
{
    (void)st;
    effect_config_t c;
    effect_default_config(&c);
    effect_t s;
    effect_init(&s);
    memset(q_des, 0, sizeof q_des);
    memset(q, 0, sizeof q);
    effect_in_t in = {.q_des_prev_rad = q_des, .q_rad = q, .height_m = c.min_height_m, .active = 1};
    effect_out_t o;
    assert_int_equal(ticks_to_fault(&s, &c, &in, 3000, &o), -1); /* at the limit: not low */
    in.height_m = c.min_height_m - 0.01;
    int k = ticks_to_fault(&s, &c, &in, 3000, &o);
    assert_true(abs(k - (int)lround(c.height_hold_s * 1000)) <= 1);
    assert_int_equal(o.joint, -1);
    assert_true(fabs(o.value - in.height_m) < 1e-12);
    effect_init(&s);
    in.height_m = NAN; /* no estimate counts as low, not as fine */
    assert_true(ticks_to_fault(&s, &c, &in, 3000, &o) > 0);
}

static void test_config(void **st)
{
    (void)st;
    effect_config_t c;
    effect_default_config(&c);
    char err[160];
    assert_int_equal(effect_check_config(&c, err, sizeof err), 0);
    c.joint_hold_s = 0.0;
    assert_true(effect_check_config(&c, err, sizeof err) < 0);
    assert_non_null(strstr(err, "effect.joint_hold_s"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_joint),
        cmocka_unit_test(test_height),
        cmocka_unit_test(test_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
