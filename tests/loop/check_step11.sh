#!/usr/bin/env bash
# The paper's experiment (11 cm platform, 9 cm step height), two fixed seeds: all four feet end
# on the platform, no fall.
source "$(dirname "$0")/trial_lib.sh"
need_trial
rc=0
for seed in 21 22; do
  trial_check "step11 seed $seed" "d['success'] and d['feet_on_platform'] == 4" \
    --obstacle-height 0.11 --step-height 0.09 --seed $seed || rc=1
done
exit $rc
