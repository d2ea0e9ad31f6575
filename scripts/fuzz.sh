#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the libFuzzer targets with clang, ASan and UBSan into build/fuzz and runs each for a bounded
# time (FUZZ_SECONDS, default 30). A crash, leak or sanitizer finding fails the script.
# Usage: scripts/fuzz.sh [seconds]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-${FUZZ_SECONDS:-30}}
(cd "$root" && cmake --preset fuzz >/dev/null)
fuzzers=(can_frame_fuzzer schema_fuzzer scenario_fuzzer)
(cd "$root" && cmake --build --preset fuzz -j "$(nproc)" --target "${fuzzers[@]}")
for fuzzer in "${fuzzers[@]}"; do
  corpus="$root/build/fuzz/corpus/$fuzzer"
  mkdir -p "$corpus"
  # The scenario fuzzer starts from the shipped scenarios and campaigns.
  if [ "$fuzzer" = scenario_fuzzer ]; then
    for seed in "$root"/profiles/scenarios/*.yaml "$root"/profiles/campaigns/*.yaml; do
      cp "$seed" "$corpus/seed-$(basename "$(dirname "$seed")")-$(basename "$seed")"
    done
  fi
  echo "== $fuzzer for ${seconds} s"
  log="$root/build/fuzz/$fuzzer.log"
  if ! (cd "$root/build/fuzz" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "./tests/fuzz/$fuzzer" -max_total_time="$seconds" -max_len=4096 -timeout=30 -print_final_stats=1 "$corpus" >"$log" 2>&1); then
    grep -v '^#\|^"' "$log" | tail -n 60
    echo "fuzz: $fuzzer found a problem; the input is in build/fuzz/crash-* (or leak-*, timeout-*)" >&2
    exit 1
  fi
  tail -n 6 "$log"
done
