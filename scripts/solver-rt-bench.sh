#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Benchmark (not a test): the 10 kHz closed-loop run in real time with each integrator, in one sitting,
# next to the machine's own noise floor (docs/solver.md):
#   1. cyclictest (Debian's rt-tests) -m -p80 -i100 for DURATION s: the wake-up latency any
#      SCHED_FIFO thread gets here;
#   2. hehpa-emu sim --mode realtime --duration DURATION (sine, FTSMC, disturbance, no trace) with
#      solver.method=cvode, then with the default ros34pw2; and, given BEFORE (another build's
#      hehpa-emu, e.g. the last release's), with that build's defaults first.
# Prints wake-up latency and execution time per step (p50/p99/p99.9/max, microseconds) and overruns.
# Run as root (or with CAP_SYS_NICE and CAP_IPC_LOCK) for SCHED_FIFO.
# Usage: scripts/solver-rt-bench.sh [DURATION_S] [BEFORE_HEHPA_EMU]   (default 60 s)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration=${1:-60}
before=${2:-}
emu="$root/build/release/apps/hehpa-emu"
[ -x "$emu" ] || "$root/scripts/build.sh" release
command -v cyclictest >/dev/null || { echo "solver-rt-bench: installing rt-tests (cyclictest)"; apt-get install -y -qq rt-tests >/dev/null; }
work=$(mktemp -d /tmp/hehpa-solver-rt.XXXXXX)
trap 'rm -rf "$work"' EXIT

echo "== cyclictest -m -p80 -i100 -D$duration (the machine's floor)"
cyclictest -m -p80 -i100 -D"$duration" -q -h 4000 > "$work/cyclictest.txt" 2>&1 || true
runs=()
if [ -n "$before" ]; then
  echo "== before: $before sim --mode realtime (its defaults)"
  "$before" sim --mode realtime --duration "$duration" --trace off --on-overrun warn --out "$work/before" \
    > "$work/before.log" 2>&1 || true
  runs+=("before")
fi
for method in cvode ros34pw2; do
  echo "== hehpa-emu sim --mode realtime --set solver.method=$method"
  "$emu" sim --mode realtime --duration "$duration" --trace off --on-overrun warn --set "solver.method=$method" \
    --out "$work/$method" > "$work/$method.log" 2>&1 || true
  runs+=("$method")
done

python3 - "$work" "$duration" "${runs[@]}" <<'PY'
import json, re, sys
work, duration, runs = sys.argv[1], sys.argv[2], sys.argv[3:]
hist, overflows = {}, 0
for line in open(f"{work}/cyclictest.txt"):
    m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
    if m:
        hist[int(m.group(1))] = hist.get(int(m.group(1)), 0) + int(m.group(2))
    m = re.match(r"^# Histogram Overflows:\s+(\d+)", line)
    if m:
        overflows += int(m.group(1))
    m = re.match(r"^# Max Latencies:\s+(\d+)", line)
    if m:
        max_latency = int(m.group(1))
def pct(q):
    total = sum(hist.values()) + overflows
    seen = 0
    for us in sorted(hist):
        seen += hist[us]
        if seen >= q * total:
            return us
    return float("nan")
row = "  {:<34} {:>8} {:>8} {:>8} {:>8} {:>9}"
print(f"10 kHz, {duration} s, SCHED_FIFO 80, microseconds:")
print(row.format("", "p50", "p99", "p99.9", "max", "overruns"))
if hist:
    print(row.format("cyclictest wake-up (floor)", pct(0.5), pct(0.99), pct(0.999), max_latency, "-"))
for name in runs:
    try:
        s = json.load(open(f"{work}/{name}/summary.json"))
    except (OSError, ValueError):
        print(f"  {name}: no summary ({open(f'{work}/{name}.log').read().strip()[:200]})")
        continue
    r = s.get("realtime", {})
    method = s.get("solver", {}).get("method", "cvode")
    for what, key in (("wake-up", "wake_latency_us"), ("execution", "execution_us")):
        p = r.get(key, {})
        print(row.format(f"{name} ({method}) {what}", *(f"{p.get(k, float('nan')):.1f}" for k in ("p50", "p99", "p999", "max")),
                         r.get("overruns", "?") if what == "execution" else ""))
PY
