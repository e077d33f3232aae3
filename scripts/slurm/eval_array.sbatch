#!/bin/bash
# One task of an eval array: `rbpsim eval --shard $SLURM_ARRAY_TASK_ID/SHARDS`
# into OUT/shards/<I>; merge.sbatch combines the shards into OUT/eval.
# Submit both with submit_eval.sh (the merge waits on the array, afterok).
#
#   sbatch --array=1-SHARDS scripts/slurm/eval_array.sbatch OUT SHARDS [eval options]
#
# The eval options (--suite or --data, --estimator, --frames, ...) must be the
# same for every task: merge refuses shards of other runs.
#SBATCH --job-name=rbpsim-eval
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=rbpsim-eval-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=1-SHARDS $0 OUT SHARDS [eval options]" >&2
  exit 2
fi
out=$1 shards=$2
shift 2
mkdir -p "$out/shards"
exec "${RBPSIM:-rbpsim}" --threads "${SLURM_CPUS_PER_TASK:-1}" eval "$@" \
  --shard "$SLURM_ARRAY_TASK_ID/$shards" --out "$out/shards/$SLURM_ARRAY_TASK_ID"
