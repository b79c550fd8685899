"""The typed, immutable results of ``evaluate`` and ``summarize``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import roughplan as rp


@pytest.fixture(scope="module")
def hills():
    return rp.Terrain.synthetic("hills", size=(12.0, 9.0), resolution=0.3, seed=5)


def path_on(t):
    x0, x1, y0, y1 = t.bounds
    return np.array([[x0 + 1.0, y0 + 1.0], [0.0, 0.3], [x1 - 1.0, y1 - 1.2]])


def test_two_combined_metrics_keep_both_costs_in_order(hills):
    path = path_on(hills)
    w1, w2 = (0.8, 0.1, 0.1), (0.1, 0.1, 0.8)
    c1 = rp.Combined(weights=w1).for_terrain(hills)
    c2 = rp.Combined(weights=w2).for_terrain(hills)
    e = rp.evaluate(path, hills, step=0.1, metrics=[c1, c2, rp.Distance()])
    assert [d for d, _ in e.costs] == [repr(c1), repr(c2), "Distance()"]
    assert repr(c1) != repr(c2)
    # Each cost is the one of its own metric, evaluated alone (an independent call).
    for i, m in enumerate((c1, c2)):
        alone = rp.evaluate(path, hills, step=0.1, metrics=[m])
        assert e.cost(i) == alone.cost(0)
    assert e.cost(0) != e.cost(1)
    # The combined cost is the weighted sum of the parts over their scales.
    parts = rp.evaluate(path, hills, step=0.1, metrics=[rp.Distance(), rp.HeightVariation(), rp.Slope()])
    for c, w in ((c1, w1), (c2, w2)):
        expected = sum(wi * p / s for wi, (_, p), s in zip(w, parts.costs, c.scales))
        got = rp.evaluate(path, hills, step=0.1, metrics=[c]).cost(0)
        assert got == pytest.approx(expected, rel=1e-9)
    assert e.cost(2) == pytest.approx(e.distance, rel=1e-12)
    with pytest.raises(IndexError, match="3 metric"):
        e.cost(3)


def test_metric_given_by_name_is_described_by_its_name(hills):
    e = rp.evaluate(path_on(hills), hills, metrics=["slope", rp.Slope()])
    assert [d for d, _ in e.costs] == ["slope", "Slope(rule='analytic')"]
    assert e.cost(0) == e.cost(1)


def test_evaluation_attributes_are_the_evaluators_columns(hills):
    path = path_on(hills)
    e = rp.evaluate(path, hills, step=0.1)
    assert isinstance(e, rp.Evaluation)
    assert e.step == 0.1 and e.costs == []
    own = rp.evaluate(path, hills)
    assert own.step is None and own.samples == 3
    # Planar length of the polyline, independently.
    assert e.planar_length == pytest.approx(float(np.sum(np.hypot(*np.diff(path, axis=0).T))), rel=1e-12)
    assert e.distance >= e.planar_length
    assert e.samples > own.samples
    assert 0 <= e.max_slope_deg < 90 and e.inclination_deg > 0 and e.energy_j > 0
    assert e == rp.evaluate(path, hills, step=0.1)
    assert "Evaluation(distance=" in repr(e)


def test_results_are_frozen(hills):
    e = rp.evaluate(path_on(hills), hills, step=0.1)
    with pytest.raises(AttributeError):
        e.distance = 1.0  # type: ignore[misc]
    runs = rp.rrt_star_batch(hills, (-4.0, -3.0), (4.0, 3.0), seeds=[0, 1, 2], iterations=400)
    s = rp.summarize(runs)
    with pytest.raises(AttributeError):
        s.runs = 0  # type: ignore[misc]


def test_summary_matches_numpy_quartiles(hills):
    runs = rp.rrt_star_batch(hills, (-4.0, -3.0), (4.0, 3.0), seeds=range(7), iterations=600)
    s = rp.summarize(runs)
    assert isinstance(s, rp.BatchSummary)
    found = [r.cost for r in runs if r.found]
    assert s.runs == 7 and s.found == len(found)
    assert s.cost is not None and s.seconds is not None
    q = np.percentile(found, [0, 25, 50, 75, 100])
    np.testing.assert_allclose([s.cost.min, s.cost.q1, s.cost.median, s.cost.q3, s.cost.max], q, rtol=1e-12)
    t = np.percentile([r.seconds for r in runs], [0, 25, 50, 75, 100])
    np.testing.assert_allclose([s.seconds.min, s.seconds.median, s.seconds.max], t[[0, 2, 4]], rtol=1e-12)


def test_summary_of_nothing_found_has_no_cost_quartiles():
    t = rp.Terrain.from_heights(np.array([[0.0, 0.0, np.nan, 0.0, 0.0]] * 5), 1.0)
    runs = rp.rrt_star_batch(t, (0.5, 2.0), (3.5, 2.0), seeds=[0, 1], iterations=200)
    s = rp.summarize(runs)
    assert s.runs == 2 and s.found == 0 and s.cost is None
    assert s.seconds is not None and math.isfinite(s.seconds.max)
    assert rp.summarize([]).seconds is None
