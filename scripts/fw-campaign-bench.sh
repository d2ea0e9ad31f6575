#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Firmware-in-the-loop campaign benchmark: 100 runs of 0.1 s (every 10th run of
# bench/campaign-1000.yaml) against hehpa-ctrl over vcan0 and vcan1 on 2 workers, lockstep, under
# hehpa-vcan-run (natively where the kernel has vcan, else in User Mode Linux), next to the same
# 100 runs in-process with bus quantization in the same sitting. Prints runs per second and where a
# run's time goes: the plant's session (the lockstep exchange) against the rest (starting and
# stopping the controller, the start handshake). Usage: scripts/fw-campaign-bench.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build/release}" && pwd)
out=$(mktemp -d /tmp/hehpa-fw-bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
cat >"$out/bench.sh" <<BENCH
#!/bin/bash
set -uo pipefail
emu=$build/apps/hehpa-emu
spec=$root/bench/campaign-1000.yaml
where=\$( (ip link show vcan0 >/dev/null && uname -r) 2>/dev/null )
for kind in in-process bus; do
  args=(campaign "\$spec" --shard 0/10 --no-plots --worst 0 --out $out/\$kind)
  if [ \$kind = bus ]; then
    args+=(--controller-cmd "$build/apps/hehpa-ctrl --can {iface} --step-us {step_us} --params {params} --reference bus --controller {controller}" --can vcan0,vcan1)
  else
    args+=(--bus-quantization --jobs 2)
  fi
  start=\$(date +%s.%N)
  "\$emu" "\${args[@]}" > $out/\$kind.stdout 2> $out/\$kind.stderr
  status=\$?
  end=\$(date +%s.%N)
  [ \$status -eq 0 ] || [ \$status -eq 6 ] || { echo "\$kind campaign failed (\$status)"; cat $out/\$kind.stderr; exit 1; }
  python3 - "\$kind" "\$start" "\$end" $out/\$kind/results.jsonl "\$where" <<'PY'
import json, sys, statistics
kind, start, end, path, where = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5]
lines = [json.loads(l) for l in open(path)]
wall = end - start
session = [l["wall_ms"] for l in lines]
q = statistics.quantiles(session, n=100)
print(f"{kind:10s} {len(lines)} runs on 2 workers: {wall:.2f} s wall, {len(lines) / wall:.1f} runs/s; "
      f"per run {2 * wall / len(lines) * 1e3:.0f} ms of a worker, of which the plant's session "
      f"p50 {q[49]:.0f} ms, p90 {q[89]:.0f} ms, p99 {q[98]:.0f} ms (kernel: {where or 'n/a'})")
verdicts = {}
for l in lines: verdicts[l["verdict"]] = verdicts.get(l["verdict"], 0) + 1
print(f"{'':10s} verdicts {verdicts}")
PY
done
BENCH
chmod +x "$out/bench.sh"
"$root/scripts/hehpa-vcan-run" -n 2 -- "$out/bench.sh"
