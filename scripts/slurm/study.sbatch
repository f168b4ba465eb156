#!/usr/bin/env bash
#SBATCH --job-name=spacearm-study
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
# One shard of a spacearm study per array task: task K of an array of N runs
#   spacearm-cli STUDY SCENARIO --out OUT/shard-K --shard K/N [options]
# Submit with --array=1-N (task ids from 1); merge.sbatch then joins OUT/shard-*.
#
#   sbatch --array=1-4 scripts/slurm/study.sbatch montecarlo SCENARIO OUT --runs 1000
#   sbatch --array=1-4 scripts/slurm/study.sbatch sweep SCENARIO OUT --grid key=v1,v2,...
#
# SPACEARM_CLI names the CLI (default: build/app/spacearm-cli under the submit folder).
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=1-N study.sbatch sweep|montecarlo SCENARIO OUT [options]" >&2
  exit 2
fi
study="$1" scenario="$2" out="$3"
shift 3
case "$study" in
  sweep|montecarlo) ;;
  *) echo "study.sbatch: expected sweep or montecarlo, got '$study'" >&2; exit 2 ;;
esac
: "${SLURM_ARRAY_TASK_ID:?study.sbatch: not an array task (submit with --array=1-N)}"
count="${SLURM_ARRAY_TASK_COUNT:?study.sbatch: SLURM_ARRAY_TASK_COUNT is not set}"
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-$count}" != "$count" ]; then
  echo "study.sbatch: the array must be 1-N with every task (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?} of $count)" >&2
  exit 2
fi
cli="${SPACEARM_CLI:-${SLURM_SUBMIT_DIR:-.}/build/app/spacearm-cli}"
mkdir -p "$out"
# One core per task: the shard's runs go one after another.
exec "$cli" "$study" "$scenario" --out "$out/shard-$SLURM_ARRAY_TASK_ID" \
  --shard "$SLURM_ARRAY_TASK_ID/$count" --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@"
