#include "hal/canbus/canbus.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

int canbus_bus_of_joint(int joint, int n_buses)
{
    if (joint < 0 || joint >= CANBUS_N_NODES || n_buses < 1 || n_buses > CANBUS_MAX_BUSES) {
        return -1;
    }
    return joint * n_buses / CANBUS_N_NODES;
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xffu);
    p[1] = (uint8_t)(v >> 8);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static void put_i16(uint8_t *p, int16_t v)
{
    put_u16(p, (uint16_t)v);
}

static int16_t get_i16(const uint8_t *p)
{
    return (int16_t)get_u16(p);
}

/* value / lsb rounded and clamped to [-max_raw, max_raw]; *sat set if clamped. The caller has
 * refused non-finite values already. */
static int16_t scale(double value, double lsb, int32_t max_raw, int *sat)
{
    double raw = nearbyint(value / lsb);
    if (raw > (double)max_raw) {
        *sat = CANBUS_SATURATED;
        return (int16_t)max_raw;
    }
    if (raw < -(double)max_raw) {
        *sat = CANBUS_SATURATED;
        return (int16_t)-max_raw;
    }
    return (int16_t)raw;
}

static void frame_init(canbus_frame_t *f, uint32_t id, uint8_t len)
{
    memset(f, 0, sizeof *f);
    f->id = id;
    f->len = len;
}

static bool node_ok(uint8_t node)
{
    return node >= 1 && node <= CANBUS_N_NODES;
}

/* Joint boards and the IMU board: NMT, EMCY, heartbeat. */
static bool any_node_ok(uint8_t node)
{
    return node_ok(node) || node == CANBUS_IMU_NODE;
}

int canbus_encode_nmt(uint8_t cmd, uint8_t node, canbus_frame_t *f)
{
    if (f == NULL || (node != 0 && !any_node_ok(node)) ||
        (cmd != CANBUS_NMT_START && cmd != CANBUS_NMT_ENTER_PREOP && cmd != CANBUS_NMT_RESET)) {
        return -EINVAL;
    }
    frame_init(f, CANBUS_ID_NMT, CANBUS_LEN_NMT);
    f->data[0] = cmd;
    f->data[1] = node;
    return 0;
}

int canbus_encode_sync(uint8_t counter, canbus_frame_t *f)
{
    if (f == NULL) {
        return -EINVAL;
    }
    frame_init(f, CANBUS_ID_SYNC, CANBUS_LEN_SYNC);
    f->data[0] = counter;
    return 0;
}

int canbus_encode_emcy(uint8_t node, const canbus_emcy_t *e, canbus_frame_t *f)
{
    if (f == NULL || e == NULL || !any_node_ok(node) || e->node_state > CANBUS_NODE_FAULT ||
        (e->err_reg & CANBUS_ST_RESERVED)) {
        return -EINVAL;
    }
    frame_init(f, CANBUS_ID_EMCY + node, CANBUS_LEN_EMCY);
    put_u16(&f->data[0], e->code);
    f->data[2] = e->err_reg;
    f->data[3] = e->node_state;
    put_u16(&f->data[4], (uint16_t)(e->detail & 0xffffu));
    put_u16(&f->data[6], (uint16_t)(e->detail >> 16));
    return 0;
}

int canbus_encode_state(uint8_t node, const canbus_state_t *s, canbus_frame_t *f)
{
    if (f == NULL || s == NULL || !node_ok(node) || (s->status & CANBUS_ST_RESERVED)) {
        return -EINVAL;
    }
    if (!isfinite(s->q_rad) || !isfinite(s->qd_rad_s) || !isfinite(s->tau_nm)) {
        return -EDOM;
    }
    int sat = 0;
    frame_init(f, CANBUS_ID_STATE + node, CANBUS_LEN_STATE);
    put_i16(&f->data[0], scale(s->q_rad, CANBUS_Q_RAD_LSB, 32767, &sat));
    put_i16(&f->data[2], scale(s->qd_rad_s, CANBUS_QD_RAD_S_LSB, 32767, &sat));
    put_i16(&f->data[4], scale(s->tau_nm, CANBUS_TAU_NM_LSB, 32767, &sat));
    f->data[6] = s->status;
    f->data[7] = s->seq;
    return sat;
}

int canbus_encode_cmd(uint8_t node, const canbus_cmd_t *c, canbus_frame_t *f)
{
    if (f == NULL || c == NULL || !node_ok(node) ||
        (c->mode != CANBUS_MODE_SAFE && c->mode != CANBUS_MODE_TORQUE)) {
        return -EINVAL;
    }
    if (!isfinite(c->tau_ff_nm)) {
        return -EDOM;
    }
    int sat = 0;
    int16_t tau = 0;
    if (c->mode == CANBUS_MODE_TORQUE) {
        tau = scale(c->tau_ff_nm, CANBUS_TAU_NM_LSB, CANBUS_CMD_TAU_RAW_MAX, &sat);
    }
    frame_init(f, CANBUS_ID_CMD + node, CANBUS_LEN_CMD);
    f->data[0] = (uint8_t)(c->mode | ((c->seq6 & 0x3fu) << 2));
    put_i16(&f->data[1], tau);
    return sat;
}

int canbus_encode_hb(uint8_t node, uint8_t node_state, canbus_frame_t *f)
{
    if (f == NULL || !any_node_ok(node) || node_state > CANBUS_NODE_FAULT) {
        return -EINVAL;
    }
    frame_init(f, CANBUS_ID_HB + node, CANBUS_LEN_HB);
    f->data[0] = node_state;
    return 0;
}

int canbus_encode_imu_quat(const double q_wxyz[4], uint8_t status, uint8_t seq, canbus_frame_t *f)
{
    if (f == NULL || q_wxyz == NULL ||
        (status & (uint8_t) ~(CANBUS_ST_NODE_MASK | CANBUS_ST_SENSOR))) {
        return -EINVAL;
    }
    double n2 = 0.0;
    for (int i = 0; i < 4; i++) {
        if (!isfinite(q_wxyz[i])) {
            return -EDOM;
        }
        n2 += q_wxyz[i] * q_wxyz[i];
    }
    if (!(n2 > 1e-12)) {
        return -EDOM;
    }
    double k = (q_wxyz[0] < 0.0 ? -1.0 : 1.0) / sqrt(n2);
    int sat = 0;
    int32_t raw[3];
    int64_t s2 = 0;
    for (int i = 0; i < 3; i++) {
        raw[i] = scale(q_wxyz[i + 1] * k, CANBUS_QUAT_LSB, 32767, &sat);
        s2 += (int64_t)raw[i] * raw[i];
    }
    /* Rounding may push x^2 + y^2 + z^2 past 1 when w is near 0: the decoder refuses that, so
     * shrink the largest component until it fits. */
    while (s2 > (int64_t)32768 * 32768) {
        int m = 0;
        for (int i = 1; i < 3; i++) {
            m = abs(raw[i]) > abs(raw[m]) ? i : m;
        }
        s2 -= (int64_t)raw[m] * raw[m];
        raw[m] += raw[m] > 0 ? -1 : 1;
        s2 += (int64_t)raw[m] * raw[m];
    }
    frame_init(f, CANBUS_ID_IMU_QUAT, CANBUS_LEN_IMU_QUAT);
    for (int i = 0; i < 3; i++) {
        put_i16(&f->data[2 * i], (int16_t)raw[i]);
    }
    f->data[6] = status;
    f->data[7] = seq;
    return 0;
}

int canbus_encode_imu_vec(canbus_kind_t kind, const double v[3], uint8_t seq, canbus_frame_t *f)
{
    if (f == NULL || v == NULL || (kind != CANBUS_MSG_IMU_GYRO && kind != CANBUS_MSG_IMU_ACC)) {
        return -EINVAL;
    }
    if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2])) {
        return -EDOM;
    }
    double lsb = kind == CANBUS_MSG_IMU_GYRO ? CANBUS_GYRO_LSB : CANBUS_ACC_LSB;
    int sat = 0;
    frame_init(f, kind == CANBUS_MSG_IMU_GYRO ? CANBUS_ID_IMU_GYRO : CANBUS_ID_IMU_ACC,
               CANBUS_LEN_IMU_VEC);
    for (int i = 0; i < 3; i++) {
        put_i16(&f->data[2 * i], scale(v[i], lsb, 32767, &sat));
    }
    f->data[6] = seq;
    return sat;
}

static int decode_i16(const uint8_t *p, double lsb, double *out)
{
    int16_t raw = get_i16(p);
    if (raw == CANBUS_RAW_INVALID) {
        return -ERANGE;
    }
    *out = raw * lsb;
    return 0;
}

static int decode_imu(const canbus_frame_t *f, uint32_t fn, canbus_msg_t *out)
{
    const uint8_t *d = f->data;
    canbus_imu_t *m = &out->u.imu;
    if (fn == (CANBUS_ID_IMU_QUAT & 0x780u)) {
        if (f->len != CANBUS_LEN_IMU_QUAT) {
            return -EMSGSIZE;
        }
        int64_t s2 = 0;
        for (int i = 0; i < 3; i++) {
            int16_t raw = get_i16(&d[2 * i]);
            if (raw == CANBUS_RAW_INVALID) {
                return -ERANGE;
            }
            s2 += (int64_t)raw * raw;
            m->v[i + 1] = raw * CANBUS_QUAT_LSB;
        }
        if (s2 > (int64_t)32768 * 32768 ||
            (d[6] & (uint8_t) ~(CANBUS_ST_NODE_MASK | CANBUS_ST_SENSOR))) {
            return -ERANGE; /* not a unit quaternion, or reserved status bits */
        }
        m->v[0] = sqrt(1.0 - (double)s2 / (32768.0 * 32768.0));
        m->status = d[6];
        m->seq = d[7];
        out->kind = CANBUS_MSG_IMU_QUAT;
        return 0;
    }
    if (fn != (CANBUS_ID_IMU_GYRO & 0x780u) && fn != (CANBUS_ID_IMU_ACC & 0x780u)) {
        return -ENOENT;
    }
    if (f->len != CANBUS_LEN_IMU_VEC) {
        return -EMSGSIZE;
    }
    bool gyro = fn == (CANBUS_ID_IMU_GYRO & 0x780u);
    for (int i = 0; i < 3; i++) {
        if (decode_i16(&d[2 * i], gyro ? CANBUS_GYRO_LSB : CANBUS_ACC_LSB, &m->v[i]) < 0) {
            return -ERANGE;
        }
    }
    m->seq = d[6];
    out->kind = gyro ? CANBUS_MSG_IMU_GYRO : CANBUS_MSG_IMU_ACC;
    return 0;
}

/* An NMT frame (broadcast: no node in the id). */
static int decode_nmt(const canbus_frame_t *f, canbus_msg_t *out)
{
    const uint8_t *d = f->data;
    if (f->len != CANBUS_LEN_NMT) {
        return -EMSGSIZE;
    }
    if ((d[0] != CANBUS_NMT_START && d[0] != CANBUS_NMT_ENTER_PREOP && d[0] != CANBUS_NMT_RESET) ||
        d[1] > CANBUS_IMU_NODE) {
        return -ERANGE;
    }
    out->kind = CANBUS_MSG_NMT;
    out->node = d[1];
    out->u.nmt.cmd = d[0];
    return 0;
}

/* A joint board's state frame. */
static int decode_state(const canbus_frame_t *f, canbus_msg_t *out)
{
    const uint8_t *d = f->data;
    if (f->len != CANBUS_LEN_STATE) {
        return -EMSGSIZE;
    }
    canbus_state_t *s = &out->u.state;
    if (decode_i16(&d[0], CANBUS_Q_RAD_LSB, &s->q_rad) < 0 ||
        decode_i16(&d[2], CANBUS_QD_RAD_S_LSB, &s->qd_rad_s) < 0 ||
        decode_i16(&d[4], CANBUS_TAU_NM_LSB, &s->tau_nm) < 0 || (d[6] & CANBUS_ST_RESERVED)) {
        return -ERANGE;
    }
    s->status = d[6];
    s->seq = d[7];
    out->kind = CANBUS_MSG_STATE;
    return 0;
}

/* A command frame to a joint board. */
static int decode_cmd(const canbus_frame_t *f, canbus_msg_t *out)
{
    const uint8_t *d = f->data;
    if (f->len != CANBUS_LEN_CMD) {
        return -EMSGSIZE;
    }
    uint8_t mode = d[0] & 0x03u;
    int16_t tau = get_i16(&d[1]);
    if (mode > CANBUS_MODE_TORQUE || tau > CANBUS_CMD_TAU_RAW_MAX ||
        tau < -CANBUS_CMD_TAU_RAW_MAX || (mode == CANBUS_MODE_SAFE && tau != 0)) {
        return -ERANGE;
    }
    out->kind = CANBUS_MSG_CMD;
    out->u.cmd.mode = mode;
    out->u.cmd.seq6 = (uint8_t)(d[0] >> 2);
    out->u.cmd.tau_ff_nm = tau * CANBUS_TAU_NM_LSB;
    return 0;
}

int canbus_decode(const canbus_frame_t *f, canbus_msg_t *out)
{
    if (f == NULL || out == NULL) {
        return -EINVAL;
    }
    if (f->flags != 0 || f->id > 0x7ffu || f->len > 8) {
        return -EINVAL;
    }
    memset(out, 0, sizeof *out);
    uint32_t fn = f->id & 0x780u;
    uint32_t node = f->id & 0x07fu;
    const uint8_t *d = f->data;
    if (f->id == CANBUS_ID_NMT) {
        return decode_nmt(f, out);
    }
    if (f->id == CANBUS_ID_SYNC) {
        if (f->len != CANBUS_LEN_SYNC) {
            return -EMSGSIZE;
        }
        out->kind = CANBUS_MSG_SYNC;
        out->u.sync_counter = d[0];
        return 0;
    }
    if (node < 1 || node > CANBUS_IMU_NODE) {
        return -ENOENT;
    }
    out->node = (uint8_t)node;
    if (node == CANBUS_IMU_NODE && fn != CANBUS_ID_EMCY && fn != CANBUS_ID_HB) {
        return decode_imu(f, fn, out);
    }
    switch (fn) {
    case CANBUS_ID_EMCY:
        if (f->len != CANBUS_LEN_EMCY) {
            return -EMSGSIZE;
        }
        if (d[3] > CANBUS_NODE_FAULT || (d[2] & CANBUS_ST_RESERVED)) {
            return -ERANGE;
        }
        out->kind = CANBUS_MSG_EMCY;
        out->u.emcy.code = get_u16(&d[0]);
        out->u.emcy.err_reg = d[2];
        out->u.emcy.node_state = d[3];
        out->u.emcy.detail = (uint32_t)get_u16(&d[4]) | ((uint32_t)get_u16(&d[6]) << 16);
        return 0;
    case CANBUS_ID_STATE: return decode_state(f, out);
    case CANBUS_ID_CMD: return decode_cmd(f, out);
    case CANBUS_ID_HB:
        if (f->len != CANBUS_LEN_HB) {
            return -EMSGSIZE;
        }
        if (d[0] > CANBUS_NODE_FAULT) {
            return -ERANGE;
        }
        out->kind = CANBUS_MSG_HB;
        out->u.hb_state = d[0];
        return 0;
    default: return -ENOENT;
    }
}

void canbus_count(canbus_counters_t *c, int decode_rc)
{
    switch (decode_rc) {
    case 0: c->ok++; break;
    case -EMSGSIZE: c->bad_len++; break;
    case -ERANGE: c->bad_value++; break;
    default: c->unknown_id++; break;
    }
}

uint32_t canbus_frame_bits_worst(uint32_t len)
{
    return 8u * len + 47u + (34u + 8u * len - 1u) / 4u;
}

/* Bit writer for the exact count: CRC-15 (CAN polynomial 0x4599) and stuffing run length. */
typedef struct {
    uint16_t crc;
    int last_bit;
    int run;
    uint32_t stuffed;
} bitstream_t;

static void bs_stuff(bitstream_t *b, int bit)
{
    if (bit == b->last_bit) {
        b->run++;
    } else {
        b->last_bit = bit;
        b->run = 1;
    }
    if (b->run == 5) {
        /* A stuff bit of the opposite level; it starts the next run. */
        b->stuffed++;
        b->last_bit = !bit;
        b->run = 1;
    }
}

static void bs_put(bitstream_t *b, uint32_t value, int nbits, bool crc)
{
    for (int i = nbits - 1; i >= 0; i--) {
        int bit = (int)((value >> i) & 1u);
        if (crc) {
            int top = (b->crc >> 14) & 1;
            b->crc = (uint16_t)(((uint32_t)b->crc << 1) & 0x7fffu);
            if (top ^ bit) {
                b->crc ^= 0x4599u;
            }
        }
        bs_stuff(b, bit);
    }
}

uint32_t canbus_frame_bits_exact(const canbus_frame_t *f)
{
    uint32_t len = f->len > 8 ? 8u : f->len;
    if (f->flags & (CANBUS_F_EXT | CANBUS_F_ERR)) {
        return canbus_frame_bits_worst(len);
    }
    bitstream_t b = {.crc = 0, .last_bit = -1, .run = 0, .stuffed = 0};
    bs_put(&b, 0, 1, true);                                   /* SOF */
    bs_put(&b, f->id & 0x7ffu, 11, true);                     /* identifier */
    bs_put(&b, (f->flags & CANBUS_F_RTR) ? 1u : 0u, 1, true); /* RTR */
    bs_put(&b, 0, 2, true);                                   /* IDE, r0 */
    bs_put(&b, len, 4, true);                                 /* DLC */
    uint32_t data_bits = 0;
    if (!(f->flags & CANBUS_F_RTR)) {
        for (uint32_t i = 0; i < len; i++) {
            bs_put(&b, f->data[i], 8, true);
        }
        data_bits = 8u * len;
    }
    uint16_t crc = b.crc;
    bs_put(&b, crc, 15, false);
    /* 34 stuffable header+CRC bits, then CRC delimiter, ACK slot+delimiter, EOF 7, IFS 3. */
    return 34u + data_bits + b.stuffed + 13u;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/* The timestamp "(SECS.FRAC) " at *pp, parsed by hand (strtod would accept "nan", "inf", hex);
 * *pp moves past it. 0 or -EINVAL. */
static int parse_stamp(const char **pp, double *t_s)
{
    const char *p = *pp;
    if (*p++ != '(') {
        return -EINVAL;
    }
    double secs = 0.0;
    int ndig = 0;
    while (*p >= '0' && *p <= '9' && ndig < 12) {
        secs = secs * 10.0 + (*p++ - '0');
        ndig++;
    }
    if (ndig == 0 || *p++ != '.') {
        return -EINVAL;
    }
    double frac = 0.0, scale_f = 0.1;
    int nfrac = 0;
    while (*p >= '0' && *p <= '9' && nfrac < 9) {
        frac += (*p++ - '0') * scale_f;
        scale_f *= 0.1;
        nfrac++;
    }
    if (nfrac == 0 || *p++ != ')' || *p++ != ' ') {
        return -EINVAL;
    }
    *pp = p;
    *t_s = secs + frac;
    return 0;
}

/* The frame's payload after the "ID#": "R[LEN]" (remote) or hex bytes, to the end of the
 * line. 0 or -EINVAL. */
static int parse_payload(const char *p, canbus_frame_t *f)
{
    if (*p == '#') {
        return -EINVAL; /* CAN FD */
    }
    if (*p == 'R' || *p == 'r') {
        f->flags |= CANBUS_F_RTR;
        p++;
        if (hexval(*p) >= 0 && hexval(*p) <= 8) {
            f->len = (uint8_t)hexval(*p++);
        }
    } else {
        while (hexval(p[0]) >= 0) {
            if (hexval(p[1]) < 0 || f->len >= 8) {
                return -EINVAL;
            }
            f->data[f->len++] = (uint8_t)(hexval(p[0]) * 16 + hexval(p[1]));
            p += 2;
        }
    }
    if (*p != '\0' && *p != '\n' && *p != ' ' && *p != '\r') {
        return -EINVAL;
    }
    return 0;
}

int canbus_parse_log_line(const char *line, canbus_frame_t *f, char *ifname, int ifname_size,
                          double *t_s)
{
    if (line == NULL || f == NULL || ifname == NULL || ifname_size < 1 || t_s == NULL) {
        return -EINVAL;
    }
    const char *p = line;
    double stamp_s;
    if (parse_stamp(&p, &stamp_s) < 0) {
        return -EINVAL;
    }
    int n = 0;
    while (*p != '\0' && *p != ' ' && *p != '\n') {
        if (n >= ifname_size - 1) {
            return -EINVAL;
        }
        ifname[n++] = *p++;
    }
    ifname[n] = '\0';
    if (n == 0 || *p++ != ' ') {
        return -EINVAL;
    }
    memset(f, 0, sizeof *f);
    uint32_t id = 0;
    int nid = 0;
    while (hexval(*p) >= 0 && nid < 8) {
        id = (id << 4) | (uint32_t)hexval(*p++);
        nid++;
    }
    if ((nid != 3 && nid != 8) || *p++ != '#') {
        return -EINVAL;
    }
    if (nid == 8) {
        /* candump writes error frames as 8-digit ids with CAN_ERR_FLAG (0x20000000) set. */
        if (id & 0x20000000u) {
            f->flags |= CANBUS_F_ERR;
            id &= 0x1fffffffu;
        }
        if (id > 0x1fffffffu) {
            return -EINVAL;
        }
        f->flags |= CANBUS_F_EXT;
    }
    f->id = id;
    if (parse_payload(p, f) < 0) {
        return -EINVAL;
    }
    *t_s = stamp_s;
    return 0;
}

const char *canbus_node_state_name(int node_state)
{
    switch (node_state) {
    case CANBUS_NODE_BOOT: return "boot";
    case CANBUS_NODE_PREOP: return "preop";
    case CANBUS_NODE_OPERATIONAL: return "operational";
    case CANBUS_NODE_FAULT: return "fault";
    default: return "?";
    }
}
