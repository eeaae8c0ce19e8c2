#!/usr/bin/env python3
"""Models the paper's ROEL run (24 iterations, 6 active pairs, 40 DADS steps per pair per
iteration, reproduction every 3, transfer every 8, PATA-EC) on R MPI ranks from measured job
costs (docs/benchmarks.md, "Across ranks (MPI)").

  scripts/mpi-model.py --step 2.54 --cell 0.3 --state-mb 17.3 --serialize 0.17 --deserialize 0.39
  scripts/mpi-model.py --lanes 2 --step 1.55 --cell 0.21 ...   # ranks of 2 cores each (lanes)

Jobs of one batch are scheduled largest first onto R ranks; a batch costs its makespan (list
scheduling of equal-sized jobs: ceil(jobs / R) rounds). Rank 0 serializes every distinct agent
of a batch once (serially), and a worker loads each agent state it has not cached.
"""
import argparse, math

p = argparse.ArgumentParser()
p.add_argument("--step", type=float, required=True, help="seconds per DADS training step")
p.add_argument("--cell", type=float, required=True, help="seconds per evaluation cell (score)")
p.add_argument("--state-mb", type=float, default=17.3, help="agent state size (MB)")
p.add_argument("--serialize", type=float, default=0.17, help="seconds to serialize one agent state")
p.add_argument("--deserialize", type=float, default=0.39, help="seconds to load one agent state")
p.add_argument("--network-gbps", type=float, default=10.0, help="rank 0's link (Gbit/s)")
p.add_argument("--ranks", type=int, nargs="*", default=[1, 2, 6, 28, 224])
p.add_argument("--lanes", type=int, default=1,
               help="lanes per rank (cores each rank's job uses); --step and --cell are the costs at that many lanes")
a = p.parse_args()

ITER, PAIRS, STEPS, CHILDREN, ADMITTED = 24, 6, 40, 3, 3
def rounds(jobs, r): return math.ceil(jobs / r)
def send(states, r):  # rank 0 serializes, then ships; workers load in parallel
    if r == 1: return 0.0
    return states * a.serialize + states * a.state_mb * 8e-3 / a.network_gbps + a.deserialize

def run(r):
    t = {"optimize": 0.0, "reproduce": 0.0, "transfer": 0.0}
    archive = 0
    active = 1
    for it in range(ITER):
        if it > 0 and it % 3 == 0:  # reproduction
            children = CHILDREN * active
            pop = active + archive
            t["reproduce"] += rounds(children, r) * a.cell + send(active, r)            # minimal criterion
            cells = (pop + children) * pop                                             # PATA-EC
            t["reproduce"] += rounds(cells, r) * a.cell + send(pop, r)
            for k in range(ADMITTED):                                                  # initial agents
                tune = active + k
                t["reproduce"] += (rounds(tune, r) * (a.step + a.cell) if r < 2 * tune
                                   else a.step + a.cell) + send(tune, r)
            new = active + ADMITTED
            archive += max(0, new - PAIRS)
            active = min(PAIRS, new)
        t["optimize"] += rounds(active, r) * STEPS * a.step + send(active, r)
        if active > 1 and it % 8 == 0:  # transfer: direct cells, then ≤ n(n−1) fine-tunes
            n = active * (active - 1)
            t["transfer"] += rounds(n, r) * a.cell + rounds(n, r) * (a.step + a.cell) + send(active, r)
    return t

base = sum(run(1).values())
print(f"model: step {a.step} s, cell {a.cell} s, agent state {a.state_mb} MB")
print(f"model: {a.lanes} lane(s) per rank")
print("| ranks × lanes = cores | optimize (h) | reproduce (h) | transfer (h) | total (h) | speedup |")
print("|---|---|---|---|---|---|")
for r in a.ranks:
    t = run(r)
    total = sum(t.values())
    print(f"| {r} × {a.lanes} = {r * a.lanes} | {t['optimize']/3600:.2f} | {t['reproduce']/3600:.3f} | {t['transfer']/3600:.3f} | "
          f"{total/3600:.2f} | {base/total:.1f}× |")
crit = ITER * STEPS * a.step
print(f"critical path: {ITER} iterations × {STEPS} sequential steps of one pair = {crit/3600:.2f} h")
