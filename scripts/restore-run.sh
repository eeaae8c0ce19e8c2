#!/usr/bin/env bash
# Lays out an experiment run directory from the repository alone: the final outputs of every
# finished stage (docs/data/paper_run/<stage>/final plus models/<stage>/evaluation.safetensors)
# and, for a stage saved while it trained, its snapshot (docs/data/paper_run/<stage>/resume,
# scripts/snapshot-stage.sh). Then `roel experiment --config configs/paper.toml --run-dir RUN_DIR`
# (with the binary of the commit docs/data/paper_run/README.md names) continues the pipeline.
# Refuses to touch a RUN_DIR that already holds a stage it would write.
set -euo pipefail
run=${1:?usage: restore-run.sh RUN_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
data="$here/docs/data/paper_run"
mkdir -p "$run"
for dir in "$data"/*/; do
  stage=$(basename "$dir")
  if [[ -f "$dir/final/stage.json" ]]; then
    [[ -e "$run/$stage/final" ]] && { echo "restore-run.sh: $run/$stage/final exists; not touched" >&2; continue; }
    mkdir -p "$run/$stage"
    cp -r "$dir/final" "$run/$stage/"
    # Training stages' weights live once in git, in models/ (eval, render, summary have none).
    if [[ -f "$here/models/$stage/evaluation.safetensors" ]]; then
      cp "$here/models/$stage/evaluation.safetensors" "$run/$stage/final/"
    fi
    echo "restore-run.sh: $stage (final)"
  elif [[ -d "$dir/resume/run" ]]; then
    [[ -e "$run/$stage/run" ]] && { echo "restore-run.sh: $run/$stage/run exists; not touched" >&2; continue; }
    mkdir -p "$run/$stage"
    cp -r "$dir/resume/run" "$run/$stage/"
    cp "$dir/resume/pipeline.json" "$run/pipeline.json"
    echo "restore-run.sh: $stage (resumes at $(cat "$dir/resume/run/checkpoints/latest"))"
  fi
done
