#!/usr/bin/env bash
# #19 item 3: planning with the skill dynamics (`roel plan`, DADS §6 MPC over skills) against
# the best single skill held for the whole episode, for the shipped DADS and ROEL agents
# (models/) on gym's normal terrain, the paper's out-of-sample terrain and gym's hardcore
# terrain, 10 episodes each; once with the planner's defaults (the reference eval_mppi's: 1 skill
# ahead, held 10 steps: <agent>_<terrain>/) and once looking 5 times as far (2 skills ahead, each
# held 25 steps: <agent>_<terrain>_horizons_2x25/), so that how far the plans look is told apart
# from what the model predicts. Usage: scripts/plan-runs.sh ROEL_BINARY OUT_DIR [threads]
# (docs/data/using_skills/plan/ is its output with the binary of the commit its README names).
set -euo pipefail
roel=${1:?usage: plan-runs.sh ROEL_BINARY OUT_DIR [threads]}
out=${2:?usage: plan-runs.sh ROEL_BINARY OUT_DIR [threads]}
threads=${3:-0}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
for agent in dads roel; do
  for terrain in normal out_of_sample hardcore; do
    for horizons in defaults 2x25; do
      dir="$out/${agent}_${terrain}" options=()
      if [[ $horizons == 2x25 ]]; then
        dir+=_horizons_2x25 options=(--planner.planning_horizon 2 --planner.primitive_horizon 25)
      fi
      [[ -s "$dir/plan.json" ]] && continue  # resumable: a finished case is kept
      "$roel" plan --run-dir "models/$agent" --encoding "$terrain" --episodes 10 --threads "$threads" \
        "${options[@]}" --out "$dir"
    done
  done
done
