// Independent kinematics oracle: reads the URDF file itself, builds each leg as a chain of
// Eigen::Isometry3d (joint origin xyz/rpy, then rotation about the joint axis) and computes foot
// position, the geometric foot Jacobian and the gravity torques from the link COMs through
// their own geometric Jacobians. Shares no code or numbers with firmware/kin.c.
#include "tests/fw_kin/oracle.h"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace
{

struct Joint {
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    std::string child;
    double lower = 0, upper = 0;
};
struct Link {
    double mass = 0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero(); // about the COM, link axes
};

std::map<std::string, Joint> joints;
std::map<std::string, Link> links;
bool loaded = false;

// A few string scans are enough for this generated file (std::regex trips GCC 12's
// -Wmaybe-uninitialized under the sanitizer flags).
std::string attr(const std::string &tag, const std::string &name)
{
    std::string key = " " + name + "=\"";
    size_t p = tag.find(key);
    if (p == std::string::npos) {
        return std::string();
    }
    p += key.size();
    size_t e = tag.find('"', p);
    return e == std::string::npos ? std::string() : tag.substr(p, e - p);
}

Eigen::Vector3d vec3(const std::string &s)
{
    std::istringstream is(s);
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    is >> v.x() >> v.y() >> v.z();
    return v;
}

// Position of the next "<tag" followed by a blank, '/' or '>'.
size_t find_tag(const std::string &s, const std::string &tag, size_t from)
{
    std::string open = "<" + tag;
    for (size_t p = s.find(open, from); p != std::string::npos; p = s.find(open, p + 1)) {
        char c = p + open.size() < s.size() ? s[p + open.size()] : '\0';
        if (c == ' ' || c == '\n' || c == '\t' || c == '/' || c == '>') {
            return p;
        }
    }
    return std::string::npos;
}

// The first opening tag "<tag ...>" in body, or "".
std::string first_tag(const std::string &body, const std::string &tag)
{
    size_t p = find_tag(body, tag, 0);
    if (p == std::string::npos) {
        return std::string();
    }
    size_t e = body.find('>', p);
    return e == std::string::npos ? std::string() : body.substr(p, e - p + 1);
}

// Calls f(opening tag, body) for each <tag ...>body</tag>; self-closing ones get an empty body.
template <class F> void each_element(const std::string &s, const std::string &tag, F f)
{
    std::string close = "</" + tag + ">";
    for (size_t p = find_tag(s, tag, 0); p != std::string::npos;) {
        size_t e = s.find('>', p);
        if (e == std::string::npos) {
            return;
        }
        std::string open = s.substr(p, e - p + 1);
        if (s[e - 1] == '/') {
            f(open, std::string());
            p = find_tag(s, tag, e);
            continue;
        }
        size_t c = s.find(close, e);
        if (c == std::string::npos) {
            return;
        }
        f(open, s.substr(e + 1, c - e - 1));
        p = find_tag(s, tag, c);
    }
}

Eigen::Isometry3d origin_of(const std::string &tag)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    if (tag.empty()) {
        return t;
    }
    Eigen::Vector3d xyz = vec3(attr(tag, "xyz"));
    Eigen::Vector3d rpy = vec3(attr(tag, "rpy"));
    // URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
    t.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    t.translation() = xyz;
    return t;
}

const char *const leg_prefix[4] = {"lf", "rf", "lh", "rh"};

struct Chain {
    Eigen::Vector3d foot;
    Eigen::Vector3d axis[3], org[3]; // joint axes and origins in the trunk frame
    Eigen::Vector3d com[3];
    Eigen::Matrix3d rot[3]; // link frames in the trunk frame
    double mass[3];
};

Chain chain(int leg, const double q[3])
{
    std::string p = leg_prefix[leg];
    const char *jn[3] = {"_haa_joint", "_hfe_joint", "_kfe_joint"};
    Chain c;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (int j = 0; j < 3; j++) {
        const Joint &jt = joints.at(p + jn[j]);
        t = t * jt.origin;
        c.axis[j] = t.linear() * jt.axis;
        c.org[j] = t.translation();
        t = t * Eigen::AngleAxisd(q[j], jt.axis);
        const Link &l = links.at(jt.child);
        c.com[j] = t * l.com;
        c.rot[j] = t.linear();
        c.mass[j] = l.mass;
    }
    c.foot = (t * joints.at(p + "_foot_joint").origin).translation();
    return c;
}

} // namespace

extern "C" int oracle_load(const char *path)
{
    if (path == nullptr) {
        const char *env = std::getenv("HYQ_URDF");
        path = env ? env : HYQ_URDF_DEFAULT;
    }
    std::ifstream f(path);
    if (!f) {
        return -1;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    std::string s = ss.str();
    joints.clear();
    links.clear();
    each_element(s, "joint", [](const std::string &open, const std::string &body) {
        Joint j;
        j.origin = origin_of(first_tag(body, "origin"));
        std::string ax = first_tag(body, "axis");
        if (!ax.empty()) {
            j.axis = vec3(attr(ax, "xyz")).normalized();
        }
        j.child = attr(first_tag(body, "child"), "link");
        std::string lim = first_tag(body, "limit");
        if (!lim.empty()) {
            j.lower = std::atof(attr(lim, "lower").c_str());
            j.upper = std::atof(attr(lim, "upper").c_str());
        }
        // <joint name=...> inside <transmission> has no child: keep the real one.
        if (!j.child.empty()) {
            joints[attr(open, "name")] = j;
        }
    });
    each_element(s, "link", [](const std::string &open, const std::string &body) {
        Link l;
        size_t a = body.find("<inertial>"), b = body.find("</inertial>");
        if (a != std::string::npos && b != std::string::npos) {
            std::string in = body.substr(a, b - a);
            l.com = vec3(attr(first_tag(in, "origin"), "xyz"));
            l.mass = std::atof(attr(first_tag(in, "mass"), "value").c_str());
            std::string t = first_tag(in, "inertia");
            auto v = [&t](const char *k) { return std::atof(attr(t, k).c_str()); };
            l.inertia << v("ixx"), v("ixy"), v("ixz"), v("ixy"), v("iyy"), v("iyz"), v("ixz"),
                v("iyz"), v("izz");
        }
        links[attr(open, "name")] = l;
    });
    for (int leg = 0; leg < 4; leg++) {
        std::string p = leg_prefix[leg];
        for (const char *n : {"_haa_joint", "_hfe_joint", "_kfe_joint", "_foot_joint"}) {
            if (!joints.count(p + n) || !links.count(joints[p + n].child)) {
                return -2;
            }
        }
    }
    loaded = true;
    return 0;
}

extern "C" int oracle_leg(int leg, const double q[3], const double g[3], double p[3],
                          double jac[3][3], double tau_g[3])
{
    if (!loaded || leg < 0 || leg > 3) {
        return -1;
    }
    Chain c = chain(leg, q);
    Eigen::Vector3d gv(g[0], g[1], g[2]);
    Eigen::Vector3d tau = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; j++) {
        Eigen::Vector3d col = c.axis[j].cross(c.foot - c.org[j]);
        for (int r = 0; r < 3; r++) {
            jac[r][j] = col[r];
        }
        // h_j = -sum_i m_i (a_j x (c_i - o_j)) . g over the links moved by joint j
        for (int i = j; i < 3; i++) {
            tau[j] -= c.mass[i] * c.axis[j].cross(c.com[i] - c.org[j]).dot(gv);
        }
    }
    for (int r = 0; r < 3; r++) {
        p[r] = c.foot[r];
        tau_g[r] = tau[r];
    }
    return 0;
}

extern "C" int oracle_range(int leg, int joint, double *lower, double *upper)
{
    if (!loaded || leg < 0 || leg > 3 || joint < 0 || joint > 2) {
        return -1;
    }
    const char *jn[3] = {"_haa_joint", "_hfe_joint", "_kfe_joint"};
    const Joint &j = joints.at(std::string(leg_prefix[leg]) + jn[joint]);
    *lower = j.lower;
    *upper = j.upper;
    return 0;
}

extern "C" double oracle_leg_mass(int leg)
{
    if (!loaded || leg < 0 || leg > 3) {
        return -1.0;
    }
    double m = 0;
    for (const char *n : {"_haa_joint", "_hfe_joint", "_kfe_joint"}) {
        m += links.at(joints.at(std::string(leg_prefix[leg]) + n).child).mass;
    }
    return m;
}

extern "C" double oracle_sigma_min(double jac[3][3])
{
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            m(r, c) = jac[r][c];
        }
    }
    // eigenvalues of J^T J (ascending) = squared singular values
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m.transpose() * m, Eigen::EigenvaluesOnly);
    return std::sqrt(std::max(0.0, es.eigenvalues().minCoeff()));
}

namespace
{
Eigen::Vector3d vee(const Eigen::Matrix3d &s)
{
    return Eigen::Vector3d(0.5 * (s(2, 1) - s(1, 2)), 0.5 * (s(0, 2) - s(2, 0)),
                           0.5 * (s(1, 0) - s(0, 1)));
}
} // namespace

// Inverse dynamics without Newton-Euler recursion: each link's COM acceleration and angular
// velocity and acceleration by central differences in time of the chain's poses along
// q(t) = q + qd t + qdd t^2 / 2, then every joint's torque as the moment about its axis of the
// wrenches the links beyond it need (trunk at rest, gravity g).
extern "C" int oracle_leg_id(int leg, const double q[3], const double qd[3], const double qdd[3],
                             const double g[3], double tau[3])
{
    if (!loaded || leg < 0 || leg > 3) {
        return -1;
    }
    const double h = 1e-4;
    Chain c[5];
    for (int k = 0; k < 5; k++) {
        double t = (k - 2) * h, qt[3];
        for (int j = 0; j < 3; j++) {
            qt[j] = q[j] + qd[j] * t + 0.5 * qdd[j] * t * t;
        }
        c[k] = chain(leg, qt);
    }
    const Chain &c0 = c[2];
    Eigen::Vector3d gv(g[0], g[1], g[2]), F[3], N[3];
    for (int i = 0; i < 3; i++) {
        Eigen::Vector3d acc = (c[3].com[i] - 2.0 * c0.com[i] + c[1].com[i]) / (h * h);
        auto omega = [&](int k) {
            Eigen::Matrix3d rd = (c[k + 1].rot[i] - c[k - 1].rot[i]) / (2.0 * h);
            return vee(rd * c[k].rot[i].transpose());
        };
        Eigen::Vector3d w = omega(2), dw = (omega(3) - omega(1)) / (2.0 * h);
        Eigen::Matrix3d Iw =
            c0.rot[i] *
            links
                .at(joints
                        .at(std::string(leg_prefix[leg]) + (i == 0   ? "_haa_joint"
                                                            : i == 1 ? "_hfe_joint"
                                                                     : "_kfe_joint"))
                        .child)
                .inertia *
            c0.rot[i].transpose();
        F[i] = c0.mass[i] * (acc - gv);
        N[i] = Iw * dw + w.cross(Iw * w);
    }
    for (int j = 0; j < 3; j++) {
        double t = 0.0;
        for (int i = j; i < 3; i++) {
            t += c0.axis[j].dot((c0.com[i] - c0.org[j]).cross(F[i]) + N[i]);
        }
        tau[j] = t;
    }
    return 0;
}
