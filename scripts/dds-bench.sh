#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Benchmark: the DDS round trip from the controller's side, the time from writing a ValveCommand
# sample (and its Tick) to taking the plant's next Sensors_ sample, over a lockstep run of hehpa-emu
# and hehpa-ctrl; and beside it, in the same run, the same network namespace and the same Cyclone
# configuration, ddsperf ping/pong, Cyclone's own round trip on this machine.
# ddsperf prints half the round trip ((t_pong - t_ping) / 2); this script doubles it to compare.
# Usage: scripts/dds-bench.sh [DURATION_S]    (default 0.5 s of plant time = 5000 samples)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration=${1:-0.5}
bin="$root/build/release/apps"
[ -x "$bin/hehpa-emu-dds" ] || "$root/scripts/build.sh" release
work=$(mktemp -d /tmp/hehpa-dds-bench.XXXXXX)
namespace="hehpa-bench-$$"
run=()
if ip netns add "$namespace" 2>/dev/null; then
  ip netns exec "$namespace" ip link set lo up multicast on
  run=(ip netns exec "$namespace")
  where="network namespace $namespace (lo only)"
else
  where="host, loopback-only configuration"
fi
trap 'ip netns delete "$namespace" 2>/dev/null || true; rm -rf "$work"' EXIT
export CYCLONEDDS_URI="file://$root/io_bridge/dds/cyclonedds-loopback.xml"  # for ddsperf; hehpa uses it built in

"${run[@]}" "$bin/hehpa-emu" run --dds --dds-domain 7 --mode lockstep --duration "$duration" --trace off \
  --out "$work/run" > "$work/plant.log" 2>&1 &
"${run[@]}" "$bin/hehpa-ctrl" --dds --dds-domain 7 --round-trip > "$work/result.json" 2> "$work/ctrl.log"
wait

seconds=5
"${run[@]}" ddsperf -D $((seconds + 1)) pong > "$work/pong.log" 2>&1 &
sleep 0.2
"${run[@]}" ddsperf -D "$seconds" ping > "$work/ping.log" 2>&1 || true
wait

echo "dds-bench: $where, $(nproc) CPUs"
python3 - "$work/result.json" "$work/ping.log" <<'PY'
import json, re, sys
hehpa = json.loads(open(sys.argv[1]).readline())
print("  hehpa lockstep round trip (command written -> next Sensors_ taken), %d samples:" % hehpa["samples"])
print("    p50 %.1f us   p99 %.1f us   p99.9 %.1f us   max %.1f us" % (
    hehpa["round_trip_us_p50"], hehpa["round_trip_us_p99"], hehpa["round_trip_us_p999"], hehpa["round_trip_us_max"]))
rows = []
for line in open(sys.argv[2]):
    m = re.search(r"size (\d+) mean ([\d.]+)us min ([\d.]+)us 50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max ([\d.]+)us cnt (\d+)", line)
    if m:
        rows.append([float(x) for x in m.groups()])
if not rows:
    print("  ddsperf: no ping/pong results (see its log)")
    sys.exit(1)
count = sum(int(r[7]) for r in rows)
median = lambda xs: sorted(xs)[len(xs) // 2]
print("  ddsperf ping/pong round trip (2 x its one-way figure), %d pings, %d-byte samples, per-second medians:" % (count, rows[0][0]))
print("    p50 %.1f us   p90 %.1f us   p99 %.1f us   max %.1f us" % (
    2 * median([r[3] for r in rows]), 2 * median([r[4] for r in rows]), 2 * median([r[5] for r in rows]),
    2 * max(r[6] for r in rows)))
PY
