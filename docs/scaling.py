"""How the planner's cost grows with the slots N, the UEs K and the IRS elements L (issue 18).

    python3 docs/scaling.py [--bin BIN] [--out docs/scaling] [--work DIR] [--axes N,K,L] [--planners paper,default]

Plans JTCD for every point of each axis, one process at a time (so that nothing else shares
the two cores), with the paper's blocks (`--blocks paper --starts 1`) and with the default
planner: N ∈ {150, 300, 600, 1200} (T = 15–120 s at δt = 0.1 s) and L ∈ {30, 100, 400}
(5×6, 10×10, 20×20) on scenes/paper.toml, K ∈ {3, 5, 8, 12, 20} on scenes/paper_drawn_ues.toml
(the UEs drawn with its seed). Each process runs under /usr/bin/time for its wall time and
peak memory; the plan gives the conic solves, IPM iterations and clarabel time summed over
every start, and the SCA steps of the winning start's trajectory blocks. Writes OUT/scaling.csv
(one row per plan), OUT/exponents.csv (the least-squares slope of log(metric) against
log(axis) per planner and metric) and OUT/scaling.png. A point that fails is a row with its
error, left out of the fits. The scenes, plans and timings go to WORK (the cargo target's
scaling/); re-running skips the points whose plan and timing are already there.
Needs the release build and matplotlib==3.11.2.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from figures import write_csv, write_whole  # noqa: E402  (docs/figures.py, beside this file)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
AXES = {
    "N": ("scenes/paper.toml", [150, 300, 600, 1200], lambda text, n: sub(text, r"duration_s = [0-9.]+", f"duration_s = {n / 10:.1f}")),
    "K": ("scenes/paper_drawn_ues.toml", [3, 5, 8, 12, 20], lambda text, k: sub(text, r"\ncount = [0-9]+", f"\ncount = {k}")),
    "L": ("scenes/paper.toml", [30, 100, 400], lambda text, l: sub(sub(text, r"\nlx = [0-9]+", f"\nlx = {SIDES[l][0]}"), r"\nly = [0-9]+", f"\nly = {SIDES[l][1]}")),
}
SIDES = {30: (5, 6), 100: (10, 10), 400: (20, 20)}
PLANNERS = {"paper": ["--blocks", "paper", "--starts", "1"], "default": []}
METRICS = [("wall_s", "wall (s)"), ("peak_mb", "peak memory (MB)"), ("conic_solves", "conic solves"), ("sca_steps", "SCA steps (winning start)"),
           ("ipm_iterations", "IPM iterations"), ("solve_s", "clarabel s per solve"), ("step_s", "clarabel s per SCA step")]
HEADER = ["axis", "value", "planner", "status", "error", "maee_bits_per_j", "wall_s", "peak_mb", "clarabel_s", "conic_solves", "ipm_iterations",
          "sca_steps", "outer_iterations", "solve_s", "step_s"]


def sub(text, pattern, repl):
    """One replacement of a scene line, which must be there."""
    out, count = re.subn(pattern, repl, text, count=1)
    if count != 1:
        sys.exit(f"scaling: no line /{pattern}/ in the scene to vary")
    return out


def run(bin_path, work, axis, value, planner):
    """Plans one point (or reads the plan an earlier run left in WORK) and returns its row."""
    scene_path, _, vary = AXES[axis]
    name = f"{axis}{value}_{planner}"
    scene = os.path.join(work, name + ".toml")
    plan = os.path.join(work, name + ".plan.json")
    timing = os.path.join(work, name + ".time")
    with open(os.path.join(ROOT, scene_path)) as f:
        text = vary(f.read(), value)

    def write(tmp):
        with open(tmp, "w") as f:
            f.write(text)
    write_whole(scene, write)
    row = {"axis": axis, "value": value, "planner": planner}
    if not (os.path.isfile(plan) and os.path.isfile(timing)):
        for stale in (plan, timing):
            if os.path.exists(stale):
                os.remove(stale)
        cmd = ["/usr/bin/time", "-f", "%e %M", "-o", timing + ".tmp", bin_path, "plan", scene, "--out", plan, *PLANNERS[planner]]
        print(f"scaling: {axis} = {value}, {planner} …", file=sys.stderr, flush=True)
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            lines = (done.stderr.strip() or done.stdout.strip() or f"exit status {done.returncode}").splitlines()
            return {**row, "status": "error", "error": lines[-1]}
        os.replace(timing + ".tmp", timing)
    with open(timing) as f:
        wall, peak_kb = f.read().split()
    with open(plan) as f:
        p = json.load(f)
    starts = [s for s in p["starts"] if s.get("error") is None]
    clarabel = sum(s["solver_s"] for s in starts)
    solves = sum(s["conic_solves"] for s in starts)
    ipm = sum(s["ipm_iterations"] for s in starts)
    trajectory = [b for it in p["history"] for b in it["blocks"] if b["block"] in ("ucj", "uirs")]
    steps = sum(b["sca_steps"] for b in trajectory)
    step_s = sum(b["solver_s"] for b in trajectory) / steps if steps else math.nan
    return {**row, "status": "ok", "error": "", "maee_bits_per_j": p["metrics"]["maee"], "wall_s": float(wall), "peak_mb": int(peak_kb) / 1024,
            "clarabel_s": clarabel, "conic_solves": solves, "ipm_iterations": ipm, "sca_steps": steps, "outer_iterations": len(p["history"]) - 1,
            "solve_s": clarabel / solves if solves else math.nan, "step_s": step_s}


def slope(points):
    """Least-squares exponent b of y = a·x^b over the points with y > 0."""
    pts = [(math.log(x), math.log(y)) for x, y in points if y > 0 and not math.isnan(y)]
    if len(pts) < 2:
        return math.nan
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx > 0 else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    ap.add_argument("--out", default=os.path.join(HERE, "scaling"), help="the CSVs and the plot (default: docs/scaling)")
    ap.add_argument("--work", default=os.path.join(target, "scaling"), help="the scenes, plans and timings (default: the cargo target's scaling/)")
    ap.add_argument("--bin", default=os.path.join(target, "release", "covert-twin"))
    ap.add_argument("--axes", default="N,K,L")
    ap.add_argument("--planners", default="paper,default")
    a = ap.parse_args()
    axes, planners = a.axes.split(","), a.planners.split(",")
    for name in axes:
        if name not in AXES:
            sys.exit(f"--axes: no axis {name} (have {', '.join(AXES)})")
    for name in planners:
        if name not in PLANNERS:
            sys.exit(f"--planners: no planner {name} (have {', '.join(PLANNERS)})")
    os.makedirs(a.out, exist_ok=True)
    os.makedirs(a.work, exist_ok=True)
    rows = [run(a.bin, a.work, axis, value, planner) for axis in axes for planner in planners for value in AXES[axis][1]]
    write_csv(os.path.join(a.out, "scaling.csv"), HEADER,
              [[f"{r[k]:.6g}" if isinstance(r.get(k), float) else r.get(k, "") for k in HEADER] for r in rows])

    exponents = []
    fig, grid = plt.subplots(len(METRICS), len(axes), figsize=(5 * len(axes), 2.7 * len(METRICS)), squeeze=False)
    for j, axis in enumerate(axes):
        for i, (metric, label) in enumerate(METRICS):
            ax = grid[i][j]
            for planner, style in zip(planners, ("o-", "x--")):
                pts = [(r["value"], r[metric]) for r in rows if r["axis"] == axis and r["planner"] == planner and r["status"] == "ok"]
                b = slope(pts)
                exponents.append((axis, planner, metric, f"{b:.3g}", len(pts)))
                if pts:
                    ax.plot(*zip(*pts), style, label=f"{planner}: ∝ {axis}^{b:.2f}")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xticks(AXES[axis][1], [str(v) for v in AXES[axis][1]])
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel(axis)
            ax.set_ylabel(label, fontsize=8)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    fig.suptitle("JTCD plan cost against N (slots), K (UEs) and L (IRS elements): paper's blocks and default planner", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    write_whole(os.path.join(a.out, "scaling.png"), lambda tmp: fig.savefig(tmp, format="png", dpi=90, metadata={"Software": None}))
    write_csv(os.path.join(a.out, "exponents.csv"), ["axis", "planner", "metric", "exponent", "points"], exponents)
    for r in rows:
        if r["status"] != "ok":
            print(f"scaling: {r['axis']} = {r['value']}, {r['planner']}: {r['error']}", file=sys.stderr)
    print(f"wrote {a.out}/scaling.csv, exponents.csv and scaling.png ({sum(r['status'] == 'ok' for r in rows)} of {len(rows)} plans)")


if __name__ == "__main__":
    main()
