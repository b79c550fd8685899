"""Property tests against independent oracles: scipy's Dijkstra on the same graph, and the
evaluator against the planners' own costs."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra as sp_dijkstra

import roughplan as rp

NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def oracle_graph(h: np.ndarray, res: float) -> csr_matrix:
    """The 8-connected graph of the known nodes, distance-metric weights, built the textbook way.

    An edge exists when both ends are known and the segment between them stays where the
    heightfield is defined: axis edges need a known cell on one side, diagonal edges need their
    own cell to be fully known (its four corners).
    """
    ny, nx = h.shape
    known = ~np.isnan(h)

    def cell_known(cx, cy):
        return 0 <= cx < nx - 1 and 0 <= cy < ny - 1 and known[cy:cy + 2, cx:cx + 2].all()

    rows, cols, w = [], [], []
    for iy in range(ny):
        for ix in range(nx):
            if not known[iy, ix]:
                continue
            for dy, dx in NEIGHBOURS:
                jy, jx = iy + dy, ix + dx
                if not (0 <= jy < ny and 0 <= jx < nx and known[jy, jx]):
                    continue
                if dx != 0 and dy != 0:
                    ok = cell_known(min(ix, jx), min(iy, jy))
                elif dx != 0:
                    ok = cell_known(min(ix, jx), iy) or cell_known(min(ix, jx), iy - 1)
                else:
                    ok = cell_known(ix, min(iy, jy)) or cell_known(ix - 1, min(iy, jy))
                if not ok:
                    continue
                d = np.sqrt((dx * res) ** 2 + (dy * res) ** 2 + (h[jy, jx] - h[iy, ix]) ** 2)
                rows.append(iy * nx + ix)
                cols.append(jy * nx + jx)
                w.append(d)
    n = nx * ny
    return csr_matrix((w, (rows, cols)), shape=(n, n))


grids = st.tuples(
    st.integers(3, 12),  # nx
    st.integers(3, 12),  # ny
    st.integers(0, 2**31 - 1),  # seed
    st.floats(0.0, 0.35),  # fraction of unknown nodes
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grids)
def test_cost_to_come_equals_scipy_on_random_grids_with_holes(g):
    nx, ny, seed, holes = g
    rng = np.random.default_rng(seed)
    res = 0.5
    h = rng.normal(scale=0.4, size=(ny, nx))
    h[rng.random((ny, nx)) < holes] = np.nan
    h[0, 0] = 0.0  # the start is known
    if np.isnan(h).all():
        return
    # The start must lie in a known cell for the planners to accept it.
    h[0:2, 0:2] = np.where(np.isnan(h[0:2, 0:2]), 0.1, h[0:2, 0:2])
    t = rp.Terrain.from_heights(h, res, (0.0, 0.0), interpolation="bilinear")
    ours = rp.cost_to_come(t, (0.0, 0.0), metric=rp.Distance()).ravel()
    ref = sp_dijkstra(oracle_graph(h, res), directed=True, indices=0)
    both = np.isfinite(ref)
    np.testing.assert_array_equal(np.isfinite(ours), both)
    np.testing.assert_allclose(ours[both], ref[both], rtol=1e-12, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(grids)
def test_dijkstra_and_astar_agree_with_scipy_for_node_queries(g):
    nx, ny, seed, holes = g
    rng = np.random.default_rng(seed)
    res = 0.3
    h = rng.normal(scale=0.3, size=(ny, nx))
    h[rng.random((ny, nx)) < holes] = np.nan
    h[0:2, 0:2] = np.where(np.isnan(h[0:2, 0:2]), 0.0, h[0:2, 0:2])
    h[-2:, -2:] = np.where(np.isnan(h[-2:, -2:]), 0.0, h[-2:, -2:])
    t = rp.Terrain.from_heights(h, res, (0.0, 0.0))
    start, goal = (0.0, 0.0), ((nx - 1) * res, (ny - 1) * res)
    ref = sp_dijkstra(oracle_graph(h, res), directed=True, indices=0)[-1]
    d = rp.dijkstra(t, start, goal)
    a = rp.astar(t, start, goal)
    assert d.found == np.isfinite(ref) == a.found
    if d.found:
        assert d.cost == pytest.approx(ref, rel=1e-12)
        assert a.cost == pytest.approx(ref, rel=1e-12)
        assert a.nodes_expanded <= d.nodes_expanded
        np.testing.assert_allclose(d.path[0, :2], start)
        np.testing.assert_allclose(d.path[-1, :2], goal)
    else:
        assert d.path.shape == (0, 3) and d.cost == float("inf")


METRICS = [rp.Distance(), rp.HeightVariation(), rp.Slope(), rp.Combined(), rp.Energy()]


@pytest.mark.parametrize("metric", METRICS, ids=lambda m: repr(m))
def test_planner_costs_equal_the_evaluator_with_the_planners_sampling(metric):
    t = rp.Terrain.synthetic("hills", size=(12.0, 9.0), resolution=0.3, seed=5)
    (x0, x1, y0, y1) = t.bounds
    start, goal = (x0 + 0.77, y0 + 1.13), (x1 - 1.21, y1 - 0.52)
    m = metric.for_terrain(t) if isinstance(metric, rp.Combined) else metric
    for plan in (rp.dijkstra, rp.astar):
        r = plan(t, start, goal, metric=m)
        e = rp.evaluate(r.path, t, metrics=[m])
        assert r.found
        assert e.costs == [(repr(m), e.cost(0))]
        assert e.cost(0) == pytest.approx(r.cost, rel=1e-9)
    q = rp.rrt_star(t, start, goal, metric=m, iterations=1500, seed=2)
    assert q.found
    assert rp.evaluate(q.path, t, metrics=[m]).cost(0) == pytest.approx(q.cost, rel=1e-9)


def test_rrt_star_cost_is_non_increasing_and_batch_is_thread_independent():
    t = rp.Terrain.synthetic("hills", size=(12.0, 9.0), resolution=0.3, seed=5)
    (x0, x1, y0, y1) = t.bounds
    start, goal = (x0 + 1, y0 + 1), (x1 - 1, y1 - 1)
    r = rp.rrt_star(t, start, goal, iterations=3000, seed=4)
    h = r.cost_history
    assert len(h) == 3000
    assert np.all(np.diff(h[np.isfinite(h)]) <= 0)
    one = rp.rrt_star_batch(t, start, goal, seeds=[1, 2, 3, 4], threads=1, iterations=1000)
    two = rp.rrt_star_batch(t, start, goal, seeds=[1, 2, 3, 4], threads=2, iterations=1000)
    for a, b in zip(one, two):
        assert a.cost == b.cost
        np.testing.assert_array_equal(a.path, b.path)
    s = rp.summarize(one)
    assert s.runs == 4 and s.cost is not None and s.cost.min <= s.cost.median <= s.cost.max
