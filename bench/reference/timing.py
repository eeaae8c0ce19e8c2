"""Shared timing for the PyTorch references: warm up, then the mean over repeated batches of
calls, in seconds per call — the statistic of Google Benchmark's real time per iteration (the
mean of one run), so both sides of docs/benchmarks.md's table use the same one. With --cpu on
the command line, process CPU seconds instead of wall seconds (Google Benchmark's CPU column:
the fairer figure when the machine is shared)."""
import sys
import time

CLOCK = time.process_time if "--cpu" in sys.argv else time.perf_counter


def time_per_iteration(fn, min_seconds=0.5, repeats=5):
    for _ in range(3):
        fn()
    # Calibrate a batch size that runs for about min_seconds / repeats.
    n = 1
    while True:
        start = CLOCK()
        for _ in range(n):
            fn()
        elapsed = CLOCK() - start
        if elapsed > min_seconds / repeats or n > 1_000_000:
            break
        n *= 2
    samples = []
    for _ in range(repeats):
        start = CLOCK()
        for _ in range(n):
            fn()
        samples.append((CLOCK() - start) / n)
    return sum(samples) / len(samples)
