#!/usr/bin/env bash
# The main job: installs the packages, builds, then
#  1. writes a contact sheet of the six procedural categories (out/shapes/contact_sheet.png);
#  2. runs the default robustness suite (scenes/robustness.yaml: noise, occlusion,
#     shape-variation and mask-error sweeps) with the estimator given as $1
#     (default: the shipped RBP-Pose model, rbp:assets/models/rbp_cpu/model.ckpt)
#     and writes reports/latest/{index.html,metrics.json,records.jsonl,records.csv};
#  3. runs the classical icp baseline on the same suite into reports/latest_icp,
#     the comparison for the model's figures.
set -euo pipefail
cd "$(dirname "$0")/.."
estimator="${1:-rbp:assets/models/rbp_cpu/model.ckpt}"
./scripts/install_deps.sh
./scripts/build.sh rbpsim
# LibTorch's OpenMP workers spin while idle; passive waiting keeps a shared machine usable.
export OMP_WAIT_POLICY=PASSIVE
bin=build/src/app/rbpsim
"$bin" shapes --category all --count 6 --preview --seed 0 --out out/shapes
"$bin" --threads "$(nproc)" eval --suite scenes/robustness.yaml --estimator "$estimator" --out reports/latest
if [ "$estimator" != icp ]; then
  "$bin" --threads "$(nproc)" eval --suite scenes/robustness.yaml --estimator icp --out reports/latest_icp
  echo "icp on the same frames: $(pwd)/reports/latest_icp/index.html"
fi
echo "report: $(pwd)/reports/latest/index.html"
