#!/usr/bin/env bash
# Regenerates the accuracy gate's baseline, reports/baseline/ (metrics.json and
# the per-object records.jsonl that `rbpsim regress` pairs), from a fresh eval
# of scenes/ci.yaml, and records the eval arguments in eval_args.txt so that
# .ci/run evaluates exactly the same way. Run it after a change that is meant
# to change the CI frames (renderer, scene sampler, sensor model, suite) or the
# reference estimator, and commit the result:
#
#   ./scripts/regenerate_baseline.sh                    # icp (the default estimator)
#   ./scripts/regenerate_baseline.sh rbp:assets/models/rbp_cpu/model.ckpt
#
# RBPSIM=path/to/rbpsim picks the binary (default build/src/app/rbpsim).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${RBPSIM:-build/src/app/rbpsim}
estimator=${1:-icp}
args="--suite scenes/ci.yaml --estimator ${estimator}"
mkdir -p reports
staging=$(mktemp -d reports/.baseline.XXXXXX)
trap 'rm -rf "$staging"' EXIT
export OMP_WAIT_POLICY=PASSIVE
# shellcheck disable=SC2086
"$bin" --threads 2 eval $args --out "$staging/run"
mkdir -p "$staging/baseline"
cp "$staging/run/metrics.json" "$staging/run/records.jsonl" "$staging/baseline/"
echo "$args" > "$staging/baseline/eval_args.txt"
cp reports/baseline/README.md "$staging/baseline/" 2>/dev/null || true
rm -rf reports/baseline.old
if [ -d reports/baseline ]; then mv reports/baseline reports/baseline.old; fi
mv "$staging/baseline" reports/baseline
rm -rf reports/baseline.old
echo "wrote reports/baseline ($args)"
