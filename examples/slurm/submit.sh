#!/usr/bin/env bash
# Submits a luz render split into N parts as a Slurm job array, and the merge as a job that
# runs only once every part succeeded. Usage: examples/slurm/submit.sh N [sbatch options...]
# (SCENE, SPLIT, OUT_DIR, OUTPUT, LUZ, LUZ_ARGS, MERGE_ARGS pass through the environment).
set -euo pipefail
N=${1:?usage: submit.sh N [sbatch options...]}
shift
here="$(dirname "$0")"
export PARTS=$N
array=$(sbatch --parsable --export=ALL --array="0-$((N - 1))" "$@" "$here/render.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" "$@" "$here/merge.sbatch")
echo "render array job $array (parts 0-$((N - 1))), merge job $merge"
