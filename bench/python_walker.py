"""Walker steps per second from Python: roel.BipedalWalker one call per step, and
roel.VectorBipedalWalker with N walkers per call (1 and 2 threads; at N = 256 the Python call is
spread over so many steps that the row is the C++ loop's own rate). Uniform random actions in
[-1, 1]^4 drawn beforehand; episodes reset when they end (the vectorised walker autoresets).
Prints a Markdown table for docs/benchmarks.md with the load average it ran under.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_walker.py [--steps N] [--repeats R]
"""
import argparse
import os
import time

import numpy as np

import roel


def single(steps, encoding):
    env = roel.BipedalWalker(encoding=encoding, seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 4)).astype(np.float32)
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def vector(steps, encoding, n, threads):
    env = roel.VectorBipedalWalker(n, encoding=encoding, seed=0, threads=threads)
    calls = max(1, steps // n)
    actions = np.random.default_rng(0).uniform(-1, 1, (calls, n, 4)).astype(np.float32)
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return calls * n / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40000, help="walker steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="measurements per row (the best is shown)")
    args = parser.parse_args()
    rows = []
    for encoding in ("flat", "hardcore"):
        rows.append((f"`roel.BipedalWalker`, {encoding}", "1 per call", 1, lambda e=encoding: single(args.steps, e)))
        for n, threads in ((16, 1), (256, 1), (16, 2), (256, 2)):
            rows.append((f"`roel.VectorBipedalWalker({n}, threads={threads})`, {encoding}", f"{n} per call", threads,
                         lambda e=encoding, n=n, t=threads: vector(args.steps, e, n, t)))
    load_before = os.getloadavg()[0]
    print("| walker | walkers | threads | steps/s (best of %d) | × gym (4.0–4.5 k) |" % args.repeats)
    print("|---|---|---|---|---|")
    for name, walkers, threads, measure in rows:
        best = max(measure() for _ in range(args.repeats))
        print(f"| {name} | {walkers} | {threads} | {best:,.0f} | {best / 4500:.1f}–{best / 4000:.1f}× |")
    print(f"\nLoad average (1 min) {load_before:.2f} before, {os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores; "
          f"roel {roel.__version__}, numpy {np.__version__}.")


if __name__ == "__main__":
    main()
