#!/bin/bash
# The seed's orbit as a Slurm job array: one shard of the sequence a task.
# Submit from the folder the frames go to (docs/farm.md):
#   sbatch --array=0-3 scripts/farm/orbit.sbatch
# Each task renders the frames whose index is its task id modulo the
# array's size; marcher join makes the clip once they are all done.
#SBATCH --job-name=marcher-orbit
#SBATCH --output=marcher-orbit-%A_%a.log
#SBATCH --ntasks=1
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array}"
: "${SLURM_ARRAY_TASK_COUNT:?submit with sbatch --array}"
exec "${MARCHER:-marcher}" render --loop --fps "${FPS:-24}" --time 0 \
  --width "${WIDTH:-640}" --height "${HEIGHT:-360}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --resume \
  -o "${FRAMES:-frames}/orbit.png"
