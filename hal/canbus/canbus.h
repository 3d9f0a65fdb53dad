/* The HyQ joint bus codec: pure encode/decode of every frame on the valve-board buses.
 *
 * Shared by the SocketCAN HAL backend (hal/socketcan/), the valve-board emulator
 * (sim_rig/valve_emu/valve_emu.h) and the bus monitor (tools/can/). No I/O, no allocation, no
 * globals: a frame in, a message out (or the reverse). The protocol is documented in
 * docs/can-bus.md and described for other tools in hal/canbus/hyq.dbc; the two and this file
 * must agree (tests/can/ checks the DBC against this codec on recorded traffic).
 *
 * Topology: one node per joint, node id = joint + 1 (1..12); joint j is on bus
 * floor(j * n_buses / 12), so 4 classic 1 Mbit/s buses carry one leg each. Ids (11 bit,
 * CANopen-like: function code + node id, lower id wins arbitration):
 *   0x000        NMT      controller -> nodes  len 2  [cmd][node, 0 = all]
 *   0x080        SYNC     controller -> nodes  len 1  [counter]
 *   0x080 + node EMCY     node -> controller   len 8  [code u16][err reg][node state][detail u32]
 *   0x180 + node STATE    node -> controller   len 8  [q i16][qd i16][tau i16][status][seq]
 *   0x200 + node CMD      controller -> node   len 3  [mode:2 | seq6:6][tau_ff i16]
 *   0x700 + node HEARTBEAT node -> controller  len 1  [node state]
 * Optional IMU board, node 13 (CANBUS_IMU_NODE), alone on its own bus (it answers SYNC too):
 *   0x18d        IMU_QUAT  len 8  [qx i16][qy i16][qz i16][status][seq]  (w >= 0 implied)
 *   0x28d        IMU_GYRO  len 7  [wx i16][wy i16][wz i16][seq]
 *   0x38d        IMU_ACC   len 7  [ax i16][ay i16][az i16][seq]
 * plus its EMCY 0x08d and heartbeat 0x70d.
 * Multi-byte fields are little-endian (DBC byte order @1). Scaled int16 fields are symmetric:
 * raw -32768 is reserved as "invalid" and refused by the decoder.
 *
 * Return values: 0 on success; encoders return CANBUS_SATURATED (> 0) when a value was
 * clamped to its range; negative errno on refusal:
 *   -EINVAL  bad argument (node id, mode, flags such as RTR/extended/error frame)
 *   -EDOM    NaN or infinity (never encoded: a NaN must not reach a valve)
 *   -ENOENT  unknown id (decoder)
 *   -EMSGSIZE wrong length for the id (decoder)
 *   -ERANGE  a field holds a value the protocol forbids (decoder)
 */
#ifndef CANBUS_H
#define CANBUS_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    CANBUS_N_NODES = 12,  /* one valve board per joint */
    CANBUS_MAX_BUSES = 8, /* hyq_bus_stats_t holds 8 */
    CANBUS_SATURATED = 1,
    CANBUS_IMU_NODE = 13, /* the IMU board: NMT, EMCY, heartbeat like a joint board */
};

/* Function codes (id = base + node id). */
enum {
    CANBUS_ID_NMT = 0x000,
    CANBUS_ID_SYNC = 0x080,
    CANBUS_ID_EMCY = 0x080,
    CANBUS_ID_STATE = 0x180,
    CANBUS_ID_CMD = 0x200,
    CANBUS_ID_HB = 0x700,
    CANBUS_ID_IMU_QUAT = 0x180 + CANBUS_IMU_NODE,
    CANBUS_ID_IMU_GYRO = 0x280 + CANBUS_IMU_NODE,
    CANBUS_ID_IMU_ACC = 0x380 + CANBUS_IMU_NODE,
};

/* Data lengths (the decoder refuses any other). */
enum {
    CANBUS_LEN_NMT = 2,
    CANBUS_LEN_SYNC = 1,
    CANBUS_LEN_EMCY = 8,
    CANBUS_LEN_STATE = 8,
    CANBUS_LEN_CMD = 3,
    CANBUS_LEN_HB = 1,
    CANBUS_LEN_IMU_QUAT = 8,
    CANBUS_LEN_IMU_VEC = 7,
};

/* Resolutions (physical value per LSB). */
#define CANBUS_Q_RAD_LSB    1e-4            /* +-3.2767 rad */
#define CANBUS_QD_RAD_S_LSB 1e-3            /* +-32.767 rad/s */
#define CANBUS_TAU_NM_LSB   1e-2            /* +-327.67 N*m */
#define CANBUS_QUAT_LSB     (1.0 / 32768.0) /* quaternion x, y, z */
#define CANBUS_GYRO_LSB     1e-3            /* +-32.767 rad/s */
#define CANBUS_ACC_LSB      1e-2            /* +-327.67 m/s^2 */
/* A command torque beyond the joint limit is saturated by the encoder, refused by the node. */
#define CANBUS_CMD_TAU_MAX_NM 150.0
enum { CANBUS_RAW_INVALID = -32768, CANBUS_CMD_TAU_RAW_MAX = 15000 };

/* Node states (status bits 0-1, heartbeat byte; the values of hyq_bus_stats_t NODE_*). */
enum canbus_node_state {
    CANBUS_NODE_BOOT = 0,        /* after reset, valve safe; sends its boot-up heartbeat */
    CANBUS_NODE_PREOP = 1,       /* valve safe, sends state on SYNC, ignores commands */
    CANBUS_NODE_OPERATIONAL = 2, /* applies commands; command watchdog armed */
    CANBUS_NODE_FAULT = 3,       /* valve safe; left only by NMT reset */
};

/* NMT commands (byte 0 of the NMT frame, CANopen values). */
enum canbus_nmt_cmd {
    CANBUS_NMT_START = 0x01,       /* PREOP -> OPERATIONAL */
    CANBUS_NMT_ENTER_PREOP = 0x80, /* OPERATIONAL -> PREOP (valve safe) */
    CANBUS_NMT_RESET = 0x81,       /* any -> BOOT -> PREOP, clears faults */
};

/* Command modes (bits 0-1 of command byte 0): the values of enum hyq_joint_mode that the bus
 * carries. PD is closed by the HAL backend, not on the bus (see docs/can-bus.md, budget). */
enum canbus_mode {
    CANBUS_MODE_SAFE = 0,
    CANBUS_MODE_TORQUE = 1,
};

/* State frame status byte (byte 6). */
enum {
    CANBUS_ST_NODE_MASK = 0x03,   /* enum canbus_node_state */
    CANBUS_ST_ACTIVE = 0x04,      /* the valve applies the commanded torque */
    CANBUS_ST_WATCHDOG = 0x08,    /* command watchdog tripped (latched until reset) */
    CANBUS_ST_SENSOR = 0x10,      /* a sensor reading is invalid (value sent as 0) */
    CANBUS_ST_SUPPLY = 0x20,      /* hydraulic supply pressure low */
    CANBUS_ST_CMD_REFUSED = 0x40, /* the last command frame was refused */
    CANBUS_ST_RESERVED = 0x80,    /* must be 0 */
};

/* Emergency codes (CiA 301 classes). */
enum canbus_emcy_code {
    CANBUS_EMCY_NONE = 0x0000,        /* error reset */
    CANBUS_EMCY_SENSOR = 0x5000,      /* device hardware: sensor */
    CANBUS_EMCY_SUPPLY = 0x5100,      /* supply (hydraulic pressure) */
    CANBUS_EMCY_CMD_TIMEOUT = 0x8250, /* command (RPDO) timeout: valve went safe */
};

/* Frame flags: the decoder refuses all of them. */
enum { CANBUS_F_EXT = 1, CANBUS_F_RTR = 2, CANBUS_F_ERR = 4 };

/* A classic CAN frame, transport-free (can_sock.c converts to struct can_frame). */
typedef struct {
    uint32_t id; /* 11-bit id (29 bit with CANBUS_F_EXT) */
    uint8_t len; /* 0..8 */
    uint8_t flags;
    uint8_t data[8];
} canbus_frame_t;

typedef struct {
    uint8_t mode; /* enum canbus_mode */
    uint8_t seq6; /* SYNC counter (mod 64) of the state sample this command answers */
    double tau_ff_nm;
} canbus_cmd_t;

typedef struct {
    double q_rad;
    double qd_rad_s;
    double tau_nm;
    uint8_t status; /* CANBUS_ST_* with the node state in bits 0-1 */
    uint8_t seq;    /* SYNC counter this sample answers */
} canbus_state_t;

typedef struct {
    uint16_t code;      /* enum canbus_emcy_code */
    uint8_t err_reg;    /* CANBUS_ST_* fault bits at the time */
    uint8_t node_state; /* enum canbus_node_state */
    uint32_t detail;    /* code-specific: CMD_TIMEOUT: ms since the last valid command */
} canbus_emcy_t;

/* IMU sample: QUAT v = w, x, y, z (unit, w >= 0); GYRO rad/s, ACC m/s^2 in v[0..2], trunk
 * frame. status (QUAT only): node state in bits 0-1, CANBUS_ST_SENSOR. */
typedef struct {
    double v[4];
    uint8_t status;
    uint8_t seq;
} canbus_imu_t;

typedef enum {
    CANBUS_MSG_NMT,
    CANBUS_MSG_SYNC,
    CANBUS_MSG_EMCY,
    CANBUS_MSG_STATE,
    CANBUS_MSG_CMD,
    CANBUS_MSG_HB,
    CANBUS_MSG_IMU_QUAT,
    CANBUS_MSG_IMU_GYRO,
    CANBUS_MSG_IMU_ACC,
} canbus_kind_t;

typedef struct {
    canbus_kind_t kind;
    uint8_t node; /* 1..13; 0 for SYNC; NMT: target (0 = all) */
    union {
        struct {
            uint8_t cmd;
        } nmt;
        uint8_t sync_counter;
        canbus_emcy_t emcy;
        canbus_state_t state;
        canbus_cmd_t cmd;
        uint8_t hb_state;
        canbus_imu_t imu;
    } u;
} canbus_msg_t;

/* Non-fatal decoder outcomes, counted by the caller with canbus_count(). */
typedef struct {
    uint64_t ok;
    uint64_t unknown_id; /* -ENOENT, and frames with flags (-EINVAL) */
    uint64_t bad_len;    /* -EMSGSIZE */
    uint64_t bad_value;  /* -ERANGE */
} canbus_counters_t;

/* Joint <-> node <-> bus. node = joint + 1. */
static inline int canbus_node_of_joint(int joint)
{
    return joint + 1;
}
static inline int canbus_joint_of_node(int node)
{
    return node - 1;
}
/* Bus index of a joint for n_buses buses (1..CANBUS_MAX_BUSES); -1 if out of range. */
int canbus_bus_of_joint(int joint, int n_buses);

int canbus_encode_nmt(uint8_t cmd, uint8_t node, canbus_frame_t *f);
int canbus_encode_sync(uint8_t counter, canbus_frame_t *f);
int canbus_encode_emcy(uint8_t node, const canbus_emcy_t *e, canbus_frame_t *f);
/* NaN/inf anywhere: -EDOM, nothing written. Values beyond the int16 range: clamped. */
int canbus_encode_state(uint8_t node, const canbus_state_t *s, canbus_frame_t *f);
/* NaN/inf: -EDOM; mode not SAFE/TORQUE: -EINVAL; |tau_ff| > CANBUS_CMD_TAU_MAX_NM: clamped
 * (CANBUS_SATURATED). A SAFE command carries tau 0 whatever tau_ff_nm says. */
int canbus_encode_cmd(uint8_t node, const canbus_cmd_t *c, canbus_frame_t *f);
int canbus_encode_hb(uint8_t node, uint8_t node_state, canbus_frame_t *f);
/* q_wxyz is normalised and given w >= 0 (q and -q are the same rotation); zero or non-finite:
 * -EDOM. status: node state | CANBUS_ST_SENSOR. */
int canbus_encode_imu_quat(const double q_wxyz[4], uint8_t status, uint8_t seq, canbus_frame_t *f);
/* kind CANBUS_MSG_IMU_GYRO or CANBUS_MSG_IMU_ACC; non-finite: -EDOM; beyond range: clamped. */
int canbus_encode_imu_vec(canbus_kind_t kind, const double v[3], uint8_t seq, canbus_frame_t *f);

/* Any frame -> message. On error *out is unspecified. */
int canbus_decode(const canbus_frame_t *f, canbus_msg_t *out);
/* Adds a decode result (0 or negative errno) to the counters. */
void canbus_count(canbus_counters_t *c, int decode_rc);

/* Bits on the wire of a classic base-format frame with n data bytes under worst-case bit
 * stuffing: 8n + 47 + floor((34 + 8n - 1) / 4). */
uint32_t canbus_frame_bits_worst(uint32_t len);
/* Exact bits on the wire of this frame (stuff bits counted over SOF..CRC, CRC-15 computed);
 * what a bus-load meter on real hardware would see. Base format only (else worst case). */
uint32_t canbus_frame_bits_exact(const canbus_frame_t *f);

/* candump -l log line "(1700000000.123456) can0 123#DEADBEEF" -> frame, interface name
 * (NUL-terminated, at most ifname_size - 1 chars) and timestamp. 0, or -EINVAL if the line is
 * not a classic-CAN log line (FD "##" lines are refused). */
int canbus_parse_log_line(const char *line, canbus_frame_t *f, char *ifname, int ifname_size,
                          double *t_s);

const char *canbus_node_state_name(int node_state);

#ifdef __cplusplus
}
#endif

#endif
