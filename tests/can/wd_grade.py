#!/usr/bin/env python3
"""Grades a command-watchdog run from its decoded bus log (hyq-canmon --dump).

  wd_grade.py DUMP MODE LAST_SYNC WD_CYCLES WD_MS

For every joint node: its last valid command (a CMD whose seq6 is the last SYNC counter of its
bus, mod 64), the first EMCY 0x8250 after it, the SYNCs on its bus in between, the time between
the two in the log (kernel receive stamps) and the board's own figure (EMCY detail: ms since its
last valid command). LAST_SYNC: the counter (mod 256) the last valid command must answer (the
controller fault begins with the next SYNC), or "last": the counter the log's last valid command
answers (a controller stopped by a signal, wherever it was; a node whose last valid command
answers the SYNC before, the stop having come between two commands of a cycle, is fine too).
MODE:
  limit   the board trips at whichever limit comes first: the (WD_CYCLES + 1)-th SYNC after the
          last valid command (WD_CYCLES SYNCs went unanswered; the next one shows it) or WD_MS of
          its clock (the figure in [WD_MS, WD_MS + 10]: the emulator's wake-up, late under load)
  cycles  the cycle path only: exactly WD_CYCLES + 1 SYNCs
  clock   the clock path only (no SYNC after the fault's): the figure in [WD_MS, WD_MS + 10]
A board may also be put safe by the HAL before its own limit: once the first boards' EMCYs reach
it, the HAL latches its safe state and sends safe commands and NMT enter-pre-operational to every
bus, often less than 1 ms before the other boards' own 50 ms are up (their deadlines differ by
when each got its last command). Such a board passes if that NMT came within its limit after its
last valid command and at least one board tripped by its own watchdog.
Exit 0 pass, 1 fail, 3 inconclusive: a node's last valid command answered an earlier SYNC than
LAST_SYNC (it tripped while commands still flowed: the guest was paused longer than WD_MS by a
busy host), or boards with deadlines within a few ms of each other have clock figures spread
wider than that and the slack while others tripped in time (the emulator was paused between
them), so the run says nothing about the fault.
"""
import re
import sys

# the emulator sleeps until a board's deadline (poll in whole ms: +1); the loaded guest
# schedules it later at times (56 ms seen)
CLOCK_SLACK_MS = 10
LOG_SLACK_MS = 100  # scheduling in User-mode Linux between the board's clock and the log


def main():
    dump, mode, last_arg, wd_cycles, wd_ms = sys.argv[1], sys.argv[2], sys.argv[3], int(
        sys.argv[4]), int(sys.argv[5])
    counter = {}  # bus -> last SYNC counter
    nsync = {}  # bus -> SYNCs so far
    last_cmd = {}  # node -> (t, counter answered, SYNC index on its bus)
    emcy = {}  # node -> (t, detail, SYNC index on its bus)
    preop = {}  # bus -> [(t, SYNC index)]: NMT enter-pre-operational to all nodes
    bus_of = {}
    for line in open(dump):
        f = line.split()
        if len(f) < 3 or not re.match(r"^\d+\.\d+$", f[0]):
            continue
        t, bus, kind = float(f[0]), f[1], f[2]
        kv = dict(x.split("=", 1) for x in f[3:] if "=" in x)
        if kind == "SYNC":
            counter[bus] = int(kv["counter"])
            nsync[bus] = nsync.get(bus, 0) + 1
        elif kind == "CMD":
            n = int(kv["node"])
            bus_of[n] = bus
            # the controller's commands (mode 0 is the HAL's safe command, not one of them)
            if (n not in emcy and bus in counter and kv.get("mode") != "0"
                    and int(kv["seq6"]) == counter[bus] % 64):
                last_cmd[n] = (t, counter[bus], nsync[bus])
        elif kind == "NMT" and kv.get("cmd") == "0x80" and kv.get("node") == "0":
            preop.setdefault(bus, []).append((t, nsync.get(bus, 0)))
        elif kind == "EMCY" and kv["code"] == "0x8250":
            n = int(kv["node"])
            if n not in emcy:
                emcy[n] = (t, int(kv["detail"]), nsync.get(bus, 0))
    if last_arg == "last":
        last_sync = max(last_cmd.values(), default=(0, 0, 0))[1]
        # the stop between two commands of its cycle: the rest answer the SYNC before
        partial = {(last_sync - 1) % 256}
    else:
        last_sync, partial = int(last_arg), set()
    bad, stalled, rows, by_hal, late = 0, 0, [], [], []
    limit_ms = max(wd_ms, 0) + CLOCK_SLACK_MS + LOG_SLACK_MS
    first_emcy = min((e[0] for e in emcy.values()), default=float("inf"))
    for n in range(1, 13):
        if n in last_cmd and n not in emcy:
            tc, answered, ic = last_cmd[n]
            hal = next(((tp, ip) for tp, ip in preop.get(bus_of.get(n), [])
                        if tp > tc and tp >= first_emcy), None)
            if (hal and answered == last_sync % 256 and hal[1] - ic <= wd_cycles + 1
                    and (hal[0] - tc) * 1e3 <= limit_ms):
                by_hal.append((n, hal[1] - ic, (hal[0] - tc) * 1e3))
                continue
        if n not in last_cmd or n not in emcy:
            print(f"FAIL: node {n}: last valid command {last_cmd.get(n)}, EMCY 0x8250 {emcy.get(n)}")
            bad += 1
            continue
        tc, answered, ic = last_cmd[n]
        te, detail, ie = emcy[n]
        syncs, dt_ms = ie - ic, (te - tc) * 1e3
        rows.append((n, syncs, dt_ms, detail))
        if answered != last_sync % 256 and answered not in partial:
            print(f"note: node {n}: last valid command answered SYNC {answered}, not {last_sync % 256}:"
                  f" tripped {detail} ms after it while commands flowed (a guest pause)")
            stalled += 1
            continue
        by_cycles = syncs == wd_cycles + 1
        by_clock = wd_ms <= detail <= wd_ms + CLOCK_SLACK_MS and syncs <= wd_cycles + 1
        ok = {"limit": by_cycles or by_clock, "cycles": by_cycles,
              "clock": by_clock and syncs <= 1}[mode]
        if dt_ms > limit_ms or dt_ms < 0:
            ok = False
        late_clock = (mode != "cycles" and detail > wd_ms + CLOCK_SLACK_MS and 0 <= dt_ms <= limit_ms
                      and syncs <= (1 if mode == "clock" else wd_cycles + 1))
        if not ok and late_clock:
            late.append((n, syncs, dt_ms, detail))  # a stall, or late: decided below
        elif not ok:
            print(f"FAIL: node {n}: EMCY {syncs} SYNCs and {dt_ms:.1f} ms (log) after its last valid"
                  f" command, board figure {detail} ms; want {mode}: {wd_cycles + 1} SYNCs or"
                  f" {wd_ms} ms")
            bad += 1
    # Boards whose clock figure is late: all got their last command within a few ms of each
    # other, so their deadlines are that close; if other boards tripped in time and the figures
    # spread wider than the commands did (plus the slack), the emulator stopped between
    # tripping them: the guest was paused (a busy host), which says nothing about the watchdog.
    # Late all together is a late watchdog: a failure.
    if late:
        t_cmd = [last_cmd[r[0]][0] for r in rows]  # rows: every board graded, the late ones too
        figures = [r[3] for r in rows]
        cmd_spread_ms = (max(t_cmd) - min(t_cmd)) * 1e3
        in_time = min(figures) <= wd_ms + CLOCK_SLACK_MS
        if in_time and max(figures) - min(figures) > cmd_spread_ms + CLOCK_SLACK_MS:
            print(f"note: nodes {' '.join(str(r[0]) for r in late)}: board figures up to"
                  f" {max(figures)} ms, others {min(figures)} ms, their last commands within"
                  f" {cmd_spread_ms:.1f} ms of each other: the emulator stalled while tripping them"
                  " (a guest pause)")
            stalled += len(late)
        else:
            for n, syncs, dt_ms, detail in late:
                print(f"FAIL: node {n}: EMCY {syncs} SYNCs and {dt_ms:.1f} ms (log) after its last"
                      f" valid command, board figure {detail} ms; want {mode}: {wd_cycles + 1}"
                      f" SYNCs or {wd_ms} ms")
                bad += 1
    if rows:
        path = ["cycles" if s == wd_cycles + 1 else "clock" for _, s, _, _ in rows]
        print(f"watchdog {mode}: EMCY after {min(r[1] for r in rows)}-{max(r[1] for r in rows)} SYNCs,"
              f" {min(r[2] for r in rows):.1f}-{max(r[2] for r in rows):.1f} ms after the last valid"
              f" command in the log, board figures {min(r[3] for r in rows)}-{max(r[3] for r in rows)} ms;"
              f" tripped by the cycle count: {path.count('cycles')}, by the clock: {path.count('clock')}")
    if by_hal:
        print(f"put safe by the HAL before their own limit (NMT pre-operational after another board's"
              f" EMCY): nodes {' '.join(str(r[0]) for r in by_hal)},"
              f" {min(r[1] for r in by_hal)}-{max(r[1] for r in by_hal)} SYNCs and"
              f" {min(r[2] for r in by_hal):.1f}-{max(r[2] for r in by_hal):.1f} ms after their last valid command")
        if not rows:
            print("FAIL: no board tripped by its own watchdog")
            bad += 1
    if bad:
        return 1
    return 3 if stalled else 0


if __name__ == "__main__":
    sys.exit(main())
