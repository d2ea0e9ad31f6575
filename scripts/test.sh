#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Sets up, builds, and runs the whole test suite: the release build (and its SocketCAN tests on vcan0,
# in User Mode Linux where this kernel has no CAN, a soak of random frames on vcan0, its DDS tests in a private network namespace, and a
# campaign through a private single-node Slurm),
# the same tests under AddressSanitizer + UndefinedBehaviorSanitizer, the threaded tests under
# ThreadSanitizer, and the fuzzers for a bounded time. Any failure or sanitizer finding fails it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"

echo "== formatting (.clang-format)"
"$root/scripts/check-format.sh"

echo "== release build and tests"
"$root/scripts/build.sh" release
(cd "$root" && ctest --preset unit)

echo "== static analysis (.clang-tidy, on the release build's compile_commands.json)"
"$root/scripts/check-tidy.sh" "$root/build/release"

echo "== SocketCAN tests on vcan0"
"$root/scripts/vcan-tests.sh" "$root/build/release"
echo "== vcan soak: random frames during a lockstep run"
"$root/scripts/vcan-soak.sh" "${SOAK_FRAMES:-5000}" "$root/build/release"

echo "== DDS tests"
"$root/scripts/dds-tests.sh" "$root/build/release"

echo "== a campaign through Slurm (a private single-node cluster)"
"$root/scripts/slurm-tests.sh" "$root/build/release"

echo "== ASan + UBSan build and tests"
"$root/scripts/build.sh" asan
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
(cd "$root" && ctest --preset unit-asan)
"$root/scripts/dds-tests.sh" "$root/build/asan"
unset ASAN_OPTIONS UBSAN_OPTIONS

echo "== ThreadSanitizer: the tests that use threads"
"$root/scripts/build.sh" tsan --target hil_test hil_dds_test hil_live_test
export TSAN_OPTIONS="halt_on_error=1 suppressions=$root/tests/tsan-suppressions.txt"
"$root/build/tsan/tests/hil_test" --gtest_brief=1
"$root/build/tsan/tests/hil_live_test" --gtest_brief=1
"$root/scripts/dds-tests.sh" "$root/build/tsan" -R "^Dds(Test|/)"  # hil_dds_test only: its processes are not TSan's

echo "== fuzzers (libFuzzer, ASan + UBSan)"
"$root/scripts/fuzz.sh" "${FUZZ_SECONDS:-20}"
echo "== all tests passed"
