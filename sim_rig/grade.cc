/* Trial grading from ground truth: see sim_rig/grade.h. */
#include "sim_rig/grade.h"

#include "sim_rig/sim_opts.h"

#include "hyq_event_t.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace
{
constexpr double kFootRadius_m = 0.02175;

void roll_pitch(const double q[4], double *roll, double *pitch)
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    *roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    const double s = std::max(-1.0, std::min(1.0, 2.0 * (w * y - z * x)));
    *pitch = std::asin(s);
}

int onset(uint8_t now, uint8_t before)
{
    return now && !before ? 1 : 0;
}
} // namespace

extern "C" double hyq_grade_sphere_edge_clearance(const double c[3], double r, double edge_x,
                                                  double edge_z, double half_width)
{
    const double y = std::max(-half_width, std::min(half_width, c[1]));
    const double dx = c[0] - edge_x, dy = c[1] - y, dz = c[2] - edge_z;
    return std::sqrt(dx * dx + dy * dy + dz * dz) - r;
}

extern "C" void hyq_grade_init(hyq_grade_t *g, const hyq_sim_t *sim)
{
    std::memset(g, 0, sizeof *g);
    const hyq_sim_config_t *c = hyq_sim_get_config(sim);
    g->cfg = *c;
    g->obstacle_height_m = c->obstacle_height_m;
    g->obstacle_x_m = c->obstacle_distance_m;
    g->obstacle_half_width_m = 0.5 * c->obstacle_width_m;
    g->obstacle_length_m = c->obstacle_length_m;
    g->min_trunk_height_m = INFINITY;
    hyq_sim_truth_t t;
    hyq_sim_get_truth(sim, &t);
    g->start_trunk_x_m = t.trunk_pos_m[0];
    g->trunk_x_m = t.trunk_pos_m[0];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        g->edge_clearance_m[leg] = INFINITY;
    }
    hyq_sim_get_contacts(sim, &g->prev);
    g->min_trunk_z_m = 1e9;
    g->fell_t_s = -1.0;
    g->up4_t_s = g->back_t_s = g->walk_t_s = -1.0;
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        g->up_t_s[leg] = -1.0;
    }
    g->pending = t;
    g->pending_c = g->prev;
    evg_init(&g->evg);
    double fz[HYQ_N_LEGS], ff[HYQ_N_LEGS];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        const double *f = &t.foot_force_n[3 * leg];
        fz[leg] = t.foot_pos_m[3 * leg + 2];
        ff[leg] = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    }
    evg_truth(&g->evg, t.utime, t.foot_contact, t.foot_face, t.foot_wall, fz, ff);
}

namespace
{
constexpr double kRad2Deg = 57.29577951308232;

/* Foot centre over the platform top (not in front of it, not below its top surface), in the
 * platform's frame. */
bool on_top_sample(const hyq_grade_t *g, const double *world)
{
    double p[3];
    hyq_sim_platform_point(&g->cfg, world, p);
    return g->obstacle_height_m > 0.0 && p[0] > g->obstacle_x_m &&
           p[0] < g->obstacle_x_m + g->obstacle_length_m && p[2] > g->obstacle_height_m - 0.005;
}

/* The operator's trot is in use: no step-up, the commanded gait within 2 %. */
bool trot_is_back(const hyq_grade_t *g)
{
    const hyq_ctl_status_t &m = g->ctl;
    auto near = [](double a, double b) { return std::fabs(a - b) <= 0.02 * std::fabs(b); };
    return g->have_ctl && !m.stepup_active && near(m.freq_in_use_hz, m.frequency_hz) &&
           near(m.speed_in_use_m_s, m.speed_m_s);
}

/* The walk-on: from the fourth foot first on the top, then from the operator's trot back (the
 * negotiation walks at its own speed, stepup.speed_min/max), 10 s and 1 m in that trot (see
 * HYQ_GRADE_WALK_S). */
void walk_on(hyq_grade_t *g, double t_s, const hyq_sim_truth_t *t)
{
    if (g->obstacle_height_m <= 0.0 || g->walk_t_s >= 0.0) {
        return;
    }
    if (g->up4_t_s < 0.0) {
        for (int l = 0; l < HYQ_N_LEGS; ++l) {
            if (g->up_t_s[l] < 0.0) {
                return;
            }
        }
        g->up4_t_s = t_s;
    }
    if (g->back_t_s < 0.0) {
        if (!trot_is_back(g)) {
            return;
        }
        g->back_t_s = t_s;
        g->back_x_m = t->trunk_pos_m[0];
    }
    if (t_s - g->back_t_s >= HYQ_GRADE_WALK_S &&
        t->trunk_pos_m[0] - g->back_x_m >= HYQ_GRADE_WALK_M) {
        g->walk_t_s = t_s;
        g->walk_x_m = t->trunk_pos_m[0];
        g->walk_trot_back = trot_is_back(g); /* and still in it at the end */
    }
}

/* One sample the controller acted on: attitude, falls, shank onsets, feet on the top. */
void take_sample(hyq_grade_t *g, const hyq_sim_truth_t *t, const hyq_sim_contacts_t *c)
{
    const double t_s = static_cast<double>(t->utime) * 1e-6;
    double roll, pitch;
    roll_pitch(t->trunk_quat_wxyz, &roll, &pitch);
    g->roll_deg = roll * kRad2Deg;
    g->pitch_deg = pitch * kRad2Deg;
    g->min_trunk_z_m = std::min(g->min_trunk_z_m, t->trunk_pos_m[2]);
    const bool body = c->trunk || t->body_contact;
    if (!g->sample_fell &&
        (std::fabs(g->roll_deg) > 30.0 || std::fabs(g->pitch_deg) > 30.0 || body)) {
        g->sample_fell = 1;
        g->fell_t_s = t_s;
    }
    for (int l = 0; l < HYQ_N_LEGS; ++l) {
        const double *p = &t->foot_pos_m[3 * l];
        double pp[3]; /* in the platform's frame: x along the approach */
        hyq_sim_platform_point(&g->cfg, p, pp);
        const uint8_t shank = c->shank[l] != 0;
        if (shank && !g->shank_prev[l]) {
            g->shank_per_leg[l]++;
        }
        g->shank_prev[l] = shank;
        const bool touching = c->foot[l] != 0;
        if (touching && on_top_sample(g, p) && g->up_t_s[l] < 0.0) {
            g->up_t_s[l] = t_s;
        }
        if (!touching && !g->in_air[l]) {
            g->in_air[l] = 1;
            g->swing_start_x_m[l] = pp[0];
        } else if (touching && g->in_air[l]) {
            g->in_air[l] = 0;
            /* a step that starts and ends well on the top: walking on the platform */
            if (on_top_sample(g, p) && g->swing_start_x_m[l] > g->obstacle_x_m + 0.05) {
                g->top_step_sum_m += pp[0] - g->swing_start_x_m[l];
                g->top_steps++;
            }
        }
    }
    walk_on(g, t_s, t);
}
} // namespace

extern "C" void hyq_grade_status(hyq_grade_t *g, const hyq_ctl_status_t *m)
{
    evg_status(&g->evg, m->utime, m->swing, m->alpha_rad, m->reflex_active);
    g->ctl = *m;
    g->have_ctl = 1;
}

extern "C" int hyq_grade_event(hyq_grade_t *g, int64_t t_us, int32_t kind, int leg)
{
    if (kind == HYQ_EVENT_T_KIND_REFLEX_START) {
        int ok = evg_event(&g->evg, t_us, kind, leg);
        g->reflex_triggers++;
        if (leg >= 0 && leg < HYQ_N_LEGS) {
            g->reflex_per_leg[leg]++;
        }
        if (!ok && g->up4_t_s >= 0.0 && static_cast<double>(t_us) * 1e-6 >= g->up4_t_s) {
            g->walk_false++;
        }
        return ok;
    }
    if (kind == HYQ_EVENT_T_KIND_TOUCHDOWN) {
        g->touchdowns++;
    } else if (kind == HYQ_EVENT_T_KIND_SAFE_STATE) {
        g->safe_state = 1;
    }
    return evg_event(&g->evg, t_us, kind, leg);
}

extern "C" double hyq_grade_fell_time_s(const hyq_grade_t *g)
{
    return g->sample_fell ? g->fell_t_s : -1.0;
}

namespace
{
/* One leg's truth after a step: first platform contact, edge clearance, last surface, contact
 * onsets of its parts. */
void grade_leg(hyq_grade_t *g, int leg, const hyq_sim_truth_t &t, const hyq_sim_contacts_t &c)
{
    double p[3];
    hyq_sim_platform_point(&g->cfg, &t.foot_pos_m[3 * leg], p);
    if ((c.foot[leg] & HYQ_SIM_TOUCH_PLATFORM) && !g->touched_platform[leg]) {
        g->touched_platform[leg] = 1;
        std::memcpy(g->first_platform_contact_m[leg], &t.foot_pos_m[3 * leg],
                    sizeof g->first_platform_contact_m[leg]);
    }
    if (g->obstacle_height_m > 0.0 &&
        std::fabs(p[0] - g->obstacle_x_m) <= HYQ_GRADE_EDGE_WINDOW_M) {
        const double d = hyq_grade_sphere_edge_clearance(
            p, kFootRadius_m, g->obstacle_x_m, g->obstacle_height_m, g->obstacle_half_width_m);
        g->edge_clearance_m[leg] = std::min(g->edge_clearance_m[leg], d);
        g->edge_passed[leg] = 1;
    }
    /* Platform wins if a foot touches both in one period (standing on the edge line). A
     * foot on the platform counts only on its top: centre beyond the face and above the top
     * (within the penetration allowed); one pressed against the face keeps its last
     * surface, since it has not stepped up. */
    const bool on_top = p[0] > g->obstacle_x_m && p[2] > g->obstacle_height_m + 0.5 * kFootRadius_m;
    if ((c.foot[leg] & HYQ_SIM_TOUCH_PLATFORM) && on_top) {
        g->last_surface[leg] = HYQ_SIM_TOUCH_PLATFORM;
    } else if (c.foot[leg] & HYQ_SIM_TOUCH_GROUND) {
        g->last_surface[leg] = HYQ_SIM_TOUCH_GROUND;
    }
    g->shank_contacts += onset(c.shank[leg], g->prev.shank[leg]);
    g->shank_platform_contacts +=
        onset(c.shank[leg] & HYQ_SIM_TOUCH_PLATFORM, g->prev.shank[leg] & HYQ_SIM_TOUCH_PLATFORM);
    g->hip_contacts += onset(c.hip[leg], g->prev.hip[leg]);
    g->upper_leg_contacts += onset(c.upper_leg[leg], g->prev.upper_leg[leg]);
    if ((c.shank[leg] | c.hip[leg] | c.upper_leg[leg]) & HYQ_SIM_TOUCH_PLATFORM) {
        g->nonfoot_touched_platform = 1;
    }
    if ((c.hip[leg] | c.upper_leg[leg]) & HYQ_SIM_TOUCH_GROUND) {
        g->body_touched_ground = 1;
    }
}
} // namespace

extern "C" void hyq_grade_update(hyq_grade_t *g, const hyq_sim_t *sim)
{
    hyq_sim_truth_t t;
    hyq_sim_contacts_t c;
    hyq_sim_stats_t st;
    hyq_sim_get_truth(sim, &t);
    hyq_sim_get_contacts(sim, &c);
    hyq_sim_get_stats(sim, &st);
    g->sim_time_s = st.sim_time_s;
    g->refused_joint_cmds = st.refused_joint_cmds;
    g->trunk_x_m = t.trunk_pos_m[0];
    double roll, pitch;
    roll_pitch(t.trunk_quat_wxyz, &roll, &pitch);
    g->max_abs_roll_rad = std::max(g->max_abs_roll_rad, std::fabs(roll));
    g->max_abs_pitch_rad = std::max(g->max_abs_pitch_rad, std::fabs(pitch));
    double tp[3];
    hyq_sim_platform_point(&g->cfg, t.trunk_pos_m, tp);
    const bool over_top = g->obstacle_height_m > 0.0 && tp[0] >= g->obstacle_x_m &&
                          tp[0] <= g->obstacle_x_m + g->obstacle_length_m &&
                          std::fabs(tp[1]) <= g->obstacle_half_width_m;
    g->min_trunk_height_m =
        std::min(g->min_trunk_height_m, tp[2] - (over_top ? g->obstacle_height_m : 0.0));

    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        grade_leg(g, leg, t, c);
    }
    g->trunk_contacts += onset(c.trunk, g->prev.trunk);
    if (c.trunk & HYQ_SIM_TOUCH_GROUND) {
        g->trunk_touched_ground = 1;
    }
    if (c.trunk & HYQ_SIM_TOUCH_PLATFORM) {
        g->trunk_touched_platform = 1;
        g->nonfoot_touched_platform = 1;
    }
    g->prev = c;

    /* The state before this step (the one the controller acted on), then the fall as the
     * truth up to now says, at that sample's time. */
    take_sample(g, &g->pending, &g->pending_c);
    if (hyq_grade_fell(g) && !g->sample_fell) {
        g->sample_fell = 1;
        g->fell_t_s = static_cast<double>(g->pending.utime) * 1e-6;
    }
    g->pending = t;
    g->pending_c = c;
    double fz[HYQ_N_LEGS], ff[HYQ_N_LEGS];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        const double *f = &t.foot_force_n[3 * leg];
        fz[leg] = t.foot_pos_m[3 * leg + 2];
        ff[leg] = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    }
    evg_truth(&g->evg, t.utime, t.foot_contact, t.foot_face, t.foot_wall, fz, ff);
}

extern "C" int hyq_grade_feet_on_platform(const hyq_grade_t *g)
{
    int n = 0;
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        n += g->last_surface[leg] == HYQ_SIM_TOUCH_PLATFORM;
    }
    return n;
}

extern "C" int hyq_grade_fell(const hyq_grade_t *g)
{
    return g->trunk_touched_ground || g->trunk_touched_platform || g->body_touched_ground ||
           g->max_abs_roll_rad > HYQ_GRADE_MAX_TILT_RAD ||
           g->max_abs_pitch_rad > HYQ_GRADE_MAX_TILT_RAD ||
           g->min_trunk_height_m < HYQ_GRADE_MIN_TRUNK_HEIGHT_M;
}

extern "C" int hyq_grade_stepped_up(const hyq_grade_t *g)
{
    if (hyq_grade_fell(g)) {
        return 0;
    }
    return g->obstacle_height_m > 0.0 ? hyq_grade_feet_on_platform(g) == HYQ_N_LEGS : 1;
}

extern "C" int hyq_grade_walked_on(const hyq_grade_t *g)
{
    return g->obstacle_height_m > 0.0 && g->walk_t_s >= 0.0;
}

namespace
{
double walk_speed(const hyq_grade_t *g)
{
    double dt = g->walk_t_s - g->back_t_s;
    return g->walk_t_s >= 0.0 && dt > 0.0 ? (g->walk_x_m - g->back_x_m) / dt : std::nan("");
}

bool walk_speed_ok(const hyq_grade_t *g)
{
    double v = walk_speed(g), cmd = g->ctl.speed_m_s;
    return g->have_ctl && std::isfinite(v) &&
           std::fabs(v - cmd) <= std::max(HYQ_GRADE_SPEED_TOL * std::fabs(cmd), 0.01);
}
} // namespace

extern "C" int hyq_grade_success(const hyq_grade_t *g)
{
    if (!hyq_grade_stepped_up(g)) {
        return 0;
    }
    if (g->obstacle_height_m <= 0.0) {
        return 1;
    }
    return hyq_grade_walked_on(g) && walk_speed_ok(g) && g->walk_trot_back && g->walk_false == 0 &&
           !g->safe_state;
}

namespace
{
void leg_object(jw_t *w, const char *key, const char *fmt, const double v[HYQ_N_LEGS],
                const uint8_t valid[HYQ_N_LEGS])
{
    jw_obj(w, key);
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        if (valid[leg]) {
            jw_num(w, hyq_leg_name(leg), fmt, v[leg]);
        } else {
            jw_null(w, hyq_leg_name(leg));
        }
    }
    jw_obj_end(w);
}

void int_array(jw_t *w, const char *key, const int v[HYQ_N_LEGS])
{
    jw_arr(w, key);
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        jw_int(w, nullptr, v[leg]);
    }
    jw_arr_end(w);
}
} // namespace

extern "C" void hyq_grade_json(const hyq_grade_t *g, double wall_time_s, jw_t *w)
{
    const double deg = 180.0 / M_PI;
    jw_bool(w, "success", hyq_grade_success(g));
    jw_bool(w, "fell", hyq_grade_fell(g));
    jw_int(w, "feet_on_platform", hyq_grade_feet_on_platform(g));
    jw_int(w, "reflex_triggers", g->reflex_triggers);
    jw_int(w, "shank_contacts", g->shank_contacts);
    jw_int(w, "shank_platform_contacts", g->shank_platform_contacts);
    jw_int(w, "hip_contacts", g->hip_contacts);
    jw_int(w, "upper_leg_contacts", g->upper_leg_contacts);
    jw_int(w, "trunk_contacts", g->trunk_contacts);
    jw_bool(w, "nonfoot_touched_platform", g->nonfoot_touched_platform);
    jw_bool(w, "trunk_touched_ground", g->trunk_touched_ground);
    jw_bool(w, "trunk_touched_platform", g->trunk_touched_platform);
    jw_num(w, "max_abs_pitch_deg", "%.3f", g->max_abs_pitch_rad * deg);
    jw_num(w, "max_abs_roll_deg", "%.3f", g->max_abs_roll_rad * deg);
    jw_num(w, "distance_m", "%.4f", g->trunk_x_m - g->start_trunk_x_m);
    jw_num(w, "sim_time_s", "%.3f", g->sim_time_s);
    jw_num(w, "wall_time_s", "%.3f", wall_time_s);
    uint8_t clear_ok[HYQ_N_LEGS];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        clear_ok[leg] = g->edge_passed[leg] && std::isfinite(g->edge_clearance_m[leg]);
    }
    leg_object(w, "edge_clearance_m", "%.5f", g->edge_clearance_m, clear_ok);
    jw_obj(w, "last_surface");
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        jw_int(w, hyq_leg_name(leg), g->last_surface[leg]);
    }
    jw_obj_end(w);
    jw_num(w, "min_trunk_height_m", "%.4f",
           std::isfinite(g->min_trunk_height_m) ? g->min_trunk_height_m : 0.0);
    jw_bool(w, "collapsed", g->min_trunk_height_m < HYQ_GRADE_MIN_TRUNK_HEIGHT_M);
    jw_num(w, "obstacle_height_m", "%.4f", g->obstacle_height_m);
    jw_num(w, "obstacle_x_m", "%.4f", g->obstacle_x_m);
    jw_num(w, "start_x_m", "%.5f", g->start_trunk_x_m);
    jw_obj(w, "first_platform_contact_m");
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        if (!g->touched_platform[leg]) {
            jw_null(w, hyq_leg_name(leg));
            continue;
        }
        jw_arr(w, hyq_leg_name(leg));
        for (int i = 0; i < 3; ++i) {
            jw_num(w, nullptr, "%.5f", g->first_platform_contact_m[leg][i]);
        }
        jw_arr_end(w);
    }
    jw_obj_end(w);
    sim_opt_values_jw(sim_opt_domain, sim_opt_domain_n, &g->cfg, w);
    jw_int(w, "refused_joint_cmds", static_cast<long long>(g->refused_joint_cmds));
    /* the sample part */
    int_array(w, "reflex_per_leg", g->reflex_per_leg);
    int_array(w, "shank_per_leg", g->shank_per_leg);
    jw_bool(w, "safe_state", g->safe_state);
    jw_num(w, "min_trunk_z_m", "%.4f", g->min_trunk_z_m);
    jw_arr(w, "up_time_s");
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        jw_num(w, nullptr, "%.3f", g->up_t_s[leg]);
    }
    jw_arr_end(w);
    jw_int(w, "platform_steps", g->top_steps);
    jw_num(w, "platform_step_length_m", "%.4f",
           g->top_steps ? g->top_step_sum_m / g->top_steps : 0.0);
    jw_int(w, "touchdowns", g->touchdowns);
    evg_t done = g->evg; /* impacts still waiting are missed now */
    evg_finish(&done);
    evg_json(&done, w);
    jw_bool(w, "stepped_up", hyq_grade_stepped_up(g));
    jw_obj(w, "walk_on");
    jw_num(w, "up4_t_s", "%.3f", g->up4_t_s);
    jw_num(w, "back_t_s", "%.3f", g->back_t_s);
    jw_bool(w, "done", hyq_grade_walked_on(g));
    jw_num(w, "duration_s", "%.3f", g->walk_t_s >= 0.0 ? g->walk_t_s - g->back_t_s : std::nan(""));
    jw_num(w, "distance_m", "%.4f", g->walk_t_s >= 0.0 ? g->walk_x_m - g->back_x_m : std::nan(""));
    jw_num(w, "speed_m_s", "%.4f", walk_speed(g));
    jw_num(w, "speed_cmd_m_s", "%.4f", g->have_ctl ? g->ctl.speed_m_s : std::nan(""));
    jw_bool(w, "speed_ok", walk_speed_ok(g));
    jw_bool(w, "trot_back", g->walk_trot_back);
    jw_int(w, "false_reflexes", g->walk_false);
    jw_obj_end(w);
}

extern "C" int hyq_grade_write_json(const hyq_grade_t *g, double wall_time_s, FILE *f)
{
    char buf[16384];
    jw_t w;
    jw_begin(&w, buf, sizeof buf);
    hyq_grade_json(g, wall_time_s, &w);
    if (jw_end(&w) != 0) {
        return -1;
    }
    return std::fprintf(f, "%s\n", buf) < 0 ? -1 : 0;
}
