#!/usr/bin/env bash
# One task of a split luz render: task I of the array renders part I/N and writes its part
# file (sums, sums of squares, counts + metadata). Submit with examples/slurm/submit.sh, or:
#   sbatch --array=0-$((N-1)) examples/slurm/render.sbatch
# Environment (all optional): SCENE, PARTS (N; default: the array's task count), SPLIT
# (samples|tiles), OUT_DIR (part files), LUZ (the binary), LUZ_ARGS (more render flags, e.g.
# "--spp 1024"), CHECKPOINT (seconds between checkpoints).
#SBATCH --job-name=luz-render
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --output=luz-render-%A_%a.log
set -euo pipefail
SCENE=${SCENE:-scenes/cornell.toml}
PARTS=${PARTS:-$SLURM_ARRAY_TASK_COUNT}
SPLIT=${SPLIT:-samples}
OUT_DIR=${OUT_DIR:-parts}
LUZ=${LUZ:-luz}
CHECKPOINT=${CHECKPOINT:-60}
mkdir -p "$OUT_DIR"
part="$OUT_DIR/part-$SLURM_ARRAY_TASK_ID.exr"
# A requeued (preempted, node-failed) task continues from its last checkpoint.
resume=()
[[ -f $part ]] && resume=(--resume "$part")
# shellcheck disable=SC2086 # LUZ_ARGS is a list of flags
exec "$LUZ" render "$SCENE" --part "$SLURM_ARRAY_TASK_ID/$PARTS" --split "$SPLIT" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" --checkpoint "$CHECKPOINT" ${LUZ_ARGS:-} \
  "${resume[@]}" -o "$part"
