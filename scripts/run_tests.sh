#!/usr/bin/env bash
# Installs the packages, builds, and runs every test. This is what CI runs.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
# LibTorch's OpenMP workers spin while idle; with tests running side by side on
# 2 cores, spinning threads starve each other (pose tests 5-50x slower).
export OMP_WAIT_POLICY=PASSIVE
cd build
ctest --output-on-failure -j"$(nproc)" "$@"
