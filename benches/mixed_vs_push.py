#!/usr/bin/env python3
"""What picking adds where pushing alone already succeeds.

Usage:  python3 benches/mixed_vs_push.py PUSH.jsonl MIXED.jsonl [planner]

PUSH.jsonl and MIXED.jsonl are `phpush bench` results of the same scenes,
the second with `--primitives push,pick`. Per folder (its path): 3D successes of each,
then over the scenes both solve the mean execution time and actions of
each, the change, and the plans that pick.
"""
import collections
import json
import os
import sys


def load(path, planner):
    rows = (json.loads(l) for l in open(path) if l.strip())
    # Keyed by the scene's folder path: two folders may share a name.
    return {(os.path.dirname(r["scene"]), r["scene"]): r for r in rows if r["planner"] == planner}


def main():
    planner = sys.argv[3] if len(sys.argv) > 3 else "phis+"
    push, mixed = load(sys.argv[1], planner), load(sys.argv[2], planner)
    folders = collections.defaultdict(list)
    for key in push.keys() & mixed.keys():
        folders[key[0]].append(key)
    print(f"| {planner}: folder | push only | mixed | both solve | execution (s) push / mixed | change | actions push / mixed | mixed plans that pick there |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for folder, keys in sorted(folders.items()):
        both = [k for k in keys if push[k]["success"] and mixed[k]["success"]]
        mean = lambda rows, f: sum(f(rows[k]) for k in both) / max(len(both), 1)
        ex = lambda r: r["execution_time_s"]
        n = lambda r: len(r["actions"])
        ep, em = mean(push, ex), mean(mixed, ex)
        picks = sum(any(a["primitive"] == "pick" for a in mixed[k]["actions"]) for k in both)
        print(
            f"| {folder} | {sum(push[k]['success'] for k in keys)} | {sum(mixed[k]['success'] for k in keys)} "
            f"| {len(both)} | {ep:.2f} / {em:.2f} | {(em / ep - 1) * 100:+.1f}% "
            f"| {mean(push, n):.3f} / {mean(mixed, n):.3f} | {picks} |"
        )


if __name__ == "__main__":
    main()
