#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# A campaign through a real Slurm: starts a private single-node cluster (munged, slurmctld, slurmd
# from Debian's slurm-wlm and munge, with their own key, sockets, ports and state under a temporary
# folder; nothing of the machine's own configuration is used), submits a small campaign with
# scripts/slurm-campaign.sh as a 3-shard job array plus its merge job, waits, and checks that the
# merged results equal the same campaign run unsharded, run for run. Needs root (slurmd runs jobs as
# the submitting user and the daemons as root here). Usage: scripts/slurm-tests.sh BUILD_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:?usage: slurm-tests.sh BUILD_DIR}" && pwd)
emu="$build/apps/hehpa-emu"
for tool in munged mungekey slurmctld slurmd sbatch squeue sinfo; do
  command -v "$tool" >/dev/null || { echo "slurm-tests: $tool missing (scripts/setup.sh installs slurm-wlm and munge)" >&2; exit 1; }
done
[ "$(id -u)" -eq 0 ] || { echo "slurm-tests: needs root to start slurmd" >&2; exit 1; }

work=$(mktemp -d /tmp/hehpa-slurm.XXXXXX)
cleanup() {
  for pid in "$work"/run/slurmd.pid "$work"/run/slurmctld.pid "$work"/munge/pid; do
    [ -s "$pid" ] && kill "$(cat "$pid")" 2>/dev/null || true
  done
  sleep 0.5
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work"/{state,spool,log,run,munge}
chmod 700 "$work/munge"
mungekey -c -k "$work/munge/munge.key" -f
munged --force -S "$work/munge/socket" --key-file="$work/munge/munge.key" --pid-file="$work/munge/pid" \
  --log-file="$work/munge/log" --seed-file="$work/munge/seed"
host=$(hostname)
cat >"$work/slurm.conf" <<CONF
ClusterName=hehpa-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=16917
SlurmdPort=16918
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld
slurmd
for _ in $(seq 1 50); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o %T | grep -q idle || { echo "slurm-tests: the node did not come up" >&2; tail -n 20 "$work"/log/*.log >&2; exit 1; }
echo "slurm-tests: single-node Slurm up ($(sinfo -V))"

spec="$root/profiles/campaigns/pad-wear-sweep.yaml"
HEHPA_EMU="$emu" "$root/scripts/slurm-campaign.sh" "$spec" "$work/out" 3 1
for _ in $(seq 1 600); do
  [ -z "$(squeue -h)" ] && break
  sleep 0.2
done
[ -z "$(squeue -h)" ] || { echo "slurm-tests: jobs still queued after 120 s" >&2; squeue >&2; exit 1; }
"$emu" campaign "$spec" --jobs 2 --no-plots --worst 0 --out "$work/direct" >/dev/null || [ $? -eq 6 ]
/usr/bin/python3 - "$work/out/all/results.jsonl" "$work/direct/results.jsonl" <<'PY'
import json, sys
def runs(path):
    out = {}
    for line in open(path):
        r = json.loads(line)
        r.pop("wall_ms", None)
        assert r["run"] not in out, f"run {r['run']} twice in {path}"
        out[r["run"]] = r
    return out
merged, direct = runs(sys.argv[1]), runs(sys.argv[2])
assert len(direct) == 30, f"{len(direct)} direct runs"
assert merged == direct, "the shards merged through Slurm differ from the unsharded campaign"
print(f"slurm-tests: {len(merged)} runs through a 3-task job array and its merge job equal the unsharded campaign, run for run")
PY
[ -s "$work/out/all/report.html" ] || { echo "slurm-tests: no merged report" >&2; exit 1; }
