#!/usr/bin/env bash
# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
# The fast tier (make check): every test without the `system` marker, i.e. none that starts a
# process or a DDS participant (conftest.py enforces it), in two pytest processes side by side,
# one per core, of about the same length: mmr_control's tests with the formation report's, and
# all the others. Extra arguments go to both.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
opts=(-m 'not system' -q -p no:cacheprovider "$@")
first=(ros2_ws/src/mmr_control ros2_ws/src/mmr_bringup/test/test_formation_report.py)
python -m pytest "${opts[@]}" "${first[@]}" >"$logs/control" 2>&1 &
control=$!
python -m pytest "${opts[@]}" "${first[@]/#/--ignore=}" >"$logs/others" 2>&1 &
others=$!
wait "$control"; rc_control=$?
wait "$others"; rc_others=$?
echo '=== mmr_control, formation report ==='; cat "$logs/control"
echo '=== everything else ==='; cat "$logs/others"
# pytest exit 5 (nothing collected) counts as a failure: the split must cover the suite.
exit $(( rc_control != 0 || rc_others != 0 ))
