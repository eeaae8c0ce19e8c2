#!/usr/bin/env bash
# The unit suites under AddressSanitizer + UndefinedBehaviorSanitizer (GCC, -O0, asserts on):
# builds them in build-sanitize/ and runs them with ctest; any report fails the run. The long
# learning runs (SAC on Pendulum, DADS skill discovery, ES improvement, the evaluation tests on a
# trained DADS learner, ...) are left out here
# with a doctest filter: they run in full in the normal build, and under the sanitizers they
# would take minutes each while exercising the same code as the short cases.
#   scripts/sanitize.sh [ctest arguments]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
scripts/install-deps.sh
jobs=$(nproc)
build_dir=${ROEL_SANITIZE_BUILD_DIR:-build-sanitize}
# -O0: this tree's compile is most of its cost (test_poet: 51 CPU-s at -O0, 104 at -O1) while
# its suites run in seconds either way, and the sanitizers see at least as much unoptimized.
flags="-O0 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"
# The bf16 twins of the learning tests ("SAC in bf16 learns Pendulum …", "DADS in bf16 discovers
# distinguishable …") match the same patterns.
exclude="*learns Pendulum*,*discovers distinguishable*,*bars fail for a learner*,*fixed unit variance discovers*,*ES improves*,*learns a known linear*,*short run of the generic loop*"
# Three test_eval cases train a PointMass DADS learner (150 steps) first, and test_models'
# check evaluation runs the shipped agents: minutes each under ASan.
exclude+=",*lockstep rollouts*,*explains a demonstration*,*own episodes better*,*committed check evaluation*"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DROEL_TEST_EXCLUDE="$exclude" \
  -DROEL_BUILD_TESTS=ON -DROEL_BUILD_EXAMPLES=OFF -DROEL_BUILD_BENCH=OFF >/dev/null
# Only the unit suites (ctest -L unit below); nothing else needs the sanitizer build.
# ROEL_SANITIZE_SUITES="io checkpoints ..." restricts them (default: every tests/test_*.cpp).
suites=()
for source in tests/test_*.cpp; do
  name=${source#tests/test_}
  suites+=("${name%.cpp}")
done
[[ -n "${ROEL_SANITIZE_SUITES:-}" ]] && read -r -a suites <<<"$ROEL_SANITIZE_SUITES"
# One target for all suites (roel_unit_tests) compiles them in parallel; a list of --target
# names would be built one after another.
if [[ -n "${ROEL_SANITIZE_SUITES:-}" ]]; then
  for suite in "${suites[@]}"; do cmake --build "$build_dir" -j "$jobs" --target "roel_test_$suite"; done
else
  cmake --build "$build_dir" -j "$jobs" --target roel_unit_tests
fi
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS="suppressions=$here/tests/sanitizers/lsan.supp:print_suppressions=0"
cd "$build_dir"
regex="^($(IFS='|'; echo "${suites[*]}"))\$"
# Every suite asked for must be a test ctest knows: a suite that failed to register would
# otherwise just not run.
known=$(ctest -N -L unit -R "$regex" | grep -c '^ *Test *#' || true)
if ((known != ${#suites[@]})); then
  echo "sanitize.sh: ctest knows $known of the ${#suites[@]} suites ${suites[*]}" >&2
  exit 1
fi
ctest --output-on-failure -j "$jobs" -L unit -R "$regex" "$@"
