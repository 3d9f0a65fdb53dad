/* jctl: joint control and safety, the last stage before the valve boards.
 *
 * Per joint i, each control period:
 *   q_des'  = q_des clamped to [lower + margin, upper - margin]    (never aim into a limit zone)
 *   qd_des' = first-order low-pass of qd_des (time constant qd_filter_s; dt from the state's
 *             t_us), held within +-HYQ_VELOCITY_LIMIT_RAD_S, and zeroed if it points out of the
 *             range while q_des was clamped
 *   tau     = tau_ff + kp (q_des' - q) + kd (qd_des' - qd)
 *   in a limit zone (q beyond upper - margin): tau = min(tau, 0) - k_limit (q - (upper - margin))
 *             (no push further in, a soft spring back; mirrored at the lower end)
 *   tau     saturated at +-tau_max_nm (<= HYQ_TORQUE_LIMIT_NM)
 * tau_ff is the caller's feed-forward (gravity / inverse dynamics / trunk virtual model). The
 * command is HYQ_MODE_TORQUE with tau_ff = the final torque and kp = kd = 0: the valve board's
 * local torque loop tracks it; q_des, qd_des carry the clamped / filtered references for logs.
 *
 * Safe state: every joint HYQ_MODE_SAFE with kd = safe_kd_nm_s_rad (damping only), everything
 * else 0. It is commanded, with the reason bits returned, when: the config is invalid; any
 * state or reference value is NaN/inf; a computed torque is not finite; a joint is marked
 * faulty; or the state is stale: t_us or seq going back or only one of them advancing, seq
 * advanced by more than max_seq_gap, t_us advanced by more than timeout_s, or the sample is
 * older than timeout_s against now_us (or newer by more than timeout_s: clocks disagree). The
 * very same sample again (t_us and seq unchanged: nothing new from the bus this period) is
 * used again until it is older than timeout_s; a one-period hiccup does not drop the robot. With
 * latch_safe (default) the safe state holds until jctl_reset(); otherwise the next good sample
 * resumes. Pure: the caller owns jctl_t; time comes in as now_us and the state's t_us. No I/O.
 */
#ifndef JCTL_H
#define JCTL_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/param.h"
#include "robot/hyq_io.h"

/* Keys, defaults and ranges: jctl_params (jctl.c; docs/hyqctl.conf). The gains are per joint
 * kind: joint i is HAA, HFE or KFE as i % 3. */
typedef struct {
    double kp_nm_rad[3]; /* PD gains per joint kind */
    double kd_nm_s_rad[3];
    double tau_max_nm;       /* saturation, <= HYQ_TORQUE_LIMIT_NM */
    double limit_margin_rad; /* width of the limit zones */
    double limit_k_nm_rad;   /* [0, 10000], default 1000: spring back in a zone */
    double qd_filter_s;      /* desired-velocity low-pass; 0 off */
    int max_seq_gap;         /* state samples lost in a row before the safe state */
    double timeout_s;        /* a sample older than this: stale */
    double safe_kd_nm_s_rad; /* [0, 200], default 10 */
    int latch_safe;          /* 0 or 1, default 1 */
} jctl_config_t;

extern const param_t jctl_params[];

/* References for the 12 joints (URDF joint order and signs). */
typedef struct {
    double q_des_rad[HYQ_N_JOINTS];
    double qd_des_rad_s[HYQ_N_JOINTS];
    double tau_ff_nm[HYQ_N_JOINTS];
} jctl_ref_t;

/* Reasons for the safe state (bits of jctl_step's return value and jctl_t.reason). */
enum jctl_reason {
    JCTL_R_CONFIG = 1u << 0,  /* invalid or non-finite config */
    JCTL_R_STATE = 1u << 1,   /* NaN/inf in the state sample (or NULL) */
    JCTL_R_REF = 1u << 2,     /* NaN/inf in the references (or NULL) */
    JCTL_R_OUTPUT = 1u << 3,  /* a computed torque was not finite */
    JCTL_R_FAULT = 1u << 4,   /* fault_mask != 0 */
    JCTL_R_STALE = 1u << 5,   /* t_us or seq going back, or only one of them advancing */
    JCTL_R_SEQ_GAP = 1u << 6, /* seq jumped by more than max_seq_gap */
    JCTL_R_TIMEOUT = 1u << 7, /* sample too old, too far apart or from the future */
    JCTL_R_LATCHED = 1u << 8, /* an earlier reason, latched */
};

typedef struct {
    int have_prev;     /* a sample has been accepted */
    int64_t prev_t_us; /* last accepted sample */
    int64_t prev_seq;
    int64_t cmd_seq;  /* counter written to hyq_cmd_t.seq */
    int safe;         /* the last command was the safe one */
    uint32_t reason;  /* reasons of the last safe command (0 if none) */
    uint32_t latched; /* reasons latched until jctl_reset */
    double qd_filt_rad_s[HYQ_N_JOINTS];
    uint32_t sat_mask;   /* last tick: joints saturated at tau_max */
    uint32_t limit_mask; /* last tick: joints in a limit zone */
    uint32_t n_safe;     /* safe commands sent (counter) */
} jctl_t;

void jctl_default_config(jctl_config_t *cfg);
/* 0 if valid; else -EINVAL and err (may be NULL) names the key, e.g. "jctl.kp_hfe_nm_rad". */
int jctl_check_config(const jctl_config_t *cfg, char *err, size_t n);
void jctl_init(jctl_t *s);
/* Clears the latch and the filter: the next good sample is treated as the first one. */
void jctl_reset(jctl_t *s);
/* One period: st is this period's sample, now_us the controller clock. Writes *cmd (always a
 * complete, finite command). Returns 0 for a torque command, else the enum jctl_reason bits of
 * the safe command. A NULL s or cmd returns JCTL_R_STATE and writes nothing there. */
uint32_t jctl_step(jctl_t *s, const jctl_config_t *cfg, const hyq_state_t *st,
                   const jctl_ref_t *ref, int64_t now_us, hyq_cmd_t *cmd);
/* The state part of the checks: JCTL_R_STATE (NULL or NaN/inf anywhere) | JCTL_R_FAULT. */
uint32_t jctl_check_state(const hyq_state_t *st);
/* A short name of the lowest reason bit set ("stale state", ...; "none" for 0). */
const char *jctl_reason_text(uint32_t reason);
/* The safe command (damping kd, or 10 N m s/rad if cfg is NULL or its value invalid). */
void jctl_safe_command(const jctl_config_t *cfg, int64_t seq, int64_t state_seq, hyq_cmd_t *cmd);

#endif
