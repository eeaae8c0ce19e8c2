#!/usr/bin/env bash
# Builds roel and runs the whole test suite: installs missing Debian packages, configures a
# Release build in build/ (with the Python module), builds with every core, makes `import roel`
# work (scripts/install-python.sh), runs ctest and prints its summary. Then the
# reliability passes (docs/reliability.md): the unit suites again under ASan + UBSan
# (scripts/sanitize.sh) and each libFuzzer target for 20 s (scripts/fuzz.sh). Arguments go to
# the first ctest; with arguments the reliability passes are skipped unless ROEL_RELIABILITY=1,
# and ROEL_RELIABILITY=0 skips them always.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
scripts/install-deps.sh
jobs=$(nproc)
build_dir=${ROEL_BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DROEL_BUILD_TESTS=ON \
  -DROEL_BUILD_EXAMPLES=ON -DROEL_BUILD_BENCH=ON -DROEL_BENCH_BLAS_VARIANTS=OFF -DROEL_BUILD_PYTHON=ON >/dev/null
cmake --build "$build_dir" -j "$jobs"
scripts/install-python.sh "$build_dir"  # `import roel` in Debian's python3 (README)
(cd "$build_dir" && ctest --output-on-failure -j "$jobs" "$@")
if [[ "${ROEL_RELIABILITY:-$(($# == 0))}" == 1 ]]; then
  scripts/sanitize.sh
  scripts/fuzz.sh "${ROEL_FUZZ_SECONDS:-20}"
fi
