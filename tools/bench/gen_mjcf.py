#!/usr/bin/env python3
"""Writes an MJCF model of HyQ for the MuJoCo peer benchmark, from the project's own data.

Every number comes from the tree, nothing is typed in twice:
  - masses, COMs, inertia tensors, joint origins, axes and ranges: robot/hyq_urdf.inc (what
    robot/gen_urdf_table.py made of the URDF; the rig's ODE model is built from the same table);
  - primitive collision shapes, gravity: the constants of sim_rig/sim.cc (foot and hip spheres,
    shank and upper-leg capsules, trunk box), placed as sim.cc places them;
  - friction, joint viscous damping, the torque limit: sim_rig/sim.cc's hyq_sim_config_default
    and robot/hyq_model.h.

usage: gen_mjcf.py [--top DIR] [--actuators position|motor] [--kp N] [--kd N]
                   [--obstacle-height M] [--obstacle-distance M] [--solref "T D"] > hyq.xml
  position: PD inside the physics (MuJoCo position actuators kp, kv), ctrl = q_des;
  motor:    ctrl = joint torque (the PD runs outside, in the caller's loop).
The one number not from the rig is the contact softness: MuJoCo's solref (time constant,
damping ratio) replaces the rig's spring-damper; 0.005 s, 1 gives the rig's foot penetration
while stepping (1.27 mm vs 1.34 mm; MuJoCo's default 0.02 s gives 5.2 mm).
"""
import argparse
import ast
import math
import os
import re
import sys


def die(msg):
    sys.stderr.write("gen_mjcf.py: %s\n" % msg)
    sys.exit(2)


def read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError as e:
        die("cannot read %s: %s" % (path, e.strerror))


def c_initializer(text, name):
    """The brace initializer of `name` in a C table, as nested Python lists."""
    m = re.search(r"\b%s(?:\[\w+\])?\s*=\s*(\{.*?\});" % re.escape(name), text, re.S)
    if not m:
        die("robot/hyq_urdf.inc: no initializer for %s" % name)
    body = re.sub(r"/\*.*?\*/", "", m.group(1), flags=re.S)
    return ast.literal_eval(body.replace("{", "[").replace("}", "]"))


def c_constant(text, name, where):
    m = re.search(r"constexpr double %s(\[\d*\])?\s*=\s*([^;]+);" % re.escape(name), text)
    if not m:
        die("%s: no constant %s" % (where, name))
    v = m.group(2).strip()
    if v.startswith("{"):
        return [float(x) for x in v.strip("{}").split(",")]
    return float(v)


def c_default(text, field, where):
    m = re.search(r"c->%s\s*=\s*([^;]+);" % re.escape(field), text)
    if not m:
        die("%s: no default for %s" % (where, field))
    return m.group(1).strip()


def rpy_quat(r, p, y):
    """URDF fixed-axis rpy (R = Rz Ry Rx) as a wxyz quaternion."""
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def f(v):
    return " ".join("%.17g" % x for x in v)


def inertial(link):
    mass, com, I = link
    ixx, ixy, ixz, iyy, iyz, izz = I
    # MJCF fullinertia order: ixx iyy izz ixy ixz iyz.
    return '<inertial pos="%s" mass="%.17g" fullinertia="%s"/>' % (
        f(com), mass, f((ixx, iyy, izz, ixy, ixz, iyz)))


def main():
    ap = argparse.ArgumentParser()
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--top", default=os.path.normpath(os.path.join(here, "..", "..")))
    ap.add_argument("--actuators", choices=("position", "motor"), default="position")
    ap.add_argument("--kp", type=float, default=500.0)
    ap.add_argument("--kd", type=float, default=10.0)
    ap.add_argument("--obstacle-height", type=float, default=0.11)
    ap.add_argument("--obstacle-distance", type=float, default=0.6)
    ap.add_argument("--solref", default="0.005 1")
    a = ap.parse_args()
    try:
        solref = [float(x) for x in a.solref.split()]
    except ValueError:
        solref = []
    if len(solref) != 2 or not all(math.isfinite(x) and x > 0.0 for x in solref):
        die("bad value for --solref: %r (two numbers > 0: time constant s, damping ratio)" % a.solref)
    for name, v in (("--kp", a.kp), ("--kd", a.kd), ("--obstacle-height", a.obstacle_height)):
        if not (math.isfinite(v) and v >= 0.0):
            die("bad value for %s: %r (finite, >= 0)" % (name, v))
    if not math.isfinite(a.obstacle_distance):
        die("bad value for --obstacle-distance: %r" % a.obstacle_distance)

    table = read(os.path.join(a.top, "robot", "hyq_urdf.inc"))
    sim = read(os.path.join(a.top, "sim_rig", "sim.cc"))
    model_h = read(os.path.join(a.top, "robot", "hyq_model.h"))
    trunk = c_initializer(table, "hyq_urdf_trunk")
    legs = c_initializer(table, "hyq_urdf_legs")
    if len(legs) != 4:
        die("robot/hyq_urdf.inc: %d legs, expected 4" % len(legs))
    k = {n: c_constant(sim, n, "sim.cc") for n in (
        "kGravity_m_s2", "kFootRadius_m", "kShankRadius_m", "kShankAxisLength_m",
        "kUpperLegRadius_m", "kHipRadius_m", "kTrunkBox_m", "kTrunkBoxZ_m")}
    mu = float(c_default(sim, "friction_mu", "sim.cc"))
    viscous = float(c_default(sim, "joint_viscous_nm_s_rad", "sim.cc"))
    ob_w = float(c_default(sim, "obstacle_width_m", "sim.cc"))
    ob_l = float(c_default(sim, "obstacle_length_m", "sim.cc"))
    m = re.search(r"#define HYQ_TORQUE_LIMIT_NM\s+([0-9.eE+-]+)", model_h)
    if not m:
        die("robot/hyq_model.h: no HYQ_TORQUE_LIMIT_NM")
    tau_max = float(m.group(1))

    leg_names = ("lf", "rf", "lh", "rh")
    out = []
    w = out.append
    w('<mujoco model="hyq">')
    w('  <!-- Generated by tools/bench/gen_mjcf.py from robot/hyq_urdf.inc and the shapes of '
      'sim_rig/sim.cc; do not edit. -->')
    w('  <compiler angle="radian" autolimits="true"/>')
    w('  <option timestep="0.001" integrator="Euler" gravity="0 0 %.17g"/>' % -k["kGravity_m_s2"])
    # Robot geoms collide with the terrain only (contype 1 / conaffinity 0 against 0 / 1), as
    # in the rig: no self-collision.
    w('  <default>')
    w('    <geom contype="1" conaffinity="0" condim="3" friction="%.17g 0.005 0.0001" solref="%s"/>'
      % (mu, f(solref)))
    w('    <joint type="hinge" axis="0 0 1" damping="%.17g"/>' % viscous)
    w('  </default>')
    w('  <worldbody>')
    w('    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"/>')
    if a.obstacle_height > 0.0:
        w('    <geom name="platform" type="box" pos="%s" size="%s" contype="0" conaffinity="1"/>' % (
            f((a.obstacle_distance + 0.5 * ob_l, 0.0, 0.5 * a.obstacle_height)),
            f((0.5 * ob_l, 0.5 * ob_w, 0.5 * a.obstacle_height))))
    w('    <body name="trunk">')
    w('      <freejoint name="root"/>')
    w('      %s' % inertial(trunk))
    w('      <geom name="trunk" type="box" pos="0 0 %.17g" size="%s"/>' % (
        k["kTrunkBoxZ_m"], f(0.5 * x for x in k["kTrunkBox_m"])))
    joint_names = []
    for name, (links, joints, foot) in zip(leg_names, legs):
        depth = 6
        closers = []
        for j, (jn, ln) in enumerate(zip(("haa", "hfe", "kfe"),
                                         ("hipassembly", "upperleg", "lowerleg"))):
            xyz, rpy, axis, lo, hi = joints[j]
            ind = " " * depth
            w('%s<body name="%s_%s" pos="%s" quat="%s">' % (ind, name, ln, f(xyz), f(rpy_quat(*rpy))))
            w('%s  %s' % (ind, inertial(links[j])))
            w('%s  <joint name="%s_%s_joint" axis="%s" range="%.17g %.17g"/>' % (
                ind, name, jn, f(axis), lo, hi))
            joint_names.append("%s_%s_joint" % (name, jn))
            if j == 0:  # the HFE actuator housing, at the HFE axis
                w('%s  <geom name="%s_hip" type="sphere" size="%.17g" pos="%.17g 0 0"/>' % (
                    ind, name, k["kHipRadius_m"], joints[1][0][0]))
            elif j == 1:  # HFE housing .. knee, along the link x axis
                ul0, ul1 = 0.04, joints[2][0][0] - 0.02
                w('%s  <geom name="%s_upper" type="capsule" size="%.17g" fromto="%.17g 0 0 %.17g 0 0"/>'
                  % (ind, name, k["kUpperLegRadius_m"], ul0, ul1))
            else:
                w('%s  <geom name="%s_shank" type="capsule" size="%.17g" fromto="0 0 0 %.17g 0 0"/>'
                  % (ind, name, k["kShankRadius_m"], k["kShankAxisLength_m"]))
                w('%s  <geom name="%s_foot" type="sphere" size="%.17g" pos="%s"/>' % (
                    ind, name, k["kFootRadius_m"], f(foot[0])))
            closers.append(ind + "</body>")
            depth += 2
        for c in reversed(closers):
            w(c)
    w('    </body>')
    w('  </worldbody>')
    w('  <actuator>')
    for jn in joint_names:
        if a.actuators == "position":
            w('    <position joint="%s" kp="%.17g" kv="%.17g" forcerange="%.17g %.17g"/>' % (
                jn, a.kp, a.kd, -tau_max, tau_max))
        else:
            w('    <motor joint="%s" gear="1" ctrlrange="%.17g %.17g"/>' % (jn, -tau_max, tau_max))
    w('  </actuator>')
    w('</mujoco>')
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
