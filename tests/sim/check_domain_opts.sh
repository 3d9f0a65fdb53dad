#!/usr/bin/env bash
# The trial's physical domain as options (sim_rig/sim_opts.h), through hyq-sim and hyq-trial:
#   - --list-options of both is JSON and lists exactly the options of --help, with the same
#     defaults; the domain's entries are the same in both (name, type, default, range, unit,
#     JSON key); hyq-campaign reads the table and refuses a value above a maximum;
#   - every domain option refuses a value below its minimum, above its maximum and a non-number
#     (exit 2, the option named), in both programs;
#   - every value given is recorded in both JSONs under its key;
#   - each does what it says (hyq-trial standing 1 s on flat ground, jitter 0, unless said):
#     payload 10 kg: sum Fz +98.1 N within 2 %; 10 kg at x +0.3 vs -0.3 m: the front feet's
#     share moves by m g 0.6 m / (front-hind span) within 10 %; contact stiffness 5e4 and 5e5:
#     each foot sinks Fz/k within 10 %; contact damping 2e4 vs 200 (at 5e4 N/m): the feet's
#     bounce in the first 0.3 s (total variation of foot z) below 0.6 times; valve lag 30 ms vs
#     5 ms: the trunk sags > 2 mm lower at the start; noise scale 0: seeds 1 and 2 give the same
#     run (scale 1: different), scale 2 doubles the jitter of the controller's foot estimate
#     (1.8-2.2 x); friction 0.2 vs 1.0 (5 s trot): the stance feet slide > 2 x as far; platform
#     yaw (hyq-sim, the start pose, face 1 cm ahead of the front feet): +1 deg no foot on the
#     platform, +3 deg the left front foot only, -3 deg the right front foot only.
# Run from the top with BIN set; exit 0 pass, 77 skip, else fail. About 10 s.
. "$(dirname "$0")/../lib/check.sh"
need hyq-sim hyq-trial
need_cmd "Debian: python3" python3
TOP=$(pwd)
RUN=${RUN:-} BIN=$BIN TMP=$tmp TOP=$TOP python3 - <<'PY'
import csv, json, os, re, statistics, subprocess, sys

BIN, TMP, TOP = os.environ["BIN"], os.environ["TMP"], os.environ["TOP"]
RUN = os.environ.get("RUN", "").split()
SIM, TRIAL = os.path.join(BIN, "hyq-sim"), os.path.join(BIN, "hyq-trial")
fails = []


def check(ok, what):
    if not ok:
        fails.append(what)
        print("FAIL:", what)
    return ok


def run(prog, *args, expect=0):
    p = subprocess.run(RUN + [prog] + [str(a) for a in args], capture_output=True, text=True,
                       timeout=120)
    if expect is not None and p.returncode != expect:
        sys.exit(f"FAIL: {os.path.basename(prog)} {' '.join(map(str, args))}: exit "
                 f"{p.returncode}: {p.stderr.strip()[-400:]}")
    return p


def last_json(p):
    return json.loads(p.stdout.strip().splitlines()[-1])


# 1. --help and --list-options
HELP_LINE = re.compile(r"^  --([a-z0-9-]+)")
DEFAULT = re.compile(r"\(default ([^;)\s]+)")
tables = {}
for prog in (SIM, TRIAL):
    name = os.path.basename(prog)
    lst = json.loads(run(prog, "--list-options").stdout)
    tables[name] = {o["name"]: o for o in lst}
    help_text = run(prog, "--help").stdout
    in_help, defaults, cur = [], {}, None
    for line in help_text.splitlines():
        m = HELP_LINE.match(line)
        if m:
            cur = m.group(1)
            in_help.append(cur)
            defaults[cur] = line
        elif cur and line.startswith("   "):
            defaults[cur] += " " + line.strip()
        else:
            cur = None
    check(in_help == [o["name"] for o in lst], f"{name}: --help and --list-options differ: "
          f"{set(in_help) ^ {o['name'] for o in lst}}")
    for o in lst:
        m = DEFAULT.search(defaults.get(o["name"], ""))
        shown = m.group(1) if m else None
        if "default" in o and o["type"] in ("number", "int"):
            check(shown is not None and float(shown) == o["default"],
                  f"{name} --{o['name']}: help default {shown}, list {o['default']}")
        elif "default" in o:
            check(shown == o["default"], f"{name} --{o['name']}: default {shown} vs {o['default']}")
domain = [o for o in tables["hyq-trial"].values() if o.get("json")]
check(len(domain) >= 16, f"only {len(domain)} recorded options in hyq-trial")
for o in domain:
    s = tables["hyq-sim"].get(o["name"])
    keys = ("type", "default", "min", "max", "unit", "json")
    check(s is not None and all(s.get(k) == o.get(k) for k in keys),
          f"--{o['name']}: hyq-sim {s} vs hyq-trial {o}")
for want in ("friction", "payload", "payload-x", "payload-y", "payload-z", "obstacle-yaw",
             "noise-scale", "valve-tau", "contact-stiffness", "contact-damping"):
    check(want in {o["name"] for o in domain}, f"--{want} missing")

sys.path.insert(0, os.path.join(TOP, "tools", "campaign"))
from hyqcampaign import options as camp_options  # noqa: E402
from hyqcampaign.spec import Spec, SpecError  # noqa: E402
copts = camp_options.discover(TRIAL)
check(copts["friction"].max == 3 and copts["payload"].type == "number",
      f"hyq-campaign read friction {copts['friction']}")
try:
    Spec({"grid": {"friction": [0.5, 5]}, "seeds": [1]}, copts)
    check(False, "hyq-campaign took friction 5")
except SpecError as e:
    check("grid.friction[1]" in str(e), f"hyq-campaign: {e}")

# 2. out of range, not a number: refused, named
refusals = 0
for o in domain:
    span = o["max"] - o["min"]
    for bad in (o["min"] - 0.01 * span - 1e-9, o["max"] + 0.01 * span + 1e-9, "x"):
        for prog, extra in ((SIM, ["--lcm", "memq://", "--duration", "0.001"]),
                            (TRIAL, ["--duration", "0.01"])):
            p = run(prog, *extra, f"--{o['name']}", repr(bad) if bad != "x" else bad, expect=None)
            check(p.returncode == 2 and f"--{o['name']}" in p.stderr,
                  f"{os.path.basename(prog)} --{o['name']} {bad}: exit {p.returncode}, "
                  f"{p.stderr.strip()}")
            refusals += 1

# 3. every value recorded, in both JSONs
args, want = [], {}
for i, o in enumerate(domain):
    v = float(f"{o['min'] + (0.23 + 0.05 * i) * (o['max'] - o['min']):.4g}")
    args += [f"--{o['name']}", repr(v)]
    want[o["json"]] = v
for prog, extra in ((TRIAL, ["--quiet", "--obstacle-height", "0", "--duration", "0.05"]),
                    (SIM, ["--lcm", "memq://", "--quiet", "--wait-first", "0.001",
                           "--duration", "0.003"])):
    d = last_json(run(prog, *extra, *args))
    bad = {k: (v, d.get(k)) for k, v in want.items() if d.get(k) != v}
    check(not bad, f"{os.path.basename(prog)}: recorded values differ (given, JSON): {bad}")

# 4. each option does what it says
LEGS = ("LF", "RF", "LH", "RH")


def stand(name, *opt, duration=1.0, seed=1):
    path = os.path.join(TMP, name + ".csv")
    d = last_json(run(TRIAL, "--quiet", "--obstacle-height", "0", "--duration", duration,
                      "--jitter", "0", "--seed", seed, "--trace", path, *opt))
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(path))]
    return d, rows


def window(rows, t0, t1):
    return [r for r in rows if t0 <= r["t_s"] <= t1]


def mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs)


def fz_sum(rows):
    return mean(sum(r[l + "_fz"] for l in LEGS) for r in rows)


def front_fz(rows):
    return mean(r["LF_fz"] + r["RF_fz"] for r in rows)


_, base = stand("base")
_, pay = stand("payload", "--payload", 10)
dfz = fz_sum(window(pay, 0.6, 1.0)) - fz_sum(window(base, 0.6, 1.0))
check(abs(dfz - 98.1) < 0.02 * 98.1, f"payload 10 kg: sum Fz +{dfz:.2f} N, not 98.1 +- 2 %")
_, fwd = stand("fwd", "--payload", 10, "--payload-x", 0.3)
_, back = stand("back", "--payload", 10, "--payload-x", -0.3)
w = window(fwd, 0.6, 1.0)
span = mean(0.5 * (r["LF_world_x"] + r["RF_world_x"] - r["LH_world_x"] - r["RH_world_x"]) for r in w)
shift = front_fz(w) - front_fz(window(back, 0.6, 1.0))
lever = 98.1 * 0.6 / span
check(abs(shift - lever) < 0.1 * lever, f"payload x +-0.3 m: front +{shift:.1f} N, lever {lever:.1f} N")
R_FOOT = 0.02175
pens = {}
for k, rows in ((5e5, base), (5e4, stand("soft", "--contact-stiffness", 5e4)[1])):
    for l in LEGS:
        w = window(rows, 0.6, 1.0)
        pen, pred = R_FOOT - mean(r[l + "_world_z"] for r in w), mean(r[l + "_fz"] for r in w) / k
        pens[(k, l)] = pen
        check(abs(pen - pred) < 0.1 * pred, f"stiffness {k:g}: {l} sinks {pen*1e3:.3f} mm, F/k "
              f"{pred*1e3:.3f} mm")


def bounce(rows):
    z = [r["LF_world_z"] for r in window(rows, 0.0, 0.3)]
    return sum(abs(a - b) for a, b in zip(z[1:], z[:-1]))


lo = bounce(stand("c200", "--contact-stiffness", 5e4, "--contact-damping", 200)[1])
hi = bounce(stand("c2e4", "--contact-stiffness", 5e4, "--contact-damping", 2e4)[1])
check(hi < 0.6 * lo, f"contact damping 2e4 vs 200: bounce {hi*1e3:.2f} vs {lo*1e3:.2f} mm")
d5, _ = stand("v5", "--valve-tau", 0.005)
d30, _ = stand("v30", "--valve-tau", 0.03)
sag = d5["min_trunk_height_m"] - d30["min_trunk_height_m"]
check(sag > 0.002, f"valve lag 30 vs 5 ms: trunk {sag*1e3:.2f} mm lower, not > 2 mm")


def same_run(scale):
    a, ra = stand(f"n{scale}a", "--noise-scale", scale, duration=2.0, seed=1)
    b, rb = stand(f"n{scale}b", "--noise-scale", scale, duration=2.0, seed=2)
    for d in (a, b):
        d.pop("wall_time_s")
        d.pop("seed")
    return a == b and ra == rb


check(same_run(0), "noise scale 0: seeds 1 and 2 differ")
check(not same_run(1), "noise scale 1: seeds 1 and 2 give the same run")


def jitter(rows):
    w = window(rows, 0.5, 1.0)
    return mean(statistics.pstdev([b[l + "_meas_z"] - a[l + "_meas_z"] for a, b in zip(w, w[1:])])
                for l in LEGS)


ratio = jitter(stand("j2", "--noise-scale", 2)[1]) / jitter(base)
check(1.8 < ratio < 2.2, f"noise scale 2: foot estimate jitter x {ratio:.2f}, not 1.8-2.2")


def slip(rows):
    s = 0.0
    for l in LEGS:
        for a, b in zip(rows, rows[1:]):
            if a[l + "_fz"] > 100 and b[l + "_fz"] > 100:
                s += abs(b[l + "_world_x"] - a[l + "_world_x"])
    return s


s02 = slip(stand("mu02", "--friction", 0.2, duration=5.0)[1])
s10 = slip(stand("mu10", "--friction", 1.0, duration=5.0)[1])
check(s02 > 2 * s10, f"friction 0.2 vs 1.0: stance feet slide {s02*1e3:.0f} vs {s10*1e3:.0f} mm")

face = base[0]["LF_world_x"] + R_FOOT + 0.01
yaw_want = {1: set(), 3: {"LF"}, -3: {"RF"}, 0: set()}
for yaw, feet in yaw_want.items():
    d = last_json(run(SIM, "--lcm", "memq://", "--quiet", "--wait-first", "0.001", "--duration",
                      "0.003", "--obstacle-height", "0.05", "--obstacle-distance", f"{face:.5f}",
                      "--obstacle-yaw", yaw))
    got = {l for l, p in d["first_platform_contact_m"].items() if p is not None}
    check(got == feet and d["obstacle_yaw_deg"] == yaw,
          f"yaw {yaw}: feet on the platform {sorted(got)}, want {sorted(feet)}")

print(f"domain options: {len(domain)} in both programs' tables, {refusals} bad values refused; "
      f"payload +{dfz:.2f} N, front share {shift:+.1f} N (lever {lever:.1f}); sinking at 5e4 "
      f"{pens[(5e4, 'LF')]*1e3:.2f} mm; bounce {hi*1e3:.2f}/{lo*1e3:.2f} mm; valve sag "
      f"{sag*1e3:.1f} mm; noise x2 -> x{ratio:.2f}; slip mu 0.2/1.0 {s02*1e3:.0f}/{s10*1e3:.0f} mm")
sys.exit(1 if fails else 0)
PY
rc=$?
(( rc == 0 )) || fail "domain options (above)"
ok "domain options"
