#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Benchmark (not a test): the bench configuration in real time, in one sitting, next to the machine's
# own noise floor. At an I/O cycle of IO_US (default 1000 us) with valve electronics:
#   1. cyclictest (Debian's rt-tests) -m -p80 -i IO_US for DURATION s: the wake-up latency any
#      SCHED_FIFO thread gets on this machine (the floor);
#   2. hehpa-emu sim --mode realtime in-process: the plant's wake-up latency and execution per cycle;
#   3. hehpa-emu run --can vcan0 --mode realtime against hehpa-ctrl: the same over vcan (natively, or
#      in User Mode Linux where this kernel has no vcan: 1 CPU for both processes and ~0.2 ms per
#      system call, so expect overruns there).
# Percentiles in microseconds. Run as root (or with CAP_SYS_NICE and CAP_IPC_LOCK) for SCHED_FIFO.
# Usage: scripts/rt-bench.sh [DURATION_S] [IO_US] [CPU]   (default 60 s, 1000 us, not pinned)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration=${1:-60}
io_us=${2:-1000}
cpu=${3:-}
bin="$root/build/release/apps"
[ -x "$bin/hehpa-emu" ] || "$root/scripts/build.sh" release
command -v cyclictest >/dev/null || { echo "rt-bench: installing rt-tests (cyclictest)"; apt-get install -y -qq rt-tests >/dev/null; }
work=$(mktemp -d /tmp/hehpa-rt-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
ts=$(python3 -c "print($io_us * 1e-6)")
shape=(--io-us "$io_us" --set "controller.T_s=$ts" --valve-electronics on --duration "$duration" --trace off
       --on-overrun warn)
pin=()
[ -n "$cpu" ] && pin=(--cpu "$cpu")
taskset_cpu=()
[ -n "$cpu" ] && taskset_cpu=(-a "$cpu")

echo "== 1/3 cyclictest -m -p80 -i$io_us -D$duration (the machine's floor)"
cyclictest -m -p80 -i"$io_us" -D"$duration" -q -h 4000 "${taskset_cpu[@]}" > "$work/cyclictest.txt" 2>&1 || true

echo "== 2/3 hehpa-emu sim --mode realtime, in-process"
"$bin/hehpa-emu" sim --mode realtime "${shape[@]}" "${pin[@]}" --out "$work/sim" > "$work/sim.log" 2>&1 || true

echo "== 3/3 hehpa-emu run --can vcan0 --mode realtime against hehpa-ctrl"
cat > "$work/bus.sh" <<BUS
#!/bin/sh
"$bin/hehpa-ctrl" --can vcan0 --reference bus --step-us $io_us --set controller.T_s=$ts --valve-electronics on \
  --timeout 30 > "$work/ctrl.log" 2>&1 &
"$bin/hehpa-emu" run --can vcan0 --mode realtime ${shape[*]} ${pin[*]} --out "$work/bus" > "$work/bus.log" 2>&1
wait
BUS
chmod +x "$work/bus.sh"
"$root/scripts/hehpa-vcan-run" -n 1 -- "$work/bus.sh" > "$work/vcan-run.log" 2>&1 || true
where=native
grep -q "User Mode Linux" "$work/vcan-run.log" && where="User Mode Linux (1 CPU)"

python3 - "$work" "$io_us" "$duration" "$where" <<'PY'
import json, os, re, sys
work, io_us, duration, where = sys.argv[1:5]

def cyclictest(path):
    # The histogram (-h): "latency_us count" per line, then "# Min Latencies:" etc.
    hist = {}
    for line in open(path):
        m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
        if m:
            hist[int(m.group(1))] = hist.get(int(m.group(1)), 0) + int(m.group(2))
    total = sum(hist.values())
    if total == 0:
        return None
    def q(f):
        need, run = f * total, 0
        for lat in sorted(hist):
            run += hist[lat]
            if run >= need:
                return lat
    mx = max(k for k, v in hist.items() if v)
    for line in open(path):
        m = re.match(r"^# Max Latencies:\s+(\d+)", line)
        if m:
            mx = int(m.group(1))
    return {"p50": q(0.5), "p99": q(0.99), "p999": q(0.999), "max": mx, "samples": total}

def summary(run):
    path = os.path.join(work, run, "summary.json")
    if not os.path.exists(path):
        return None
    s = json.load(open(path))
    return s.get("realtime"), s["tracking"]["acceleration"]["rms"], s.get("bus", {})

def row(name, p, extra=""):
    if p is None:
        print(f"| {name} | (no result) | | | | {extra} |")
        return
    print(f"| {name} | {p['p50']:.0f} | {p['p99']:.0f} | {p['p999']:.0f} | {p['max']:.0f} | {extra} |")

print(f"\nreal time at an I/O cycle of {io_us} us for {duration} s, valve electronics, in one sitting [us]")
print("| series | p50 | p99 | p99.9 | max | |")
print("|---|---|---|---|---|---|")
row("cyclictest wake-up (floor)", cyclictest(os.path.join(work, "cyclictest.txt")))
for run, label in (("sim", "in-process"), ("bus", "over vcan, " + where)):
    s = summary(run)
    if s is None or s[0] is None:
        row(label + " wake-up", None, open(os.path.join(work, run + ".log")).read()[-300:].replace("\n", " "))
        continue
    rt, rms, bus = s
    extra = f"overruns {rt['overruns']} of {rt['steps']} cycles; a_error RMS {rms:.3f} m/s^2"
    if bus:
        extra += f"; watchdog trips {bus.get('watchdog_trips')}"
    row(label + " wake-up", rt["wake_latency_us"], extra)
    row(label + " execution", rt["execution_us"])
PY
