#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the libFuzzer targets with clang, ASan and UBSan into build/fuzz and runs each for a bounded
# time (FUZZ_SECONDS, default 30) each, side by side on the machine's cores. A crash, leak or sanitizer
# finding fails the script.
# Usage: scripts/fuzz.sh [seconds]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-${FUZZ_SECONDS:-30}}
(cd "$root" && cmake --preset fuzz >/dev/null)
fuzzers=(can_frame_fuzzer schema_fuzzer scenario_fuzzer parameter_fuzzer csv_fuzzer campaign_axis_fuzzer live_client_fuzzer)
(cd "$root" && cmake --build --preset fuzz -j "$(nproc)" --target "${fuzzers[@]}")
# Each fuzzer is one process on one core: they run side by side, as many at once as there are cores.
run_fuzzer() {
  local fuzzer=$1
  local corpus="$root/build/fuzz/corpus/$fuzzer"
  mkdir -p "$corpus"
  # Seeds: the shipped scenarios and campaigns, parameter files, and two small tables (the CSV
  # fuzzer's first byte picks the reader: even a profile, odd valve inputs).
  case "$fuzzer" in
    scenario_fuzzer)
      for seed in "$root"/profiles/scenarios/*.yaml "$root"/profiles/campaigns/*.yaml; do
        cp "$seed" "$corpus/seed-$(basename "$(dirname "$seed")")-$(basename "$seed")"
      done ;;
    parameter_fuzzer)
      for seed in "$root"/params/*.json; do cp "$seed" "$corpus/seed-$(basename "$seed")"; done ;;
    live_client_fuzzer)
      printf '{"op":"subscribe","subscriptions":[{"id":0,"channelId":1}]}' >"$corpus/seed-subscribe"
      printf '{"op":"advertise","channels":[{"id":1,"topic":"/fault_command","encoding":"json"}]}' >"$corpus/seed-advertise"
      printf '\x01\x01\x00\x00\x00{"fault":0,"start":true,"token":"00"}' >"$corpus/seed-command" ;;
    csv_fuzzer)
      printf '0# a profile\nt[s],a_T[m/s^2]\n0,0\n0.01,6\n0.02,-3.5e0\n' >"$corpus/seed-profile"
      printf '1t[s],u_s[V],u_PC[V]\n0,0,5\n1e-3, 2.5 ,4\n' >"$corpus/seed-valves" ;;
  esac
  (cd "$root/build/fuzz" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "./tests/fuzz/$fuzzer" -max_total_time="$seconds" -max_len=4096 -timeout=30 -print_final_stats=1 "$corpus" \
    >"$root/build/fuzz/$fuzzer.log" 2>&1) && echo 0 >"$root/build/fuzz/$fuzzer.rc" || echo 1 >"$root/build/fuzz/$fuzzer.rc"
}
jobs_at_once=$(nproc)
for fuzzer in "${fuzzers[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs_at_once" ]; do sleep 1; done
  echo "== $fuzzer for ${seconds} s"
  rm -f "$root/build/fuzz/$fuzzer.rc"
  run_fuzzer "$fuzzer" &
done
wait
status=0
for fuzzer in "${fuzzers[@]}"; do
  log="$root/build/fuzz/$fuzzer.log"
  if [ "$(cat "$root/build/fuzz/$fuzzer.rc" 2>/dev/null)" != 0 ]; then
    grep -v '^#\|^"' "$log" | tail -n 60
    echo "fuzz: $fuzzer found a problem; the input is in build/fuzz/crash-* (or leak-*, timeout-*)" >&2
    status=1
    continue
  fi
  echo "== $fuzzer"
  tail -n 6 "$log"
done
exit "$status"
