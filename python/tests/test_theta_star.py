"""Lazy Theta* and path shortcutting from Python: against the straight line, the grid planners
and the evaluator, under limits."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import roughplan as rp


def flat(n=41, res=0.25):
    return rp.Terrain.from_heights(np.full((n, n), 1.5), res)


def segments(path):
    return list(zip(path[:-1, :2], path[1:, :2]))


@pytest.mark.parametrize("start,goal", [((0.1, 0.2), (9.7, 3.3)), ((9.9, 9.9), (0.0, 4.2)), ((2.0, 8.5), (7.3, 0.4))])
def test_flat_ground_is_within_half_a_percent_of_the_straight_line(start, goal):
    t = flat()
    r = rp.theta_star(t, start, goal, metric=rp.Distance())
    line = math.dist(start, goal)
    assert r.found and r.planner == "thetastar"
    assert line * (1 - 1e-12) <= r.cost <= 1.005 * line
    a = rp.astar(t, start, goal, metric=rp.Distance())
    assert r.cost < a.cost
    np.testing.assert_allclose(r.path[0, :2], start)
    np.testing.assert_allclose(r.path[-1, :2], goal)
    np.testing.assert_allclose(r.path[:, 2], 1.5)


def hills():
    return rp.Terrain.synthetic("hills", size=(20.0, 15.0), resolution=0.25, seed=4)


@pytest.mark.parametrize("metric", [rp.Distance(), rp.HeightVariation(rule="subsampled"), rp.Slope(), rp.Energy(),
                                    "combined"])
def test_every_metric_cost_is_the_evaluators_and_limits_hold(metric):
    t = hills()
    if metric == "combined":
        metric = rp.Combined().for_terrain(t)
    limits = rp.Limits(max_slope=25.0, no_go=[[(-2.0, -3.5), (1.0, -3.5), (1.0, 1.5), (-2.0, 1.5)]])
    start, goal = (-8.0, -5.5), (8.0, 4.5)
    r = rp.theta_star(t, start, goal, metric=metric, limits=limits)
    assert r.found
    # Theta* costs a segment over pieces no longer than a grid diagonal: the evaluator's
    # pieces at that step
    own = rp.evaluate(r.path, t, step=math.sqrt(2.0) * t.resolution, metrics=[metric])
    assert r.cost == pytest.approx(own.cost(0), rel=1e-9)
    # on the vertices alone (the chords) the long segments would look cheaper or equal
    chords = rp.evaluate(r.path, t, step=None, metrics=[metric])
    assert chords.cost(0) != pytest.approx(own.cost(0), rel=1e-9)
    # every segment within the limits: no sample along it steeper than the limit, none in the zone
    fine = rp.evaluate(r.path, t, step=0.05)
    assert fine.max_slope_deg <= 25.0 + 0.5
    for a, b in segments(r.path):
        for s in np.linspace(0.0, 1.0, 200):
            x, y = a + s * (b - a)
            assert not (-2.0 <= x <= 1.0 and -3.5 <= y <= 1.5), (a, b)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_distance_never_longer_than_astar_on_random_terrains(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(6, 30))
    h = np.cumsum(rng.normal(0.0, 0.15, (n, n)), axis=0) + rng.normal(0.0, 0.05, (n, n))
    h[rng.random((n, n)) < 0.05] = np.nan
    t = rp.Terrain.from_heights(h, 0.5)
    known = np.argwhere(~np.isnan(h))
    i, j = rng.choice(len(known), 2)
    start = (known[i][1] * 0.5, known[i][0] * 0.5)
    goal = (known[j][1] * 0.5, known[j][0] * 0.5)
    try:
        a = rp.astar(t, start, goal, metric=rp.Distance())
    except ValueError:
        with pytest.raises(ValueError):
            rp.theta_star(t, start, goal, metric=rp.Distance())
        return
    r = rp.theta_star(t, start, goal, metric=rp.Distance())
    assert r.found == a.found
    if a.found:
        assert r.cost <= a.cost * (1 + 1e-12)


def test_shortcut_any_planners_path():
    t = hills()
    limits = rp.Limits(max_slope=30.0)
    start, goal = (-9.0, -6.5), (9.0, 6.5)
    d = rp.dijkstra(t, start, goal, metric=rp.Distance(), limits=limits)
    s = rp.shortcut(d, t, rp.Distance(), limits)
    assert s.planner == "shortcut" and s.found
    assert s.cost < d.cost and len(s.path) < len(d.path)
    np.testing.assert_array_equal(s.path[0], d.path[0])
    np.testing.assert_array_equal(s.path[-1], d.path[-1])
    assert s.cost == pytest.approx(rp.evaluate(s.path, t).distance, rel=1e-12)
    # an array works as well as a result, (N, 2) as well as (N, 3), and the answer is the same
    again = rp.shortcut(d.path[:, :2], t, rp.Distance(), limits)
    np.testing.assert_array_equal(again.path, s.path)
    r = rp.rrt_star(t, start, goal, metric=rp.Slope(), limits=limits, iterations=3000, seed=2)
    sr = rp.shortcut(r, t, metric=rp.Slope(), limits=limits)
    assert sr.cost <= r.cost * (1 + 1e-12)


def test_shortcut_bad_input_names_it():
    t = flat()
    zone = rp.Limits(no_go=[[(4.0, 0.0), (5.0, 0.0), (5.0, 10.0), (4.0, 10.0)]])
    with pytest.raises(ValueError, match="segment 0"):
        rp.shortcut(np.array([[1.0, 1.0], [9.0, 1.0]]), t, rp.Distance(), zone)
    with pytest.raises(ValueError, match="point 1"):
        rp.shortcut(np.array([[1.0, 1.0], [90.0, 1.0]]), t, rp.Distance())
    with pytest.raises(ValueError, match="path"):
        rp.shortcut(np.zeros((3, 4)), t, rp.Distance())
