#!/bin/bash
# Submits the render array, then the merge to run after every task has succeeded.
# Usage: RELIGHT_DATA=/shared/project deploy/slurm/submit.sh
set -euo pipefail
here=$(dirname "$0")
render=$(sbatch --parsable --export=ALL "$here/render.sbatch")
sbatch --dependency=afterok:"$render" --export=ALL "$here/merge.sbatch"
