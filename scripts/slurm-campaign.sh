#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# A fault campaign on a Slurm cluster: one job-array task per shard, then one job that merges them.
#
#   scripts/slurm-campaign.sh SPEC.yaml OUT_DIR [SHARDS] [CPUS_PER_SHARD]
#
# Each task runs `hehpa-emu campaign SPEC --shard I/SHARDS --resume --jobs CPUS --out OUT/shard-I`;
# a task that is preempted or killed and run again finishes its shard without repeating a run. The
# merge job (afterok on the array) writes OUT/all/{results.jsonl,report.html}. HEHPA_EMU names the
# binary (default: build/release/apps/hehpa-emu of this checkout, which must be on a shared file
# system); extra sbatch options go in SBATCH_OPTIONS (e.g. "--partition=short --time=02:00:00").
set -euo pipefail
spec=$(realpath "${1:?usage: slurm-campaign.sh SPEC.yaml OUT_DIR [SHARDS] [CPUS_PER_SHARD]}")
out=$(realpath -m "${2:?usage: slurm-campaign.sh SPEC.yaml OUT_DIR [SHARDS] [CPUS_PER_SHARD]}")
shards=${3:-8}
cpus=${4:-2}
root=$(cd "$(dirname "$0")/.." && pwd)
emu=$(realpath "${HEHPA_EMU:-$root/build/release/apps/hehpa-emu}")
mkdir -p "$out/logs"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_OPTIONS:-} --job-name=hehpa-campaign --array="0-$((shards - 1))" \
  --cpus-per-task="$cpus" --output="$out/logs/shard-%a.log" \
  --wrap="'$emu' campaign '$spec' --shard \$SLURM_ARRAY_TASK_ID/$shards --resume --jobs $cpus --no-plots --worst 0 --out '$out'/shard-\$SLURM_ARRAY_TASK_ID; s=\$?; [ \$s -eq 0 ] || [ \$s -eq 6 ]")
merge_inputs=""
for ((i = 0; i < shards; i++)); do merge_inputs+=" '$out/shard-$i'"; done
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTIONS:-} --job-name=hehpa-merge --dependency="afterok:$array" \
  --output="$out/logs/merge.log" \
  --wrap="'$emu' merge --out '$out/all'$merge_inputs; s=\$?; [ \$s -eq 0 ] || [ \$s -eq 6 ]")
echo "slurm-campaign: array job $array ($shards shards of $cpus CPUs), merge job $merge; results in $out/all"
