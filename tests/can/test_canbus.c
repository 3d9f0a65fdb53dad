/* Codec tests: round trips, ranges and saturation, refused and malformed frames, the bus
 * budget computed from the encoders' frame lengths, the bit-exact frame length and the
 * candump log parser. Intrusive (includes the .c, libcanard style) to reach the CRC. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hal/canbus/canbus.c"

static void test_bus_of_joint(void **s)
{
    (void)s;
    for (int j = 0; j < 12; j++) {
        assert_int_equal(canbus_bus_of_joint(j, 4), j / 3); /* one leg per bus */
        assert_int_equal(canbus_bus_of_joint(j, 1), 0);
        assert_int_equal(canbus_bus_of_joint(j, 2), j < 6 ? 0 : 1);
        assert_in_range(canbus_bus_of_joint(j, 8), 0, 7);
    }
    assert_int_equal(canbus_bus_of_joint(11, 8), 7);
    assert_int_equal(canbus_bus_of_joint(0, 0), -1);
    assert_int_equal(canbus_bus_of_joint(0, 9), -1);
    assert_int_equal(canbus_bus_of_joint(12, 4), -1);
    assert_int_equal(canbus_bus_of_joint(-1, 4), -1);
}

static void test_cmd_round_trip(void **s)
{
    (void)s;
    const double taus[] = {0.0, 12.345, -12.345, 149.99, -150.0, 0.004, -0.006};
    for (size_t i = 0; i < sizeof taus / sizeof taus[0]; i++) {
        for (uint8_t node = 1; node <= 12; node++) {
            canbus_cmd_t c = {
                .mode = CANBUS_MODE_TORQUE, .seq6 = (uint8_t)(node * 5), .tau_ff_nm = taus[i]};
            canbus_frame_t f;
            assert_int_equal(canbus_encode_cmd(node, &c, &f), 0);
            assert_int_equal(f.id, 0x200u + node);
            assert_int_equal(f.len, 3);
            canbus_msg_t m;
            assert_int_equal(canbus_decode(&f, &m), 0);
            assert_int_equal(m.kind, CANBUS_MSG_CMD);
            assert_int_equal(m.node, node);
            assert_int_equal(m.u.cmd.mode, CANBUS_MODE_TORQUE);
            assert_int_equal(m.u.cmd.seq6, (node * 5) & 0x3f);
            assert_true(fabs(m.u.cmd.tau_ff_nm - taus[i]) <= 0.005 + 1e-12);
        }
    }
    /* seq6 is the SYNC counter mod 64 */
    canbus_cmd_t c = {.mode = CANBUS_MODE_TORQUE, .seq6 = 64 + 7, .tau_ff_nm = 1.0};
    canbus_frame_t f;
    canbus_msg_t m;
    assert_int_equal(canbus_encode_cmd(3, &c, &f), 0);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.u.cmd.seq6, 7);
    /* little-endian int16 at bytes 1-2: -1.00 N*m = -100 = 0xff9c */
    c.tau_ff_nm = -1.0;
    c.seq6 = 1;
    canbus_encode_cmd(3, &c, &f);
    assert_int_equal(f.data[0], 0x05); /* mode 1 | seq 1 << 2 */
    assert_int_equal(f.data[1], 0x9c);
    assert_int_equal(f.data[2], 0xff);
}

static void test_cmd_saturation_and_refusal(void **s)
{
    (void)s;
    canbus_frame_t f;
    canbus_msg_t m;
    canbus_cmd_t c = {.mode = CANBUS_MODE_TORQUE, .seq6 = 0, .tau_ff_nm = 200.0};
    assert_int_equal(canbus_encode_cmd(1, &c, &f), CANBUS_SATURATED);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(m.u.cmd.tau_ff_nm == 150.0);
    c.tau_ff_nm = -1e300;
    assert_int_equal(canbus_encode_cmd(1, &c, &f), CANBUS_SATURATED);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(m.u.cmd.tau_ff_nm == -150.0);
    /* NaN and infinities never reach a valve: refused, the frame is left untouched */
    const double bad[] = {NAN, -NAN, INFINITY, -INFINITY};
    for (size_t i = 0; i < 4; i++) {
        memset(&f, 0xa5, sizeof f);
        c.tau_ff_nm = bad[i];
        assert_int_equal(canbus_encode_cmd(1, &c, &f), -EDOM);
        assert_int_equal(f.id, 0xa5a5a5a5u);
    }
    c.tau_ff_nm = 1.0;
    c.mode = 2; /* PD is closed in the HAL, not on the bus */
    assert_int_equal(canbus_encode_cmd(1, &c, &f), -EINVAL);
    c.mode = CANBUS_MODE_TORQUE;
    assert_int_equal(canbus_encode_cmd(0, &c, &f), -EINVAL);
    assert_int_equal(canbus_encode_cmd(13, &c, &f), -EINVAL);
    /* a SAFE command carries no torque, whatever the field says */
    c.mode = CANBUS_MODE_SAFE;
    c.tau_ff_nm = 99.0;
    assert_int_equal(canbus_encode_cmd(1, &c, &f), 0);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(m.u.cmd.tau_ff_nm == 0.0);
    assert_int_equal(m.u.cmd.mode, CANBUS_MODE_SAFE);
}

static void test_state_round_trip_and_saturation(void **s)
{
    (void)s;
    canbus_state_t st = {.q_rad = -2.4435,
                         .qd_rad_s = 11.9996,
                         .tau_nm = -149.995,
                         .status = CANBUS_NODE_OPERATIONAL | CANBUS_ST_ACTIVE,
                         .seq = 201};
    canbus_frame_t f;
    canbus_msg_t m;
    assert_int_equal(canbus_encode_state(12, &st, &f), 0);
    assert_int_equal(f.id, 0x18cu);
    assert_int_equal(f.len, 8);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_STATE);
    assert_true(fabs(m.u.state.q_rad - st.q_rad) <= 0.5e-4 + 1e-12);
    assert_true(fabs(m.u.state.qd_rad_s - st.qd_rad_s) <= 0.5e-3 + 1e-12);
    assert_true(fabs(m.u.state.tau_nm - st.tau_nm) <= 0.5e-2 + 1e-12);
    assert_int_equal(m.u.state.status, st.status);
    assert_int_equal(m.u.state.seq, 201);
    /* beyond the int16 range: clamped to +-32767 LSB, never to the reserved -32768 */
    st.q_rad = 4.0;
    st.qd_rad_s = -100.0;
    assert_int_equal(canbus_encode_state(1, &st, &f), CANBUS_SATURATED);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(fabs(m.u.state.q_rad - 3.2767) < 1e-9);
    assert_true(fabs(m.u.state.qd_rad_s + 32.767) < 1e-9);
    st.q_rad = NAN;
    assert_int_equal(canbus_encode_state(1, &st, &f), -EDOM);
    st.q_rad = 0.0;
    st.status = CANBUS_ST_RESERVED;
    assert_int_equal(canbus_encode_state(1, &st, &f), -EINVAL);
}

static void test_other_frames(void **s)
{
    (void)s;
    canbus_frame_t f;
    canbus_msg_t m;
    assert_int_equal(canbus_encode_sync(250, &f), 0);
    assert_int_equal(f.id, 0x080u);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_SYNC);
    assert_int_equal(m.u.sync_counter, 250);
    assert_int_equal(canbus_encode_nmt(CANBUS_NMT_START, 0, &f), 0);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_NMT);
    assert_int_equal(m.node, 0);
    assert_int_equal(m.u.nmt.cmd, CANBUS_NMT_START);
    assert_int_equal(canbus_encode_nmt(0x02, 0, &f), -EINVAL);
    assert_int_equal(canbus_encode_hb(7, CANBUS_NODE_FAULT, &f), 0);
    assert_int_equal(f.id, 0x707u);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_HB);
    assert_int_equal(m.u.hb_state, CANBUS_NODE_FAULT);
    canbus_emcy_t e = {.code = CANBUS_EMCY_CMD_TIMEOUT,
                       .err_reg = CANBUS_ST_WATCHDOG,
                       .node_state = CANBUS_NODE_FAULT,
                       .detail = 0x01020304};
    assert_int_equal(canbus_encode_emcy(2, &e, &f), 0);
    assert_int_equal(f.id, 0x082u);
    assert_int_equal(f.data[0], 0x50);
    assert_int_equal(f.data[1], 0x82);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_EMCY);
    assert_int_equal(m.u.emcy.code, 0x8250);
    assert_int_equal(m.u.emcy.detail, 0x01020304u);
}

static void test_imu_frames(void **s)
{
    (void)s;
    canbus_frame_t f;
    canbus_msg_t m;
    /* 0.3 rad about x, given with w < 0 and not unit: normalised, sign flipped to w >= 0 */
    double q[4] = {-2.0 * cos(0.15), -2.0 * sin(0.15), 0.0, 0.0};
    assert_int_equal(canbus_encode_imu_quat(q, CANBUS_NODE_OPERATIONAL, 77, &f), 0);
    assert_int_equal(f.id, 0x18du);
    assert_int_equal(f.len, 8);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_IMU_QUAT);
    assert_int_equal(m.node, CANBUS_IMU_NODE);
    assert_int_equal(m.u.imu.seq, 77);
    assert_true(fabs(m.u.imu.v[0] - cos(0.15)) < 1e-4);
    assert_true(fabs(m.u.imu.v[1] - sin(0.15)) < 0.5 / 32768.0 + 1e-12);
    assert_true(fabs(2.0 * atan2(m.u.imu.v[1], m.u.imu.v[0]) - 0.3) < 1e-4);
    /* 180 deg about a diagonal: w = 0, rounding must not leave x^2 + y^2 + z^2 > 1 */
    double half[4] = {0.0, 1.0 / sqrt(3.0), 1.0 / sqrt(3.0), 1.0 / sqrt(3.0)};
    assert_int_equal(canbus_encode_imu_quat(half, 2, 0, &f), 0);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(m.u.imu.v[0] >= 0.0 && m.u.imu.v[0] < 0.01);
    double bad[4] = {1.0, NAN, 0.0, 0.0}, zero[4] = {0.0, 0.0, 0.0, 0.0};
    assert_int_equal(canbus_encode_imu_quat(bad, 2, 0, &f), -EDOM);
    assert_int_equal(canbus_encode_imu_quat(zero, 2, 0, &f), -EDOM);
    assert_int_equal(canbus_encode_imu_quat(q, 0x80, 0, &f), -EINVAL);
    const double acc[3] = {0.5, -1.25, 9.81}, gyro[3] = {40.0, -0.001, 0.0123};
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_IMU_ACC, acc, 9, &f), 0);
    assert_int_equal(f.id, 0x38du);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_IMU_ACC);
    assert_true(fabs(m.u.imu.v[2] - 9.81) < 0.005 + 1e-12 && fabs(m.u.imu.v[1] + 1.25) < 1e-9);
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_IMU_GYRO, gyro, 9, &f), CANBUS_SATURATED);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_true(fabs(m.u.imu.v[0] - 32.767) < 1e-9);
    assert_true(fabs(m.u.imu.v[2] - 0.012) < 0.0005 + 1e-12);
    const double nan3[3] = {0.0, INFINITY, 0.0};
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_IMU_GYRO, nan3, 9, &f), -EDOM);
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_STATE, acc, 9, &f), -EINVAL);
    /* the IMU board has NMT, heartbeat and EMCY like a joint board */
    assert_int_equal(canbus_encode_hb(CANBUS_IMU_NODE, CANBUS_NODE_PREOP, &f), 0);
    assert_int_equal(canbus_decode(&f, &m), 0);
    assert_int_equal(m.kind, CANBUS_MSG_HB);
    assert_int_equal(canbus_encode_nmt(CANBUS_NMT_START, CANBUS_IMU_NODE, &f), 0);
    canbus_cmd_t c = {.mode = CANBUS_MODE_TORQUE, .seq6 = 0, .tau_ff_nm = 1.0};
    assert_int_equal(canbus_encode_cmd(CANBUS_IMU_NODE, &c, &f), -EINVAL);
}

static int decode_raw(uint32_t id, uint8_t flags, uint8_t len, const char *hex)
{
    canbus_frame_t f = {.id = id, .len = len, .flags = flags, .data = {0}};
    for (int i = 0; hex[2 * i] && i < 8; i++) {
        f.data[i] = (uint8_t)(hexval(hex[2 * i]) * 16 + hexval(hex[2 * i + 1]));
    }
    canbus_msg_t m;
    return canbus_decode(&f, &m);
}

static void test_malformed_counted(void **s)
{
    (void)s;
    canbus_counters_t c = {0, 0, 0, 0};
    struct {
        uint32_t id;
        uint8_t flags, len;
        const char *hex;
        int rc;
    } cases[] = {
        {0x181, 0, 8, "0000000000000102", 0},
        {0x181, 0, 7, "00000000000001", -EMSGSIZE}, /* state, short */
        {0x201, 0, 4, "01000000", -EMSGSIZE},       /* command, long */
        {0x080, 0, 0, "", -EMSGSIZE},               /* SYNC without counter */
        {0x000, 0, 1, "01", -EMSGSIZE},             /* NMT without node */
        {0x701, 0, 2, "0200", -EMSGSIZE},
        {0x081, 0, 4, "50820802", -EMSGSIZE},
        {0x18e, 0, 8, "0000000000000000", -ENOENT},   /* node 14 */
        {0x20d, 0, 3, "010000", -ENOENT},             /* a command to the IMU board */
        {0x281, 0, 7, "00000000000000", -ENOENT},     /* gyro id of a joint board */
        {0x28d, 0, 8, "0000000000000000", -EMSGSIZE}, /* IMU gyro, long */
        {0x18d, 0, 8, "0080000000000000", -ERANGE},   /* IMU quat x raw -32768 */
        {0x18d, 0, 8, "ff7fff7f00000000", -ERANGE},   /* x^2 + y^2 > 1 */
        {0x18d, 0, 8, "0000000000008000", -ERANGE},   /* IMU status reserved bits */
        {0x38d, 0, 7, "00000000000000", 0},           /* IMU acc, zeros */
        {0x200, 0, 3, "010000", -ENOENT},             /* node 0 */
        {0x301, 0, 8, "0000000000000000", -ENOENT},   /* unused function code */
        {0x7ff, 0, 8, "0000000000000000", -ENOENT},
        {0x181, CANBUS_F_EXT, 8, "0000000000000000", -EINVAL}, /* 29-bit id */
        {0x181, CANBUS_F_RTR, 8, "0000000000000000", -EINVAL}, /* remote request */
        {0x181, 0, 8, "0080000000000000", -ERANGE},            /* q raw -32768 reserved */
        {0x181, 0, 8, "0000000000800000", -ERANGE},            /* tau raw -32768 */
        {0x181, 0, 8, "0000000000008000", -ERANGE},            /* reserved status bit */
        {0x201, 0, 3, "020000", -ERANGE},                      /* mode 2 */
        {0x201, 0, 3, "039813", -ERANGE},                      /* mode 3 */
        {0x201, 0, 3, "01993a", -ERANGE},                      /* tau 15001 raw: > 150 N*m */
        {0x201, 0, 3, "000100", -ERANGE},                      /* SAFE with a torque */
        {0x201, 0, 3, "01983a", 0},                            /* tau 15000 raw: the limit */
        {0x701, 0, 1, "04", -ERANGE},                          /* heartbeat state 4 */
        {0x000, 0, 2, "0200", -ERANGE},                        /* NMT stop: not in this protocol */
        {0x000, 0, 2, "010e", -ERANGE},                        /* NMT to node 14 */
        {0x081, 0, 8, "5082080400000000", -ERANGE},            /* EMCY node state 4 */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int rc = decode_raw(cases[i].id, cases[i].flags, cases[i].len, cases[i].hex);
        if (rc != cases[i].rc) {
            fail_msg("case %zu (id 0x%x): rc %d, want %d", i, cases[i].id, rc, cases[i].rc);
        }
        canbus_count(&c, rc);
    }
    assert_int_equal(c.ok, 3);
    assert_int_equal(c.bad_len, 7);
    assert_int_equal(c.unknown_id, 8);
    assert_int_equal(c.bad_value, 14);
}

static void test_frame_bits(void **s)
{
    (void)s;
    /* the formula of docs/can-bus.md: 8n + 47 + floor((34 + 8n - 1) / 4) */
    assert_int_equal(canbus_frame_bits_worst(0), 55);
    assert_int_equal(canbus_frame_bits_worst(1), 65);
    assert_int_equal(canbus_frame_bits_worst(3), 85);
    assert_int_equal(canbus_frame_bits_worst(8), 135);
    /* CRC-15/CAN check value of "123456789" */
    bitstream_t b = {.crc = 0, .last_bit = -1, .run = 0, .stuffed = 0};
    const char *check = "123456789";
    for (int i = 0; check[i]; i++) {
        bs_put(&b, (uint8_t)check[i], 8, true);
    }
    assert_int_equal(b.crc, 0x059e);
    /* stuffing: 11 zero bits after SOF: 12 equal bits = 2 stuff bits (5, then 4+1 more) */
    bitstream_t z = {.crc = 0, .last_bit = -1, .run = 0, .stuffed = 0};
    bs_put(&z, 0, 12, false);
    assert_int_equal(z.stuffed, 2);
    bitstream_t alt = {.crc = 0, .last_bit = -1, .run = 0, .stuffed = 0};
    bs_put(&alt, 0x5555, 16, false);
    assert_int_equal(alt.stuffed, 0);
    /* every frame lies between the unstuffed and the worst-case length */
    uint32_t x = 12345;
    for (int i = 0; i < 20000; i++) {
        canbus_frame_t f = {.id = 0, .len = 0, .flags = 0, .data = {0}};
        x = x * 1103515245u + 12345u;
        f.id = (x >> 8) & 0x7ffu;
        f.len = (uint8_t)((x >> 20) % 9u);
        for (int k = 0; k < 8; k++) {
            x = x * 1103515245u + 12345u;
            f.data[k] = (i % 3 == 0) ? 0 : (uint8_t)(x >> 16); /* zeros stuff the most */
        }
        uint32_t bits = canbus_frame_bits_exact(&f);
        assert_in_range(bits, 8u * f.len + 47u, canbus_frame_bits_worst(f.len));
    }
}

/* Worst-case load of one bus per cycle from the frames the encoders really produce. */
static double bus_load_pct(int n_buses, int bus, double period_s, double hb_period_s,
                           double bitrate)
{
    canbus_frame_t f;
    double bits = 0.0;
    canbus_encode_sync(0, &f);
    bits += canbus_frame_bits_worst(f.len);
    for (int j = 0; j < CANBUS_N_NODES; j++) {
        if (canbus_bus_of_joint(j, n_buses) != bus) {
            continue;
        }
        uint8_t node = (uint8_t)canbus_node_of_joint(j);
        canbus_state_t st = {.q_rad = 1, .qd_rad_s = 1, .tau_nm = 1, .status = 2, .seq = 0};
        canbus_cmd_t c = {.mode = CANBUS_MODE_TORQUE, .seq6 = 0, .tau_ff_nm = 1};
        assert_true(canbus_encode_state(node, &st, &f) >= 0);
        bits += canbus_frame_bits_worst(f.len);
        assert_true(canbus_encode_cmd(node, &c, &f) >= 0);
        bits += canbus_frame_bits_worst(f.len);
        assert_true(canbus_encode_hb(node, CANBUS_NODE_OPERATIONAL, &f) >= 0);
        bits += canbus_frame_bits_worst(f.len) * period_s / hb_period_s;
    }
    return 100.0 * bits / (bitrate * period_s);
}

static void test_bus_budget(void **s)
{
    (void)s;
    /* 4 classic buses at 1 Mbit/s, 1 kHz: SYNC 65 + 3 x (state 135 + command 85) = 725 bits,
     * heartbeats (10 Hz) add 1.95: 72.7 % per bus, under the 80 % ceiling. */
    for (int b = 0; b < 4; b++) {
        double load = bus_load_pct(4, b, 1e-3, 0.1, 1e6);
        assert_true(fabs(load - 72.695) < 1e-9);
        assert_true(load <= 80.0);
    }
    /* the IMU board alone on its bus: SYNC 65 + quat 135 + gyro 125 + acc 125 + hb 0.65 */
    canbus_frame_t f;
    double q1[4] = {1, 0, 0, 0}, v3[3] = {0, 0, 0};
    double imu_bits = canbus_frame_bits_worst(CANBUS_LEN_SYNC) + 65.0 * 1e-3 / 0.1;
    assert_int_equal(canbus_encode_imu_quat(q1, 2, 0, &f), 0);
    imu_bits += canbus_frame_bits_worst(f.len);
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_IMU_GYRO, v3, 0, &f), 0);
    imu_bits += canbus_frame_bits_worst(f.len);
    assert_int_equal(canbus_encode_imu_vec(CANBUS_MSG_IMU_ACC, v3, 0, &f), 0);
    imu_bits += canbus_frame_bits_worst(f.len);
    assert_true(fabs(imu_bits - 450.65) < 1e-9); /* 45.1 % of 1 Mbit/s */
    /* ... and on a leg bus it would not fit: 72.7 + 38.5 > 80 */
    assert_true(bus_load_pct(4, 0, 1e-3, 0.1, 1e6) + (imu_bits - 65.0) / 10.0 > 80.0);
    /* why not fewer: one bus would need 270 %, two 136 % */
    assert_true(bus_load_pct(1, 0, 1e-3, 0.1, 1e6) > 250.0);
    assert_true(bus_load_pct(2, 0, 1e-3, 0.1, 1e6) > 100.0);
}

static void test_log_line(void **s)
{
    (void)s;
    canbus_frame_t f;
    char ifn[16];
    double t;
    assert_int_equal(canbus_parse_log_line("(1700000000.123456) vcan0 181#0102030405060708\n", &f,
                                           ifn, sizeof ifn, &t),
                     0);
    assert_string_equal(ifn, "vcan0");
    assert_int_equal(f.id, 0x181);
    assert_int_equal(f.len, 8);
    assert_int_equal(f.data[7], 8);
    assert_true(fabs(t - 1700000000.123456) < 1e-5);
    assert_int_equal(canbus_parse_log_line("(0.000001) can1 080#", &f, ifn, sizeof ifn, &t), 0);
    assert_int_equal(f.len, 0);
    assert_int_equal(canbus_parse_log_line("(1.5) can1 12345678#11", &f, ifn, sizeof ifn, &t), 0);
    assert_int_equal(f.flags, CANBUS_F_EXT);
    assert_int_equal(
        canbus_parse_log_line("(1.5) can1 20000040#0000000000000000", &f, ifn, sizeof ifn, &t), 0);
    assert_true(f.flags & CANBUS_F_ERR);
    assert_int_equal(f.id, 0x40);
    assert_int_equal(canbus_parse_log_line("(1.5) can1 123#R", &f, ifn, sizeof ifn, &t), 0);
    assert_true(f.flags & CANBUS_F_RTR);
    const char *bad[] = {"",
                         "(1.5)",
                         "(1.5) can0",
                         "(1.5) can0 12#00",
                         "(1.5) can0 123#0",
                         "(1.5) can0 123##0112",
                         "(nan) can0 123#00",
                         "(1.5) can0 123#001122334455667788",
                         "(1.5) averyveryverylongifname 123#00",
                         "1.5 can0 123#00",
                         "(1.5) can0 123#00zz"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        if (canbus_parse_log_line(bad[i], &f, ifn, sizeof ifn, &t) != -EINVAL) {
            fail_msg("accepted \"%s\"", bad[i]);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bus_of_joint),
        cmocka_unit_test(test_cmd_round_trip),
        cmocka_unit_test(test_cmd_saturation_and_refusal),
        cmocka_unit_test(test_state_round_trip_and_saturation),
        cmocka_unit_test(test_other_frames),
        cmocka_unit_test(test_imu_frames),
        cmocka_unit_test(test_malformed_counted),
        cmocka_unit_test(test_frame_bits),
        cmocka_unit_test(test_bus_budget),
        cmocka_unit_test(test_log_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
