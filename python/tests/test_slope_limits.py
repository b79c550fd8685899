"""Slope limits are a guarantee: ``Limits.check`` against dense sampling with ``Terrain.slope``,
the evaluator's exact maximum, and every planner's paths on the paper's field."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import roughplan as rp

PAPER_FIELD = Path(__file__).resolve().parents[3] / "shared" / "data" / "campinhoremaster3.pcd"


def dense_slopes(terrain, a, b, step):
    """The slope (degrees) every ``step`` metres along a -> b, both ends included."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return terrain.slope(a + t * (b - a))


def path_slopes(terrain, path, step):
    return np.concatenate([dense_slopes(terrain, p, q, step) for p, q in zip(path[:-1], path[1:])])


def rough_terrain(seed, interpolation):
    rng = np.random.default_rng(seed)
    h = 0.4 * rng.standard_normal((14, 17))
    return rp.Terrain.from_heights(h, 0.5, (1.0, -2.0), interpolation=interpolation)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    interpolation=st.sampled_from(["bicubic", "bilinear"]),
    ends=st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
    limit=st.floats(5.0, 60.0),
)
def test_check_agrees_with_dense_sampling(seed, interpolation, ends, limit):
    terrain = rough_terrain(seed, interpolation)
    x0, x1, y0, y1 = terrain.bounds
    a = (x0 + ends[0] * (x1 - x0), y0 + ends[1] * (y1 - y0))
    b = (x0 + ends[2] * (x1 - x0), y0 + ends[3] * (y1 - y0))
    length = np.hypot(b[0] - a[0], b[1] - a[1])
    sampled = dense_slopes(terrain, a, b, max(length, 1e-9) * 1e-4).max()
    v = rp.Limits(max_slope=limit).check(terrain, a, b)
    if v is None:
        assert sampled <= limit + 1e-9
    else:
        assert v["reason"] == "slope"
        assert v["slope_deg"] > limit
        assert terrain.slope(v["point"]) == v["slope_deg"]
        # The witness lies on the segment.
        p, d = np.subtract(v["point"], a), np.subtract(b, a)
        assert abs(p[0] * d[1] - p[1] * d[0]) <= 1e-9 * (1 + length) ** 2
    # The evaluator's maximum is the exact one: at least every sample, and it decides the check.
    m = rp.evaluate(np.array([a, b]), terrain).max_slope_deg
    assert m >= sampled - 1e-9
    assert (m <= limit) == (v is None) or abs(m - limit) < 1e-8


def test_check_reports_no_height_and_no_go():
    terrain = rough_terrain(3, "bicubic")
    x0, x1, y0, y1 = terrain.bounds
    inside = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
    v = rp.Limits(max_slope=80).check(terrain, inside, (x1 + 5.0, y0))
    assert v["reason"] == "no_height" and v["slope_deg"] is None
    zone = [(inside[0] + 0.5, y0 - 1), (inside[0] + 1.0, y0 - 1), (inside[0] + 1.0, y1 + 1)]
    v = rp.Limits(no_go=[zone]).check(terrain, inside, (x1 - 0.1, inside[1]))
    assert v == {"reason": "no_go", "point": None, "slope_deg": None, "zone": 0,
                 # the robot's fields, None without a robot
                 "limit": None, "value": None, "bound": None, "excess": None, "yaw_deg": None}
    assert rp.Limits().check(terrain, inside, inside) is None
    with pytest.raises(ValueError, match="a must be finite"):
        rp.Limits().check(terrain, (np.nan, 0.0), inside)


def test_a_steep_spot_between_half_resolution_samples_is_caught():
    # One raised node on flat ground: the steepest point of a line past it lies between samples
    # half a resolution apart.
    h = np.zeros((9, 9))
    h[4, 4] = 0.6
    terrain = rp.Terrain.from_heights(h, 1.0, (0.0, 0.0))
    a, b = (1.0, 3.7), (7.0, 3.7)
    coarse = dense_slopes(terrain, a, b, 0.5).max()
    fine = dense_slopes(terrain, a, b, 1e-4).max()
    assert fine > coarse + 0.2  # sampling every half resolution misses the steepest point
    limit = 0.5 * (coarse + fine)
    v = rp.Limits(max_slope=limit).check(terrain, a, b)
    assert v is not None and v["slope_deg"] > limit
    assert rp.evaluate(np.array([a, b]), terrain).max_slope_deg == pytest.approx(fine, abs=1e-6)


@pytest.mark.skipif(not PAPER_FIELD.is_file(), reason=f"the paper's field is not at {PAPER_FIELD} (../shared/data)")
@pytest.mark.parametrize("limit", [30.0, 35.0])
def test_every_planner_stays_within_the_limit_on_the_paper_field(limit):
    terrain = rp.Terrain.from_file(str(PAPER_FIELD), **rp.PAPER)
    limits = rp.Limits(max_slope=limit)
    paths = {
        "dijkstra": rp.dijkstra(terrain, rp.PAPER_START, rp.PAPER_GOAL, limits=limits),
        "astar": rp.astar(terrain, rp.PAPER_START, rp.PAPER_GOAL, limits=limits),
    }
    for seed in (1, 2, 3):
        paths[f"rrt_star seed {seed}"] = rp.rrt_star(
            terrain, rp.PAPER_START, rp.PAPER_GOAL, limits=limits, iterations=10_000, seed=seed
        )
    for name, result in paths.items():
        assert result.found, name
        xy = result.path[:, :2]
        sampled = path_slopes(terrain, xy, 0.005).max()
        assert sampled <= limit + 1e-9, (name, sampled)
        exact = rp.evaluate(xy, terrain, step=0.1).max_slope_deg
        assert sampled - 1e-9 <= exact <= limit + 1e-9, (name, sampled, exact)
        for p, q in zip(xy[:-1], xy[1:]):
            assert limits.check(terrain, p, q) is None, name
