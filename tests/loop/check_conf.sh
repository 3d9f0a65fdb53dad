#!/usr/bin/env bash
# docs/hyqctl.conf is the documented default config: it parses, and printing the config read
# from it gives the file back (so its values are exactly ctl_default_config's).
source "$(dirname "$0")/trial_lib.sh"
need_trial
diff <($RUN "$TRIAL" --config docs/hyqctl.conf --print-config) docs/hyqctl.conf &&
  diff <($RUN "$TRIAL" --print-config) docs/hyqctl.conf && echo "docs/hyqctl.conf: up to date"
