#!/usr/bin/env python3
"""phpush.h0 against ripser.py in one Python process, on the same clouds.

Usage (after `pip install ./python ripser`):
    python3 benches/python_h0.py

For each size it checks that the two diagrams agree to 2e-6, then prints the
median of repeated calls of each and their ratio, measured in the same run.
"""
import statistics
import time

import numpy as np
from ripser import ripser

import phpush

SIZES = [100, 1000, 5000]


def median_time(f, x, budget_s=3.0, min_runs=5):
    times = []
    start = time.perf_counter()
    while len(times) < min_runs or time.perf_counter() - start < budget_s:
        t = time.perf_counter()
        f(x)
        times.append(time.perf_counter() - t)
        if len(times) >= 200:
            break
    return statistics.median(times), len(times)


def main():
    rng = np.random.default_rng(2027)
    print("| points | phpush.h0 median (ms) | ripser median (ms) | ripser / phpush |")
    print("|---:|---:|---:|---:|")
    for n in SIZES:
        x = rng.random((n, 2))
        ours = phpush.h0(x)
        theirs = ripser(x, maxdim=0)["dgms"][0]
        theirs = theirs[theirs[:, 1] > 2e-6]
        assert ours.shape == theirs.shape, (ours.shape, theirs.shape)
        assert np.allclose(np.sort(ours[:, 1]), np.sort(theirs[:, 1]), atol=2e-6, rtol=0)
        a, na = median_time(phpush.h0, x)
        b, nb = median_time(lambda x: ripser(x, maxdim=0), x)
        print(f"| {n} | {a * 1e3:.3f} ({na} runs) | {b * 1e3:.1f} ({nb} runs) | {b / a:.0f}× |")


if __name__ == "__main__":
    main()
