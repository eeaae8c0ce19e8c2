#!/usr/bin/env bash
# Ships the skills a `roel experiment` found: copies each finished training stage's final agent
# (roel, dads, dads_dr: evaluation weights, config, stage record) from EXPERIMENT_DIR into
# models/<stage>/, makes the small check evaluation of every shipped agent with the build
# scripts/test.sh uses (models/check/summary.json, which tests/test_models.cpp recomputes), and
# writes models/SHA256SUMS (`cd models && sha256sum -c SHA256SUMS` checks them by hand).
#   scripts/ship-models.sh ~/roel-paper
# Stages that have not finished are left out (and any earlier copy of them kept).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
exp=${1:?usage: scripts/ship-models.sh EXPERIMENT_DIR}
exp=$(cd "$exp" && pwd)
cd "$here"
build_dir=${ROEL_BUILD_DIR:-build}
roel="$build_dir/examples/roel"
if [[ ! -x "$roel" ]]; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DROEL_BUILD_TESTS=ON -DROEL_BUILD_EXAMPLES=ON >/dev/null
  cmake --build "$build_dir" -j "$(nproc)" --target roel_command
fi

# The check: 2 episodes of at most 400 steps per skill on the paper's two terrains, 5 skills'
# dynamics error — small enough for the test suite (seconds per agent), long enough that the
# skills that walk have left the start.
check_args=(--episodes 2 --max-steps 400 --dynamics-skills 5 --seed 0)

models=${ROEL_MODELS_DIR:-models}  # another directory: for trying this script out
mkdir -p "$models"
shipped=()
for stage in roel dads dads_dr; do
  src="$exp/$stage/final"
  if [[ ! -f "$src/evaluation.safetensors" ]]; then
    echo "ship-models: $stage has no final agent yet ($src); left out"
    continue
  fi
  rm -rf "$models/$stage.tmp"
  mkdir -p "$models/$stage.tmp"
  cp "$src/evaluation.safetensors" "$src/config.json" "$src/stage.json" "$models/$stage.tmp/"
  if [[ -f "$src/visited.json" ]]; then cp "$src/visited.json" "$models/$stage.tmp/"; fi
  rm -rf "$models/$stage"
  mv "$models/$stage.tmp" "$models/$stage"
done
for stage in roel dads dads_dr; do
  if [[ -f "$models/$stage/evaluation.safetensors" ]]; then shipped+=(--run-dir "$models/$stage"); fi
done
((${#shipped[@]} > 0)) || { echo "ship-models: no finished stage in $exp" >&2; exit 2; }

# models/SHA256SUMS of every shipped file. Written before the check too: the command verifies a
# models/ entry against it before loading, and the copies above may have replaced files.
write_sums() {
  (cd "$models" && find . -type f ! -name SHA256SUMS ! -name README.md ! -name '*.tmp' | sed 's|^\./||' | sort |
    xargs sha256sum) > "$models/SHA256SUMS.tmp"
  mv "$models/SHA256SUMS.tmp" "$models/SHA256SUMS"
}
write_sums
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$roel" eval "${shipped[@]}" "${check_args[@]}" --threads 2 --out "$tmp/check" >/dev/null
mkdir -p "$models/check"
cp "$tmp/check/summary.json" "$models/check/summary.json.tmp"
mv "$models/check/summary.json.tmp" "$models/check/summary.json"
write_sums
du -sh "$models"
echo "ship-models: shipped ${shipped[*]}; check: $models/check/summary.json; sums: $models/SHA256SUMS"
