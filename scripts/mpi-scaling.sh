#!/usr/bin/env bash
# Measures one ROEL iteration across MPI ranks and lanes (docs/benchmarks.md, "Across ranks"),
# and checks that every layout gives the same run (metrics without timings, checkpoint bytes).
#   scripts/mpi-scaling.sh [build dir] [layouts, default "1x1 1x2 2x1"] [extra roel train flags...]
# A layout RxK is R ranks with K lanes each (`roel train --executor mpi --lanes-per-rank K`).
# Default probe: BipedalWalker, the paper's DADS learner, 3 iterations of 2 training steps per
# pair, reproduction at iteration 2 with an open minimal criterion (so 1 → 4 pairs, PATA-EC,
# fine-tuned initial agents all run).
set -euo pipefail
build=${1:-build}
layouts=${2:-1x1 1x2 2x1}
shift 2 || shift $# || true
exe="$build/examples/roel"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
export OPENBLAS_NUM_THREADS=1
flags=(--poet.iterations 3 --poet.training_steps_per_iteration 2 --poet.reproduce_every 2
       --poet.reproduction_threshold -1e9 --poet.mc_lower -1e9 --poet.mc_upper 1e9 --seed 3 "$@")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
first=
for layout in $layouts; do
  ranks=${layout%x*} lanes=${layout#*x}
  echo "== $layout: mpiexec --bind-to none -n $ranks $exe train --executor mpi --lanes-per-rank $lanes ${flags[*]}"
  mpiexec --allow-run-as-root --oversubscribe --bind-to none -n "$ranks" "$exe" train --executor mpi --lanes-per-rank "$lanes" \
    "${flags[@]}" --run-dir "$out/$layout" >"$out/$layout.log"
  python3 - "$out/$layout/metrics.jsonl" <<'PY'
import json, sys
for line in open(sys.argv[1]):
    j = json.loads(line); t = j["timings_seconds"]
    print(f"  iteration {j['iteration']}: {len(j['pairs'])} pairs, reproduce {t['reproduce']:.2f} s + "
          f"optimize {t['optimize']:.2f} s + transfer {t['transfer']:.2f} s")
PY
  grep '^MPI:' "$out/$layout.log" | sed 's/^/  /'
  echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
  first=${first:-$layout}
done
strip() { python3 -c 'import json,sys
for l in open(sys.argv[1]):
    j=json.loads(l); j.pop("timings_seconds",None); print(json.dumps(j,sort_keys=True))' "$1"; }
for layout in $layouts; do
  if ! cmp -s <(strip "$out/$first/metrics.jsonl") <(strip "$out/$layout/metrics.jsonl") ||
     ! cmp -s "$out/$first/checkpoints/iteration_000002/agents.safetensors" \
              "$out/$layout/checkpoints/iteration_000002/agents.safetensors"; then
    echo "$first and $layout differ!"; exit 1
  fi
done
echo "layouts $layouts: the same run, bit for bit (metrics and checkpoint)"
