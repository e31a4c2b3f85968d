#!/bin/bash
# Joins the shards of a nullspace study (the array job of study.sbatch) into its outputs:
# study.json, study.csv, timing.json, report.md and the plots, in OUT.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch OUT
#SBATCH --job-name=nullspace-study-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=nullspace-study-merge-%j.out
set -euo pipefail
if [[ $# -ne 1 ]]; then
  echo "usage: sbatch --dependency=afterok:ARRAY_JOB_ID $0 OUT" >&2
  exit 2
fi
exec "${NULLSPACE:-nullspace}" study merge "$1" -o "$1"
