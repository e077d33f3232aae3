#!/usr/bin/env bash
# Sanitizer run (issue 16). Needs clang-14 and libclang-rt-14-dev
# (scripts/install_deps.sh installs them). Builds the modules that do not need
# LibTorch (-DRBPSIM_WITH_TORCH=OFF: src/pose keeps its torch-free
# rbpsim_pose_base, the .pth pickle reader and point-cloud files included) with
# clang, ASan + UBSan and libFuzzer coverage into build-san/, then runs the
# tests there, including the fuzz seed and regression corpora (fuzz/corpus,
# fuzz/regression), and, with FUZZ_SECONDS > 0, every fuzz target for that long
# (scripts/fuzz.sh).
#
#   scripts/sanitize_tests.sh [ctest args...]       every torch-free test
#   scripts/sanitize_tests.sh --ci [ctest args...]  the CI step (.ci/run): the
#       same, then FUZZ_SECONDS (default 30) of fuzzing per target with a fixed
#       seed. The whole torch-free suite runs in CI: the subset that ran before
#       (the readers and the renderer) missed a renderer bug that only
#       app/crash_safety_test reached (a frame cut short by another frame's
#       failed write, see core/parallel.h).
#
# Left out everywhere: every test that needs LibTorch (pose/gcn3d, network,
# checkpoint, official_fixture, blas, estimator, train, cli; app/shipped_model;
# the rbp:PATH estimator, `train`; fuzz_checkpoint): LibTorch is a prebuilt,
# uninstrumented library, and its translation units (~20 s each without
# sanitizers) would dominate the step's time. They run in the normal build.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-san
ci=0
if [ "${1:-}" = "--ci" ]; then ci=1; shift; fi
jobs=$(nproc)
cxx=$(command -v clang++-14 || command -v clang++)
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE=-O1 -DRBPSIM_WITH_TORCH=OFF -DRBPSIM_FUZZ=ON >/dev/null

if [ $ci -eq 1 ]; then
  : "${FUZZ_SECONDS:=30}"
  # A fixed seed: the same inputs are tried on every run of the same code.
  export FUZZ_SEED=${FUZZ_SEED:-1}
fi
start=$(date +%s)
cmake --build "$build" -j"$jobs"
echo "sanitize_tests: build took $(( $(date +%s) - start )) s"

# Any finding aborts the process, so the test fails; leak reports included.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
symbolizer=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
[ -n "$symbolizer" ] && export ASAN_SYMBOLIZER_PATH="$symbolizer"
export OMP_WAIT_POLICY=PASSIVE
start=$(date +%s)
(cd "$build" && ctest --output-on-failure -j"$jobs" "$@")
echo "sanitize_tests: tests took $(( $(date +%s) - start )) s"

if [ "${FUZZ_SECONDS:-0}" -gt 0 ]; then
  start=$(date +%s)
  ./scripts/fuzz.sh "$FUZZ_SECONDS"
  echo "sanitize_tests: fuzzing took $(( $(date +%s) - start )) s"
fi
