#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the Debian packages HEHPA-HIL needs to build, test and plot (with --main: only to build,
# run and plot), and without --main the npm packages of the live view: uPlot, which the build carries
# inside hehpa-emu (hil/web), and the tests' clients (tests/live), each from its package-lock.json.
# Idempotent: it checks each package first and prints nothing when everything is already installed.
set -euo pipefail

# What the main job (scripts/demo.sh: build, one run, plots) needs; `setup.sh --main` installs only these.
packages=(
  cmake ninja-build g++ pkg-config          # build
  libeigen3-dev libsundials-dev             # plant model and CVODE
  nlohmann-json3-dev libcli11-dev           # parameter files, command line
  libyaml-cpp-dev                           # fault scenarios and campaign specs
  libspdlog-dev libfmt-dev                  # the logger
  python3 python3-matplotlib                # --plots
)
# What the test suite (scripts/test.sh) needs besides.
if [ "${1:-}" != "--main" ]; then
  packages+=(
    libgtest-dev libgmock-dev libbenchmark-dev  # the tests and benchmarks
    cyclonedds-dev cyclonedds-tools         # DDS transport (C API, idlc, ddsperf)
    libhdf5-dev libmatio-dev                # --trace-format hdf5|mat (in hehpa-emu-dds)
    libwebsocketpp-dev libasio-dev nodejs   # --live: its WebSocket server; npm for its panel and test clients
    python3-h5py python3-scipy              # their readers in the tests
    clang-format clang-tidy                   # the formatting and static-analysis checks (scripts/check-*.sh)
    python3-can python3-canmatrix             # the example firmware (examples/firmware) and its test
    chromium python3-pandas                   # the campaign report in a browser; results.jsonl in pandas
    python3-rosidl python3-empy               # ROS 2's rosidl reads the shipped .msg files (empy: its templates)
    iproute2 kmod can-utils user-mode-linux   # SocketCAN tests on vcan0 (in User Mode Linux if need be)
    clang libfuzzer-14-dev libclang-rt-14-dev # libFuzzer targets with ASan + UBSan
    slurm-wlm munge                           # a campaign through a private single-node Slurm (tests)
  )
fi

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
# Debian's nodejs comes without npm (NodeSource's carries its own).
if [ "${1:-}" != "--main" ] && ! command -v npm >/dev/null; then missing+=(npm); fi

if [ "${#missing[@]}" -gt 0 ]; then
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
fi

# The npm packages, each folder's exactly as its package-lock.json pins them; skipped while the
# lock file is the one last installed.
if [ "${1:-}" != "--main" ]; then
  root=$(cd "$(dirname "$0")/.." && pwd)
  for folder in hil/web tests/live; do
    stamp="$root/$folder/node_modules/.hehpa-installed-lock.json"
    cmp -s "$root/$folder/package-lock.json" "$stamp" 2>/dev/null && continue
    echo "setup: npm ci in $folder"
    log=$(mktemp /tmp/hehpa-npm.XXXXXX.log)
    if ! (cd "$root/$folder" && npm ci --no-audit --no-fund) >"$log" 2>&1; then
      tail -n 30 "$log" >&2
      echo "setup: npm ci in $folder failed; full log in $log" >&2
      exit 1
    fi
    rm -f "$log"
    cp "$root/$folder/package-lock.json" "$stamp"
  done
fi
