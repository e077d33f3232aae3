#!/bin/sh
# check_format.sh [FILE...]: the house format of the C++ sources (issue 18):
# every file as clang-format-14 writes it with the repository's .clang-format
# (100 columns), and no comma-operator statements (`a = x, b = y;`: two
# statements that read as one; write them as two). Without arguments it checks
# every .cc/.h under src/, renderer/, tests/ and fuzz/; run it from the
# repository root. Prints one line per finding and exits 1 when there is any,
# 0 otherwise (77, a skip for ctest: clang-format-14 missing). The ctest
# style/format_check runs it; style/format_check_fixtures proves that it fails
# on bad files and passes good ones (tests/style).
# To fix the format of a file: clang-format-14 -i FILE.
set -u
command -v clang-format-14 >/dev/null 2>&1 || { echo "check_format: clang-format-14 not installed" >&2; exit 77; }
if [ $# -eq 0 ]; then
  if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    set -- $(git ls-files 'src/*.cc' 'src/*.h' 'renderer/*.cc' 'renderer/*.h' \
                          'tests/*.cc' 'tests/*.h' 'fuzz/*.cc' 'fuzz/*.h')
  else
    set -- $(find src renderer tests fuzz -name '*.cc' -o -name '*.h' | sort)
  fi
fi
bad=0
# clang-format-14 once over all the .cc/.h files (one error line per misformatted
# place: FILE:LINE:COL: error: ...); other files (the test's fixtures) one at a time
# as C++.
cxx=""
for f in "$@"; do
  case "$f" in
    *.cc|*.h) cxx="$cxx $f" ;;
    *) clang-format-14 --style=file --dry-run --Werror --assume-filename="$f.cc" < "$f" \
         >/dev/null 2>&1 || { echo "$f: not as clang-format-14 formats it"; bad=1; } ;;
  esac
done
if [ -n "$cxx" ]; then
  misformatted=$(clang-format-14 --style=file --dry-run --Werror $cxx 2>&1 \
                 | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error:.*/\1/p' | sort -u)
  for f in $misformatted; do
    echo "$f: not as clang-format-14 formats it (clang-format-14 -i $f)"
    bad=1
  done
fi
# A statement, alone or after if/else/for/while (...), made of two assignments
# (=, +=, ...) or increments joined by a comma. Not a declaration (it starts
# with a type; its continuation lines follow a line ending in ',' or '(') and
# not a for header's increment (inside the parentheses), nor text in a string.
awk '
  BEGIN {
    id = "[A-Za-z_][]A-Za-z0-9_.>[-]*"
    step = "(" id " [-+*/]?= [^;{}]*|[+][+]" id "|" id "[+][+])"
    comma = "^[[:space:]]*((if|else|for|while) ?[(].*[)] |(case [^:]*|default): )?" step ", *" id "( [-+*/]?= |[+][+])"
    voids = "^[[:space:]]*[(]void[)][^;]*, *[(]void[)]"
  }
  FNR == 1 { prev = "" }
  { code = $0; gsub(/"([^"\\]|\\.)*"/, "\"\"", code) }  # string literals emptied
  ((code ~ comma || code ~ voids) && prev !~ /[,(][[:space:]]*$/) {
    print FILENAME ":" FNR ": comma-operator statement: write it as two statements"
    found = 1
  }
  /[^[:space:]]/ { prev = $0 }
  END { exit found }' "$@" || bad=1
exit $bad
