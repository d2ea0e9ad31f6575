#!/usr/bin/env bash
# Builds the libFuzzer targets with clang, ASan and UBSan into build/fuzz and runs each for a bounded
# time (FUZZ_SECONDS, default 30). A crash, leak or sanitizer finding fails the script.
# Usage: scripts/fuzz.sh [seconds]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-${FUZZ_SECONDS:-30}}
CC=clang CXX=clang++ cmake -S "$root" -B "$root/build/fuzz" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DHEHPA_FUZZ=ON -DHEHPA_SANITIZE=ON -DHEHPA_WERROR=ON -DHEHPA_BUILD_TESTS=OFF -DHEHPA_BUILD_BENCHMARKS=OFF \
  -DHEHPA_STATIC_CLI=OFF >/dev/null
fuzzers=(can_frame_fuzzer schema_fuzzer)
cmake --build "$root/build/fuzz" -j "$(nproc)" --target "${fuzzers[@]}"
for fuzzer in "${fuzzers[@]}"; do
  corpus="$root/build/fuzz/corpus/$fuzzer"
  mkdir -p "$corpus"
  echo "== $fuzzer for ${seconds} s"
  (cd "$root/build/fuzz" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "./tests/fuzz/$fuzzer" -max_total_time="$seconds" -print_final_stats=1 "$corpus" 2>&1 | tail -n 12)
done
