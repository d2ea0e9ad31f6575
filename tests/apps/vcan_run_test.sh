#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# hehpa-vcan-run as a user's CI calls it: the interfaces exist, the command sees the caller's
# directory and environment, its exit status is returned, and bad usage exits 2.
set -uo pipefail
run=${1:?usage: vcan_run_test.sh PATH/TO/hehpa-vcan-run}
fail() { echo "vcan_run_test: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
HEHPA_VCAN_RUN_PROBE=yes "$run" -n 3 -- sh -c \
  'ip link show vcan2 | grep -q "vcan2: .*UP" && [ "$HEHPA_VCAN_RUN_PROBE" = yes ] && [ "$PWD" = "'"$work"'" ] && echo seen > marker && exit 7'
status=$?
[ "$status" -eq 7 ] || fail "expected the command's status 7, got $status"
[ "$(cat marker 2>/dev/null)" = seen ] || fail "the command did not run in the caller's directory"
"$run" -n x -- true 2>/dev/null
[ $? -eq 2 ] || fail "-n x should exit 2"
"$run" 2>/dev/null
[ $? -eq 2 ] || fail "no command should exit 2"
echo "vcan_run_test: passed"
