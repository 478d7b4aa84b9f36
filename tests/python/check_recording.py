"""Reads a covert-twin recording back with the Rerun Python SDK (the version pinned in
.ci/rerun-version) and compares one time series with the plan: p_a per slot.

    python3 tests/python/check_recording.py OUT/recording.rrd OUT/plan.json
"""

import json
import sys

import rerun as rr
import rerun.experimental as ex


def main(rrd_path: str, plan_path: str) -> int:
    plan = json.load(open(plan_path))
    expected = [s["p_a"] for s in plan["slots"]]
    series = {}
    entities = set()
    timelines = set()
    for chunk in ex.RrdReader(rrd_path).stream().to_chunks():
        entities.add(chunk.entity_path)
        batch = chunk.to_record_batch()
        timelines.update(n for n in batch.schema.names if n in ("sim_time", "slot", "bsca_iteration"))
        if chunk.entity_path == "/plots/p_a_w" and not chunk.is_static:
            slots = batch.column("slot").to_pylist()
            values = batch.column("Scalars:scalars").to_pylist()
            for slot, v in zip(slots, values):
                series[slot] = v[0]
    problems = []
    for needed in ["/world/uirs", "/world/ucj", "/world/ues", "/world/links/signal", "/plots/p_a_w", "/summary"]:
        if needed not in entities:
            problems.append(f"entity {needed} missing")
    for needed in ["sim_time", "slot", "bsca_iteration"]:
        if needed not in timelines:
            problems.append(f"timeline {needed} missing")
    if sorted(series) != list(range(len(expected))):
        problems.append(f"p_a logged for {len(series)} slots, the plan has {len(expected)}")
    worst = max((abs(series.get(n, float("nan")) - p) / max(abs(p), 1e-300) for n, p in enumerate(expected)), default=0.0)
    if not worst <= 1e-12:
        problems.append(f"p_a differs from plan.json by {worst:.3e} (relative)")
    print(f"rerun-sdk {rr.__version__}: {len(entities)} entities, timelines {sorted(timelines)}, "
          f"p_a for {len(series)} slots, worst relative difference from plan.json {worst:.1e}")
    for p in problems:
        print("FAILED:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
