#!/usr/bin/env bash
# `roel train --executor mpi` under mpiexec equals `roel train` on one thread, bit for bit
# (metrics without timings, the final checkpoint's agents and state), with 2 lanes per rank;
# resuming it on 3 ranks extends it equal to a straight run; and a bad --resume under MPI ends
# every rank with rank 0's one-line error instead of leaving the workers waiting.
#   command_mpi.sh <roel> <source dir> <mpiexec> [mpiexec flags...] <numproc flag>
set -uo pipefail
roel=$1; src=$2
shift 2
launcher=("$@")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; cat "$work"/*.err >&2 2>/dev/null; exit 1; }
tiny=(--config "$src/configs/quick.toml" --dads.skills 4 --dads.hidden 32 32 --dads.collect_steps 100
      --dads.gradient_steps 4 --dads.batch_size 32 --dads.replay_capacity 500 --dads.evaluation_episodes 1)
strip() { python3 -c 'import json,sys
for l in open(sys.argv[1]):
    j=json.loads(l); j.pop("timings_seconds",None); print(json.dumps(j,sort_keys=True))' "$1"; }
same_run() {  # same_run <dir a> <dir b>
  local a=$1 b=$2 latest
  latest=$(cat "$a/checkpoints/latest")
  # Into files, not <(...): a strip that failed on both runs would compare empty with empty.
  strip "$a/metrics.jsonl" >"$a.metrics" && strip "$b/metrics.jsonl" >"$b.metrics" && [[ -s "$a.metrics" ]] &&
    [[ "$latest" == "$(cat "$b/checkpoints/latest")" ]] &&
    cmp -s "$a.metrics" "$b.metrics" &&
    cmp -s "$a/checkpoints/$latest/agents.safetensors" "$b/checkpoints/$latest/agents.safetensors" &&
    cmp -s "$a/checkpoints/$latest/state.json" "$b/checkpoints/$latest/state.json"
}

"$roel" train "${tiny[@]}" --poet.iterations 4 --threads 1 --run-dir serial >serial.out 2>serial.err ||
  fail "the one-thread run failed"
timeout 300 "${launcher[@]}" 2 "$roel" train "${tiny[@]}" --poet.iterations 3 --executor mpi --lanes-per-rank 2 \
  --run-dir mpi >mpi.out 2>mpi.err || fail "the MPI run failed"
grep -q "2 MPI ranks" mpi.out || fail "the MPI run did not say it ran on 2 ranks"
grep -q "jobs [1-9][0-9]* on workers" mpi.out || fail "no job ran on the worker rank"
timeout 300 "${launcher[@]}" 3 "$roel" train --resume --run-dir mpi --poet.iterations 4 --executor mpi \
  >resume.out 2>resume.err || fail "resuming on 3 ranks failed"
same_run serial mpi || fail "2 ranks x 2 lanes, then resumed on 3 ranks: not the one-thread run"
echo "roel train --executor mpi: 3 iterations on 2 ranks x 2 lanes + 1 resumed on 3 ranks = the one-thread run, bit for bit"

timeout 60 "${launcher[@]}" 2 "$roel" train --executor mpi --resume --run-dir missing >bad.out 2>bad.err
rc=$?
((rc == 124)) && fail "a bad --resume under MPI left the ranks waiting"
((rc == 0)) && fail "a bad --resume under MPI succeeded"
grep -q "^error: .*missing" bad.err || fail "rank 0 did not name the missing run directory"
echo "a bad --resume under MPI: exit $rc, $(grep -c '^error' bad.err) error line(s)"
