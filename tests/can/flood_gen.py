#!/usr/bin/env python3
"""The junk of the HIL flood (check_hil_flood.sh) as a candump -L log for canplayer.

    flood_gen.py SEED > flood.log

Three streams, interleaved by time (docs/can-bus.md, section 10):
  A  vcan0, 3000 frames 2 ms apart: random id (0x000..0x7ff), length 0..8 and data;
  B  vcan0, 1000 frames 3 ms apart: node 2's state id 0x182; every other one random length
     and data, the rest well-formed state frames (random q, qd, tau and seq, the OPERATIONAL
     state without fault bits): stale unless the seq happens to be the current one (1 in 256);
  C  vcan2, 1000 frames 3 ms apart: node 1's state id 0x181 (its bus is vcan0), length 8,
     random data (foreign: the backend must never take it);
  D  vcan0, 1500 frames 2 ms apart at the protocol's ids of vcan0's boards (nodes 1-3): NMT,
     SYNC, and each node's EMCY, state, command and heartbeat ids, random length and data.
Junk, not impersonation: a frame is drawn again when it would decode (hal/canbus/canbus.c
rules) as a message only the master sends (a valid NMT or SYNC: on the robot only the
controller sends those, and every board must obey them) or as a node's own fault report on
that node's bus (a valid EMCY, a FAULT heartbeat, a state frame with the FAULT state or a
fault bit, or a state frame of node 2 that is not OPERATIONAL: by the protocol that is the node
speaking, and the robot must go safe). Everything
else stays: frames at every id that do not decode (NMT and SYNC ids included), random
commands, heartbeats, and state frames that decode but are stale (their seq is random).
check_hil_flood.sh checks the result with the C codec (hyq-canmon --dump) before using it.
"""
import random
import sys

NMT, SYNC, EMCY, STATE, HB = 0x000, 0x080, 0x080, 0x180, 0x700
IMU_NODE = 13


def i16(d, k):
    v = d[k] | (d[k + 1] << 8)
    return v - 0x10000 if v & 0x8000 else v


def forbidden(can_id, d, bus):
    """True if the frame decodes as a master frame, or as a node on bus reporting a fault or
    that it is not OPERATIONAL."""
    n = len(d)
    if can_id == NMT:
        return n == 2 and d[0] in (0x01, 0x80, 0x81) and d[1] <= IMU_NODE
    if can_id == SYNC:
        return n == 1
    fn, node = can_id & 0x780, can_id & 0x07F
    if not 1 <= node <= 12 or (node - 1) * 4 // 12 != bus:
        return False  # unknown node, the IMU (not on a joint bus), or foreign: never obeyed
    if fn == EMCY:
        return n == 8 and d[3] <= 3 and not d[2] & 0x80
    if fn == HB:  # FAULT, or a node saying it is not OPERATIONAL (INIT, PRE-OPERATIONAL)
        return n == 1 and d[0] <= 3 and d[0] != 2
    if fn == STATE:
        valid = n == 8 and -32768 not in (i16(d, 0), i16(d, 2), i16(d, 4)) and not d[6] & 0x80
        return valid and ((d[6] & 3) != 2 or (d[6] & 0x38) != 0)
    return False


def draw(rng, can_id, length, bus):
    while True:
        cid = rng.randrange(0x800) if can_id is None else can_id
        n = rng.randrange(9) if length is None else length
        d = bytes(rng.randrange(256) for _ in range(n))
        if not forbidden(cid, d, bus):
            return cid, d


def healthy_state(rng):
    """A state frame that decodes: random readings and seq, status without fault bits."""
    d = bytearray(rng.randrange(256) for _ in range(8))
    for k in (0, 2, 4):
        if d[k] == 0 and d[k + 1] == 0x80:  # raw -32768 is "invalid"
            d[k + 1] = 0x7F
    # OPERATIONAL: a state frame whose seq happens to be the cycle's (1 in 256) is taken as the
    # node's, and one saying INIT or PRE-OPERATIONAL is the node reporting it left
    # OPERATIONAL, which rightly sends the robot safe (seen: 1 run in about 10 failed on it)
    d[6] = 2 | rng.choice((0, 0x04)) | rng.choice((0, 0x40))
    return bytes(d)


def main():
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    rng = random.Random(seed)
    t0 = 1700000000.0
    frames = []
    for k in range(3000):
        frames.append((t0 + 0.002 * k, "vcan0", *draw(rng, None, None, 0)))
    for k in range(1000):
        f = draw(rng, 0x182, None, 0) if k % 2 == 0 else (0x182, healthy_state(rng))
        frames.append((t0 + 0.0005 + 0.003 * k, "vcan0", *f))
    for k in range(1000):
        frames.append((t0 + 0.0010 + 0.003 * k, "vcan2", *draw(rng, 0x181, 8, 2)))
    ids_d = [NMT, SYNC] + [base + n for base in (EMCY, STATE, 0x200, HB) for n in (1, 2, 3)]
    for k in range(1500):
        f = draw(rng, rng.choice(ids_d), None, 0)
        frames.append((t0 + 0.0015 + 0.002 * k, "vcan0", *f))
    frames.sort()
    out = sys.stdout
    for t, ifname, cid, d in frames:
        out.write(f"({t:.6f}) {ifname} {cid:03X}#{d.hex().upper()}\n")


if __name__ == "__main__":
    main()
