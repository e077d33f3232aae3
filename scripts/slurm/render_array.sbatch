#!/bin/bash
# One task of a render array: shard $SLURM_ARRAY_TASK_ID of SHARDS of a scene
# suite, written into the one dataset folder OUT that every task shares (frames
# are written atomically, so tasks never clash; the last task to complete a
# BOP scene writes its scene files; rbpsim_render.json lists the finished shards).
#
#   sbatch --array=1-SHARDS scripts/slurm/render_array.sbatch SCENE OUT SHARDS [render options]
#   # rerun only the shards that did not finish:
#   sbatch --array=$(rbpsim render --scene SCENE --out OUT --missing-shards SHARDS) \
#          scripts/slurm/render_array.sbatch SCENE OUT SHARDS [render options]
#
# The array size must be SHARDS (MaxArraySize, 1001 by default, caps it); the
# options after SHARDS go to `rbpsim render` (--format, --frames, --seed). RBPSIM
# names the binary (default: rbpsim on PATH).
#SBATCH --job-name=rbpsim-render
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=rbpsim-render-%A_%a.out
set -euo pipefail
if [ $# -lt 3 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=1-SHARDS $0 SCENE OUT SHARDS [render options]" >&2
  exit 2
fi
scene=$1 out=$2 shards=$3
shift 3
exec "${RBPSIM:-rbpsim}" --threads "${SLURM_CPUS_PER_TASK:-1}" render --scene "$scene" \
  --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$shards" "$@"
