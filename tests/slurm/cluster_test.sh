#!/bin/bash
# End to end on a real (single-node) Slurm cluster started for the test:
#  1. a render array over the first frames of scenes/ci.yaml, submitted without
#     task 2 (as if it had failed), then the missing task that
#     `render --missing-shards` names: the dataset equals the unsharded render;
#  2. an eval array + a merge job that depends on it (submit_eval.sh,
#     --dependency=afterok): the merged folder equals the unsharded eval;
#  3. a training job (train.sbatch, --requeue) requeued mid-run with
#     `scontrol requeue`: it resumes and ends bit-identical to a straight run.
# A few frames (FRAMES) keep it inside CI time on 2 cores; the code paths are
# those of any frame count.
#
#   tests/slurm/cluster_test.sh RBPSIM_BINARY SOURCE_DIR    (exit 77: skipped)
set -euo pipefail
rbpsim=$(realpath "$1")
src=$(realpath "$2")
FRAMES=${FRAMES:-6}
source "$src/tests/slurm/slurm_cluster.sh"
if ! slurm_test_have; then
  echo "SKIPPED: slurm-wlm and munge are not installed (scripts/install_deps.sh installs them)"
  exit 77
fi
SLURM_TEST_DIR=$(mktemp -d /tmp/rbpsim_slurm_test.XXXXXX)
export SLURM_TEST_DIR
keep=${KEEP_SLURM_TEST_DIR:-0}
cleanup() {
  local rc=$?
  slurm_test_stop
  if [ "$rc" -ne 0 ]; then
    echo "FAILED (exit $rc); job outputs and daemon logs:"
    tail -n 15 "$SLURM_TEST_DIR"/work/*.out "$SLURM_TEST_DIR"/*.log 2>/dev/null || true
  fi
  [ "$keep" = 1 ] || rm -rf "$SLURM_TEST_DIR"
  exit "$rc"
}
trap cleanup EXIT
slurm_test_start

work=$SLURM_TEST_DIR/work
mkdir -p "$work"
cd "$work"
export RBPSIM=$rbpsim OMP_WAIT_POLICY=PASSIVE
S=$src/scripts/slurm
fail() { echo "FAIL: $*"; exit 1; }
expect_completed() {  # job id, label
  local states
  states=$(slurm_test_wait "$1" 300)
  echo "$2: $states"
  case "$states" in *COMPLETED*) ;; *) fail "$2 did not complete";; esac
  case "$states" in *FAILED* | *CANCELLED* | *TIMEOUT* | *PENDING* | *RUNNING*) fail "$2: $states";; esac
}
seconds() { date +%s.%N; }

# 1. Render array: 3 shards, task 2 "failed" (not submitted), rerun from the manifest.
scene=$src/scenes/ci.yaml
t0=$(seconds)
job=$(sbatch --parsable --array=1,3 --cpus-per-task=1 --output="$work/render-%a.out" \
  "$S/render_array.sbatch" "$scene" "$work/render" 3 --frames "$FRAMES")
expect_completed "$job" "render array 1,3"
missing=$("$rbpsim" render --scene "$scene" --out "$work/render" --frames "$FRAMES" --missing-shards 3)
[ "$missing" = 2 ] || fail "missing shards: \"$missing\", expected 2"
job=$(sbatch --parsable --array="$missing" --cpus-per-task=1 --output="$work/render-%a.out" \
  "$S/render_array.sbatch" "$scene" "$work/render" 3 --frames "$FRAMES")
expect_completed "$job" "render array rerun $missing"
t1=$(seconds)
missing=$("$rbpsim" render --scene "$scene" --out "$work/render" --frames "$FRAMES" --missing-shards 3)
[ -z "$missing" ] || fail "shards still missing after the rerun: $missing"
"$rbpsim" --threads 2 render --scene "$scene" --out "$work/render_whole" --frames "$FRAMES" > "$work/render_whole.out" 2>&1
diff -r -q -x rbpsim_render.json -x rbpsim_render.lock "$work/render" "$work/render_whole" ||
  fail "the sharded render differs from the unsharded one"
grep -h "rendered" "$work"/render-*.out
echo "render: 3 shards, $(find "$work/render" -name '*.png' | wc -l) PNGs, identical to the unsharded render"

# 2. Eval array + merge (afterok).
eval_args=(--suite "$scene" --estimator icp --priors "$src/assets/priors" --frames "$FRAMES")
read -r array merge < <(SBATCH_ARGS=--cpus-per-task=1 "$S/submit_eval.sh" "$work/eval" 3 "${eval_args[@]}")
expect_completed "$array" "eval array"
expect_completed "$merge" "merge"
"$rbpsim" --threads 2 eval "${eval_args[@]}" --out "$work/eval_whole" > "$work/eval_whole.out" 2>&1
# Every byte but each object's measured latency_ms (records.csv: the last column).
no_latency_jsonl() { sed -E 's/"latency_ms":(null|[-+0-9.eE]+),?//' "$1"; }
no_latency_csv() { sed -E 's/,[^,]*$//' "$1"; }
grep -q '"latency_ms":' "$work/eval_whole/records.jsonl" || fail "records.jsonl has no latency_ms"
cmp <(no_latency_jsonl "$work/eval/eval/records.jsonl") <(no_latency_jsonl "$work/eval_whole/records.jsonl") ||
  fail "records.jsonl differs"
cmp <(no_latency_csv "$work/eval/eval/records.csv") <(no_latency_csv "$work/eval_whole/records.csv") ||
  fail "records.csv differs"
no_timing() { sed '/"timing": {/,/}/d' "$1"; }
diff <(no_timing "$work/eval/eval/metrics.json") <(no_timing "$work/eval_whole/metrics.json") ||
  fail "metrics.json differs beyond timing"
echo "eval: merged 3 shards = the unsharded eval ($(wc -l < "$work/eval_whole/records.jsonl") records)"

# 3. Training requeued mid-run resumes bit-exactly.
train_args=(--suite "$src/scenes/train.yaml" --priors "$src/assets/priors" --preset cpu --stage 1
  --iters 8 --batch 4 --val-size 2 --val-every 4 --checkpoint-every 100 --warmup 2 --seed 3
  --no-prefetch)
"$rbpsim" --threads 2 train "${train_args[@]}" --out "$work/train_straight" > "$work/train_straight.out" 2>&1
job=$(sbatch --parsable --output="$work/train.out" "$S/train.sbatch" "$work/train" "${train_args[@]}")
for _ in $(seq 1 1200); do
  grep -q '^3,' "$work/train/log.csv" 2>/dev/null && break
  sleep 0.1
done
grep -q '^3,' "$work/train/log.csv" || fail "the training job did not reach step 3"
t2=$(seconds)
scontrol requeue "$job"
# The job leaves the node, is pending again and restarts.
for _ in $(seq 1 600); do
  scontrol show job "$job" | grep -q 'Restarts=1' && break
  sleep 0.2
done
expect_completed "$job" "train (requeued)"
t3=$(seconds)
scontrol show job "$job" | grep -o 'Restarts=[0-9]*' | grep -q 'Restarts=1' || fail "the job was not restarted"
grep -q "interrupted after" "$work/train.out" || fail "the first run did not checkpoint on SIGTERM"
grep -q "resuming" "$work/train.out" || fail "the requeued run did not resume"
loss_columns() {  # log.csv without the timing columns (*_s)
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) keep[i] = ($i !~ /_s$/) }
           { row = ""; for (i = 1; i <= NF; ++i) if (keep[i]) row = row $i ","; print row }' "$1"
}
diff <(loss_columns "$work/train/log.csv") <(loss_columns "$work/train_straight/log.csv") ||
  fail "the requeued run's losses differ from the straight run's"
cmp "$work/train/model.ckpt" "$work/train_straight/model.ckpt" || fail "model.ckpt differs"
grep -h "rbpsim-train\|interrupted\|resuming\|trained" "$work/train.out"
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" \
  'BEGIN { printf "timing: render arrays %.1f s, requeue to completion %.1f s\n", b - a, d - c }'
echo "PASS"
