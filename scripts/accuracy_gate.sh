#!/usr/bin/env bash
# The CI accuracy gate: evaluates scenes/ci.yaml exactly as the committed
# baseline was made (reports/baseline/eval_args.txt) and compares the result
# with it. Exit 0 pass, 1 a metric dropped significantly, 2 bad input.
# Writes reports/ci/ (eval folder) and reports/ci/regress/ (regress.json, .md).
#
# RBPSIM=path/to/rbpsim picks the binary (default build/src/app/rbpsim).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${RBPSIM:-build/src/app/rbpsim}
args=$(cat reports/baseline/eval_args.txt)
export OMP_WAIT_POLICY=PASSIVE
# shellcheck disable=SC2086
"$bin" --threads 2 eval $args --out reports/ci
"$bin" regress --baseline reports/baseline --run reports/ci --out reports/ci/regress
