/* event_grade: the definitions of docs/grading.md on made-up truth and status streams. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "hyq_event_t.h"
#include "sim_rig/event_grade.h"

#define DEG (3.14159265358979 / 180.0)

/* One 1 ms tick of leg 0: the controller's status, then the truth. */
typedef struct {
    int swing, reflex;
    double alpha_deg;
    int foot, face, wall;
    double z_m, f_n;
} sample_t;

static void feed(evg_t *e, int64_t t_us, sample_t s)
{
    int8_t sw[HYQ_N_LEGS] = {(int8_t)s.swing}, rfx[HYQ_N_LEGS] = {(int8_t)s.reflex};
    double a[HYQ_N_LEGS] = {s.alpha_deg * DEG, 0.0, 0.0, 0.0};
    evg_status(e, t_us, sw, a, rfx);
    int8_t foot[HYQ_N_LEGS] = {(int8_t)s.foot}, face[HYQ_N_LEGS] = {(int8_t)s.face};
    int8_t wall[HYQ_N_LEGS] = {(int8_t)s.wall};
    double z[HYQ_N_LEGS] = {s.z_m, 0.02, 0.02, 0.02}, f[HYQ_N_LEGS] = {s.f_n, 0.0, 0.0, 0.0};
    evg_truth(e, t_us, foot, face, wall, z, f);
}

/* A front foot that stood on the ground against the face (100 ms), then swings and slides up
 * it 1 mm per ms up to top_m, pressed at 80 N. trigger_ms >= 0: a reflex starts then. */
static evg_t slide_run(int trigger_ms, double top_m)
{
    static evg_t e;
    evg_init(&e);
    int64_t t = 0;
    for (int k = 0; k < 100; k++, t += 1000) { /* stance on the ground, then against the face */
        feed(&e, t, (sample_t){0, 0, 180.0, 1, k >= 50, k >= 50, 0.02, 300.0});
    }
    for (int k = 0; k < 150; k++, t += 1000) { /* swing: alpha 180 -> 105 deg */
        double z = 0.0205 + 0.001 * k;         /* off the 2 cm boundary */
        z = z > top_m ? top_m : z;
        if (k == trigger_ms) {
            evg_event(&e, t, HYQ_EVENT_T_KIND_REFLEX_START, 0);
        }
        feed(&e, t,
             (sample_t){1, trigger_ms >= 0 && k >= trigger_ms, 180.0 - 0.5 * k, 1, 1, 1, z, 80.0});
    }
    evg_finish(&e);
    return e;
}

static void test_slide_is_an_impact(void **unused)
{
    (void)unused;
    evg_t e = slide_run(-1, 0.2);
    assert_int_equal(e.impacts, 1);
    assert_int_equal(e.impacts_missed, 1);
    assert_int_equal(e.slides, 1);
    assert_int_equal(e.impact[0].t_us, (100 + 20) * 1000); /* 2 cm above where it stood */
    e = slide_run(30, 0.2); /* answered: the reflex starts 9 ms after */
    assert_int_equal(e.impacts, 1);
    assert_int_equal(e.impacts_missed, 0);
    assert_int_equal(e.triggers_true, 1);
    e = slide_run(5, 0.2); /* fired low on the face, running when it is 2 cm up: answered */
    assert_int_equal(e.impacts_missed, 0);
}

/* A foot against the face that never rises 2 cm is no impact. */
static void test_low_slide_is_none(void **unused)
{
    (void)unused;
    evg_t e = slide_run(-1, 0.035);
    assert_int_equal(e.impacts, 0);
    assert_int_equal(e.slides, 0);
}

/* A free swinging foot that meets the face 3 cm up: an impact at its onset; a trigger there is
 * true, one 100 ms after the contact is false. */
static void test_onset_impact_and_triggers(void **unused)
{
    (void)unused;
    static evg_t e;
    evg_init(&e);
    int64_t t = 0;
    for (int k = 0; k < 50; k++, t += 1000) {
        feed(&e, t, (sample_t){0, 0, 180.0, 1, 0, 0, 0.02, 300.0});
    }
    for (int k = 0; k < 200; k++, t += 1000) {
        int on = k >= 40 && k < 60;
        if (k == 42 || k == 160) {
            evg_event(&e, t, HYQ_EVENT_T_KIND_REFLEX_START, 0);
        }
        feed(&e, t,
             (sample_t){1, k >= 42 && k < 100, 180.0 - 0.4 * k, on, on, on, 0.02 + 0.001 * k,
                        on ? 80.0 : 0.0});
    }
    evg_finish(&e);
    assert_int_equal(e.impacts, 1);
    assert_int_equal(e.slides, 0);
    assert_int_equal(e.impacts_missed, 0);
    assert_int_equal(e.impact[0].t_us, 90 * 1000);
    assert_int_equal(e.triggers_true, 1);
    assert_int_equal(e.triggers_false, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slide_is_an_impact),
        cmocka_unit_test(test_low_slide_is_none),
        cmocka_unit_test(test_onset_impact_and_triggers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
