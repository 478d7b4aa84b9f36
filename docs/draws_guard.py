"""Two planner binaries, compared over random draws of the UEs rather than on one plan (issue 18).

    python3 docs/draws_guard.py BASE_BIN NEW_BIN [--seeds 10] [--work DIR] [--out CSV] [--floor 0.99] [--scenes A,B] [--flown]

A single plan of a scene is one interior-point path among equally good ones: a rewrite of
the trajectory programs that changes no feasible set moved campus TD by −83 % (docs/notes/2026-12-25-results-notebook.md,
"Smaller trajectory programs"). This guard asks instead how a change does on average. For
each of scenes/paper_drawn_ues.toml and the UEs of scenes/small.toml and scenes/campus.toml
drawn the same way (K = 5 uniform in the 100–200 m annulus, `ues.seed` = 1 … SEEDS), both
binaries plan JTCD, TD and CD with the default planner (`covert-twin sweep`, two points at
once). A draw that a scene refuses (a UE inside a building) is an error row of both sweeps and
left out. Prints, per scene and scheme, the paired ratios NEW/BASE of the mAEE: their
geometric mean with its standard error, median, extremes, and how many moved by more than 1 %
either way; writes every pair to CSV. Fails (exit 1) if a geometric mean is below FLOOR.
With --flown the pairs are of the twin's flown mAEE instead, every plan of both sweeps flown
by NEW_BIN (`simulate --trials 100`; the rates and powers do not depend on the trials): for a
change of what a plan's mAEE counts (plan format 5's slot means), where the two planned
figures are not the same measure. The scenes, sweep files and sweep outputs go to WORK (the cargo target's draws_guard/);
re-running resumes the sweeps, so a new NEW_BIN needs a fresh WORK or `--fresh`.
Needs the release build and matplotlib==3.11.2 (docs/figures.py, whose write_csv it uses).
"""
import argparse
import csv
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys

from figures import write_csv  # noqa: E402  (docs/figures.py, beside this file)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENES = ["paper_drawn_ues", "small", "campus"]
SCHEMES = ["jtcd", "td", "cd"]
DRAW = "[ues]\ncount = 5\ninner_radius_m = 100.0\nouter_radius_m = 200.0\nseed = 1\n"


def drawn(name):
    """The scene's text with its UEs drawn by `ues.seed` (paper_drawn_ues draws them already)."""
    with open(os.path.join(ROOT, "scenes", name + ".toml")) as f:
        text = f.read()
    if name == "paper_drawn_ues":
        return text
    out, count = re.subn(r"\[ues\]\n(?:#.*\n)*positions_m = \[.*?\n\]\n", DRAW, text, count=1, flags=re.S)
    if count != 1:
        sys.exit(f"draws_guard: scenes/{name}.toml has no [ues] positions_m to replace")
    return out


def sweep(bin_path, work, name, tag, seeds):
    """Runs (or resumes) one binary's sweep of one scene; returns {(scheme, seed): mAEE}."""
    scene = os.path.join(work, name + ".toml")
    with open(scene, "w") as f:
        f.write(drawn(name))
    spec = os.path.join(work, name + ".sweep.toml")
    with open(spec, "w") as f:
        # TOML's arrays of strings and integers are written as JSON's.
        f.write(f'scene = "{name}.toml"\nschemes = {json.dumps(SCHEMES)}\ndo = "plan"\n\n[axes]\n"ues.seed" = {json.dumps(list(range(1, seeds + 1)))}\n')
    out = os.path.join(work, f"{tag}_{name}")
    print(f"draws_guard: {tag} on {name} …", file=sys.stderr, flush=True)
    with open(out + ".log", "w") as log:
        done = subprocess.run([bin_path, "sweep", spec, "--jobs", "2", "--out", out], stdout=log, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        sys.exit(f"draws_guard: {bin_path} sweep of {name} failed (exit {done.returncode}), see {out}.log")
    with open(os.path.join(out, "results.csv")) as f:
        return {(r["scheme"], int(r["ues.seed"])): float(r["maee"]) for r in csv.DictReader(f) if r["status"] == "ok"}, out


def flown(bin_path, out):
    """{(scheme, seed): the twin's flown mAEE} of every plan of the sweep in OUT, flown by
    BIN_PATH; each report is kept beside its plan, named by the binary's size and time."""
    stamp = os.stat(bin_path)
    tag = f"{stamp.st_size}-{int(stamp.st_mtime)}"
    with open(os.path.join(out, "results.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    values = {}
    for r in rows:
        point = os.path.join(out, "points", r["point"])
        report = os.path.join(point, f"{r['scheme']}.flown.{tag}.json")
        if not os.path.exists(report):
            plan = os.path.join(point, r["scheme"] + ".plan.json")
            done = subprocess.run([bin_path, "simulate", os.path.join(point, "scene.toml"), plan, "--trials", "100", "--out", report],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if done.returncode != 0:
                sys.exit(f"draws_guard: {bin_path} could not fly {plan}: {done.stderr.strip()}")
        with open(report) as f:
            values[(r["scheme"], int(r["ues.seed"]))] = json.load(f)["summary"]["maee_flown"]
    return values


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--work", default=os.path.join(target, "draws_guard"))
    ap.add_argument("--fresh", action="store_true", help="remove WORK first")
    ap.add_argument("--out", default=None, help="the pairs' CSV (default: WORK/pairs.csv)")
    ap.add_argument("--floor", type=float, default=0.99, help="the lowest geometric mean ratio that passes")
    ap.add_argument("--scenes", default=",".join(SCENES), help="comma-separated subset of " + ", ".join(SCENES) + " (default: all)")
    ap.add_argument("--flown", action="store_true", help="compare the twin's flown mAEE of both binaries' plans, flown by NEW")
    a = ap.parse_args()
    if a.fresh and os.path.isdir(a.work):
        shutil.rmtree(a.work)
    os.makedirs(a.work, exist_ok=True)
    rows, low = [], []
    print(f"{'scene':16} {'scheme':6} {'pairs':>5} {'geo-mean':>9} {'s.e.':>6} {'median':>7} {'min':>6} {'max':>6} {'<-1%':>4} {'>+1%':>4}")
    chosen = a.scenes.split(",")
    unknown = [n for n in chosen if n not in SCENES]
    if unknown:
        sys.exit(f"draws_guard: unknown scene(s) {', '.join(unknown)}; the scenes are {', '.join(SCENES)}")
    for name in chosen:
        (base, base_out), (new, new_out) = (sweep(b, a.work, name, tag, a.seeds) for b, tag in ((a.base, "base"), (a.new, "new")))
        if a.flown:
            print(f"draws_guard: flying both sweeps' plans of {name} …", file=sys.stderr, flush=True)
            base, new = flown(a.new, base_out), flown(a.new, new_out)
        for scheme in SCHEMES:
            keys = sorted(k for k in base if k[0] == scheme and k in new and base[k] > 0)
            ratios = [new[k] / base[k] for k in keys]
            rows += [[name, scheme, k[1], base[k], new[k], r] for k, r in zip(keys, ratios)]
            if not ratios:
                continue
            logs = [math.log(r) for r in ratios]
            mean = math.exp(statistics.mean(logs))
            se = statistics.stdev(logs) / math.sqrt(len(logs)) if len(logs) > 1 else math.nan
            print(f"{name:16} {scheme:6} {len(ratios):5} {mean:9.4f} {se:6.4f} {statistics.median(ratios):7.4f} {min(ratios):6.3f} {max(ratios):6.3f} "
                  f"{sum(r < 0.99 for r in ratios):4} {sum(r > 1.01 for r in ratios):4}")
            if mean < a.floor:
                low.append(f"{name} {scheme} ({mean:.4f})")
    write_csv(a.out or os.path.join(a.work, "pairs.csv"), ["scene", "scheme", "ues_seed", "base_maee", "new_maee", "ratio"], rows)
    if low:
        sys.exit(f"draws_guard: geometric mean ratio below {a.floor}: " + ", ".join(low))
    print(f"draws_guard: every scene and scheme's geometric mean ratio is at least {a.floor}")


if __name__ == "__main__":
    main()
