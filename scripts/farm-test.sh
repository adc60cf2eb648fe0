#!/usr/bin/env bash
# The render farm, for real: starts a one-node Slurm cluster (munge,
# slurmctld, slurmd from Debian's packages; `scripts/setup.sh --farm`
# installs them) on this machine, submits the seed's orbit as a job array
# (scripts/farm/orbit.sbatch, one shard a task), waits for it, joins the
# frames into a GIF, and checks that every frame and the GIF equal the
# unsharded render byte for byte. Then runs the Kubernetes Indexed Job's
# command (scripts/farm/orbit-job.yaml) locally, once for each completion
# index, and checks the same. Needs root (it starts the daemons). Stops
# everything it started, however it ends.
#
#   scripts/farm-test.sh [path/to/marcher]    (default: the debug build,
#                                             which `cargo test` leaves)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

if [ "$(id -u)" -ne 0 ]; then
  echo "farm-test: needs root (it starts munged, slurmctld and slurmd)" >&2
  exit 1
fi
for tool in munged slurmctld slurmd sbatch sinfo; do
  if ! command -v "$tool" >/dev/null; then
    echo "farm-test: no $tool; install the farm packages with scripts/setup.sh --farm" >&2
    exit 1
  fi
done

marcher=${1:-}
if [ -z "$marcher" ]; then
  cargo build --quiet
  marcher=$root/target/debug/marcher
fi
marcher=$(realpath "$marcher")

# A small orbit: one period of the seed at 6 fps is 75 frames, shared
# by 4 tasks.
shards=4
export WIDTH=64 HEIGHT=36 FPS=6 MARCHER=$marcher MARCHER_VALIDATION=0

work=$(mktemp -d /tmp/marcher-farm.XXXXXX)
pids=()
cleanup() {
  status=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ "$status" -ne 0 ]; then
    echo "farm-test: FAILED; the daemons' last words:" >&2
    tail -n 15 "$work"/*.out "$work"/marcher-orbit-*.log >&2 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

host=$(hostname -s)
mkdir -p "$work/state" "$work/spool" "$work/munge" "$work/frames" "$work/whole" "$work/k8s"
cat >"$work/slurm.conf" <<EOF
ClusterName=marcher-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MailProg=/bin/true
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=farm Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf

# munge: a key of its own, its socket in the work folder.
key=$work/munge/munge.key
dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
chmod 0400 "$key"
socket=$work/munge/munge.socket
munged --force --foreground --key-file="$key" --socket="$socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed" >"$work/munged.out" 2>&1 &
pids+=($!)
# Slurm's munge plugin finds the socket through this setting.
echo "AuthInfo=socket=$socket" >>"$work/slurm.conf"

slurmctld -D -i -f "$work/slurm.conf" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$work/slurm.conf" -N "$host" >"$work/slurmd.out" 2>&1 &
pids+=($!)

# Up when the node is idle.
for _ in $(seq 60); do
  if sinfo -h -N -o '%T' 2>/dev/null | grep -q idle; then break; fi
  sleep 1
done
if ! sinfo -h -N -o '%T' | grep -q idle; then
  echo "farm-test: the node did not come up" >&2
  sinfo -N || true
  exit 1
fi
echo "farm-test: one-node cluster up ($(sinfo -h -o '%P %D %c'))"

# The job array, waited for.
(cd "$work" && FRAMES=$work/frames sbatch --wait --array=0-$((shards - 1)) \
  "$root/scripts/farm/orbit.sbatch")
frames=$(ls "$work/frames" | wc -l)
echo "farm-test: the array wrote $frames frames"

# The same orbit unsharded.
"$marcher" render --loop --fps "$FPS" --time 0 --width "$WIDTH" --height "$HEIGHT" \
  -o "$work/whole/orbit.png" >/dev/null 2>&1
expected=$(ls "$work/whole" | wc -l)
if [ "$frames" -ne "$expected" ] || [ "$expected" -lt 2 ]; then
  echo "farm-test: $frames frames from the farm, $expected unsharded" >&2
  exit 1
fi
for f in "$work/whole"/*.png; do
  cmp "$f" "$work/frames/$(basename "$f")"
done
# Each task rendered its own shard: every frame once.
rendered=$(cat "$work"/marcher-orbit-*.log | grep -c '^wrote ' || true)
if [ "$rendered" -ne "$expected" ]; then
  echo "farm-test: the tasks rendered $rendered frames, not $expected" >&2
  exit 1
fi

# Joined into the clip, equal to the clip rendered directly (joined at the
# rate the loop has, which render reports in full).
said=$("$marcher" render --loop --fps "$FPS" --time 0 --width "$WIDTH" --height "$HEIGHT" \
  -o "$work/whole.gif" 2>/dev/null | tail -1)
# (`12 fps`, or where that rounds it `5.968 fps; exactly 5.968310365946075 ...`.)
rate=$(echo "$said" | sed -n 's/.*exactly \([0-9.e+-]*\) for .*/\1/p')
[ -n "$rate" ] || rate=$(echo "$said" | sed -n 's/.*, \([0-9.]*\) fps)$/\1/p')
"$marcher" join --fps "$rate" -o "$work/farm.gif" "$work/frames"/orbit_*.png >/dev/null
cmp "$work/farm.gif" "$work/whole.gif"
echo "farm-test: Slurm: $shards tasks, $frames frames equal to the unsharded render, joined GIF equal"

# The Kubernetes Indexed Job's command, run here for each completion index.
command=$(python3 - "$root/scripts/farm/orbit-job.yaml" <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines()
at = next(i for i, l in enumerate(lines) if l.strip() == "- -c")
print(lines[at + 1].strip()[2:])
PY
)
completions=$(sed -n 's/^ *completions: *//p' scripts/farm/orbit-job.yaml)
for i in $(seq 0 $((completions - 1))); do
  JOB_COMPLETION_INDEX=$i SHARDS=$completions FRAMES=$work/k8s sh -c "$command" >/dev/null 2>&1
done
for f in "$work/whole"/*.png; do
  cmp "$f" "$work/k8s/$(basename "$f")"
done
echo "farm-test: Kubernetes Indexed Job command: $completions indices, frames equal"
