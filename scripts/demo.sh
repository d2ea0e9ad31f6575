#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job: set up, build, and run a 0.1 s closed-loop run of the HEHPA rig on the built-in defaults,
# FTSMC against the conventional SMC, with a summary on the terminal and plots in out/demo/plots/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" --main
"$root/scripts/build.sh" main
"$root/build/main/apps/hehpa-emu" sim --compare --plots --out "$root/out/demo" "$@"
