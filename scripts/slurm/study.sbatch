#!/bin/bash
# One shard of a nullspace study as a task of a Slurm job array (docs/study.md, "On Slurm").
#
#   sbatch --array=0-15 scripts/slurm/study.sbatch SPEC.yaml OUT
#
# Task K of an array of N runs the problems whose index is K modulo N (nullspace reads
# SLURM_ARRAY_TASK_ID with the array's bounds) into OUT/results/, on the CPUs Slurm gave it.
# OUT must be on a file system every node sees. Join the shards with merge.sbatch, submitted
# with --dependency=afterok:ARRAY_JOB_ID (scripts/slurm/submit does both). A task that failed
# can be resubmitted alone (--array=K): problems with results are skipped.
#SBATCH --job-name=nullspace-study
#SBATCH --cpus-per-task=1
#SBATCH --output=nullspace-study-%A_%a.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: sbatch --array=0-(N-1) $0 SPEC.yaml OUT" >&2
  exit 2
fi
exec "${NULLSPACE:-nullspace}" study "$1" -o "$2" --jobs "${SLURM_CPUS_PER_TASK:-1}"
