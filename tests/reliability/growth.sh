#!/usr/bin/env bash
# What a long run grows: a small ROEL run (roel_crash_run: POET + DADS on PointMass, up to 3
# active pairs, an archive that keeps growing) for ITERATIONS iterations in one process, one line
# every EVERY iterations: pairs, resident memory, and the run directory by part. Prints a
# Markdown table and the growth per iteration and per archived pair over the second half, which
# docs/reliability.md quotes.
#   growth.sh CRASH_RUN WORK_DIR [ITERATIONS=400] [EVERY=50]
set -euo pipefail
crash_run=$1
work=$2
iterations=${3:-400}
every=${4:-50}
rm -rf "$work"
mkdir -p "$work"
start=$(date +%s)
"$crash_run" --run-dir "$work/run" --iterations "$iterations" --growth "$every" > "$work/growth.jsonl"
echo "growth: $iterations iterations in $(( $(date +%s) - start )) s"
python3 - "$work/growth.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("| iteration | active | archived | resident memory (MiB) | heap in use (MiB) | run directory (KiB) | kept checkpoints | one checkpoint (KiB) | metrics.jsonl (KiB) |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['iteration']} | {r['active']} | {r['archived']} | {r['rss_kib']/1024:.1f} | {r['heap_in_use_kib']/1024:.1f} | {r['run_dir_bytes']/1024:.0f} | "
          f"{r['checkpoints_kept']} | {r['checkpoint_bytes']/1024:.0f} | {r['metrics_bytes']/1024:.0f} |")
a, b = rows[len(rows) // 2], rows[-1]
di = b['iteration'] - a['iteration']
da = b['archived'] - a['archived']
print()
print(f"second half (iterations {a['iteration']}–{b['iteration']}): per iteration "
      f"memory {(b['rss_kib'] - a['rss_kib']) / di:.1f} KiB, run directory {(b['run_dir_bytes'] - a['run_dir_bytes']) / di / 1024:.2f} KiB, "
      f"metrics.jsonl {(b['metrics_bytes'] - a['metrics_bytes']) / di / 1024:.2f} KiB; "
      + (f"per archived pair: memory {(b['rss_kib'] - a['rss_kib']) / da:.0f} KiB (heap in use {(b['heap_in_use_kib'] - a['heap_in_use_kib']) / da:.0f} KiB), checkpoint {(b['checkpoint_bytes'] - a['checkpoint_bytes']) / da / 1024:.1f} KiB"
         if da > 0 else "no pair archived"))
PY
