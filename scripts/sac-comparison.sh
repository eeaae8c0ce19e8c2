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
# (its evaluation.json present, here or in docs/), resuming started ones (--resume; checkpoints at
# every learning-curve point) before it starts a new one, and runs it with one thread; `flock` on
# RUNS_DIR/<name>.lock, held by the run itself, keeps two lanes off one run, and goes with the
# process, so a lane that dies leaves nothing to clean up. Cases go normal and out-of-sample
# terrain first (seeds 0–2, each scratch, ft_dads, ft_roel), then hardcore (fine-tuning, and
# scratch seeds 0–2 of 2M steps each, in the order below): the comparisons that are cheap to
# complete come first. A run's small outputs (evaluation.json, curve.csv, metrics.jsonl,
# config.json and its log) go to docs/data/using_skills/sac/<name>/ when it finishes, and
# scripts/using-skills-report.py redraws docs/results.md's tables, to be committed: the replay
# buffer in its checkpoints is too big for the repo, so an unfinished run cannot move to another
# machine.
#
# A 2M-step run spans sittings, and machines, which do not always outlive them. So it runs in two
# stages: first to 299,520 steps (30 learning-curve points, the last within the fine-tuning runs'
# 300k: all the comparison reads of it), its outputs then going to <name>/first_300k/, and later
# (the order below) on to 2M (`--resume --steps 2000000`; a run continued from a learning-curve
# point equals an uninterrupted one, bit for bit). The stages are one run: a machine that starts
# the second without the first's run directory runs it from step 0. A metrics.jsonl over 2 MB (a
# 2M-step run's is ≈ 7.5 MB) goes to docs/ as metrics.jsonl.xz.
# ROEL_SAC_COMPARISON_SMOKE=1: every case on tiny settings (a check of this script; outputs
# are not copied into docs/).
set -euo pipefail
roel=${1:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR}
runs=${2:?usage: sac-comparison.sh ROEL_BINARY RUNS_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
declare -A dads_skill=([normal]=8 [out_of_sample]=19 [hardcore]=8)
declare -A roel_skill=([normal]=10 [out_of_sample]=10 [hardcore]=10)
smoke=${ROEL_SAC_COMPARISON_SMOKE:-0}
# A case: KIND TERRAIN SEED STAGE; STAGE "first_300k" is a 2M-step run's first stage, "all" the
# whole run.
cases=()
for terrain in normal out_of_sample; do
  for seed in 0 1 2; do
    for kind in scratch ft_dads ft_roel; do cases+=("$kind $terrain $seed all"); done
  done
done
# Hardcore, the shortest first, so that a sitting finishes what it starts and a machine that does
# not outlive it loses little: the scratch runs' first stages (≈ 1 h each), the six fine-tuning
# runs (≈ 2–2.5 h each; with the first stages they complete the comparison), then the second
# stages (≈ 5.7 h each, spanning sittings whatever the order).
for seed in 0 1 2; do cases+=("scratch hardcore $seed first_300k"); done
for seed in 0 1 2; do for kind in ft_dads ft_roel; do cases+=("$kind hardcore $seed all"); done; done
for seed in 0 1 2; do cases+=("scratch hardcore $seed all"); done
first_stage_steps=299520  # 30 learning-curve points of 9984 steps
[[ $smoke == 1 ]] && first_stage_steps=64  # one point of 64
mkdir -p "$runs"
# steps KIND TERRAIN STAGE: the environment steps the case runs to.
steps() {
  [[ $3 == first_300k ]] && { echo $first_stage_steps; return; }
  [[ $smoke == 1 ]] && { echo 128; return; }
  case $1 in
    scratch) [[ $2 == hardcore ]] && echo 2000000 || echo 500000 ;;
    *) echo 300000 ;;
  esac
}
# out NAME STAGE: where a finished case's outputs go in docs/.
out() { echo "$here/docs/data/using_skills/sac/$1$([[ $2 == first_300k ]] && echo /first_300k)"; }
# evaluated NAME: the environment steps of the run's evaluation.json in RUNS_DIR (0: none).
evaluated() {
  [[ -f "$runs/$1/evaluation.json" ]] || { echo 0; return; }
  python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["environment_steps"])' "$runs/$1/evaluation.json"
}
# progress NAME: the environment steps of the run's latest checkpoint in RUNS_DIR (0: none).
progress() {
  local latest
  latest=$(cat "$runs/$1/checkpoints/latest" 2>/dev/null || echo iteration_0)
  echo $((10#${latest#iteration_} * 64))
}
# run_case KIND TERRAIN SEED STAGE: one run (or stage), start or resume, with the lock held on fd 9.
run_case() {
  local kind=$1 terrain=$2 seed=$3 stage=$4 name="$1_$2_s$3" args
  local dir="$runs/$name" n
  n=$(steps "$kind" "$terrain" "$stage")
  args=(--run-dir "$dir" --encoding "$terrain" --seed "$seed" --threads 1)
  case $kind in
    ft_dads) args+=(--from-run "$here/models/dads" --skill "${dads_skill[$terrain]}") ;;
    ft_roel) args+=(--from-run "$here/models/roel" --skill "${roel_skill[$terrain]}") ;;
  esac
  if [[ $smoke == 1 ]]; then
    args+=(--eval-every 64 --eval-episodes 1 --final-episodes 1 --episode-steps 50 --sac.learning_starts 64)
  fi
  args+=(--steps "$n")
  # A resumed run is told its length: a first stage's config.json keeps the stage's.
  [[ -f "$dir/config.json" ]] && args=(--run-dir "$dir" --threads 1 --resume --steps "$n")
  # Called under `||`, where errexit does not reach: a failed run stops the lane by hand.
  "$roel" sac "${args[@]}" >> "$runs/$name.log" 2>&1 ||
    { echo "sac-comparison: $name failed (exit $?; $runs/$name.log)" >&2; exit 1; }
  local what=$name
  [[ $stage == first_300k ]] && what="$name first_300k"
  [[ $smoke == 1 ]] && { echo "sac-comparison: $what done (smoke)"; return; }
  local to metrics=metrics.jsonl
  to=$(out "$name" "$stage")
  mkdir -p "$to" && cp "$dir/evaluation.json" "$dir/curve.csv" "$dir/config.json" "$runs/$name.log" "$to/" ||
    { echo "sac-comparison: $name: could not copy its outputs to $to" >&2; exit 1; }
  if (($(stat -c %s "$dir/metrics.jsonl") > 2000000)); then
    metrics=metrics.jsonl.xz
    xz -9 -c "$dir/metrics.jsonl" > "$to/$metrics.tmp" && mv "$to/$metrics.tmp" "$to/$metrics"
  else
    cp "$dir/metrics.jsonl" "$to/$metrics"
  fi || { echo "sac-comparison: $name: could not copy its $metrics to $to" >&2; exit 1; }
  echo "sac-comparison: $what done ($(date -u +%H:%M) UTC) -> $to"
  # The tables and figures of docs/results.md follow at once (committing them is left to people);
  # one lane at a time, since the report rewrites the page. A failed report does not stop the lane.
  flock "$runs/report.lock" /usr/bin/python3 "$here/scripts/using-skills-report.py" ||
    echo "sac-comparison: $name: scripts/using-skills-report.py failed; run it by hand" >&2
}
# finished KIND TERRAIN SEED STAGE: the run's evaluation in RUNS_DIR is at the case's steps or
# beyond, or (outside the smoke check) its outputs are already in docs/: a run finished on an
# earlier machine is not run again on a new one.
# A first stage that its run went past (it could only be rerun from step 0) counts as finished:
# the comparison reads the whole run when it ends.
finished() {
  local name="$1_$2_s$3"
  (($(evaluated "$name") >= $(steps "$1" "$2" "$4"))) ||
    [[ $smoke != 1 && -f "$(out "$name" "$4")/evaluation.json" ]] ||
    { [[ $4 == first_300k ]] && (($(progress "$name") > first_stage_steps)); }
}
# staged KIND TERRAIN SEED: the case list runs this run in two stages (it has a first_300k case).
staged() {
  local c
  for c in "${cases[@]}"; do [[ $c == "$1 $2 $3 first_300k" ]] && return 0; done
  return 1
}
# started KIND TERRAIN SEED STAGE: the run has begun this case: it has a config.json, and for a
# second stage a checkpoint past the first (a run waiting at its first stage's end has not).
started() {
  [[ -f "$runs/$1_$2_s$3/config.json" ]] || return 1
  [[ $4 == all ]] && staged "$1" "$2" "$3" || return 0
  (($(progress "$1_$2_s$3") > first_stage_steps))
}
# take: the first case of the pass (started: only those started()) that is unfinished
# and whose lock this lane gets; it runs with the lock held. Returns 1 when there is none.
take() {
  local pass=$1 c kind terrain seed stage name
  for c in "${cases[@]}"; do
    read -r kind terrain seed stage <<<"$c"
    name="${kind}_${terrain}_s${seed}"
    finished "$kind" "$terrain" "$seed" "$stage" && continue
    [[ $pass == started ]] && ! started "$kind" "$terrain" "$seed" "$stage" && continue
    exec 9>"$runs/$name.lock"
    if flock -n 9; then
      # Checked again under the lock: another lane may have finished it since.
      finished "$kind" "$terrain" "$seed" "$stage" || run_case "$kind" "$terrain" "$seed" "$stage"
      exec 9>&-
      return 0
    fi
    exec 9>&-
  done
  return 1
}
while take started || take any; do :; done
echo "sac-comparison: no case left for this lane"
