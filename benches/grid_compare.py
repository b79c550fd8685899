"""Grid searches side by side: roughplan's Dijkstra, A* and Lazy Theta* against scipy's
``csgraph.dijkstra`` and (when scikit-image is installed) ``skimage.graph.MCP_Geometric``.

Two 1000 x 1000 terrains at 1 m resolution: uniform random heights in [0, 1) m and a smooth
one (the synthetic Hills). Every tool runs once per round, the rounds interleaved, so that a
busy machine slows all of them alike; the best and the median of the rounds are printed.

* scipy: full single-source search on the same graph (8-connected, distance-metric weights,
  CSR built before the clock starts); its cost field is checked against roughplan's.
* MCP_Geometric: full search from the same corner over a per-node cost array (its own cost
  model: node costs times the step length; here 1 + height), for scale only.
* roughplan: ``cost_to_come`` (full search), and ``dijkstra``, ``astar`` and ``theta_star``
  corner to corner with the distance metric (A*'s cost is checked to equal Dijkstra's).

    python3 benches/grid_compare.py [--n 1000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from typing import Callable, Dict, List

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra as sp_dijkstra

import roughplan

try:
    import skimage
    from skimage.graph import MCP_Geometric
except ImportError:  # optional
    skimage = None
    MCP_Geometric = None


def grid_graph(heights: np.ndarray, res: float) -> sp.csr_matrix:
    """CSR adjacency of the 8-connected grid with 3D-length weights (both directions)."""
    ny, nx = heights.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for dy, dx in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        ys = slice(0, ny - dy)
        xs = slice(max(0, -dx), nx - max(0, dx))
        xs2 = slice(max(0, dx), nx - max(0, -dx) if dx < 0 else nx)
        a, b = idx[ys, xs], idx[dy:, xs2]
        d = np.sqrt((dx * res) ** 2 + (dy * res) ** 2 + (heights[dy:, xs2] - heights[ys, xs]) ** 2)
        rows += [a.ravel(), b.ravel()]
        cols += [b.ravel(), a.ravel()]
        w += [d.ravel(), d.ravel()]
    n = nx * ny
    return sp.csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def terrains(n: int, res: float) -> Dict[str, roughplan.Terrain]:
    rng = np.random.default_rng(7)
    side = (n - 1) * res
    return {
        "uniform": roughplan.Terrain.from_heights(rng.random((n, n)), res),
        "smooth": roughplan.Terrain.synthetic("hills", size=(side, side), resolution=res, seed=1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="grid side in nodes (default 1000)")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    n, res = args.n, 1.0
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; grid {n} x {n} at {res:g} m; "
          f"numpy {np.__version__}, scipy {scipy.__version__}, "
          f"scikit-image {skimage.__version__ if skimage else 'not installed'}")
    print(f"machine: {platform.machine()} {platform.system()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    dist = roughplan.Distance()
    for name, t in terrains(n, res).items():
        h = t.heights
        assert t.shape == (n, n), t.shape
        graph = grid_graph(h, res)
        b = t.bounds
        start, goal = (b[0], b[2]), (b[1], b[3])  # bounds: (min_x, max_x, min_y, max_y)
        runs: Dict[str, Callable[[], object]] = {
            "scipy csgraph.dijkstra (full)": lambda: sp_dijkstra(graph, directed=True, indices=0),
            "roughplan cost_to_come (full)": lambda: roughplan.cost_to_come(t, start, metric=dist),
            "roughplan dijkstra (corner to corner)": lambda: roughplan.dijkstra(t, start, goal, metric=dist),
            "roughplan astar (corner to corner)": lambda: roughplan.astar(t, start, goal, metric=dist),
            "roughplan theta_star (corner to corner)": lambda: roughplan.theta_star(t, start, goal, metric=dist),
        }
        if MCP_Geometric is not None:
            costs = 1.0 + h

            def mcp() -> object:
                m = MCP_Geometric(costs, fully_connected=True)
                return m.find_costs([(0, 0)])

            runs["skimage MCP_Geometric (full)"] = mcp
        times: Dict[str, List[float]] = {k: [] for k in runs}
        out: Dict[str, object] = {}
        for _ in range(args.rounds):
            for k, f in runs.items():
                t0 = time.perf_counter()
                out[k] = f()
                times[k].append(time.perf_counter() - t0)
        ref = out["scipy csgraph.dijkstra (full)"]
        ours = out["roughplan cost_to_come (full)"]
        diff = np.max(np.abs(ours.ravel() - ref) / np.maximum(ref, 1.0))  # type: ignore[union-attr]
        assert diff < 1e-9, f"the full searches disagree by {diff:.2e}"
        d, a = out["roughplan dijkstra (corner to corner)"], out["roughplan astar (corner to corner)"]
        assert abs(a.cost - d.cost) <= 1e-9 * d.cost, (a.cost, d.cost)  # type: ignore[union-attr]
        th = out["roughplan theta_star (corner to corner)"]
        print(f"\n{name}: {graph.nnz} directed edges; full fields agree to {diff:.1e}; corner to corner "
              f"Dijkstra = A* = {d.cost:.3f} m ({d.nodes_expanded} / {a.nodes_expanded} nodes expanded), "  # type: ignore[union-attr]
              f"Lazy Theta* {th.cost:.3f} m ({th.nodes_expanded} expanded)")  # type: ignore[union-attr]
        base = min(times["scipy csgraph.dijkstra (full)"])
        print(f"{'':42s} {'best s':>8s} {'median s':>9s} {'scipy full / this':>18s}")
        for k, ts in times.items():
            best = min(ts)
            print(f"{k:42s} {best:8.3f} {statistics.median(ts):9.3f} {base / best:17.2f}x")
        if MCP_Geometric is not None:
            mbest = min(times["skimage MCP_Geometric (full)"])
            print(f"MCP_Geometric full / roughplan full: {mbest / min(times['roughplan cost_to_come (full)']):.2f}x")


if __name__ == "__main__":
    main()
