"""The paper's query on its motocross field, per metric: 8-connected A* vs Lazy Theta* vs RRT*.

Plans the paper's start to goal on the 0.3 m grid (the paper's preprocessing of the point
cloud, or the built-in motocross-like field when the cloud is not given), with each metric, by
A*, Lazy Theta* and RRT* (median-cost run of several seeds at a fixed iteration count), and
prints each path's length by the one evaluator at 0.1 m and each planner's own time. The
planners run interleaved per metric, so a busy machine slows them alike.

    python3 benches/field_table.py [--cloud ../shared/data/campinhoremaster3.pcd]
                                   [--iterations 10000] [--seeds 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import roughplan
from roughplan import cli


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cloud", default=None, help="the paper's point cloud (default: the built-in field)")
    ap.add_argument("--iterations", type=int, default=10000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats of the grid planners")
    args = ap.parse_args()
    if args.cloud:
        terrain = roughplan.Terrain.from_file(args.cloud, **roughplan.PAPER)
        spec = os.path.basename(args.cloud)
    else:
        terrain = cli.load_terrain(None, 0.3)
        spec = cli.DEFAULT_TERRAIN
    start, goal = roughplan.PAPER_START, roughplan.PAPER_GOAL
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {spec} at {terrain.resolution:g} m "
          f"({terrain.shape[1]} x {terrain.shape[0]} nodes), start {start}, goal {goal}")
    print(f"machine: {platform.machine()} {platform.system()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    print(f"RRT*: median-cost run of seeds 0..{args.seeds - 1} at {args.iterations} iterations (one thread); "
          f"grid planners: best time of {args.repeats}")
    print()
    print("| metric | planner | length at 0.1 m (m) | own cost | time (s) | time / A*'s |")
    print("|---|---|---:|---:|---:|---:|")
    for m in ("distance", "height", "slope", "combined", "energy"):
        grid_metric = cli.make_metric(m, "astar", terrain)
        any_metric = cli.make_metric(m, "thetastar", terrain)
        rows = []
        best = {}
        for _ in range(args.repeats):
            for name, fn, metric in (("A*", roughplan.astar, grid_metric),
                                     ("Lazy Theta*", roughplan.theta_star, any_metric)):
                r = fn(terrain, start, goal, metric=metric)
                if name not in best or r.seconds < best[name].seconds:
                    best[name] = r
        runs = [roughplan.rrt_star(terrain, start, goal, metric=any_metric, iterations=args.iterations, seed=s)
                for s in range(args.seeds)]
        found = sorted((r for r in runs if r.found), key=lambda r: r.cost)
        a_time = best["A*"].seconds
        for name in ("A*", "Lazy Theta*"):
            r = best[name]
            rows.append((name, roughplan.evaluate(r.path, terrain, step=0.1).distance, r.cost, r.seconds))
        if found:
            med = found[(len(found) - 1) // 2]
            rows.append((f"RRT* {args.iterations // 1000}k (median of {len(found)})",
                         roughplan.evaluate(med.path, terrain, step=0.1).distance, med.cost,
                         statistics.median(r.seconds for r in runs)))
        for name, length, cost, secs in rows:
            print(f"| {m} | {name} | {length:.2f} | {cost:.4g} | {secs:.4f} | {secs / a_time:.2f} |")


if __name__ == "__main__":
    main()
