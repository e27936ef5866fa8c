#!/usr/bin/env python3
"""For each sweep of each successful plan in a bench JSONL, the deepest overlap
between an obstacle of `state_after` and the arm capsule at the sweep's end
(the second-to-last waypoint, the link running back along the heading, which
is the direction of the insert segment). Stalled pushes are counted apart:
the arm backed off before the sweep's end.

    python3 benches/sweep_end_overlap.py results.jsonl [--jam 0.002]
"""
import json
import math
import sys


def seg_dist(p, a, b):
    ab = (b[0] - a[0], b[1] - a[1])
    l2 = ab[0] ** 2 + ab[1] ** 2
    t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2))
    q = (a[0] + ab[0] * t, a[1] + ab[1] * t)
    return math.hypot(p[0] - q[0], p[1] - q[1])


def main():
    path = sys.argv[1]
    jam = float(sys.argv[sys.argv.index("--jam") + 1]) if "--jam" in sys.argv else 0.002
    scenes = {}
    pushes = stalled = over = 0
    for line in open(path):
        v = json.loads(line)
        if not v.get("success"):
            continue
        s = scenes.setdefault(v["scene"], json.load(open(v["scene"])))
        r = s["object_radius"]
        a = s.get("arm", {}).get("radius", 0.04)
        length = 2 * (s["shelf"]["depth"] + s["shelf"]["width"]) + 1
        for act in v["actions"]:
            # Sweeps only: a straight push (GRTC) has no sideways end.
            if "sweep" not in act["primitive"]:
                continue
            pushes += 1
            if act.get("stalled"):
                stalled += 1
                continue
            w = act["waypoints"]
            (x1, y1), (x2, y2) = w[1], w[2]
            n = math.hypot(x2 - x1, y2 - y1) or 1.0
            h = ((x2 - x1) / n, (y2 - y1) / n)
            tip = w[-2]
            tail = (tip[0] - h[0] * length, tip[1] - h[1] * length)
            depth = max(a + r - seg_dist(p, tail, tip) for p in act["state_after"]["obstacles"])
            if depth > jam:
                over += 1
                print(f"{v['planner']} {v['scene']}: {1e3 * depth:.1f} mm")
    print(f"{pushes} sweeps of successful plans, {stalled} stalled, {over} end more than {jam * 1e3:.0f} mm inside an obstacle")


if __name__ == "__main__":
    main()
