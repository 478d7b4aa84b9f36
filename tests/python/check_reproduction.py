"""Checks a reproduction (docs/reproduce.sh OUT): every figure and its CSV exist, no plan's
mAEE history decreases, and JTCD ≥ CD ≥ IFTR at every L of the IRS sweep.

usage: python3 tests/python/check_reproduction.py OUT FIGURES
"""
import csv
import glob
import json
import os
import sys

out, figures = sys.argv[1:3]
names = ["fig01_maee_vs_iteration", "fig02_mact_apc_vs_iteration", "fig03_trajectories", "fig04_speed_vs_time", "fig05_zeta_vs_time",
         "fig06_powers_vs_time", "fig07_maee_vs_irs_elements", "fig08_maee_vs_carrier", "fig09_absorption", "fig10_epsilon_and_ue_draws", "fig11_noise_regime", "fig12_robustness"]
for n in names:
    for ext in ("png", "csv"):
        path = os.path.join(figures, f"{n}.{ext}")
        assert os.path.getsize(path) > 100, path
assert os.path.getsize(os.path.join(figures, "claims.csv")) > 20

plans = glob.glob(os.path.join(out, "*", "points", "*", "*.plan.json"))
assert plans, "no plans"
for path in plans:
    h = [it["maee"] for it in json.load(open(path))["history"]]
    assert all(b >= a * (1 - 1e-9) for a, b in zip(h, h[1:])), f"{path}: mAEE history decreases: {h}"

rows = [r for r in csv.DictReader(open(os.path.join(out, "irs_elements", "results.csv")))]
assert all(r["status"] == "ok" and r["verified"] == "true" for r in rows), [r for r in rows if r["status"] != "ok"]
by = {}
for r in rows:
    by.setdefault((r["irs"], r["solver"]), {})[r["scheme"]] = float(r["maee"])
for key, m in by.items():
    assert m["jtcd"] >= m["cd"] * (1 - 1e-9) >= m["iftr"] * (1 - 1e-9), f"{key}: JTCD ≥ CD ≥ IFTR fails: {m}"
print(f"reproduction: {len(names)} figures, {len(plans)} plans with non-decreasing histories, JTCD ≥ CD ≥ IFTR at {len(by)} IRS sizes")
