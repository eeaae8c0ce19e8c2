#!/usr/bin/env bash
# #19 items 1–2: SAC from scratch against SAC fine-tuning DADS' and ROEL's shipped skills, on
# gym's normal terrain, the paper's out-of-sample terrain and gym's hardcore terrain, seeds 0–2:
# 27 runs of `roel sac`. Scratch runs take 500k environment steps (2M on hardcore, SB3 zoo's and
# the issue's budgets), fine-tuning runs 300k. The skills are the ones `roel select --task
# extrinsic --episodes 10` chose on each terrain (DADS 8 / 19 / 8, ROEL 10 / 10 / 10 on normal /
# out_of_sample / hardcore; docs/data/using_skills/README.md).
#
# Usage: scripts/sac-comparison.sh ROEL_BINARY RUNS_DIR
# A lane: start it once per core. Each lane takes the first case no lane holds and none finished
# (evaluation.json present, here or in docs/), resuming started ones (--resume; checkpoints at every learning-curve
# point) before it starts a new one, and runs it with one thread; `flock` on RUNS_DIR/<name>.lock,
# held by the run itself, keeps two lanes off one run, and goes with the process, so a lane that
# dies leaves nothing to clean up. Cases go normal and out-of-sample terrain first (seeds 0–2, each
# scratch, ft_dads, ft_roel), then hardcore: fine-tuning, then scratch seeds 0–2 (2M steps
# each): the comparisons that are cheap to complete come first. A run's small outputs
# (evaluation.json, curve.csv, metrics.jsonl, config.json and its log) go to
# docs/data/using_skills/sac/<name>/ when it finishes, and scripts/using-skills-report.py redraws
# docs/results.md's tables, to be committed: the replay buffer in its checkpoints is too big for the repo,
# so an unfinished run cannot move to another machine.
# ROEL_SAC_COMPARISON_SMOKE=1: every case on tiny settings (a check of this script; outputs
# are not copied into docs/).
set -euo pipefail
roel=${1:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR}
runs=${2:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
declare -A dads_skill=([normal]=8 [out_of_sample]=19 [hardcore]=8)
declare -A roel_skill=([normal]=10 [out_of_sample]=10 [hardcore]=10)
cases=()
for terrain in normal out_of_sample; do
  for seed in 0 1 2; do
    for kind in scratch ft_dads ft_roel; do cases+=("$kind $terrain $seed"); done
  done
done
# Hardcore: the six fine-tuning runs (≈ 2.5 h each) before the three 2M-step scratch runs
# (≈ 6.7 h each): a fine-tuning run fits in one sitting, so a machine that does not outlive the
# sitting loses little; a scratch run spans sittings whatever the order.
for seed in 0 1 2; do for kind in ft_dads ft_roel; do cases+=("$kind hardcore $seed"); done; done
for seed in 0 1 2; do cases+=("scratch hardcore $seed"); done
mkdir -p "$runs"
smoke=${ROEL_SAC_COMPARISON_SMOKE:-0}
# run_case KIND TERRAIN SEED: one run, start or resume, with the lock held on fd 9.
run_case() {
  local kind=$1 terrain=$2 seed=$3 name="$1_$2_s$3" steps args
  local dir="$runs/$name"
  args=(--run-dir "$dir" --encoding "$terrain" --seed "$seed" --threads 1)
  case $kind in
    scratch) steps=500000; [[ $terrain == hardcore ]] && steps=2000000 ;;
    ft_dads) steps=300000; args+=(--from-run "$here/models/dads" --skill "${dads_skill[$terrain]}") ;;
    ft_roel) steps=300000; args+=(--from-run "$here/models/roel" --skill "${roel_skill[$terrain]}") ;;
  esac
  if [[ $smoke == 1 ]]; then
    steps=128
    args+=(--eval-every 64 --eval-episodes 1 --final-episodes 1 --episode-steps 50 --sac.learning_starts 64)
  fi
  args+=(--steps "$steps")
  # Called under `||`, where errexit does not reach: a failed run stops the lane by hand.
  [[ -f "$dir/config.json" ]] && args=(--run-dir "$dir" --threads 1 --resume)
  "$roel" sac "${args[@]}" >> "$runs/$name.log" 2>&1 ||
    { echo "sac-comparison: $name failed (exit $?; $runs/$name.log)" >&2; exit 1; }
  [[ $smoke == 1 ]] && { echo "sac-comparison: $name done (smoke)"; return; }
  local out="$here/docs/data/using_skills/sac/$name"
  mkdir -p "$out" && cp "$dir/evaluation.json" "$dir/curve.csv" "$dir/metrics.jsonl" "$dir/config.json" \
    "$runs/$name.log" "$out/" ||
    { echo "sac-comparison: $name: could not copy its outputs to $out" >&2; exit 1; }
  echo "sac-comparison: $name done ($(date -u +%H:%M) UTC) -> $out"
  # The tables and figures of docs/results.md follow at once (committing them is left to people);
  # one lane at a time, since the report rewrites the page. A failed report does not stop the lane.
  flock "$runs/report.lock" /usr/bin/python3 "$here/scripts/using-skills-report.py" ||
    echo "sac-comparison: $name: scripts/using-skills-report.py failed; run it by hand" >&2
}
# finished NAME: its evaluation is in RUNS_DIR, or (outside the smoke check) its outputs are
# already in docs/: a run finished on an earlier machine is not run again on a new one.
finished() {
  [[ -f "$runs/$1/evaluation.json" ]] ||
    [[ $smoke != 1 && -f "$here/docs/data/using_skills/sac/$1/evaluation.json" ]]
}
# take: the first case of the pass (started: only those with a config.json) that is unfinished
# and whose lock this lane gets; it runs with the lock held. Returns 1 when there is none.
take() {
  local pass=$1 c kind terrain seed name
  for c in "${cases[@]}"; do
    read -r kind terrain seed <<<"$c"
    name="${kind}_${terrain}_s${seed}"
    finished "$name" && continue
    [[ $pass == started && ! -f "$runs/$name/config.json" ]] && continue
    exec 9>"$runs/$name.lock"
    if flock -n 9; then
      # Checked again under the lock: another lane may have finished it since.
      finished "$name" || run_case "$kind" "$terrain" "$seed"
      exec 9>&-
      return 0
    fi
    exec 9>&-
  done
  return 1
}
while take started || take any; do :; done
echo "sac-comparison: no case left for this lane"
