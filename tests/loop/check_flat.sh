#!/usr/bin/env bash
# 20 s of trot on flat ground (fixed seed): no fall, no safe state, the robot walks forward at
# roughly the speed asked (0.1 m/s: at least 1.4 m in 19 s of trot).
source "$(dirname "$0")/trial_lib.sh"
need_trial
trial_check flat "d['success'] and not d['fell'] and not d['safe_state'] and d['distance_m'] > 1.4 and d['lockstep_errors'] == 0" \
  --obstacle-height 0 --duration 20 --seed 7
