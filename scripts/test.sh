#!/usr/bin/env bash
# Sets up, builds, and runs the whole test suite: the release build, then the same tests under
# AddressSanitizer + UndefinedBehaviorSanitizer (any finding fails).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"

echo "== release build and tests"
"$root/scripts/build.sh" release
ctest --test-dir "$root/build/release" --output-on-failure -j "$(nproc)"

echo "== ASan + UBSan build and tests"
"$root/scripts/build.sh" asan
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build/asan" --output-on-failure -j "$(nproc)"
echo "== all tests passed"
