#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Configures and builds one variant into build/<variant> through its CMake preset (CMakePresets.json):
# release (default), asan (ASan + UBSan), tsan. The same as `cmake --preset V && cmake --build --preset V`.
# Usage: scripts/build.sh [release|asan|tsan] [--target T...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
variant=${1:-release}
shift || true
case "$variant" in
  release|asan|tsan) ;;
  *) echo "build: unknown variant '$variant' (release, asan, tsan)" >&2; exit 2 ;;
esac
cd "$root"
cmake --preset "$variant" >/dev/null
cmake --build --preset "$variant" -j "$(nproc)" "$@"
