#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Soak: FRAMES random classic frames (random 11-bit ids, lengths, payloads; scripts/can-flood.py
# through python-can) on vcan0 while a lockstep run of hehpa-emu against hehpa-ctrl goes on. Passes
# when
#   - the run completes (both exit 0) and its trace is, column for column, that of `sim
#     --bus-quantization` (as tests/apps/vcan_cli_test.cpp checks without a flood): no valid command
#     was lost or delayed and no injected frame was applied;
#   - each side's rejection counters add up to what was injected at it: the plant rejects the frames
#     on unknown ids and on the controller's ids, hehpa-ctrl those on unknown ids and on the plant's;
#   - no frame was lost to a full receive queue (the kernel's drop count, SO_RXQ_OVFL).
# Natively where this kernel has vcan (the flood paced at a 1 Mbit/s bus's rate), otherwise inside
# User Mode Linux (scripts/hehpa-vcan-run; its system calls pace the flood at about 800 frames/s).
# Usage: scripts/vcan-soak.sh [FRAMES] [BUILD_DIR]   (default 5000, build/release; the suite runs
# 5000, the documented soak 1000000)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
frames=${1:-5000}
build=$(cd "${2:-$root/build/release}" && pwd)
bin="$build/apps"
[ -x "$bin/hehpa-emu" ] && [ -x "$bin/hehpa-ctrl" ] || { echo "vcan-soak: build $build first" >&2; exit 1; }
work=$(mktemp -d /tmp/hehpa-vcan-soak.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat > "$work/soak" <<SOAK
#!/bin/bash
set -u
# The run must outlast the flood. Natively a lockstep step takes tens of microseconds and the flood is
# paced at the bus's rate (12500 frames/s at most); in User Mode Linux a step takes milliseconds.
if [ -d "/usr/lib/uml/modules/\$(uname -r)" ]; then
  duration=\$(/usr/bin/python3 -c "print(max(0.3, round($frames / 10000, 2)))")
else
  duration=\$(/usr/bin/python3 -c "print(max(0.3, round($frames / 3000, 2)))")
fi
echo "\$duration" > "$work/duration"
/usr/bin/python3 "$root/scripts/can-flood.py" vcan0 $frames 7 "$root/io_bridge/hehpa.dbc" --wait-for-id 0x100 \\
  --ready-file "$work/flood.ready" > "$work/flood.json" 2> "$work/flood.log" &
for i in \$(seq 600); do [ -e "$work/flood.ready" ] && break; sleep 0.2; done  # DBC read, socket open
"$bin/hehpa-emu" run --can vcan0 --mode lockstep --duration "\$duration" --out "$work/flood" \\
  > "$work/plant.log" 2>&1 &
plant=\$!
"$bin/hehpa-ctrl" --can vcan0 --controller ftsmc --reference bus --timeout 60 > "$work/ctrl.log" 2>&1
echo \$? > "$work/ctrl.rc"
wait \$plant; echo \$? > "$work/plant.rc"
wait
SOAK
chmod +x "$work/soak"
HEHPA_VCAN_RUN_TIMEOUT=${HEHPA_VCAN_RUN_TIMEOUT:-3600} "$root/scripts/hehpa-vcan-run" -n 1 -- "$work/soak"

for side in plant ctrl; do
  rc=$(cat "$work/$side.rc" 2>/dev/null || echo none)
  if [ "$rc" != 0 ]; then
    echo "vcan-soak: the $side exited $rc:" >&2
    cat "$work/$side.log" "$work/flood.log" >&2
    exit 1
  fi
done
"$bin/hehpa-emu" sim --bus-quantization --duration "$(cat "$work/duration")" --out "$work/sim" >/dev/null
/usr/bin/python3 - "$work" "$frames" <<'CHECK'
import csv, json, pathlib, re, sys
work, frames = pathlib.Path(sys.argv[1]), int(sys.argv[2])
flood = json.loads((work / "flood.json").read_text())
plant = json.loads((work / "flood" / "summary.json").read_text())
ctrl = {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", (work / "ctrl.log").read_text().split("rejected:")[-1])}
problems = []
if flood["sent"] != frames:
    problems.append(f"{flood['sent']} frames sent of {frames}")
expected_plant = flood["unknown_id"] + flood["by_sender"].get("HEHPA_Controller", 0)
expected_ctrl = flood["unknown_id"] + flood["by_sender"].get("HEHPA_Plant", 0)
if plant["bus"]["rejected_total"] != expected_plant:
    problems.append(f"the plant rejected {plant['bus']['rejected']} = {plant['bus']['rejected_total']}, "
                    f"injected at it {expected_plant} (did the flood outlast the run?)")
if sum(ctrl.values()) != expected_ctrl:
    problems.append(f"hehpa-ctrl rejected {ctrl} = {sum(ctrl.values())}, injected at it {expected_ctrl}")
if plant["bus"]["rejected"]["unknown_id"] != flood["unknown_id"] or ctrl.get("unknown_id") != flood["unknown_id"]:
    problems.append("the unknown ids counted differ from those injected")
for link, counters in plant["bus"]["links"].items():
    if counters.get("rx_queue_overflows", 0) != 0:
        problems.append(f"{link}: {counters['rx_queue_overflows']} frames lost to a full receive queue")
# The flooded run against the in-process one, in the columns both traces have, as text.
def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
bus_rows, sim_rows = rows(work / "flood" / "trace.csv"), rows(work / "sim" / "trace.csv")
common = [c for c in bus_rows[0].keys() if c in sim_rows[0]] if bus_rows and sim_rows else []
if len(bus_rows) != len(sim_rows) or len(common) < 10:
    problems.append(f"traces of {len(bus_rows)} and {len(sim_rows)} rows, {len(common)} common columns")
else:
    for k, (b, s) in enumerate(zip(bus_rows, sim_rows)):
        differing = [c for c in common if b[c] != s[c]]
        if differing:
            problems.append(f"row {k} differs from sim --bus-quantization in {differing[:4]}")
            break
print(json.dumps({"frames": frames, "flood": flood, "plant_rejected": plant["bus"]["rejected"],
                  "controller_rejected": ctrl, "rows": plant["run"]["rows"], "compared_columns": len(common),
                  "plant_links": plant["bus"]["links"]}))
if problems:
    print("vcan-soak: FAILED:\n  " + "\n  ".join(problems), file=sys.stderr)
    sys.exit(1)
print(f"vcan-soak: passed: {frames} random frames, each rejected and counted by the side it was aimed at; "
      f"the run, {plant['run']['rows']} rows, is the in-process run column for column", file=sys.stderr)
CHECK
