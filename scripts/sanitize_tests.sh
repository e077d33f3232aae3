#!/usr/bin/env bash
# Sanitizer run (issue 16; not yet a step of .ci/run). Needs clang-14 and
# libclang-rt-14-dev. Builds every module except LibTorch's
# (-DRBPSIM_WITH_TORCH=OFF: src/pose keeps its torch-free rbpsim_pose_base, the
# .pth pickle reader and point-cloud files included) with clang, ASan + UBSan and
# libFuzzer coverage into build-san/, then runs the test suite there, including
# the fuzz seed and regression corpora (fuzz/corpus, fuzz/regression), and, with
# FUZZ_SECONDS > 0, every fuzz target for that long (scripts/fuzz.sh).
#
# Left out: every test that needs LibTorch (pose/gcn3d, network, checkpoint,
# official_fixture, blas, estimator, train, cli; app/shipped_model; the rbp:PATH
# estimator and `train`): LibTorch is a prebuilt, uninstrumented library, and its
# translation units (~20 s each without sanitizers) would dominate the step's
# time. They run in the normal build.
#
# Usage: scripts/sanitize_tests.sh [ctest args...]; env FUZZ_SECONDS (default 0).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-san
cxx=$(command -v clang++-14 || command -v clang++)
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE=-O1 -DRBPSIM_WITH_TORCH=OFF -DRBPSIM_FUZZ=ON >/dev/null
start=$(date +%s)
cmake --build "$build" -j"$(nproc)"
echo "sanitize_tests: build took $(( $(date +%s) - start )) s"

# Any finding aborts the process, so the test fails; leak reports included.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
export OMP_WAIT_POLICY=PASSIVE
start=$(date +%s)
(cd "$build" && ctest --output-on-failure -j"$(nproc)" "$@")
echo "sanitize_tests: tests took $(( $(date +%s) - start )) s"

if [ "${FUZZ_SECONDS:-0}" -gt 0 ]; then
  ./scripts/fuzz.sh "$FUZZ_SECONDS"
fi
