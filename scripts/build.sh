#!/usr/bin/env bash
# Configures and builds one variant into build/<variant>: release (default), asan (ASan + UBSan), tsan.
# Usage: scripts/build.sh [release|asan|tsan] [--target T...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
variant=${1:-release}
shift || true
# The sanitizer builds use -O1 with line tables only: what the sanitizers' stack traces need, at less
# than half the compile time of -O2 -g (the suite's longest part is building).
sanitizer_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
                 "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DHEHPA_BUILD_BENCHMARKS=OFF)
case "$variant" in
  release) flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan)    flags=("${sanitizer_flags[@]}" -DHEHPA_SANITIZE=ON) ;;
  tsan)    flags=("${sanitizer_flags[@]}" -DHEHPA_TSAN=ON) ;;
  *) echo "build: unknown variant '$variant' (release, asan, tsan)" >&2; exit 2 ;;
esac
cmake -S "$root" -B "$root/build/$variant" -G Ninja -DHEHPA_WERROR=ON "${flags[@]}" >/dev/null
cmake --build "$root/build/$variant" -j "$(nproc)" "$@"
