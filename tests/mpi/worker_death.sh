#!/usr/bin/env bash
# A worker rank killed (SIGKILL) mid-run: the run must stop (no hang: bounded by `timeout`)
# with a clear message from rank 0 and a valid latest checkpoint, and resuming it on 3 ranks
# must finish equal to the straight serial run. A worker that hangs instead (alive, never
# answering) must be caught by rank 0's job timeout (5 s here) the same way.
#   worker_death.sh <roel_test_mpi> <mpiexec> [mpiexec flags...] <numproc flag>
set -uo pipefail
exe=$1
shift
launcher=("$@")  # mpiexec and its flags, ending with the numproc flag (-n / -np)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*" >&2
  echo "--- stdout" >&2; cat "$work/out" >&2 2>/dev/null
  echo "--- stderr" >&2; cat "$work/err" >&2 2>/dev/null
  exit 1
}

# stopped <mode> <run dir> <what rank 0 must say>: the run must end (not hang, not succeed),
# say so, and leave a checkpoint.
stopped() {
  local mode=$1 dir=$2 message=$3 start=$SECONDS rc
  timeout 120 "${launcher[@]}" 2 "$exe" --mode "$mode" --run-dir "$dir" >"$work/out" 2>"$work/err"
  rc=$?
  ((rc == 124)) && fail "$mode: the run hung (timeout)"
  ((rc == 0)) && fail "$mode: the run finished although its worker failed"
  grep -q "$message" "$work/err" || fail "$mode: rank 0 did not say '$message'"
  [[ -f "$dir/checkpoints/latest" ]] || fail "$mode: no checkpoint was written before the worker failed"
  echo "$mode worker: exit code $rc after $((SECONDS - start)) s, latest checkpoint $(cat "$dir/checkpoints/latest")"
}
stopped die "$work/run" "roel MpiExecutor"
stopped hang "$work/hung" "taken as hung"
grep -o 'rank [0-9]* has not returned job [0-9]*[^:]*' "$work/err"

timeout 300 "${launcher[@]}" 3 "$exe" --mode resume --run-dir "$work/run" >"$work/out" 2>"$work/err" ||
  fail "resuming on 3 ranks did not finish equal to the serial run"
cat "$work/out"
