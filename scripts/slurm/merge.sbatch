#!/bin/bash
# Merges OUT/shards/1..SHARDS (eval_array.sbatch) into OUT/eval, the folder the
# unsharded `rbpsim eval` writes. Exits 2 naming a missing, doubled or foreign shard.
#
#   sbatch --dependency=afterok:ARRAY_JOB scripts/slurm/merge.sbatch OUT SHARDS
#SBATCH --job-name=rbpsim-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=rbpsim-merge-%j.out
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch $0 OUT SHARDS" >&2
  exit 2
fi
out=$1 shards=$2
dirs=()
for i in $(seq 1 "$shards"); do dirs+=("$out/shards/$i"); done
exec "${RBPSIM:-rbpsim}" merge --out "$out/eval" "${dirs[@]}"
