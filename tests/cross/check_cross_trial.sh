#!/usr/bin/env bash
# The aarch64 hyq-trial, run under qemu-aarch64, gives the same outcome as the native one on the
# same seed: success and the number of reflex triggers. (Bit-identical physics is not expected:
# Debian's arm64 ODE is built with fused multiply-adds and libm rounds differently, so which leg
# meets the face first may change; the outcome must not.)
# Run by tools/test-all.sh after the aarch64 build, with NATIVE and CROSS pointing at both bins.
set -u
sysroot=$PWD/build/sysroot-aarch64
command -v qemu-aarch64 >/dev/null || { echo "SKIP: qemu-aarch64 missing"; exit 77; }
opts=(--quiet --obstacle-height 0.11 --step-height 0.09 --seed 3)
nat=$("$NATIVE/hyq-trial" "${opts[@]}" | tail -n 1) || { echo "native hyq-trial failed"; exit 1; }
x=$(qemu-aarch64 -L /usr/aarch64-linux-gnu -E LD_LIBRARY_PATH=$sysroot/usr/lib/aarch64-linux-gnu \
    "$CROSS/hyq-trial" "${opts[@]}" | tail -n 1) || { echo "aarch64 hyq-trial failed"; exit 1; }
echo "native:  $nat"
echo "aarch64: $x"
python3 - "$nat" "$x" <<'PY'
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
keys = ["success", "reflex_triggers"]
bad = [k for k in keys if a.get(k) != b.get(k)]
for k in keys + ["fell", "feet_on_platform", "reflex_per_leg", "sim_time_s"]:
    print(f"  {k:18s} native {a.get(k)!s:14s} aarch64 {b.get(k)}")
print("cross trial:", "same outcome" if not bad else "DIFFERENT: " + ", ".join(bad))
sys.exit(1 if bad else 0)
PY
