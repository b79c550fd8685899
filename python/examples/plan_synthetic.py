"""Plan a path on the built-in synthetic motocross-like terrain and draw it.

    python python/examples/plan_synthetic.py [OUT_DIR]

Plans with A* under the slope metric and a 30 degree slope limit, measures the path with the
evaluator at a 0.1 m step and writes OUT_DIR/slope_path.png (default: out/examples).
"""

import os
import sys

import roughplan
from roughplan.plot import save, terrain_figure

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("out", "examples")
os.makedirs(out, exist_ok=True)

terrain = roughplan.Terrain.synthetic("motocross", resolution=0.3)
start, goal = roughplan.PAPER_START, roughplan.PAPER_GOAL
limits = roughplan.Limits(max_slope=30.0)

result = roughplan.astar(terrain, start, goal, metric=roughplan.Slope(), limits=limits)
if not result.found:
    sys.exit("no path under a 30 degree slope limit")
e = roughplan.evaluate(result.path, terrain, step=0.1)
print(f"A* (slope metric, max 30 deg): {len(result.path)} vertices, {result.nodes_expanded} nodes expanded "
      f"in {result.seconds * 1e3:.1f} ms")
print(f"  distance {e.distance:.2f} m, height variation {e.height_variation:.2f} m, "
      f"max slope {e.max_slope_deg:.1f} deg, energy {e.energy_j:.0f} J")

fig = terrain_figure(terrain, title="A*, slope metric, 30 deg limit", paths=[("A* path", result.path)],
                     start=start, goal=goal)
print("wrote", save(fig, os.path.join(out, "slope_path.png")))
