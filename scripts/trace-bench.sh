#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# What each trace format costs (docs/bench.md "Trace formats"), in one sitting:
# 1. a 10 s run at 10 kHz as fast as possible, three times per format interleaved with --trace off:
#    the writing cost per 1000 rows (the whole command's wall time over --trace off's: a MAT file is
#    compressed at the end) and the file's size per second of run;
# 2. a real-time run of SECONDS (default 60) at 10 kHz per format and with --trace off: the step's
#    execution-time percentiles and the overruns (SCHED_FIFO where the process may have it).
# Usage: scripts/trace-bench.sh [SECONDS] [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
build=${2:-$root/build/release}
emu="$build/apps/hehpa-emu"
out=$(mktemp -d /tmp/hehpa-trace-bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
formats=(off csv hdf5 mat)
flags() { if [ "$1" = off ]; then echo "--trace off"; else echo "--trace-format $1"; fi; }
file_of() { case "$1" in csv) echo trace.csv ;; hdf5) echo trace.h5 ;; mat) echo trace.mat ;; *) echo "" ;; esac; }

echo "== 10 s at 10 kHz as fast as possible (100001 rows), three rounds"
for round in 1 2 3; do
  for f in "${formats[@]}"; do
    dir="$out/free-$f-$round"
    start=$(date +%s.%N)
    # shellcheck disable=SC2046
    "$emu" sim --duration 10 $(flags "$f") --out "$dir" >/dev/null
    end=$(date +%s.%N)
    wall=$(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$start" "$end")
    file=$(file_of "$f")
    size=$([ -n "$file" ] && stat -c %s "$dir/$file" || echo 0)
    echo "$round $f $wall $size"
  done
done | tee "$out/free.txt"
python3 - "$out/free.txt" <<'PY'
import collections, statistics, sys
walls, sizes = collections.defaultdict(list), {}
for line in open(sys.argv[1]):
    _, f, wall, size = line.split()
    walls[f].append(float(wall)); sizes[f] = int(size)
off = statistics.median(walls["off"])
print(f"{'format':8} {'command s (median)':>19} {'us per 1000 rows':>17} {'MB per s of run':>16}")
for f in ("off", "csv", "hdf5", "mat"):
    w = statistics.median(walls[f])
    cost = (w - off) / 100001 * 1000 * 1e6
    print(f"{f:8} {w:19.3f} {cost if f != 'off' else 0:17.0f} {sizes[f] / 10 / 1e6:16.2f}")
PY

echo "== $seconds s in real time at 10 kHz per format"
for f in "${formats[@]}"; do
  dir="$out/rt-$f"
  # shellcheck disable=SC2046
  "$emu" sim --mode realtime --on-overrun warn --duration "$seconds" $(flags "$f") --out "$dir" >/dev/null 2>&1
  python3 -c "
import json, sys
r = json.load(open(sys.argv[1]))['realtime']; e = r['execution_us']; w = r['wake_latency_us']
print(f\"{sys.argv[2]:6} execution p50 {e['p50']:.1f} p99 {e['p99']:.1f} p99.9 {e['p999']:.1f} max {e['max']:.0f} us;\",
      f\"wake-up p99 {w['p99']:.0f} max {w['max']:.0f} us; overruns {r['overruns']} of {r['steps']}\")" "$dir/summary.json" "$f"
done
