#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs the tests labelled "vcan" on a real kernel CAN stack: natively where this kernel can create
# vcan0, otherwise inside User Mode Linux (Debian's user-mode-linux), which boots a CAN-capable kernel
# as a process with this machine's files as its root.
# Usage: scripts/vcan-tests.sh BUILD_DIR
set -euo pipefail
build=$(cd "${1:?usage: vcan-tests.sh BUILD_DIR}" && pwd)
unset CYCLONEDDS_URI  # the DDS parts use the loopback-only configuration
ctest_command="ctest --test-dir $build -L vcan --output-on-failure"

have_native_vcan() {
  ip link show vcan0 >/dev/null 2>&1 && return 0
  modprobe vcan >/dev/null 2>&1 || true
  ip link add dev vcan0 type vcan >/dev/null 2>&1 && ip link set up vcan0 || return 1
  # a second bus: campaigns with one interface per worker
  ip link show vcan1 >/dev/null 2>&1 || { ip link add dev vcan1 type vcan && ip link set up vcan1; } || return 1
  return 0
}

if have_native_vcan; then
  echo "vcan-tests: native vcan0"
  exec $ctest_command
fi

uml=$(command -v linux.uml) || { echo "vcan-tests: no vcan in this kernel and no linux.uml (package user-mode-linux)" >&2; exit 1; }
work=$(mktemp -d /tmp/hehpa-uml.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat > "$work/init" <<INIT
#!/bin/sh
# PID 1 of the UML guest: CAN modules, vcan0, the tests, the status, power off.
export PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root
mount -t proc proc /proc
mount -t sysfs sys /sys
modules=/usr/lib/uml/modules/\$(uname -r)/kernel
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  insmod \$modules/\$m || { echo "insmod \$m failed" > $work/log; echo 90 > $work/status; poweroff -f; }
done
ip link set lo up  # DDS (the tests with CAN and DDS at once) runs on the guest's own loopback
ip link add dev vcan0 type vcan && ip link set up vcan0
ip link add dev vcan1 type vcan && ip link set up vcan1  # campaigns: one interface per worker
cd $build && $ctest_command > $work/log 2>&1
echo \$? > $work/status
poweroff -f
INIT
chmod +x "$work/init"
echo "vcan-tests: no vcan in this kernel; booting User Mode Linux ($uml)"
# Without a terminal (CI): console to nothing, stdin from /dev/null.
timeout 1500 "$uml" mem=2048M root=/dev/root rootfstype=hostfs rootflags=/ rw init="$work/init" \
  con=null con0=null,fd:2 </dev/null >"$work/console" 2>&1 || true
cat "$work/log" 2>/dev/null || true
if [ ! -s "$work/status" ]; then
  echo "vcan-tests: User Mode Linux did not report a status; its console:" >&2
  tail -n 40 "$work/console" >&2
  exit 1
fi
exit "$(cat "$work/status")"
