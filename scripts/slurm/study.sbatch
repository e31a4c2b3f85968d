#!/bin/bash
# One shard of a nullspace study as a task of a Slurm job array (docs/study.md, "On Slurm").
#
#   NULLSPACE_SHARDS=16 sbatch --array=0-15 scripts/slurm/study.sbatch SPEC.yaml OUT
#
# Task K of a study of N shards runs the problems whose index is K modulo N (nullspace reads
# SLURM_ARRAY_TASK_ID as K and NULLSPACE_SHARDS as N; without it, a plain 0..N−1 array gives N)
# into OUT/results/, on the CPUs Slurm gave it. OUT must be on a file system every node sees.
# Join the shards with merge.sbatch, submitted with --dependency=afterok:ARRAY_JOB_ID
# (scripts/slurm/submit does both). Tasks that failed can be resubmitted alone
# (NULLSPACE_SHARDS=16 sbatch --array=3,7 ...): problems with results are skipped.
#SBATCH --job-name=nullspace-study
#SBATCH --cpus-per-task=1
#SBATCH --output=nullspace-study-%A_%a.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: sbatch --array=0-(N-1) $0 SPEC.yaml OUT" >&2
  exit 2
fi
exec "${NULLSPACE:-nullspace}" study "$1" -o "$2" --jobs "${SLURM_CPUS_PER_TASK:-1}"
