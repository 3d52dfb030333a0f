#!/bin/bash
# A sharded basis render as a Slurm job array: task i of the array renders shard i of the
# scene into $RELIGHT_DATA/parts/part_i.exr on shared storage. `--requeue` lets Slurm rerun a
# task whose node failed or was preempted; --resume makes the rerun continue from the tiles
# it had finished ($RELIGHT_DATA/parts/part_i.exr.tiles/). Submit with submit.sh, which
# runs merge.sbatch when every task has succeeded.
#
# The shard index and count come from SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and
# SLURM_ARRAY_TASK_COUNT (`--shard auto`), so changing --array is the only edit needed.
#SBATCH --job-name=relight-render
#SBATCH --array=0-7
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --requeue
#SBATCH --output=relight-render-%A_%a.log
set -euo pipefail
DATA=${RELIGHT_DATA:-$PWD}
mkdir -p "$DATA/parts"
relight --threads "${SLURM_CPUS_PER_TASK:-$(nproc)}" render "$DATA/scene/scene.toml" \
    --shard auto --resume -o "$DATA/parts/part_${SLURM_ARRAY_TASK_ID}.exr"
