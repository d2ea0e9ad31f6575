#!/usr/bin/env bash
# Configures and builds one variant into build/<variant>: release (default), asan (ASan + UBSan), tsan.
# Usage: scripts/build.sh [release|asan|tsan] [--target T...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
variant=${1:-release}
shift || true
case "$variant" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan)    flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEHPA_SANITIZE=ON -DHEHPA_BUILD_BENCHMARKS=OFF) ;;
  tsan)    flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEHPA_TSAN=ON -DHEHPA_BUILD_BENCHMARKS=OFF) ;;
  *) echo "build: unknown variant '$variant' (release, asan, tsan)" >&2; exit 2 ;;
esac
cmake -S "$root" -B "$root/build/$variant" -G Ninja -DHEHPA_WERROR=ON "${flags[@]}" >/dev/null
cmake --build "$root/build/$variant" -j "$(nproc)" "$@"
