#!/usr/bin/env bash
# The kill -9 test: a small ROEL run (roel_crash_run) is killed with SIGKILL at random moments,
# again and again, and resumed each time; after every kill each checkpoint on disk must verify
# and load and the metrics log must parse; at the end the run must be complete and equal, byte
# for byte, to the same run without interruptions.
#
#   kill_resume.sh CRASH_RUN WORK_DIR [KILLS=25] [SEED, default $ROEL_KILL_SEED or 777]
# The kill moments come from the seed (printed), so a run can be replayed; at least 4 in 5 of
# the kills must land on a live process (a kill after the run ended tests nothing).
set -euo pipefail
crash_run=$1
work=$2
kills=${3:-25}
seed=${4:-${ROEL_KILL_SEED:-777}}
# Enough iterations that the kills all land before the run ends: a life runs up to 6 iterations'
# time, 3 on average, minus its startup; 2.4 iterations per kill left the last lives a finished
# run on a quick machine (19 of 25 kills landed, fresh-clone CI of a2fa12b), so 4 per kill.
iterations=$(( kills * 4 > 60 ? kills * 4 : 60 ))
RANDOM=$seed
rm -rf "$work"
mkdir -p "$work"
echo "kill_resume: $kills kills, seed $seed"

start_ns=$(date +%s%N)
"$crash_run" --run-dir "$work/reference" --iterations $iterations >/dev/null 2>&1
reference_ms=$(( ($(date +%s%N) - start_ns) / 1000000 ))
echo "kill_resume: uninterrupted run: $iterations iterations in $reference_ms ms"
# Kill moments are uniform over the time of 6 iterations, so each life makes some progress and
# kills fall in every phase (startup, resume, training, checkpoint writing, pruning).
max_ms=$(( reference_ms * 6 / iterations + 20 ))

run="$work/run"
survived=0
mid_write=0
for ((k = 1; k <= kills; ++k)); do
  args=(--run-dir "$run" --iterations $iterations)
  [[ -f "$run/config.json" ]] && args+=(--resume)
  "$crash_run" "${args[@]}" >"$work/life_$k.log" 2>&1 &
  pid=$!
  delay_ms=$(( RANDOM % max_ms + 1 ))
  sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
  if kill -9 "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null || true
    survived=$((survived + 1))
  else
    # The run finished (or failed) before the kill: it must have exited cleanly.
    if ! wait "$pid"; then
      echo "kill_resume: life $k failed:"; cat "$work/life_$k.log"; exit 1
    fi
  fi
  # Hidden leftovers (staging directory, temporary file, half-removed checkpoint) mean the kill
  # interrupted a write; the next life must clean them up.
  if compgen -G "$run/checkpoints/.*[a-z]*" >/dev/null || compgen -G "$run/.*.tmp.*" >/dev/null; then
    mid_write=$((mid_write + 1))
  fi
  if [[ -d "$run/checkpoints" ]]; then
    "$crash_run" --check "$run" >"$work/check_$k.log" 2>&1 || {
      echo "kill_resume: after kill $k (${delay_ms} ms) the run directory does not check:"; cat "$work/check_$k.log"; exit 1
    }
  fi
done
# The last life runs to the end.
args=(--run-dir "$run" --iterations $iterations)
[[ -f "$run/config.json" ]] && args+=(--resume)
"$crash_run" "${args[@]}" >"$work/final.log" 2>&1 || { echo "kill_resume: final resume failed:"; cat "$work/final.log"; exit 1; }
"$crash_run" --check "$run"
"$crash_run" --compare "$run" "$work/reference"
if compgen -G "$run/checkpoints/.*[a-z]*" >/dev/null; then
  echo "kill_resume: leftovers remain after the run completed:"; ls -a "$run/checkpoints"; exit 1
fi
if ((survived * 5 < kills * 4)); then
  echo "kill_resume: only $survived of $kills kills hit a running process (seed $seed): too few to test resuming"; exit 1
fi
echo "kill_resume: $survived kills survived ($mid_write interrupted a checkpoint or metrics write), 0 bytes lost"
