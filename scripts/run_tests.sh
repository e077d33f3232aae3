#!/usr/bin/env bash
# Installs the packages, builds, and runs every test. This is what CI runs.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
cd build
ctest --output-on-failure -j"$(nproc)" "$@"
