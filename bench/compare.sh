#!/usr/bin/env bash
# Runs every roel benchmark (the default build: OpenBLAS, oneDNN for bf16; and the Eigen-only
# build, -DROEL_USE_BLAS=OFF) and every PyTorch reference in
# bench/reference/, one thread each, and writes the side-by-side table into docs/benchmarks.md
# (between the "generated" markers; the hand-written text around it is kept).
#
#   bench/compare.sh [filter-regex]
#
# OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are unset for this command only, for roel and PyTorch
# alike, so both use the same (AVX-512) OpenBLAS kernel (see docs/benchmarks.md).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
ROEL_DEPS_EXTRA=1 scripts/install-deps.sh
filter=${1:-.}
build=${ROEL_BENCH_BUILD_DIR:-build-bench}
jobs=${ROEL_BENCH_JOBS:-$(nproc)}
# The default build (what a project linking roel::roel gets) and the Eigen-only one; their
# results are <program>_blas.json and <program>.json for compare.py.
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DROEL_BUILD_TESTS=OFF -DROEL_BUILD_EXAMPLES=OFF \
  -DROEL_BUILD_BENCH=ON -DROEL_BENCH_BLAS_VARIANTS=OFF "-DROEL_REQUIRE=blas;dnnl" >/dev/null
cmake -S . -B "$build-eigen" -DCMAKE_BUILD_TYPE=Release -DROEL_BUILD_TESTS=OFF -DROEL_BUILD_EXAMPLES=OFF \
  -DROEL_BUILD_BENCH=ON -DROEL_BENCH_BLAS_VARIANTS=OFF -DROEL_USE_BLAS=OFF "-DROEL_REQUIRE=dnnl" >/dev/null
targets=()
for src in bench/bench_*.cpp; do
  area=$(basename "$src" .cpp); area=${area#bench_}
  [[ "roel_bench_$area" =~ $filter ]] && targets+=("roel_bench_$area")
done
cmake --build "$build" -j "$jobs" --target "${targets[@]}" >/dev/null
cmake --build "$build-eigen" -j "$jobs" --target "${targets[@]}" >/dev/null
out=$(mktemp -d)
run() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 "$@"; }
for target in "${targets[@]}"; do
  for variant in blas eigen; do
    if [[ $variant == blas ]]; then exe="$build/bench/$target"; name="${target}_blas"
    else exe="$build-eigen/bench/$target"; name=$target; fi
    echo "compare: $name" >&2
    run "$exe" --benchmark_format=json --benchmark_out="$out/$name.json" \
      --benchmark_out_format=json --benchmark_min_time="${ROEL_BENCH_MIN_TIME:-0.5}" >/dev/null
  done
done
# The statistic of both sides: CPU time per iteration (default; on a shared machine wall time
# counts other jobs' time) or wall time (ROEL_BENCH_CLOCK=real, for a quiet machine).
clock=${ROEL_BENCH_CLOCK:-cpu}
cpu_flag=()
[[ $clock == cpu ]] && cpu_flag=(--cpu)
for ref in bench/reference/*.py; do
  area=$(basename "$ref" .py)
  [[ "$area" == timing ]] && continue
  [[ "roel_bench_$area" =~ $filter ]] || continue
  echo "compare: PyTorch $area" >&2
  run /usr/bin/python3 "$ref" "${cpu_flag[@]}" >"$out/torch_$area.json"
done
/usr/bin/python3 bench/compare.py "$out" docs/benchmarks.md "bench/compare.sh${1:+ $1}" "$clock"
echo "compare: wrote docs/benchmarks.md (raw results in $out)" >&2
