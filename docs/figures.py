"""The paper's figures (and two beyond it) from the sweeps of scenes/sweeps/.

    python3 docs/figures.py SWEEPS --atmosphere ATMOSPHERE.csv --out docs/figures

SWEEPS holds one folder per sweep file, named like it (section5, irs_elements, carrier,
epsilon, ue_draws, regime, regime_carrier: `covert-twin sweep scenes/sweeps/NAME.toml --out SWEEPS/NAME`);
ATMOSPHERE.csv is what `cargo run --release --example atmosphere` prints. Every figure is a
PNG with its data as a CSV of the same name beside it; `claims.csv` holds our values of the
paper's quantitative claims. A sweep folder that is missing skips its figures (and says so).
docs/reproduce.sh runs all of it. Needs matplotlib (pip install matplotlib==3.11.2).
"""
import argparse
import csv
import json
import math
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

SCHEMES = ["jtcd", "cd", "td", "iftr"]
LABEL = {"jtcd": "JTCD", "cd": "CD", "td": "TD", "iftr": "IFTR"}
COLOUR = {"jtcd": "tab:blue", "cd": "tab:orange", "td": "tab:green", "iftr": "tab:red"}
# The two planners of the sweeps, by their `solver` cell.
PLANNERS = [("paper", "paper's algorithm (paper blocks, 1 start)", "-"), ("joint", "default planner (joint blocks, 4 starts)", "--")]


def planner_of(row):
    cell = row.get("solver", "")
    return "paper" if "paper" in cell else "joint"


def read_rows(folder):
    with open(os.path.join(folder, "results.csv")) as f:
        return list(csv.DictReader(f))


def point_file(folder, row, name):
    return os.path.join(folder, "points", row["point"], name)


def load_json(path):
    with open(path) as f:
        return json.load(f)


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def legend(ax, **kw):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def save(fig, out, name, header, rows):
    fig.tight_layout()
    fig.savefig(os.path.join(out, name + ".png"), dpi=110)
    plt.close(fig)
    write_csv(os.path.join(out, name + ".csv"), header, rows)
    print(f"wrote {name}.png and {name}.csv")


def ok(rows):
    return [r for r in rows if r["status"] == "ok"]


class Figures:
    def __init__(self, sweeps, out):
        self.sweeps = sweeps
        self.out = out
        self.claims = []

    def folder(self, name):
        path = os.path.join(self.sweeps, name)
        if not os.path.isfile(os.path.join(path, "results.csv")):
            print(f"skipped the figures of {name}: no {path}/results.csv", file=sys.stderr)
            return None
        return path

    def plans(self, folder, rows):
        """(row, plan) for every ok row whose plan exists."""
        for r in ok(rows):
            path = point_file(folder, r, r["scheme"] + ".plan.json")
            if os.path.isfile(path):
                yield r, load_json(path)

    # 1, 2: mAEE, mACT and APC against the outer iteration.
    def history(self):
        folder = self.folder("section5")
        if folder is None:
            return
        rows = read_rows(folder)
        eps = sorted({float(r["covertness.epsilon"]) for r in rows})
        data = []
        for r, plan in self.plans(folder, rows):
            if r["scheme"] == "iftr":
                continue
            for it in plan["history"]:
                data.append((float(r["covertness.epsilon"]), planner_of(r), r["scheme"], it["iteration"], it["maee"], it["mact_bps"], it["apc_w"]))
        fig, axes = plt.subplots(1, len(eps), figsize=(6 * len(eps), 4.5), squeeze=False)
        for ax, e in zip(axes[0], eps):
            self.history_panel(ax, data, e, 4, "mAEE (bits/J)")
            ax.set_title(f"mAEE vs outer iteration, ε = {e}")
        save(fig, self.out, "fig01_maee_vs_iteration", ["epsilon", "planner", "scheme", "iteration", "maee_bits_per_j", "mact_bps", "apc_w"], data)
        fig, axes = plt.subplots(2, len(eps), figsize=(6 * len(eps), 8), squeeze=False)
        for j, e in enumerate(eps):
            self.history_panel(axes[0][j], data, e, 5, "mACT (Mb/s)", scale=1e-6)
            axes[0][j].set_title(f"mACT vs outer iteration, ε = {e}")
            self.history_panel(axes[1][j], data, e, 6, "APC (W)")
            axes[1][j].set_title(f"APC vs outer iteration, ε = {e}")
        save(fig, self.out, "fig02_mact_apc_vs_iteration", ["epsilon", "planner", "scheme", "iteration", "maee_bits_per_j", "mact_bps", "apc_w"], data)
        self.section5_claims(rows)

    def history_panel(self, ax, data, eps, column, ylabel, scale=1.0):
        for planner, label, style in PLANNERS:
            for s in SCHEMES[:3]:
                pts = [(d[3], d[column] * scale) for d in data if d[0] == eps and d[1] == planner and d[2] == s]
                if pts:
                    ax.plot(*zip(*pts), style, marker="D", ms=4, color=COLOUR[s], label=f"{LABEL[s]}, {label}")
        ax.set_xlabel("outer iteration")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        legend(ax, fontsize=7)

    def section5_claims(self, rows):
        def value(eps, planner, scheme, column):
            for r in ok(rows):
                if float(r["covertness.epsilon"]) == eps and planner_of(r) == planner and r["scheme"] == scheme:
                    return float(r[column])
            return None

        for planner, _, _ in PLANNERS:
            for eps in (0.01, 0.03):
                j, c = value(eps, planner, "jtcd", "maee"), value(eps, planner, "cd", "maee")
                if j and c:
                    self.claims.append((f"JTCD / CD mAEE at the last iteration, ε = {eps}", "≈ 4", f"{j / c:.2f}", planner))
                for scheme, paper in (("td", {0.01: 11.36, 0.03: 17.96}[eps]), ("cd", 10.88)):
                    v = value(eps, planner, scheme, "mact_bps")
                    if v is not None:
                        self.claims.append((f"{LABEL[scheme]} mACT (Mb/s), ε = {eps}", f"{paper}", f"{v / 1e6:.2f}", planner))

    # 3, 4, 6: trajectories, speeds and powers of one plan per scheme.
    def per_slot(self):
        folder = self.folder("section5")
        if folder is None:
            return
        rows = read_rows(folder)
        chosen = {}
        for r, plan in self.plans(folder, rows):
            if float(r["covertness.epsilon"]) == 0.01:
                chosen[(planner_of(r), r["scheme"])] = plan
        if not chosen:
            return
        any_plan = next(iter(chosen.values()))
        inputs = any_plan["scene_inputs"]
        ues = [inputs[k] for k in sorted((k for k in inputs if k.startswith("ues[")), key=lambda k: int(k[4:-1]))]
        zone = inputs["zone_radius_m"]
        ap = inputs["ap"]

        # 3: trajectories of JTCD and TD.
        fig, axes = plt.subplots(2, 2, figsize=(12, 12))
        traj = []
        for i, (planner, label, _) in enumerate(PLANNERS):
            for j, scheme in enumerate(["jtcd", "td"]):
                ax = axes[i][j]
                plan = chosen.get((planner, scheme))
                ax.add_patch(plt.Circle(ap[:2], zone, fill=False, ls=":", color="grey"))
                ax.plot(ap[0], ap[1], "k^", ms=9, label="AP")
                for k, u in enumerate(ues):
                    ax.plot(u[0], u[1], "ks", ms=6)
                    ax.annotate(f"UE{k + 1}", (u[0], u[1]), textcoords="offset points", xytext=(5, 5))
                if plan:
                    qr = [s["q_r"] for s in plan["slots"]]
                    qj = [s["q_j"] for s in plan["slots"]]
                    ax.plot([q[0] for q in qr], [q[1] for q in qr], "-", color="tab:blue", label="UIRS")
                    ax.plot([q[0] for q in qj], [q[1] for q in qj], "-", color="tab:red", label="UCJ")
                    ax.plot(qr[0][0], qr[0][1], "o", color="tab:blue")
                    ax.plot(qj[0][0], qj[0][1], "o", color="tab:red")
                    for n, s in enumerate(plan["slots"]):
                        traj.append((planner, scheme, n, n * plan["slot_s"], *s["q_r"][:2], *s["q_j"][:2], s["ue"]))
                ax.set_aspect("equal")
                ax.set_xlim(-zone * 1.05, zone * 1.05)
                ax.set_ylim(-zone * 1.05, zone * 1.05)
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
                ax.set_title(f"{LABEL[scheme]}, {label}, ε = 0.01", fontsize=9)
                legend(ax, fontsize=8, loc="lower left")
                ax.grid(alpha=0.3)
        save(fig, self.out, "fig03_trajectories", ["planner", "scheme", "slot", "time_s", "uirs_x_m", "uirs_y_m", "ucj_x_m", "ucj_y_m", "scheduled_ue"], traj)

        # 4: speeds; 6: powers.
        speed = lambda key: lambda s: math.hypot(*s[key])  # noqa: E731
        power = lambda key: lambda s: s[key]  # noqa: E731
        self.time_panels(chosen, [(speed("v_r"), "UIRS", "UIRS speed"), (speed("v_j"), "UCJ", "UCJ speed")], "speed (m/s)", False,
                         "fig04_speed_vs_time", ["planner", "scheme", "uav", "time_s", "speed_mps"])
        self.time_panels(chosen, [(power("p_a"), "p_a", "AP power p_a"), (power("p_j_hat"), "p_j_hat", "UCJ peak jamming p̂_j")], "power (W)", True,
                         "fig06_powers_vs_time", ["planner", "scheme", "power", "time_s", "watts"])

    def time_panels(self, chosen, series, ylabel, log, name, header):
        """One panel per (planner, series) of a per-slot quantity against time, every scheme."""
        fig, axes = plt.subplots(len(PLANNERS), len(series), figsize=(12, 7), sharex=True, squeeze=False)
        data = []
        for i, (planner, label, _) in enumerate(PLANNERS):
            for j, (value, tag, title) in enumerate(series):
                ax = axes[i][j]
                for scheme in SCHEMES:
                    plan = chosen.get((planner, scheme))
                    if not plan:
                        continue
                    t = [n * plan["slot_s"] for n in range(len(plan["slots"]))]
                    y = [value(s) for s in plan["slots"]]
                    ax.plot(t, y, color=COLOUR[scheme], label=LABEL[scheme])
                    data += [(planner, scheme, tag, tt, yy) for tt, yy in zip(t, y)]
                ax.set_title(f"{title}, {label}, ε = 0.01", fontsize=9)
                ax.set_ylabel(ylabel)
                ax.set_xlabel("time (s)")
                if log:
                    ax.set_yscale("log")
                ax.grid(alpha=0.3)
                legend(ax, fontsize=8)
        save(fig, self.out, name, header, data)

    # 5: ζ* per UE with the twin's empirical detection error.
    def zeta(self):
        folder = self.folder("section5")
        if folder is None:
            return
        rows = read_rows(folder)
        # The default planner's flights, or the paper algorithm's where the sweep has no other.
        by_planner = {}
        for r in ok(rows):
            path = point_file(folder, r, r["scheme"] + ".report.json")
            if float(r["covertness.epsilon"]) == 0.01 and os.path.isfile(path):
                by_planner.setdefault(planner_of(r), {})[r["scheme"]] = load_json(path)
        planner = "joint" if "joint" in by_planner else "paper"
        reports = by_planner.get(planner)
        if not reports:
            return
        planner_label = dict((p, l) for p, l, _ in PLANNERS)[planner]
        schemes = [s for s in SCHEMES if s in reports]
        fig, axes = plt.subplots(len(schemes), 1, figsize=(12, 3.4 * len(schemes)), squeeze=False, sharex=True)
        data = []
        cmap = plt.get_cmap("tab10")
        for ax, scheme in zip(axes[:, 0], schemes):
            rep = reports[scheme]
            eps = rep["epsilon"]
            ues = sorted({w["ue"] for s in rep["slots"] for w in s["willies"]})
            for k in ues:
                # Every slot, NaN where UE k is Bob (lines and bands break there).
                t, zb, emp, lo, hi = [], [], [], [], []
                for s in rep["slots"]:
                    w = next((w for w in s["willies"] if w["ue"] == k), None)
                    t.append(s["time_s"])
                    if w is None:
                        zb.append(math.nan), emp.append(math.nan), lo.append(math.nan), hi.append(math.nan)
                        continue
                    zb.append(w["zeta_bound"])
                    emp.append(w["detection_error"])
                    lo.append(w["error_ci"][0])
                    hi.append(w["error_ci"][1])
                    data.append((scheme, s["slot"], s["time_s"], k + 1, s["ue"] + 1, w["zeta_bound"], w["zeta_exact"], w["detection_error"], *w["error_ci"]))
                c = cmap(k)
                ax.plot(t, zb, "-", color=c, lw=1.3)
                # The twin's per-slot estimate is noisy (its interval is ± 0.016 at 10 000
                # trials): a running mean over 15 slots shows whether it follows ζ*.
                def mean(xs, w=15):
                    out = []
                    for i in range(len(xs)):
                        window = [x for x in xs[max(0, i - w // 2): i + w // 2 + 1] if not math.isnan(x)]
                        out.append(statistics.mean(window) if window and not math.isnan(xs[i]) else math.nan)
                    return out
                ax.plot(t, mean(emp), "--", color=c, lw=1.0)
                # Its 95 % interval, averaged over the same window.
                ax.fill_between(t, mean(lo), mean(hi), color=c, alpha=0.07, lw=0)
            ax.axhline(1 - eps, color="k", ls=":")
            bottom = 1 - 4 * eps
            # The scheduled UE (Bob) of every slot, as a coloured strip along the bottom.
            ax.scatter([s["time_s"] for s in rep["slots"]], [bottom + 0.3 * eps] * len(rep["slots"]), c=[cmap(s["ue"]) for s in rep["slots"]], marker="|", s=60)
            ax.set_ylim(bottom, 1 + 1.5 * eps)
            ax.set_ylabel("ζ* / detection error")
            ax.set_title(f"{LABEL[scheme]}, {planner_label}, ε = {eps}: covert slots {100 * rep['summary']['covert_slot_fraction']:.1f} %, empirical within its CI of exact ζ* in {100 * rep['summary']['zeta_match_fraction']:.1f} % of pairs", fontsize=9)
            handles = [matplotlib.lines.Line2D([], [], color=cmap(k), lw=2, label=f"UE{k + 1}") for k in ues]
            handles += [
                matplotlib.lines.Line2D([], [], color="k", ls="-", label="ζ* (L² bound, planned)"),
                matplotlib.lines.Line2D([], [], color="k", ls="--", label="twin's detection error, 15-slot mean (band: its 95 % interval)"),
                matplotlib.lines.Line2D([], [], color="k", ls=":", label="1 − ε"),
                matplotlib.lines.Line2D([], [], color="grey", marker="|", ls="", ms=10, label="scheduled UE (colour)"),
            ]
            ax.legend(handles=handles, fontsize=7, ncol=5, loc="upper left")
            ax.grid(alpha=0.3)
        axes[-1][0].set_xlabel("time (s)")
        save(fig, self.out, "fig05_zeta_vs_time", ["scheme", "slot", "time_s", "willie_ue", "scheduled_ue", "zeta_bound", "zeta_exact", "detection_error", "error_ci_low", "error_ci_high"], data)

    # 7: mAEE against L.
    def irs(self):
        folder = self.folder("irs_elements")
        if folder is None:
            return
        rows = ok(read_rows(folder))
        data = []
        for r in rows:
            cell = r["irs"]
            parts = dict(p.split(" = ") for p in cell.strip("{}").split(", "))
            data.append((planner_of(r), r["scheme"], int(parts["lx"]) * int(parts["ly"]), float(r["maee"])))
        fig, ax = plt.subplots(figsize=(8, 5))
        for planner, label, style in PLANNERS:
            for s in SCHEMES:
                pts = sorted((d[2], d[3]) for d in data if d[0] == planner and d[1] == s)
                if pts:
                    ax.plot(*zip(*pts), style, marker="o", color=COLOUR[s], label=f"{LABEL[s]}, {label}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("IRS elements L = Lx·Ly")
        ax.set_ylabel("mAEE (bits/J)")
        ax.set_title("mAEE vs number of IRS elements, ε = 0.01")
        ax.grid(alpha=0.3, which="both")
        legend(ax, fontsize=7)
        save(fig, self.out, "fig07_maee_vs_irs_elements", ["planner", "scheme", "elements", "maee_bits_per_j"], data)
        for planner, _, _ in PLANNERS:
            iftr = {d[2]: d[3] for d in data if d[0] == planner and d[1] == "iftr"}
            for s, paper in (("jtcd", "≈ 22"), ("cd", "≈ 9"), ("td", "≈ 5")):
                ratios = [d[3] / iftr[d[2]] for d in data if d[0] == planner and d[1] == s and d[2] in iftr]
                if ratios:
                    self.claims.append((f"{LABEL[s]} / IFTR mAEE over L (min–max)", paper, f"{min(ratios):.1f}–{max(ratios):.1f}", planner))

    # 8: mAEE against the carrier.
    def carrier(self):
        folder = self.folder("carrier")
        if folder is None:
            return
        rows = ok(read_rows(folder))
        data = [(planner_of(r), r["radio.atmosphere.model"], r["scheme"], float(r["radio.carrier_hz"]) / 1e9, float(r["maee"])) for r in rows]
        fig, axes = plt.subplots(1, 2, figsize=(13, 5), sharey=True)
        for ax, (planner, label, _) in zip(axes, PLANNERS):
            for model, style, marker in (("itu-p676", "-", "o"), ("paper", "--", "s")):
                for s in SCHEMES:
                    pts = sorted((d[3], d[4]) for d in data if d[0] == planner and d[1] == model and d[2] == s)
                    if pts:
                        ax.plot(*zip(*pts), style, marker=marker, ms=4, color=COLOUR[s], label=f"{LABEL[s]}, κ: {model}")
            ax.set_yscale("log")
            ax.set_xlabel("carrier frequency (GHz)")
            ax.set_ylabel("mAEE (bits/J)")
            ax.set_title(f"mAEE vs carrier, {label}, φ = 0.6 %", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            legend(ax, fontsize=7, ncol=2)
        save(fig, self.out, "fig08_maee_vs_carrier", ["planner", "absorption_model", "scheme", "carrier_ghz", "maee_bits_per_j"], data)

    # 9: absorption.
    def absorption(self, atmosphere):
        if not atmosphere or not os.path.isfile(atmosphere):
            print("skipped figure 9: no --atmosphere CSV", file=sys.stderr)
            return
        with open(atmosphere) as f:
            rows = list(csv.DictReader(f))
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5))
        data = []
        for h, c in (("0.6", "tab:blue"), ("50", "tab:orange"), ("100", "tab:red")):
            sel = [r for r in rows if r["humidity_percent"] == h]
            f = [float(r["f_hz"]) / 1e9 for r in sel]
            a1.plot(f, [float(r["kappa_itu_p676_per_m"]) for r in sel], "-", color=c, label=f"ITU-R P.676, φ = {h} %")
            pf = [(float(r["f_hz"]) / 1e9, float(r["kappa_paper_per_m"])) for r in sel if r["kappa_paper_per_m"]]
            if pf:
                a1.plot(*zip(*pf), "--", color=c, lw=2, label=f"paper eq. (kappa), φ = {h} %")
            data += [(float(r["f_hz"]), h, r["kappa_paper_per_m"], r["kappa_itu_p676_per_m"]) for r in sel]
        a1.set_yscale("log")
        a1.set_xlabel("frequency (GHz)")
        a1.set_ylabel("absorption coefficient κ (1/m)")
        a1.set_title("Absorption coefficient, 296 K, 101 325 Pa", fontsize=9)
        a1.grid(alpha=0.3, which="both")
        legend(a1, fontsize=7)
        sel = [r for r in rows if r["humidity_percent"] == "50"]
        for d, c in zip((10, 50, 100, 200, 500, 1000), plt.get_cmap("viridis")([0.0, 0.2, 0.4, 0.6, 0.8, 0.95])):
            f = [float(r["f_hz"]) / 1e9 for r in sel]
            loss = [10 * math.log10(math.e) * float(r["kappa_itu_p676_per_m"]) * d for r in sel]
            a2.plot(f, loss, color=c, label=f"d = {d} m")
        a2.set_yscale("log")
        a2.set_xlabel("frequency (GHz)")
        a2.set_ylabel("molecular absorption loss 10·log10(e^{κd}) (dB)")
        a2.set_title("Absorption loss vs frequency and distance, ITU-R P.676, φ = 50 %", fontsize=9)
        a2.grid(alpha=0.3, which="both")
        legend(a2, fontsize=7)
        save(fig, self.out, "fig09_absorption", ["f_hz", "humidity_percent", "kappa_paper_per_m", "kappa_itu_p676_per_m"], data)

    # 10: ε and the random UE draws.
    def beyond(self):
        eps_folder, draws_folder = self.folder("epsilon"), self.folder("ue_draws")
        if eps_folder is None and draws_folder is None:
            return
        fig, axes = plt.subplots(1, 3, figsize=(17, 5))
        data = []
        if eps_folder:
            rows = ok(read_rows(eps_folder))
            for planner, label, style in PLANNERS:
                for s in ("jtcd", "cd"):
                    pts = sorted((float(r["covertness.epsilon"]), float(r["maee"]), float(r["covert_slot_fraction"] or "nan")) for r in rows if planner_of(r) == planner and r["scheme"] == s)
                    if not pts:
                        continue
                    e, m, c = zip(*pts)
                    axes[0].plot(e, m, style, marker="o", color=COLOUR[s], label=f"{LABEL[s]}, {label}")
                    axes[1].plot(e, c, style, marker="o", color=COLOUR[s], label=f"{LABEL[s]}, {label}")
                    data += [("epsilon", planner, s, *p) for p in pts]
            axes[0].set_xscale("log")
            axes[0].set_yscale("log")
            axes[0].set_xlabel("ε")
            axes[0].set_ylabel("mAEE (bits/J)")
            axes[0].set_title("mAEE vs covertness ε", fontsize=9)
            axes[1].set_xscale("log")
            axes[1].set_ylim(-0.02, 1.02)
            axes[1].set_xlabel("ε")
            axes[1].set_ylabel("twin's covert slot fraction")
            axes[1].set_title("Empirical covertness (every Willie's CI reaches 1 − ε) vs ε", fontsize=9)
            for ax in axes[:2]:
                ax.grid(alpha=0.3, which="both")
                legend(ax, fontsize=7)
        if draws_folder:
            rows = ok(read_rows(draws_folder))
            ax = axes[2]
            for i, s in enumerate(("jtcd", "cd")):
                pts = sorted((int(r["ues.seed"]), float(r["maee"]), float(r["covert_slot_fraction"] or "nan")) for r in rows if r["scheme"] == s)
                if not pts:
                    continue
                seeds, m, c = zip(*pts)
                mean, sd = statistics.mean(m), (statistics.stdev(m) if len(m) > 1 else 0.0)
                ax.plot([x + 0.15 * (i - 0.5) for x in seeds], m, "o", color=COLOUR[s], label=f"{LABEL[s]}: mean {mean:.0f} ± {sd:.0f} bits/J, covert {100 * min(c):.0f}–{100 * max(c):.0f} %")
                ax.axhline(mean, color=COLOUR[s], ls="--", lw=1)
                ax.axhspan(mean - sd, mean + sd, color=COLOUR[s], alpha=0.1)
                planner = planner_of(next(r for r in rows if r["scheme"] == s))
                data += [("ues.seed", planner, s, *p) for p in pts]
                self.claims.append((f"{LABEL[s]} mAEE over {len(m)} random UE draws (mean ± sd, bits/J), ε = 0.01", "one draw only", f"{mean:.0f} ± {sd:.0f}", planner))
            ax.set_xlabel("UE draw (ues.seed)")
            ax.set_ylabel("mAEE (bits/J)")
            ax.set_title("mAEE over random draws of the five UEs, ε = 0.01", fontsize=9)
            ax.grid(alpha=0.3)
            legend(ax, fontsize=7)
        save(fig, self.out, "fig10_epsilon_and_ue_draws", ["axis", "planner", "scheme", "value", "maee_bits_per_j", "covert_slot_fraction"], data)

    # 11: the noise regime (issue 20): σ² from the paper's −180 dBm to the thermal floor.
    def regime(self):
        by_l, by_f = self.folder("regime"), self.folder("regime_carrier")
        if by_l is None and by_f is None:
            return
        series = []  # (family, value label, value, planner, σ² dBm, scheme, mAEE, mACT)
        for folder, family in ((by_l, "L"), (by_f, "f")):
            if folder is None:
                continue
            for r in ok(read_rows(folder)):
                if family == "L":
                    lx, ly = (int(x.split("=")[1]) for x in r["irs"].strip("{} ").split(","))
                    value, label = lx * ly, f"L = {lx}×{ly}"
                else:
                    value = float(r["radio.carrier_hz"]) / 1e9
                    label = f"f = {value:g} GHz"
                series.append((family, label, value, planner_of(r), float(r["radio.noise_dbm"]), r["scheme"], float(r["maee"]), float(r["mact_bps"])))
        families = [f for f in ("L", "f") if any(d[0] == f for d in series)]
        fig, axes = plt.subplots(len(families), 3, figsize=(17, 4.6 * len(families)), squeeze=False)
        # kTB over the paper scene's W = 1 GHz at 290 K, and with a 10 dB noise figure.
        ktb = -174.0 + 10 * math.log10(1e9)
        data = []
        for row, family in zip(axes, families):
            values = sorted({(d[2], d[1]) for d in series if d[0] == family})
            colours = dict(zip((v for v, _ in values), plt.get_cmap("viridis")([i / max(1, len(values) - 1) * 0.9 for i in range(len(values))])))
            for planner, _, style in PLANNERS:
                for v, label in values:
                    pts = {}
                    for d in series:
                        if d[0] == family and d[2] == v and d[3] == planner:
                            pts.setdefault(d[4], {})[d[5]] = d
                    sig = sorted(pts)
                    jtcd = [(x, pts[x]["jtcd"][6]) for x in sig if "jtcd" in pts[x]]
                    cd_rate = [(x, pts[x]["cd"][7] / 1e6) for x in sig if "cd" in pts[x]]
                    ratio = [(x, pts[x]["jtcd"][6] / pts[x]["cd"][6]) for x in sig if "jtcd" in pts[x] and "cd" in pts[x] and pts[x]["cd"][6] > 0]
                    for ax, line in zip(row, (jtcd, cd_rate, ratio)):
                        if line:
                            ax.plot(*zip(*line), style, marker="o", ms=4, color=colours[v])
                    data += [(family, v, planner, x, pts[x].get("jtcd", (0,) * 8)[6], pts[x].get("cd", (0,) * 8)[6], pts[x].get("jtcd", (0,) * 8)[7], pts[x].get("cd", (0,) * 8)[7]) for x in sig]
            titles = (f"JTCD mAEE vs σ², by {family}", f"CD mACT vs σ², by {family} (the paper: 10.88 Mb/s)", f"JTCD / CD mAEE vs σ², by {family} (the paper: ≈ 4)")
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
            row[1].axhline(10.88, color="black", ls="-.", lw=1)
            row[2].axhline(4.0, color="black", ls="-.", lw=1)
            # Two legends outside the axes: the colour is the value of L or f, the line the planner.
            value_handles = [matplotlib.lines.Line2D([], [], color=colours[v], marker="o", label=label) for v, label in values]
            mark_handles = [
                matplotlib.lines.Line2D([], [], color="grey", ls=":", label="−180 dBm (the paper's σ², read as a total)"),
                matplotlib.lines.Line2D([], [], color="tab:red", ls=":", label=f"kTB, 290 K, W = 1 GHz ({ktb:.0f} dBm)"),
                matplotlib.lines.Line2D([], [], color="tab:red", ls="--", label=f"kTB + 10 dB noise figure ({ktb + 10:.0f} dBm)"),
                matplotlib.lines.Line2D([], [], color="black", ls="-.", label="the paper's value"),
            ]
            planner_handles = [matplotlib.lines.Line2D([], [], color="black", ls=style, label=label) for _, label, style in PLANNERS]
            row[2].legend(handles=value_handles + planner_handles + mark_handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
        save(fig, self.out, "fig11_noise_regime", ["family", "value", "planner", "noise_dbm", "jtcd_maee", "cd_maee", "jtcd_mact_bps", "cd_mact_bps"], data)

    def write_claims(self):
        write_csv(os.path.join(self.out, "claims.csv"), ["claim", "paper", "ours", "planner"], self.claims)
        print("wrote claims.csv")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps")
    ap.add_argument("--atmosphere")
    ap.add_argument("--out", required=True)
    ap.add_argument("--only", help="draw only these figures (comma-separated: history, per_slot, zeta, irs, carrier, absorption, beyond, regime), and leave claims.csv alone")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    f = Figures(a.sweeps, a.out)
    drawers = {
        "history": f.history,
        "per_slot": f.per_slot,
        "zeta": f.zeta,
        "irs": f.irs,
        "carrier": f.carrier,
        "absorption": lambda: f.absorption(a.atmosphere),
        "beyond": f.beyond,
        "regime": f.regime,
    }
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
