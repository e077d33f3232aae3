#!/usr/bin/env bash
# ThreadSanitizer run of the code that runs in parallel on TBB (issue 16): the
# renderer, scene synthesis, the render job (frames in parallel, a progress
# mutex, atomics) and the evaluation frame loop (frames in parallel, the
# estimator under a lock), in the torch-free build (clang, -O1,
# -DRBPSIM_SANITIZE=thread) in build-tsan/.
#
# Debian's TBB is not instrumented, so TSan cannot see its task hand-offs and
# would report every parallel_for body. The script therefore builds the same
# oneTBB release (2021.8.0, Debian's source package: `apt-get source onetbb`,
# or ONETBB_SRC=<source tree>) with -DTBB_SANITIZE=thread once, into
# build-tsan/onetbb, and runs the tests with LD_LIBRARY_PATH pointing at it
# (same soname, same ABI). scripts/tsan.supp suppresses Embree's
# uninstrumented BVH builder only; nothing of rbpsim or TBB is suppressed.
#
#   scripts/tsan_tests.sh [ctest args...]
# Needs clang-14 (scripts/install_deps.sh). Without ONETBB_SRC and without a
# deb-src entry in apt's sources, it adds one for Debian's main archive (root
# only) to fetch the source package.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${TSAN_BUILD:-build-tsan}
jobs=$(nproc)
cxx=$(command -v clang++-14 || command -v clang++)
cc=$(command -v clang-14 || command -v clang)
tbb_lib="$PWD/$build/onetbb/lib"

fetch_onetbb_source() {
  local dir="$build/onetbb/src"
  mkdir -p "$dir"
  if ! (cd "$dir" && apt-get source --download-only -q onetbb >/dev/null 2>&1); then
    echo "tsan: adding a deb-src entry for Debian's main archive to fetch onetbb's source" >&2
    local list=/etc/apt/sources.list.d/rbpsim-tsan-src.sources
    printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' >"$list"
    apt-get update -q >/dev/null
    (cd "$dir" && apt-get source --download-only -q onetbb >/dev/null 2>&1)
  fi
  tar -xf "$dir"/onetbb_*.orig.tar.xz -C "$dir"
  ONETBB_SRC=$(find "$dir" -mindepth 1 -maxdepth 1 -type d -iname 'onetbb*' | head -n 1)
}

if [ ! -e "$tbb_lib/libtbb.so.12" ]; then
  [ -n "${ONETBB_SRC:-}" ] || fetch_onetbb_source
  cmake -S "$ONETBB_SRC" -B "$build/onetbb/build" -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread \
    -DTBB_TEST=OFF -DTBBMALLOC_BUILD=OFF -DTBB_STRICT=OFF >/dev/null
  cmake --build "$build/onetbb/build" -j"$jobs" --target tbb >/dev/null
  mkdir -p "$tbb_lib"
  cp -P $(find "$build/onetbb/build" -name 'libtbb.so*') "$tbb_lib/"
fi

cmake -S . -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE=-O1 -DRBPSIM_WITH_TORCH=OFF -DRBPSIM_SANITIZE=thread >/dev/null
targets=(renderer_depth_test renderer_visibility_test renderer_raycaster_api_test
         renderer_golden_digest_test renderer_cross_path_test scene_synthesis_test
         dataset_render_job_test harness_eval_loop_test core_parallel_test)
cmake --build "$build" -j"$jobs" --target "${targets[@]}"

export LD_LIBRARY_PATH="$tbb_lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/scripts/tsan.supp"
cd "$build"
ctest --output-on-failure -j"$jobs" \
  -R '^(renderer/(depth|visibility|raycaster_api|golden_digest|cross_path)_test|scene/synthesis_test|dataset/render_job_test|harness/eval_loop_test|core/parallel_test)$' "$@"
