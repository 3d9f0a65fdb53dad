#!/usr/bin/env bash
# The reflex answers impacts, not lift-offs, and a step-up ends back in the trot (issue 22), graded
# by the sim rig against the simulator's truth (docs/grading.md):
#  - the demo (seed 6, the paper's 11 cm): every trigger true, and it walks on;
#  - fixed seeds at the paper's two settings: no false trigger, every impact before the apex
#    answered, the operator's trot back after the fourth foot up and walked on in it 10 s and
#    1 m at the commanded speed;
#  - a foot sliding up the face it landed against (seed 1): answered, and missed without the
#    detector's slide rule;
#  - flat ground, 20 s: no trigger at all, touchdowns felt within 5 ms of the first contact.
# TRUTH_CONFIG=FILE runs every trial with that controller config: with
# tests/loop/old_detector.conf (the detector as it was: no leg dynamics in the force, the paper's
# beta, no free-foot or height rule) this check fails.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
conf=()
[[ -n ${TRUTH_CONFIG:-} ]] && conf=(--config "$TRUTH_CONFIG")
rc=0
walked="d['walk_on']['done'] and d['walk_on']['trot_back'] and d['walk_on']['speed_ok']"
trial_check "demo seed 6" "d['reflex_true'] >= 1 and d['reflex_false'] == 0 and d['success'] and $walked" \
  --seed 6 "${conf[@]}" || rc=1
for seed in 3 12; do
  trial_check "11 cm seed $seed" \
    "d['reflex_false'] == 0 and d['impacts_missed'] == 0 and d['success'] and $walked" \
    --obstacle-height 0.11 --step-height 0.09 --seed $seed "${conf[@]}" || rc=1
  trial_check "8 cm seed $seed" \
    "d['reflex_false'] == 0 and d['impacts_missed'] == 0 and d['success'] and $walked" \
    --obstacle-height 0.08 --step-height 0.07 --seed $seed "${conf[@]}" || rc=1
done
# a front foot that landed against the face slides up it when its swing starts (a slide, seed
# 1's LF): answered with the detector's slide rule, missed without it (contact.slide_rise_m 0)
trial_check "11 cm seed 1, a slide" \
  "d['face_slides'] >= 1 and d['impacts_missed'] == 0 and d['reflex_false'] == 0 and d['success']" \
  --seed 1 "${conf[@]}" || rc=1
if [[ -z ${TRUTH_CONFIG:-} ]]; then
  printf 'contact.slide_rise_m = 0\n' >"$tmp/noslide.conf"
  trial_check "11 cm seed 1 without the slide rule: the slide missed" \
    "d['face_slides'] >= 1 and d['impacts_missed'] >= 1" --seed 1 --config "$tmp/noslide.conf" || rc=1
fi
trial_check "flat 20 s" \
  "d['reflex_triggers'] == 0 and d['touchdown_latency_p95_ms'] <= 5 and not d['fell']" \
  --obstacle-height 0 --duration 20 --seed 7 "${conf[@]}" || rc=1
exit $rc
