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
# Every optional component is required here (ROEL_REQUIRE): a machine without one fails the
# configure instead of building fewer tests.
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DROEL_BUILD_TESTS=ON \
  -DROEL_BUILD_EXAMPLES=ON -DROEL_BUILD_BENCH=ON -DROEL_BENCH_BLAS_VARIANTS=OFF -DROEL_BUILD_PYTHON=ON \
  "-DROEL_REQUIRE=cairo;mpi;blas;dnnl;python;ffmpeg" >/dev/null
cmake --build "$build_dir" -j "$jobs"
scripts/install-python.sh "$build_dir"  # `import roel` in Debian's python3 (README)
# The tests this checkout defines, counted from its sources: a suite per tests/test_*.cpp and
# the named programs below. ctest must know every one of them before anything runs.
expected=(command_end_to_end consumer_project kill_resume python
          mpi_matches_serial mpi_matches_serial_coordinator_only mpi_worker_death command_mpi
          compiles_user_poet compile_fail_environment_step compile_fail_learner_score
          compile_fail_encoding_distance format layout report_statistics)
for source in tests/test_*.cpp; do
  name=${source#tests/test_}
  expected+=("${name%.cpp}")
done
known=$(cd "$build_dir" && ctest -N | sed -n 's/^ *Test *#[0-9]*: //p')
for name in "${expected[@]}"; do
  grep -qx "$name" <<<"$known" || { echo "test.sh: ctest does not know the test '$name'" >&2; exit 1; }
done
if (($(wc -l <<<"$known") != ${#expected[@]})); then
  echo "test.sh: ctest knows $(wc -l <<<"$known") tests, this script expects ${#expected[@]}: update the list" >&2
  exit 1
fi
(cd "$build_dir" && ctest --output-on-failure -j "$jobs" "$@")
if [[ "${ROEL_RELIABILITY:-$(($# == 0))}" == 1 ]]; then
  scripts/sanitize.sh
  scripts/fuzz.sh "${ROEL_FUZZ_SECONDS:-20}"
fi
