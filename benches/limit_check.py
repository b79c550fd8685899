"""Slope limits hold along every planned path on the paper's field, sampled every 5 mm.

Plans the paper's query on its motocross field (``**roughplan.PAPER`` preprocessing) under each
slope limit, with every planner (Dijkstra, A*, Lazy Theta*, RRT* at several seeds) and each of
the paper's metrics (distance, height, slope, combined), samples every returned path every
``--step`` metres with ``Terrain.slope``, and prints per path the sampled maximum, the
evaluator's exact ``max_slope_deg`` and the limit. Exits non-zero, naming the path, when any
sampled or exact maximum exceeds its limit by more than 1e-9 degrees, when a path is not found,
or when the exact maximum is below the sampled one.

    python3 benches/limit_check.py --cloud ../shared/data/campinhoremaster3.pcd
                                   [--limits 30 35] [--seeds 1 2 3] [--iterations 10000]
                                   [--step 0.005]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import roughplan as rp
from roughplan.problem import make_metric

TOLERANCE_DEG = 1e-9
METRICS = ("distance", "height", "slope", "combined")


def sampled_max(terrain: rp.Terrain, xy: np.ndarray, step: float) -> float:
    """The largest slope (degrees) at points every ``step`` metres along each segment, both
    ends included."""
    best = -np.inf
    for a, b in zip(xy[:-1], xy[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        best = max(best, float(np.max(terrain.slope(a + t * (b - a)))))
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cloud", required=True, help="the paper's point cloud (campinhoremaster3.pcd)")
    ap.add_argument("--limits", type=float, nargs="+", default=[30.0, 35.0], help="slope limits, degrees")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="RRT* seeds")
    ap.add_argument("--iterations", type=int, default=10000, help="RRT* iterations")
    ap.add_argument("--step", type=float, default=0.005, help="sampling step along the paths, metres")
    args = ap.parse_args()
    if not os.path.isfile(args.cloud):
        print(f"error: no point cloud at {args.cloud!r}", file=sys.stderr)
        return 2
    terrain = rp.Terrain.from_file(args.cloud, **rp.PAPER)
    start, goal = rp.PAPER_START, rp.PAPER_GOAL
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {os.path.basename(args.cloud)} at "
          f"{terrain.resolution:g} m ({terrain.shape[1]} x {terrain.shape[0]} nodes), start {start}, goal {goal}; "
          f"paths sampled every {args.step * 1000:g} mm")
    print()
    print("| limit (deg) | planner | metric | sampled max (deg) | exact max (deg) | margin (deg) |")
    print("|---|---|---|---|---|---|")
    failures = []
    worst = -np.inf
    count = 0
    for limit in args.limits:
        limits = rp.Limits(max_slope=limit)
        for metric_name in METRICS:
            runs = []
            for planner, fn in (("Dijkstra", rp.dijkstra), ("A*", rp.astar), ("Lazy Theta*", rp.theta_star)):
                pkey = {"Dijkstra": "dijkstra", "A*": "astar", "Lazy Theta*": "thetastar"}[planner]
                metric = make_metric(metric_name, pkey, terrain, limits=limits)
                runs.append((planner, fn(terrain, start, goal, metric=metric, limits=limits)))
            for seed in args.seeds:
                metric = make_metric(metric_name, "rrtstar", terrain, limits=limits)
                runs.append((f"RRT* seed {seed}", rp.rrt_star(terrain, start, goal, metric=metric, limits=limits,
                                                             iterations=args.iterations, seed=seed)))
            for planner, result in runs:
                name = f"{planner} {metric_name} under {limit:g} deg"
                if not result.found:
                    failures.append(f"{name}: no path found")
                    print(f"| {limit:g} | {planner} | {metric_name} | not found | | |")
                    continue
                xy = np.asarray(result.path)[:, :2]
                sampled = sampled_max(terrain, xy, args.step)
                exact = rp.evaluate(xy, terrain).max_slope_deg
                count += 1
                worst = max(worst, sampled - limit, exact - limit)
                print(f"| {limit:g} | {planner} | {metric_name} | {sampled:.4f} | {exact:.4f} | "
                      f"{limit - max(sampled, exact):.4f} |", flush=True)
                if sampled > limit + TOLERANCE_DEG:
                    failures.append(f"{name}: sampled maximum {sampled!r} exceeds the limit")
                if exact > limit + TOLERANCE_DEG:
                    failures.append(f"{name}: the evaluator's maximum {exact!r} exceeds the limit")
                if exact < sampled - TOLERANCE_DEG:
                    failures.append(f"{name}: the evaluator's maximum {exact!r} is below the sampled {sampled!r}")
    print()
    print(f"{count} paths; the largest excess over the limit (sampled or exact): {worst:+.6f} deg")
    if failures:
        print("FAILED:", file=sys.stderr)
        for f in failures:
            print(f"  {f}", file=sys.stderr)
        return 1
    print("every path stays within its limit")
    return 0


if __name__ == "__main__":
    sys.exit(main())
