"""Every public function, fed hostile input, raises a clear ValueError/TypeError/OSError and
never lets a Rust panic (pyo3's PanicException, a BaseException) reach Python."""

import itertools
import math
import threading

import numpy as np
import pytest

import roughplan as rp

NAN, INF = float("nan"), float("inf")

HOSTILE_ARRAYS = [
    None,
    "text",
    3,
    [],
    [[]],
    np.zeros((0, 2)),
    np.zeros((0, 3)),
    np.zeros((5,)),
    np.zeros((2, 2, 2)),
    np.array([[NAN, NAN]]),
    np.array([[INF, 0.0]]),
    np.array([[1e308, -1e308]]),
    np.array([["a", "b"]]),
    np.array([[1 + 2j, 3j]]),
    object(),
]
HOSTILE_POINTS = [None, "1,2", (NAN, 0.0), (INF, 0.0), (1e300, 1e300), (0.0,), (0.0, 0.0, 0.0, 0.0), [[0.0, 0.0], [1.0, 1.0]]]
HOSTILE_NUMBERS = [0, -1, NAN, INF, -INF, 1e-300, 1e300]

ALLOWED = (ValueError, TypeError, OSError, OverflowError)


def call(fn, *args, **kwargs):
    """Calls fn; returns the result or the exception, failing on anything but a clear error."""
    try:
        return fn(*args, **kwargs)
    except ALLOWED as e:
        assert str(e), f"{fn} raised {type(e).__name__} without a message"
        return e
    except BaseException as e:  # a PanicException lands here
        pytest.fail(f"{fn.__name__}{args!r:.200} raised {type(e).__module__}.{type(e).__name__}: {e}")


@pytest.fixture(scope="module")
def terrain():
    h = np.zeros((20, 20))
    h[8:12, 8:12] = np.nan
    return rp.Terrain.from_heights(h, 0.5)


def test_constructors_survive_hostile_input():
    for a in HOSTILE_ARRAYS:
        call(rp.Terrain.from_heights, a, 0.5)
        call(rp.Terrain.from_points, a)
    for r in HOSTILE_NUMBERS:
        call(rp.Terrain.from_heights, np.zeros((4, 4)), r)
        call(rp.Terrain.from_points, np.random.default_rng(0).random((50, 3)), resolution=r)
        call(rp.Terrain.synthetic, "hills", size=(r, 10.0), resolution=0.5)
        call(rp.Terrain.synthetic, "hills", size=(10.0, 10.0), resolution=r)
        call(rp.Terrain.synthetic, f"incline:{r}", size=(10.0, 10.0), resolution=0.5)
    for kind in ["", "incline:", "incline:abc", "incline:95", "hills:3", "🏔"]:
        call(rp.Terrain.synthetic, kind, size=(5.0, 5.0), resolution=0.5)
    for path in ["", "/", "no/such/file.pcd", "README.md", "pyproject.toml"]:
        assert isinstance(call(rp.Terrain.from_file, path), ALLOWED)
    for opt in [dict(fill="bogus"), dict(smoothing="gaussian:-1"), dict(smoothing="butterworth:0:0.8"),
                dict(smoothing="butterworth:3:1.5"), dict(decimate=0), dict(aggregation="mode"), dict(aggregation="percentile:200"),
                dict(interpolation="nearest"), dict(fill="idw:-2"), dict(max_cells=0)]:
        assert isinstance(call(rp.Terrain.from_points, np.random.default_rng(0).random((50, 3)) * 5, **opt), ALLOWED)


def test_queries_survive_hostile_input(terrain):
    for a, strict in itertools.product(HOSTILE_ARRAYS + HOSTILE_POINTS, (True, False)):
        for q in (terrain.height, terrain.gradient, terrain.normal, terrain.slope):
            call(q, a, strict=strict)
        call(terrain.three_point_slope, a)
    for d in HOSTILE_NUMBERS:
        call(terrain.three_point_slope, [[1.0, 1.0]], delta=d)


def test_metrics_and_limits_reject_bad_parameters():
    for w in [(0.5, 0.5, 0.0), (1.0, 1.0, 1.0), (-0.2, 0.6, 0.6), (NAN, 0.5, 0.5), (0.3, 0.3, 0.3)]:
        e = call(rp.Combined, weights=w)
        assert isinstance(e, ValueError) and "weights" in str(e)
    for s in [(0.0, 1.0, 1.0), (NAN, 1.0, 1.0), (-1.0, 1.0, 1.0)]:
        assert isinstance(call(rp.Combined, scales=s), ValueError)
    for m in HOSTILE_NUMBERS[:6]:
        call(rp.Energy, mass=m)
        call(rp.Energy, rolling_resistance=m if m != 0 else -1)
    for s in [-1.0, NAN, 0.0, -INF]:
        call(rp.HeightVariation, "subsampled", s)
        call(rp.Slope, "three_point", s)
    call(rp.HeightVariation, "simpson")
    for poly in [[[0, 0], [1, 1]], [[0, 0], [1, NAN], [1, 0]], "square", [[0, 0, 0]]]:
        assert isinstance(call(rp.Limits, no_go=[poly]), ALLOWED)
    for s in [-1.0, NAN, 100.0]:
        call(rp.Limits, max_slope=s)


def test_planners_survive_hostile_queries(terrain):
    planners = [rp.dijkstra, rp.astar, lambda *a, **k: rp.rrt_star(*a, iterations=50, **k)]
    good = (1.0, 1.0)
    for plan, p in itertools.product(planners, HOSTILE_POINTS + [(-5.0, 1.0), (5.0, 5.0)]):
        call(plan, terrain, p, good)
        call(plan, terrain, good, p)
    for plan, m in itertools.product(planners, ["speed", 3, object(), None]):
        call(plan, terrain, good, (8.0, 8.0), metric=m)
    bad_rrt = [dict(iterations=0), dict(time_budget=-1.0), dict(steer_length=0.0), dict(steer_length=NAN),
               dict(goal_radius=-1.0), dict(goal_bias=1.0), dict(goal_bias=-0.1), dict(gamma=-1.0),
               dict(radius=0.0), dict(iterations=-1)]
    for kw in bad_rrt:
        e = call(rp.rrt_star, terrain, good, (8.0, 8.0), **kw)
        assert isinstance(e, ALLOWED), kw
        e = call(rp.rrt_star_batch, terrain, good, (8.0, 8.0), seeds=[0, 1], **kw)
        assert isinstance(e, ALLOWED), kw
    assert isinstance(call(rp.rrt_star_batch, terrain, good, (8.0, 8.0), seeds=[0], threads=0), ValueError)
    call(rp.rrt_star_batch, terrain, good, (8.0, 8.0), seeds=[-1])
    call(rp.cost_to_come, terrain, (NAN, 0.0))
    for path in HOSTILE_ARRAYS + [np.array([[1.0, 1.0], [4.5, 4.5]]), np.array([[1.0, 1.0]])]:
        call(rp.evaluate, path, terrain)
    for s in HOSTILE_NUMBERS:
        call(rp.evaluate, np.array([[1.0, 1.0], [2.0, 2.0]]), terrain, step=s)


def test_endpoint_errors_name_the_point_and_the_reason(terrain):
    e = call(rp.dijkstra, terrain, (-5.0, 1.0), (1.0, 1.0))
    assert isinstance(e, ValueError) and "start" in str(e) and "-5" in str(e) and "outside" in str(e)
    e = call(rp.astar, terrain, (1.0, 1.0), (4.75, 4.75))
    assert isinstance(e, ValueError) and "goal" in str(e) and "unknown" in str(e)
    lim = rp.Limits(no_go=[[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]])
    e = call(rp.dijkstra, terrain, (1.0, 1.0), (8.0, 8.0), limits=lim)
    assert isinstance(e, ValueError) and "no-go" in str(e)
    steep = rp.Terrain.synthetic("incline:40", size=(10.0, 10.0), resolution=0.5)
    e = call(rp.dijkstra, steep, (1.0, 1.0), (8.0, 8.0), limits=rp.Limits(max_slope=30.0))
    assert isinstance(e, ValueError) and "slope" in str(e)


def test_unreachable_goal_is_a_result_not_an_exception():
    h = np.zeros((20, 20))
    h[:, 9:11] = np.nan  # a wall of unknown cells splits the terrain
    t = rp.Terrain.from_heights(h, 0.5)
    for plan in (rp.dijkstra, rp.astar):
        r = plan(t, (1.0, 1.0), (8.0, 8.0))
        assert not r.found and not r and r.cost == INF and r.path.shape == (0, 3)
    q = rp.rrt_star(t, (1.0, 1.0), (8.0, 8.0), iterations=300)
    assert not q.found and q.path.shape == (0, 3)


def test_start_equal_to_goal_is_a_one_point_path(terrain):
    for plan in (rp.dijkstra, rp.astar):
        r = plan(terrain, (1.3, 2.1), (1.3, 2.1))
        assert r.found and r.cost == 0.0 and r.path.shape == (1, 3)


def test_input_arrays_are_copied_before_planning():
    """The heights are copied when the terrain is built: changing the caller's array, from
    any thread, while planning, cannot change the result."""
    h = np.random.default_rng(3).normal(scale=0.2, size=(200, 200))
    t = rp.Terrain.from_heights(h, 0.1)
    ref = rp.dijkstra(t, (0.5, 0.5), (19.0, 19.0)).cost
    stop = threading.Event()

    def scribble():
        while not stop.is_set():
            h[:] = np.random.default_rng().normal(size=h.shape)

    th = threading.Thread(target=scribble)
    th.start()
    try:
        costs = [rp.dijkstra(t, (0.5, 0.5), (19.0, 19.0)).cost for _ in range(5)]
    finally:
        stop.set()
        th.join()
    assert all(c == ref for c in costs)
    assert not math.isnan(ref)


def test_negative_or_too_large_integers_are_value_errors_naming_the_argument(terrain):
    """Counts and seeds are unsigned in Rust: a negative or oversized int is a ValueError that
    names the argument and the value, not a bare OverflowError."""
    good, goal = (1.0, 1.0), (8.0, 8.0)
    cloud = np.random.default_rng(0).random((50, 3)) * 5
    flat = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    path = [[1.0, 1.0], [3.0, 1.0]]
    cases = [
        (lambda: rp.rrt_star(terrain, good, goal, iterations=-1), "iterations = -1", ">= 0"),
        (lambda: rp.rrt_star(terrain, good, goal, iterations=50, seed=-3), "seed = -3", ">= 0"),
        (lambda: rp.rrt_star(terrain, good, goal, iterations=50, seed=2**64), f"seed = {2**64}", f"<= {2**64 - 1}"),
        (lambda: rp.rrt_star(terrain, good, goal, iterations=50, history_every=-2), "history_every = -2", ">= 0"),
        (lambda: rp.rrt_star_batch(terrain, good, goal, iterations=50, seeds=[0, -1]), "seeds[1] = -1", ">= 0"),
        (lambda: rp.rrt_star_batch(terrain, good, goal, iterations=50, threads=-1), "threads = -1", "from 1 to 256"),
        (lambda: rp.Terrain.synthetic("hills", size=(5.0, 5.0), resolution=0.5, seed=-1), "seed = -1", ">= 0"),
        (lambda: rp.Terrain.from_points(cloud, decimate=-1), "decimate = -1", ">= 0"),
        (lambda: rp.Terrain.from_points(cloud, max_cells=-5), "max_cells = -5", ">= 0"),
        (lambda: rp.simulate(flat, path, terrain_subdivision=-1), "terrain_subdivision = -1", ">= 0"),
        (lambda: rp.simulate_batch(flat, [path], threads=-2), "threads = -2", "from 1 to 256"),
    ]
    for fn, named, expected in cases:
        e = call(fn)
        assert isinstance(e, ValueError), (named, e)
        assert named in str(e) and expected in str(e), str(e)
    # The largest seed is accepted, and deterministic.
    a = rp.rrt_star(terrain, good, goal, iterations=200, seed=2**64 - 1)
    b = rp.rrt_star(terrain, good, goal, iterations=200, seed=2**64 - 1)
    assert a.seed == 2**64 - 1 and a.cost == b.cost and np.array_equal(a.path, b.path)
