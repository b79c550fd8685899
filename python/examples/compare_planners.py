"""Compare Dijkstra and RRT* under each metric on one terrain, measured by one evaluator.

    python python/examples/compare_planners.py [TERRAIN] [OUT_DIR]

TERRAIN is a point-cloud file (preprocessed as in the paper, 0.3 m) or synthetic:KIND
(default synthetic:motocross). RRT* runs 4 seeds in parallel and keeps the median-cost run.
Prints a table and writes OUT_DIR/compare.png (default: out/examples).
"""

import os
import sys

import roughplan
from roughplan import problem
from roughplan.plot import paths_figure, save
from roughplan.reproduce import median_run

spec = sys.argv[1] if len(sys.argv) > 1 else "synthetic:motocross"
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join("out", "examples")
os.makedirs(out, exist_ok=True)

terrain = problem.load_terrain(spec, 0.3)
start, goal = problem.default_query(terrain)
metrics = ["distance", "height", "slope", "combined"]

print(f"{'planner':9s} {'metric':9s} {'distance m':>10s} {'height m':>9s} {'max slope':>9s} {'time ms':>8s}")
panels = {"Dijkstra": [], "RRT*": []}
for m in metrics:
    d = roughplan.dijkstra(terrain, start, goal, metric=problem.make_metric(m, "dijkstra", terrain))
    runs = roughplan.rrt_star_batch(terrain, start, goal, seeds=range(4), iterations=5000,
                                    metric=problem.make_metric(m, "rrtstar", terrain))
    r = median_run(runs)
    for name, res in (("Dijkstra", d), ("RRT*", r)):
        if res is None or not res.found:
            print(f"{name:9s} {m:9s} no path")
            continue
        e = roughplan.evaluate(res.path, terrain, step=0.1)
        print(f"{name:9s} {m:9s} {e.distance:10.2f} {e.height_variation:9.2f} "
              f"{e.max_slope_deg:9.1f} {res.seconds * 1e3:8.1f}")
        panels[name].append((f"{m} ({e.distance:.1f} m)", m, res.path))

fig = paths_figure(terrain, list(panels.items()), start, goal, title=f"Dijkstra and RRT* on {spec}")
print("wrote", save(fig, os.path.join(out, "compare.png")))
