"""Digest of a plan without its timings: two plans with the same digest are the same plan, bit
for bit, in every slot, metric and history entry (wall and solver times left out, since they
vary from run to run).

    python3 plan_digest.py PLAN.json   -> prints the hex digest and the mAEE
"""
import hashlib
import json
import sys

TIMINGS = {"wall_s", "solver_s"}


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMINGS}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


plan = json.load(open(sys.argv[1]))
# Fields a plan format revision adds are not part of the plan's content, nor is a setting
# format 5 added at the value every earlier plan was made with.
for key in ("format",):
    plan.pop(key, None)
if plan.get("solver", {}).get("objective_over") == "waypoint":
    del plan["solver"]["objective_over"]
canonical = json.dumps(strip(plan), sort_keys=True, separators=(",", ":"))
print(hashlib.sha256(canonical.encode()).hexdigest(), repr(plan["metrics"]["maee"]))
