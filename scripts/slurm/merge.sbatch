#!/usr/bin/env bash
#SBATCH --job-name=spacearm-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out
# Joins the shards study.sbatch wrote into OUT/shard-* into one study in OUT (run it after
# the array: sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch OUT).
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: sbatch --dependency=afterok:JOB merge.sbatch OUT" >&2
  exit 2
fi
out="$1"
cli="${SPACEARM_CLI:-${SLURM_SUBMIT_DIR:-.}/build/app/spacearm-cli}"
shopt -s nullglob
shards=("$out"/shard-*)
if [ ${#shards[@]} -eq 0 ]; then
  echo "merge.sbatch: no shard folders in $out" >&2
  exit 2
fi
exec "$cli" merge "${shards[@]}" --out "$out"
