#!/usr/bin/env bash
# The URDF table (hal/hyq_urdf.inc) is what hal/gen_urdf_table.py makes of the
# URDF: regenerate it from shared/data/hyq/hyq.urdf and compare. Skips if the URDF is absent.
set -u
# The URDF is not in this repository (no licence to copy it): it sits in ../shared beside the
# clone, as on CI; under CI its absence is a failure, elsewhere a skip.
urdf=${HYQ_URDF:-$PWD/../shared/data/hyq/hyq.urdf}
if [[ ! -r $urdf ]]; then
  [[ -n ${CI:-} ]] && { echo "FAIL: $urdf not readable under CI (set HYQ_URDF)"; exit 1; }
  echo "SKIP: $urdf not readable (set HYQ_URDF)"; exit 77
fi
command -v python3 >/dev/null || { echo "SKIP: python3 missing"; exit 77; }
tmp=$(mktemp); trap 'rm -f "$tmp"' EXIT
python3 hal/gen_urdf_table.py "$urdf" >"$tmp" || { echo "FAIL: generator"; exit 1; }
if ! diff -u hal/hyq_urdf.inc "$tmp"; then
  echo "FAIL: hal/hyq_urdf.inc differs from the URDF (regenerate it)"; exit 1
fi
echo "urdf table: matches $urdf"
