#!/usr/bin/env bash
# Records what the shipped RBP-Pose model predicts on the first frames of
# scenes/ci.yaml (assets/models/rbp_cpu/expected_ci.jsonl), the reference of
# app/shipped_model_test. Rerun it only when the model or the ci frames change
# on purpose, and say why in the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-6}"
model_dir=assets/models/rbp_cpu
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
OMP_WAIT_POLICY=PASSIVE build/src/app/rbpsim --threads 2 eval --suite scenes/ci.yaml --frames "$frames" \
  --estimator "rbp:$model_dir/model.ckpt" --out "$tmp/eval"
cp "$tmp/eval/records.jsonl" "$model_dir/expected_ci.jsonl"
echo "$frames" > "$model_dir/expected_ci.frames"
echo "recorded $(wc -l < "$model_dir/expected_ci.jsonl") objects of $frames ci frames in $model_dir"
