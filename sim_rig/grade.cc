/* Trial grading from ground truth: see sim_rig/grade.h. */
#include "sim_rig/grade.h"

#include "sim_rig/sim_opts.h"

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
}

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
        const bool on_top =
            p[0] > g->obstacle_x_m && p[2] > g->obstacle_height_m + 0.5 * kFootRadius_m;
        if ((c.foot[leg] & HYQ_SIM_TOUCH_PLATFORM) && on_top) {
            g->last_surface[leg] = HYQ_SIM_TOUCH_PLATFORM;
        } else if (c.foot[leg] & HYQ_SIM_TOUCH_GROUND) {
            g->last_surface[leg] = HYQ_SIM_TOUCH_GROUND;
        }
        g->shank_contacts += onset(c.shank[leg], g->prev.shank[leg]);
        g->shank_platform_contacts += onset(c.shank[leg] & HYQ_SIM_TOUCH_PLATFORM,
                                            g->prev.shank[leg] & HYQ_SIM_TOUCH_PLATFORM);
        g->hip_contacts += onset(c.hip[leg], g->prev.hip[leg]);
        g->upper_leg_contacts += onset(c.upper_leg[leg], g->prev.upper_leg[leg]);
        if ((c.shank[leg] | c.hip[leg] | c.upper_leg[leg]) & HYQ_SIM_TOUCH_PLATFORM) {
            g->nonfoot_touched_platform = 1;
        }
        if ((c.hip[leg] | c.upper_leg[leg]) & HYQ_SIM_TOUCH_GROUND) {
            g->body_touched_ground = 1;
        }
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

extern "C" int hyq_grade_success(const hyq_grade_t *g)
{
    if (hyq_grade_fell(g)) {
        return 0;
    }
    return g->obstacle_height_m > 0.0 ? hyq_grade_feet_on_platform(g) == HYQ_N_LEGS : 1;
}

extern "C" int hyq_grade_write_json(const hyq_grade_t *g, int reflex_triggers, double wall_time_s,
                                    FILE *f)
{
    const double deg = 180.0 / M_PI;
    char clear[4][32];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        if (g->edge_passed[leg] && std::isfinite(g->edge_clearance_m[leg])) {
            std::snprintf(clear[leg], sizeof clear[leg], "%.5f", g->edge_clearance_m[leg]);
        } else {
            std::snprintf(clear[leg], sizeof clear[leg], "null");
        }
    }
    char first[4][96];
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        const double *p = g->first_platform_contact_m[leg];
        if (g->touched_platform[leg]) {
            std::snprintf(first[leg], sizeof first[leg], "[%.5f, %.5f, %.5f]", p[0], p[1], p[2]);
        } else {
            std::snprintf(first[leg], sizeof first[leg], "null");
        }
    }
    char domain[2048];
    const int dn =
        sim_opt_values_json(sim_opt_domain, sim_opt_domain_n, &g->cfg, domain, sizeof domain);
    if (dn < 0 || static_cast<size_t>(dn) >= sizeof domain) {
        return -1;
    }
    const char *tf[2] = {"false", "true"};
    const int r = std::fprintf(
        f,
        "{\"success\": %s, \"fell\": %s, \"feet_on_platform\": %d, \"reflex_triggers\": %d, "
        "\"shank_contacts\": %d, \"shank_platform_contacts\": %d, \"hip_contacts\": %d, "
        "\"upper_leg_contacts\": %d, \"trunk_contacts\": %d, \"nonfoot_touched_platform\": %s, "
        "\"trunk_touched_ground\": %s, \"trunk_touched_platform\": %s, "
        "\"max_abs_pitch_deg\": %.3f, \"max_abs_roll_deg\": %.3f, \"distance_m\": %.4f, "
        "\"sim_time_s\": %.3f, \"wall_time_s\": %.3f, "
        "\"edge_clearance_m\": {\"LF\": %s, \"RF\": %s, \"LH\": %s, \"RH\": %s}, "
        "\"last_surface\": {\"LF\": %d, \"RF\": %d, \"LH\": %d, \"RH\": %d}, "
        "\"min_trunk_height_m\": %.4f, \"collapsed\": %s, "
        "\"obstacle_height_m\": %.4f, \"obstacle_x_m\": %.4f, \"start_x_m\": %.5f, "
        "\"first_platform_contact_m\": {\"LF\": %s, \"RF\": %s, \"LH\": %s, \"RH\": %s}, %s, "
        "\"refused_joint_cmds\": %lld}\n",
        tf[hyq_grade_success(g)], tf[hyq_grade_fell(g)], hyq_grade_feet_on_platform(g),
        reflex_triggers, g->shank_contacts, g->shank_platform_contacts, g->hip_contacts,
        g->upper_leg_contacts, g->trunk_contacts, tf[g->nonfoot_touched_platform != 0],
        tf[g->trunk_touched_ground != 0], tf[g->trunk_touched_platform != 0],
        g->max_abs_pitch_rad * deg, g->max_abs_roll_rad * deg, g->trunk_x_m - g->start_trunk_x_m,
        g->sim_time_s, wall_time_s, clear[0], clear[1], clear[2], clear[3], g->last_surface[0],
        g->last_surface[1], g->last_surface[2], g->last_surface[3],
        std::isfinite(g->min_trunk_height_m) ? g->min_trunk_height_m : 0.0,
        tf[g->min_trunk_height_m < HYQ_GRADE_MIN_TRUNK_HEIGHT_M], g->obstacle_height_m,
        g->obstacle_x_m, g->start_trunk_x_m, first[0], first[1], first[2], first[3], domain,
        static_cast<long long>(g->refused_joint_cmds));
    return r < 0 ? -1 : 0;
}
