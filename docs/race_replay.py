"""Replays rules of the race of the starts offline, from plans run with every start to its end.

    python3 docs/race_replay.py BIN [--seeds 6] [--work DIR] [--scenes A,B]

A start's iterations are its own: the race only decides when a start stops, never what it
plans (bsca.rs). So one `--no-race` plan per draw gives every start's whole history, and any
rule can be replayed on it exactly: which start wins, at what mAEE, and what the plan's wall
would have been (each outer iteration's running starts packed on 2 threads, longest first, as
bsca's queue does). For each of the draws guard's scenes (docs/draws_guard.py: the UEs of
paper_drawn_ues, small and campus drawn by `ues.seed` = 1 … SEEDS) and for the committed
paper and paper_eps003 scenes, JTCD, CD and TD are planned once with `--no-race` (the
progress lines kept in WORK/*.log, reused when present), then every rule below is replayed
and compared with today's rule: the geometric mean and least ratio of the winner's mAEE, and
the wall against today's, per scene and scheme.
"""
import argparse
import collections
import math
import os
import re
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCHEMES = ["jtcd", "cd", "td"]
THREADS = 2


def scenes(args):
    """(name, scene text) of every draw and committed scene."""
    from draws_guard import drawn  # docs/draws_guard.py, beside this file

    out = []
    for name in args.scenes.split(","):
        text = drawn(name)
        at = text.index("seed = 1", text.index("[ues]"))
        for seed in range(1, args.seeds + 1):
            out.append((f"{name}_{seed}", text[:at] + f"seed = {seed}" + text[at + len("seed = 1"):]))
    for name in ["paper", "paper_eps003"]:
        with open(os.path.join(ROOT, "scenes", name + ".toml")) as f:
            out.append((name, f.read()))
    return out


def unraced(binary, work, name, text, scheme):
    """The progress log of one `--no-race` plan (run once, then reused)."""
    log = os.path.join(work, f"{name}.{scheme}.log")
    if not (os.path.exists(log) and ("wrote" in open(log).read() or "error" in open(log).read())):
        path = os.path.join(work, name + ".toml")
        with open(path, "w") as f:
            f.write(text)
        with open(log, "w") as f:
            subprocess.run([binary, "plan", path, "--scheme", scheme, "--no-race", "--out", os.path.join(work, f"{name}.{scheme}.plan.json")], stdout=f, stderr=f)
    return log


def parse(log):
    """{start: (initial mAEE, [mAEE after each iteration], {iteration: seconds})}."""
    starts = {}
    for line in open(log):
        if m := re.match(r"\[start (\d+)\] \w+: .*, initial mAEE ([\d.]+) bits/J", line):
            starts[int(m[1])] = (float(m[2]), [], collections.defaultdict(float))
        elif m := re.match(r"\[start (\d+)\] iteration (\d+) done: mAEE ([\d.]+)", line):
            starts[int(m[1])][1].append(float(m[3]))
        elif m := re.match(r"\[start (\d+)\] iteration (\d+): .* in ([\d.]+) s", line):
            starts[int(m[1])][2][int(m[2])] += float(m[3])
        elif m := re.match(r"\[start (\d+)\] failed", line):
            starts.pop(int(m[1]), None)
    return starts


def replay(starts, stop):
    """The winner's mAEE and the wall under `stop(iteration, before, now, leader)`."""
    current = {k: v[0] for k, v in starts.items()}
    done = {k: not v[1] for k, v in starts.items()}
    wall, it = 0.0, 0
    while not all(done.values()):
        it += 1
        running = [k for k in starts if not done[k]]
        loads = [0.0] * THREADS
        for t in sorted((starts[k][2][it] for k in running), reverse=True):
            loads[loads.index(min(loads))] += t
        wall += max(loads)
        for k in running:
            current[k] = starts[k][1][it - 1]
            done[k] = it == len(starts[k][1])
        leader = max(current.values())
        for k in running:
            before = starts[k][0] if it == 1 else starts[k][1][it - 2]
            if not done[k] and stop(it, before, current[k], leader):
                done[k] = True
    return max(current.values()), wall


def today(it, before, now, leader, margin=0.25, hopeless=100.0):
    """bsca::race with the default race_margin."""
    slowed = (now - before) / max(abs(before), 1e-300) < margin
    return (slowed and now * (1 + margin) < leader) or now * hopeless < leader


def rules():
    out = {"no race": lambda it, b, n, l: False}
    for f in [1.5, 2, 3, 5]:
        out[f"also below 1/{f}"] = lambda it, b, n, l, f=f: today(it, b, n, l) or n * f < l
        out[f"also below 1/{f} from iteration 2"] = lambda it, b, n, l, f=f: today(it, b, n, l) or (it >= 2 and n * f < l)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binary")
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--scenes", default="paper_drawn_ues,small,campus")
    ap.add_argument("--work", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "race_replay"))
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    rows = collections.defaultdict(list)  # (rule, group, scheme) -> [(ratio, wall ratio)]
    for name, text in scenes(args):
        group = name.rsplit("_", 1)[0] if name not in ("paper", "paper_eps003") else name
        for scheme in SCHEMES:
            starts = parse(unraced(os.path.abspath(args.binary), args.work, name, text, scheme))
            if not any(v[1] for v in starts.values()):
                continue  # a draw the scene refuses (a UE inside a building)
            base, base_wall = replay(starts, today)
            for rule, stop in rules().items():
                value, wall = replay(starts, stop)
                rows[(rule, group, scheme)].append((value / base if base > 0 else 1.0, wall / base_wall if base_wall > 0 else 1.0))
    print("Per rule, over every scene and scheme:\n")
    print("| rule | lowest geometric mean of mAEE ÷ today's | least | wall ÷ today's (geometric means) |")
    print("|---|---:|---:|---|")
    for rule in rules():
        groups = [r for (ru, _, _), r in rows.items() if ru == rule]
        means = [math.exp(sum(math.log(x[0]) for x in r) / len(r)) for r in groups]
        walls = [math.exp(sum(math.log(x[1]) for x in r) / len(r)) for r in groups]
        least = min(x[0] for r in groups for x in r)
        print(f"| {rule} | {min(means):.4f} | {least:.3f} | {min(walls):.2f}–{max(walls):.2f} |")
    print("\nPer scene and scheme:\n")
    print("| rule | scene | scheme | plans | geometric mean of mAEE ÷ today's | least | wall ÷ today's |")
    print("|---|---|---|---:|---:|---:|---:|")
    for (rule, group, scheme), r in rows.items():
        g = math.exp(sum(math.log(x[0]) for x in r) / len(r))
        wall = math.exp(sum(math.log(x[1]) for x in r) / len(r))
        print(f"| {rule} | {group} | {scheme.upper()} | {len(r)} | {g:.4f} | {min(x[0] for x in r):.3f} | {wall:.2f} |")


if __name__ == "__main__":
    main()
