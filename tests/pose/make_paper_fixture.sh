#!/bin/sh
# CTest fixture setup for pose/official_fixture_paper: builds the paper-size
# official-layout fixture (59 MB, not committed) with Debian's python3-torch.
#   make_paper_fixture.sh tools/make_official_fixture.py OUT_DIR
# Exits 77 (CTest: skipped) when /usr/bin/python3 cannot import torch; reuses
# OUT_DIR when the same script built it.
set -e
python=/usr/bin/python3
script=$1
out=$2
if ! "$python" -c "import numpy, torch" 2>/dev/null; then
  echo "$python cannot import torch (install python3-torch): paper fixture not built"
  exit 77
fi
if [ -f "$out/expected.json" ] && cmp -s "$script" "$out/made_by.py"; then
  echo "reusing $out (built by the same $script)"
  exit 0
fi
rm -rf "$out"
OMP_WAIT_POLICY=PASSIVE "$python" "$script" --size paper --out "$out"
cp "$script" "$out/made_by.py"
