#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs the tests labelled "vcan" on a real kernel CAN stack with vcan0 and vcan1 (campaigns put one
# worker on each), through hehpa-vcan-run: natively where this kernel has vcan, otherwise inside User
# Mode Linux. The suite's vcan step is the tool a user's CI uses.
# Usage: scripts/vcan-tests.sh BUILD_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: vcan-tests.sh BUILD_DIR}" && pwd)
unset CYCLONEDDS_URI  # the DDS parts use the loopback-only configuration
export HEHPA_VCAN_RUN_TIMEOUT=${HEHPA_VCAN_RUN_TIMEOUT:-1500}
exec "$root/scripts/hehpa-vcan-run" -n 2 -- ctest --test-dir "$build" -L vcan --output-on-failure
