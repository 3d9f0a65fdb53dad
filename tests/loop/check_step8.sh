#!/usr/bin/env bash
# The paper's first protocol (8 cm platform, 7 cm step height), two fixed seeds: all four feet
# end on the platform, no fall.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
rc=0
for seed in 11 12; do
  trial_check "step8 seed $seed" "d['success'] and d['feet_on_platform'] == 4" \
    --obstacle-height 0.08 --step-height 0.07 --seed $seed || rc=1
done
exit $rc
