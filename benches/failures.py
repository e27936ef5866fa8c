#!/usr/bin/env python3
"""Classifies the failures of the paper planners in a bench JSONL file.

Usage:  python3 benches/failures.py results.jsonl [planner ...]

For each failed (scene, planner) it takes the configuration the planner got
stuck in (the scene, or the state after its last executed push), runs
`phpush inspect --json` on it, and sorts the paper push for the first
candidate radius into one of these kinds:
  beside-target   the cluster reaches within r + arm + 5 mm of the target, so
                  the sweep, which must stop short, cannot get past it;
  clamped-lane    the side lane is squeezed against a wall, so inserting
                  ploughs lane obstacles towards the target;
  other           neither.
It prints the planner's own rejection reasons next to the kind.
"""
import collections
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "phpush"


def stuck_scene(row):
    scene = json.loads(Path(row["scene"]).read_text())
    executed = [a for a in row["actions"] if a.get("state_after")]
    if executed:
        last = executed[-1]["state_after"]
        scene["obstacles"], scene["target"] = last["obstacles"], last["target"]
        settle(scene)
    return scene


def settle(scene):
    """Undo the physics engine's sub-millimetre contact penetrations and wall
    overhangs, so the stored state passes the scene validator."""
    r, d, w = scene["object_radius"], scene["shelf"]["depth"], scene["shelf"]["width"]
    pts = [scene["target"]] + scene["obstacles"]
    for _ in range(50):
        for p in pts:
            p[0] = min(max(p[0], r), d - r)
            p[1] = min(max(p[1], r), w - r)
        moved = False
        for i in range(len(pts)):
            for j in range(i + 1, len(pts)):
                dx, dy = pts[j][0] - pts[i][0], pts[j][1] - pts[i][1]
                dist = (dx * dx + dy * dy) ** 0.5
                if 0 < dist < 2 * r + 1e-6:
                    k = (2 * r + 2e-6 - dist) / (2 * dist)
                    pts[i][0] -= dx * k; pts[i][1] -= dy * k
                    pts[j][0] += dx * k; pts[j][1] += dy * k
                    moved = True
        if not moved:
            break
    scene["target"], scene["obstacles"] = pts[0], pts[1:]


def kind(scene, inspect):
    pushes = inspect["pushes"]
    if not pushes:
        return "reach-blocked"
    p = pushes[0]
    r, a = scene["object_radius"], scene.get("arm", {}).get("radius", 0.04)
    wp = p["waypoints"]
    # The straight and tilted frames differ; the insertion depth along the
    # heading is the distance from the lane point outside to the insertion point.
    rect = p["rect"]
    tx = max(pt[0] for pt in inspect["path_region"]["polygon"])
    if rect[2] + r > tx - (r + a + 0.005) + 1e-9:
        return "beside-target"
    lane_gap = abs(wp[2][1] - (rect[1] if p["direction"] == "up" else rect[3]))
    if lane_gap < a + r + 0.005 - 1e-6:
        return "clamped-lane"
    return "other"


def main():
    rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
    planners = sys.argv[2:] or ["phia", "phis", "ooa", "random"]
    counts = collections.Counter()
    for row in rows:
        if row["success"] or row["planner"] not in planners:
            continue
        scene = stuck_scene(row)
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(scene, f)
        try:
            out = subprocess.run([BIN, "inspect", "--json", f.name], capture_output=True, text=True)
        finally:
            Path(f.name).unlink()
        k = kind(scene, json.loads(out.stdout)) if out.returncode == 0 else "invalid-state"
        reasons = ", ".join(f"{n}× {w}" for w, n in sorted(row.get("rejected_pushes", {}).items()))
        print(f"{row['planner']:>7} {Path(row['scene']).name:>16}: {k:<14} ({reasons})")
        counts[(row["planner"], k)] += 1
    print()
    for (p, k), n in sorted(counts.items()):
        print(f"{p:>7} {k:<14} {n}")


if __name__ == "__main__":
    main()
