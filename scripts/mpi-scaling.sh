#!/usr/bin/env bash
# Measures one ROEL iteration on 1 and 2 MPI ranks (docs/benchmarks.md, "Across ranks"), and
# checks that both runs are the same run (metrics without timings, checkpoint bytes).
#   scripts/mpi-scaling.sh [build dir] [extra roel_example_train_mpi flags...]
# Default probe: BipedalWalker, the paper's DADS learner, 3 iterations of 2 training steps per
# pair, reproduction at iteration 2 with an open minimal criterion (so 1 → 4 pairs, PATA-EC,
# fine-tuned initial agents all run).
set -euo pipefail
build=${1:-build}
shift || true
exe="$build/examples/mpi/roel_example_train_mpi"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
export OPENBLAS_NUM_THREADS=1
flags=(--iterations 3 --steps 2 --reproduce-every 2 --open-mc --seed 3 "$@")
out=$(mktemp -d)
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for ranks in 1 2; do
  echo "== $ranks rank(s): mpiexec -n $ranks $exe ${flags[*]}"
  mpiexec --allow-run-as-root --oversubscribe -n "$ranks" "$exe" "${flags[@]}" --run-dir "$out/run$ranks" \
    $([[ $ranks == 1 ]] && echo --job-costs) | grep -v '^\['
  echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
done
strip() { python3 -c 'import json,sys
for l in open(sys.argv[1]):
    j=json.loads(l); j.pop("timings_seconds",None); print(json.dumps(j,sort_keys=True))' "$1"; }
if cmp -s <(strip "$out/run1/metrics.jsonl") <(strip "$out/run2/metrics.jsonl") &&
   cmp -s "$out/run1/checkpoints/iteration_000002/agents.safetensors" "$out/run2/checkpoints/iteration_000002/agents.safetensors"; then
  echo "1 and 2 ranks: the same run, bit for bit (metrics and checkpoint)"
else
  echo "1 and 2 ranks differ!"; exit 1
fi
rm -rf "$out"
