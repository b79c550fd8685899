"""Full single-source search on an 8-connected grid: roughplan vs scipy.sparse.csgraph.dijkstra.

Both solve the same problem: the grid graph of a synthetic terrain, every node linked to its 8
neighbours, each edge weighted by the distance metric (3D length between the two nodes). scipy's
time is its search alone (the CSR graph is built before the clock starts); roughplan's is
`roughplan.cost_to_come`, which computes the edge costs on the fly. The cost fields are compared
too, so the timing is of two searches that agree.

    python3 benches/scipy_compare.py [--n 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra as sp_dijkstra

import roughplan


def grid_graph(heights: np.ndarray, res: float) -> sp.csr_matrix:
    """CSR adjacency of the 8-connected grid with 3D-length weights (both directions)."""
    ny, nx = heights.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for dy, dx in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        ys = slice(0, ny - dy)
        xs = slice(max(0, -dx), nx - max(0, dx))
        xs2 = slice(max(0, dx), nx - max(0, -dx) if dx < 0 else nx)
        a = idx[ys, xs]
        b = idx[dy:, xs2]
        ha = heights[ys, xs]
        hb = heights[dy:, xs2]
        d = np.sqrt((dx * res) ** 2 + (dy * res) ** 2 + (hb - ha) ** 2)
        rows += [a.ravel(), b.ravel()]
        cols += [b.ravel(), a.ravel()]
        w += [d.ravel(), d.ravel()]
    n = nx * ny
    return sp.csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="grid side in nodes (default 1000)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = args.n
    res = 0.05
    terrain = roughplan.Terrain.synthetic("hills", size=((n - 1) * res, (n - 1) * res), resolution=res, seed=1)
    assert terrain.shape == (n, n), terrain.shape
    heights = terrain.heights
    ox, oy = terrain.origin
    graph = grid_graph(heights, res)
    print(f"grid {n} x {n} = {n * n} nodes, {graph.nnz} directed edges; numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"machine: {platform.machine()} {platform.system()}, {os.cpu_count()} cores, Python {platform.python_version()}")

    t_scipy, t_ours = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ref = sp_dijkstra(graph, directed=True, indices=0)
        t_scipy.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ours = roughplan.cost_to_come(terrain, (ox, oy), metric=roughplan.Distance())
        t_ours.append(time.perf_counter() - t0)
    diff = np.max(np.abs(ours.ravel() - ref) / np.maximum(ref, 1.0))
    print(f"max relative difference of the cost fields: {diff:.2e}")
    assert diff < 1e-9, "the two searches disagree"
    s, o = min(t_scipy), min(t_ours)
    print(f"scipy.sparse.csgraph.dijkstra (search only): best {s:.3f} s of {args.repeats}")
    print(f"roughplan.cost_to_come (edge costs on the fly): best {o:.3f} s of {args.repeats}")
    print(f"speed-up: {s / o:.2f}x  ({n * n / o / 1e6:.2f} M nodes/s for roughplan)")


if __name__ == "__main__":
    main()
