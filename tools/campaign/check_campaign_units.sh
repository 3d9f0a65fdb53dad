#!/usr/bin/env bash
# hyq-campaign's unit tests (spec validation, random sampling, help parsing, Wilson interval,
# failure classes), with the option table of the tree's hyq-trial. About 1 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
. "$(dirname "$0")/campaign_lib.sh"
cd "$(dirname "$0")" && "$PY" -m unittest -v test_campaign 2>&1 | tail -n 25
exit "${PIPESTATUS[0]}"
