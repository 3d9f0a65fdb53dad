#!/usr/bin/env bash
# The reflex's contribution, as a regression check: where the reflex decides (11 cm platform
# with a 5 cm step height, well below the step), three fixed seeds succeed with the reflex and
# none without it (the feet stall at the face). It fails when the reflex is disabled or broken:
# REFLEX_FORCE=off runs the "on" half with the reflex off too, to show that (docs/closed-loop.md).
# At the paper's own points the baseline succeeds as well (the sphere foot rolls over the
# corner), so they cannot show it; `make trials` has both side by side. (Seed 3, here before,
# has failed since success includes the walk-on: its RH shank stays on the edge; seeds 1-30 at
# this point: 27 succeed with the reflex, none without.)
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
on=${REFLEX_FORCE:-on}
rc=0
for seed in 1 17 29; do
  trial_check "Hs 5 cm, reflex $on, seed $seed" \
    "d['success'] and d['feet_on_platform'] == 4 and sum(d['reflex_per_leg'][:2]) >= 1" \
    --obstacle-height 0.11 --step-height 0.05 --reflex "$on" --seed $seed || rc=1
  trial_check "Hs 5 cm, reflex off, seed $seed" \
    "not d['success'] and d['feet_on_platform'] < 2 and d['reflex_triggers'] == 0" \
    --obstacle-height 0.11 --step-height 0.05 --reflex off --seed $seed || rc=1
done
exit $rc
