#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Benchmark: vcan round trip from the controller's side, the time from sending a ValveCommand (and its
# Tick) to handling the plant's next sensor frame, over a lockstep run of hehpa-emu and hehpa-ctrl.
# Natively where this kernel has vcan, otherwise inside User Mode Linux (the output says which).
# Usage: scripts/vcan-bench.sh [DURATION_S]    (default 0.3 s = 3000 samples)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration=${1:-0.3}
bin="$root/build/release/apps"
[ -x "$bin/hehpa-emu" ] || "$root/scripts/build.sh" release
work=$(mktemp -d /tmp/hehpa-vcan-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat > "$work/bench" <<BENCH
#!/bin/sh
"$bin/hehpa-emu" run --can vcan0 --mode lockstep --duration $duration --trace off --out "$work/run" > "$work/plant.log" 2>&1 &
"$bin/hehpa-ctrl" --can vcan0 --round-trip > "$work/result.json" 2> "$work/ctrl.log"
wait
BENCH
chmod +x "$work/bench"
if ip link show vcan0 >/dev/null 2>&1 || { modprobe vcan 2>/dev/null; ip link add dev vcan0 type vcan 2>/dev/null && ip link set up vcan0; }; then
  where=native
  "$work/bench"
else
  where="User Mode Linux $(linux.uml --version 2>/dev/null | head -n 1 || true) (1 CPU; every system call goes through the host)"
  cat > "$work/init" <<INIT
#!/bin/sh
export PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root
mount -t proc proc /proc; mount -t sysfs sys /sys
m=/usr/lib/uml/modules/\$(uname -r)/kernel
for k in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do insmod \$m/\$k; done
ip link add dev vcan0 type vcan && ip link set up vcan0
$work/bench
poweroff -f
INIT
  chmod +x "$work/init"
  timeout 900 linux.uml mem=1024M root=/dev/root rootfstype=hostfs rootflags=/ rw init="$work/init" \
    con=null con0=null,fd:2 </dev/null >/dev/null 2>&1 || true
fi
echo "measured: $where"
[ -s "$work/result.json" ] || { echo "vcan-bench: no result; plant and controller said:" >&2; cat "$work/plant.log" "$work/ctrl.log" >&2; exit 1; }
cat "$work/result.json"
