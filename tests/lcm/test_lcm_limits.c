/* The project's messages against the patched liblcm's receive cap (tools/lcm/README.md): every
 * type, on its channel, fits one LC02 datagram, and far below LCM_RECV_MAX_MESSAGE_SIZE (128 KiB,
 * tools/lcm/patches/0001) -- a type that outgrows this budget must revisit that cap. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hyq_bus_stats_t.h"
#include "hyq_ctl_status_t.h"
#include "hyq_event_t.h"
#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "hyq_sim_truth_t.h"
#include "lcm_types/hyq_channels.h"

enum {
    BUDGET_BYTES = 4096,      /* 32x below the cap: the margin the cap was chosen with */
    CAP_BYTES = 128 * 1024,   /* LCM_RECV_MAX_MESSAGE_SIZE of the patched liblcm */
    LC02_MAX_PAYLOAD = 65499, /* liblcm's LCM_SHORT_MESSAGE_MAX_SIZE: channel + NUL + data */
};

static int largest;

static void fits(const char *channel, int size)
{
    int dgram = (int)strlen(channel) + 1 + size;
    if (size <= 0 || size > BUDGET_BYTES || dgram > LC02_MAX_PAYLOAD) {
        fail_msg("%s: %d bytes encoded (budget %d)", channel, size, BUDGET_BYTES);
    }
    if (size > largest) {
        largest = size;
    }
}

#define FITS(CH, T)                                                                                \
    do {                                                                                           \
        T v;                                                                                       \
        memset(&v, 0, sizeof v);                                                                   \
        fits(CH, T##_encoded_size(&v));                                                            \
    } while (0)

static void test_every_type_fits(void **unused)
{
    (void)unused;
    FITS(HYQ_CH_STATE, hyq_robot_state_t);
    FITS(HYQ_CH_CMD, hyq_joint_cmd_t);
    FITS(HYQ_CH_STATUS, hyq_ctl_status_t);
    FITS(HYQ_CH_EVENT, hyq_event_t);
    FITS(HYQ_CH_GAIT_CMD, hyq_gait_cmd_t);
    FITS(HYQ_CH_BUS_STATS, hyq_bus_stats_t);
    FITS(HYQ_CH_SIM_TRUTH, hyq_sim_truth_t);
    /* fixed-size types only (docs/architecture.md): the largest, hyq_bus_stats_t, is 629 bytes */
    assert_true(largest * 32 <= CAP_BYTES);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_every_type_fits)};
    return cmocka_run_group_tests_name("lcm_limits", tests, NULL, NULL);
}
