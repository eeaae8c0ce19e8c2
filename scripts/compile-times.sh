#!/usr/bin/env bash
# A compiler launcher that logs what each compile costs, to find what to cut in the build
# (docs/reliability.md, "CI time"): one line per compile, "user-s sys-s source", appended to
# $ROEL_COMPILE_TIMES (default /tmp/roel-compile-times.log). CMake takes it from the environment,
# so a whole CI run can be profiled unchanged:
#   CMAKE_CXX_COMPILER_LAUNCHER=$PWD/scripts/compile-times.sh bash .ci/run
#   sort -rn /tmp/roel-compile-times.log | head
# The compiler's exit code is passed on; a compile without a .cpp/.cxx source logs "-".
set -uo pipefail
log=${ROEL_COMPILE_TIMES:-/tmp/roel-compile-times.log}
times=$(mktemp)
/usr/bin/time -f "%U %S" -o "$times" "$@"
rc=$?
source=-
for arg in "$@"; do
  [[ "$arg" == *.cpp || "$arg" == *.cxx ]] && source=$arg
done
echo "$(tail -n 1 "$times") $source" >>"$log"
rm -f "$times"
exit "$rc"
