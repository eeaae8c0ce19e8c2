#!/usr/bin/env bash
# How much a finished `roel sac` run's final return owes to the moment it stopped: from the
# checkpoint at the start of the run's last learning-curve chunk, replays the chunk one training
# step (the run's train_freq environment steps and gradient_steps SAC updates) longer each time,
# and after each evaluates the policy as the run does: its chunk evaluation (--eval-episodes),
# then its final one (--final-episodes). A resumed run equals an uninterrupted one bit for bit,
# so the last line equals the run's own ending.
#
# Usage: scripts/sac-last-chunk.sh ROEL_BINARY RUN_DIR OUT.tsv
# RUN_DIR must still hold its checkpoints (they stay on the machine that ran it: the replay buffer
# is too big for the repo). It is only read: each replay works in a copy under a temporary
# directory, removed at the end.
# Writes OUT.tsv: training steps after the checkpoint, environment steps, the chunk evaluation's
# mean and SD, the final evaluation's mean and SD, its episodes and how many of them
# reached 300.
set -euo pipefail
roel=${1:?usage: sac-last-chunk.sh ROEL_BINARY RUN_DIR OUT.tsv}
run=${2:?usage: sac-last-chunk.sh ROEL_BINARY RUN_DIR OUT.tsv}
out=${3:?usage: sac-last-chunk.sh ROEL_BINARY RUN_DIR OUT.tsv}
[[ -f $run/evaluation.json ]] || { echo "sac-last-chunk: $run: not a finished roel sac run (no evaluation.json)" >&2; exit 2; }
mapfile -t checkpoints < <(find "$run/checkpoints" -mindepth 1 -maxdepth 1 -type d -name 'iteration_*' | sort)
(( ${#checkpoints[@]} >= 2 )) ||
  { echo "sac-last-chunk: $run/checkpoints: needs the last chunk's start and end checkpoints, found ${#checkpoints[@]}" >&2; exit 2; }
start=$(basename "${checkpoints[-2]}") end=$(basename "${checkpoints[-1]}")
from=$((10#${start#iteration_})) to=$((10#${end#iteration_}))
per_step=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["sac"]["train_freq"])' "$run/config.json")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rows="steps_after_checkpoint\tenvironment_steps\teval_mean\teval_sd\tfinal_mean\tfinal_sd\tfinal_episodes\tfinal_episodes_at_or_above_300\n"
# Each replay starts again from the chunk's start rather than from the previous replay's end: a
# chunk draws its stream when it starts, so only that reproduces the run's own steps.
for ((k = 1; k <= to - from; ++k)); do
  copy="$work/k$k"
  mkdir "$copy"
  cp "$run/config.json" "$run/metrics.jsonl" "$copy/"
  mkdir "$copy/checkpoints" && cp -r "$run/checkpoints/$start" "$copy/checkpoints/"
  echo "$start" > "$copy/checkpoints/latest"
  "$roel" sac --run-dir "$copy" --threads 1 --resume --steps $(((from + k) * per_step)) > "$copy.log" 2>&1 ||
    { echo "sac-last-chunk: the replay of $k steps failed:" >&2; tail -n 3 "$copy.log" >&2; exit 1; }
  rows+=$(python3 - "$copy" "$k" <<'EOF'
import json, sys
copy, k = sys.argv[1], sys.argv[2]
last = [json.loads(l) for l in open(copy + "/metrics.jsonl")][-1]
final = json.load(open(copy + "/evaluation.json"))["final"]
e = last["evaluation"]
print(f"{k}\t{last['environment_steps']}\t{e['mean_return']:.3f}\t{e['sd_return']:.3f}\t"
      f"{final['mean_return']:.3f}\t{final['sd_return']:.3f}\t{final['episodes']}\t"
      f"{sum(r >= 300 for r in final['returns'])}")
EOF
)"\n"
  rm -rf "$copy"
  echo "sac-last-chunk: $k of $((to - from)) done"
done
mkdir -p "$(dirname "$out")"
printf "%b" "$rows" > "$out.tmp" && mv "$out.tmp" "$out"
echo "sac-last-chunk: wrote $out"
