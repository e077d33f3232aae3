#!/usr/bin/env bash
# Runs every libFuzzer target of build-san/ (scripts/sanitize_tests.sh builds it)
# for SECONDS each, two at a time, on a scratch copy of its seed corpus (the
# committed fuzz/corpus is never written), with a 2 GiB RSS limit and a 512 MiB
# limit on any one allocation (a file declaring a huge array must be refused
# before it is allocated). Prints libFuzzer's final stats per target; exits 1
# when a target crashed, hung (-timeout 10 s per input) or ran out of memory,
# leaving the input in build-san/fuzz-out/<target>/.
#
# Usage: scripts/fuzz.sh [SECONDS=30] [target...]   (targets: pickle npy ... eval_folder)
# env FUZZ_SEED: libFuzzer's -seed (default 0: a random one, printed in the log).
# env FUZZ_BUILD: the build folder (default build-san).
# env FUZZ_CPU=1: SECONDS are CPU seconds of the fuzzer, not wall seconds: on a
#   busy host a wall-clock limit gives a target a fraction of a core, so the
#   target runs in rounds (seed FUZZ_SEED + round, the corpus kept between
#   rounds) until its user + sys time reaches SECONDS. For depth runs
#   (issue 16: 600 CPU-s per target), not CI.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
build=${FUZZ_BUILD:-build-san}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for f in "$build"/fuzz/fuzz_*; do [ -x "$f" ] && targets+=("${f##*/fuzz_}"); done
fi
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"

run_one() {
  local TIMEFORMAT="%U %S"  # of bash's `time`: CPU seconds of the fuzzer
  local t=$1 out="$build/fuzz-out/$1"
  rm -rf "$out" && mkdir -p "$out/corpus"
  cp fuzz/corpus/"$t"/* "$out/corpus/"
  [ -d fuzz/regression/"$t" ] && cp fuzz/regression/"$t"/* "$out/corpus/"
  local dict=()
  [ -f fuzz/dict/"$t".dict ] && dict=(-dict=fuzz/dict/"$t".dict)
  # Inputs may grow to 64 KiB, or to the largest seed (checkpoints are larger).
  local max_len
  max_len=$(find "$out/corpus" -type f -printf '%s\n' | sort -n | tail -n 1)
  [ "${max_len:-0}" -lt 65536 ] && max_len=65536
  local args=("$out/corpus" "${dict[@]}" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512
              -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$out/")
  local round=0 cpu=0 execs=0 rc=0 left
  while :; do
    left=$((seconds - cpu))
    [ "${FUZZ_CPU:-0}" = 1 ] || left=$seconds
    { time "$build/fuzz/fuzz_$t" "${args[@]}" -max_total_time="$left" \
        -seed=$((${FUZZ_SEED:-0} + round)) >"$out/log.txt" 2>&1; } 2>"$out/time.txt" || rc=$?
    cat "$out/log.txt" >>"$out/log_all.txt"
    [ $rc -eq 0 ] || break
    local n
    n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/log.txt")
    execs=$((execs + ${n:-0}))
    cpu=$(awk -v c="$cpu" 'END { printf "%d", c + $1 + $2 + 0.5 }' "$out/time.txt")
    round=$((round + 1))
    [ "${FUZZ_CPU:-0}" = 1 ] && [ "$cpu" -lt "$seconds" ] || break
  done
  if [ $rc -eq 0 ]; then
    echo "fuzz $t: ok execs=$execs cpu_s=$cpu rounds=$round $(grep -E '^#.*DONE' "$out/log.txt" | tail -n 1)"
  else
    echo "fuzz $t: FAILED (input and log in $out)"
    grep -E "^==[0-9]+==|SUMMARY|ERROR|Test unit|^stat::|^#[0-9]+ .*cov:" "$out/log.txt" | cut -c1-300 | tail -n 20
    return 1
  fi
}

status=0
pids=()
for t in "${targets[@]}"; do
  run_one "$t" & pids+=($!)
  if [ ${#pids[@]} -ge 2 ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
