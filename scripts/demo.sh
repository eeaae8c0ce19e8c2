#!/usr/bin/env bash
# The main job: installs missing packages, builds the `roel` command, and runs a short ROEL run
# on BipedalWalker with the default (paper) configuration — POET with DADS agents (20 skills,
# (512, 512) networks), PATA-EC novelty, minimal criterion [0.05, 100] — shortened to 4
# iterations of 3 training steps per pair so that it finishes in a few minutes. Reproduction is
# attempted at iteration 3; after so little training the children usually fail the paper's
# minimal criterion (intrinsic reward ≥ 0.05), which metrics.jsonl records with their scores.
# Extra arguments go to `roel train` (the paper's full experiment is
# `roel experiment --config configs/paper.toml`, several hours here). Outputs: runs/demo-<time>/{config.json, metrics.jsonl, checkpoints/},
# and its page runs/demo-<time>/report/index.html (`roel report`). It also builds the Python module
# and makes `import roel` work in Debian's python3 (scripts/install-python.sh).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
scripts/install-deps.sh
build_dir=${ROEL_BUILD_DIR:-build-demo}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DROEL_USE_BLAS=ON -DROEL_BUILD_TESTS=OFF \
  -DROEL_BUILD_EXAMPLES=ON -DROEL_BUILD_BENCH=OFF -DROEL_BUILD_PYTHON=ON >/dev/null
cmake --build "$build_dir" -j "$(nproc)" --target roel_command roel_python
scripts/install-python.sh "$build_dir"  # `import roel` in Debian's python3 (README)
run_dir="runs/demo-$(date +%Y%m%d-%H%M%S)"
"$build_dir"/examples/roel train --poet.iterations 4 --poet.training_steps_per_iteration 3 --run-dir "$run_dir" "$@"
"$build_dir"/examples/roel report --run-dir "$run_dir"   # the run as a page: open $run_dir/report/index.html
# What the paper-scale run found, without training: skill 10 of the ROEL agent shipped in
# models/roel (it stays up for 400 steps on gym's normal terrain and shuffles 2.4 m forward,
# the furthest of the skills that do not fall: models/README.md).
"$build_dir"/examples/roel render --run-dir models/roel --skill 10 --encoding normal --steps 400 \
  --out "$run_dir/shipped_roel_skill.png"
echo "demo: the run's page: $run_dir/report/index.html; a shipped ROEL skill: $run_dir/shipped_roel_skill.png"
