#!/usr/bin/env python3
"""The dependency rules of docs/architecture.md, checked over the #include lines of the tree.

    include_rules.py [ROOT]      (default: the tree this script is in)

Every C/C++ source and header under the top folders is matched against RULES, most specific
path first; each of its #include lines must be allowed by that rule. A project include is
named from the top ("robot/hyq_io.h"); a generated LCM header by its bare name
("hyq_event_t.h"); a system header in angle brackets. Prints one line per broken rule (file,
line, include, the rule) and exits 1 if there is any, 0 if none. A file in no rule's folder is
an error too: a new folder needs a rule (and a line in docs/architecture.md). NEVER lists the
arrows no rule may allow (lcm_types/ into hal/, robot/ into anything): they are checked on every
include as well, and a rule that would allow one is itself an error."""
import os
import re
import sys

# ISO C (and its C++ spellings are not for C code): the pure modules use only these.
ISO_C = {"assert.h", "errno.h", "float.h", "inttypes.h", "limits.h", "math.h", "stdarg.h",
         "stdbool.h", "stddef.h", "stdint.h", "stdio.h", "stdlib.h", "string.h"}
GENERATED = re.compile(r"^hyq_[a-z0-9_]+_t\.h$")

# (path prefix, {"project": allowed project prefixes, "gen": generated LCM headers allowed,
#   "system": allowed system headers (None: any), "system_not": forbidden system prefixes}).
# A prefix ending in "/" is a folder (its subfolders included unless they have rules of their
# own); otherwise a file (or file stem: "robot/hyq_model" is .h and .c).
LINUX_CAN = ("linux/can",)
NOT_PURE = ("lcm/", "ode/", "Eigen/") + LINUX_CAN
RULES = [
    # The controller modules: pure C over the robot description and the I/O types.
    ("firmware/app/", {"project": ["firmware/", "hal/hal.h", "robot/", "lcm_types/"],
                       "gen": True, "system_not": ("ode/", "Eigen/") + LINUX_CAN}),
    ("firmware/", {"project": ["firmware/", "robot/"],
                   "not": ["firmware/app/"], "gen": False, "system": ISO_C}),
    # The robot description and the I/O types: the bottom, shared by everyone.
    ("robot/", {"project": ["robot/"], "gen": False, "system": ISO_C}),
    # The joint-bus codec is pure; can_sock.c is the one file with the Linux CAN headers.
    ("hal/canbus/can_sock.c", {"project": ["hal/canbus/"], "gen": False,
                               "system_not": ("lcm/", "ode/", "Eigen/")}),
    ("hal/canbus/", {"project": ["hal/canbus/"], "gen": False, "system_not": NOT_PURE}),
    # The emulated boards: the robot's side of the bus, beside the sim rig, never in the HAL;
    # they speak the codec and take the backend's URL (sc_url.h).
    ("sim_rig/valve_emu/", {"project": ["sim_rig/valve_emu/", "hal/canbus/",
                                        "hal/socketcan/sc_url.h", "robot/"],
                            "gen": False, "system_not": NOT_PURE}),
    # The HAL and its backends: no controller, no emulator, no sim rig; a backend sees the
    # contract and its own folder (the CAN one also the codec), never another backend; hal.c
    # names the backends' ops without their headers.
    ("hal/sim/", {"project": ["hal/sim/", "hal/hal.h", "robot/", "lcm_types/"], "gen": True,
                  "system_not": ("ode/", "Eigen/") + LINUX_CAN}),
    ("hal/socketcan/", {"project": ["hal/socketcan/", "hal/canbus/", "hal/hal.h", "robot/",
                                    "lcm_types/"],
                        "gen": True, "system_not": ("ode/", "Eigen/") + LINUX_CAN}),
    # The mem backend: the contract alone (no LCM: nothing is encoded).
    ("hal/mem/", {"project": ["hal/mem/", "hal/hal.h", "robot/"], "gen": False,
                  "system_not": ("ode/", "Eigen/") + LINUX_CAN}),
    # The contract itself: no transport (no LCM, no backend header).
    ("hal/", {"project": ["hal/hal.h", "robot/"], "gen": False, "system_not": NOT_PURE}),
    # The messages: below the HAL (NEVER says so as well).
    ("lcm_types/", {"project": ["lcm_types/", "robot/"], "gen": True,
                    "system_not": ("ode/", "Eigen/") + LINUX_CAN}),
    # The sim rig poses as the robot: the I/O types and messages, the emulated boards; never
    # the controller or the HAL.
    ("sim_rig/", {"project": ["sim_rig/", "robot/", "hal/canbus/canbus.h", "lcm_types/"],
                  "gen": True}),
    ("tools/", {"project": ["firmware/", "hal/", "lcm_types/", "robot/", "sim_rig/", "tools/"],
                "gen": True}),
    ("tests/", {"project": ["firmware/", "hal/", "lcm_types/", "robot/", "sim_rig/", "tools/",
                            "tests/"], "gen": True}),
]
# Arrows that must never exist, whatever RULES say: checked apart from them (a widened rule
# cannot let one in; tests/check_includes.sh shows it on a copy with the lcm_types rule
# widened), and no rule may allow one. (from folder, to prefix, why).
PROJECT_TOPS = ("firmware/", "hal/", "lcm_types/", "robot/", "sim_rig/", "tools/", "tests/")
NEVER = [("lcm_types/", "hal/", "the messages are below the HAL: lcm_types/ includes only "
          "lcm_types/, robot/ and LCM types")] + [
    ("robot/", top, "robot/ is the bottom: it includes only robot/ and ISO C")
    for top in PROJECT_TOPS if top != "robot/"]
SOURCES = (".c", ".h", ".cc", ".hh", ".inc")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def rule_for(path):
    best = None
    for prefix, rule in RULES:
        if prefix.endswith("/"):
            hit = path.startswith(prefix)
        else:
            hit = path == prefix or os.path.splitext(path)[0] == prefix
        if hit and (best is None or len(prefix) > len(best[0])):
            best = (prefix, rule)
    return best


def allowed(rule, quoted, name):
    if not quoted:
        if rule.get("system") is not None and name not in rule["system"]:
            return "only ISO C headers here"
        if any(name.startswith(p) for p in rule.get("system_not", ())):
            return "no <%s...> here" % name.split("/")[0]
        return None
    if ".." in name.split("/") or "." in name.split("/"):
        return "project includes are named from the top of the tree, without . or .."
    if "/" not in name:
        if GENERATED.match(name):
            return None if rule["gen"] else "no LCM types here"
        return "project includes are named from the top of the tree"
    if any(name.startswith(p) for p in rule.get("not", [])):
        return "may not include %s" % name
    if any(name == p or (p.endswith("/") and name.startswith(p)) for p in rule["project"]):
        return None
    return "may include only " + ", ".join(rule["project"])


def never(path, name):
    """Why path may not include the project header name (NEVER), or None."""
    for src, dst, why in NEVER:
        if path.startswith(src) and name.startswith(dst):
            return why
    return None


def rules_consistent():
    """One line per rule that allows a NEVER arrow (a project prefix under its destination)."""
    errors = []
    for prefix, rule in RULES:
        for src, dst, why in NEVER:
            if not prefix.startswith(src):
                continue
            for p in rule["project"]:
                if p.startswith(dst) or dst.startswith(p):
                    errors.append("rule %s allows %s, which NEVER forbids: %s" % (prefix, p, why))
    return errors


def sources(root):
    for top in sorted(os.listdir(root)):
        d = os.path.join(root, top)
        if top.startswith(".") or top == "build" or not os.path.isdir(d):
            continue
        for dirpath, dirnames, files in os.walk(d):
            dirnames[:] = sorted(x for x in dirnames if not x.startswith("."))
            for f in sorted(files):
                if f.endswith(SOURCES):
                    yield os.path.relpath(os.path.join(dirpath, f), root).replace(os.sep, "/")


def check(root):
    errors = []
    n_files = n_includes = 0
    for path in sources(root):
        n_files += 1
        hit = rule_for(path)
        if hit is None:
            errors.append("%s: in no rule's folder (add one to tools/include_rules.py)" % path)
            continue
        prefix, rule = hit
        with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
            for lineno, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                n_includes += 1
                quoted = m.group(1) == '"'
                why = allowed(rule, quoted, m.group(2))
                if not why and quoted and "/" in m.group(2):
                    n = never(path, m.group(2))
                    why = n and "never: " + n
                if why:
                    inc = ('"%s"' if m.group(1) == '"' else "<%s>") % m.group(2)
                    errors.append("%s:%d: #include %s: %s (rule %s)" % (path, lineno, inc, why,
                                                                        prefix))
    return errors, n_files, n_includes


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(
        os.path.abspath(__file__)))
    errors, n_files, n_includes = check(root)
    errors = rules_consistent() + errors
    for e in errors:
        print(e)
    print("include rules: %d files, %d includes, %d broken" % (n_files, n_includes, len(errors)))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
