#!/usr/bin/env bash
# Configures and builds rbpsim (Release) into build/. Used by the two top-level commands.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"
