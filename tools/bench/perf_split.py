#!/usr/bin/env python3
"""Wall-time split of hyq-trial's tick from perf samples (perf record -e cpu-clock
--call-graph dwarf), with the parts of tools/bench/cg_split.py. Unlike callgrind's instruction
counts, this includes the kernel (the system calls of LCM's memq transport) and the real cost of
cache misses; it is a sample, so it varies by a few tenths of a percent per part.

usage: perf script -F ip,sym,dso -i perf.data | perf_split.py US_PER_STEP
"""
import os
import sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cg_split  # noqa: E402


def samples(f):
    frames = []
    for line in f:
        line = line.rstrip("\n")
        if not line.strip():
            if frames:
                yield frames
            frames = []
            continue
        if not line.startswith("\t") and not line.startswith(" "):
            continue  # a header line (with other -F fields)
        parts = line.split(None, 1)
        if len(parts) < 2:
            continue
        rest = parts[1]
        dso = rest[rest.rfind("(") + 1:-1] if rest.endswith(")") else ""
        sym = rest[:rest.rfind(" (")] if rest.endswith(")") else rest
        sym = sym.replace(" (inlined)", "")
        sym = sym.split("+0x")[0]
        frames.append((cg_split.short(sym), dso))
    if frames:
        yield frames


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    us_step = float(sys.argv[1])
    parts = defaultdict(int)
    kern = defaultdict(int)
    total = 0
    for fr in samples(sys.stdin):
        names = [n for n, _ in fr]
        if "main" not in names:
            part = cg_split.SETUP
        else:
            i = names.index("main")
            j = i - 1  # frames run leaf first: main's callee, past the loop's own frames
            while j >= 0 and names[j] in cg_split.TRANSPARENT:
                j -= 1
            child = names[j] if j >= 0 else names[i - 1] if i > 0 else "main"
            if i == 0:
                part = "main itself"
            elif j < 0:
                part = cg_split.LOOP_SELF
            else:
                part = cg_split.classify(child)
            if part is None:
                part = "other (%s)" % child
            if part == cg_split.SIM_STEP:
                if "dWorldStep" in names:
                    part = "physics (dWorldStep)"
                elif "dSpaceCollide2" in names or "dJointGroupEmpty" in names:
                    part = "collision (dSpaceCollide2 + contact joints)"
                elif "hyq_sim::sample" in names:
                    part = "sensors (noise RNG, IMU) hyq_sim::sample"
                else:
                    part = "sim rest (valves, joint read, feedback)"
        parts[part] += 1
        if "kernel" in fr[0][1]:
            kern[part] += 1
        total += 1
    setup = parts.pop(cg_split.SETUP, 0)
    loop = sum(parts.values())
    print("wall-time split per tick (perf cpu-clock samples: %d in the loop, %d in setup):" % (
        loop, setup))
    print("  %-58s %7s %9s %9s" % ("part", "share", "est. us", "of it kernel"))
    other = 0
    for name, n in sorted(parts.items(), key=lambda kv: -kv[1]):
        if n < 0.002 * loop:
            other += n
            continue
        print("  %-58s %6.1f%% %9.2f %8.1f%%" % (name, 100.0 * n / loop, us_step * n / loop,
                                                 100.0 * kern[name] / n))
    if other:
        print("  %-58s %6.1f%% %9.2f" % ("(parts under 0.2 %)", 100.0 * other / loop,
                                          us_step * other / loop))
    tr = sum(n for p, n in parts.items() if p.startswith("HAL/"))
    print("  %-58s %6.1f%% %9.2f %8.1f%%" % ("= HAL/transport, all", 100.0 * tr / loop,
                                             us_step * tr / loop,
                                             100.0 * sum(k for p, k in kern.items()
                                                         if p.startswith("HAL/")) / max(tr, 1)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
