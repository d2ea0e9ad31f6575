#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Fails when a module includes a header of a module it may not depend on. Dependencies point inward
# only (docs/architecture.md):
#   apps -> campaign -> hil -> {fault_injection, io_bridge, controller_ref, profiles} -> emulator
# and the four in the middle never include each other. Checks every #include "hehpa/<module>/..."
# in every source and header of each module folder.
# Usage: scripts/check-layering.sh [ROOT]   (default: the repository). Exit 0 clean, 1 violations.
#        scripts/check-layering.sh --self-test  (the check passes a clean tree and fails a sibling
#        and an outward include)
set -euo pipefail
if [ "${1:-}" = "--self-test" ]; then
  self=$0
  tree=$(mktemp -d)
  trap 'rm -rf "$tree"' EXIT
  mkdir -p "$tree/hil/src" "$tree/profiles/src" "$tree/emulator/include"
  echo '#include "hehpa/profiles/profiles.h"' > "$tree/hil/src/ok.cpp"
  "$self" "$tree" >/dev/null || { echo "layering self-test: a clean tree failed" >&2; exit 1; }
  echo '#include "hehpa/controller_ref/reference_controller.h"' > "$tree/profiles/src/sibling.cpp"
  if "$self" "$tree" 2>/dev/null; then echo "layering self-test: a sibling include passed" >&2; exit 1; fi
  rm "$tree/profiles/src/sibling.cpp"
  echo '#  include <hehpa/hil/session.h>' > "$tree/emulator/include/outward.h"
  if "$self" "$tree" 2>/dev/null; then echo "layering self-test: an outward include passed" >&2; exit 1; fi
  echo "layering self-test: passed"
  exit 0
fi
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}

declare -A allowed=(
  [emulator]="emulator"
  [io_bridge]="io_bridge emulator"
  [fault_injection]="fault_injection emulator"
  [controller_ref]="controller_ref emulator"
  [profiles]="profiles emulator"
  [hil]="hil fault_injection io_bridge controller_ref profiles emulator"
  [campaign]="campaign hil fault_injection io_bridge controller_ref profiles emulator"
  [apps]="apps campaign hil fault_injection io_bridge controller_ref profiles emulator"
)

violations=0
checked=0
for module in "${!allowed[@]}"; do
  [ -d "$root/$module" ] || continue
  while IFS= read -r -d '' file; do
    checked=$((checked + 1))
    while IFS=: read -r line target; do
      ok=0
      for a in ${allowed[$module]}; do [ "$target" = "$a" ] && ok=1; done
      if [ "$ok" -eq 0 ]; then
        echo "layering: ${file#"$root"/}:$line: $module includes hehpa/$target/ (allowed: ${allowed[$module]})" >&2
        violations=$((violations + 1))
      fi
    done < <(grep -noE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]hehpa/[a-z_]+/' "$file" \
               | sed -E 's@^([0-9]+):.*hehpa/([a-z_]+)/$@\1:\2@')
  done < <(find "$root/$module" \( -name '*.h' -o -name '*.hpp' -o -name '*.cpp' \) -not -path '*/build/*' -print0)
done
if [ "$checked" -eq 0 ]; then
  echo "layering: no source files under $root" >&2
  exit 1
fi
if [ "$violations" -gt 0 ]; then
  echo "layering: $violations include(s) against the module graph" >&2
  exit 1
fi
echo "layering: $checked files, every include points inward"
