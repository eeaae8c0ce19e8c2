#!/usr/bin/env python3
"""The layout rules of include/roel (docs/architecture.md, "Areas"), checked from the sources:
every folder is a namespace — a header in include/roel/<folder>/ opens only roel::<folder>
(core/ and the top-level headers: roel) and namespaces nested in it — and folders include one
another without a cycle. Prints each violation with its file and line; exit 1 if any."""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1] / "include/roel"
problems = []
edges = {}  # folder -> {folder it includes: first file:line that does}
opening = re.compile(r"^namespace\s+([A-Za-z_:]+)\s*\{")
closing = re.compile(r"^\}\s*// namespace")  # clang-format's closing comment
include = re.compile(r'^#include\s+"roel/([a-z_]+)/')
for header in sorted(root.rglob("*.hpp")):
    rel = header.relative_to(root)
    folder = rel.parts[0] if len(rel.parts) > 1 else None
    expected = "roel" if folder in (None, "core") else f"roel::{folder}"
    depth = 0  # namespaces open at this line; those opened inside the file's own are nested in it
    for number, line in enumerate(header.read_text().splitlines(), 1):
        m = opening.match(line)
        if m:
            if depth == 0 and m.group(1) != expected:
                problems.append(f"{rel}:{number}: opens namespace {m.group(1)}, expected {expected} (the folder's)")
            depth += 1
        elif closing.match(line):
            depth -= 1
        m = include.match(line)
        if m and folder is not None and m.group(1) != folder:
            edges.setdefault(folder, {}).setdefault(m.group(1), f"{rel}:{number}")
# A cycle among folders: depth-first search, reporting the include that closes it.
state = {}
def visit(folder, path):
    state[folder] = "open"
    for other, where in sorted(edges.get(folder, {}).items()):
        if state.get(other) == "open":
            cycle = path[path.index(other):] + [other]
            problems.append(f"{where}: include cycle between folders: {' -> '.join(cycle)}")
        elif other not in state:
            visit(other, path + [other])
    state[folder] = "done"
for folder in sorted(edges):
    if folder not in state:
        visit(folder, [folder])
for p in problems:
    print(p)
if problems:
    sys.exit(1)
print(f"layout: {len(list(root.rglob('*.hpp')))} headers, every folder its namespace, folder includes acyclic")
