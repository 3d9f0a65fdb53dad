#!/usr/bin/env bash
# The aarch64 hyq-trial, run under qemu-aarch64, gives the same outcome as the native one on the
# same seed: success, feet on the platform, and reflexes fired on both.
# Bit-identical runs are not possible here: Debian's arm64 ODE is built with fused multiply-adds
# (and libm rounds differently), so the two simulations part at the ulp level from the first
# contacts on, and the number of reflex triggers (a front foot riding the face can re-trigger)
# came out different in 3 of 3 seeds at 8 cm (e.g. 4 vs 5) while success agreed; at 11 cm,
# where the margins are thinner, one seed of one succeeded natively and fell under qemu. The
# counts are printed; the check asserts the outcome.
# Run by tools/test-all.sh after the aarch64 build, with NATIVE and CROSS pointing at both bins.
. "$(dirname "$0")/../lib/check.sh"
sysroot=$PWD/build/sysroot-aarch64
need_cmd "tools/deps.sh cross" qemu-aarch64
opts=(--quiet --obstacle-height 0.08 --step-height 0.07 --seed 1)
nat=$("$NATIVE/hyq-trial" "${opts[@]}" | tail -n 1) || fail "native hyq-trial failed"
x=$(qemu-aarch64 -L /usr/aarch64-linux-gnu -E LD_LIBRARY_PATH=$sysroot/usr/lib/aarch64-linux-gnu \
    "$CROSS/hyq-trial" "${opts[@]}" | tail -n 1) || fail "aarch64 hyq-trial failed"
echo "native:  $nat"
echo "aarch64: $x"
python3 - "$nat" "$x" <<'PY'
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
keys = ["success", "feet_on_platform"]
bad = [k for k in keys if a.get(k) != b.get(k)]
if (a["reflex_triggers"] > 0) != (b["reflex_triggers"] > 0):
    bad.append("reflex fired on one only")
for k in keys + ["reflex_triggers", "fell", "reflex_per_leg", "sim_time_s"]:
    print(f"  {k:18s} native {a.get(k)!s:14s} aarch64 {b.get(k)}")
print("cross trial:", "same outcome" if not bad else "DIFFERENT: " + ", ".join(bad))
sys.exit(1 if bad else 0)
PY
