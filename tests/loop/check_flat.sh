#!/usr/bin/env bash
# 60 s of trot on flat ground (fixed seed): no fall, no safe state, and the robot walks straight
# ahead at about the speed asked (0.1 m/s: more than 5.3 m along x in 59 s of trot; 6.15 m
# with the heading hold, 4.3 m without it: the trot turned about 85 deg in that minute).
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
trial_check flat "d['success'] and not d['fell'] and not d['safe_state'] and d['distance_m'] > 5.3 and d['lockstep_errors'] == 0" \
  --obstacle-height 0 --duration 60 --seed 7
