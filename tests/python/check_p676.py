"""ITU-R P.676-12 in covert-twin against the Python `itur` package (which implements it).

usage: python3 tests/python/check_p676.py ATMOSPHERE_EXAMPLE_BINARY
Compares κ at every (f, humidity) the example prints between 0.1 and 1 THz, and the
water-vapour pressure of P.453 behind it, within 1 %.
"""
import csv
import io
import math
import subprocess
import sys

import itur.models.itu453 as itu453
import itur.models.itu676 as itu676

itu676.change_version(12)
out = subprocess.run([sys.argv[1]], check=True, capture_output=True, text=True).stdout
rows = list(csv.DictReader(io.StringIO(out)))
worst = (0.0, None)
for r in rows:
    f_ghz = float(r["f_hz"]) / 1e9
    h = float(r["humidity_percent"])
    t = float(r["temperature_k"])
    p_total = float(r["pressure_pa"]) / 100.0
    # P.453: e from relative humidity over water (t in °C), ρ = 216.7 e / T.
    e = float(itu453.water_vapour_pressure(t - 273.15, p_total, h).value)
    rho = 216.7 * e / t
    gamma = float(itu676.gamma_exact(f_ghz, p_total - e, rho, t).value)  # dB/km, dry p
    kappa_itur = gamma * math.log(10) / 10 / 1000
    ours = float(r["kappa_itu_p676_per_m"])
    rel = abs(ours - kappa_itur) / kappa_itur
    if rel > worst[0]:
        worst = (rel, (f_ghz, h, ours, kappa_itur))
assert len(rows) >= 10, len(rows)
assert worst[0] <= 0.01, f"κ differs from itur by {100 * worst[0]:.3f} % at {worst[1]}"
print(f"P.676-12: κ within {100 * worst[0]:.2e} % of itur at {len(rows)} (f, humidity) points in 0.1–1 THz")
