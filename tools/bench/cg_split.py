#!/usr/bin/env python3
"""Where the time of a closed-loop tick goes: groups a callgrind profile of hyq-trial by part.

usage: cg_split.py CALLGRIND_OUT STEPS [US_PER_STEP]
       cg_split.py --heap SHORT.out STEPS_SHORT LONG.out STEPS_LONG
Reads the call graph (self cost per function, inclusive cost per caller -> callee edge) and
splits what main() spends into parts by the function it calls (rules below); the simulator step
is split further by the ODE entry points it reaches. Prints instructions per tick and shares, and
with US_PER_STEP (measured wall time of one tick) a wall-time estimate per part, pro rata to
instructions (an estimate: the parts do not run at the same instructions per cycle).
--heap: the allocator calls per tick in steady state, from two profiles of the same trial run
for different lengths: (calls of the long run - calls of the short) / (the ticks between), so
set-up and the first ticks (buffers growing to size) cancel out.
"""
import re
import sys
from collections import defaultdict


def parse(path):
    """self[fn], edge[(fn, callee)] (inclusive cost of those calls), in the first event (Ir);
    ncalls[(fn, callee)]."""
    names = {}
    self_cost = defaultdict(int)
    edge = defaultdict(int)
    ncalls = defaultdict(int)
    fn = None
    cfn = None
    pending_call = False
    rx_name = re.compile(r"\((\d+)\)(?: (.*))?")

    def name_of(spec):
        m = rx_name.match(spec)
        if not m:
            return spec
        if m.group(2) is not None:
            names[m.group(1)] = m.group(2)
        return names.get(m.group(1), spec)

    with open(path) as f:
        for line in f:
            if not line or line[0] == "\n":
                continue
            c = line[0]
            if c.isdigit() or c in "+-*":
                parts = line.split()
                cost = int(parts[1]) if len(parts) > 1 else 0
                if pending_call:
                    edge[(fn, cfn)] += cost
                    pending_call = False
                else:
                    self_cost[fn] += cost
            elif line.startswith("fn="):
                fn = name_of(line[3:].rstrip("\n"))
            elif line.startswith("cfn="):
                cfn = name_of(line[4:].rstrip("\n"))
            elif line.startswith("calls="):
                pending_call = True
                ncalls[(fn, cfn)] += int(line[6:].split()[0])
            elif line.startswith("summary:") or line.startswith("totals:"):
                total = int(line.split()[1])
    PARSED_CALLS.clear()
    PARSED_CALLS.update(ncalls)
    return self_cost, edge, total


PARSED_CALLS = {}  # call counts of the last parse (kept out of parse's tuple for its callers)


# Parts of main's own callees, by name (first match wins).
RULES = [
    ("sim step", r"^hyq_sim_step$"),
    ("controller (ctl_step)", r"^ctl_(step|gait_command)$"),
    ("HAL/transport: state out (encode+publish)", r"^(hyq_robot_state_t_publish|publish_state)$"),
    ("HAL/transport: truth out (encode+publish)", r"^hyq_sim_truth_t_publish$"),
    ("HAL/transport: status+events out",
     r"^((hyq_ctl_status_t|hyq_event_t)_(publish|encode)|publish_status|publish_events|"
     r"lcm_publish|lcm_memq_publish|ctl_msg_from_(status|event)|status_counters)$"),
    ("HAL/transport: hal_wait/read (dispatch, decode state)",
     r"^(hal_(wait|read|events)|(sim|mem)_(wait|read)|hyq_robot_state_t_decode|hyq_msg_to_state)$"),
    ("HAL/transport: hal_write (encode+publish cmd)", r"^(hal_write|(sim|mem)_write|publish_cmd)$"),
    ("HAL/transport: sim side dispatch (decode cmd)", r"^lcm_handle(_timeout)?$"),
    ("truth/contacts/state copies", r"^hyq_sim_get_(truth|contacts|state)$"),
    ("grading",
     r"^(hyq_grade_update|hyq_grade_fell|hyq_grade_success|grade_sample|grade_event)$"),
    ("logging (printf, trace)", r"^(printf|fprintf|puts|_IO_printf|__printf_chk|__fprintf_chk)$"),
    ("setup and teardown", r"^(hyq_sim_create|hyq_sim_destroy|ctl_init|ctl_default_config|"
     r"ctl_check_config|lcm_create|lcm_destroy|lcm_subscribe|hal_sim_open_lcm|hal_close|"
     r"hal_sim_get_counters|hyq_grade_init|grade_init|grade_finish|grade_json|"
     r"hyq_grade_write_json|open_memstream|fclose|free|parse_opts|hyq_sim_get_stats|"
     r"hyq_sim_config_.*|lcm_eventlog_.*)$"),
]

# The loop's own functions (firmware/app/loop.c, shared with hyqctl): not a part, a frame.
# Their callees are split by RULES as main's are; their own instructions are "loop itself".
TRANSPARENT = {"loop_cycle", "on_state", "on_no_state", "tick", "backend_events", "publish",
               "publish_event", "echo_state_cmd"}
LOOP_SELF = "loop itself (loop_cycle, on_state, tick)"

SIM_STEP = "sim step"
SETUP = "setup and teardown"


def classify(callee):
    """The part of a function main() calls (or None)."""
    for part, rx in RULES:
        if re.search(rx, callee):
            return part
    return None


def short(name):
    return re.sub(r"\(.*", "", name)


HEAP_FNS = ("malloc", "calloc", "realloc", "free")


def heap_calls(path):
    """Allocator calls in a profile: {fn: count}, {(fn, caller): count}."""
    parse(path)
    per, by = defaultdict(int), defaultdict(int)
    for (f, callee), n in PARSED_CALLS.items():
        if short(callee) in HEAP_FNS:
            per[short(callee)] += n
            by[(short(callee), short(f))] += n
    return per, by


def heap_main(a, steps_a, b, steps_b):
    (pa, ba), (pb, bb) = heap_calls(a), heap_calls(b)
    ticks = steps_b - steps_a
    if ticks <= 0:
        sys.stderr.write("cg_split --heap: the second run must be the longer\n")
        return 2
    print("  heap calls per tick in steady state (ticks %d-%d): %s" % (
        steps_a, steps_b, ", ".join("%s %.3f" % (f, (pb[f] - pa[f]) / ticks) for f in HEAP_FNS)))
    grew = sorted(((k, bb[k] - ba.get(k, 0)) for k in bb if bb[k] > ba.get(k, 0)),
                  key=lambda kv: -kv[1])[:4]
    if grew:
        print("  of them: %s" % ", ".join("%s<-%s %d" % (f, c, n) for (f, c), n in grew))
    return 0


def main():
    if len(sys.argv) == 6 and sys.argv[1] == "--heap":
        return heap_main(sys.argv[2], int(sys.argv[3]), sys.argv[4], int(sys.argv[5]))
    if len(sys.argv) not in (3, 4):
        sys.stderr.write(__doc__)
        return 2
    self_cost, edge, total = parse(sys.argv[1])
    steps = int(sys.argv[2])
    us_step = float(sys.argv[3]) if len(sys.argv) == 4 else None
    incl = defaultdict(int)
    for f, c in self_cost.items():
        incl[f] += c
    for (f, g), c in edge.items():
        if f != g:
            incl[f] += c
    by_short = defaultdict(int)
    for f, c in incl.items():
        by_short[short(f)] = max(by_short[short(f)], c)

    def g(name):
        return by_short.get(name, 0)

    main_fn = next((f for f in incl if short(f) == "main"), None)
    if main_fn is None:
        sys.stderr.write("cg_split: no main() in the profile (built with -g?)\n")
        return 1
    parts = defaultdict(int)
    unmatched = defaultdict(int)
    callees = defaultdict(list)
    for (f, callee), c in edge.items():
        if f != callee:
            callees[f].append((callee, c))

    def split(fn, depth):
        for callee, c in callees[fn]:
            if callee == main_fn:
                continue
            if short(callee) in TRANSPARENT and depth < 8:
                parts[LOOP_SELF] += self_cost[callee]
                split(callee, depth + 1)
                continue
            part = classify(short(callee))
            if part:
                parts[part] += c
            else:
                unmatched[short(callee)] += c
    split(main_fn, 0)
    parts["main itself (loop, inlined publish helpers' copies)"] += self_cost[main_fn]
    parts["other (unmatched callees of main)"] += sum(unmatched.values())
    outside = total - incl[main_fn]
    setup = parts.pop("setup and teardown", 0) + outside

    # The sim step, split by what ODE and the rig do inside it.
    sim = parts.pop("sim step", 0)
    physics = g("dWorldStep")
    collision = g("dSpaceCollide2") + g("dJointGroupEmpty")
    sensors = g("hyq_sim::sample")
    sim_rows = [("physics (dWorldStep)", physics),
                ("collision (dSpaceCollide2 + contact joints)", collision),
                ("sensors (noise RNG, IMU) hyq_sim::sample", sensors),
                ("sim rest (valves, joint read, feedback)", sim - physics - collision - sensors)]
    loop = sum(parts.values()) + sim
    print("per closed-loop tick (%d ticks, callgrind instruction counts; setup and teardown, "
          "%.0f instr/tick amortised, excluded):" % (steps, setup / steps))
    hdr = "  %-58s %12s %7s" % ("part", "instr/tick", "share")
    if us_step:
        hdr += " %9s" % "est. us"
    print(hdr)

    def row(name, c):
        s = "  %-58s %12.0f %6.1f%%" % (name, c / steps, 100.0 * c / loop)
        if us_step:
            s += " %9.2f" % (us_step * c / loop)
        print(s)

    for name, c in sim_rows:
        row(name, c)
    transport = 0
    for name, c in sorted(parts.items(), key=lambda kv: -kv[1]):
        if name.startswith("HAL/transport"):
            transport += c
    order = ["controller (ctl_step)"] + sorted(p for p in parts if p.startswith("HAL/")) + [
        LOOP_SELF, "truth/contacts/state copies", "grading", "logging (printf, trace)",
        "main itself (loop, inlined publish helpers' copies)", "other (unmatched callees of main)"]
    for name in order:
        if name in parts:
            row(name, parts[name])
    row("= HAL/transport, all", transport)
    row("= total loop", loop)
    # Heap traffic per tick (setup's few calls amortised in): who calls the allocator.
    alloc = defaultdict(int)
    for (f, callee), n in PARSED_CALLS.items():
        if short(callee) in ("malloc", "calloc", "realloc", "free"):
            alloc[(short(callee), short(f))] += n
    per = defaultdict(float)
    for (a, _), n in alloc.items():
        per[a] += n / steps
    top = sorted(alloc.items(), key=lambda kv: -kv[1])[:6]
    print("  heap calls per tick: %s; main callers: %s" % (
        ", ".join("%s %.1f" % (a, per[a]) for a in ("malloc", "calloc", "realloc", "free")
                  if per[a] > 0),
        ", ".join("%s<-%s %.1f" % (a, f, n / steps) for (a, f), n in top)))
    big = sorted(unmatched.items(), key=lambda kv: -kv[1])[:4]
    if big and sum(unmatched.values()) > 0.005 * loop:
        print("  (unmatched: %s)" % ", ".join("%s %.0f" % (n, c / steps) for n, c in big))
    return 0


if __name__ == "__main__":
    sys.exit(main())
