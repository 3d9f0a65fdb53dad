/* ctl: one controller tick for all 12 joints. Ties the modules together:
 *   state -> kin (feet) -> grf (forces) -> mode: idle (stand ramp) | trot (contact -> cpg ->
 *         terrain -> stepup -> reflex -> foot references -> kin IK) | safe
 *         -> trunk (virtual model over the stance legs) -> jctl (PD + feed-forward,
 *         saturation, freshness, safe state) -> command
 * The modes and their transitions: ctl.c (the transitions in one place, ctl_go), the trot in
 * ctl_trot.c, operator commands in ctl_cmd.c, the config in ctl_config.c.
 * Pure: no I/O, no globals, no allocation; time comes in as dt_s and the state's t_us.
 * Deterministic: the same inputs give the same outputs, bit for bit.
 *
 * The operator talks to it through ctl_gait_command() (validated as a whole: an out-of-range
 * field refuses the command and changes nothing). Events (reflex start/end, touchdown,
 * lift-off, faults, refused commands, safe state) come out of ctl_step() in ctl_events_t. */
#ifndef CTL_H
#define CTL_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/contact.h"
#include "firmware/cpg.h"
#include "firmware/ctl_event.h"
#include "firmware/dyn.h"
#include "firmware/effect.h"
#include "firmware/grf.h"
#include "firmware/jctl.h"
#include "firmware/plaus.h"
#include "firmware/trot.h"
#include "firmware/trunk.h"
#include "robot/hyq_io.h"

enum ctl_state { CTL_IDLE = 0, CTL_TROT = 1, CTL_SAFE = 2 }; /* as hyq_ctl_status_t STATE_* */
enum ctl_action { CTL_ACTION_NONE = 0, CTL_ACTION_START = 1, CTL_ACTION_STOP = 2 };
enum ctl_set {
    CTL_SET_SPEED = 1,
    CTL_SET_STEP_HEIGHT = 2,
    CTL_SET_STEP_LENGTH = 4,
    CTL_SET_FREQUENCY = 8,
    CTL_SET_REFLEX = 16,
    CTL_SET_ADAPT = 32,
}; /* as hyq_gait_cmd_t SET_* */

typedef struct {
    int action;        /* enum ctl_action */
    uint32_t set_mask; /* enum ctl_set bits: which fields below apply */
    double speed_m_s;
    double step_height_m;
    double step_length_m;
    double frequency_hz;
    int reflex_enable;
    int adapt_enable;
    int64_t request_id; /* the sender's, echoed in the answer's value[0] (exact below 2^53) */
} ctl_gait_cmd_t;

/* ---- Configuration ---------------------------------------------------------------------
 * Each key of the text config (ctl_config_parse) fills one field: ctl's own below (ctl_params,
 * ctl_config.c), a module's in that module's config (<module>_params, in the module's .c, with
 * its default, range, unit and comment). ctl_default_config() gives the paper's experiment (trot
 * 0.1 m/s, Hs 9 cm, 1.7 Hz, r_max 13 cm, theta0 135 deg) with the changes measured since
 * (docs/closed-loop.md); docs/hyqctl.conf is ctl_config_format()'s output for it. */
typedef struct {
    /* gait at start-up (operator commands change these within the ranges below) */
    double speed_m_s;
    double step_height_m;
    double step_length_m; /* 0: derived, Ls = speed * duty / frequency */
    double frequency_hz;
    double duty_factor;
    int reflex_enable;
    int adapt_enable;
    double start_blend_s;      /* blend from the stand pose into the trot */
    double heading_kp_m_s_rad; /* heading hold: stance speed difference per rad of yaw */
    /* operator command ranges */
    double speed_min_m_s, speed_max_m_s;
    double step_height_min_m, step_height_max_m;
    double step_length_min_m, step_length_max_m;
    double frequency_min_hz, frequency_max_hz;
    /* posture: ellipse origins under the hips, horizontal frame */
    double stand_height_m; /* hip (HAA axis) to foot centre, vertical */
    double stand_x_m;      /* foot x relative to the hip */
    double stand_y_m;      /* foot y outward of the hip (sign per side) */
    double stand_ramp_s;   /* time to move from the measured pose to the stand pose */
    double safe_tilt_rad;  /* |roll| or |pitch| beyond: safe state (damping) */
    /* the modules' own configs, each filled by its own keys */
    cpg_config_t cpg; /* the gait fields (Ls, Hs, f, Df) are set from the gait in use */
    grf_config_t grf;
    trunk_config_t trunk;
    jctl_config_t jctl; /* safety.stale_timeout_s, safety.max_seq_gap are jctl_'s */
    contact_config_t contact;
    plaus_config_t plaus;
    effect_config_t effect;
    /* the trot's swing modifiers' (firmware/trot.h): terrain, stepup, reflex */
#define CTL_MOD_CONFIG(m, type) m##_config_t m;
    TROT_MODS(CTL_MOD_CONFIG)
#undef CTL_MOD_CONFIG
} ctl_config_t;

/* ---- Status: mirrors lcm_types/ctl_status_t.lcm field by field ------------------------- */
typedef struct {
    int64_t t_us;
    int8_t ctl_state; /* enum ctl_state */
    int8_t gait_running;
    int8_t reflex_enabled;
    int8_t adapt_enabled;
    double speed_m_s;
    double step_height_m;
    double step_length_m;
    double frequency_hz;
    double alpha_rad[HYQ_N_LEGS];
    int8_t swing[HYQ_N_LEGS];
    double grf_trunk_n[3 * HYQ_N_LEGS];
    double grf_horiz_n[3 * HYQ_N_LEGS];
    int8_t grf_valid[HYQ_N_LEGS];
    int8_t touchdown[HYQ_N_LEGS];
    int8_t impact[HYQ_N_LEGS];
    int8_t reflex_active[HYQ_N_LEGS];
    double reflex_offset_m[3 * HYQ_N_LEGS];
    double foot_ref_m[3 * HYQ_N_LEGS];
    double foot_meas_m[3 * HYQ_N_LEGS];
    double freq_in_use_hz; /* the gait in use (the modifiers' gait hooks applied) */
    double speed_in_use_m_s;
    int8_t stepup_active; /* a step is being negotiated (stepup_: transition or speed clamp) */
    double roll_rad;
    double pitch_rad;
    int32_t overruns;    /* filled by the caller (hyqctl), 0 from ctl_step */
    double step_time_us; /* filled by the caller (hyqctl), 0 from ctl_step */
} ctl_status_t;

/* ---- Controller state (caller-allocated, e.g. on the stack; no heap anywhere) ---------- */
/* The gait the operator set (ctl_gait_command; the config's at start-up). */
typedef struct {
    double speed_m_s, step_height_m, step_length_m, frequency_hz;
    int reflex_enable, adapt_enable;
} ctl_gait_t;

typedef struct {
    ctl_config_t cfg;
    int state; /* enum ctl_state: the mode (idle, trot, safe) */
    ctl_gait_t gait;
    int pending_start, pending_stop; /* mode changes asked for, taken at the next tick */
    ctl_events_t pending;            /* events raised outside ctl_step (gait commands) */
    /* modules (their configs: cfg) */
    jctl_t jctl;
    plaus_t plaus;         /* is the sample physically possible? (before anything uses it) */
    effect_t effect;       /* do the commands take effect? (the trot's last references) */
    hyq_state_t last_good; /* the last plausible sample: used again in place of a dropped one */
    int have_good;
    int64_t plaus_said_us;                /* the last drop event's time (at most one a second) */
    double tau_cmd_prev_nm[HYQ_N_JOINTS]; /* the torques last commanded (plaus_: frozen boards) */
    trot_t trot;                          /* the trot mode (ctl_trot.c) */
    dyn_model_t dyn;                      /* the legs' dynamics (grf.leg_dynamics) */
    int have_qd;
    double qd_prev_rad_s[HYQ_N_JOINTS];
    double qdd_rad_s2[HYQ_N_JOINTS]; /* low-passed joint accelerations */
    double gyro_prev_rad_s[3];
    double dw_rad_s2[3]; /* the trunk's low-passed angular acceleration */
    /* idle mode: the stand ramp from the pose found */
    double ramp_s;
    int have_ramp0;
    double q_ramp0_rad[HYQ_N_JOINTS];
    /* samples and commands */
    int have_state;
    int64_t last_t_us, last_seq, cmd_seq;
    int64_t clock_us; /* controller clock for jctl: the newest sample's t_us, + dt per repeat */
    int have_q_prev;
    double q_des_prev_rad[HYQ_N_JOINTS];
} ctl_t;

/* Paper's experiment. */
void ctl_default_config(ctl_config_t *cfg);
/* 0 if every field is in range and consistent (each module's _check_config, then ctl's own
 * rules); else -EINVAL and err names the key. */
int ctl_check_config(const ctl_config_t *cfg, char *err, size_t n);
/* Applies `key = value` lines (# comments, blank lines) on top of *cfg. Unknown key, bad value,
 * a key given twice or a failing ctl_check_config -> -EINVAL, err names the line(s) and key;
 * *cfg unchanged. */
int ctl_config_parse(ctl_config_t *cfg, const char *text, char *err, size_t n);
/* Writes the config as a documented config file (every key with its comment and range).
 * Returns the length it needs (like snprintf); output truncated if >= n. */
int ctl_config_format(const ctl_config_t *cfg, char *buf, size_t n);

/* Checks cfg and starts in the idle state (hold the stand pose). 0 or -EINVAL (err says why). */
int ctl_init(ctl_t *c, const ctl_config_t *cfg, char *err, size_t n);
/* Operator command: every field named in set_mask and the action are validated first; if any
 * is refused, nothing changes, err names the field, a CMD_REFUSED event is queued and -EINVAL
 * is returned. Accepted: applied, GAIT_CHANGED event queued, 0. Start only from idle; stop
 * from anywhere (it is also the way out of the safe state). */
int ctl_gait_command(ctl_t *c, const ctl_gait_cmd_t *cmd, char *err, size_t n);
/* One control tick. in: this period's state; out: the command answering it; status, events:
 * optional (NULL allowed). dt_s: control period (the time since the previous tick). */
void ctl_step(ctl_t *c, const hyq_state_t *in, hyq_cmd_t *out, ctl_status_t *status,
              ctl_events_t *events, double dt_s);
/* The command to send when nothing better is known (stale or NaN state, fault): every joint
 * in the valve safe state (damping), NaN-free even if in is NULL or garbage. */
void ctl_safe_command(const ctl_config_t *cfg, const hyq_state_t *in, hyq_cmd_t *out);

#endif
