#!/usr/bin/env python3
"""The tests behind docs/results.md's "Using the skills" p-values (scripts/using-skills-report.py):
its exact permutation test and its stratified one, each against a brute-force oracle written here
from the definitions (every relabeling enumerated, the statistic recomputed from scratch), and
against values known by hand; its verdicts on `roel sac`'s goal and on whether the skills help
(the pooled test's), on runs made up here; and a 2M-step run's first stage standing in for it in
the comparison. Plain asserts: run by ctest as `report_statistics`."""
import importlib.util
import itertools
import json
import os
import pathlib
import random
import statistics
import subprocess
import sys
import tempfile

script = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "using-skills-report.py"
spec = importlib.util.spec_from_file_location("using_skills_report", script)
report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(report)  # main() runs only as a script


def relabelings(a, b):
    """Every way to call len(a) of the pooled runs 'a' and the rest 'b'."""
    pooled = a + b
    for g in itertools.combinations(range(len(pooled)), len(a)):
        yield [pooled[i] for i in g], [pooled[i] for i in range(len(pooled)) if i not in g]


def oracle_two_sample(a, b):
    observed = abs(statistics.mean(a) - statistics.mean(b))
    splits = list(relabelings(a, b))
    return sum(abs(statistics.mean(x) - statistics.mean(y)) >= observed - 1e-9 for x, y in splits), len(splits)


def oracle_stratified(strata):
    def statistic(labels):
        return statistics.mean((statistics.mean(x) - statistics.mean(y)) / statistics.stdev(a + b)
                               for (a, b), (x, y) in zip(strata, labels))
    observed = statistic(strata)
    combos = list(itertools.product(*[list(relabelings(a, b)) for a, b in strata]))
    return observed, sum(abs(statistic(c)) >= abs(observed) - 1e-9 for c in combos), len(combos)


rng = random.Random(19)
# Known by hand: fully separated groups of three are the two most extreme of the 20 splits.
assert report.permutation_p([1.0, 2.0, 3.0], [10.0, 11.0, 12.0]) == (2, 20)
assert report.permutation_p([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]) == (20, 20)
for _ in range(100):
    a = [rng.gauss(0, 1) for _ in range(rng.choice([2, 3]))]
    b = [rng.gauss(1, 1) for _ in range(rng.choice([2, 3]))]
    assert report.permutation_p(a, b) == oracle_two_sample(a, b), (a, b)
    # One terrain: the standardized statistic is a fixed multiple of the difference, so the same p.
    _, extreme, total = report.stratified_p([(a, b)])
    assert (extreme, total) == oracle_two_sample(a, b), (a, b)

# Three terrains on scales 1, 10 and 100 (as returns on hardcore, out-of-sample and normal terrain
# differ): the stratified test against its oracle, statistic and p.
for shift in (0.0, 0.5, 2.0):
    strata = [([rng.gauss(0, s) for _ in range(3)], [rng.gauss(shift * s, s) for _ in range(3)]) for s in (1, 10, 100)]
    statistic, extreme, total = report.stratified_p(strata)
    o_statistic, o_extreme, o_total = oracle_stratified(strata)
    assert abs(statistic - o_statistic) < 1e-9 and (extreme, total) == (o_extreme, o_total) == (extreme, 8000), \
        (statistic, o_statistic, extreme, o_extreme)

# Known by hand: separated in every terrain, in the same direction, gives the two most extreme of
# the 8000 (all 'a' low, or all 'a' high); separations in opposite directions cancel.
separated = [([1.0, 2.0, 3.0], [10.0, 11.0, 12.0]), ([-5.0, -4.0, -3.0], [0.0, 1.0, 2.0]), ([0.1, 0.2, 0.3], [0.7, 0.8, 0.9])]
assert report.stratified_p(separated)[1:] == (2, 8000)
opposed = [separated[0], (separated[1][1], separated[1][0])]
assert report.stratified_p(opposed)[1] > 2
# A terrain whose six runs are equal adds nothing to the statistic or to the splits.
flat = report.stratified_p(separated[:2] + [([5.0] * 3, [5.0] * 3)])
assert flat[1:] == report.stratified_p(separated[:2])[1:] == (2, 400)

# The goal's verdict counts a normal-terrain scratch seed only if its final mean return over its 100
# episodes is at or above 300 and it took no more than the goal's 500k steps; hardcore has no goal,
# so its verdict says how far the finished seeds got: the best final return, how far short of 300,
# the mean over them.
def run(steps, returns):
    mean = statistics.mean(returns)
    return {"environment_steps": steps, "thresholds": {"300": None},
            "final": {"returns": returns, "mean_return": mean, "sd_return": statistics.stdev(returns)}}


report.data = "/nonexistent"  # no logs: the wall-time cells stay empty
made_up = {("scratch", "normal"): [(0, run(500032, [300.0, 301.0]), []), (1, run(500032, [299.0, 300.8]), []),
                                   (2, run(1000000, [330.0, 330.0]), [])],
           ("scratch", "hardcore"): [(0, run(2000000, [310.0, 320.0]), []), (2, run(2000000, [-80.0, -60.0]), [])]}
table = report.goal_table(made_up)
assert table.endswith("On normal terrain, 1 of the 3 finished seeds (of 3) have a final return over 100 episodes "
                      "at or above 300 within 500k environment steps. On hardcore terrain, 1 of the 2 finished "
                      "seeds (of 3) have a final return over 100 episodes at or above 300; the best final return "
                      "is 315.0; the mean over the 2 seeds is 122.5."), table
short = report.goal_table({("scratch", "hardcore"): [(1, run(2000000, [-80.0, -60.0]), [])]})
assert short.endswith("On normal terrain, 0 of the 0 finished seeds (of 3) have a final return over 100 episodes "
                      "at or above 300 within 500k environment steps. On hardcore terrain, 0 of the 1 finished "
                      "seeds (of 3) have a final return over 100 episodes at or above 300; the best final return "
                      "is -70.0, 370.0 short of 300."), short
assert "| normal | 0 | 500k | 300.5 ± 0.7 | 2 of 2 | not reached |  |" in table, table
assert "| normal | 1 | 500k | 299.9 ± 1.3 | 1 of 2 |" in table and "| hardcore | 1 | (not finished) |" in table, table

# Relapses: points below 0 after the first at or above 300, which itself does not count.
def curve(*returns):
    return [{"mean_return": r} for r in returns]


assert report.relapse(curve(-100.0, 250.0, 299.9)) == (0, 0)
assert report.relapse(curve(-100.0, 300.0, -99.0, 320.0, -0.5, 0.0)) == (2, 4)
# The pooled verdict: nothing is said until all 9 runs of both methods are in; then a difference is
# shown only at p <= 0.05, in the direction of the statistic.
def early(roel, dads, scratch):
    return {(kind, t): list(xs) for t in report.terrains
            for kind, xs in (("ft_roel", roel), ("ft_dads", dads), ("scratch", scratch))}


low, high = [1.0, 2.0, 3.0], [10.0, 11.0, 12.0]
separated_runs = early(high, low, low)
assert report.pooled_verdict(separated_runs, "ft_roel", "ft_dads") == \
    "ROEL's skills help more than DADS' skills: +1.80 SDs, p = 2/8000 = 0.00025 ≤ 0.05 over the three terrains.", \
    report.pooled_verdict(separated_runs, "ft_roel", "ft_dads")
assert report.pooled_verdict(separated_runs, "ft_dads", "scratch").startswith(
    "Whether DADS' skills help more than nothing (SAC from scratch) is not shown: +0.00 SDs, p = 8000/8000")
assert report.pooled_verdict(early(low, high, high), "ft_roel", "scratch").startswith(
    "ROEL's skills help less than nothing (SAC from scratch): -1.80 SDs")
mixed = early(high, low, low)
mixed[("ft_roel", "hardcore")], mixed[("ft_dads", "hardcore")] = low, high  # one terrain the other way
verdict = report.pooled_verdict(mixed, "ft_roel", "ft_dads")
assert verdict.startswith("Whether ROEL's skills help more than DADS' skills is not shown: +0.60 SDs") and \
    verdict.endswith("> 0.05 over the three terrains."), verdict
missing = early(high, low, low)
missing[("ft_roel", "out_of_sample")] = high[:2]
assert report.pooled_verdict(missing, "ft_roel", "ft_dads") == \
    "Whether ROEL's skills help more than DADS' skills is not decided yet: 17 of its 18 runs are in."
assert report.pooled_comparison_table(missing).endswith(
    "- Whether DADS' skills help more than nothing (SAC from scratch) is not shown: +0.00 SDs, "
    "p = 8000/8000 = 1 > 0.05 over the three terrains.")
# A 2M-step run's first stage stands in for it in the comparison only, with the early return the
# whole run will have (the points within the fine-tuning budget are the same); a finished run wins
# over its stage; a stage that is not at the first stage's steps is a clear error.
whole_curve = [{"environment_steps": float(9984 * i), "mean_return": float(i)} for i in range(1, 201)]
stage_curve = [row for row in whole_curve if row["environment_steps"] <= report.first_stage_steps]
assert len(stage_curve) == 30 and report.early_return(stage_curve) == report.early_return(whole_curve) == 15.5
finished = {("scratch", "hardcore"): [(1, {"whole": 1}, whole_curve)]}
stages = {("scratch", "hardcore"): [(0, {}, stage_curve), (1, {}, stage_curve)]}
compared = report.comparison_runs(finished, stages)
assert [(seed, whole) for seed, _, _, whole in compared[("scratch", "hardcore")]] == [(0, False), (1, True)]
assert report.early_returns(compared)[("scratch", "hardcore")] == [15.5, 15.5]
assert "| hardcore | SAC from scratch | 2 of 3 (1) | 15.5 ± 0.0 |" in \
    report.sac_comparison_table(compared, report.early_returns(compared))
with tempfile.TemporaryDirectory() as d:
    stage = os.path.join(d, "sac", "scratch_hardcore_s2", "first_300k")
    os.makedirs(stage)
    with open(os.path.join(stage, "curve.csv"), "w") as f:
        f.write("environment_steps,mean_return\n" + "".join(f"{9984 * i},{i}\n" for i in range(1, 31)))
    for steps in (report.first_stage_steps, 309504):
        with open(os.path.join(stage, "evaluation.json"), "w") as f:
            json.dump({"environment_steps": steps}, f)
        report.data = d
        if steps == report.first_stage_steps:
            read = report.sac_runs("first_300k")[("scratch", "hardcore")]
            assert [seed for seed, _, _ in read] == [2] and report.early_return(read[0][2]) == 15.5
            assert report.sac_runs() == {}  # a stage is not a finished run
        else:
            result = subprocess.run([sys.executable, str(script), d, os.path.join(d, "results.md")],
                                    capture_output=True, text=True)
            assert result.returncode == 1 and result.stderr.strip() == (
                f"using-skills-report: {stage}/evaluation.json: environment_steps 309504, "
                "expected a first stage's 299520"), result.stderr
print("report_statistics: ok")
