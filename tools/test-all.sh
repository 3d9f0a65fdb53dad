#!/usr/bin/env bash
# `make test`: every test, in the order that fails fastest.
#   1. unit tests under ASan+UBSan (build/san)
#   2. native build, integration checks (closed loop, LCM, HIL on vcan)  (build/)
#   3. aarch64 cross build (all), unit tests and one trial under qemu     (build/aarch64),
#      then the Debian packages of both trees (tools/deploy/check_deb.sh)
#   4. format check
# The last line sums the counts of all stages: "test: N passed, M failed, K skipped".
set -u
top=$(cd "$(dirname "$0")/.." && pwd); cd "$top"
export TEST_COUNTS; TEST_COUNTS=$(mktemp); trap 'rm -f "$TEST_COUNTS"' EXIT
jobs=-j$(nproc)
status=0
stage() { echo; echo "######## $1"; }

# Installs what is missing (quiet, under a second, when everything is there).
tools/deps.sh test || { echo "test: 0 passed, 1 failed, 0 skipped"; exit 1; }

stage "unit tests, ASan+UBSan (build/san)"
make --no-print-directory $jobs O=build/san SAN=1 unit || status=1
stage "native build and integration checks (build/)"
{ make --no-print-directory $jobs O=build all && make --no-print-directory O=build integ; } || status=1
stage "aarch64 build, unit tests and a trial under qemu (build/aarch64)"
if make --no-print-directory $jobs O=build/aarch64 ARCH=aarch64 all; then
  make --no-print-directory O=build/aarch64 ARCH=aarch64 unit || status=1
  NATIVE=build/bin CROSS=build/aarch64/bin tools/run-checks.sh tests/cross/check_cross_trial.sh \
    || status=1
  # Both trees built: the amd64 and arm64 packages (make deb), lintian, arm64 under qemu.
  O=build BIN=build/bin tools/run-checks.sh tools/deploy/check_deb.sh || status=1
else
  status=1; echo "0 1 0" >> "$TEST_COUNTS"
fi
stage "format check"
if make --no-print-directory format-check; then echo "1 0 0" >> "$TEST_COUNTS"
else echo "0 1 0" >> "$TEST_COUNTS"; status=1; fi

read -r p f k < <(awk '{p+=$1; f+=$2; k+=$3} END {print p+0, f+0, k+0}' "$TEST_COUNTS")
# A stage that died before counting anything must still fail the run.
(( status != 0 && f == 0 )) && f=1
echo
echo "test: $p passed, $f failed, $k skipped"
exit $status
