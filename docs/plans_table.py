#!/usr/bin/env python3
"""The mAEE of every committed scene's default plan, per scheme, as the Markdown table of
docs/RESULTS.md ("The committed plans"), from tests/fixtures/plan_digests.txt (what
`.ci/plan-digests BIN --write` records and CI checks bit for bit).

    python3 docs/plans_table.py
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMES = ["jtcd", "cd", "td", "iftr"]


def main():
    path = os.path.join(ROOT, "tests", "fixtures", "plan_digests.txt")
    maee = {}
    for n, line in enumerate(open(path), 1):
        fields = line.split()
        if len(fields) != 4:
            sys.exit(f"{path}:{n}: expected 'scene scheme digest maee', got {line!r}")
        scene, scheme, _, value = fields
        maee[(os.path.basename(scene).removesuffix(".toml"), scheme)] = float(value)
    scenes = sorted({s for s, _ in maee})
    print("| scene | " + " | ".join(s.upper() for s in SCHEMES) + " | JTCD ÷ IFTR |")
    print("|---|" + "---:|" * (len(SCHEMES) + 1))
    for scene in scenes:
        row = [maee.get((scene, s)) for s in SCHEMES]
        cells = ["–" if v is None else f"{v:,.0f}".replace(",", " ") if v >= 100 else f"{v:.4g}" for v in row]
        jtcd, iftr = row[0], row[-1]
        ratio = f"{jtcd / iftr:,.1f}".replace(",", " ") if jtcd is not None and iftr else "–"
        print(f"| {scene} | " + " | ".join(cells) + f" | {ratio} |")


if __name__ == "__main__":
    main()
