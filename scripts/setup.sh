#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the Debian packages HEHPA-HIL needs to build, test and plot. Idempotent: it checks each
# package first and prints nothing when everything is already installed.
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config          # build
  clang-format clang-tidy                   # the formatting and static-analysis checks (scripts/check-*.sh)
  libeigen3-dev libsundials-dev             # plant model and CVODE
  nlohmann-json3-dev libcli11-dev           # parameter files, command line
  libyaml-cpp-dev                           # fault scenarios and campaign specs
  libgtest-dev libgmock-dev libbenchmark-dev  # tests and benchmarks
  python3 python3-matplotlib                # --plots
  cyclonedds-dev cyclonedds-tools           # DDS transport (C API, idlc, ddsperf)
  iproute2 kmod can-utils user-mode-linux   # SocketCAN tests on vcan0 (in User Mode Linux if need be)
  clang libfuzzer-14-dev libclang-rt-14-dev # libFuzzer targets with ASan + UBSan
  slurm-wlm munge                           # a campaign through a private single-node Slurm (tests)
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
[ "${#missing[@]}" -eq 0 ] && exit 0

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "setup: installing ${missing[*]}"
log=$(mktemp /tmp/hehpa-setup.XXXXXX.log)
export DEBIAN_FRONTEND=noninteractive
if ! { "${sudo[@]}" apt-get update -qq && "${sudo[@]}" apt-get install -y -qq "${missing[@]}"; } >"$log" 2>&1; then
  tail -n 30 "$log" >&2
  echo "setup: apt-get failed; full log in $log" >&2
  exit 1
fi
rm -f "$log"
echo "setup: done"
