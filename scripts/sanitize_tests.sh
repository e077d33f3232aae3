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
#   scripts/sanitize_tests.sh --ci [ctest args...]  the CI step (.ci/run): only
#       the readers of outside input (the libraries the fuzz targets link), their
#       tests, every fuzz target's corpus and FUZZ_SECONDS (default 20) of
#       fuzzing per target with a fixed seed. The whole torch-free tree (~190
#       translation units at ~7 CPU-s each under ASan) does not fit CI's time;
#       this scope is 97 (~800 CPU-s to compile, ~25 s of tests, 100 s of
#       fuzzing on 2 cores: ~9-10 min on an idle 2-core machine).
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

targets=()
tests=()
if [ $ci -eq 1 ]; then
  # Test executables (as CMake names them) and the CTest names they register.
  # Not dataset/{bop,nocs}_roundtrip_test: they render, and clang 14 does not
  # emit Image<uint16_t>'s destructor in renderer/full_pass.cc (undefined at
  # link, with or without sanitizers at -O0 and -O1); fuzz_bop and fuzz_nocs
  # read the same folders without rendering.
  targets=(core_fs_test core_heap_test core_shard_test pose_pickle_reader_test pose_point_io_test
           shapes_gltf_io_test shapes_import_test scene_suite_test dataset_image_io_test
           report_records_io_test report_metrics_json_test)
  for t in pickle npy points_text suite glb exr png bop nocs eval_folder; do targets+=(fuzz_$t); done
  tests=(-R '^(core/(fs|heap|shard)_test|pose/(pickle_reader|point_io)_test|shapes/(gltf_io|import)_test|scene/suite_test|dataset/image_io_test|report/(records_io|metrics_json)_test|fuzz/)')
  : "${FUZZ_SECONDS:=20}"
  # A fixed seed: the same inputs are tried on every run of the same code.
  export FUZZ_SEED=${FUZZ_SEED:-1}
fi
start=$(date +%s)
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build "$build" -j"$jobs" --target "${targets[@]}"
else
  cmake --build "$build" -j"$jobs"
fi
echo "sanitize_tests: build took $(( $(date +%s) - start )) s"

# Any finding aborts the process, so the test fails; leak reports included.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
symbolizer=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
[ -n "$symbolizer" ] && export ASAN_SYMBOLIZER_PATH="$symbolizer"
export OMP_WAIT_POLICY=PASSIVE
start=$(date +%s)
(cd "$build" && ctest --output-on-failure -j"$jobs" "${tests[@]}" "$@")
echo "sanitize_tests: tests took $(( $(date +%s) - start )) s"

if [ "${FUZZ_SECONDS:-0}" -gt 0 ]; then
  start=$(date +%s)
  ./scripts/fuzz.sh "$FUZZ_SECONDS"
  echo "sanitize_tests: fuzzing took $(( $(date +%s) - start )) s"
fi
