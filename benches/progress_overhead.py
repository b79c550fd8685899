#!/usr/bin/env python3
"""What a progress bar costs: the batch functions with ``progress=False`` (one native call,
rayon inside) against ``progress=<counter>`` (one native call per chunk of ``threads`` runs,
the bar advanced after each chunk), side by side and interleaved, on the built-in
motocross-like terrain at 0.3 m. It also checks that both give the same results.

The counter stands in for a bar (a tqdm bar is hidden when stderr is not a terminal, and
drawing it is not what is measured here).

Usage: python benches/progress_overhead.py [--rounds 5] [--seeds 16] [--iterations 500 5000]
       [--paths 8] [--threads N] [--no-simulation]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import roughplan as rp


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--iterations", type=int, nargs="+", default=[500, 5000])
    ap.add_argument("--paths", type=int, default=8)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--no-simulation", action="store_true", help="only the RRT* batches")
    args = ap.parse_args()

    t = rp.Terrain.synthetic("motocross", resolution=0.3, seed=0)
    start, goal = rp.PAPER_START, rp.PAPER_GOAL
    seeds = list(range(args.seeds))
    print(f"machine: {platform.platform()}, {os.cpu_count()} cores, load {os.getloadavg()}")
    print(f"terrain motocross 0.3 m {t.shape}, {args.seeds} seeds, threads {args.threads or 'all'}, "
          f"{args.rounds} interleaved rounds; times are medians")

    for n in args.iterations:
        plain_s, bar_s = [], []
        for _ in range(args.rounds):
            a_s, a = timed(lambda: rp.rrt_star_batch(t, start, goal, seeds=seeds, iterations=n,
                                                     threads=args.threads))
            count = []
            b_s, b = timed(lambda: rp.rrt_star_batch(t, start, goal, seeds=seeds, iterations=n,
                                                     threads=args.threads, progress=count.append))
            assert sum(count) == len(seeds)
            assert [x.cost for x in a] == [y.cost for y in b]
            assert all(np.array_equal(x.path, y.path) for x, y in zip(a, b))
            plain_s.append(a_s)
            bar_s.append(b_s)
        p, q = statistics.median(plain_s), statistics.median(bar_s)
        print(f"rrt_star_batch {args.seeds} x {n:>6} iterations: progress=False {p:8.3f} s, "
              f"progress on {q:8.3f} s, ratio {q / p:5.3f}")

    if args.no_simulation:
        return
    base = rp.dijkstra(t, start, goal).path
    slope = rp.dijkstra(t, start, goal, metric=rp.Slope(), limits=rp.Limits(max_slope=35.0)).path
    paths = [base if i % 2 == 0 else slope for i in range(args.paths)]
    plain_s, bar_s = [], []
    for _ in range(args.rounds):
        a_s, a = timed(lambda: rp.simulate_batch(t, paths, max_time=60.0, threads=args.threads))
        count = []
        b_s, b = timed(lambda: rp.simulate_batch(t, paths, max_time=60.0, threads=args.threads,
                                                 progress=count.append))
        assert sum(count) == len(paths)
        assert all(np.array_equal(x.trajectory, y.trajectory) for x, y in zip(a, b))
        plain_s.append(a_s)
        bar_s.append(b_s)
    p, q = statistics.median(plain_s), statistics.median(bar_s)
    print(f"simulate_batch {args.paths} paths: progress=False {p:8.3f} s, progress on {q:8.3f} s, "
          f"ratio {q / p:5.3f}")


if __name__ == "__main__":
    main()
