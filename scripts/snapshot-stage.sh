#!/usr/bin/env bash
# Saves where an experiment stage that is still training stands into the checkout's working
# tree, untracked (checkpoints are run state and stay out of git), so the run can continue from
# the checkout when the home directory does not survive:
# the stage's run/config.json, metrics.jsonl and its latest checkpoint, and the pipeline's
# pipeline.json (stage wall time and sessions), into docs/data/paper_run/<stage>/resume/.
# The training process is paused (SIGSTOP) while the files are copied, so they are one state.
# Usage: scripts/snapshot-stage.sh RUN_DIR STAGE   (e.g. ~/roel-paper dads_dr)
# Restore: scripts/restore-run.sh RUN_DIR (finals of the finished stages, then this snapshot).
set -euo pipefail
run=${1:?usage: snapshot-stage.sh RUN_DIR STAGE}
stage=${2:?usage: snapshot-stage.sh RUN_DIR STAGE}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
src="$run/$stage/run"
[[ -f "$src/checkpoints/latest" ]] || { echo "snapshot-stage.sh: $src has no checkpoint yet" >&2; exit 2; }
out="$here/docs/data/paper_run/$stage/resume"
pids=$(pgrep -f "roel experiment .*--run-dir $run" || true)
resume() { [[ -n "$pids" ]] && kill -CONT $pids || true; }
trap resume EXIT
[[ -n "$pids" ]] && kill -STOP $pids
sleep 1  # let a write in flight reach the disk (files are written atomically, by rename)
latest=$(cat "$src/checkpoints/latest")
tmp=$(mktemp -d "$here/docs/data/paper_run/.resume.XXXXXX")
mkdir -p "$tmp/run/checkpoints"
cp "$src/config.json" "$src/metrics.jsonl" "$tmp/run/"
cp -r "$src/checkpoints/$latest" "$tmp/run/checkpoints/"
echo "$latest" > "$tmp/run/checkpoints/latest"
cp "$run/pipeline.json" "$tmp/"
resume
trap - EXIT
rm -rf "$out"
mkdir -p "$(dirname "$out")"
mv "$tmp" "$out"
chmod 755 "$out"
echo "snapshot-stage.sh: $stage at $latest -> $out ($(du -sh "$out" | cut -f1))"
