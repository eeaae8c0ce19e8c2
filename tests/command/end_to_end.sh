#!/usr/bin/env bash
# The roel command end to end on tiny settings: train (ROEL) → resume → dads → dads
# --domain-randomization → eval → render → select (demo, task, fine-tune); --help of every
# subcommand; and bad inputs, each of which must exit with code 2 and print one error line.
#   end_to_end.sh <roel binary> <source dir> <work dir>
set -euo pipefail
roel=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"; cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
tiny=(--dads.skills 4 --dads.hidden 32 32 --dads.collect_steps 100 --dads.gradient_steps 4
      --dads.batch_size 32 --dads.replay_capacity 500 --dads.evaluation_episodes 1)

for sub in "" train dads sac eval render select plan experiment summary report; do
  "$roel" $sub --help >/dev/null || fail "roel $sub --help"
done

"$roel" train --config "$src/configs/quick.toml" "${tiny[@]}" --poet.iterations 3 --run-dir roel --threads 2 > train.log
grep -q "3 iterations done" train.log || fail "train did not finish 3 iterations"
[ "$(wc -l < roel/metrics.jsonl)" -eq 3 ] || fail "train: metrics.jsonl should have 3 lines"
grep -q '"admitted"\|"reproduction"' roel/metrics.jsonl || fail "train: no reproduction step logged"
"$roel" train --resume --run-dir roel --poet.iterations 4 > resume.log
[ "$(wc -l < roel/metrics.jsonl)" -eq 4 ] || fail "resume did not extend the run to 4 iterations"

# Original POET (ES on extrinsic return) through the same command: one ES step of 512 rollouts.
"$roel" train --learner es --poet.iterations 1 --poet.training_steps_per_iteration 1 --run-dir es --threads 2 > es.log
[ "$(wc -l < es/metrics.jsonl)" -eq 1 ] || fail "train --learner es: metrics.jsonl should have 1 line"
grep -q '"learner": *"es"' es/config.json || fail "train --learner es: config.json does not say es"

"$roel" dads "${tiny[@]}" --steps 3 --checkpoint-every 2 --run-dir dads > dads.log
grep -q '"steps_done":3' dads/metrics.jsonl || fail "dads did not reach 3 steps"
"$roel" dads "${tiny[@]}" --steps 2 --checkpoint-every 1 --domain-randomization --from-run roel --run-dir dr > dr.log
grep -q '"region"' dr/config.json || fail "dads-dr did not store its region"

"$roel" eval --run-dir roel dads --episodes 2 --max-steps 60 --dynamics-skills 2 --out eval > eval.log
"$roel" eval --run-dir dr --episodes 2 --max-steps 60 --dynamics-skills 2 --out eval --add > eval_add.log
for f in summary.json ROEL_returns.csv DADS_skill_returns.csv DADS-DR_dynamics_error.csv figure3.gp figure4.gp; do
  [ -s "eval/$f" ] || fail "eval did not write $f"
done
grep -q '"ROEL",' eval/summary.json || fail "eval --add dropped the earlier runs"
grep -q '"DADS-DR"' eval/summary.json || fail "eval summary lacks DADS-DR"
if command -v gnuplot >/dev/null; then
  [ -s eval/figure3.png ] && [ -s eval/figure4.png ] || fail "eval did not draw the figures"
fi

"$roel" render --run-dir roel dads --skill 0 1 --steps 40 --frames 3 --out strip.svg --save-observations demo.csv > render.log
[ -s strip.svg ] && [ -s demo.csv ] || fail "render did not write its outputs"
"$roel" select --run-dir roel --demo demo.csv --out sel_demo > select_demo.log
grep -q '"how": "demonstration"' sel_demo/selection.json || fail "select --demo"
"$roel" select --run-dir dads --task extrinsic --encoding normal --episodes 2 --fine-tune 1 --out sel_task > select_task.log
grep -q '"fine_tuning"' sel_task/selection.json || fail "select --task --fine-tune"
[ -s sel_task/fine_tuned/sac.safetensors ] && [ -s sel_task/policy.safetensors ] || fail "select did not save policies"

# Planning over skills with the skill dynamics, beside the best single skill.
"$roel" plan --run-dir roel --episodes 2 --max-steps 30 --planner.candidates 8 --planner.refine_steps 2 \
  --planner.primitive_horizon 10 --out plan > plan.log
python3 - <<'PY' || fail "plan.json lacks its comparison"
import json
d = json.load(open("plan/plan.json"))
assert len(d["mpc"]["displacements"]) == 2 and len(d["single_skill"]["mean_displacement_per_skill"]) == 4
# a replan every 10 steps of each episode (30 at most; a fall ends one sooner)
assert [len(c) for c in d["mpc"]["skills_chosen"]] == [-(-n // 10) for n in d["mpc"]["lengths"]]
PY

# SAC on the extrinsic reward: a run stopped half-way and resumed (mid-episode, on one lane)
# writes the same metrics, evaluation and policy as one straight run on two; fine-tuning a skill.
sac_tiny=(--sac.hidden 32 32 --sac.buffer_size 2000 --sac.batch_size 32 --sac.train_freq 20 --sac.gradient_steps 2
          --sac.learning_starts 100 --eval-every 100 --eval-episodes 2 --final-episodes 3 --episode-steps 60)
"$roel" sac "${sac_tiny[@]}" --steps 400 --threads 2 --run-dir sac > sac.log
[ "$(wc -l < sac/metrics.jsonl)" -eq 4 ] || fail "sac: metrics.jsonl should have 4 lines (400 steps, a point per 100)"
[ "$(grep -c '"evaluation":{"episodes":2' sac/metrics.jsonl)" -eq 4 ] || fail "sac: a curve point lacks its evaluation"
[ "$(wc -l < sac/curve.csv)" -eq 5 ] || fail "sac: curve.csv should have a header and 4 points"
grep -q '"environment_steps": 400' sac/evaluation.json || fail "sac: evaluation.json does not say 400 steps"
[ "$(grep -c '"updates":2' sac/metrics.jsonl)" -ge 2 ] || fail "sac: no SAC updates after learning_starts"
[ -s sac/policy/sac.safetensors ] || fail "sac: no policy saved"
"$roel" sac "${sac_tiny[@]}" --steps 200 --threads 2 --run-dir sac_parts > /dev/null
"$roel" sac --resume --steps 400 --threads 1 --run-dir sac_parts > /dev/null
for f in metrics.jsonl evaluation.json curve.csv policy/sac.safetensors; do
  cmp -s "sac/$f" "sac_parts/$f" || fail "sac: $f of the resumed run differs from the straight run"
done
# scripts/sac-last-chunk.sh replays the last chunk (training steps 15–20) step by step: its last
# row is the run's own ending, and the run directory is left as it was.
cp sac/evaluation.json sac_evaluation_before.json
bash "$src/scripts/sac-last-chunk.sh" "$roel" sac last_chunk.tsv > /dev/null
[ "$(wc -l < last_chunk.tsv)" -eq 6 ] || fail "sac-last-chunk: last_chunk.tsv should have a header and 5 rows"
python3 - last_chunk.tsv sac/evaluation.json <<'EOF_PY' || fail "sac-last-chunk: its last row is not the run's ending"
import csv, json, sys
last = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))[-1]
final = json.load(open(sys.argv[2]))
assert int(last["environment_steps"]) == final["environment_steps"] == 400, last
assert abs(float(last["final_mean"]) - final["final"]["mean_return"]) < 1e-3, (last, final["final"])
EOF_PY
cmp -s sac/evaluation.json sac_evaluation_before.json || fail "sac-last-chunk: changed the run it replayed"
"$roel" sac "${sac_tiny[@]}" --steps 100 --from-run dads --skill 1 --run-dir sac_ft > sac_ft.log
grep -q '"skill": 1' sac_ft/config.json && grep -q '"kind": "DADS"' sac_ft/config.json || fail "sac --from-run: config.json lacks the skill"
grep -q 'SAC fine-tuning' sac_ft/evaluation.json || fail "sac --from-run: not labelled fine-tuning"

# The run as a static page (tests/python/test_report.py loads one in headless Chromium).
"$roel" report --run-dir roel --steps 20 --frames 2 --no-gif > report.log
[ -s roel/report/index.html ] || fail "report did not write roel/report/index.html"
[ "$(grep -c '<div class="env-node' roel/report/index.html)" -ge 1 ] || fail "report: no environment in the tree"
"$roel" report --run-dir dads --steps 20 --frames 2 --no-gif --out dads_report > /dev/null
grep -q "intrinsic_reward" dads_report/index.html || fail "report of a DADS run lacks its curves"

# kill -9 of `roel train` at random moments: `--resume` always continues from the last complete
# checkpoint, and the finished run's agents equal an uninterrupted run's, byte for byte.
"$roel" train --config "$src/configs/quick.toml" "${tiny[@]}" --poet.iterations 5 --threads 1 --run-dir straight > /dev/null 2>&1
lines() { if [ -f "$1" ]; then wc -l < "$1"; else echo 0; fi; }
# How a life under kill -9 ended: 137 killed (counted), 0 finished first; any other status is an
# error the kill must not hide.  life_ended STATUS COMMAND
life_ended() {
  case $1 in
    0) ;;
    137) kills=$((kills + 1)) ;;
    *) fail "$2: a life exited with status $1 before its kill" ;;
  esac
}
RANDOM=${ROEL_KILL_SEED:-4242}  # the kill moments, reproducible (printed below)
kills=0
while [ "$(lines killed/metrics.jsonl)" -lt 5 ] && [ "$kills" -lt 12 ]; do
  if [ -f killed/config.json ]; then args=(--resume); else args=(--config "$src/configs/quick.toml" "${tiny[@]}" --poet.iterations 5); fi
  "$roel" train "${args[@]}" --threads 1 --run-dir killed > /dev/null 2>&1 &
  pid=$!
  sleep "0.$((RANDOM % 9 + 1))$((RANDOM % 10))"
  sleep "$((RANDOM % 3))"
  kill -9 "$pid" 2>/dev/null || true
  status=0
  wait "$pid" 2>/dev/null || status=$?
  life_ended "$status" train
done
"$roel" train --resume --threads 1 --run-dir killed > /dev/null 2>&1 || fail "resume after $kills kills failed"
[ "$(wc -l < killed/metrics.jsonl)" -eq 5 ] || fail "the killed run does not have 5 metrics lines"
cmp -s straight/checkpoints/iteration_000004/agents.safetensors killed/checkpoints/iteration_000004/agents.safetensors \
  || fail "after $kills kills the resumed run differs from the uninterrupted one"
[ "$kills" -ge 2 ] || fail "only $kills kills hit a running roel train (seed ${ROEL_KILL_SEED:-4242}): resuming untested"
echo "kill -9 of roel train: $kills kills (seed ${ROEL_KILL_SEED:-4242}), resumed to the same run"

# Bad input: exit code 2, exactly one line on stderr that names the problem.
expect_bad() {
  local pattern=$1; shift
  set +e
  "$roel" "$@" > bad.out 2> bad.err
  local rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "expected exit 2 from: roel $* (got $rc)"
  [ "$(wc -l < bad.err)" -eq 1 ] || fail "expected one error line from: roel $* — got: $(cat bad.err)"
  grep -q -- "$pattern" bad.err || fail "error of 'roel $*' lacks '$pattern': $(cat bad.err)"
}
# One writer per run directory: while `roel train` runs, a second `roel train --resume` there is
# refused (exit 2, one line naming the first's pid) and the first ends as the uninterrupted run.
"$roel" train --config "$src/configs/quick.toml" "${tiny[@]}" --poet.iterations 5 --threads 1 --run-dir two > two.log 2>&1 &
first=$!
for _ in $(seq 600); do [ -f two/config.json ] && break; sleep 0.05; done
kill -0 "$first" 2>/dev/null || fail "the first writer ended before the second could try"
expect_bad "another process (pid $first) is writing this run" train --resume --threads 1 --run-dir two
wait "$first" || fail "the first writer failed after a second was refused: $(cat two.log)"
cmp -s straight/checkpoints/iteration_000004/agents.safetensors two/checkpoints/iteration_000004/agents.safetensors \
  || fail "a refused second writer changed the run"
# A mistyped subcommand is an error, with or without --help.
expect_bad "unknown subcommand 'sca': expected one of train, dads" sca --help
expect_bad "unknown subcommand 'trian'" trian --run-dir x0
printf '[poet]\niteratons = 3\n' > typo.toml
expect_bad "did you mean 'poet.iterations'" train --config typo.toml --run-dir x1
printf '[poet\n' > broken.toml
expect_bad "malformed TOML" train --config broken.toml --run-dir x2
printf '[dads]\nskills = "many"\n' > type.toml
expect_bad "expected an integer" train --config type.toml --run-dir x3
expect_bad "a readable TOML file" train --config missing.toml --run-dir x4
expect_bad "key 'capacity' = 0" train --poet.capacity 0 --run-dir x5
expect_bad "key 'dads.precision' = fp16: expected fp32 or bf16" dads --dads.precision fp16 --steps 1 --run-dir x5p
expect_bad "already holds a run" train --config "$src/configs/quick.toml" --run-dir roel
expect_bad "ground_roughness" render --run-dir roel --encoding '{"ground_roughness": 50}'
expect_bad "not valid JSON\|invalid JSON" render --run-dir roel --encoding '{"ground_roughness": '
printf '1,2,3\n4,5,6\n' > narrow.csv
expect_bad "24 numbers per line" select --run-dir roel --demo narrow.csv
expect_bad "not a run directory" eval --run-dir nowhere
expect_bad "exactly one of them" select --run-dir roel --skill 1 --task extrinsic
expect_bad "dads.variance" dads --dads.variance wide --run-dir x6
expect_bad "settings of this evaluation" eval --run-dir dr --episodes 3 --max-steps 60 --dynamics-skills 2 --out eval --add
expect_bad "from-run" dads --domain-randomization --run-dir x7
expect_bad "not a run directory" report --run-dir nowhere
expect_bad "batch_size" sac --sac.batch_size 0 --run-dir x9
expect_bad "'forward'" plan --run-dir roel --task fly
expect_bad "candidates" plan --run-dir roel --planner.candidates 0
expect_bad "sac.learning_starts" sac --sac.learning_starts -1 --run-dir x10
expect_bad "from-run" sac --skill 1 --run-dir x11
expect_bad "skill" sac --from-run dads --skill 9 --run-dir x12
expect_bad "'sac' (a run made by" sac --resume --run-dir dads
expect_bad "holds no run to resume" sac --resume --run-dir nowhere
# A value CLI11 cannot convert: the key, the value and what the option takes.
expect_bad "roel sac: key 'seed' = 1.5: expected a non-negative integer" sac --seed 1.5 --run-dir x13
expect_bad "key 'sac.hidden' = 4x,3: expected a list, each an integer" sac --sac.hidden 4x 3 --run-dir x14
expect_bad "roel train: key 'poet.iterations' = q: expected an integer" train --poet.iterations q --run-dir x15
expect_bad "key 'steps' = 0" report --run-dir roel --steps 0
# A setting given twice in one TOML file (a quoted dotted key and a table's key): one was dropped.
printf '"poet.iterations" = 4\n[poet]\niterations = 5\n' > twice.toml
expect_bad "key 'poet.iterations' = [45]: expected each setting once" train --config twice.toml --run-dir x16
# How far to run, on --resume: a value that is no length was ignored without a word.
expect_bad "roel train: key 'poet.iterations' = -5" train --resume --poet.iterations -5 --run-dir roel
expect_bad "roel dads: key 'steps' = 0" dads --resume --steps 0 --run-dir dads
expect_bad "roel sac: key 'steps' = -400" sac --resume --steps -400 --run-dir sac
# The whole comparison as one pipeline, killed (-9) twice and continued: the same finals as
# one uninterrupted pipeline, bit for bit.
cp "$src/tests/support/tiny_experiment.toml" exp.toml
"$roel" experiment --config exp.toml --run-dir exp_once --threads 2 > exp_once.log
for stage in roel dads dads_dr eval render summary; do
  [ -f "exp_once/$stage/final/stage.json" ] || fail "experiment: stage $stage has no final/stage.json"
done
for f in roel/final/evaluation.safetensors roel/final/visited.json eval/final/summary.json render/final/figure2.png \
         summary/final/summary.json summary/final/summary.md; do
  [ -s "exp_once/$f" ] || fail "experiment: $f missing"
done
grep -q "The paper's claims beside ours" exp_once/summary/final/summary.md || fail "summary: no claims table"
grep -q '"skills_reaching_first_obstacle"' exp_once/summary/final/summary.json || fail "summary: no skill travel counts"
# The summary from the finals alone, elsewhere: a copy of the finals only.
mkdir -p finals_only
for stage in roel dads dads_dr eval render; do mkdir -p "finals_only/$stage"; cp -r "exp_once/$stage/final" "finals_only/$stage/"; done
"$roel" summary --run-dir finals_only > summary.log
cmp -s finals_only/summary/final/summary.md exp_once/summary/final/summary.md || fail "summary from the finals alone differs"
expect_bad "missing" summary --run-dir nowhere
kills=0
for delay in 1.5 4; do
  status=0
  timeout -s KILL "$delay" "$roel" experiment --config exp.toml --run-dir exp_parts --threads 2 > /dev/null 2>&1 || status=$?
  life_ended "$status" experiment
done
[ "$kills" -ge 1 ] || fail "experiment: no kill happened (the pipeline finished too soon to test resuming)"
"$roel" experiment --config exp.toml --run-dir exp_parts --threads 1 > exp_parts.log
for stage in roel dads dads_dr; do
  cmp -s "exp_once/$stage/final/evaluation.safetensors" "exp_parts/$stage/final/evaluation.safetensors" ||
    fail "experiment: $stage after kill -9 and resume differs from the uninterrupted pipeline"
done
expect_bad "other settings" experiment --config exp.toml --run-dir exp_once --experiment.episodes 3
expect_bad "experiment.baseline_steps" experiment --run-dir x8 --experiment.baseline_steps 0
# A config that is a directory; a run directory this user cannot write, or read (root ignores
# permissions: as root the command runs without the capabilities that let it, so the owner's
# permission bits apply to it as to anyone); a shipped models/ entry whose file no longer
# matches models/SHA256SUMS.
mkdir -p config_dir.toml
expect_bad "not a directory" train --config config_dir.toml --run-dir never
as_owner() {
  if [ "$(id -u)" -eq 0 ]; then setpriv --bounding-set=-dac_override,-dac_read_search "$@"; else "$@"; fi
}
cp -r roel locked && chmod -R a-w locked
set +e; as_owner "$roel" train --resume --run-dir locked > locked.out 2> locked.err; rc=$?; set -e
[ "$rc" -eq 2 ] && [ "$(wc -l < locked.err)" -eq 1 ] || fail "resume in a read-only run directory: exit $rc, $(cat locked.err)"
grep -q "locked" locked.err || fail "the read-only directory's error does not name it: $(cat locked.err)"
chmod -R u+w locked && chmod 000 locked
set +e; as_owner "$roel" eval --run-dir locked --episodes 1 --max-steps 10 --dynamics-skills 1 --out never > unreadable.out 2> unreadable.err; rc=$?; set -e
chmod 755 locked
[ "$rc" -eq 2 ] && [ "$(wc -l < unreadable.err)" -eq 1 ] || fail "an unreadable run directory: exit $rc, $(cat unreadable.err)"
grep -q "Permission denied" unreadable.err || fail "the unreadable directory's error lacks the reason: $(cat unreadable.err)"
mkdir -p shipped && cp -r "$src/models/roel" "$src/models/SHA256SUMS" shipped/
printf '\x01' | dd of=shipped/roel/evaluation.safetensors bs=1 seek=200 conv=notrunc status=none
expect_bad "models/SHA256SUMS\|SHA256SUMS lists" render --run-dir shipped/roel --skill 0 --steps 5 --out never.svg
echo "roel command end to end: all checks passed"
