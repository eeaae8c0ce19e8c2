#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, with ASan + UBSan) in build-fuzz/ and runs each for a
# bounded time from its corpus in tests/fuzz/corpus/<target>/. New inputs go to a scratch
# directory, so the checked-in corpus only changes by hand: a crash is saved as
# build-fuzz/crash-<hash>; reproduce it with build-fuzz/tests/fuzz/roel_fuzz_<target> <file>,
# fix, and add the file to the corpus.
#   scripts/fuzz.sh [seconds per target, default 20] [targets..., default all]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
scripts/install-deps.sh
seconds=${1:-20}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(safetensors config checkpoint toml_config)
build_dir=${ROEL_FUZZ_BUILD_DIR:-build-fuzz}
cmake -S . -B "$build_dir" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Fuzz -DCMAKE_CXX_FLAGS_FUZZ="-O1" \
  -DROEL_BUILD_FUZZ=ON -DROEL_BUILD_TESTS=OFF -DROEL_BUILD_EXAMPLES=OFF -DROEL_BUILD_BENCH=OFF >/dev/null
# This tree holds only the fuzz targets: building all of it compiles them in parallel (a list
# of --target names would be built one after another).
if (($# == 0)); then
  cmake --build "$build_dir" -j "$(nproc)"
else
  for t in "${targets[@]}"; do cmake --build "$build_dir" -j "$(nproc)" --target "roel_fuzz_$t"; done
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
status=0
for t in "${targets[@]}"; do
  mkdir -p "$scratch/$t"
  log="$scratch/$t.log"
  if (cd "$build_dir" && "tests/fuzz/roel_fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 \
        -max_len=65536 "$scratch/$t" "$here/tests/fuzz/corpus/$t" >"$log" 2>&1); then
    execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$')
    echo "fuzz $t: ${execs:-?} executions in ${seconds} s, no crash"
  else
    echo "fuzz $t: FAILED"; grep -v '^#' "$log" | tail -40
    status=1
  fi
done
exit $status
