#!/bin/bash
# Joins the shards written by render.sbatch into $RELIGHT_DATA/basis.exr (submit.sh runs it
# after every array task has succeeded).
#SBATCH --job-name=relight-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=8G
#SBATCH --output=relight-merge-%j.log
set -euo pipefail
DATA=${RELIGHT_DATA:-$PWD}
relight merge "$DATA"/parts/part_*.exr -o "$DATA/basis.exr"
