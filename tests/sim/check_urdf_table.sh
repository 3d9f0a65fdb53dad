#!/usr/bin/env bash
# The URDF table (robot/hyq_urdf.inc) is what robot/gen_urdf_table.py makes of the
# URDF: regenerate it from shared/data/hyq/hyq.urdf and compare. Skips if the URDF is absent.
. "$(dirname "$0")/../lib/check.sh"
# The URDF is not in this repository (no licence to copy it): it sits in ../shared beside the
# clone, as on CI; under CI its absence is a failure, elsewhere a skip.
urdf=${HYQ_URDF:-$PWD/../shared/data/hyq/hyq.urdf}
if [[ ! -r $urdf ]]; then
  [[ -n ${CI:-} ]] && fail "$urdf not readable under CI (set HYQ_URDF)"
  skip "$urdf not readable (set HYQ_URDF)"
fi
need_cmd "Debian: python3" python3
python3 robot/gen_urdf_table.py "$urdf" >"$tmp/table.inc" || fail "generator"
diff -u robot/hyq_urdf.inc "$tmp/table.inc" || fail "robot/hyq_urdf.inc differs from the URDF (regenerate it)"
ok "urdf table: matches $urdf"
