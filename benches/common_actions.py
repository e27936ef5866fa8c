#!/usr/bin/env python3
"""Mean actions and execution time of planner pairs on the scenes both solved.

Usage:  python3 benches/common_actions.py results.jsonl [folder]

The bench table averages actions over each planner's own successes, so a
planner that solves harder scenes looks worse; this compares like with like.
"""
import collections
import json
import sys

PAIRS = [("phis+", "phia+"), ("phis", "phia"), ("phia", "ooa"), ("phis", "ooa"), ("phis+", "ooa-pick")]


def main():
    rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
    folder = sys.argv[2] if len(sys.argv) > 2 else "random"
    by = collections.defaultdict(dict)
    for r in rows:
        if r["folder"] == folder:
            by[r["planner"]][r["scene"]] = r
    print(f"| {folder}: A vs B | scenes both solved | actions A | actions B | execution A (s) | execution B (s) |")
    print("|---|---:|---:|---:|---:|---:|")
    for a, b in PAIRS:
        both = [s for s in by[a] if by[a][s]["success"] and s in by[b] and by[b][s]["success"]]
        if not both:
            continue
        mean = lambda p, f: sum(f(by[p][s]) for s in both) / len(both)
        acts = lambda r: len(r["actions"])
        ex = lambda r: r["execution_time_s"]
        print(f"| {a} vs {b} | {len(both)} | {mean(a, acts):.2f} | {mean(b, acts):.2f} | {mean(a, ex):.1f} | {mean(b, ex):.1f} |")


if __name__ == "__main__":
    main()
