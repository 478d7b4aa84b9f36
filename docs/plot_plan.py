"""Draws a plan's trajectories over its scene: both UAVs' paths (coloured by the slot's
scheduled UE), the UEs, the AP, the zone and the starts; and each UAV's speed over time.

    python3 docs/plot_plan.py SCENE.toml PLAN.json OUT.png [TITLE] [--windows WINDOWS.csv]

A city's buildings are drawn too (hatched where they rise above the UIRS's altitude), and with
--windows each UE's windows at the UIRS's altitude (a CSV of ue,x_m,y_m rows, as
`cargo run --release --example windows -- SCENE --out DIR` writes) as translucent points in
the UE's colour. Needs matplotlib (pip install matplotlib); the scene is read with the standard tomllib.
"""
import json
import math
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    args = sys.argv[1:]
    windows = None
    if "--windows" in args:
        i = args.index("--windows")
        windows = args[i + 1]
        del args[i:i + 2]
    scene_path, plan_path, out = args[:3]
    title = args[3] if len(args) > 3 else plan_path
    scene = tomllib.load(open(scene_path, "rb"))
    plan = json.load(open(plan_path))
    ues = scene["ues"]["positions_m"]
    ap = scene["ap"]["position_m"]
    zone = scene["zone"]["radius_m"]
    slots = plan["slots"]
    colours = plt.get_cmap("tab10")

    fig, (ax, sp) = plt.subplots(1, 2, figsize=(13, 6), gridspec_kw={"width_ratios": [1.1, 1]})
    ax.add_patch(plt.Circle(ap[:2], zone, fill=False, ls="--", color="grey", label="zone"))
    altitude = scene["uirs"]["start_m"][2]
    for b in scene.get("buildings", []):
        (x0, y0, _), (x1, y1, h) = b["min_m"], b["max_m"]
        tall = h > altitude
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="0.55" if tall else "0.8", edgecolor="0.3", hatch="//" if tall else None, zorder=1))
    if windows:
        import csv
        rows = list(csv.DictReader(open(windows)))
        for k in sorted({int(r["ue"]) for r in rows}):
            xs = [float(r["x_m"]) for r in rows if int(r["ue"]) == k]
            ys = [float(r["y_m"]) for r in rows if int(r["ue"]) == k]
            ax.scatter(xs, ys, s=4, color=colours(k), alpha=0.25, lw=0, zorder=0.5)
    ax.plot(*ap[:2], "k^", ms=10, label="AP")
    for k, u in enumerate(ues):
        ax.plot(u[0], u[1], "o", color=colours(k), ms=9)
        ax.annotate(f"UE {k}", (u[0], u[1]), textcoords="offset points", xytext=(6, 6))
    for key, marker, name in (("q_r", "-", "UIRS"), ("q_j", ":", "UCJ")):
        for n in range(len(slots) - 1):
            a, b = slots[n][key], slots[n + 1][key]
            ax.plot([a[0], b[0]], [a[1], b[1]], marker, color=colours(slots[n]["ue"]), lw=2.2 if key == "q_r" else 1.6)
        s0 = slots[0][key]
        ax.plot(s0[0], s0[1], "s" if key == "q_r" else "D", color="black", ms=7, label=f"{name} start/end ({'solid' if key == 'q_r' else 'dotted'})")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{title}: trajectories, coloured by the scheduled UE")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)

    dt = plan["slot_s"]
    t = [n * dt for n in range(len(slots))]
    for key, style, name in (("v_r", "-", "UIRS"), ("v_j", ":", "UCJ")):
        sp.plot(t, [math.hypot(s[key][0], s[key][1]) for s in slots], style, label=name)
    sp.set_xlabel("time (s)")
    sp.set_ylabel("speed (m/s)")
    m = plan["metrics"]
    sp.set_title(f"speed; mAEE {m['maee']:.0f} bits/J, mACT {m['mact_bps'] / 1e6:.2f} Mb/s, APC {m['apc_w']:.1f} W")
    sp.legend()
    sp.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
