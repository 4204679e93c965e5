#!/usr/bin/env bash
# A dyndiag campaign as a Slurm job array: every task of the array evaluates one shard of the
# campaign, and a merge job, submitted by task 0 and held by Slurm until every task of the array has
# ended well, puts the shards together into the files one `dyndiag evaluate` writes, with the same
# results (docs/evaluation.md, "Campaigns on several machines").
#
#   sbatch docs/slurm-evaluate.sh PLANT OUT [dyndiag evaluate flags...]
#   e.g.  sbatch docs/slurm-evaluate.sh examples/auv/gravimeter.toml campaign --runs 2000
#
# Task I of N runs `dyndiag evaluate PLANT FLAGS --threads $SLURM_CPUS_PER_TASK --shard I/N
# --out OUT/shards/I` (OUT/shards/I/shard.json); the merge job runs `dyndiag merge OUT/shards/0 …
# OUT/shards/N-1 --out OUT/results` (OUT/results/results.json, results.csv, figure3.svg,
# banks.svg; its log dyndiag-merge-JOB.log). N is the array's size: for another number of shards
# change --array below or give it to sbatch (`sbatch --array=0-49 …`); the tasks must be numbered
# 0 to N-1. OUT must be on a file system every node sees. Every task runs all the tuning runs
# (cheap beside the evaluated runs by default: 20 per cell and hypothesis against 200).
#
# A task that failed can be run again alone, the count of shards given, e.g. task 3 of 10:
#   SHARDS=10 sbatch --array=3 docs/slurm-evaluate.sh PLANT OUT [flags...]
# and then the merge by hand: dyndiag merge OUT/shards/* --out OUT/results.
#
# Environment: DYNDIAG, the dyndiag binary (default: dyndiag on the PATH); SHARDS, the count of
# shards (default: the array's size); SBATCH, the command that submits the merge job (default:
# sbatch).

#SBATCH --job-name=dyndiag-evaluate
#SBATCH --array=0-9
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=dyndiag-evaluate-%A_%a.log

set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch $0 PLANT OUT [dyndiag evaluate flags...]" >&2
  exit 2
fi
plant=$1
out=$2
shift 2
dyndiag=${DYNDIAG:-dyndiag}
task=${SLURM_ARRAY_TASK_ID:?not a task of a Slurm job array: submit this script with sbatch}
if [ -n "${SHARDS:-}" ]; then
  count=$SHARDS
else
  count=${SLURM_ARRAY_TASK_COUNT:?not a task of a Slurm job array: submit this script with sbatch}
  if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((count - 1))}" != $((count - 1)) ]; then
    echo "the array's tasks must be numbered 0 to N-1 (--array=0-9 for 10 shards), one per shard;" \
      "to rerun some of them, give the count of shards as SHARDS=N" >&2
    exit 2
  fi
fi

if [ "$task" = 0 ]; then
  # The merge job: held until every task of this array has ended well (afterok on an array job
  # waits for all of its tasks); never run if one fails. It reads exactly the shards 0..N-1.
  merge=$(printf '%q merge' "$dyndiag")
  for ((i = 0; i < count; i++)); do
    merge+=" $(printf '%q' "$out/shards/$i")"
  done
  merge+=" --out $(printf '%q' "$out/results")"
  "${SBATCH:-sbatch}" --parsable --job-name=dyndiag-merge \
    --dependency="afterok:${SLURM_ARRAY_JOB_ID:?no SLURM_ARRAY_JOB_ID}" \
    --output=dyndiag-merge-%j.log --wrap="$merge"
fi

"$dyndiag" evaluate "$plant" "$@" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$task/$count" --out "$out/shards/$task"
