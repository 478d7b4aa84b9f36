"""The paper's figures (and some beyond it), drawn from the sweeps' data in docs/sweeps.

    python3 docs/figures.py                       # redraw docs/figures from docs/sweeps
    python3 docs/figures.py --collect SWEEPS --atmosphere ATMOSPHERE.csv
                                                  # first take SWEEPS/NAME's data into docs/sweeps
    python3 docs/figures.py --data DIR --out DIR [--only NAMES]

Two stages, so that the figures can be redrawn without planning. `--collect` reads the sweep
folders (`covert-twin sweep scenes/sweeps/NAME.toml --out SWEEPS/NAME`) and writes, per sweep,
its `results.csv` and the few small CSVs the figures need (the plans' histories, the per-slot
values of the ε = 0.01 plans, the twin's per-Willie values) into `--data` (docs/sweeps); a
sweep folder that is missing leaves that sweep's data as it was. ATMOSPHERE.csv is what
`cargo run --release --example atmosphere` prints. The draw stage reads only `--data` and
writes every figure as a PNG with its data as a CSV of the same name beside it, and
`claims.csv`: the paper's quantitative claims, ours beside them. docs/reproduce.sh runs all of
it; CI redraws from the committed data and compares. Needs matplotlib==3.11.2.
"""
import argparse
import csv
import json
import math
import os
import shutil
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SWEEPS = ["section5", "tolerance", "irs_elements", "carrier", "epsilon", "ue_draws", "regime", "regime_carrier", "surface"]
SCHEMES = ["jtcd", "cd", "td", "iftr"]
LABEL = {"jtcd": "JTCD", "cd": "CD", "td": "TD", "iftr": "IFTR"}
COLOUR = {"jtcd": "tab:blue", "cd": "tab:orange", "td": "tab:green", "iftr": "tab:red"}
# The two planners of the sweeps, by their `solver` cell: (key, label, line style, marker).
PLANNERS = [("paper", "paper's algorithm (paper blocks, 1 start)", "-", "o"), ("joint", "default planner (joint blocks, 4 starts)", "--", "x")]
PLANNER_LABEL = {p: label for p, label, _, _ in PLANNERS}
# The paper's stated numbers (Section V).
PAPER_RATIO = 4.0  # JTCD / CD mAEE after 6 outer iterations
PAPER_ITERATIONS = 6
PAPER_MACT = {("td", 0.01): 11.36, ("td", 0.03): 17.96, ("cd", 0.01): 10.88, ("cd", 0.03): 10.88}  # Mb/s
PAPER_OVER_IFTR = {"jtcd": 22.0, "cd": 9.0, "td": 5.0}  # mAEE ÷ IFTR's, Fig. 14 (L = 30)


def planner_of(row):
    return "paper" if "paper" in row.get("solver", "") else "joint"


def tolerance_of(row):
    """ε_o of a row: the solver cell's `outer_tolerance`, else the scene's 0.1."""
    for part in row.get("solver", "").strip("{} ").split(","):
        key, _, value = part.partition("=")
        if key.strip() == "outer_tolerance":
            return float(value)
    return 0.1


def g(v):
    """A number as the data files hold it: 7 significant digits, the same on every machine."""
    return f"{v:.7g}"


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def write_whole(path, write):
    """Writes a file through `write(tmp)` and a rename, so that no reader sees half of it."""
    tmp = path + ".tmp"
    write(tmp)
    os.replace(tmp, path)


def write_csv(path, header, rows):
    def write(tmp):
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(header)
            w.writerows(rows)
    write_whole(path, write)


def load_json(path):
    with open(path) as f:
        return json.load(f)


def ok(rows):
    return [r for r in rows if r["status"] == "ok"]


# --- collect: sweep folders -> docs/sweeps --------------------------------------------------

def collect(sweeps, data, atmosphere):
    for name in SWEEPS:
        src = os.path.join(sweeps, name)
        if not os.path.isfile(os.path.join(src, "results.csv")):
            print(f"collect: no {src}/results.csv, {name}'s data left as it was", file=sys.stderr)
            continue
        dst = os.path.join(data, name)
        os.makedirs(dst, exist_ok=True)
        write_whole(os.path.join(dst, "results.csv"), lambda tmp: shutil.copyfile(os.path.join(src, "results.csv"), tmp))
        rows = ok(read_csv(os.path.join(src, "results.csv")))
        if name in ("section5", "tolerance"):
            collect_histories(src, dst, rows)
        if name == "section5":
            collect_slots(src, dst, [r for r in rows if float(r["covertness.epsilon"]) == 0.01])
        print(f"collected {name}")
    if atmosphere:
        write_whole(os.path.join(data, "atmosphere.csv"), lambda tmp: shutil.copyfile(atmosphere, tmp))
        print("collected atmosphere.csv")


def plan_of(src, row):
    path = os.path.join(src, "points", row["point"], row["scheme"] + ".plan.json")
    return load_json(path) if os.path.isfile(path) else None


def collect_histories(src, dst, rows):
    """Every plan's outer iterations and the blocks' runs in them (figures 1 and 2)."""
    iterations, blocks = [], []
    for r in rows:
        plan = plan_of(src, r)
        if plan is None or r["scheme"] == "iftr":
            continue
        for it in plan["history"]:
            iterations.append((r["point"], r["scheme"], it["iteration"], g(it["maee"]), g(it["mact_bps"]), g(it["apc_w"])))
            for b, run in enumerate(it["blocks"]):
                blocks.append((r["point"], r["scheme"], it["iteration"], b, run["block"], str(run["accepted"]).lower(), g(run["maee"])))
    write_csv(os.path.join(dst, "iterations.csv"), ["point", "scheme", "iteration", "maee_bits_per_j", "mact_bps", "apc_w"], iterations)
    write_csv(os.path.join(dst, "blocks.csv"), ["point", "scheme", "iteration", "block", "kind", "accepted", "maee_bits_per_j"], blocks)


def collect_slots(src, dst, rows):
    """The ε = 0.01 plans' slots, their JTCD/TD trajectories at every outer iteration, the scene's
    geometry and the twin's per-Willie values (figures 3–6). UEs are numbered from 1."""
    slots, paths, willies, reports, geometry = [], [], [], [], None
    for r in rows:
        plan = plan_of(src, r)
        if plan is None:
            continue
        if geometry is None:
            inputs = plan["scene_inputs"]
            ues = [inputs[k] for k in sorted((k for k in inputs if k.startswith("ues[")), key=lambda k: int(k[4:-1]))]
            geometry = {"ap": inputs["ap"], "zone_radius_m": inputs["zone_radius_m"], "ues": ues}
        tau = plan["slot_s"]
        for n, s in enumerate(plan["slots"]):
            slots.append((r["point"], r["scheme"], n, g(n * tau), s["ue"] + 1, *map(g, s["q_r"][:2]), *map(g, s["q_j"][:2]),
                          g(math.hypot(*s["v_r"])), g(math.hypot(*s["v_j"])), g(s["p_a"]), g(s["p_j_hat"])))
        if r["scheme"] in ("jtcd", "td"):
            for it in plan["history"][:-1]:
                for n, (qr, qj) in enumerate(zip(it["q_r"], it["q_j"])):
                    paths.append((r["point"], r["scheme"], it["iteration"], n, *map(g, qr[:2]), *map(g, qj[:2])))
        path = os.path.join(src, "points", r["point"], r["scheme"] + ".report.json")
        if os.path.isfile(path):
            rep = load_json(path)
            reports.append((r["point"], r["scheme"], rep["epsilon"], g(rep["summary"]["covert_slot_fraction"]), g(rep["summary"]["zeta_match_fraction"])))
            for s in rep["slots"]:
                for w in s["willies"]:
                    willies.append((r["point"], r["scheme"], s["slot"], g(s["time_s"]), s["ue"] + 1, w["ue"] + 1, g(w["zeta_bound"]), g(w["zeta_exact"]),
                                    g(w["detection_error"]), g(w["error_ci"][0]), g(w["error_ci"][1])))
    write_csv(os.path.join(dst, "slots.csv"), ["point", "scheme", "slot", "time_s", "scheduled_ue", "uirs_x_m", "uirs_y_m", "ucj_x_m", "ucj_y_m",
                                               "uirs_speed_mps", "ucj_speed_mps", "p_a_w", "p_j_hat_w"], slots)
    write_csv(os.path.join(dst, "trajectories.csv"), ["point", "scheme", "iteration", "slot", "uirs_x_m", "uirs_y_m", "ucj_x_m", "ucj_y_m"], paths)
    write_csv(os.path.join(dst, "willies.csv"), ["point", "scheme", "slot", "time_s", "scheduled_ue", "willie_ue", "zeta_bound", "zeta_exact",
                                                 "detection_error", "error_ci_low", "error_ci_high"], willies)
    write_csv(os.path.join(dst, "reports.csv"), ["point", "scheme", "epsilon", "covert_slot_fraction", "zeta_match_fraction"], reports)
    def write(tmp):
        with open(tmp, "w") as f:
            f.write(json.dumps(geometry, indent=1) + "\n")
    write_whole(os.path.join(dst, "geometry.json"), write)


# --- draw: docs/sweeps -> docs/figures ------------------------------------------------------

def save(fig, out, name, header, rows):
    # bbox "tight" keeps the legends outside the axes in the image; no metadata that changes.
    write_whole(os.path.join(out, name + ".png"), lambda tmp: fig.savefig(tmp, format="png", dpi=100, bbox_inches="tight", metadata={"Software": None}))
    plt.close(fig)
    write_csv(os.path.join(out, name + ".csv"), header, rows)
    print(f"wrote {name}.png and {name}.csv")


def line(label, **kw):
    return matplotlib.lines.Line2D([], [], label=label, **kw)


def scheme_handles(schemes):
    return [line(LABEL[s], color=COLOUR[s], lw=2.5) for s in schemes]


def planner_handles(planners, marker=False):
    return [line(label, color="black", ls=style, lw=1.5, marker=m if marker else None) for p, label, style, m in PLANNERS if p in planners]


def legends(fig, *groups):
    """Legends outside the axes, to the right of the figure: one per (title, handles)."""
    y = 1.0
    for title, handles in groups:
        if not handles:
            continue
        leg = fig.legend(handles=handles, title=title, loc="upper left", bbox_to_anchor=(1.0, y), fontsize=8, title_fontsize=8,
                         handlelength=3.5, frameon=False)
        fig.add_artist(leg)
        y -= 0.045 * (len(handles) + 1.6) / max(1.0, fig.get_figheight() / 5)


def same(a, b):
    return len(a) == len(b) and all(xa == xb and abs(ya - yb) <= 1e-9 * max(abs(ya), abs(yb), 1e-300) for (xa, ya), (xb, yb) in zip(a, b))


def draw_series(ax, series):
    """Draws (label, points, style kwargs) so that a series equal to one drawn before it is still
    seen: wide and faded beneath, with a note in the panel."""
    notes = []
    for i, (label, pts, kw) in enumerate(series):
        twin = next((l for l, p, _ in series[:i] if same(p, pts)), None)
        if twin is None:
            ax.plot(*zip(*pts), zorder=3, **kw)
        else:
            ax.plot(*zip(*pts), zorder=2, **{**kw, "lw": 5, "alpha": 0.35})
            notes.append(f"{label} = {twin}: {label} drawn wide beneath")
    if notes:
        ax.text(0.99, 0.02, "\n".join(notes), transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                bbox=dict(facecolor="white", alpha=0.8, lw=0))


def integer_x(ax):
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


class Data:
    """One sweep's committed data: results.csv, with every other file's rows keyed by
    (point, scheme) and the row of results.csv they belong to."""

    def __init__(self, folder):
        self.folder = folder
        self.rows = ok(read_csv(os.path.join(folder, "results.csv")))
        self.by_key = {(r["point"], r["scheme"]): r for r in self.rows}

    def table(self, name):
        path = os.path.join(self.folder, name)
        if not os.path.isfile(path):
            return []
        return [(self.by_key[(t["point"], t["scheme"])], t) for t in read_csv(path) if (t["point"], t["scheme"]) in self.by_key]


class Figures:
    def __init__(self, data, out):
        self.data = data
        self.out = out
        self.claims = []

    def sweep(self, name):
        path = os.path.join(self.data, name)
        if not os.path.isfile(os.path.join(path, "results.csv")):
            print(f"skipped the figures of {name}: no {path}/results.csv", file=sys.stderr)
            return None
        return Data(path)

    def claim(self, claim, paper, ours, planner):
        """A row of claims.csv; the ratio where both sides are numbers."""
        ratio = f"{ours / paper:.3g}" if isinstance(ours, float) and isinstance(paper, float) else "–"
        self.claims.append((claim, paper if isinstance(paper, str) else g(paper), f"{ours:.4g}" if isinstance(ours, float) else ours, ratio, planner))

    # 1, 2: mAEE, mACT and APC against the outer iteration, at both outer tolerances.
    def history(self):
        # ε_o is each row's own (tolerance_of): 0.1 in section5, 10⁻³ in tolerance.
        sweeps = [d for d in (self.sweep("section5"), self.sweep("tolerance")) if d is not None]
        if not sweeps:
            return
        its, blocks = [], []  # (ε_o, ε, planner, scheme, x, value...)
        for d in sweeps:
            for r, t in d.table("iterations.csv"):
                its.append((tolerance_of(r), float(r["covertness.epsilon"]), planner_of(r), r["scheme"], int(t["iteration"]),
                            float(t["maee_bits_per_j"]), float(t["mact_bps"]), float(t["apc_w"])))
            per = {}
            for r, t in d.table("blocks.csv"):
                per.setdefault((tolerance_of(r), float(r["covertness.epsilon"]), planner_of(r), r["scheme"], int(t["iteration"])), []).append(float(t["maee_bits_per_j"]))
            for (tol, e, p, s, i), values in per.items():
                # Block b of iteration i sits between the diamonds of i − 1 and i.
                blocks += [(tol, e, p, s, i - 1 + (b + 1) / len(values), v) for b, v in enumerate(values)]
        tols = sorted({d[0] for d in its}, reverse=True)
        eps = sorted({d[1] for d in its})
        schemes = [s for s in SCHEMES if any(d[3] == s for d in its)]
        planners = {d[2] for d in its}

        fig, axes = plt.subplots(len(tols), len(eps), figsize=(6.2 * len(eps), 4.3 * len(tols)), squeeze=False)
        for row, tol in zip(axes, tols):
            for ax, e in zip(row, eps):
                for p, _, style, _ in PLANNERS:
                    for s in schemes:
                        pts = sorted((d[4], d[5]) for d in its if d[:4] == (tol, e, p, s))
                        if not pts:
                            continue
                        mid = sorted([(d[4], d[5]) for d in blocks if d[:4] == (tol, e, p, s)] + [pts[0]])
                        ax.plot(*zip(*mid), style, color=COLOUR[s], lw=1, marker=".", ms=4)
                        ax.plot(*zip(*pts), ls="none", marker="D", ms=5, color=COLOUR[s])
                self.ratio_note(ax, its, tol, e)
                ax.set_yscale("log")
                ax.set_xlabel("outer iteration (diamonds; dots: after each block)")
                ax.set_ylabel("mAEE (bits/J)")
                ax.set_title(f"mAEE vs outer iteration, ε = {e}, ε_o = {tol:g}", fontsize=9)
                ax.grid(alpha=0.3, which="both")
                integer_x(ax)
        legends(fig, ("scheme", scheme_handles(schemes)), ("planner", planner_handles(planners)))
        fig.tight_layout()
        header = ["outer_tolerance", "epsilon", "planner", "scheme", "iteration", "maee_bits_per_j", "mact_bps", "apc_w"]
        save(fig, self.out, "fig01_maee_vs_iteration", header, sorted(its))

        fig, axes = plt.subplots(2 * len(tols), len(eps), figsize=(6.2 * len(eps), 3.8 * 2 * len(tols)), squeeze=False)
        for k, tol in enumerate(tols):
            for j, e in enumerate(eps):
                for q, (column, ylabel, scale) in enumerate(((6, "mACT (Mb/s)", 1e-6), (7, "APC (W)", 1.0))):
                    ax = axes[2 * k + q][j]
                    for p, _, style, _ in PLANNERS:
                        for s in schemes:
                            pts = sorted((d[4], d[column] * scale) for d in its if d[:4] == (tol, e, p, s))
                            if pts:
                                ax.plot(*zip(*pts), style, marker="D", ms=4, color=COLOUR[s])
                    if column == 6:
                        for s in schemes:
                            if (s, e) in PAPER_MACT:
                                ax.axhline(PAPER_MACT[(s, e)], color=COLOUR[s], ls="-.", lw=1)
                    ax.set_xlabel("outer iteration")
                    ax.set_ylabel(ylabel)
                    ax.set_title(f"{ylabel.split(' ')[0]} vs outer iteration, ε = {e}, ε_o = {tol:g}", fontsize=9)
                    ax.grid(alpha=0.3)
                    integer_x(ax)
        legends(fig, ("scheme", scheme_handles(schemes)), ("planner", planner_handles(planners)),
                ("the paper", [line("the paper's mACT (TD 11.36 / 17.96, CD 10.88 Mb/s), in the scheme's colour", color="grey", ls="-.")]))
        fig.tight_layout()
        save(fig, self.out, "fig02_mact_apc_vs_iteration", header, sorted(its))
        self.history_claims(its)

    def ratio_note(self, ax, its, tol, e):
        """The paper's JTCD/CD beside ours at the last outer iteration, in the panel."""
        text = [f"JTCD / CD at the last iteration: the paper ≈ {PAPER_RATIO:g} (after {PAPER_ITERATIONS})"]
        for p, _, _, _ in PLANNERS:
            last = {s: max((d for d in its if d[:4] == (tol, e, p, s)), key=lambda d: d[4], default=None) for s in ("jtcd", "cd")}
            if last["jtcd"] and last["cd"]:
                text.append(f"{PLANNER_LABEL[p].split(' (')[0]}: {last['jtcd'][5] / last['cd'][5]:.2f} (after {last['jtcd'][4]} and {last['cd'][4]})")
        ax.text(0.98, 0.03, "\n".join(text), transform=ax.transAxes, ha="right", va="bottom", fontsize=7, bbox=dict(facecolor="white", alpha=0.85, lw=0))

    def history_claims(self, its):
        def last(tol, e, p, s):
            return max((d for d in its if d[:4] == (tol, e, p, s)), key=lambda d: d[4], default=None)

        for tol in sorted({d[0] for d in its}, reverse=True):
            for p, _, _, _ in PLANNERS:
                for e in (0.01, 0.03):
                    j, c = last(tol, e, p, "jtcd"), last(tol, e, p, "cd")
                    if j and c:
                        self.claim(f"JTCD / CD mAEE at the last outer iteration, ε = {e}, ε_o = {tol:g}", PAPER_RATIO, j[5] / c[5], p)
                        self.claim(f"outer iterations to converge (JTCD / CD), ε = {e}, ε_o = {tol:g}", f"{PAPER_ITERATIONS}", f"{j[4]} / {c[4]}", p)
                    for s in ("td", "cd"):
                        v = last(tol, e, p, s)
                        if v and tol == 0.1:
                            self.claim(f"{LABEL[s]} mACT (Mb/s), ε = {e}", PAPER_MACT[(s, e)], v[6] / 1e6, p)
                j = [d for d in its if d[:4] == (tol, 0.01, p, "jtcd")]
                if j and tol == 0.1:
                    j.sort(key=lambda d: d[4])
                    self.claim("APC over the outer iterations (JTCD, ε = 0.01): the paper's falls", "falls", f"{j[0][7]:.0f} → {j[-1][7]:.0f} W", p)

    # 3, 4, 6: trajectories, speeds and powers of the ε = 0.01 plans.
    def per_slot(self):
        d = self.sweep("section5")
        if d is None:
            return
        slots = {}
        for r, t in d.table("slots.csv"):
            slots.setdefault((planner_of(r), r["scheme"]), []).append(t)
        paths = {}
        for r, t in d.table("trajectories.csv"):
            paths.setdefault((planner_of(r), r["scheme"], int(t["iteration"])), []).append(t)
        geometry = load_json(os.path.join(d.folder, "geometry.json"))
        planners = [p for p in PLANNERS if any(k[0] == p[0] for k in slots)]

        # 3: JTCD's and TD's trajectories, and the outer iterations that led to them.
        fig, axes = plt.subplots(len(planners), 2, figsize=(12, 6 * len(planners)), squeeze=False)
        data = []
        zone, ap = geometry["zone_radius_m"], geometry["ap"]
        for row, (p, label, _, _) in zip(axes, planners):
            for ax, s in zip(row, ("jtcd", "td")):
                ax.add_patch(plt.Circle(ap[:2], zone, fill=False, ls=":", color="grey"))
                ax.plot(ap[0], ap[1], "k^", ms=9)
                for k, u in enumerate(geometry["ues"]):
                    ax.plot(u[0], u[1], "ks", ms=6)
                    ax.annotate(f"UE{k + 1}", (u[0], u[1]), textcoords="offset points", xytext=(5, 5))
                iters = sorted(i for (pp, ss, i) in paths if (pp, ss) == (p, s))
                for i in iters:
                    pts = paths[(p, s, i)]
                    fade = 0.35 + 0.4 * i / max(1, len(iters))
                    for key, colour in (("uirs", "tab:blue"), ("ucj", "tab:red")):
                        ax.plot([float(t[key + "_x_m"]) for t in pts], [float(t[key + "_y_m"]) for t in pts], ":" if i == 0 else "-",
                                color=colour, lw=0.8, alpha=fade)
                    data += [(p, s, i, int(t["slot"]), t["uirs_x_m"], t["uirs_y_m"], t["ucj_x_m"], t["ucj_y_m"]) for t in pts]
                final = slots.get((p, s), [])
                if final:
                    for key, colour in (("uirs", "tab:blue"), ("ucj", "tab:red")):
                        xs, ys = [float(t[key + "_x_m"]) for t in final], [float(t[key + "_y_m"]) for t in final]
                        ax.plot(xs, ys, "-", color=colour, lw=2)
                        ax.plot(xs[0], ys[0], "o", color=colour)
                    last = (iters[-1] + 1) if iters else "final"
                    data += [(p, s, last, int(t["slot"]), t["uirs_x_m"], t["uirs_y_m"], t["ucj_x_m"], t["ucj_y_m"]) for t in final]
                ax.set_aspect("equal")
                ax.set_xlim(-zone * 1.05, zone * 1.05)
                ax.set_ylim(-zone * 1.05, zone * 1.05)
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
                start = "from the circles" if p == "paper" else "from its winning start"
                ax.set_title(f"{LABEL[s]}, {label.split(' (')[0]}, ε = 0.01: {len(iters)} outer iterations {start}", fontsize=9)
                ax.grid(alpha=0.3)
        legends(fig, ("UAV", [line("UIRS", color="tab:blue", lw=2), line("UCJ", color="tab:red", lw=2)]),
                ("outer iteration", [line("final plan (dot: slot 0)", color="black", lw=2), line("intermediate iterations (fainter: earlier)", color="black", lw=0.8, alpha=0.5),
                                     line("iteration 0: the start", color="black", ls=":", lw=0.8)]),
                ("scene", [line("AP", color="black", marker="^", ls="none"), line("UE (numbered from 1)", color="black", marker="s", ls="none"),
                           line("zone", color="grey", ls=":")]))
        fig.tight_layout()
        save(fig, self.out, "fig03_trajectories", ["planner", "scheme", "iteration", "slot", "uirs_x_m", "uirs_y_m", "ucj_x_m", "ucj_y_m"], data)

        # The paper (Fig. 13): CD on the circles "mainly" schedules the UE closest to the UIRS.
        for p, _, _, _ in planners:
            for s in ("cd", "jtcd"):
                ts = slots.get((p, s), [])
                if ts:
                    def nearest(t):
                        x, y = float(t["uirs_x_m"]), float(t["uirs_y_m"])
                        return 1 + min(range(len(geometry["ues"])), key=lambda k: math.hypot(geometry["ues"][k][0] - x, geometry["ues"][k][1] - y))
                    share = sum(int(t["scheduled_ue"]) == nearest(t) for t in ts) / len(ts)
                    paper = "mainly" if s == "cd" else "a different set from CD's"
                    self.claim(f"{LABEL[s]}: slots whose Bob is the UE nearest the UIRS (Fig. 13), ε = 0.01", paper, f"{100 * share:.0f} %", p)
        self.time_panels(slots, planners, [("uirs_speed_mps", "UIRS speed"), ("ucj_speed_mps", "UCJ speed")], "speed (m/s)", False, "fig04_speed_vs_time")
        self.time_panels(slots, planners, [("p_a_w", "AP power p_a"), ("p_j_hat_w", "UCJ peak jamming p̂_j")], "power (W)", True, "fig06_powers_vs_time")

    def time_panels(self, slots, planners, series, ylabel, log, name):
        """One panel per (planner, quantity) of a per-slot quantity against time, every scheme."""
        fig, axes = plt.subplots(len(planners), len(series), figsize=(12, 3.6 * len(planners)), sharex=True, squeeze=False)
        data = []
        schemes = [s for s in SCHEMES if any(k[1] == s for k in slots)]
        for row, (p, label, _, _) in zip(axes, planners):
            for ax, (column, title) in zip(row, series):
                drawn = []
                for s in schemes:
                    pts = [(float(t["time_s"]), float(t[column])) for t in slots.get((p, s), [])]
                    if pts:
                        drawn.append((LABEL[s], pts, dict(color=COLOUR[s], lw=1.3)))
                        data += [(p, s, column, g(x), g(y)) for x, y in pts]
                draw_series(ax, drawn)
                ax.set_title(f"{title}, {label}, ε = 0.01", fontsize=9)
                ax.set_ylabel(ylabel)
                ax.set_xlabel("time (s)")
                if log:
                    ax.set_yscale("log")
                ax.grid(alpha=0.3)
        legends(fig, ("scheme", scheme_handles(schemes)))
        fig.tight_layout()
        save(fig, self.out, name, ["planner", "scheme", "quantity", "time_s", "value"], data)

    # 5: ζ* per UE with the twin's empirical detection error, every plan at ε = 0.01.
    def zeta(self):
        d = self.sweep("section5")
        if d is None:
            return
        willies = {}
        for r, t in d.table("willies.csv"):
            willies.setdefault((planner_of(r), r["scheme"]), []).append(t)
        reports = {(planner_of(r), r["scheme"]): t for r, t in d.table("reports.csv")}
        # A scheme whose every ζ* moves by less than ε/10 over the mission, in every planner's
        # plan, carries nothing here.
        def spread(ws, u):
            z = [float(t["zeta_bound"]) for t in ws if t["willie_ue"] == u]
            return max(z) - min(z)

        flat = [s for s in SCHEMES if any(k[1] == s for k in willies) and all(
            spread(ws, u) < 0.1 * float(reports[(p, ss)]["epsilon"]) for (p, ss), ws in willies.items() if ss == s for u in {t["willie_ue"] for t in ws})]
        schemes = [s for s in SCHEMES if any(k[1] == s for k in willies) and s not in flat]
        planners = [pl for pl in PLANNERS if any(k[0] == pl[0] for k in willies)]
        for p, _, _, _ in planners:
            fractions = [float(t["covert_slot_fraction"]) for (pp, _), t in reports.items() if pp == p]
            zeta = [float(t["zeta_bound"]) - (1 - float(reports[(pp, s)]["epsilon"])) for (pp, s), ws in willies.items() if pp == p for t in ws]
            self.claim("ζ* ≥ 1 − ε for every Willie in every slot (Fig. 13), ε = 0.01: min of ζ* − (1 − ε); the twin's covert slots", "every slot",
                       f"{min(zeta):.2g}; {100 * min(fractions):.0f} % (every scheme)", p)
        if not schemes:
            return
        fig, axes = plt.subplots(len(schemes), len(planners), figsize=(9 * len(planners), 3.3 * len(schemes)), squeeze=False, sharex=True)
        cmap = plt.get_cmap("tab10")
        data = []
        ues = sorted({int(t["willie_ue"]) for ws in willies.values() for t in ws})
        for row, s in zip(axes, schemes):
            for ax, (p, label, _, _) in zip(row, planners):
                ws, rep = willies.get((p, s), []), reports.get((p, s))
                if not ws:
                    ax.set_visible(False)
                    continue
                eps = float(rep["epsilon"])
                times = sorted({float(t["time_s"]) for t in ws})
                for k in ues:
                    # Every slot, NaN where UE k is Bob (the lines and bands break there).
                    at = {float(t["time_s"]): t for t in ws if int(t["willie_ue"]) == k}
                    col = lambda c: [float(at[x][c]) if x in at else math.nan for x in times]  # noqa: E731
                    ax.plot(times, col("zeta_bound"), "-", color=cmap(k - 1), lw=1.3)
                    # The twin's per-slot estimate is noisy (± 0.016 at 10 000 trials): a running mean
                    # over 15 slots shows whether it follows ζ*; its band is the mean 95 % interval.
                    ax.plot(times, running_mean(col("detection_error")), "--", color=cmap(k - 1), lw=1.0)
                    ax.fill_between(times, running_mean(col("error_ci_low")), running_mean(col("error_ci_high")), color=cmap(k - 1), alpha=0.07, lw=0)
                data += [(p, s, t["slot"], t["time_s"], t["willie_ue"], t["scheduled_ue"], t["zeta_bound"], t["zeta_exact"], t["detection_error"],
                          t["error_ci_low"], t["error_ci_high"]) for t in ws]
                ax.axhline(1 - eps, color="k", ls=":")
                bottom = 1 - 4 * eps
                bob = {float(t["time_s"]): int(t["scheduled_ue"]) for t in ws}
                ax.scatter(times, [bottom + 0.3 * eps] * len(times), c=[cmap(bob[x] - 1) for x in times], marker="|", s=60)
                ax.set_ylim(bottom, 1 + 1.5 * eps)
                ax.set_ylabel("ζ* / detection error")
                ax.set_title(f"{LABEL[s]}, {label}, ε = {eps:g}: covert slots {100 * float(rep['covert_slot_fraction']):.2f} %, "
                             f"empirical within its CI of exact ζ* in {100 * float(rep['zeta_match_fraction']):.2f} % of pairs", fontsize=8)
                ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
        if flat:
            fig.suptitle(f"Not drawn: {', '.join(LABEL[s] for s in flat)}, whose ζ* moves by less than ε/10 over the mission for every UE", fontsize=9)
        legends(fig, ("Willie (colour)", [line(f"UE{k}", color=cmap(k - 1), lw=2) for k in ues]),
                ("lines", [line("ζ* (L² bound) at the flown positions", color="black"),
                           line("twin's detection error, 15-slot mean\n(band: its 95 % interval)", color="black", ls="--"),
                           line("1 − ε", color="black", ls=":"), line("scheduled UE (colour)", color="grey", marker="|", ls="none", ms=10)]))
        fig.tight_layout()
        save(fig, self.out, "fig05_zeta_vs_time", ["planner", "scheme", "slot", "time_s", "willie_ue", "scheduled_ue", "zeta_bound", "zeta_exact",
                                                   "detection_error", "error_ci_low", "error_ci_high"], data)

    # 7: mAEE against L, with the paper's ratios over IFTR at L = 30.
    def irs(self):
        d = self.sweep("irs_elements")
        if d is None:
            return
        data = []
        for r in d.rows:
            parts = dict(p.split(" = ") for p in r["irs"].strip("{}").split(", "))
            data.append((planner_of(r), r["scheme"], int(parts["lx"]) * int(parts["ly"]), float(r["maee"])))
        fig, ax = plt.subplots(figsize=(8, 5))
        drawn = []
        for p, label, style, marker in PLANNERS:
            for s in SCHEMES:
                pts = sorted((x[2], x[3]) for x in data if x[0] == p and x[1] == s)
                if pts:
                    drawn.append((f"{LABEL[s]}, {label.split(' (')[0]}", pts, dict(ls=style, marker=marker, color=COLOUR[s])))
        draw_series(ax, drawn)
        for p, _, _, _ in PLANNERS:
            iftr = {x[2]: x[3] for x in data if x[0] == p and x[1] == "iftr"}
            if 30 in iftr and p == "paper":
                for s, ratio in PAPER_OVER_IFTR.items():
                    ax.plot(30, ratio * iftr[30], "*", ms=13, mfc="none", color=COLOUR[s])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("IRS elements L = Lx·Ly")
        ax.set_ylabel("mAEE (bits/J)")
        ax.set_title("mAEE vs number of IRS elements, ε = 0.01", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        legends(fig, ("scheme", scheme_handles(SCHEMES)), ("planner", planner_handles({x[0] for x in data}, marker=True)),
                ("the paper", [line("the paper's 22 / 9 / 5 × IFTR at L = 30 (JTCD / CD / TD),\napplied to the paper's algorithm's IFTR", color="grey", marker="*", mfc="none", ls="none", ms=12)]))
        fig.tight_layout()
        save(fig, self.out, "fig07_maee_vs_irs_elements", ["planner", "scheme", "elements", "maee_bits_per_j"], data)
        for p, _, _, _ in PLANNERS:
            iftr = {x[2]: x[3] for x in data if x[0] == p and x[1] == "iftr"}
            for s, paper in PAPER_OVER_IFTR.items():
                at = {x[2]: x[3] / iftr[x[2]] for x in data if x[0] == p and x[1] == s and x[2] in iftr}
                if 30 in at:
                    self.claim(f"{LABEL[s]} / IFTR mAEE at L = 30 (Fig. 14)", paper, at[30], p)
                if at:
                    self.claim(f"{LABEL[s]} / IFTR mAEE over L = {min(at)}…{max(at)} (min–max)", "–", f"{min(at.values()):.1f}–{max(at.values()):.1f}", p)
            for s in ("jtcd", "cd"):
                pts = sorted((x[2], x[3]) for x in data if x[0] == p and x[1] == s)
                if pts:
                    self.claim(f"{LABEL[s]} mAEE grows with L and levels off (Fig. 14): L = {pts[0][0]} → {pts[-1][0]}", "grows, levels off",
                               " → ".join(f"{v:.3g}" for _, v in pts), p)
            cd = {x[2]: x[3] for x in data if x[0] == p and x[1] == "cd"}
            td = {x[2]: x[3] for x in data if x[0] == p and x[1] == "td"}
            common = sorted(set(cd) & set(td))
            if common:
                wins = [n for n in common if cd[n] > td[n]]
                self.claim("CD beats TD at every L (Fig. 14)", "every L", f"CD > TD at L = {', '.join(map(str, wins)) or 'none'} of {', '.join(map(str, common))}", p)

    # 8: mAEE against the carrier, both absorption models.
    def carrier(self):
        d = self.sweep("carrier")
        if d is None:
            return
        data = [(planner_of(r), r["radio.atmosphere.model"], r["scheme"], float(r["radio.carrier_hz"]) / 1e9, float(r["maee"])) for r in d.rows]
        planners = [pl for pl in PLANNERS if any(x[0] == pl[0] for x in data)]
        fig, axes = plt.subplots(1, len(planners), figsize=(6.5 * len(planners), 5), sharey=True, squeeze=False)
        models = (("itu-p676", "-", "o", "ITU-R P.676-12 (0.1–1 THz)"), ("paper", "--", "s", "the paper's fit (275–400 GHz only)"))
        for ax, (p, label, _, _) in zip(axes[0], planners):
            drawn = []
            for model, style, marker, _ in models:
                for s in SCHEMES:
                    pts = sorted((x[3], x[4]) for x in data if x[0] == p and x[1] == model and x[2] == s)
                    if pts:
                        drawn.append((f"{LABEL[s]}, κ {model}", pts, dict(ls=style, marker=marker, ms=4, color=COLOUR[s])))
            draw_series(ax, drawn)
            ax.set_yscale("log")
            ax.set_xlabel("carrier frequency (GHz)")
            ax.set_ylabel("mAEE (bits/J)")
            ax.set_title(f"mAEE vs carrier, {label}, φ = 0.6 %", fontsize=9)
            ax.grid(alpha=0.3, which="both")
        legends(fig, ("scheme", scheme_handles(SCHEMES)), ("absorption κ", [line(l, color="black", ls=st, marker=m) for _, st, m, l in models]))
        fig.tight_layout()
        save(fig, self.out, "fig08_maee_vs_carrier", ["planner", "absorption_model", "scheme", "carrier_ghz", "maee_bits_per_j"], data)
        for p, _, _, _ in planners:
            for s in ("jtcd", "cd"):
                pts = sorted((x[3], x[4]) for x in data if x[0] == p and x[1] == "paper" and x[2] == s)
                if pts:
                    self.claim(f"{LABEL[s]} mAEE falls with the carrier (Fig. 15): {pts[0][0]:g} → {pts[-1][0]:g} GHz, the paper's κ", "falls",
                               " → ".join(f"{v:.3g}" for _, v in pts), p)

    # 9: absorption.
    def absorption(self):
        path = os.path.join(self.data, "atmosphere.csv")
        if not os.path.isfile(path):
            print(f"skipped figure 9: no {path}", file=sys.stderr)
            return
        rows = read_csv(path)
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5))
        data = []
        for h, c in (("0.6", "tab:blue"), ("50", "tab:orange"), ("100", "tab:red")):
            sel = [r for r in rows if r["humidity_percent"] == h]
            f = [float(r["f_hz"]) / 1e9 for r in sel]
            a1.plot(f, [float(r["kappa_itu_p676_per_m"]) for r in sel], "-", color=c, label=f"ITU-R P.676, φ = {h} %")
            pf = [(float(r["f_hz"]) / 1e9, float(r["kappa_paper_per_m"])) for r in sel if r["kappa_paper_per_m"]]
            if pf:
                a1.plot(*zip(*pf), "--", color=c, lw=2, label=f"the paper's fit, φ = {h} %")
            data += [(r["f_hz"], h, r["kappa_paper_per_m"], r["kappa_itu_p676_per_m"]) for r in sel]
        a1.set_yscale("log")
        a1.set_xlabel("frequency (GHz)")
        a1.set_ylabel("absorption coefficient κ (1/m)")
        a1.set_title("Absorption coefficient, 296 K, 101 325 Pa", fontsize=9)
        a1.grid(alpha=0.3, which="both")
        a1.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2, frameon=False)
        sel = [r for r in rows if r["humidity_percent"] == "50"]
        for dist, c in zip((10, 50, 100, 200, 500, 1000), plt.get_cmap("viridis")([0.0, 0.2, 0.4, 0.6, 0.8, 0.95])):
            f = [float(r["f_hz"]) / 1e9 for r in sel]
            a2.plot(f, [10 * math.log10(math.e) * float(r["kappa_itu_p676_per_m"]) * dist for r in sel], color=c, label=f"d = {dist} m")
        a2.set_yscale("log")
        a2.set_xlabel("frequency (GHz)")
        a2.set_ylabel(r"molecular absorption loss $10\,\log_{10} e^{\kappa d}$ (dB)")
        a2.set_title("Absorption loss vs frequency and distance, ITU-R P.676, φ = 50 %", fontsize=9)
        a2.grid(alpha=0.3, which="both")
        a2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        fig.tight_layout()
        save(fig, self.out, "fig09_absorption", ["f_hz", "humidity_percent", "kappa_paper_per_m", "kappa_itu_p676_per_m"], data)

    # 10: mAEE against ε, and over the random UE draws.
    def beyond(self):
        by_eps, draws = self.sweep("epsilon"), self.sweep("ue_draws")
        if by_eps is None and draws is None:
            return
        fig, axes = plt.subplots(1, 2, figsize=(13, 5))
        data, notes = [], []
        planners = set()
        if by_eps:
            ax = axes[0]
            for p, _, style, marker in PLANNERS:
                for s in ("jtcd", "cd"):
                    pts = sorted((float(r["covertness.epsilon"]), float(r["maee"]), float(r["covert_slot_fraction"] or "nan")) for r in by_eps.rows if planner_of(r) == p and r["scheme"] == s)
                    if pts:
                        planners.add(p)
                        ax.plot([x[0] for x in pts], [x[1] for x in pts], style, marker=marker, color=COLOUR[s])
                        data += [("epsilon", p, s, g(x[0]), g(x[1]), g(x[2])) for x in pts]
                        self.claim(f"{LABEL[s]} mAEE rises as ε loosens: ε = {pts[0][0]:g} → {pts[-1][0]:g}", "rises", f"{pts[0][1]:.3g} → {pts[-1][1]:.3g}", p)
            covert = [float(r["covert_slot_fraction"]) for r in by_eps.rows if r["covert_slot_fraction"]]
            if covert and min(covert) == 1.0:
                notes.append("the twin found every slot covert in every plan")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("ε")
            ax.set_ylabel("mAEE (bits/J)")
            ax.set_title("mAEE vs covertness ε" + (f" ({notes[-1]})" if notes else ""), fontsize=9)
            ax.grid(alpha=0.3, which="both")
        if draws:
            ax = axes[1]
            for i, (p, label, _, marker) in enumerate(PLANNERS):
                for j, s in enumerate(("jtcd", "cd")):
                    pts = sorted((int(r["ues.seed"]), float(r["maee"]), float(r["covert_slot_fraction"] or "nan")) for r in draws.rows if planner_of(r) == p and r["scheme"] == s)
                    if not pts:
                        continue
                    planners.add(p)
                    # Offset the four series of a draw a little so that none hides another.
                    ax.plot([x[0] + 0.12 * (2 * i + j - 1.5) for x in pts], [x[1] for x in pts], ls="none", marker=marker, color=COLOUR[s])
                    data += [("ues.seed", p, s, x[0], g(x[1]), g(x[2])) for x in pts]
                    m = [x[1] for x in pts]
                    self.claim(f"{LABEL[s]} mAEE over {len(m)} random UE draws, median (min–max), ε = 0.01", "one draw only",
                               f"{statistics.median(m):.0f} ({min(m):.0f}–{max(m):.0f})", p)
            covert = [float(r["covert_slot_fraction"]) for r in draws.rows if r["covert_slot_fraction"]]
            ax.set_yscale("log")
            ax.set_xlabel("UE draw (ues.seed)")
            ax.set_ylabel("mAEE (bits/J)")
            seeds = sorted({int(r["ues.seed"]) for r in draws.rows})
            ax.set_xticks(seeds)
            spread = f"{100 * min(covert):.0f} %" if covert and min(covert) == max(covert) else f"{100 * min(covert or [0]):.0f}–{100 * max(covert or [0]):.0f} %"
            ax.set_title(f"mAEE over random draws of the five UEs, ε = 0.01 (covert slots in the twin: {spread})"
                         if covert else "mAEE over random draws of the five UEs, ε = 0.01", fontsize=9)
            ax.grid(alpha=0.3)
        legends(fig, ("scheme", scheme_handles(["jtcd", "cd"])), ("planner", planner_handles(planners, marker=True)))
        fig.tight_layout()
        save(fig, self.out, "fig10_epsilon_and_ue_draws", ["axis", "planner", "scheme", "value", "maee_bits_per_j", "covert_slot_fraction"], data)

    # 12: JTCD/CD over the random UE draws, with the paper scene's place among them.
    def robustness(self):
        draws, section5 = self.sweep("ue_draws"), self.sweep("section5")
        if draws is None:
            return
        ratios, paper_scene = {}, {}
        for p, _, _, _ in PLANNERS:
            m = {}
            for r in draws.rows:
                if planner_of(r) == p:
                    m.setdefault(int(r["ues.seed"]), {})[r["scheme"]] = float(r["maee"])
            ratios[p] = sorted((seed, v["jtcd"] / v["cd"]) for seed, v in m.items() if "jtcd" in v and "cd" in v and v["cd"] > 0)
            if section5:
                v = {r["scheme"]: float(r["maee"]) for r in section5.rows if planner_of(r) == p and float(r["covertness.epsilon"]) == 0.01}
                if "jtcd" in v and "cd" in v:
                    paper_scene[p] = v["jtcd"] / v["cd"]
        planners = [pl for pl in PLANNERS if ratios.get(pl[0])]
        if not planners:
            return
        fig, ax = plt.subplots(figsize=(7.5, 5))
        table = []
        for i, (p, label, _, marker) in enumerate(planners):
            values = [v for _, v in ratios[p]]
            ax.boxplot([values], positions=[i], widths=0.5, whis=(0, 100), medianprops=dict(color="black"))
            ax.plot([i + 0.3 * ((k % 5) / 4 - 0.5) for k in range(len(values))], values, ls="none", marker=marker, color="tab:purple", alpha=0.7)
            q1, med, q3 = statistics.quantiles(values, n=4, method="inclusive")
            here = paper_scene.get(p)
            if here is not None:
                ax.plot(i, here, "*", ms=14, color="tab:red")
            rank = 1 + sum(v > here for v in values) if here is not None else None
            table.append((p, len(values), g(min(values)), g(q1), g(med), g(q3), g(max(values)), g(here) if here else "", rank or "", len(values) + 1))
            self.claim(f"JTCD / CD over {len(values)} random UE draws, median, ε = 0.01", PAPER_RATIO, med, p)
            if here is not None:
                self.claim(f"JTCD / CD of scenes/paper.toml: rank among it and the {len(values)} draws (1: highest)", "–", f"{here:.2f}, rank {rank} of {len(values) + 1}", p)
        ax.axhline(PAPER_RATIO, color="black", ls="-.", lw=1)
        ax.set_xticks(range(len(planners)), [label.replace(" (", "\n(") for _, label, _, _ in planners], fontsize=8)
        ax.set_ylabel("JTCD / CD mAEE")
        ax.set_title(f"JTCD / CD over {max(len(ratios[p]) for p, *_ in planners)} random draws of the five UEs, ε = 0.01", fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        legends(fig, ("", [line("one draw", color="tab:purple", marker="o", ls="none"), line("box: quartiles and median;\nwhiskers: min–max", color="black"),
                           line("scenes/paper.toml", color="tab:red", marker="*", ls="none", ms=12), line("the paper's ≈ 4", color="black", ls="-.")]))
        fig.tight_layout()
        save(fig, self.out, "fig12_robustness", ["planner", "draws", "min", "q1", "median", "q3", "max", "paper_scene", "paper_scene_rank", "of"], table)

    # 13: a real surface (issue 38): mAEE against the phase bits and against β_min, both
    # covertness forms, with the covert slots the twin found.
    def surface(self):
        d = self.sweep("surface")
        if d is None:
            return
        data = []  # (axis, value, covertness, scheme, mAEE, covert slots)
        for r in d.rows:
            irs, form = r["irs"], r["solver"].split("= ")[1].strip("}")
            covert = r["covert_slot_fraction"]
            if "phase_bits" in irs:
                axis, value = "phase_bits", int(irs.split("phase_bits = ")[1].strip("}"))
            elif "beta_min" in irs:
                axis, value = "beta_min", float(irs.split("beta_min = ")[1].split(",")[0])
            else:
                # The ideal surface: continuous phases, and β_min = 1.
                data.append(("phase_bits", 0, form, r["scheme"], float(r["maee"]), covert))
                axis, value = "beta_min", 1.0
            data.append((axis, value, form, r["scheme"], float(r["maee"]), covert))
        fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
        styles = {"bound": ("-", "o"), "exact": ("--", "s")}
        for form, (ls, marker) in styles.items():
            for s in ("jtcd", "cd"):
                bits = sorted((x[1], x[4]) for x in data if x[0] == "phase_bits" and x[2] == form and x[3] == s)
                if bits:
                    # Continuous (0 in the data) drawn right of the largest bit count.
                    top = max(v for v, _ in bits) + 1
                    pts = sorted((v if v > 0 else top, m) for v, m in bits)
                    a.plot([p[0] for p in pts], [p[1] for p in pts], ls=ls, marker=marker, color=COLOUR[s], label=f"{LABEL[s]}, {form}")
                    a.set_xticks([p[0] for p in pts], [str(p[0]) if p[0] != top else "cont." for p in pts])
                betas = sorted((x[1], x[4]) for x in data if x[0] == "beta_min" and x[2] == form and x[3] == s)
                if betas:
                    b.plot([p[0] for p in betas], [p[1] for p in betas], ls=ls, marker=marker, color=COLOUR[s], label=f"{LABEL[s]}, {form}")
        for ax in (a, b):
            ax.set_yscale("log")
            ax.set_ylabel("mAEE (bits/J)")
            ax.grid(alpha=0.3, which="both")
        a.set_xlabel("phase bits b")
        a.set_title("mAEE against the surface's phase resolution (unit amplitude)", fontsize=9)
        b.set_xlabel("β_min (practical amplitude, φ = 0.43π, α = 1.6; 1: ideal)")
        b.set_title("mAEE against the amplitude's floor β_min (continuous phases)", fontsize=9)
        b.invert_xaxis()
        legends(fig, ("scheme, covertness", [line(f"{LABEL[s]}, {f}", ls=styles[f][0], marker=styles[f][1], color=COLOUR[s]) for f in styles for s in ("jtcd", "cd")]))
        fig.tight_layout()
        save(fig, self.out, "fig13_maee_vs_surface", ["axis", "value", "covertness", "scheme", "maee_bits_per_j", "covert_slot_fraction"], data)

    # 11: the noise regime: σ² from the paper's −180 dBm to the thermal floor.
    def regime(self):
        by_l, by_f = self.sweep("regime"), self.sweep("regime_carrier")
        if by_l is None and by_f is None:
            return
        series = []  # (family, value label, value, planner, σ² dBm, scheme, mAEE, mACT)
        for d, family in ((by_l, "L"), (by_f, "f")):
            if d is None:
                continue
            for r in d.rows:
                if family == "L":
                    lx, ly = (int(x.split("=")[1]) for x in r["irs"].strip("{} ").split(","))
                    value, label = lx * ly, f"L = {lx}×{ly}"
                else:
                    value = float(r["radio.carrier_hz"]) / 1e9
                    label = f"f = {value:g} GHz"
                series.append((family, label, value, planner_of(r), float(r["radio.noise_dbm"]), r["scheme"], float(r["maee"]), float(r["mact_bps"])))
        families = [f for f in ("L", "f") if any(x[0] == f for x in series)]
        fig, axes = plt.subplots(len(families), 3, figsize=(17, 4.6 * len(families)), squeeze=False)
        # kTB over the paper scene's W = 1 GHz at 290 K, and with a 10 dB noise figure.
        ktb = -174.0 + 10 * math.log10(1e9)
        data = []
        for row, family in zip(axes, families):
            values = sorted({(x[2], x[1]) for x in series if x[0] == family})
            colours = dict(zip((v for v, _ in values), plt.get_cmap("viridis")([i / max(1, len(values) - 1) * 0.9 for i in range(len(values))])))
            for p, _, style, _ in PLANNERS:
                for v, label in values:
                    pts = {}
                    for x in series:
                        if x[0] == family and x[2] == v and x[3] == p:
                            pts.setdefault(x[4], {})[x[5]] = x
                    sig = sorted(pts)
                    jtcd = [(s, pts[s]["jtcd"][6]) for s in sig if "jtcd" in pts[s]]
                    cd_rate = [(s, pts[s]["cd"][7] / 1e6) for s in sig if "cd" in pts[s]]
                    ratio = [(s, pts[s]["jtcd"][6] / pts[s]["cd"][6]) for s in sig if "jtcd" in pts[s] and "cd" in pts[s] and pts[s]["cd"][6] > 0]
                    for ax, curve in zip(row, (jtcd, cd_rate, ratio)):
                        if curve:
                            ax.plot(*zip(*curve), style, marker="o", ms=4, color=colours[v])
                    data += [(family, g(v), p, g(s), g(pts[s].get("jtcd", (0,) * 8)[6]), g(pts[s].get("cd", (0,) * 8)[6]),
                              g(pts[s].get("jtcd", (0,) * 8)[7]), g(pts[s].get("cd", (0,) * 8)[7])) for s in sig]
            titles = (f"JTCD mAEE vs σ², by {family}", f"CD mACT vs σ², by {family}", f"JTCD / CD mAEE vs σ², by {family}")
            ylabels = ("mAEE (bits/J)", "mACT (Mb/s)", "JTCD / CD")
            for ax, title, ylabel in zip(row, titles, ylabels):
                ax.axvline(-180, color="grey", ls=":", lw=1)
                ax.axvline(ktb, color="tab:red", ls=":", lw=1)
                ax.axvline(ktb + 10, color="tab:red", ls="--", lw=1)
                ax.set_xlabel("σ² (dBm)")
                ax.set_ylabel(ylabel)
                ax.set_title(title, fontsize=9)
                ax.grid(alpha=0.3, which="both")
            row[0].set_yscale("log")
            row[1].set_yscale("log")
            row[1].axhline(PAPER_MACT[("cd", 0.01)], color="black", ls="-.", lw=1)
            row[2].axhline(PAPER_RATIO, color="black", ls="-.", lw=1)
            value_handles = [line(label, color=colours[v], marker="o") for v, label in values]
            row[2].legend(handles=value_handles, title=f"by {family} (colour)", fontsize=7, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
        planners = {x[3] for x in series}
        legends(fig, ("planner", planner_handles(planners)),
                ("marks", [line("−180 dBm (the paper's σ², read as a total)", color="grey", ls=":"), line(f"kTB, 290 K, W = 1 GHz ({ktb:.0f} dBm)", color="tab:red", ls=":"),
                           line(f"kTB + 10 dB noise figure ({ktb + 10:.0f} dBm)", color="tab:red", ls="--"),
                           line("the paper's value (CD's 10.88 Mb/s; JTCD/CD ≈ 4)", color="black", ls="-.")]))
        fig.tight_layout(rect=(0, 0, 0.97, 1))
        save(fig, self.out, "fig11_noise_regime", ["family", "value", "planner", "noise_dbm", "jtcd_maee", "cd_maee", "jtcd_mact_bps", "cd_mact_bps"], data)
        for p in sorted(planners):
            for noise in (-180.0, -90.0):
                cd = [x for x in series if x[0] == "L" and x[1] == "L = 5×6" and x[3] == p and x[4] == noise and x[5] == "cd"]
                if cd:
                    self.claim(f"CD mACT (Mb/s) at σ² = {noise:g} dBm, L = 5×6, ε = 0.01", PAPER_MACT[("cd", 0.01)], cd[0][7] / 1e6, p)

    def write_claims(self):
        write_csv(os.path.join(self.out, "claims.csv"), ["claim", "paper", "ours", "ours_over_paper", "planner"], self.claims)
        print("wrote claims.csv")


def running_mean(xs, w=15):
    out = []
    for i in range(len(xs)):
        window = [x for x in xs[max(0, i - w // 2): i + w // 2 + 1] if not math.isnan(x)]
        out.append(statistics.mean(window) if window and not math.isnan(xs[i]) else math.nan)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collect", metavar="SWEEPS", help="first take the data of SWEEPS/NAME (sweep outputs) into --data")
    ap.add_argument("--atmosphere", help="with --collect: the atmosphere example's CSV")
    ap.add_argument("--data", default=os.path.join(HERE, "sweeps"), help="the sweeps' data (default: docs/sweeps)")
    ap.add_argument("--out", default=os.path.join(HERE, "figures"), help="where the figures go (default: docs/figures)")
    ap.add_argument("--only", help="draw only these figures (comma-separated: history, per_slot, zeta, irs, carrier, absorption, beyond, robustness, regime, surface), and leave claims.csv alone")
    a = ap.parse_args()
    if a.atmosphere and not a.collect:
        sys.exit("--atmosphere goes with --collect")
    if a.collect:
        os.makedirs(a.data, exist_ok=True)
        collect(a.collect, a.data, a.atmosphere)
    os.makedirs(a.out, exist_ok=True)
    f = Figures(a.data, a.out)
    drawers = {"history": f.history, "per_slot": f.per_slot, "zeta": f.zeta, "irs": f.irs, "carrier": f.carrier, "absorption": f.absorption,
               "beyond": f.beyond, "robustness": f.robustness, "regime": f.regime, "surface": f.surface}
    only = a.only.split(",") if a.only else list(drawers)
    unknown = [n for n in only if n not in drawers]
    if unknown:
        sys.exit(f"--only: no figure {', '.join(unknown)} (have {', '.join(drawers)})")
    for name in only:
        drawers[name]()
    if not a.only:
        f.write_claims()


if __name__ == "__main__":
    main()
