/* HyQ in ODE: 13 rigid bodies from the URDF table, valve model, sensors, terrain.
 * See sim_rig/README.md for the choices and the measured figures. */
#include "sim_rig/sim.h"

#include "robot/hyq_urdf.h"

#include <ode/ode.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

namespace
{

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

/* ---- The URDF, as a table (robot/hyq_urdf.h) ---------------------------------------------- */
using urdf_inertial_t = hyq_urdf_inertial_t;
using urdf_joint_t = hyq_urdf_joint_t;
using urdf_leg_t = hyq_urdf_leg_t;
const urdf_inertial_t &urdf_trunk = hyq_urdf_trunk;
const urdf_leg_t *const urdf_legs = hyq_urdf_legs;

constexpr double kGravity_m_s2 = 9.81;
constexpr double kFootRadius_m = 0.02175;
constexpr double kShankRadius_m = 0.02;
/* Shank capsule axis from the knee to 0.31 m: it stops short of the foot sphere (centre at
 * 0.341 m) so that a foot on an edge is not also counted as a shank contact. */
constexpr double kShankAxisLength_m = 0.31;
constexpr double kUpperLegRadius_m = 0.03;
constexpr double kHipRadius_m = 0.05;
/* Trunk box: see README (HAA axes at x +-0.3735, y +-0.207; housings beyond). */
constexpr double kTrunkBox_m[3] = {1.0, 0.4, 0.2};
constexpr double kTrunkBoxZ_m = -0.0082; /* the URDF's trunk collision origin */
constexpr int kMaxContactsPerPair = 4;   /* the most a config may ask for */
/* Every robot geom (1 trunk + 4 x 4 leg parts) against both terrain geoms, 4 points each. */
constexpr int kMaxContacts = (1 + 4 * HYQ_N_LEGS) * 2 * kMaxContactsPerPair;

enum part_kind {
    PART_TRUNK,
    PART_HIP,
    PART_UPPER,
    PART_SHANK,
    PART_FOOT,
    PART_GROUND,
    PART_PLATFORM
};
struct geom_tag {
    int kind;
    int leg;
};

/* Deterministic, portable random numbers (xoshiro256**, seeded by splitmix64). */
struct rng_t {
    uint64_t s[4];
    void seed(uint64_t x)
    {
        for (auto &v : s) {
            x += 0x9e3779b97f4a7c15ULL;
            uint64_t z = x;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
            v = z ^ (z >> 31);
        }
    }
    static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    uint64_t next()
    {
        uint64_t r = rotl(s[1] * 5, 7) * 9;
        uint64_t t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = rotl(s[3], 45);
        return r;
    }
    double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
    /* Box-Muller, both values of a pair used (the second is kept for the next call). */
    double spare = 0.0;
    bool has_spare = false;
    double gauss(double sigma)
    {
        if (!(sigma > 0.0)) {
            return 0.0;
        }
        if (has_spare) {
            has_spare = false;
            return sigma * spare;
        }
        double u1 = uniform();
        const double u2 = uniform();
        if (u1 < 1e-300) {
            u1 = 1e-300;
        }
        const double r = std::sqrt(-2.0 * std::log(u1));
        spare = r * std::sin(2.0 * M_PI * u2);
        has_spare = true;
        return sigma * r * std::cos(2.0 * M_PI * u2);
    }
};

Matrix3d rpy_matrix(const double rpy[3])
{
    /* URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll). */
    return (Eigen::AngleAxisd(rpy[2], Vector3d::UnitZ()) *
            Eigen::AngleAxisd(rpy[1], Vector3d::UnitY()) *
            Eigen::AngleAxisd(rpy[0], Vector3d::UnitX()))
        .toRotationMatrix();
}

struct frame_t {
    Matrix3d R = Matrix3d::Identity();
    Vector3d p = Vector3d::Zero();
};

frame_t child_frame(const frame_t &parent, const urdf_joint_t &j, double q_rad)
{
    frame_t f;
    f.R = parent.R * rpy_matrix(j.rpy_rad) *
          Eigen::AngleAxisd(q_rad, Vector3d(j.axis[0], j.axis[1], j.axis[2])).toRotationMatrix();
    f.p = parent.p + parent.R * Vector3d(j.xyz_m[0], j.xyz_m[1], j.xyz_m[2]);
    return f;
}

/* Link frames of the robot for a trunk frame and joint angles. */
struct robot_frames_t {
    frame_t trunk;
    frame_t link[HYQ_N_LEGS][3];
    Vector3d foot[HYQ_N_LEGS];
};

robot_frames_t robot_fk(const frame_t &trunk, const double q_rad[HYQ_N_JOINTS])
{
    robot_frames_t fr;
    fr.trunk = trunk;
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        frame_t f = trunk;
        for (int j = 0; j < 3; ++j) {
            f = child_frame(f, urdf_legs[leg].joint[j], q_rad[3 * leg + j]);
            fr.link[leg][j] = f;
        }
        const double *x = urdf_legs[leg].foot.xyz_m;
        fr.foot[leg] = f.p + f.R * Vector3d(x[0], x[1], x[2]);
    }
    return fr;
}

Vector3d com_of(const urdf_inertial_t &in)
{
    return Vector3d(in.com_m[0], in.com_m[1], in.com_m[2]);
}

void to_ode_matrix(const Matrix3d &R, dMatrix3 out)
{
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            out[4 * r + c] = R(r, c);
        }
        out[4 * r + 3] = 0.0;
    }
}

Matrix3d from_ode_matrix(const dReal *m)
{
    Matrix3d R;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            R(r, c) = m[4 * r + c];
        }
    }
    return R;
}

Vector3d v3(const dReal *v)
{
    return Vector3d(v[0], v[1], v[2]);
}

bool finite_all(const double *v, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!std::isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

std::once_flag ode_init_once;

/* The trunk's inertial with the payload box fixed to it (mass, COM and inertia about the new COM,
 * by the parallel-axis theorem); the URDF's, unchanged, without a payload. */
urdf_inertial_t trunk_inertial(const hyq_sim_config_t &c)
{
    if (!(c.payload_kg > 0.0)) {
        return urdf_trunk;
    }
    const double mt = urdf_trunk.mass_kg, mp = c.payload_kg, m = mt + mp;
    const Vector3d ct = com_of(urdf_trunk);
    const Vector3d cp = ct + Vector3d(c.payload_x_m, c.payload_y_m, c.payload_z_m);
    const Vector3d cm = (mt * ct + mp * cp) / m;
    const double *I = urdf_trunk.inertia; /* ixx ixy ixz iyy iyz izz */
    Matrix3d it;
    it << I[0], I[1], I[2], I[1], I[3], I[4], I[2], I[4], I[5];
    const double b[3] = {HYQ_SIM_PAYLOAD_BOX_X_M, HYQ_SIM_PAYLOAD_BOX_Y_M, HYQ_SIM_PAYLOAD_BOX_Z_M};
    const Matrix3d ip = Eigen::Vector3d(mp / 12.0 * (b[1] * b[1] + b[2] * b[2]),
                                        mp / 12.0 * (b[0] * b[0] + b[2] * b[2]),
                                        mp / 12.0 * (b[0] * b[0] + b[1] * b[1]))
                            .asDiagonal();
    auto shift = [](double mass, const Vector3d &d) {
        return Matrix3d(mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose()));
    };
    const Matrix3d ic = it + shift(mt, ct - cm) + ip + shift(mp, cp - cm);
    urdf_inertial_t out;
    out.mass_kg = m;
    for (int i = 0; i < 3; ++i) {
        out.com_m[i] = cm[i];
    }
    const double in[6] = {ic(0, 0), ic(0, 1), ic(0, 2), ic(1, 1), ic(1, 2), ic(2, 2)};
    std::memcpy(out.inertia, in, sizeof in);
    return out;
}

} // namespace

struct hyq_sim {
    hyq_sim_config_t cfg;
    dWorldID world = nullptr;
    dSpaceID robot_space = nullptr;
    dSpaceID terrain_space = nullptr;
    dJointGroupID contact_group = nullptr;
    dBodyID trunk = nullptr;
    dBodyID body[HYQ_N_LEGS][3] = {};
    dJointID hinge[HYQ_N_JOINTS] = {};
    std::array<geom_tag, 32> tags{};
    int n_tags = 0;

    /* Per physics substep, contact bookkeeping. */
    std::array<dJointFeedback, kMaxContacts> feedback{};
    std::array<int, kMaxContacts> contact_tag{};     /* robot part index into tags */
    std::array<int, kMaxContacts> contact_terrain{}; /* PART_GROUND or PART_PLATFORM */
    int n_contacts = 0;
    double soft_erp = 0.0;
    double soft_cfm = 0.0;

    Vector3d axis_child[HYQ_N_JOINTS];  /* hinge axis in the child's and the parent's body */
    Vector3d axis_parent[HYQ_N_JOINTS]; /* frames, at creation (joint error check) */
    double valve_alpha = 1.0;           /* lag update factor per physics step */
    double q_rad[HYQ_N_JOINTS] = {};    /* hinge angles and rates after the last physics step */
    double qd_rad_s[HYQ_N_JOINTS] = {}; /* (read once: each read is an atan2 in ODE) */
    double tau_applied_nm[HYQ_N_JOINTS] = {};

    /* Sample (after the last step). */
    int64_t steps = 0;
    int64_t refused = 0;
    hyq_state_t state{};
    hyq_sim_contacts_t contacts{};
    hyq_sim_contacts_t contacts_acc{};
    double foot_force_n[HYQ_N_LEGS][3] = {};
    double contact_fz_sum_n = 0.0;
    double foot_pen_m = 0.0;
    double max_foot_pen_m = 0.0;
    double trunk_vel_prev[3] = {};
    double total_mass_kg = 0.0;
    double start_x_m = 0.0;
    double stand_height_m = 0.0;
    rng_t rng_noise{};
    /* Noise sds in use: the config's times noise_scale (q, qd, tau, imu angle, gyro, acc). */
    double sd_q = 0.0, sd_qd = 0.0, sd_tau = 0.0, sd_angle = 0.0, sd_gyro = 0.0, sd_acc = 0.0;
    urdf_inertial_t trunk_in{}; /* the trunk body's inertial: the URDF's, plus the payload */
    bool imu_off_com = false;   /* payload: the IMU (URDF COM) is not the body's COM */
    Vector3d imu_rel = Vector3d::Zero(); /* the IMU from the body's COM, body axes */

    void read_joints();
    void collide();
    void physics_step(const hyq_cmd_t *cmd, const bool refused_joint[HYQ_N_JOINTS]);
    void sample();
};

extern "C" void hyq_sim_config_default(hyq_sim_config_t *c)
{
    std::memset(c, 0, sizeof *c);
    c->control_period_s = 0.001;
    c->physics_substeps = 1;
    c->obstacle_height_m = 0.0;
    c->obstacle_distance_m = 1.0;
    c->obstacle_width_m = 2.0;
    c->obstacle_length_m = 5.0;
    c->obstacle_yaw_deg = 0.0;
    c->friction_mu = 0.8;
    c->contact_stiffness_n_m = 5e5;
    c->contact_damping_n_s_m = 2e3;
    c->valve_time_constant_s = 0.005;
    c->torque_limit_nm = HYQ_TORQUE_LIMIT_NM;
    c->safe_damping_nm_s_rad = 50.0;
    c->joint_viscous_nm_s_rad = 0.1;
    c->payload_kg = 0.0;
    c->payload_x_m = 0.0;
    c->payload_y_m = 0.0;
    c->payload_z_m = 0.0;
    c->start_x_m = 0.0;
    c->start_x_jitter_m = 0.0;
    c->start_drop_m = 0.0;
    c->seed = 1;
    c->noise_scale = 1.0;
    c->noise_q_rad = 1e-4;
    c->noise_qd_rad_s = 5e-3;
    c->noise_tau_nm = 0.5;
    c->noise_imu_angle_rad = 1e-3;
    c->noise_gyro_rad_s = 5e-3;
    c->noise_acc_m_s2 = 0.05;
    c->ode_solver = HYQ_SIM_SOLVER_STEP;
    c->quickstep_iterations = 20;
    c->quickstep_sor = 1.3;
    c->ode_space = HYQ_SIM_SPACE_SIMPLE;
    c->max_contacts_per_pair = kMaxContactsPerPair;
}

extern "C" int hyq_sim_config_check(const hyq_sim_config_t *c, char *msg, size_t msg_len)
{
    const char *bad = nullptr;
    auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
    auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
    if (!pos(c->control_period_s) || c->control_period_s > 0.1) {
        bad = "control_period_s must be in (0, 0.1] s";
    } else if (c->physics_substeps < 1 || c->physics_substeps > 100) {
        bad = "physics_substeps must be 1..100";
    } else if (!nonneg(c->obstacle_height_m) ||
               c->obstacle_height_m > HYQ_SIM_OBSTACLE_HEIGHT_MAX_M) {
        bad = "obstacle_height_m must be in [0, 0.5] m";
    } else if (!std::isfinite(c->obstacle_distance_m)) {
        bad = "obstacle_distance_m must be finite";
    } else if (!pos(c->obstacle_width_m)) {
        bad = "obstacle_width_m must be > 0";
    } else if (!pos(c->obstacle_length_m)) {
        bad = "obstacle_length_m must be > 0";
    } else if (!std::isfinite(c->obstacle_yaw_deg) || std::fabs(c->obstacle_yaw_deg) > 60.0) {
        bad = "obstacle_yaw_deg must be in [-60, 60] deg";
    } else if (!nonneg(c->friction_mu)) {
        bad = "friction_mu must be >= 0";
    } else if (!pos(c->contact_stiffness_n_m)) {
        bad = "contact_stiffness_n_m must be > 0";
    } else if (!nonneg(c->contact_damping_n_s_m)) {
        bad = "contact_damping_n_s_m must be >= 0";
    } else if (!nonneg(c->valve_time_constant_s) || c->valve_time_constant_s > 1.0) {
        bad = "valve_time_constant_s must be in [0, 1] s";
    } else if (!pos(c->torque_limit_nm)) {
        bad = "torque_limit_nm must be > 0";
    } else if (!nonneg(c->safe_damping_nm_s_rad)) {
        bad = "safe_damping_nm_s_rad must be >= 0";
    } else if (!nonneg(c->joint_viscous_nm_s_rad)) {
        bad = "joint_viscous_nm_s_rad must be >= 0";
    } else if (!nonneg(c->payload_kg) || c->payload_kg > 100.0) {
        bad = "payload_kg must be in [0, 100] kg";
    } else if (!std::isfinite(c->payload_x_m) || std::fabs(c->payload_x_m) > 1.0) {
        bad = "payload_x_m must be in [-1, 1] m";
    } else if (!std::isfinite(c->payload_y_m) || std::fabs(c->payload_y_m) > 1.0) {
        bad = "payload_y_m must be in [-1, 1] m";
    } else if (!std::isfinite(c->payload_z_m) || std::fabs(c->payload_z_m) > 1.0) {
        bad = "payload_z_m must be in [-1, 1] m";
    } else if (!std::isfinite(c->start_x_m)) {
        bad = "start_x_m must be finite";
    } else if (!nonneg(c->start_x_jitter_m)) {
        bad = "start_x_jitter_m must be >= 0";
    } else if (!nonneg(c->start_drop_m) || c->start_drop_m > 2.0) {
        bad = "start_drop_m must be in [0, 2] m";
    } else if (!nonneg(c->noise_scale) || c->noise_scale > 100.0) {
        bad = "noise_scale must be in [0, 100]";
    } else if (!nonneg(c->noise_q_rad)) {
        bad = "noise_q_rad must be >= 0";
    } else if (!nonneg(c->noise_qd_rad_s)) {
        bad = "noise_qd_rad_s must be >= 0";
    } else if (!nonneg(c->noise_tau_nm)) {
        bad = "noise_tau_nm must be >= 0";
    } else if (!nonneg(c->noise_imu_angle_rad)) {
        bad = "noise_imu_angle_rad must be >= 0";
    } else if (!nonneg(c->noise_gyro_rad_s)) {
        bad = "noise_gyro_rad_s must be >= 0";
    } else if (!nonneg(c->noise_acc_m_s2)) {
        bad = "noise_acc_m_s2 must be >= 0";
    } else if (c->ode_solver != HYQ_SIM_SOLVER_STEP && c->ode_solver != HYQ_SIM_SOLVER_QUICKSTEP) {
        bad = "ode_solver must be HYQ_SIM_SOLVER_STEP or HYQ_SIM_SOLVER_QUICKSTEP";
    } else if (c->quickstep_iterations < 1 || c->quickstep_iterations > 1000) {
        bad = "quickstep_iterations must be 1..1000";
    } else if (!pos(c->quickstep_sor) || c->quickstep_sor >= 2.0) {
        bad = "quickstep_sor must be in (0, 2)";
    } else if (c->ode_space < HYQ_SIM_SPACE_SIMPLE || c->ode_space > HYQ_SIM_SPACE_QUADTREE) {
        bad = "ode_space must be HYQ_SIM_SPACE_SIMPLE, _HASH or _QUADTREE";
    } else if (c->max_contacts_per_pair < 1 || c->max_contacts_per_pair > kMaxContactsPerPair) {
        bad = "max_contacts_per_pair must be 1..4";
    }
    if (msg && msg_len > 0) {
        std::snprintf(msg, msg_len, "%s", bad ? bad : "ok");
    }
    return bad ? -1 : 0;
}

namespace
{
/* The numbers the step and the sensors need, from the config. */
void set_params(hyq_sim_t *s, const hyq_sim_config_t *cfg)
{
    s->cfg = *cfg;
    const double h_s = cfg->control_period_s / cfg->physics_substeps;
    s->soft_erp = h_s * cfg->contact_stiffness_n_m /
                  (h_s * cfg->contact_stiffness_n_m + cfg->contact_damping_n_s_m);
    s->soft_cfm = 1.0 / (h_s * cfg->contact_stiffness_n_m + cfg->contact_damping_n_s_m);
    s->valve_alpha =
        cfg->valve_time_constant_s > 0.0 ? 1.0 - std::exp(-h_s / cfg->valve_time_constant_s) : 1.0;
    s->rng_noise.seed(cfg->seed);
    s->sd_q = cfg->noise_q_rad * cfg->noise_scale;
    s->sd_qd = cfg->noise_qd_rad_s * cfg->noise_scale;
    s->sd_tau = cfg->noise_tau_nm * cfg->noise_scale;
    s->sd_angle = cfg->noise_imu_angle_rad * cfg->noise_scale;
    s->sd_gyro = cfg->noise_gyro_rad_s * cfg->noise_scale;
    s->sd_acc = cfg->noise_acc_m_s2 * cfg->noise_scale;
    s->trunk_in = trunk_inertial(*cfg);
    s->imu_off_com = cfg->payload_kg > 0.0;
    s->imu_rel = com_of(urdf_trunk) - com_of(s->trunk_in);
}

dSpaceID make_space(const hyq_sim_config_t *cfg)
{
    switch (cfg->ode_space) {
    case HYQ_SIM_SPACE_HASH: return dHashSpaceCreate(nullptr);
    case HYQ_SIM_SPACE_QUADTREE: {
        /* Centred on the start, 40 m square: the trials stay well inside it. */
        const dVector3 centre = {cfg->start_x_m, 0.0, 0.0, 0.0};
        const dVector3 extents = {40.0, 40.0, 10.0, 0.0};
        return dQuadTreeSpaceCreate(nullptr, centre, extents, 4);
    }
    default: return dSimpleSpaceCreate(nullptr);
    }
}

/* The world, its two collision spaces and the contact group. */
void make_world(hyq_sim_t *s, const hyq_sim_config_t *cfg)
{
    s->world = dWorldCreate();
    dWorldSetGravity(s->world, 0.0, 0.0, -kGravity_m_s2);
    dWorldSetAutoDisableFlag(s->world, 0);
    s->robot_space = make_space(cfg);
    s->terrain_space = make_space(cfg);
    if (cfg->ode_solver == HYQ_SIM_SOLVER_QUICKSTEP) {
        dWorldSetQuickStepNumIterations(s->world, cfg->quickstep_iterations);
        dWorldSetQuickStepW(s->world, cfg->quickstep_sor);
    }
    s->contact_group = dJointGroupCreate(0);
}

geom_tag *tag(hyq_sim_t *s, int kind, int leg)
{
    geom_tag *t = &s->tags[static_cast<size_t>(s->n_tags++)];
    t->kind = kind;
    t->leg = leg;
    return t;
}

/* The ground plane and, with a height, the platform (turned by its yaw). */
void make_terrain(hyq_sim_t *s, const hyq_sim_config_t *cfg)
{
    dGeomID ground = dCreatePlane(s->terrain_space, 0.0, 0.0, 1.0, 0.0);
    dGeomSetData(ground, tag(s, PART_GROUND, -1));
    if (cfg->obstacle_height_m <= 0.0) {
        return;
    }
    dGeomID box = dCreateBox(s->terrain_space, cfg->obstacle_length_m, cfg->obstacle_width_m,
                             cfg->obstacle_height_m);
    if (cfg->obstacle_yaw_deg == 0.0) {
        dGeomSetPosition(box, cfg->obstacle_distance_m + 0.5 * cfg->obstacle_length_m, 0.0,
                         0.5 * cfg->obstacle_height_m);
    } else {
        /* Turned about the vertical through (distance, 0): the centre moves on a circle. */
        const double yaw = cfg->obstacle_yaw_deg * M_PI / 180.0;
        const double half = 0.5 * cfg->obstacle_length_m;
        dGeomSetPosition(box, cfg->obstacle_distance_m + std::cos(yaw) * half, std::sin(yaw) * half,
                         0.5 * cfg->obstacle_height_m);
        dMatrix3 R;
        dRFromAxisAndAngle(R, 0.0, 0.0, 1.0, yaw);
        dGeomSetRotation(box, R);
    }
    dGeomSetData(box, tag(s, PART_PLATFORM, -1));
}

dBodyID make_body(hyq_sim_t *s, const urdf_inertial_t &in, const frame_t &f)
{
    dBodyID b = dBodyCreate(s->world);
    dMass m;
    const double *I = in.inertia;
    dMassSetParameters(&m, in.mass_kg, 0.0, 0.0, 0.0, I[0], I[3], I[5], I[1], I[2], I[4]);
    dBodySetMass(b, &m);
    const Vector3d c = f.p + f.R * com_of(in);
    dBodySetPosition(b, c.x(), c.y(), c.z());
    dMatrix3 R;
    to_ode_matrix(f.R, R);
    dBodySetRotation(b, R);
    s->total_mass_kg += in.mass_kg;
    return b;
}

/* A geom fixed to a link: pose given in the link frame; ODE bodies sit at the COM. */
void attach(dGeomID g, dBodyID b, const urdf_inertial_t &in, const Vector3d &p_link,
            const Matrix3d &R_link)
{
    dGeomSetBody(g, b);
    const Vector3d off = p_link - com_of(in);
    dGeomSetOffsetPosition(g, off.x(), off.y(), off.z());
    dMatrix3 R;
    to_ode_matrix(R_link, R);
    dGeomSetOffsetRotation(g, R);
}

/* One leg's three bodies and hinges at the zero pose, and its collision shapes. */
void make_leg(hyq_sim_t *s, int leg, const robot_frames_t &zero)
{
    /* ODE capsules lie along their z axis; the leg links along their x axis. */
    const Matrix3d z_to_x = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
    const urdf_leg_t &L = urdf_legs[leg];
    dBodyID parent = s->trunk;
    for (int j = 0; j < 3; ++j) {
        const frame_t &f = zero.link[leg][j];
        dBodyID b = make_body(s, L.link[j], f);
        s->body[leg][j] = b;
        dJointID h = dJointCreateHinge(s->world, nullptr);
        /* Child first: the angle, its rate and the torque then follow the URDF axis. */
        dJointAttach(h, b, parent);
        dJointSetHingeAnchor(h, f.p.x(), f.p.y(), f.p.z());
        const Vector3d ax =
            f.R * Vector3d(L.joint[j].axis[0], L.joint[j].axis[1], L.joint[j].axis[2]);
        dJointSetHingeAxis(h, ax.x(), ax.y(), ax.z());
        dVector3 a;
        dBodyVectorFromWorld(b, ax.x(), ax.y(), ax.z(), a);
        s->axis_child[3 * leg + j] = v3(a);
        dBodyVectorFromWorld(parent, ax.x(), ax.y(), ax.z(), a);
        s->axis_parent[3 * leg + j] = v3(a);
        /* Lo first: ODE ignores a lo stop above the current hi stop. */
        dJointSetHingeParam(h, dParamLoStop, L.joint[j].lower_rad);
        dJointSetHingeParam(h, dParamHiStop, L.joint[j].upper_rad);
        dJointSetHingeParam(h, dParamBounce, 0.0);
        s->hinge[3 * leg + j] = h;
        parent = b;
    }
    dGeomID hip = dCreateSphere(s->robot_space, kHipRadius_m);
    attach(hip, s->body[leg][0], L.link[0], Vector3d(L.joint[1].xyz_m[0], 0, 0),
           Matrix3d::Identity());
    dGeomSetData(hip, tag(s, PART_HIP, leg));
    const double ul0 = 0.04, ul1 = L.joint[2].xyz_m[0] - 0.02; /* HFE housing .. knee */
    dGeomID upper = dCreateCapsule(s->robot_space, kUpperLegRadius_m, ul1 - ul0);
    attach(upper, s->body[leg][1], L.link[1], Vector3d(0.5 * (ul0 + ul1), 0, 0), z_to_x);
    dGeomSetData(upper, tag(s, PART_UPPER, leg));
    dGeomID shank = dCreateCapsule(s->robot_space, kShankRadius_m, kShankAxisLength_m);
    attach(shank, s->body[leg][2], L.link[2], Vector3d(0.5 * kShankAxisLength_m, 0, 0), z_to_x);
    dGeomSetData(shank, tag(s, PART_SHANK, leg));
    dGeomID foot = dCreateSphere(s->robot_space, kFootRadius_m);
    attach(foot, s->body[leg][2], L.link[2], Vector3d(L.foot.xyz_m[0], 0, 0), Matrix3d::Identity());
    dGeomSetData(foot, tag(s, PART_FOOT, leg));
}

void place(dBodyID b, const urdf_inertial_t &in, const frame_t &f)
{
    const Vector3d c = f.p + f.R * com_of(in);
    dBodySetPosition(b, c.x(), c.y(), c.z());
    dMatrix3 R;
    to_ode_matrix(f.R, R);
    dBodySetRotation(b, R);
    dBodySetLinearVel(b, 0, 0, 0);
    dBodySetAngularVel(b, 0, 0, 0);
}

/* Bodies are created at the URDF zero pose (all q = 0, trunk level at the origin) so that every
 * hinge reads the URDF angle directly (ODE's hinge reads zero at its creation pose), then moved
 * to the standing pose, feet on the ground, at the (jittered) start. */
void make_robot(hyq_sim_t *s, const hyq_sim_config_t *cfg)
{
    rng_t rng_start;
    rng_start.seed(cfg->seed ^ 0x5354415254ULL); /* its own stream: jitter never moves noise */
    double q_zero[HYQ_N_JOINTS] = {};
    double q_stand[HYQ_N_JOINTS];
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        q_stand[j] = hyq_stand_pose_rad(j);
    }
    frame_t origin;
    const robot_frames_t zero = robot_fk(origin, q_zero);
    const robot_frames_t stand0 = robot_fk(origin, q_stand);
    double foot_z_min = 0.0;
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        foot_z_min = std::min(foot_z_min, stand0.foot[leg].z());
    }
    s->stand_height_m = kFootRadius_m - foot_z_min;
    s->start_x_m = cfg->start_x_m;
    if (cfg->start_x_jitter_m > 0.0) {
        s->start_x_m += cfg->start_x_jitter_m * rng_start.uniform();
    }
    frame_t start;
    start.p = Vector3d(s->start_x_m, 0.0, s->stand_height_m + cfg->start_drop_m);
    const robot_frames_t stand = robot_fk(start, q_stand);

    s->trunk = make_body(s, s->trunk_in, zero.trunk);
    dGeomID tbox = dCreateBox(s->robot_space, kTrunkBox_m[0], kTrunkBox_m[1], kTrunkBox_m[2]);
    attach(tbox, s->trunk, s->trunk_in, Vector3d(0, 0, kTrunkBoxZ_m), Matrix3d::Identity());
    dGeomSetData(tbox, tag(s, PART_TRUNK, -1));
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        make_leg(s, leg, zero);
    }
    place(s->trunk, s->trunk_in, stand.trunk);
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        for (int j = 0; j < 3; ++j) {
            place(s->body[leg][j], urdf_legs[leg].link[j], stand.link[leg][j]);
        }
    }
}
} // namespace

extern "C" hyq_sim_t *hyq_sim_create(const hyq_sim_config_t *cfg)
{
    if (!cfg || hyq_sim_config_check(cfg, nullptr, 0) != 0) {
        return nullptr;
    }
    std::call_once(ode_init_once, [] { dInitODE2(0); });
    dAllocateODEDataForThread(dAllocateMaskAll);

    hyq_sim_t *s = new (std::nothrow) hyq_sim_t;
    if (!s) {
        return nullptr;
    }
    set_params(s, cfg);
    make_world(s, cfg);
    make_terrain(s, cfg);
    make_robot(s, cfg);
    s->read_joints();
    s->collide(); /* contacts of the start pose, for the first sample */
    s->contacts = s->contacts_acc;
    dJointGroupEmpty(s->contact_group);
    s->sample();
    return s;
}

extern "C" void hyq_sim_destroy(hyq_sim_t *s)
{
    if (!s) {
        return;
    }
    dJointGroupDestroy(s->contact_group);
    dSpaceDestroy(s->robot_space);
    dSpaceDestroy(s->terrain_space);
    dWorldDestroy(s->world);
    delete s;
}

namespace
{
struct collide_ctx {
    hyq_sim_t *s;
};

void near_callback(void *data, dGeomID a, dGeomID b)
{
    hyq_sim_t *s = static_cast<collide_ctx *>(data)->s;
    dGeomID robot = dGeomGetBody(a) ? a : b;
    dGeomID terrain = robot == a ? b : a;
    if (!dGeomGetBody(robot) || dGeomGetBody(terrain)) {
        return; /* only robot against terrain; no self-collision */
    }
    dContactGeom cg[kMaxContactsPerPair];
    const int n = dCollide(robot, terrain, s->cfg.max_contacts_per_pair, cg, sizeof cg[0]);
    const geom_tag *rt = static_cast<const geom_tag *>(dGeomGetData(robot));
    const geom_tag *tt = static_cast<const geom_tag *>(dGeomGetData(terrain));
    const uint8_t bit = tt->kind == PART_PLATFORM ? HYQ_SIM_TOUCH_PLATFORM : HYQ_SIM_TOUCH_GROUND;
    for (int i = 0; i < n && s->n_contacts < kMaxContacts; ++i) {
        dContact c;
        std::memset(&c, 0, sizeof c);
        c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
        c.surface.mu = s->cfg.friction_mu;
        c.surface.soft_erp = s->soft_erp;
        c.surface.soft_cfm = s->soft_cfm;
        c.geom = cg[i];
        dJointID j = dJointCreateContact(s->world, s->contact_group, &c);
        dJointAttach(j, dGeomGetBody(robot), nullptr);
        const size_t k = static_cast<size_t>(s->n_contacts++);
        dJointSetFeedback(j, &s->feedback[k]);
        s->contact_tag[k] = static_cast<int>(rt - s->tags.data());
        s->contact_terrain[k] = tt->kind;
        switch (rt->kind) {
        case PART_TRUNK: s->contacts_acc.trunk |= bit; break;
        case PART_HIP: s->contacts_acc.hip[rt->leg] |= bit; break;
        case PART_UPPER: s->contacts_acc.upper_leg[rt->leg] |= bit; break;
        case PART_SHANK: s->contacts_acc.shank[rt->leg] |= bit; break;
        case PART_FOOT:
            s->contacts_acc.foot[rt->leg] |= bit;
            /* ODE's normal points into the first geom, the foot: out of the terrain */
            if (cg[i].normal[2] < HYQ_SIM_FACE_NORMAL_Z) {
                s->contacts_acc.foot_face[rt->leg] = 1;
            }
            if (cg[i].normal[2] < HYQ_SIM_WALL_NORMAL_Z) {
                s->contacts_acc.foot_wall[rt->leg] = 1;
            }
            s->foot_pen_m = std::max(s->foot_pen_m, cg[i].depth);
            break;
        default: break;
        }
    }
}
} // namespace

void hyq_sim::read_joints()
{
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        q_rad[j] = dJointGetHingeAngle(hinge[j]);
        qd_rad_s[j] = dJointGetHingeAngleRate(hinge[j]);
    }
}

void hyq_sim::collide()
{
    n_contacts = 0;
    collide_ctx ctx{this};
    dSpaceCollide2(reinterpret_cast<dGeomID>(robot_space), reinterpret_cast<dGeomID>(terrain_space),
                   &ctx, near_callback);
}

namespace
{
/* The command a joint's valve board computes, before the lag. */
double joint_torque_cmd(const hyq_cmd_t *cmd, int j, bool refused, double q, double qd,
                        double kd_safe)
{
    if (!cmd || refused || cmd->mode[j] == HYQ_MODE_SAFE) {
        return -kd_safe * qd;
    }
    if (cmd->mode[j] == HYQ_MODE_TORQUE) {
        return cmd->tau_ff_nm[j];
    }
    return cmd->tau_ff_nm[j] + cmd->kp_nm_rad[j] * (cmd->q_des_rad[j] - q) +
           cmd->kd_nm_s_rad[j] * (cmd->qd_des_rad_s[j] - qd);
}

bool joint_cmd_valid(const hyq_cmd_t *cmd, int j)
{
    switch (cmd->mode[j]) {
    case HYQ_MODE_SAFE: return true;
    case HYQ_MODE_TORQUE: return std::isfinite(cmd->tau_ff_nm[j]);
    case HYQ_MODE_PD: {
        const double v[5] = {cmd->q_des_rad[j], cmd->qd_des_rad_s[j], cmd->tau_ff_nm[j],
                             cmd->kp_nm_rad[j], cmd->kd_nm_s_rad[j]};
        return finite_all(v, 5) && v[3] >= 0.0 && v[4] >= 0.0;
    }
    default: return false;
    }
}
} // namespace

void hyq_sim::physics_step(const hyq_cmd_t *cmd, const bool refused_joint[HYQ_N_JOINTS])
{
    const double lim = cfg.torque_limit_nm;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        const double q = q_rad[j];
        const double qd = qd_rad_s[j];
        double t = joint_torque_cmd(cmd, j, refused_joint[j], q, qd, cfg.safe_damping_nm_s_rad);
        t = std::min(lim, std::max(-lim, t));
        /* Valve and local torque loop as a first-order lag (exact discretisation). */
        tau_applied_nm[j] += valve_alpha * (t - tau_applied_nm[j]);
        dJointAddHingeTorque(hinge[j], tau_applied_nm[j] - cfg.joint_viscous_nm_s_rad * qd);
    }
    collide();
    if (cfg.ode_solver == HYQ_SIM_SOLVER_QUICKSTEP) {
        dWorldQuickStep(world, cfg.control_period_s / cfg.physics_substeps);
    } else {
        dWorldStep(world, cfg.control_period_s / cfg.physics_substeps);
    }
    read_joints();

    contact_fz_sum_n = 0.0;
    std::memset(foot_force_n, 0, sizeof foot_force_n);
    for (size_t k = 0; k < static_cast<size_t>(n_contacts); ++k) {
        const dJointFeedback &fb = feedback[k];
        contact_fz_sum_n += fb.f1[2];
        const geom_tag &t = tags[static_cast<size_t>(contact_tag[k])];
        if (t.kind == PART_FOOT) {
            for (int i = 0; i < 3; ++i) {
                foot_force_n[t.leg][i] += fb.f1[i];
            }
        }
    }
    dJointGroupEmpty(contact_group);
}

extern "C" int hyq_sim_step(hyq_sim_t *s, const hyq_cmd_t *cmd)
{
    bool refused_joint[HYQ_N_JOINTS] = {};
    int n_refused = 0;
    if (cmd) {
        for (int j = 0; j < HYQ_N_JOINTS; ++j) {
            if (!joint_cmd_valid(cmd, j)) {
                refused_joint[j] = true;
                ++n_refused;
            }
        }
    }
    s->refused += n_refused;
    std::memset(&s->contacts_acc, 0, sizeof s->contacts_acc);
    s->foot_pen_m = 0.0;
    for (int i = 0; i < s->cfg.physics_substeps; ++i) {
        s->physics_step(cmd, refused_joint);
    }
    s->contacts = s->contacts_acc;
    s->max_foot_pen_m = std::max(s->max_foot_pen_m, s->foot_pen_m);
    ++s->steps;
    s->sample();
    return n_refused;
}

void hyq_sim::sample()
{
    const hyq_sim_config_t &c = cfg;
    state.t_us =
        static_cast<int64_t>(std::llround(static_cast<double>(steps) * c.control_period_s * 1e6));
    state.seq = steps;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        state.q_rad[j] = q_rad[j] + rng_noise.gauss(sd_q);
        state.qd_rad_s[j] = qd_rad_s[j] + rng_noise.gauss(sd_qd);
        state.tau_nm[j] = tau_applied_nm[j] + rng_noise.gauss(sd_tau);
    }
    const dReal *qw = dBodyGetQuaternion(trunk);
    Quaterniond q(qw[0], qw[1], qw[2], qw[3]);
    const Vector3d dth(rng_noise.gauss(sd_angle), rng_noise.gauss(sd_angle),
                       rng_noise.gauss(sd_angle));
    if (dth.norm() > 0.0) {
        q = q * Quaterniond(Eigen::AngleAxisd(dth.norm(), dth.normalized()));
    }
    q.normalize();
    state.imu_quat_wxyz[0] = q.w();
    state.imu_quat_wxyz[1] = q.x();
    state.imu_quat_wxyz[2] = q.y();
    state.imu_quat_wxyz[3] = q.z();
    const Matrix3d R = from_ode_matrix(dBodyGetRotation(trunk));
    const Vector3d w = R.transpose() * v3(dBodyGetAngularVel(trunk));
    /* IMU at the trunk's URDF COM (the body's COM unless a payload moved it); acceleration by
     * differencing over the control period. */
    dVector3 v_imu;
    if (imu_off_com) {
        dBodyGetRelPointVel(trunk, imu_rel.x(), imu_rel.y(), imu_rel.z(), v_imu);
    }
    const Vector3d v = imu_off_com ? v3(v_imu) : v3(dBodyGetLinearVel(trunk));
    const Vector3d a =
        steps > 0 ? Vector3d((v - v3(trunk_vel_prev)) / c.control_period_s) : Vector3d::Zero();
    const Vector3d f = R.transpose() * (a + Vector3d(0, 0, kGravity_m_s2));
    for (int i = 0; i < 3; ++i) {
        state.imu_gyro_rad_s[i] = w[i] + rng_noise.gauss(sd_gyro);
        state.imu_acc_m_s2[i] = f[i] + rng_noise.gauss(sd_acc);
        trunk_vel_prev[i] = v[i];
    }
    state.fault_mask = 0;
}

extern "C" void hyq_sim_get_state(const hyq_sim_t *s, hyq_state_t *state)
{
    *state = s->state;
}

extern "C" void hyq_sim_get_truth(const hyq_sim_t *s, hyq_sim_truth_t *t)
{
    std::memset(t, 0, sizeof *t);
    t->utime = s->state.t_us;
    const Matrix3d R = from_ode_matrix(dBodyGetRotation(s->trunk));
    const Vector3d com_w = v3(dBodyGetPosition(s->trunk));
    const Vector3d origin = com_w - R * com_of(s->trunk_in);
    dVector3 vel;
    dBodyGetPointVel(s->trunk, origin.x(), origin.y(), origin.z(), vel);
    const dReal *qw = dBodyGetQuaternion(s->trunk);
    const dReal *w = dBodyGetAngularVel(s->trunk);
    for (int i = 0; i < 3; ++i) {
        t->trunk_pos_m[i] = origin[i];
        t->trunk_vel_m_s[i] = vel[i];
        t->trunk_omega_rad_s[i] = w[i];
    }
    for (int i = 0; i < 4; ++i) {
        t->trunk_quat_wxyz[i] = qw[i];
    }
    for (int leg = 0; leg < HYQ_N_LEGS; ++leg) {
        const urdf_leg_t &L = urdf_legs[leg];
        const Vector3d rel =
            Vector3d(L.foot.xyz_m[0], L.foot.xyz_m[1], L.foot.xyz_m[2]) - com_of(L.link[2]);
        dVector3 p;
        dBodyGetRelPointPos(s->body[leg][2], rel.x(), rel.y(), rel.z(), p);
        for (int i = 0; i < 3; ++i) {
            t->foot_pos_m[3 * leg + i] = p[i];
            t->foot_force_n[3 * leg + i] = s->foot_force_n[leg][i];
        }
        t->foot_contact[leg] = s->contacts.foot[leg] != 0;
        t->foot_face[leg] = static_cast<int8_t>(s->contacts.foot_face[leg]);
        t->foot_wall[leg] = static_cast<int8_t>(s->contacts.foot_wall[leg]);
        t->shank_contact[leg] = s->contacts.shank[leg] != 0;
        if (s->contacts.hip[leg] || s->contacts.upper_leg[leg]) {
            t->body_contact = 1;
        }
    }
    if (s->contacts.trunk) {
        t->body_contact = 1;
    }
    t->obstacle_height_m = s->cfg.obstacle_height_m;
    t->obstacle_x_m = s->cfg.obstacle_distance_m;
}

extern "C" void hyq_sim_platform_point(const hyq_sim_config_t *cfg, const double p[3],
                                       double out[3])
{
    if (cfg->obstacle_yaw_deg == 0.0) {
        std::memmove(out, p, 3 * sizeof *p);
        return;
    }
    /* Turn back by the yaw about the vertical through (distance, 0). */
    const double yaw = cfg->obstacle_yaw_deg * M_PI / 180.0;
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double dx = p[0] - cfg->obstacle_distance_m, dy = p[1], z = p[2];
    out[0] = cfg->obstacle_distance_m + c * dx + s * dy;
    out[1] = -s * dx + c * dy;
    out[2] = z;
}

extern "C" void hyq_sim_get_contacts(const hyq_sim_t *s, hyq_sim_contacts_t *c)
{
    *c = s->contacts;
}

extern "C" void hyq_sim_get_stats(const hyq_sim_t *s, hyq_sim_stats_t *st)
{
    std::memset(st, 0, sizeof *st);
    st->sim_time_s = static_cast<double>(s->steps) * s->cfg.control_period_s;
    st->steps = s->steps;
    st->refused_joint_cmds = s->refused;
    st->total_mass_kg = s->total_mass_kg;
    st->contact_fz_sum_n = s->contact_fz_sum_n;
    st->foot_penetration_m = s->foot_pen_m;
    st->max_foot_penetration_m = s->max_foot_pen_m;
    st->start_x_m = s->start_x_m;
    st->stand_height_m = s->stand_height_m;
}

extern "C" const hyq_sim_config_t *hyq_sim_get_config(const hyq_sim_t *s)
{
    return &s->cfg;
}

extern "C" void hyq_sim_get_joint_error(const hyq_sim_t *s, double *anchor_m, double *axis_rad)
{
    double e_anchor = 0.0, e_axis = 0.0;
    for (int j = 0; j < HYQ_N_JOINTS; ++j) {
        dVector3 a1, a2;
        dJointGetHingeAnchor(s->hinge[j], a1);
        dJointGetHingeAnchor2(s->hinge[j], a2);
        e_anchor = std::max(e_anchor, (v3(a1) - v3(a2)).norm());
        dBodyID child = dJointGetBody(s->hinge[j], 0), parent = dJointGetBody(s->hinge[j], 1);
        const Vector3d c = from_ode_matrix(dBodyGetRotation(child)) * s->axis_child[j];
        const Vector3d p = from_ode_matrix(dBodyGetRotation(parent)) * s->axis_parent[j];
        e_axis = std::max(e_axis, std::atan2(c.cross(p).norm(), c.dot(p)));
    }
    if (anchor_m) {
        *anchor_m = e_anchor;
    }
    if (axis_rad) {
        *axis_rad = e_axis;
    }
}
