#!/usr/bin/env bash
# Configures and builds rbpsim (Release) into build/. Used by the two top-level
# commands. With arguments, builds only those targets: the main job builds
# `rbpsim` alone, so a fresh machine does not compile the ~100 test programs to
# run it (45 % of a clean build's CPU time, half of its torch translation
# units: 1,117 of 2,508 CPU-s, main 8c0f337, docs/performance_history.md).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
if [ $# -gt 0 ]; then
  cmake --build build -j"$jobs" --target "$@"
else
  cmake --build build -j"$jobs"
fi
