#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The campaign benchmark: 1000 runs of 0.1 s on the machine's cores (2 in CI), wall time and runs
# per second. Usage: scripts/campaign-bench.sh [BUILD_DIR] [JOBS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build/release}
jobs=${2:-$(nproc)}
out=$(mktemp -d /tmp/hehpa-campaign-bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
start=$(date +%s.%N)
"$build/apps/hehpa-emu" campaign "$root/bench/campaign-1000.yaml" --jobs "$jobs" --out "$out" --no-plots --worst 0 \
  >"$out/stdout.txt" || [ $? -eq 6 ]  # 6: some runs failed their criteria, which is fine here
end=$(date +%s.%N)
runs=$(wc -l <"$out/results.jsonl")
awk -v s="$start" -v e="$end" -v n="$runs" -v j="$jobs" \
  'BEGIN { w = e - s; printf "campaign benchmark: %d runs of 0.1 s on %d workers: %.2f s wall (whole command), %.0f runs/s\n", n, j, w, n / w }'
head -4 "$out/stdout.txt"
