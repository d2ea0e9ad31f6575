#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs clang-tidy (Debian's, with .clang-tidy) over every C++ file of the repository that the release
# build compiles, from that build's compile_commands.json, and fails on any finding in the repository's
# own files. Generated sources under the build directory are not checked; headers are, through the
# files that include them.
# Usage: scripts/check-tidy.sh [BUILD_DIR]   (default build/release, configured and built)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build/release}" && pwd)
command -v run-clang-tidy >/dev/null || { echo "check-tidy: clang-tidy is not installed (scripts/setup.sh)" >&2; exit 1; }
[ -f "$build/compile_commands.json" ] || { echo "check-tidy: no $build/compile_commands.json (configure with a preset)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The repository's translation units as the build compiles them: its own sources, and the unity files
# that merge a module's sources (checked as merged, which is also what the compiler sees).
python3 - "$root" "$build" "$work" <<'PY'
import json, os, sys
root, build, work = sys.argv[1:4]
entries = json.load(open(build + "/compile_commands.json"))
unity = [e for e in entries if "/Unity/unity_" in e["file"]]
own = [e for e in entries if e["file"].startswith(root + "/") and not e["file"].startswith(build + "/")]
for name, part in (("own", own), ("unity", unity)):
    os.makedirs(f"{work}/{name}")
    json.dump(part, open(f"{work}/{name}/compile_commands.json", "w"))
print(f"check-tidy: {len(own)} files and {len(unity)} unity files")
PY
modules='apps|bench|campaign|controller_ref|emulator|fault_injection|hil|io_bridge|profiles|tests'
status=0
tidy() {
  # GCC-only warning flags in the build's commands mean nothing to clang: not findings.
  run-clang-tidy -quiet -p "$work/$1" -j "$(nproc)" -extra-arg=-Wno-unknown-warning-option \
    -header-filter="^$root/($modules)/" "${@:2}" >>"$work/log" 2>&1 || status=$?
}
tidy own
# A unity file is nothing but #include "x.cpp" lines, which that one check exists to flag.
tidy unity -checks=-bugprone-suspicious-include
findings=$(sed 's/\x1b\[[0-9;]*m//g' "$work/log" | grep -E "^$root/.*: (warning|error): " | sort -u || true)
if [ "$status" -ne 0 ] || [ -n "$findings" ]; then
  sed 's/\x1b\[[0-9;]*m//g' "$work/log" | grep -v '^clang-tidy-[0-9]* ' | grep -v 'warnings\( and [0-9]* errors\)\? generated' >&2 || true
  echo "check-tidy: $(printf '%s' "$findings" | grep -c . || true) findings (exit $status)" >&2
  exit 1
fi
echo "check-tidy: clean"
