#!/bin/bash
# Submits an eval array of SHARDS tasks and a merge job that runs when every
# task succeeded (--dependency=afterok); prints the two job ids.
#
#   scripts/slurm/submit_eval.sh OUT SHARDS [eval options]
#   e.g. scripts/slurm/submit_eval.sh runs/robust 64 --suite scenes/robustness.yaml \
#          --estimator rbp:assets/models/rbp_cpu/model.ckpt
#
# SBATCH_* environment variables (SBATCH_PARTITION, SBATCH_ACCOUNT, ...) apply to
# both jobs, and so do the sbatch options in SBATCH_ARGS (e.g. "--cpus-per-task=8").
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OUT SHARDS [eval options]" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
out=$1 shards=$2
shift 2
read -r -a extra <<< "${SBATCH_ARGS:-}"
array=$(sbatch --parsable "${extra[@]}" --array="1-$shards" "$here/eval_array.sbatch" "$out" \
  "$shards" "$@")
array=${array%%;*}
merge=$(sbatch --parsable "${extra[@]}" --dependency="afterok:$array" "$here/merge.sbatch" \
  "$out" "$shards")
echo "$array ${merge%%;*}"
