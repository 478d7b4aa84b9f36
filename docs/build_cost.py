#!/usr/bin/env python3
"""What each direct dependency costs a cold build: the compile time (CPU seconds, from
cargo's --timings report) of every crate that only it brings in, and of the crates that
several direct dependencies share.

    CARGO_TARGET_DIR=T cargo build --release --locked --all-targets --timings   # cold
    python3 docs/build_cost.py T/cargo-timings/cargo-timing.html
"""
import json
import re
import subprocess
import sys
from collections import defaultdict


def unit_seconds(report):
    """CPU seconds per crate name, every unit (lib, build script, test, …) summed."""
    text = open(report, encoding="utf-8").read()
    units = json.loads(re.search(r"const UNIT_DATA = (\[.*?\]);\n", text, re.S).group(1))
    seconds = defaultdict(float)
    for u in units:
        seconds[u["name"]] += u["duration"]
    return seconds


def reach():
    """For every crate of the build graph, the direct dependencies of ours that reach it."""
    meta = json.loads(subprocess.check_output(["cargo", "metadata", "--locked", "--format-version", "1"]))
    name = {p["id"]: p["name"] for p in meta["packages"]}
    nodes = {n["id"]: n for n in meta["resolve"]["nodes"]}
    root = next(i for i, n in name.items() if n == "covert-twin")
    by = defaultdict(set)
    for dep in nodes[root]["deps"]:
        top, stack, seen = name[dep["pkg"]], [dep["pkg"]], set()
        while stack:
            i = stack.pop()
            if i in seen:
                continue
            seen.add(i)
            by[name[i]].add(top)
            stack.extend(d["pkg"] for d in nodes[i]["deps"])
    return by


# Direct dependencies that come and go together, counted as one, by the label of each group.
TOGETHER = {
    "rerun, re_log_encoding, re_protos, sha2 (feature `record`)": ("rerun", "re_log_encoding", "re_protos", "sha2"),
    "rand, rand_chacha, rand_distr": ("rand", "rand_chacha", "rand_distr"),
}
GROUPS = {dep: label for label, deps in TOGETHER.items() for dep in deps}

def main():
    seconds = unit_seconds(sys.argv[1])
    by = reach()
    own = defaultdict(float)
    for crate, s in seconds.items():
        tops = {GROUPS.get(t, t) for t in by.get(crate, ())}
        if crate == "covert-twin":
            key = "covert-twin itself (lib, bin, tests, examples)"
        elif len(tops) == 1:
            key = next(iter(tops))
        else:
            key = "shared: " + ", ".join(sorted(tops)) if len(tops) <= 3 else f"shared by {len(tops)} of them"
        own[key] += s
    total = sum(seconds.values())
    print(f"| direct dependency | CPU s | share |\n|---|---:|---:|")
    for key, s in sorted(own.items(), key=lambda kv: -kv[1]):
        if s >= 0.01 * total:
            print(f"| {key} | {s:.0f} | {100 * s / total:.0f} % |")
    rest = sum(s for s in own.values() if s < 0.01 * total)
    print(f"| the rest (each < 1 %) | {rest:.0f} | {100 * rest / total:.0f} % |")
    print(f"| all {len(seconds)} crates | {total:.0f} | 100 % |")


if __name__ == "__main__":
    main()
