#!/usr/bin/env bash
# A worker rank killed (SIGKILL) mid-run: the run must stop (no hang: bounded by `timeout`)
# with a clear message from rank 0 and a valid latest checkpoint, and resuming it on 3 ranks
# must finish equal to the straight serial run.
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

timeout 300 "${launcher[@]}" 2 "$exe" --mode die --run-dir "$work/run" >"$work/out" 2>"$work/err"
rc=$?
((rc == 124)) && fail "the run hung after its worker died (timeout)"
((rc == 0)) && fail "the run finished although its worker was killed"
grep -q "roel MpiExecutor" "$work/err" || fail "rank 0 gave no message about the dead rank"
[[ -f "$work/run/checkpoints/latest" ]] || fail "no checkpoint was written before the worker died"
echo "worker death: exit code $rc, latest checkpoint $(cat "$work/run/checkpoints/latest")"

timeout 300 "${launcher[@]}" 3 "$exe" --mode resume --run-dir "$work/run" >"$work/out" 2>"$work/err" ||
  fail "resuming on 3 ranks did not finish equal to the serial run"
cat "$work/out"
