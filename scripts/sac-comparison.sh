#!/usr/bin/env bash
# #19 items 1–2: SAC from scratch against SAC fine-tuning DADS' and ROEL's shipped skills, on
# gym's normal terrain, the paper's out-of-sample terrain and gym's hardcore terrain, seeds 0–2:
# 27 runs of `roel sac`. Scratch runs take 500k environment steps (2M on hardcore, SB3 zoo's and
# the issue's budgets), fine-tuning runs 300k. The skills are the ones `roel select --task
# extrinsic --episodes 10` chose on each terrain (DADS 8 / 19 / 8, ROEL 10 / 10 / 10 on normal /
# out_of_sample / hardcore; docs/data/using_skills/README.md).
#
# Usage: scripts/sac-comparison.sh ROEL_BINARY RUNS_DIR LANE LANES
# runs the cases i with i mod LANES = LANE (two lanes: one process per core), each with one
# thread, in order, skipping finished ones (evaluation.json present) and resuming a started one
# (--resume; checkpoints at every learning-curve point). A run's small outputs
# (evaluation.json, curve.csv, metrics.jsonl, config.json) go to docs/data/using_skills/sac/<name>/
# when it finishes, to be committed: the replay buffer in its checkpoints is too big for the repo,
# so an unfinished run cannot move to another machine.
# ROEL_SAC_COMPARISON_SMOKE=1: every case on tiny settings (a check of this script; outputs
# are not copied into docs/).
set -euo pipefail
roel=${1:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR LANE LANES}
runs=${2:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR LANE LANES}
lane=${3:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR LANE LANES}
lanes=${4:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR LANE LANES}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
declare -A dads_skill=([normal]=8 [out_of_sample]=19 [hardcore]=8)
declare -A roel_skill=([normal]=10 [out_of_sample]=10 [hardcore]=10)
cases=()
for seed in 0 1 2; do
  for terrain in normal out_of_sample hardcore; do
    for kind in scratch ft_dads ft_roel; do cases+=("$kind $terrain $seed"); done
  done
done
mkdir -p "$runs"
for i in "${!cases[@]}"; do
  ((i % lanes == lane)) || continue
  read -r kind terrain seed <<<"${cases[$i]}"
  name="${kind}_${terrain}_s${seed}"
  dir="$runs/$name"
  [[ -f "$dir/evaluation.json" ]] && continue
  args=(--run-dir "$dir" --encoding "$terrain" --seed "$seed" --threads 1)
  case $kind in
    scratch) steps=500000; [[ $terrain == hardcore ]] && steps=2000000 ;;
    ft_dads) steps=300000; args+=(--from-run "$here/models/dads" --skill "${dads_skill[$terrain]}") ;;
    ft_roel) steps=300000; args+=(--from-run "$here/models/roel" --skill "${roel_skill[$terrain]}") ;;
  esac
  smoke=${ROEL_SAC_COMPARISON_SMOKE:-0}
  if [[ $smoke == 1 ]]; then
    steps=128
    args+=(--eval-every 64 --eval-episodes 1 --final-episodes 1 --episode-steps 50 --sac.learning_starts 64)
  fi
  args+=(--steps "$steps")
  if [[ -f "$dir/config.json" ]]; then
    "$roel" sac --run-dir "$dir" --threads 1 --resume >> "$runs/$name.log" 2>&1
  else
    "$roel" sac "${args[@]}" >> "$runs/$name.log" 2>&1
  fi
  [[ $smoke == 1 ]] && { echo "sac-comparison: $name done (smoke)"; continue; }
  out="$here/docs/data/using_skills/sac/$name"
  mkdir -p "$out"
  cp "$dir/evaluation.json" "$dir/curve.csv" "$dir/metrics.jsonl" "$dir/config.json" "$out/"
  echo "sac-comparison: $name done ($(date -u +%H:%M) UTC) -> $out"
done
