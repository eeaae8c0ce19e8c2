#!/usr/bin/env python3
"""#19 item 4: the tables of docs/results.md's "Using the skills", from the files under
docs/data/using_skills/ (nothing else is read):

- plan/<agent>_<terrain>/plan.json (`roel plan`, scripts/plan-runs.sh): planning over skills with
  the skill dynamics against the best single skill held for whole episodes;
- sac/<kind>_<terrain>_s<seed>/{evaluation.json,curve.csv} (`roel sac`, scripts/sac-comparison.sh):
  SAC from scratch against SAC fine-tuning DADS' and ROEL's selected skills; a run that has not
  finished has no directory and is counted as missing.

Each table is written between its markers in docs/results.md (<!-- using-skills-NAME:begin -->
... <!-- using-skills-NAME:end -->), so the page's numbers are this script's.
Usage: scripts/using-skills-report.py [DATA_DIR] [RESULTS_MD]
"""
import csv
import json
import math
import os
import re
import sys

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "docs", "data", "using_skills")
page = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "docs", "results.md")
terrains = ["normal", "out_of_sample", "hardcore"]
terrain_names = {"normal": "gym's normal", "out_of_sample": "the paper's out-of-sample", "hardcore": "gym's hardcore"}
agents = {"dads": "DADS", "roel": "ROEL"}
kinds = {"scratch": "SAC from scratch", "ft_dads": "fine-tuned DADS skill", "ft_roel": "fine-tuned ROEL skill"}
seeds = [0, 1, 2]
thresholds = ["0", "100", "200", "300"]
walker_time_limit = 2000  # `roel plan`'s walker: POET's time limit (BipedalWalker's default options)


def mean_sd(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, sd


def plan_table():
    rows = ["| agent | terrain | MPC: mean distance (m) ± SD | MPC episodes without a fall | best single skill | "
            "its mean distance (m) ± SD | its episodes without a fall | MPC / best skill |",
            "|---|---|---|---|---|---|---|---|"]
    for agent, label in agents.items():
        for terrain in terrains:
            path = os.path.join(data, "plan", f"{agent}_{terrain}", "plan.json")
            if not os.path.exists(path):
                rows.append(f"| {label} | {terrain} | (not run) | | | | | |")
                continue
            with open(path) as f:
                d = json.load(f)
            mpc, best = d["mpc"], d["single_skill"]["best"]
            limit = d["max_steps"] or walker_time_limit
            m, s = mean_sd(mpc["displacements"])
            bm, bs = mean_sd(best["displacements"])
            whole = sum(1 for n in mpc["lengths"] if n >= limit)
            best_whole = sum(1 for n in best["lengths"] if n >= limit)
            n = len(mpc["lengths"])
            ratio = m / bm if bm != 0 else float("nan")
            rows.append(f"| {label} | {terrain} | {m:.2f} ± {s:.2f} | {whole} of {n} | {d['single_skill']['best_skill']} | "
                        f"{bm:.2f} ± {bs:.2f} | {best_whole} of {len(best['lengths'])} | {ratio:.2f} |")
    return "\n".join(rows)


def sac_runs():
    """{(kind, terrain): [(seed, evaluation, curve rows)]} for the finished runs."""
    runs = {}
    for kind in kinds:
        for terrain in terrains:
            for seed in seeds:
                d = os.path.join(data, "sac", f"{kind}_{terrain}_s{seed}")
                if not os.path.exists(os.path.join(d, "evaluation.json")):
                    continue
                with open(os.path.join(d, "evaluation.json")) as f:
                    evaluation = json.load(f)
                with open(os.path.join(d, "curve.csv")) as f:
                    curve = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
                runs.setdefault((kind, terrain), []).append((seed, evaluation, curve))
    return runs


def sac_table(runs):
    rows = ["| terrain | method | seeds finished | steps to return 0 | to 100 | to 200 | to 300 | "
            "final return (100 episodes), mean ± SD over seeds |",
            "|---|---|---|---|---|---|---|---|"]
    for terrain in terrains:
        for kind, label in kinds.items():
            done = runs.get((kind, terrain), [])
            cells = []
            for t in thresholds:
                reached = [e["thresholds"][t] for _, e, _ in done if e["thresholds"][t] is not None]
                if not done:
                    cells.append("")
                elif not reached:
                    cells.append(f"not reached (0 of {len(done)})")
                else:
                    m, _ = mean_sd(reached)
                    cells.append(f"{m / 1000:.0f}k ({len(reached)} of {len(done)})")
            final = [e["final"]["mean_return"] for _, e, _ in done]
            final_cell = "" if not final else "{:.1f} ± {:.1f}".format(*mean_sd(final))
            rows.append(f"| {terrain} | {label} | {len(done)} of {len(seeds)} | " + " | ".join(cells) +
                        f" | {final_cell} |")
    return "\n".join(rows)


def replace(text, name, body):
    begin, end = f"<!-- using-skills-{name}:begin -->", f"<!-- using-skills-{name}:end -->"
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        sys.exit(f"using-skills-report: {page} has no {begin} ... {end} markers")
    return pattern.sub(lambda _: begin + "\n" + body + "\n" + end, text)


runs = sac_runs()
with open(page) as f:
    text = f.read()
text = replace(text, "plan", "Generated by `scripts/using-skills-report.py` from docs/data/using_skills/plan/*/plan.json "
               "(10 episodes per case; distance = last − first hull x; \"without a fall\" = the episode lasted its "
               "whole time limit).\n\n" + plan_table())
text = replace(text, "sac", "Generated by `scripts/using-skills-report.py` from docs/data/using_skills/sac/*/ "
               "(`evaluation.json`: steps to a return = the first evaluation point, 10 episodes, at or above it; "
               "mean over the seeds that reached it).\n\n" + sac_table(runs))
with open(page, "w") as f:
    f.write(text)
print(f"using-skills-report: {page} updated ({sum(len(v) for v in runs.values())} SAC runs finished)")
