#!/usr/bin/env bash
# Installs the Debian 12 packages rbpsim needs. Idempotent: packages already
# present are skipped, so it is cheap to run before every build.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libembree-dev            # Embree 3.13 ray tracing
  libtorch-dev             # LibTorch 1.13 (CPU)
  libopenblas0-pthread     # without it LibTorch falls back to reference BLAS (~50x slower)
  libopencv-dev libopenexr-dev
  libdeflate-dev           # PNG writing (whole-buffer deflate, ~2x zlib at level 1)
  libpng-dev zlib1g-dev    # PNG reading (src/dataset/png_read.cc) and writing
  libtinygltf-dev libassimp-dev libeigen3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev libtbb-dev
  libnanoflann-dev         # k-d trees for src/coverage
  slurm-wlm munge          # tests/slurm starts a single-node Slurm on 127.0.0.1 (skips without)
  clang-14 libclang-rt-14-dev llvm-14  # scripts/sanitize_tests.sh: ASan, UBSan, libFuzzer, symbolizer
  clang-format-14          # ctest style/format_check (scripts/check_format.sh)
)
# Optional helpers: python3-torch builds the official-layout checkpoint fixture,
# python3-numpy runs tools/official_agreement.py, npm (below) runs the Khronos
# glTF validator in a test, the reference BLAS/LAPACK let pose/cli_test check that
# `rbpsim info` names the BLAS actually loaded. None is a runtime dependency.
OPTIONAL=(python3-torch python3-numpy libblas3 liblapack3)

missing=()
for p in "${PACKAGES[@]}" "${OPTIONAL[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
if [ ${#missing[@]} -gt 0 ]; then
  echo "install_deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${PACKAGES[@]}"
  # Optional packages may be absent from a mirror; their tests skip without them.
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${OPTIONAL[@]}" || \
    echo "install_deps: optional packages not installed (their tests will skip)"
else
  echo "install_deps: all packages present"
fi

# Make sure the pthread OpenBLAS is the BLAS that libblas.so.3 resolves to.
blas=$(update-alternatives --query libblas.so.3-x86_64-linux-gnu 2>/dev/null | awk '/^Value:/{print $2}')
case "$blas" in
  *openblas*) ;;
  *) cand=$(update-alternatives --list libblas.so.3-x86_64-linux-gnu 2>/dev/null | grep openblas-pthread | head -1)
     [ -n "$cand" ] && $SUDO update-alternatives --set libblas.so.3-x86_64-linux-gnu "$cand" ;;
esac

# Node.js/npm may come from outside Debian (it conflicts with Debian's npm); only
# install Debian's when there is none.
if ! command -v npm >/dev/null 2>&1; then
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm || \
    echo "install_deps: WARNING: apt-get could not install npm (see above)" >&2
fi

# gltf-validator (npm, pinned in tools/package.json and package-lock.json) for
# the glTF export test, shapes/gltf_io_test Glb.PassesTheKhronosValidator. The
# test skips without it, so a failure here is reported loudly, with npm's reason.
tools_dir="$(cd "$(dirname "$0")/../tools" && pwd)"
if [ -f "$tools_dir/node_modules/gltf-validator/index.js" ]; then
  :
elif ! command -v npm >/dev/null 2>&1; then
  echo "install_deps: WARNING: npm not found: gltf-validator not installed," \
       "Glb.PassesTheKhronosValidator will SKIP" >&2
else
  npm_log="$(mktemp)"
  if (cd "$tools_dir" && npm ci --no-audit --no-fund) >"$npm_log" 2>&1; then
    echo "install_deps: gltf-validator installed under tools/node_modules"
  else
    echo "install_deps: WARNING: 'npm ci' in tools/ failed: gltf-validator not installed," \
         "Glb.PassesTheKhronosValidator will SKIP. npm said:" >&2
    tail -n 20 "$npm_log" >&2
  fi
  rm -f "$npm_log"
fi
