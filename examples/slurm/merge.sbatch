#!/usr/bin/env bash
# Merges the N part files of examples/slurm/render.sbatch once every array task succeeded:
#   sbatch --dependency=afterok:$ARRAY_JOB_ID examples/slurm/merge.sbatch
# Environment: PARTS (N), OUT_DIR, OUTPUT (merged EXR), LUZ, MERGE_ARGS (e.g.
# "--accumulation merged-acc.exr" or "--compare ref.exr --max-ulps 1").
#SBATCH --job-name=luz-merge
#SBATCH --output=luz-merge-%j.log
set -euo pipefail
PARTS=${PARTS:-4}
OUT_DIR=${OUT_DIR:-parts}
OUTPUT=${OUTPUT:-merged.exr}
LUZ=${LUZ:-luz}
files=()
for ((i = 0; i < PARTS; i++)); do files+=("$OUT_DIR/part-$i.exr"); done
# shellcheck disable=SC2086 # MERGE_ARGS is a list of flags
exec "$LUZ" merge "${files[@]}" -o "$OUTPUT" ${MERGE_ARGS:-}
