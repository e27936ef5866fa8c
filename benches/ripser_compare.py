#!/usr/bin/env python3
"""Compares phpush's H0 with ripser.py's on the same points, for exactness and speed.

Usage (from the repository root; ripser is needed for this script only):
    pip install ripser
    python3 benches/ripser_compare.py            # checks answers, times both, prints the table
    python3 benches/ripser_compare.py --fixtures # also rewrites tests/data/ripser_h0.json

phpush's time is criterion's median from `cargo bench --bench h0`, run by this
script in the same session; ripser's is the median of repeated calls of
ripser(X, maxdim=0) on the same point counts.
"""
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from ripser import ripser

ROOT = Path(__file__).resolve().parent.parent
SIZES = [10, 100, 1000, 5000]
BIN = ROOT / "target" / "release" / "phpush"


def ripser_bars(x):
    # ripser.py's distances for duplicate points come out as ~1e-8 rather than 0
    # (rounding in its distance computation); those are the zero-length bars it
    # means to drop, so bars below the 2e-6 tolerance are dropped here too.
    d = ripser(x, maxdim=0)["dgms"][0]
    return sorted((float(b), float(e)) for b, e in d if e > 2e-6)


def phpush_bars(x, path):
    np.savetxt(path, x, delimiter=",", fmt="%.17g")
    out = subprocess.run([BIN, "h0", "--json", path], check=True, capture_output=True, text=True)
    return sorted((b, float("inf") if e is None else e) for b, e in json.loads(out.stdout)["bars"])


def same(a, b, tol=2e-6):
    return len(a) == len(b) and all(abs(p[1] - q[1]) <= tol or p[1] == q[1] for p, q in zip(a, b))


def clouds():
    rng = np.random.default_rng(2022)
    yield "random-200", rng.random((200, 2))
    yield "grid-15x15", np.array([[i * 0.05, j * 0.05] for i in range(15) for j in range(15)])
    base = rng.random((40, 2))
    yield "duplicates", np.vstack([base, base[:15], base[:5]])
    yield "collinear", np.column_stack([np.sort(rng.random(60)), np.zeros(60)])
    yield "one-point", np.array([[0.25, 0.75]])
    for n in SIZES:
        yield f"uniform-{n}", np.random.default_rng(n).random((n, 2))


def median_time(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main():
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    tmp = ROOT / "target" / "h0cmp"
    tmp.mkdir(parents=True, exist_ok=True)
    fixtures = []
    for name, x in clouds():
        ok = same(ripser_bars(x), phpush_bars(x, tmp / f"{name}.csv"))
        print(f"{name:>14}: {'exact (within 2e-6)' if ok else 'MISMATCH'}")
        if not ok:
            sys.exit(1)
        fixtures.append({"name": name, "points": x.tolist(),
                         "deaths": [e for _, e in ripser_bars(x) if np.isfinite(e)]})
    if "--fixtures" in sys.argv:
        (ROOT / "tests" / "data" / "ripser_h0.json").write_text(json.dumps(fixtures) + "\n")
    subprocess.run(["cargo", "bench", "--bench", "h0", "--", "--noplot"], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)
    print("\n| points | ripser.py H0 (median) | phpush H0 (criterion median) | speed-up |")
    print("|---:|---:|---:|---:|")
    for n in SIZES:
        x = np.random.default_rng(n).random((n, 2))
        reps = 5 if n >= 5000 else 20
        t_rip = median_time(lambda: ripser(x, maxdim=0), reps)
        est = json.loads((ROOT / "target/criterion/h0" / str(n) / "new/estimates.json").read_text())
        t_ph = est["median"]["point_estimate"] * 1e-9
        print(f"| {n} | {t_rip * 1e3:.3f} ms | {t_ph * 1e3:.4f} ms | {t_rip / t_ph:.0f}× |")


if __name__ == "__main__":
    main()
