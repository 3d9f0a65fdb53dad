/* ctl_config: the controller's text configuration. One table names every key, its field, its
 * range and its comment, so parsing, checking and the documented file can never disagree. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/ctl.h"

enum key_type { KEY_DOUBLE, KEY_BOOL };

typedef struct {
    const char *key;
    enum key_type type;
    size_t offset;
    double min, max;
    const char *doc;
} cfg_key_t;

#define D(k, f, lo, hi, doc)                                                                       \
    {                                                                                              \
        k, KEY_DOUBLE, offsetof(ctl_config_t, f), lo, hi, doc                                      \
    }
#define B(k, f, doc)                                                                               \
    {                                                                                              \
        k, KEY_BOOL, offsetof(ctl_config_t, f), 0, 1, doc                                          \
    }

static const cfg_key_t keys[] = {
    D("gait.speed_m_s", speed_m_s, 0.0, 1.0, "forward speed at start-up, m/s (paper: 0.1)"),
    D("gait.step_height_m", step_height_m, 0.01, 0.25, "step height Hs, m (paper: 0.09)"),
    D("gait.step_length_m", step_length_m, 0.0, 0.40,
      "step length Ls, m; 0 = derived as speed * duty / frequency (the paper's 5 cm does not "
      "fit 0.1 m/s, 1.7 Hz and a trot's duty 0.5: see docs/closed-loop.md)"),
    D("gait.frequency_hz", frequency_hz, 0.3, 3.0, "step frequency, Hz (paper: 1.7)"),
    D("gait.duty_factor", duty_factor, 0.3, 0.9, "stance fraction of the cycle (trot: 0.5)"),
    B("gait.reflex", reflex_enable, "elevator reflex on (1) or off (0) at start-up"),
    B("gait.adapt", adapt_enable,
      "ellipse origins and trunk height follow the terrain elevation estimated blind from the "
      "stance feet (1); 0 = the paper (origins fixed, ellipses cut at touchdown)"),
    B("gait.soft_landing", soft_landing,
      "swing lands at zero vertical speed (1) instead of the ellipse's ~1 m/s (0)"),
    D("gait.start_blend_s", start_blend_s, 0.0, 5.0,
      "blend from the stand pose into the CPG reference when the trot starts, s"),
    D("limits.speed_min_m_s", speed_min_m_s, 0.0, 1.0, "operator speed range, lower end"),
    D("limits.speed_max_m_s", speed_max_m_s, 0.0, 1.0, "operator speed range, upper end"),
    D("limits.step_height_min_m", step_height_min_m, 0.0, 0.25, "operator Hs range, lower"),
    D("limits.step_height_max_m", step_height_max_m, 0.0, 0.25, "operator Hs range, upper"),
    D("limits.step_length_min_m", step_length_min_m, 0.0, 0.40,
      "operator Ls range, lower (0 is always accepted: derived)"),
    D("limits.step_length_max_m", step_length_max_m, 0.0, 0.40, "operator Ls range, upper"),
    D("limits.frequency_min_hz", frequency_min_hz, 0.3, 3.0, "operator frequency range, lower"),
    D("limits.frequency_max_hz", frequency_max_hz, 0.3, 3.0, "operator frequency range, upper"),
    D("posture.stand_height_m", stand_height_m, 0.35, 0.70,
      "ellipse origin depth: hip (HAA axis) to foot centre, vertical, m"),
    D("posture.stand_x_m", stand_x_m, -0.2, 0.2, "ellipse origin x relative to the hip, m"),
    D("posture.stand_y_m", stand_y_m, -0.1, 0.3, "foot y outward of the hip, m"),
    D("posture.stand_ramp_s", stand_ramp_s, 0.0, 10.0,
      "time to blend from the measured pose to the stand pose in idle, s"),
    D("jctl.kp_haa_nm_rad", kp_nm_rad[0], 0.0, 2000.0, "joint PD position gain, HAA"),
    D("jctl.kp_hfe_nm_rad", kp_nm_rad[1], 0.0, 2000.0, "joint PD position gain, HFE"),
    D("jctl.kp_kfe_nm_rad", kp_nm_rad[2], 0.0, 2000.0, "joint PD position gain, KFE"),
    D("jctl.kd_haa_nm_s_rad", kd_nm_s_rad[0], 0.0, 100.0, "joint PD damping, HAA"),
    D("jctl.kd_hfe_nm_s_rad", kd_nm_s_rad[1], 0.0, 100.0, "joint PD damping, HFE"),
    D("jctl.kd_kfe_nm_s_rad", kd_nm_s_rad[2], 0.0, 100.0, "joint PD damping, KFE"),
    D("jctl.qd_filter_s", qd_filter_s, 0.0, 0.1,
      "low-pass time constant on the desired joint velocity (reference steps gave 190-340 N m "
      "knee spikes unfiltered), s"),
    D("jctl.tau_max_nm", joint_tau_max_nm, 1.0, HYQ_TORQUE_LIMIT_NM,
      "joint torque saturation (PD + feed-forward), N m"),
    D("jctl.limit_margin_rad", joint_limit_margin_rad, 0.0, 0.3,
      "position references are kept this far inside the URDF joint ranges; beyond it a soft "
      "spring pushes back, rad"),
    D("trunk.roll_kp_nm_rad", trunk_roll_kp_nm_rad, 0.0, 5000.0, "trunk roll stiffness"),
    D("trunk.roll_kd_nm_s_rad", trunk_roll_kd_nm_s_rad, 0.0, 500.0, "trunk roll damping"),
    D("trunk.pitch_kp_nm_rad", trunk_pitch_kp_nm_rad, 0.0, 5000.0, "trunk pitch stiffness"),
    D("trunk.pitch_kd_nm_s_rad", trunk_pitch_kd_nm_s_rad, 0.0, 500.0, "trunk pitch damping"),
    D("trunk.mass_kg", trunk_mass_kg, 0.0, 200.0,
      "mass carried by the stance legs' vertical force split, kg"),
    D("trunk.height_kd_n_s_m", trunk_height_kd_n_s_m, 0.0, 5000.0,
      "vertical damping of the virtual model (height itself: the stance references), N s/m"),
    D("trunk.moment_lever_m", trunk_moment_lever_m, 0.01, 2.0,
      "stance force split: a roll or pitch moment error counts like a force error at this "
      "lever (where a pair of legs cannot give both, the total force gives way; an exact "
      "total rolled the trunk twice as far), m"),
    D("trunk.heading_kp_m_s_rad", heading_kp_m_s_rad, 0.0, 2.0,
      "heading hold: the stance feet of the side the trunk turned towards move back this much "
      "faster (the others slower) per rad of IMU yaw from the heading at the trot start "
      "(without it the trot turned about 85 deg in a minute), m/s per rad; 0 = off"),
    D("contact.touchdown_force_n", touchdown_force_n, 5.0, 1000.0,
      "estimated normal foot force that means touchdown, N"),
    D("contact.impact_force_n", impact_force_n, 5.0, 1000.0,
      "estimated foot force magnitude that counts as an impact in the reflex area, N"),
    D("contact.liftoff_blank_s", liftoff_blank_s, 0.0, 0.3,
      "no impact detection this long after lift-off (the lift-off transient reads 75-108 N), s"),
    D("reflex.r_max_m", reflex_r_max_m, 0.0, 0.3, "maximum retraction r_max, m (paper: 0.13)"),
    D("reflex.theta0_deg", reflex_theta0_deg, 90.0, 180.0,
      "retraction angle theta0 in the X-Z plane, deg (paper: 135)"),
    D("reflex.beta_lo_deg", reflex_beta_lo_deg, -180.0, 0.0,
      "frontal impact if beta < beta_lo (paper: -150; -90 here: the ground never pushes a foot "
      "back and down, but a foot sliding up the face does, with friction: -135 deg)"),
    D("reflex.beta_hi_deg", reflex_beta_hi_deg, 0.0, 180.0, "... or beta > beta_hi (paper: 120)"),
    D("reflex.t_ret_frac", reflex_t_ret_frac, 0.01, 1.0,
      "retraction pulse t_ret as a fraction of the reflex duration t_rfx"),
    D("reflex.t_rfx_ratio", reflex_t_rfx_ratio, 0.1, 5.0,
      "t_rfx = ratio * the swing time left at the trigger (shorter near the apex)"),
    D("reflex.t_rfx_min_s", reflex_t_rfx_min_s, 0.02, 2.0, "lower clamp of t_rfx, s"),
    D("reflex.t_rfx_max_s", reflex_t_rfx_max_s, 0.02, 2.0, "upper clamp of t_rfx, s"),
    D("reflex.min_lag_m", reflex_min_lag_m, 0.0, 0.2,
      "trigger only if the foot lags its reference in x by this much (a blocked foot; swing "
      "dynamics alone read as 40-60 N impacts while the foot follows), m"),
    D("terrain.min_lift_m", terrain.min_lift_m, 0.0, 0.2,
      "adapt off: an ellipse origin is raised only as far as needed to keep this lift above "
      "the leg's last foothold (else a touchdown above the apex would never lift off), m"),
    D("terrain.body_rate_m_s", terrain.body_rate_m_s, 0.0, 1.0,
      "adapt on: rate at which the trunk height follows the mean foothold elevation, m/s"),
    D("terrain.load_n", terrain.load_n, 10.0, 1000.0,
      "a stance foot's elevation is measured once it carries this estimated force, N"),
    D("terrain.deadband_m", terrain.deadband_m, 0.0, 0.2,
      "a foothold elevation estimate moves only if it changes by more than this (stops the "
      "estimates' small errors from random-walking the legs apart), m"),
    D("terrain.stance_tau_s", terrain.stance_tau_s, 0.01, 5.0,
      "a stance foot's height settles from where it touched to the terrain target with this "
      "time constant (kinematic trunk height control), s"),
    D("terrain.still_m_s", terrain.still_m_s, 0.01, 1.0,
      "a foothold elevation is taken only while the foot and each stance foot it is measured "
      "against move vertically alike relative to the trunk (within this): a foot still falling "
      "past the face or sliding off the corner already reads as loaded, m/s"),
    B("hind.stepup", stepup.enable,
      "hind legs: plan a step-up swing from the step the front feet felt (1)"),
    D("hind.clearance_m", stepup.clearance_m, 0.0, 0.2,
      "step-up swing: foot apex above the step top, m"),
    D("hind.shank_reach_m", stepup.shank_reach_m, 0.0, 0.3,
      "foot-to-face distance at which a hind shank (knee forward) meets the edge, m"),
    D("hind.past_m", stepup.past_m, 0.0, 0.3, "step-up swing lands this far past the face, m"),
    D("hind.odo_margin_m", stepup.odo_margin_m, 0.0, 0.5,
      "odometry error allowed for over the front-to-hind distance: step-up swings start this "
      "much earlier (one that lands short is repeated), m"),
    D("hind.ext_max_m", stepup.ext_max_m, 0.0, 0.3,
      "longest extra forward reach of a step-up swing, m"),
    D("hind.min_step_m", terrain.min_step_m, 0.005, 0.3,
      "front feet standing this much above the hind ones count as a step, m"),
    B("hind.blind", stepup.blind,
      "hind legs without odometry: from the moment the front feet are measured up a step until "
      "a hind foot is measured up, every swing of that hind foot rises first to the step height "
      "+ hind.clearance_m, then reaches forward by hind.reach_m and lands (on the lower level "
      "again: simply repeated) (1); 0: the odometry-planned step-up swing"),
    D("hind.reach_m", stepup.reach_m, 0.0, 0.3,
      "hind.blind: extra forward reach of a high swing beyond the nominal step, m"),
    D("hind.delay_m", stepup.delay_m, 0.0, 2.0,
      "hind.blind: high swings start once the commanded travel (speed x time, an upper bound of "
      "the true travel: slip and stalls only lose distance) since a front foot was first "
      "measured up a step exceeds this; the hind feet, about 0.75 m behind, cannot reach the "
      "face sooner (0: from the moment both front feet are up), m"),
    D("hind.td_min", stepup.td_min, 0.0, 1.0,
      "hind.blind: a high swing ignores touchdowns before this fraction of its swing time (it "
      "is in the air, rising or over the corner, until it comes down to land)"),
    B("hind.level", stepup.level,
      "hind transition, adapt off: the front legs' origins go up the full step (not only as far "
      "as terrain.min_lift_m needs), so the trunk stays level and the hind hips high (1)"),
    D("hind.extend_m", stepup.extend_m, 0.0, 0.1,
      "hind transition: the hind legs stand this much longer (hips higher; the forward knee "
      "comes back, so the shank meets the edge nearer the foot); with hind.level the front "
      "legs take the rest of the step, m"),
    D("hind.up_margin_m", terrain.up_margin_m, 0.0, 0.1,
      "hind.blind: a hind foot still below is measured up only if it stands within this of "
      "the step top the front feet found (a foot pressed against the face, its shank on the "
      "edge, reads 7-8 cm of an 11 cm step; until then it keeps the high swing), m"),
    D("hind.hold_m", stepup.hold_m, 0.0, 2.0,
      "the transition gait (hind.freq_hz, hind.level) is kept for this much commanded travel "
      "after both hind feet are measured up (they stand near the edge; an abrupt change back "
      "slid them off it), m"),
    D("hind.duty", stepup.duty, 0.0, 0.9,
      "duty factor while the hind legs step up (above 0.5: both diagonals stand together for a "
      "while; a diagonal pair alone cannot hold the trunk tipping about the line between its "
      "feet, and at 0.8 Hz a duty of 0.6 left it alone for 0.5 s per swing: 15-28 deg of roll; "
      "0.75 gives the 1.7 Hz trot's ~0.3 s), 0: unchanged"),
    D("hind.freq_hz", stepup.freq_hz, 0.0, 5.0,
      "gait frequency while the front feet are up and a hind foot is not (longer swings for "
      "the high lift; the speed is kept), 0: unchanged, Hz"),
    D("safety.tilt_deg", safe_tilt_deg, 5.0, 90.0,
      "|roll| or |pitch| beyond this: safe state (damping), deg"),
    D("safety.stale_timeout_s", stale_timeout_s, 0.0005, 1.0,
      "no new state sample for this long, or samples further apart: safe command, s"),
    D("safety.max_seq_gap", max_seq_gap, 1.0, 1000.0,
      "state samples lost in a row (seq jump) beyond this: safe command (whole number)"),
};
enum { N_KEYS = (int)(sizeof keys / sizeof keys[0]) };

static double *dfield(ctl_config_t *cfg, const cfg_key_t *k)
{
    return (double *)(void *)((char *)cfg + k->offset);
}
static double dget(const ctl_config_t *cfg, const cfg_key_t *k)
{
    return *(const double *)(const void *)((const char *)cfg + k->offset);
}
static int *ifield(ctl_config_t *cfg, const cfg_key_t *k)
{
    return (int *)(void *)((char *)cfg + k->offset);
}
static int iget(const ctl_config_t *cfg, const cfg_key_t *k)
{
    return *(const int *)(const void *)((const char *)cfg + k->offset);
}

__attribute__((format(printf, 3, 4))) static void set_err(char *err, size_t n, const char *fmt, ...)
{
    if (!err || n == 0) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
}

void ctl_default_config(ctl_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->speed_m_s = 0.1;
    cfg->step_height_m = 0.09;
    cfg->step_length_m = 0.0;
    cfg->frequency_hz = 1.7;
    cfg->duty_factor = 0.5;
    cfg->reflex_enable = 1;
    cfg->adapt_enable = 0;
    cfg->soft_landing = 1;
    cfg->start_blend_s = 0.5;
    cfg->speed_min_m_s = 0.0;
    cfg->speed_max_m_s = 0.3;
    cfg->step_height_min_m = 0.03;
    cfg->step_height_max_m = 0.15;
    cfg->step_length_min_m = 0.0;
    cfg->step_length_max_m = 0.15;
    cfg->frequency_min_hz = 1.0;
    cfg->frequency_max_hz = 2.5;
    cfg->stand_height_m = 0.57;
    cfg->stand_x_m = 0.0;
    cfg->stand_y_m = 0.12;
    cfg->stand_ramp_s = 1.0;
    cfg->kp_nm_rad[0] = 400.0;
    cfg->kp_nm_rad[1] = 400.0;
    cfg->kp_nm_rad[2] = 400.0;
    cfg->kd_nm_s_rad[0] = 30.0;
    cfg->kd_nm_s_rad[1] = 30.0;
    cfg->kd_nm_s_rad[2] = 30.0;
    cfg->qd_filter_s = 0.01;
    cfg->joint_tau_max_nm = HYQ_TORQUE_LIMIT_NM;
    cfg->joint_limit_margin_rad = 0.0;
    cfg->trunk_roll_kp_nm_rad = 700.0;
    cfg->trunk_roll_kd_nm_s_rad = 70.0;
    cfg->trunk_pitch_kp_nm_rad = 700.0;
    cfg->trunk_pitch_kd_nm_s_rad = 70.0;
    cfg->trunk_mass_kg = 84.8;
    cfg->trunk_height_kd_n_s_m = 0.0;
    cfg->trunk_moment_lever_m = 0.3;
    cfg->heading_kp_m_s_rad = 0.3;
    cfg->touchdown_force_n = 50.0;
    cfg->impact_force_n = 40.0;
    cfg->liftoff_blank_s = 0.05;
    cfg->reflex_r_max_m = 0.13;
    cfg->reflex_theta0_deg = 135.0;
    cfg->reflex_beta_lo_deg = -90.0;
    cfg->reflex_beta_hi_deg = 120.0;
    cfg->reflex_t_ret_frac = 0.1;
    cfg->reflex_t_rfx_ratio = 1.0;
    cfg->reflex_t_rfx_min_s = 0.1;
    cfg->reflex_t_rfx_max_s = 1.0;
    cfg->reflex_min_lag_m = 0.01;
    terrain_default_config(&cfg->terrain);
    stepup_default_config(&cfg->stepup);
    cfg->safe_tilt_deg = 30.0;
    cfg->stale_timeout_s = 0.05;
    cfg->max_seq_gap = 50.0;
}

static int check_pair(double lo, double hi, const char *klo, const char *khi, char *err, size_t n)
{
    if (lo > hi) {
        set_err(err, n, "%s (%g) is above %s (%g)", klo, lo, khi, hi);
        return -EINVAL;
    }
    return 0;
}

int ctl_check_config(const ctl_config_t *cfg, char *err, size_t n)
{
    if (!cfg) {
        set_err(err, n, "no config");
        return -EINVAL;
    }
    for (int i = 0; i < N_KEYS; i++) {
        const cfg_key_t *k = &keys[i];
        if (k->type == KEY_BOOL) {
            int v = iget(cfg, k);
            if (v != 0 && v != 1) {
                set_err(err, n, "%s = %d: must be 0 or 1", k->key, v);
                return -EINVAL;
            }
        } else {
            double v = dget(cfg, k);
            if (!isfinite(v) || v < k->min || v > k->max) {
                set_err(err, n, "%s = %g: out of range [%g, %g]", k->key, v, k->min, k->max);
                return -EINVAL;
            }
        }
    }
    if (check_pair(cfg->speed_min_m_s, cfg->speed_max_m_s, "limits.speed_min_m_s",
                   "limits.speed_max_m_s", err, n) ||
        check_pair(cfg->step_height_min_m, cfg->step_height_max_m, "limits.step_height_min_m",
                   "limits.step_height_max_m", err, n) ||
        check_pair(cfg->step_length_min_m, cfg->step_length_max_m, "limits.step_length_min_m",
                   "limits.step_length_max_m", err, n) ||
        check_pair(cfg->frequency_min_hz, cfg->frequency_max_hz, "limits.frequency_min_hz",
                   "limits.frequency_max_hz", err, n)) {
        return -EINVAL;
    }
    /* The start-up gait must itself be a command the operator could give. */
    struct {
        double v, lo, hi;
        const char *key;
    } in_range[] = {
        {cfg->speed_m_s, cfg->speed_min_m_s, cfg->speed_max_m_s, "gait.speed_m_s"},
        {cfg->step_height_m, cfg->step_height_min_m, cfg->step_height_max_m, "gait.step_height_m"},
        {cfg->frequency_hz, cfg->frequency_min_hz, cfg->frequency_max_hz, "gait.frequency_hz"},
    };
    for (size_t i = 0; i < sizeof in_range / sizeof in_range[0]; i++) {
        if (in_range[i].v < in_range[i].lo || in_range[i].v > in_range[i].hi) {
            set_err(err, n, "%s = %g: outside its limits [%g, %g]", in_range[i].key, in_range[i].v,
                    in_range[i].lo, in_range[i].hi);
            return -EINVAL;
        }
    }
    if (check_pair(cfg->reflex_t_rfx_min_s, cfg->reflex_t_rfx_max_s, "reflex.t_rfx_min_s",
                   "reflex.t_rfx_max_s", err, n)) {
        return -EINVAL;
    }
    if (cfg->step_length_m != 0.0 && (cfg->step_length_m < cfg->step_length_min_m ||
                                      cfg->step_length_m > cfg->step_length_max_m)) {
        set_err(err, n, "gait.step_length_m = %g: outside its limits [%g, %g]", cfg->step_length_m,
                cfg->step_length_min_m, cfg->step_length_max_m);
        return -EINVAL;
    }
    if (cfg->max_seq_gap != floor(cfg->max_seq_gap)) {
        set_err(err, n, "safety.max_seq_gap = %g: must be a whole number", cfg->max_seq_gap);
        return -EINVAL;
    }
    return 0;
}

static const cfg_key_t *find_key(const char *name, size_t len)
{
    for (int i = 0; i < N_KEYS; i++) {
        if (strlen(keys[i].key) == len && memcmp(keys[i].key, name, len) == 0) {
            return &keys[i];
        }
    }
    return NULL;
}

static int is_space(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r';
}

int ctl_config_parse(ctl_config_t *cfg, const char *text, char *err, size_t n)
{
    if (!cfg || !text) {
        set_err(err, n, "no config or no text");
        return -EINVAL;
    }
    ctl_config_t tmp = *cfg; /* all or nothing */
    int line_no = 0;
    const char *p = text;
    while (*p) {
        line_no++;
        const char *eol = strchr(p, '\n');
        size_t len = eol ? (size_t)(eol - p) : strlen(p);
        char line[512];
        if (len >= sizeof line) {
            set_err(err, n, "line %d: too long", line_no);
            return -EINVAL;
        }
        memcpy(line, p, len);
        line[len] = '\0';
        p = eol ? eol + 1 : p + len;

        char *hash = strchr(line, '#');
        if (hash) {
            *hash = '\0';
        }
        char *s = line;
        while (is_space(*s)) {
            s++;
        }
        size_t sl = strlen(s);
        while (sl > 0 && is_space(s[sl - 1])) {
            s[--sl] = '\0';
        }
        if (sl == 0) {
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) {
            set_err(err, n, "line %d: expected 'key = value', got '%s'", line_no, s);
            return -EINVAL;
        }
        char *kend = eq;
        while (kend > s && is_space(kend[-1])) {
            kend--;
        }
        char *val = eq + 1;
        while (is_space(*val)) {
            val++;
        }
        const cfg_key_t *k = find_key(s, (size_t)(kend - s));
        if (!k) {
            *kend = '\0';
            set_err(err, n, "line %d: unknown key '%s'", line_no, s);
            return -EINVAL;
        }
        if (*val == '\0') {
            set_err(err, n, "line %d: %s: missing value", line_no, k->key);
            return -EINVAL;
        }
        errno = 0;
        char *end = NULL;
        double v = strtod(val, &end);
        if (errno != 0 || end == val || *end != '\0' || !isfinite(v)) {
            set_err(err, n, "line %d: %s: bad value '%s'", line_no, k->key, val);
            return -EINVAL;
        }
        if (k->type == KEY_BOOL) {
            if (v != 0.0 && v != 1.0) {
                set_err(err, n, "line %d: %s: bad value '%s' (0 or 1)", line_no, k->key, val);
                return -EINVAL;
            }
            *ifield(&tmp, k) = v != 0.0;
        } else {
            if (v < k->min || v > k->max) {
                set_err(err, n, "line %d: %s: bad value '%s' (range [%g, %g])", line_no, k->key,
                        val, k->min, k->max);
                return -EINVAL;
            }
            *dfield(&tmp, k) = v;
        }
    }
    int rc = ctl_check_config(&tmp, err, n);
    if (rc) {
        return rc;
    }
    *cfg = tmp;
    return 0;
}

/* snprintf into buf at *used, tracking the total length needed even past n. */
__attribute__((format(printf, 4, 5))) static void emit(char *buf, size_t n, size_t *used,
                                                       const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *dst = (buf && *used < n) ? buf + *used : NULL;
    size_t room = (buf && *used < n) ? n - *used : 0;
    int w = vsnprintf(dst, room, fmt, ap);
    va_end(ap);
    if (w > 0) {
        *used += (size_t)w;
    }
}

int ctl_config_format(const ctl_config_t *cfg, char *buf, size_t n)
{
    size_t used = 0;
    if (buf && n > 0) {
        buf[0] = '\0';
    }
    emit(buf, n, &used,
         "# hyqctl configuration: `key = value`, '#' starts a comment. Unknown keys and\n"
         "# out-of-range values are refused with the key named. Defaults: the paper's\n"
         "# experiment (Focchi et al., trot 0.1 m/s, Hs 9 cm, 1.7 Hz, r_max 13 cm, 135 deg).\n");
    const char *section = "";
    size_t section_len = 0;
    for (int i = 0; i < N_KEYS; i++) {
        const cfg_key_t *k = &keys[i];
        const char *dot = strchr(k->key, '.');
        size_t sl = dot ? (size_t)(dot - k->key) : 0;
        if (section_len != sl || strncmp(section, k->key, sl) != 0) {
            emit(buf, n, &used, "\n# ---- %.*s\n", (int)sl, k->key);
            section = k->key;
            section_len = sl;
        }
        if (k->type == KEY_BOOL) {
            emit(buf, n, &used, "# %s (0 or 1)\n%s = %d\n", k->doc, k->key, iget(cfg, k));
        } else {
            /* Shortest form that reads back to the same double: a file written from a config
             * parses to exactly that config. */
            double v = dget(cfg, k);
            char num[32];
            snprintf(num, sizeof num, "%.15g", v);
            if (strtod(num, NULL) != v) {
                snprintf(num, sizeof num, "%.17g", v);
            }
            emit(buf, n, &used, "# %s [%g, %g]\n%s = %s\n", k->doc, k->min, k->max, k->key, num);
        }
    }
    return used > (size_t)0x7fffffff ? 0x7fffffff : (int)used;
}
