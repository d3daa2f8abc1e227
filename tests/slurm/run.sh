#!/usr/bin/env bash
# End-to-end Slurm test: starts a one-node Slurm cluster on 127.0.0.1 by hand (munge,
# slurmctld, slurmd; config and state in a temporary folder, no systemd), submits a split
# render as a job array (examples/slurm/render.sbatch) and the merge as a dependent job
# (examples/slurm/merge.sbatch, --dependency=afterok), waits (bounded), checks the merged image
# against a single-process render, and tears the cluster down (only the PIDs it started).
# Skips, saying so, only when the Slurm packages cannot be installed.
# Uses the luz binary cargo test builds (target/debug/luz; LUZ=... to choose another).
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)

packages=(slurmctld slurmd slurm-client munge)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [[ $(id -u) -ne 0 ]] && sudo="sudo"
  echo "slurm test: installing ${missing[*]}" >&2
  if ! { $sudo apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
      "${missing[@]}"; } >/dev/null 2>&1; then
    echo "slurm test: SKIPPED: cannot install the Debian packages ${missing[*]}" >&2
    exit 0
  fi
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "slurm test: SKIPPED: starting munged and slurmd by hand needs root" >&2
  exit 0
fi

LUZ=${LUZ:-$repo/target/debug/luz}
if [[ ! -x $LUZ ]]; then
  cargo test --quiet --no-run --test cluster
fi

T=$(mktemp -d /tmp/luz-slurm.XXXXXX)
chmod 700 "$T"
pids=()
cleanup() {
  local rc=$?
  # Stop only what this script started, newest first.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if ((rc != 0)); then
    for log in "$T"/*.log "$T"/logs/*; do
      [[ -f $log ]] && { echo "--- $log"; tail -n 20 "$log"; }
    done >&2
  fi
  rm -rf "$T"
  exit "$rc"
}
trap cleanup EXIT INT TERM

t0=$(date +%s.%N)
mkdir -p "$T/state" "$T/spool" "$T/logs" "$T/work"

# munge: a generated key, its own socket.
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged --foreground --force --key-file="$T/munge.key" --socket="$T/munge.sock" \
  --pid-file="$T/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munge.seed" >"$T/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $T/munge.sock ]] && break; sleep 0.1; done
[[ -S $T/munge.sock ]] || { echo "slurm test: munged did not start" >&2; exit 1; }

port=$((20000 + RANDOM % 20000))
cat >"$T/slurm.conf" <<EOF
ClusterName=luztest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$T/jobcomp.txt
MinJobAge=600
NodeName=luznode NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=luz Nodes=luznode Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld -D -c -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N luznode -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %T 2>/dev/null || true)
  [[ $state == idle* ]] && break
  sleep 0.2
done
[[ $state == idle* ]] || { echo "slurm test: node not idle (state: '$state')" >&2; exit 1; }
echo "slurm test: one-node cluster up ($(sinfo --version)) in $(echo "$(date +%s.%N) - $t0" | bc) s" >&2

# The render: 4 parts of a small Cornell box, split by samples.
N=4
export SCENE=$repo/scenes/cornell.toml LUZ PARTS=$N SPLIT=samples OUT_DIR=$T/work/parts
export LUZ_ARGS="--spp 32 --seed 5 --set camera.resolution=[64,48]"
export CHECKPOINT=1 OUTPUT=$T/work/merged.exr
# The merge job itself checks its image against the single render: f32 means within 1 ulp
# (samples split: see src/tools/parts.rs), so a COMPLETED merge job means a matching image.
export MERGE_ARGS="--compare $T/work/single.exr --max-ulps 1"
"$LUZ" render "$SCENE" $LUZ_ARGS -o "$T/work/single.exr" 2>"$T/logs/single.txt"

array=$(sbatch --parsable --chdir="$T/work" --export=ALL --cpus-per-task=1 \
  --output="$T/logs/render-%a.txt" --array=0-$((N - 1)) examples/slurm/render.sbatch)
array=${array%%;*}
merge=$(sbatch --parsable --chdir="$T/work" --export=ALL --output="$T/logs/merge.txt" \
  --dependency="afterok:$array" examples/slurm/merge.sbatch)
merge=${merge%%;*}
echo "slurm test: submitted array job $array (parts 0-$((N - 1))) and merge job $merge" >&2

final=""
for _ in $(seq 300); do
  final=$(squeue -h -t all -j "$merge" -o %T 2>/dev/null || true)
  case $final in
  COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;;
  esac
  # A failed part leaves the merge pending forever: stop early.
  if squeue -h -t all -j "$array" -o %T 2>/dev/null | grep -qE 'FAILED|CANCELLED|TIMEOUT'; then
    final="array failed"
    break
  fi
  sleep 0.2
done
squeue -h -t all -j "$array,$merge" -o "%i %j %T %M" >&2 || true
if [[ $final != COMPLETED ]]; then
  echo "slurm test: FAILED: merge job state '$final'" >&2
  exit 1
fi

grep -q "max 0 ulps\|max 1 ulps" "$T/logs/merge.txt" || { echo "slurm test: no comparison in the merge log" >&2; exit 1; }
[[ -s $OUTPUT ]] || { echo "slurm test: no merged image $OUTPUT" >&2; exit 1; }
cat "$T/logs/merge.txt" >&2
echo "slurm test: passed: merged image of $N Slurm array tasks equals the single render (in $(echo "$(date +%s.%N) - $t0" | bc) s)" >&2
