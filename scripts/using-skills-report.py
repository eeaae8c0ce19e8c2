#!/usr/bin/env python3
"""#19 item 4: the tables of docs/results.md's "Using the skills", from the files under
docs/data/using_skills/ (nothing else is read):

- plan/<agent>_<terrain>/plan.json (`roel plan`, scripts/plan-runs.sh): planning over skills with
  the skill dynamics against the best single skill held for whole episodes;
- sac/<kind>_<terrain>_s<seed>/{evaluation.json,curve.csv} (`roel sac`, scripts/sac-comparison.sh):
  `roel sac`'s goal from scratch (issue 19 item 1: each seed's final return), and SAC from scratch
  against SAC fine-tuning DADS' and ROEL's selected skills; a run that has not
  finished has no evaluation.json there and is counted as missing. A 2M-step run's first stage,
  sac/<name>/first_300k/ (scripts/sac-comparison.sh), stands in for it in the comparison, which
  reads a run's first 300k steps only; nothing else reads a stage. Their curves (mean ± SD over the
  seeds in) go to DATA_DIR/sac_curves/<terrain>.tsv and img/using_skills_sac_<terrain>.png beside the page,
  and each method's mean evaluation return over the fine-tuning budget is set against scratch's and
  the fine-tuned ROEL skill's against the fine-tuned DADS skill's (exact permutation tests over seeds),
  per terrain and over the three terrains at once (a stratified test);
- sac_last_chunk/<name>.tsv (scripts/sac-last-chunk.sh): a finished run's last learning-curve chunk
  replayed one training step at a time, with the policy's evaluations after each.

Each table is written between its markers in docs/results.md (<!-- using-skills-NAME:begin -->
... <!-- using-skills-NAME:end -->), so the page's numbers are this script's.
Usage: scripts/using-skills-report.py [DATA_DIR] [RESULTS_MD]
"""
import collections
import csv
import itertools
import json
import math
import os
import re
import subprocess
import sys

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
data = os.path.join(here, "docs", "data", "using_skills")  # the defaults; main() takes the arguments
page = os.path.join(here, "docs", "results.md")
terrains = ["normal", "out_of_sample", "hardcore"]
terrain_names = {"normal": "gym's normal", "out_of_sample": "the paper's out-of-sample", "hardcore": "gym's hardcore"}
agents = {"dads": "DADS", "roel": "ROEL"}
kinds = {"scratch": "SAC from scratch", "ft_dads": "fine-tuned DADS skill", "ft_roel": "fine-tuned ROEL skill"}
seeds = [0, 1, 2]
thresholds = ["0", "100", "200", "300"]
goal_return = 300  # issue 19's goal for `roel sac` from scratch: "solved" in SB3 zoo's sense
goal_steps = 500032  # within SB3 zoo's 500k environment steps (the nearest multiple of 64 above)
# The directories' suffixes of scripts/plan-runs.sh's two planner settings (the defaults, and 2 skills
# of 25 steps); each plan.json names its own horizons.
planner_suffixes = ["", "_horizons_2x25"]
walker_time_limit = 2000  # `roel plan`'s walker: POET's time limit (BipedalWalker's default options)


def write_whole(path, text):
    """Writes `path` whole or leaves the old file: a crash mid-write never leaves half of it."""
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)


def mean_sd(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, sd


def plan_row(label, terrain, d):
    """One row of plan_table from a plan.json."""
    mpc, single, planner = d["mpc"], d["single_skill"], d["planner"]
    best = single["best"]
    limit = d["max_steps"] or walker_time_limit
    m, s = mean_sd(mpc["displacements"])
    bm, bs = mean_sd(best["displacements"])
    whole = sum(1 for n in mpc["lengths"] if n >= limit)
    best_whole = sum(1 for n in best["lengths"] if n >= limit)
    chosen = collections.Counter(z for episode in mpc["skills_chosen"] for z in episode)
    most, times = chosen.most_common(1)[0]
    ratio = m / bm if bm != 0 else float("nan")
    return (f"| {label} | {terrain} | {planner['planning_horizon']} × {planner['primitive_horizon']} | "
            f"{m:.2f} ± {s:.2f} | {whole} of {len(mpc['lengths'])} | {most} ({times / sum(chosen.values()):.0%}) | "
            f"{single['mean_displacement_per_skill'][most]:.2f} | {single['best_skill']} | "
            f"{bm:.2f} ± {bs:.2f} | {best_whole} of {len(best['lengths'])} | {ratio:.2f} |")


def plan_table():
    rows = ["| agent | terrain | planner: skills ahead × steps each | MPC: mean distance (m) ± SD | MPC episodes without a fall | "
            "skill MPC executed most (share of its choices) | that skill held alone: mean distance (m) | best single skill | "
            "its mean distance (m) ± SD | its episodes without a fall | MPC / best skill |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for agent, label in agents.items():
        for terrain in terrains:
            for suffix in planner_suffixes:
                name = f"{agent}_{terrain}{suffix}"
                path = os.path.join(data, "plan", name, "plan.json")
                if not os.path.exists(path):
                    rows.append(f"| {label} | {terrain} | (not run: plan/{name}/) | | | | | | | | |")
                    continue
                with open(path) as f:
                    rows.append(plan_row(label, terrain, json.load(f)))
    return "\n".join(rows)


def sac_runs(stage=""):
    """{(kind, terrain): [(seed, evaluation, curve rows)]} for the finished runs, or with `stage`
    "first_300k" for the 2M-step runs' finished first stages."""
    runs = {}
    for kind in kinds:
        for terrain in terrains:
            for seed in seeds:
                d = os.path.join(data, "sac", f"{kind}_{terrain}_s{seed}", stage)
                if not os.path.exists(os.path.join(d, "evaluation.json")):
                    continue
                with open(os.path.join(d, "evaluation.json")) as f:
                    evaluation = json.load(f)
                if stage and evaluation["environment_steps"] != first_stage_steps:
                    sys.exit(f"using-skills-report: {d}/evaluation.json: environment_steps "
                             f"{evaluation['environment_steps']}, expected a first stage's {first_stage_steps}")
                with open(os.path.join(d, "curve.csv")) as f:
                    curve = [{k: float(v) if v else math.nan for k, v in row.items()} for row in csv.DictReader(f)]
                runs.setdefault((kind, terrain), []).append((seed, evaluation, curve))
    return runs


def duration(text):
    """Seconds of a progress line's duration ("1h18m", "12m43s", "48.5s")."""
    units = {"h": 3600, "m": 60, "s": 1}
    return sum(float(v) * units[u] for v, u in re.findall(r"([0-9.]+)([hms])", text))


def wall_seconds(name):
    """A run's wall time from its log, summed over the sessions it ran in: each session's time at its
    last curve point (a resumed run goes on from there, so the time after it was work done again), or
    at the end, what the last session's summary line says."""
    path = os.path.join(data, "sac", name, f"{name}.log")
    if not os.path.exists(path):
        return None
    total, last = 0.0, 0.0
    with open(path) as f:
        for line in f:
            if re.match(r"SAC (on|fine-tuning on) ", line):  # a session starts
                total, last = total + last, 0.0
            elif m := re.search(r"\| (\S+) elapsed", line):
                last = duration(m.group(1))
            elif m := re.search(r"\(([0-9.]+) s this session\)", line):
                last = float(m.group(1))
    return total + last


def relapse(curve):
    """(points below 0, points) of a learning curve after its first point at or above the goal's
    return: how often a policy that had walked falls in all or most of an evaluation's episodes
    again ((0, 0) if it never reached the goal)."""
    first = next((i for i, row in enumerate(curve) if row["mean_return"] >= goal_return), len(curve))
    after = [row["mean_return"] for row in curve[first + 1:]]
    return sum(r < 0 for r in after), len(after)


def last_chunk_table(runs):
    """For each run replayed by scripts/sac-last-chunk.sh (DATA/sac_last_chunk/<name>.tsv): the
    policy's evaluations after each training step of its last learning-curve chunk, after the
    checkpoint's own point on the run's curve (`runs`: sac_runs())."""
    curves = {f"{kind}_{terrain}_s{seed}": curve for (kind, terrain), done in runs.items() for seed, _, curve in done}
    directory = os.path.join(data, "sac_last_chunk")
    names = sorted(f[:-4] for f in os.listdir(directory) if f.endswith(".tsv")) if os.path.isdir(directory) else []
    rows = ["| run | training steps after its last chunk's checkpoint | environment steps | evaluation (10 episodes) ± SD | "
            "final evaluation ± SD | its episodes at or above 300 |", "|---|---|---|---|---|---|"]
    for name in names:
        with open(os.path.join(directory, name + ".tsv")) as f:
            replayed = list(csv.DictReader(f, delimiter="\t"))
        before = [r for r in curves.get(name, []) if r["environment_steps"] < int(replayed[0]["environment_steps"])]
        if before:
            rows.append(f"| {name} | 0 (the checkpoint) | {before[-1]['environment_steps'] / 1000:.2f}k | "
                        f"{before[-1]['mean_return']:.1f} ± {before[-1]['sd_return']:.1f} | | |")
        for row in replayed:
            rows.append(f"| {name} | {row['steps_after_checkpoint']} | {int(row['environment_steps']) / 1000:.2f}k | "
                        f"{float(row['eval_mean']):.1f} ± {float(row['eval_sd']):.1f} | "
                        f"{float(row['final_mean']):.1f} ± {float(row['final_sd']):.1f} | "
                        f"{row['final_episodes_at_or_above_300']} of {row['final_episodes']} |")
    return "\n".join(rows) if names else "(no run replayed yet)"


def sac_table(runs):
    rows = ["| terrain | method | seeds finished | steps to return 0 | to 100 | to 200 | to 300 | "
            f"final return (100 episodes), mean ± SD over seeds | evaluation points below 0 after the first at {goal_return}, "
            "all seeds | wall time, mean over seeds |",
            "|---|---|---|---|---|---|---|---|---|---|"]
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
            # One seed has no spread to show: its return and the count, not "± 0.0".
            final_cell = ("" if not final else f"{final[0]:.1f} (one seed)" if len(final) == 1
                          else "{:.1f} ± {:.1f}".format(*mean_sd(final)))
            walls = [w for w in (wall_seconds(f"{kind}_{terrain}_s{seed}") for seed, _, _ in done) if w is not None]
            wall_cell = f"{sum(walls) / len(walls) / 3600:.1f} h ({len(walls)} of {len(done)} logs)" if walls else ""
            relapses = [relapse(c) for _, _, c in done]
            relapse_cell = (f"{sum(r for r, _ in relapses)} of {sum(n for _, n in relapses)}"
                            if done else "")
            rows.append(f"| {terrain} | {label} | {len(done)} of {len(seeds)} | " + " | ".join(cells) +
                        f" | {final_cell} | {relapse_cell} | {wall_cell} |")
    return "\n".join(rows)


def goal_table(runs):
    """Issue 19 item 1, one row per scratch run on gym's normal and hardcore terrains: its final
    return over 100 evaluation episodes, how many of them reached the goal, when its 10-episode
    evaluation first did, and its wall time; then how many finished seeds met the goal on normal
    terrain (final mean return at or above it within goal_steps), and on hardcore, which has no
    goal but 2M steps ("as far as it gets"), how far the finished seeds got: the best final return
    and how far short of the goal's it is, and the mean over them."""
    rows = [f"| terrain | seed | environment steps | final return (100 episodes) ± SD over them | "
            f"those episodes at or above {goal_return} | first evaluation (10 episodes) at or above {goal_return} | "
            "wall time |", "|---|---|---|---|---|---|---|"]
    for terrain in ("normal", "hardcore"):
        done = {seed: e for seed, e, _ in runs.get(("scratch", terrain), [])}
        for seed in seeds:
            if seed not in done:
                rows.append(f"| {terrain} | {seed} | (not finished) | | | | |")
                continue
            e = done[seed]
            returns = e["final"]["returns"]
            m, sd = e["final"]["mean_return"], e["final"]["sd_return"]  # as the run's log says them
            reached = e["thresholds"][str(goal_return)]
            wall = wall_seconds(f"scratch_{terrain}_s{seed}")
            rows.append(f"| {terrain} | {seed} | {e['environment_steps'] / 1000:.0f}k | {m:.1f} ± {sd:.1f} | "
                        f"{sum(r >= goal_return for r in returns)} of {len(returns)} | "
                        f"{'not reached' if reached is None else f'{reached / 1000:.0f}k'} | "
                        f"{'' if wall is None else f'{wall / 3600:.1f} h'} |")
        if terrain == "normal":
            met = [e for e in done.values()
                   if e["environment_steps"] <= goal_steps and e["final"]["mean_return"] >= goal_return]
            verdicts = [f"On normal terrain, {len(met)} of the {len(done)} finished seeds (of {len(seeds)}) have a "
                        f"final return over 100 episodes at or above {goal_return} within {goal_steps // 1000}k "
                        "environment steps."]
        elif done:
            # Hardcore has no budget to meet, only "as far as it gets": how far the finished runs got.
            finals = [done[seed]["final"]["mean_return"] for seed in seeds if seed in done]
            best = max(finals)
            short = f", {goal_return - best:.1f} short of {goal_return}" if best < goal_return else ""
            mean = f"; the mean over the {len(finals)} seeds is {sum(finals) / len(finals):.1f}" if len(finals) > 1 else ""
            verdicts.append(
                f"On hardcore terrain, {sum(f >= goal_return for f in finals)} of the {len(done)} finished seeds "
                f"(of {len(seeds)}) have a final return over 100 episodes at or above {goal_return}; the best "
                f"final return is {best:.1f}{short}{mean}.")
    return "\n".join(rows) + "\n\n" + " ".join(verdicts)


fine_tune_budget = 300032  # steps of a fine-tuning run (scripts/sac-comparison.sh); scratch runs go further
# A 2M-step run's first stage (scripts/sac-comparison.sh): its learning-curve points within the budget.
first_stage_steps = 299520
# The level at which the pooled test's verdict calls a difference shown, declared on 2026-12-24 with
# 8 of the 27 runs in (normal terrain only), before any out-of-sample or hardcore run had finished.
alpha = 0.05
# Whose skills each method starts from, as the verdict says it ("nothing": SAC from scratch).
starts_from = {"scratch": "nothing (SAC from scratch)", "ft_dads": "DADS' skills", "ft_roel": "ROEL's skills"}


def comparison_runs(runs, stages):
    """The runs the comparison reads: each finished run, and for a seed whose run has not finished,
    its first stage (`stages`: sac_runs("first_300k")), whose curve is the finished run's up to
    first_stage_steps, so it has the same early_return. Entries: (seed, evaluation, curve, whole),
    `whole` False for a stage."""
    out = {}
    for key in set(runs) | set(stages):
        done = {seed: (seed, e, c, True) for seed, e, c in runs.get(key, [])}
        for seed, e, c in stages.get(key, []):
            done.setdefault(seed, (seed, e, c, False))
        out[key] = [done[seed] for seed in sorted(done)]
    return out


def early_return(curve):
    """A run's mean evaluation return over its evaluation points within the fine-tuning budget: the
    area under its learning curve there, per step, so scratch and fine-tuning runs compare over the
    same steps, and a run that never reaches a threshold still counts."""
    ys = [row["mean_return"] for row in curve if row["environment_steps"] <= fine_tune_budget]
    return sum(ys) / len(ys)


def split_sums(a, b):
    """For every way to call len(a) of the pooled runs a + b 'a', the sum of those it calls 'a'."""
    pooled = a + b
    return [sum(pooled[i] for i in g) for g in itertools.combinations(range(len(pooled)), len(a))]


def permutation_p(a, b):
    """Exact two-sided permutation test of mean(a) − mean(b): of the ways to split the pooled runs into
    groups of len(a) and len(b), the fraction that differ at least as much (with 3 seeds each, the
    smallest p there is is 2/20 = 0.1)."""
    k, total = len(a), sum(a) + sum(b)
    observed = abs(sum(a) / k - sum(b) / len(b))
    differences = [abs(s / k - (total - s) / len(b)) for s in split_sums(a, b)]
    return sum(d >= observed - 1e-9 for d in differences), len(differences)


def stratified_p(strata):
    """Exact two-sided stratified permutation test over terrains. `strata`: per terrain, the runs
    (a, b) of the two methods. Statistic: the mean over terrains of (mean(a) − mean(b)) / SD of the
    terrain's pooled runs, so each terrain weighs the same whatever its scale of returns; labels
    are permuted within each terrain only, where the pooled SD does not change, so the test is
    exact (3 terrains of 3 seeds each: 20³ = 8000 splits). Returns the observed statistic and
    (extreme, total); a terrain whose runs are all equal counts as a difference of 0 and adds no
    splits."""
    observed, per_stratum = 0.0, []
    for a, b in strata:
        pooled, k = a + b, len(a)
        sd = mean_sd(pooled)[1]
        if sd == 0:
            continue
        total = sum(pooled)
        def standardized(s):
            return (s / k - (total - s) / len(b)) / sd
        observed += standardized(sum(a))
        per_stratum.append([standardized(s) for s in split_sums(a, b)])
    n = len(strata)
    extreme = sum(abs(sum(c)) >= abs(observed) - 1e-9 for c in itertools.product(*per_stratum))
    return observed / n, extreme, math.prod(len(x) for x in per_stratum)


def early_returns(compared):
    """(kind, terrain): the early_return of each seed in, for both comparison tables (`compared`:
    comparison_runs())."""
    return {(kind, terrain): [early_return(c) for _, _, c, _ in compared.get((kind, terrain), [])]
            for kind in kinds for terrain in terrains}


def pooled_comparison_table(early):
    """The three comparisons over all terrains at once (stratified_p), from the terrains where both
    methods have at least two finished seeds. `early`: early_returns(runs)."""
    rows = ["| comparison | terrains (seeds of each) | mean over terrains of the difference in mean evaluation "
            f"return over the first {fine_tune_budget // 1000}k steps, in SDs of the terrain's runs | permutation p |",
            "|---|---|---|---|"]
    for kind, other in (("ft_dads", "scratch"), ("ft_roel", "scratch"), ("ft_roel", "ft_dads")):
        strata, used = [], []
        for terrain in terrains:
            xs, ys = early[(kind, terrain)], early[(other, terrain)]
            if min(len(xs), len(ys)) >= 2:
                strata.append((xs, ys))
                used.append(f"{terrain} ({len(xs)}, {len(ys)})")
        label = f"{kinds[kind]} − {kinds[other]}"
        if not strata:
            rows.append(f"| {label} | none with two seeds of each yet | | |")
            continue
        statistic, extreme, total = stratified_p(strata)
        rows.append(f"| {label} | {', '.join(used)} | {statistic:+.2f} | {extreme}/{total} = {extreme / total:.3f} |")
    return "\n".join(rows) + "\n\n" + "\n".join(f"- {pooled_verdict(early, kind, other)}" for kind, other in
                                                  (("ft_roel", "ft_dads"), ("ft_roel", "scratch"), ("ft_dads", "scratch")))


def pooled_verdict(early, kind, other):
    """Issue 19's "say plainly" for one comparison, from the stratified test over all three terrains:
    given only once every terrain has all seeds of both methods, and a difference is called shown
    only at a two-sided p at or below alpha."""
    runs_in = sum(len(early[(k, t)]) for k in (kind, other) for t in terrains)
    question = f"Whether {starts_from[kind]} help more than {starts_from[other]}"
    if runs_in < 2 * len(terrains) * len(seeds):
        return f"{question} is not decided yet: {runs_in} of its {2 * len(terrains) * len(seeds)} runs are in."
    statistic, extreme, total = stratified_p([(early[(kind, t)], early[(other, t)]) for t in terrains])
    evidence = f"{statistic:+.2f} SDs, p = {extreme}/{total} = {extreme / total:.4g}"
    if extreme / total > alpha:
        return f"{question} is not shown: {evidence} > {alpha} over the three terrains."
    return (f"{starts_from[kind][0].upper()}{starts_from[kind][1:]} help {'more' if statistic > 0 else 'less'} than "
            f"{starts_from[other]}: {evidence} ≤ {alpha} over the three terrains.")


def sac_comparison_table(compared, all_early):
    """Per terrain and method, the mean evaluation return over the fine-tuning budget, and each
    fine-tuned method against scratch and ROEL's against DADS' (`compared`: comparison_runs(), for
    how many seeds are in at a first stage only; `all_early`: early_returns())."""
    rows = [f"| terrain | method | seeds in (at a 2M-step run's first stage) | mean evaluation return over the first {fine_tune_budget // 1000}k steps, "
            "mean ± SD over seeds | − SAC from scratch's (permutation p) | − fine-tuned DADS skill's (permutation p) |",
            "|---|---|---|---|---|---|"]
    for terrain in terrains:
        early = {kind: all_early[(kind, terrain)] for kind in kinds}
        for kind, label in kinds.items():
            xs = early[kind]
            cell = "" if not xs else f"{xs[0]:.1f} (one seed)" if len(xs) == 1 else "{:.1f} ± {:.1f}".format(*mean_sd(xs))
            against = []
            for other in ("scratch", "ft_dads"):
                ys = early[other]
                # Each fine-tuned method against scratch, and ROEL's against DADS'.
                if list(kinds).index(kind) <= list(kinds).index(other) or not xs or not ys:
                    against.append("")
                elif min(len(xs), len(ys)) == 1:
                    against.append(f"{mean_sd(xs)[0] - mean_sd(ys)[0]:+.1f} (one seed: no test)")
                else:
                    extreme, total = permutation_p(xs, ys)
                    against.append(f"{mean_sd(xs)[0] - mean_sd(ys)[0]:+.1f} (p = {extreme}/{total} = {extreme / total:.2f})")
            staged = sum(not whole for *_, whole in compared.get((kind, terrain), []))
            seeds_cell = f"{len(xs)} of {len(seeds)}" + (f" ({staged})" if staged else "")
            rows.append(f"| {terrain} | {label} | {seeds_cell} | {cell} | " + " | ".join(against) + " |")
    return "\n".join(rows)


def curve_figures(compared):
    """Per terrain, each method's evaluation return (mean ± SD over its seeds in, at the steps all
    of them have: a first stage's 300k while one is in only so far) against environment steps: a
    TSV under DATA/sac_curves/ and a PNG under docs/img/ drawn by gnuplot (`compared`:
    comparison_runs())."""
    made = []
    for terrain in terrains:
        series = {}
        for kind in kinds:
            done = compared.get((kind, terrain), [])
            if not done:
                continue
            common = set.intersection(*[{row["environment_steps"] for row in c} for _, _, c, _ in done])
            points = []
            for x in sorted(common):
                ys = [next(row["mean_return"] for row in c if row["environment_steps"] == x) for _, _, c, _ in done]
                points.append((x, *mean_sd(ys)))
            series[kind] = (len(done), points)
        if not series:
            continue
        tsv_dir = os.path.join(data, "sac_curves")
        os.makedirs(tsv_dir, exist_ok=True)
        tsv = os.path.join(tsv_dir, f"{terrain}.tsv")
        write_whole(tsv, "\n\n".join(
            f"# {kind}: {n} seeds; environment_steps mean_return sd_return\n" +
            "".join(f"{x:.0f}\t{m:.3f}\t{sd:.3f}\n" for x, m, sd in points)
            for kind, (n, points) in series.items()))
        png = os.path.join(os.path.dirname(os.path.abspath(page)), "img", f"using_skills_sac_{terrain}.png")
        os.makedirs(os.path.dirname(png), exist_ok=True)
        colors = {"scratch": "#636363", "ft_dads": "#08519c", "ft_roel": "#a63603"}
        plots = []
        for i, (kind, (n, _)) in enumerate(series.items()):
            c = colors[kind]
            plots.append(f"'{tsv}' index {i} using 1:($2-$3):($2+$3) with filledcurves fs transparent solid 0.2 "
                         f"lc rgb '{c}' notitle")
            seeds = f"{n} seed" + ("s" if n != 1 else "")
            plots.append(f"'{tsv}' index {i} using 1:2 with lines lw 2 lc rgb '{c}' title '{kinds[kind]} ({seeds})'")
        plots.append("300 with lines dt 2 lc rgb '#e6550d' title 'return 300'")
        script = "\n".join([
            "set terminal pngcairo size 900,500 font 'Sans,10'", f"set output '{png}.tmp'", "set key bottom right",
            "set grid", "set xlabel 'environment steps'", "set ylabel 'evaluation return (10 episodes)'",
            f"set title \"SAC on {terrain_names[terrain]} terrain: from scratch and fine-tuning a skill (mean ± SD over seeds)\"",
            "plot " + ", \\\n     ".join(plots)])
        subprocess.run(["gnuplot"], input=script, text=True, check=True)
        os.replace(png + ".tmp", png)
        made.append(os.path.relpath(png, os.path.dirname(os.path.abspath(page))))
    return made


def replace(text, name, body):
    begin, end = f"<!-- using-skills-{name}:begin -->", f"<!-- using-skills-{name}:end -->"
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        sys.exit(f"using-skills-report: {page} has no {begin} ... {end} markers")
    return pattern.sub(lambda _: begin + "\n" + body + "\n" + end, text)



def main():
    global data, page
    if len(sys.argv) > 1:
        data = sys.argv[1]
    if len(sys.argv) > 2:
        page = sys.argv[2]
    runs = sac_runs()
    compared = comparison_runs(runs, sac_runs("first_300k"))
    early = early_returns(compared)
    figures = curve_figures(compared)
    with open(page) as f:
        text = f.read()
    text = replace(text, "plan", "Generated by `scripts/using-skills-report.py` from docs/data/using_skills/plan/*/plan.json "
                   "(10 episodes per case; distance = last − first hull x; \"without a fall\" = the episode lasted its "
                   "whole time limit).\n\n" + plan_table())
    text = replace(text, "sac-goal", "Generated by `scripts/using-skills-report.py` from "
                   "docs/data/using_skills/sac/scratch_*/ (`evaluation.json`; wall time as in the table below).\n\n" +
                   goal_table(runs))
    text = replace(text, "sac", "Generated by `scripts/using-skills-report.py` from docs/data/using_skills/sac/*/ "
                   "(`evaluation.json`: steps to a return = the first evaluation point, 10 episodes, at or above it; "
                   "mean over the seeds that reached it; wall time: the run's `<name>.log`, summed over the sessions "
                   "it ran in, one thread beside the machine's other work: another lane, and at times builds and other runs, so a cost, not a speed measurement).\n\n" + sac_table(runs) + "\n\n" + sac_comparison_table(compared, early) + "\n\n" + pooled_comparison_table(early) +
                   "".join(f"\n\n![{os.path.basename(p)}]({p})" for p in figures))
    text = replace(text, "sac-last-chunk", "Generated by `scripts/using-skills-report.py` from "
                   "docs/data/using_skills/sac_last_chunk/*.tsv (`scripts/sac-last-chunk.sh`).\n\n" + last_chunk_table(runs))
    write_whole(page, text)
    print(f"using-skills-report: {page} updated ({sum(len(v) for v in runs.values())} SAC runs finished)")


if __name__ == "__main__":
    main()
