#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs the tests labelled "dds" (Cyclone DDS participants) inside a private network namespace whose
# only interface is lo, so no discovery traffic can reach a real network; the tests also use the
# loopback-only Cyclone configuration. Where namespaces cannot be made (no root), the loopback
# configuration alone keeps the traffic on lo. The tests run one at a time: they start processes and
# real-time runs, and DDS discovery between tests is kept apart by domain ids as well.
# Usage: scripts/dds-tests.sh BUILD_DIR [ctest arguments...]
set -euo pipefail
build=$(cd "${1:?usage: dds-tests.sh BUILD_DIR}" && pwd)
shift
unset CYCLONEDDS_URI  # the tests' own configuration, never one from the environment
ctest_command=(ctest --test-dir "$build" -L dds --output-on-failure "$@")

namespace="hehpa-dds-$$"
if ip netns add "$namespace" 2>/dev/null; then
  trap 'ip netns delete "$namespace" 2>/dev/null || true' EXIT
  ip netns exec "$namespace" ip link set lo up multicast on
  echo "dds-tests: network namespace $namespace (lo only)"
  ip netns exec "$namespace" "${ctest_command[@]}"
else
  echo "dds-tests: cannot create a network namespace (not root?); loopback-only configuration"
  "${ctest_command[@]}"
fi
