#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Configures and builds one variant into build/<variant> through its CMake preset (CMakePresets.json):
# release (default), asan (ASan + UBSan), tsan, main (hehpa-emu alone: the main job's build, without
# tests, benchmarks or DDS). The same as `cmake --preset V && cmake --build --preset V`.
# Usage: scripts/build.sh [release|asan|tsan|main] [--target T...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
variant=${1:-release}
shift || true
case "$variant" in
  release|asan|tsan|main) ;;
  *) echo "build: unknown variant '$variant' (release, asan, tsan, main)" >&2; exit 2 ;;
esac
cd "$root"
cmake --preset "$variant" >/dev/null
cmake --build --preset "$variant" -j "$(nproc)" "$@"
