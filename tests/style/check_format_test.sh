#!/bin/sh
# scripts/check_format.sh on the fixtures beside this file: it must pass the
# good one and fail the misformatted one and the one with comma-operator
# statements, naming each finding; and fail a misformatted .cc file (the path
# the whole-tree check takes). Run from the repository root; 77 (skip) without
# clang-format-14.
set -u
command -v clang-format-14 >/dev/null 2>&1 || exit 77
check="sh scripts/check_format.sh"
fail() { echo "FAIL: $*"; exit 1; }

out=$($check tests/style/good.cc.txt) || fail "good.cc.txt rejected: $out"
[ -z "$out" ] || fail "good.cc.txt: unexpected output: $out"

out=$($check tests/style/misformatted.cc.txt) && fail "misformatted.cc.txt passed"
[ "$out" = "tests/style/misformatted.cc.txt: not as clang-format-14 formats it" ] \
  || fail "misformatted.cc.txt: $out"

out=$($check tests/style/comma_statement.cc.txt) && fail "comma_statement.cc.txt passed"
expected=""
for line in 3 4 5 6; do
  expected="${expected}tests/style/comma_statement.cc.txt:$line: comma-operator statement: write it as two statements
"
done
expected=${expected%?}  # without the last newline
[ "$out" = "$expected" ] || fail "comma_statement.cc.txt: $out"

# A .cc file goes through the batch clang-format call (with .clang-format beside it).
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cp .clang-format "$dir/"
cp tests/style/misformatted.cc.txt "$dir/bad.cc"
cp tests/style/good.cc.txt "$dir/good.cc"
out=$($check "$dir/good.cc" "$dir/bad.cc") && fail "bad.cc passed"
[ "$out" = "$dir/bad.cc: not as clang-format-14 formats it (clang-format-14 -i $dir/bad.cc)" ] \
  || fail "bad.cc: $out"
echo "check_format: fixtures OK"
