#!/usr/bin/env bash
# Does bf16 learn as fp32 does (issue 16)? DADS on the walker for STEPS training steps with seeds
# 1–25 in fp32 and in bf16, and seeds 1–3 with bf16 in each half alone (the actor and critics:
# --dads.dynamics_precision fp32; the skill dynamics and eq. 3: --dads.dynamics_precision bf16),
# then the intrinsic-reward curve of each (metrics.jsonl, one line per chunk of CHUNK steps) into
# docs/precision_curves.tsv and tables in docs/benchmarks.md (between the "precision-curves"
# markers): how much of each curve lies inside the spread of fp32 seeds 1–3 (the issue's check as
# worded) and of all fp32 seeds, and the check the ten-seed runs were planned against: a mode's
# curve heights neither differ from fp32's detectably (exact permutation test, p >= 0.05) nor by
# more than fp32's seeds do (90% bootstrap interval of the difference within ± their SD).
#
#   bench/precision_curves.sh [STEPS=300] [CHUNK=25]     (ROEL=path/to/roel, default build/)
#
# One lane per run, runs one after another (the machine's other work keeps its cores). After every
# run docs/precision_curves.tsv is rewritten from the runs under ROEL_CURVES_DIR and, for runs not
# there, the curves already in it (a run tabulated on an earlier machine is not run again); the
# tables in docs/benchmarks.md once every planned run is in.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
steps=${1:-300}
chunk=${2:-25}
roel=${ROEL:-build/examples/roel}
out=${ROEL_CURVES_DIR:-$(mktemp -d)}
# The modes, in one place for the runs and the tables: name, precision of the actor and
# critics, of the skill dynamics and eq. 3, then the seeds.
modes=("fp32 fp32 fp32 $(seq -s " " 1 25)" "bf16 bf16 bf16 $(seq -s " " 1 25)" "sac_bf16 bf16 fp32 1 2 3" "dynamics_bf16 fp32 bf16 1 2 3")
# tabulated RUN: the run's curve is in docs/precision_curves.tsv (its header names the runs).
tabulated() { [[ -f docs/precision_curves.tsv ]] && head -1 docs/precision_curves.tsv | tr '\t' '\n' | grep -qx "$1"; }
# tabulate: the tables from every run there is so far (the Python below).
tabulate() {
  /usr/bin/python3 - "$out" docs/precision_curves.tsv docs/benchmarks.md "$steps" "$chunk" "${modes[@]}" <<'EOF'
import itertools, json, math, os, random, statistics, sys
out, tsv_path, doc_path, steps, chunk = sys.argv[1:6]
# Curves tabulated before (an earlier machine's runs): the TSV's columns, by run name.
tabulated = {}
if os.path.exists(tsv_path):
    with open(tsv_path) as f:
        header = f.readline().rstrip("\n").split("\t")[1:]
        tabulated = {name: {} for name in header}
        for line in f:
            step, *values = line.rstrip("\n").split("\t")
            for name, v in zip(header, values):
                tabulated[name][int(step)] = float(v)
def curve(name):
    """The run's intrinsic reward by step: from its run directory once it reached STEPS, else
    from the TSV, else None (not run yet)."""
    points = {}
    path = os.path.join(out, name, "metrics.jsonl")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    j = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a torn last line
                if "intrinsic_reward" in j:
                    points[j["steps_done"]] = j["intrinsic_reward"]
    if points and max(points) >= int(steps):
        return points
    return tabulated.get(name)
modes = {}  # mode: (actor and critics, skill dynamics and eq. 3, seeds run so far), from the script's table
planned = {}  # mode: how many seeds the script's table gives it
curves = {}  # mode: the curves of its seeds run so far, in seed order
for spec in sys.argv[6:]:
    name, sac, dynamics, *seeds = spec.split()
    found = {s: curve(f"{name}_seed{s}") for s in map(int, seeds)}
    done = {s: c for s, c in found.items() if c is not None}
    modes[name] = (sac, dynamics, tuple(done))
    curves[name] = list(done.values())
    planned[name] = len(seeds)
at = sorted(set.intersection(*(set(c) for m in modes for c in curves[m])))
fp32 = curves["fp32"]
# Per run: the mean intrinsic reward over the points (the curve's height), and how many of its
# points lie inside the range of fp32 seeds 1–3 (the issue's check) and of all fp32 seeds.
height = {m: [statistics.fmean(c[s] for s in at) for c in curves[m]] for m in modes}
def inside(c, reference):
    return sum(min(f[s] for f in reference) <= c[s] <= max(f[s] for f in reference) for s in at)
# Exact permutation test of a mode against fp32: over every way to split the pooled runs into
# groups of fp32's and the mode's sizes, how often is the difference of the group means at least
# the observed one (two-sided)?
# Past a million splits (25 runs against 25 has 1.3e14) the splits are drawn: 100,000 at random
# (fixed seed), and p is the share of them that differ at least as much.
exact_limit, drawn_splits = 10**6, 100000
def permutation(mode):
    h = height["fp32"] + height[mode]
    k, total = len(height[mode]), sum(h)
    observed = statistics.fmean(height[mode]) - statistics.fmean(height["fp32"])
    def difference(group):
        s = sum(h[i] for i in group)
        return s / k - (total - s) / (len(h) - k)
    if math.comb(len(h), k) <= exact_limit:
        splits = itertools.combinations(range(len(h)), k)
        exact = True
    else:
        rng = random.Random(16)
        splits = (rng.sample(range(len(h)), k) for _ in range(drawn_splits))
        exact = False
    hits = total_splits = 0
    for g in splits:
        hits += abs(difference(g)) >= abs(observed) - 1e-12
        total_splits += 1
    return observed, hits, total_splits, exact
# Equivalence: a 90% bootstrap interval of the mode's mean height minus fp32's (each group
# resampled with replacement, fixed seed), to lie within ± one SD of fp32's heights across seeds.
# With the permutation test's p >= 0.05 this is the check the runs were planned against: a mode
# learns as fp32 does when it neither differs detectably nor by more than a seed does.
def bootstrap(mode, resamples=10000):
    rng = random.Random(16)
    a, b = height["fp32"], height[mode]
    d = sorted(statistics.fmean(rng.choices(b, k=len(b))) - statistics.fmean(rng.choices(a, k=len(a)))
               for _ in range(resamples))
    return d[int(0.05 * resamples)], d[int(0.95 * resamples) - 1]
names = [f"{m}_seed{s}" for m, (_, _, seeds) in modes.items() for s in seeds]
# Whole or not at all: the TSV is where finished runs are kept (a torn one would lose them).
with open(tsv_path + ".tmp", "w") as f:
    f.write("# step\t" + "\t".join(names) + "\n")
    for s in at:
        f.write(f"{s}\t" + "\t".join(f"{c[s]:.4f}" for m in modes for c in curves[m]) + "\n")
os.replace(tsv_path + ".tmp", tsv_path)
def mean_sd(values):
    return f"{statistics.fmean(values):.3f} ± {statistics.stdev(values):.3f}"
def seed_list(seeds):
    return f"{seeds[0]}–{seeds[-1]}" if list(seeds) == list(range(seeds[0], seeds[-1] + 1)) else ", ".join(map(str, seeds))
n_fp32 = len(fp32)
others = [m for m in modes if m != "fp32"]
sd_fp32 = statistics.stdev(height["fp32"])
lines = [f"Generated by `bench/precision_curves.sh {steps} {chunk}`: intrinsic reward per step (eq. 3) of the "
         f"DADS walker run, per chunk of {chunk} steps, for " +
         "; ".join(f"{m} seeds {seed_list(modes[m][2])}" for m in modes) +
         " (sac_bf16: bf16 in the actor and critics alone; dynamics_bf16: in the skill dynamics and eq. 3 alone; "
         "every run: docs/precision_curves.tsv).", "",
         f"| DADS steps | fp32 seeds 1–3: min – max | fp32 seeds {seed_list(modes['fp32'][2])}: min – max | "
         f"fp32 mean ± SD ({n_fp32}) | " + " | ".join(f"{m} mean ± SD ({len(curves[m])})" for m in others) + " |",
         "|---" * (4 + len(others)) + "|"]
for s in at:
    a = [c[s] for c in fp32]
    lines.append(f"| {s} | {min(a[:3]):.3f} – {max(a[:3]):.3f} | {min(a):.3f} – {max(a):.3f} | {mean_sd(a)} | " +
                 " | ".join(mean_sd([c[s] for c in curves[m]]) for m in others) + " |")
lines += ["", f"Per mode: each run's height (the mean of its {len(at)} points, by seed); how many of each run's "
          "points lie inside the range of fp32 seeds 1–3 (the issue's check as worded; for fp32 itself its "
          "other seeds, a calibration of that check) and of all fp32 seeds; the mean height's difference from "
          "fp32's with its 90% bootstrap interval; the permutation test of the heights against fp32's "
          "(two-sided; of the ways to split the pooled runs into groups of the two sizes, how many differ at "
          f"least as much: all of them up to {exact_limit:,} ways, else {drawn_splits:,} drawn at random, "
          f"marked ≈). fp32's heights have SD {sd_fp32:.3f} across seeds; a mode passes the planned check "
          "when p ≥ 0.05 and its interval lies within ± that SD.", "",
          "| mode | actor, critics | skill dynamics, eq. 3 | heights, by seed | mean height "
          f"| points inside fp32 1–3's range (of {len(at)}) | inside all fp32's | mean − fp32's [90% interval] "
          "| permutation p | planned check |",
          "|---|---|---|---|---|---|---|---|---|---|"]
summary = []
for m, (sac, dyn, _) in modes.items():
    row = f"| {m} | {sac} | {dyn} | " + " / ".join(f"{v:.3f}" for v in height[m]) + \
          f" | {statistics.fmean(height[m]):.3f} | "
    if m == "fp32":
        row += " / ".join("—" for _ in fp32[:3]) + " / " + \
               " / ".join(str(inside(c, fp32[:3])) for c in fp32[3:]) + " | | | | |"
    else:
        observed, extreme, total, exact = permutation(m)
        low, high = bootstrap(m)
        p = extreme / total
        verdict = "passes" if p >= 0.05 and -sd_fp32 <= low and high <= sd_fp32 else "fails"
        row += " / ".join(str(inside(c, fp32[:3])) for c in curves[m]) + " | " + \
               " / ".join(str(inside(c, fp32)) for c in curves[m]) + \
               f" | {observed:+.3f} [{low:+.3f}, {high:+.3f}] | {extreme}/{total} {'=' if exact else '≈'} {p:.3f} | {verdict} |"
        summary.append(f"{m} {observed:+.3f} [{low:+.3f}, {high:+.3f}] p={extreme}/{total} {verdict}")
    lines.append(row)
print("precision_curves: mean height against fp32: " + ", ".join(summary) + " (" +
      ", ".join(f"{m} {len(modes[m][2])} of {planned[m]} seeds" for m in modes) + ")", file=sys.stderr)
if any(len(modes[m][2]) < planned[m] for m in modes):
    # The doc's tables and the text that reads them change together, once every planned run is in.
    print("precision_curves: runs missing; docs/precision_curves.tsv updated, the doc not", file=sys.stderr)
    sys.exit(0)
begin, end = "<!-- precision-curves:begin -->", "<!-- precision-curves:end -->"
doc = open(doc_path).read()
if begin not in doc:
    doc += f"\n{begin}\n{end}\n"
head, rest = doc.split(begin, 1)
_, tail = rest.split(end, 1)
with open(doc_path + ".tmp", "w") as f:
    f.write(head + begin + "\n" + "\n".join(lines) + "\n" + end + tail)
os.replace(doc_path + ".tmp", doc_path)
EOF
}
tabulate
# Seed by seed, each mode that has the seed: a run cut short leaves the modes with about as many
# seeds each.
for seed in $(seq 1 25); do
  for m in "${modes[@]}"; do
    read -r mode sac dynamics seeds <<<"$m"
    [[ " $seeds " == *" $seed "* ]] || continue
    # dynamics_precision only where it differs: unset, it follows precision (as every older run).
    split=()
    [[ $dynamics != "$sac" ]] && split=(--dads.dynamics_precision "$dynamics")
    dir="$out/${mode}_seed$seed"
    if [[ ! -d "$dir" ]] && tabulated "${mode}_seed$seed"; then continue; fi
    echo "precision_curves: $mode seed $seed → $dir" >&2
    if [[ -d "$dir" ]]; then resume=(--resume); else resume=(); fi
    "$roel" dads --run-dir "$dir" --steps "$steps" --checkpoint-every "$chunk" --seed "$seed" \
      --threads 1 --dads.precision "$sac" "${split[@]}" "${resume[@]}" >/dev/null
    tabulate
  done
done
