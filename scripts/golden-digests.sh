#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Records tests/golden/digests.txt from a build: the sha256 of every golden run's outputs
# (tests/apps/golden_test.cpp). Run it on a commit whose behaviour is the reference, before a change
# that must not alter any output; the test then checks the change against it.
# Usage: scripts/golden-digests.sh [BUILD_DIR]   (default build/release)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build/release}
HEHPA_GOLDEN_RECORD="$root/tests/golden/digests.txt.new" "$build/tests/apps_test" --gtest_filter="GoldenTest.*" --gtest_brief=1
mv "$root/tests/golden/digests.txt.new" "$root/tests/golden/digests.txt"
echo "golden-digests: wrote tests/golden/digests.txt"
