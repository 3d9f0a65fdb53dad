/* LCM types: round trips through the generated C code and a real LCM (memq://), and that
 * truncated or foreign buffers are refused rather than read past their end. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "hyq_gait_cmd_t.h"
#include "hyq_joint_cmd_t.h"
#include "hyq_robot_state_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_msg.h"

static hyq_robot_state_t sample_state(void)
{
    hyq_robot_state_t s;
    memset(&s, 0, sizeof s);
    s.utime = 1234567;
    s.seq = 42;
    for (int i = 0; i < 12; i++) {
        s.q_rad[i] = 0.1 * i - 0.5;
        s.qd_rad_s[i] = -0.25 * i;
        s.tau_nm[i] = 10.0 * i + 0.125;
    }
    s.imu_quat_wxyz[0] = 1.0;
    s.imu_acc_m_s2[2] = 9.81;
    s.joint_fault_mask = 0x5;
    return s;
}

static void test_state_round_trip(void **unused)
{
    (void)unused;
    hyq_robot_state_t in = sample_state(), out;
    uint8_t buf[1024];
    int n = hyq_robot_state_t_encoded_size(&in);
    assert_true(n > 0 && n < (int)sizeof buf);
    assert_int_equal(hyq_robot_state_t_encode(buf, 0, n, &in), n);
    assert_int_equal(hyq_robot_state_t_decode(buf, 0, n, &out), n);
    assert_memory_equal(in.q_rad, out.q_rad, sizeof in.q_rad);
    assert_memory_equal(in.tau_nm, out.tau_nm, sizeof in.tau_nm);
    assert_int_equal(out.seq, 42);
    assert_int_equal(out.joint_fault_mask, 5);
}

static void test_truncated_and_foreign_refused(void **unused)
{
    (void)unused;
    hyq_robot_state_t in = sample_state(), out;
    uint8_t buf[1024];
    int n = hyq_robot_state_t_encode(buf, 0, (int)sizeof buf, &in);
    assert_true(n > 0);
    for (int len = 0; len < n; len += 7) {
        assert_true(hyq_robot_state_t_decode(buf, 0, len, &out) < 0);
    }
    /* A joint command is not a state: the fingerprint differs. */
    hyq_joint_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    int m = hyq_joint_cmd_t_encode(buf, 0, (int)sizeof buf, &cmd);
    assert_true(m > 0);
    assert_true(hyq_robot_state_t_decode(buf, 0, m, &out) < 0);
}

struct rx {
    int count;
    hyq_gait_cmd_t last;
};

static void on_gait(const lcm_recv_buf_t *rbuf, const char *channel, const hyq_gait_cmd_t *msg,
                    void *user)
{
    (void)rbuf;
    (void)channel;
    struct rx *rx = user;
    rx->count++;
    rx->last = *msg;
}

static void test_memq_publish_subscribe(void **unused)
{
    (void)unused;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    struct rx rx = {0};
    hyq_gait_cmd_t_subscription_t *sub =
        hyq_gait_cmd_t_subscribe(lcm, HYQ_CH_GAIT_CMD, on_gait, &rx);
    assert_non_null(sub);
    hyq_gait_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.action = HYQ_GAIT_CMD_T_ACTION_START;
    cmd.set_mask = HYQ_GAIT_CMD_T_SET_SPEED;
    cmd.speed_m_s = 0.1;
    assert_int_equal(hyq_gait_cmd_t_publish(lcm, HYQ_CH_GAIT_CMD, &cmd), 0);
    assert_int_equal(hyq_gait_cmd_t_publish(lcm, "OTHER_CHANNEL", &cmd), 0);
    while (lcm_handle_timeout(lcm, 0) > 0) {
    }
    assert_int_equal(rx.count, 1);
    assert_int_equal(rx.last.action, HYQ_GAIT_CMD_T_ACTION_START);
    assert_true(rx.last.speed_m_s == 0.1);
    hyq_gait_cmd_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
}

/* hyq_msg: every field of the I/O types survives the trip through its message. */
static void test_msg_state_round_trip(void **unused)
{
    (void)unused;
    hyq_robot_state_t m = sample_state();
    m.imu_gyro_rad_s[2] = -0.5;
    m.imu_quat_wxyz[3] = 0.25;
    hyq_state_t s;
    hyq_msg_to_state(&m, &s);
    assert_int_equal(s.t_us, 1234567);
    assert_int_equal(s.seq, 42);
    assert_memory_equal(s.q_rad, m.q_rad, sizeof s.q_rad);
    assert_memory_equal(s.qd_rad_s, m.qd_rad_s, sizeof s.qd_rad_s);
    assert_memory_equal(s.tau_nm, m.tau_nm, sizeof s.tau_nm);
    assert_true(s.imu_gyro_rad_s[2] == -0.5 && s.imu_quat_wxyz[3] == 0.25);
    assert_true(s.imu_acc_m_s2[2] == 9.81);
    assert_int_equal(s.fault_mask, 5);
    hyq_robot_state_t back;
    hyq_msg_from_state(&s, &back);
    assert_memory_equal(&back, &m, sizeof m);
}

static void test_msg_cmd_round_trip(void **unused)
{
    (void)unused;
    hyq_cmd_t c;
    memset(&c, 0, sizeof c);
    c.seq = 7;
    c.state_seq = 6;
    for (int j = 0; j < HYQ_N_JOINTS; j++) {
        c.mode[j] = (uint8_t)(j % 3);
        c.q_des_rad[j] = 0.1 * j;
        c.qd_des_rad_s[j] = -0.2 * j;
        c.tau_ff_nm[j] = 3.0 * j;
        c.kp_nm_rad[j] = 100.0 + j;
        c.kd_nm_s_rad[j] = 5.0 + j;
    }
    hyq_joint_cmd_t m;
    hyq_msg_from_cmd(&c, 6000, &m);
    assert_int_equal(m.utime, 6000);
    assert_int_equal(m.seq, 7);
    assert_int_equal(m.state_seq, 6);
    assert_int_equal(m.mode[5], 2);
    assert_true(m.kd_nm_s_rad[11] == 16.0);
    hyq_cmd_t back;
    hyq_msg_to_cmd(&m, &back);
    assert_memory_equal(&back, &c, sizeof c);
    /* A negative mode from the wire stays out of range for the receiver's check. */
    m.mode[0] = -1;
    hyq_msg_to_cmd(&m, &back);
    assert_true(back.mode[0] > HYQ_MODE_PD);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_state_round_trip),
        cmocka_unit_test(test_truncated_and_foreign_refused),
        cmocka_unit_test(test_memq_publish_subscribe),
        cmocka_unit_test(test_msg_state_round_trip),
        cmocka_unit_test(test_msg_cmd_round_trip),
    };
    return cmocka_run_group_tests_name("lcm_types", tests, NULL, NULL);
}
