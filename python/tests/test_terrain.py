"""The Terrain class from Python: construction, queries, errors."""

import math
import os

import numpy as np
import pytest

import roughplan
from roughplan import Terrain


def incline(deg=20.0, n=41, res=0.25):
    x = np.arange(n) * res
    heights = np.tile(math.tan(math.radians(deg)) * x, (n, 1))
    return Terrain.from_heights(heights, res, (0.0, 0.0))


def test_from_heights_layout_and_properties():
    h = np.arange(12, dtype=float).reshape(3, 4)  # 3 rows (y) x 4 columns (x)
    t = Terrain.from_heights(h, 0.5, (10.0, -2.0))
    assert t.shape == (3, 4)
    assert t.bounds == (10.0, 11.5, -2.0, -1.0)
    assert t.resolution == 0.5
    np.testing.assert_array_equal(t.heights, h)
    # heights[iy, ix] is the height at (origin.x + ix r, origin.y + iy r)
    assert t.height([10.5, -1.5]) == pytest.approx(h[1, 1])
    assert t.height([11.5, -1.0]) == pytest.approx(h[2, 3])


def test_heights_is_a_copy():
    t = incline()
    a = t.heights
    a[:] = 99.0
    assert t.heights.max() < 99.0


@pytest.mark.parametrize("interp", ["bilinear", "bicubic"])
def test_incline_slope_and_vectorised_queries(interp):
    deg = 20.0
    n = 41
    res = 0.25
    x = np.arange(n) * res
    t = Terrain.from_heights(np.tile(math.tan(math.radians(deg)) * x, (n, 1)), res, interpolation=interp)
    rng = np.random.default_rng(1)
    xy = rng.uniform(0.0, 10.0, size=(500, 2))
    np.testing.assert_allclose(t.height(xy), math.tan(math.radians(deg)) * xy[:, 0], atol=1e-10)
    np.testing.assert_allclose(t.slope(xy), deg, atol=1e-9)
    g = t.gradient(xy)
    assert g.shape == (500, 2)
    np.testing.assert_allclose(g[:, 0], math.tan(math.radians(deg)), atol=1e-10)
    n3 = t.normal(xy)
    np.testing.assert_allclose(np.linalg.norm(n3, axis=1), 1.0)
    np.testing.assert_allclose(t.three_point_slope(xy[:20]), deg, atol=1e-6)


def test_outside_queries_raise_or_give_nan():
    t = incline()
    with pytest.raises(ValueError, match=r"xy\[1\].*outside the terrain bounds"):
        t.height([[1.0, 1.0], [-5.0, 1.0]])
    out = t.height([[1.0, 1.0], [-5.0, 1.0]], strict=False)
    assert np.isfinite(out[0]) and np.isnan(out[1])


def test_unknown_cells_have_no_height():
    h = np.ones((5, 5))
    h[2, 2] = np.nan
    t = Terrain.from_heights(h, 1.0)
    assert np.isnan(t.heights[2, 2])
    with pytest.raises(ValueError, match="unknown height"):
        t.height([2.5, 2.5])
    assert t.known_fraction == pytest.approx(24 / 25)


def test_fortran_and_strided_arrays_give_the_same_answer():
    rng = np.random.default_rng(0)
    h = rng.normal(size=(30, 40))
    c = Terrain.from_heights(h, 0.1)
    f = Terrain.from_heights(np.asfortranarray(h), 0.1)
    big = np.zeros((60, 40))
    big[::2] = h
    s = Terrain.from_heights(big[::2], 0.1)
    np.testing.assert_array_equal(c.heights, f.heights)
    np.testing.assert_array_equal(c.heights, s.heights)
    xy = rng.uniform(0.0, [3.8, 2.8], size=(100, 2))
    np.testing.assert_array_equal(c.height(xy), c.height(np.asfortranarray(xy)))
    xy32 = xy.astype(np.float32)
    np.testing.assert_array_equal(c.height(xy32), c.height(xy32.astype(np.float64)))


def test_integer_and_list_inputs_are_converted():
    t = Terrain.from_heights([[0, 1], [2, 3]], 1)
    assert t.height([1, 1]) == pytest.approx(3.0)


@pytest.mark.parametrize(
    "args, match",
    [
        ((np.zeros((4, 4)), 0.0), "resolution"),
        ((np.zeros((4, 4)), -1.0), "resolution"),
        ((np.zeros((4, 4)), float("nan")), "resolution"),
        ((np.zeros((1, 4)), 1.0), "at least 2 x 2"),
        ((np.full((3, 3), np.nan), 1.0), "unknown"),
        ((np.array([[0.0, np.inf], [0.0, 0.0]]), 1.0), "finite"),
    ],
)
def test_from_heights_rejects_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        Terrain.from_heights(*args)


def test_from_points_bins_with_max_and_counts_dropped():
    pts = np.array([[0, 0, 1], [0, 0, 3], [1, 1, 2], [0.5, 0.5, np.nan], [1, 0, 0], [0, 1, 0]], dtype=float)
    t = Terrain.from_points(pts, resolution=1.0)
    assert t.dropped_points == 1
    np.testing.assert_array_equal(t.heights, [[3.0, 0.0], [0.0, 2.0]])
    t = Terrain.from_points(pts, resolution=1.0, aggregation="mean")
    assert t.heights[0, 0] == 2.0
    assert Terrain.from_points(pts, resolution=1.0, aggregation="median").heights[0, 0] == 2.0
    with pytest.raises(ValueError, match="aggregation"):
        Terrain.from_points(pts, resolution=1.0, aggregation="mode")
    with pytest.raises(ValueError, match="shape"):
        Terrain.from_points(np.zeros((5, 2)), resolution=1.0)
    with pytest.raises(ValueError, match="empty"):
        Terrain.from_points(np.zeros((0, 3)), resolution=1.0)
    with pytest.raises(ValueError, match="exceeds the limit"):
        Terrain.from_points(np.array([[0, 0, 0], [1e6, 1e6, 0]], dtype=float), resolution=0.01)


@pytest.mark.parametrize("kind", ["flat", "incline:15", "hills", "ridges", "motocross"])
def test_synthetic_terrains_are_deterministic(kind):
    a = Terrain.synthetic(kind, size=(20.0, 10.0), resolution=0.2, seed=3)
    b = Terrain.synthetic(kind, size=(20.0, 10.0), resolution=0.2, seed=3)
    assert a.shape == (51, 101)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert np.isfinite(a.heights).all()


def test_synthetic_rejects_unknown_kind():
    with pytest.raises(ValueError, match="kind"):
        Terrain.synthetic("volcano")


def test_version():
    assert roughplan.__version__


def test_complex_arrays_are_rejected_not_truncated():
    with pytest.raises(ValueError, match="complex"):
        Terrain.from_heights(np.zeros((3, 3), dtype=complex), 1.0)
    with pytest.raises(ValueError, match="complex"):
        incline().height(np.ones((2, 2), dtype=complex))
    with pytest.raises(ValueError, match="complex"):
        Terrain.from_points(np.ones((4, 3), dtype=np.complex64))


def test_memory_counts_heights_once_derivatives_and_bits():
    ny, nx = 70, 90
    h = np.fromfunction(lambda i, j: np.sin(0.2 * j) + 0.01 * i * i, (ny, nx))
    t = Terrain.from_heights(h, resolution=0.5, interpolation="bicubic")
    m = t.memory
    assert set(m) == {
        "heights",
        "derivatives",
        "known_cells",
        "slope_bounds",
        "height_bounds",
        "total",
    }
    cells = (nx - 1) * (ny - 1)
    assert m["heights"] == 8 * nx * ny
    assert m["derivatives"] == 24 * nx * ny
    assert m["known_cells"] == 8 * math.ceil(cells / 64)
    assert m["slope_bounds"] == 0
    assert m["height_bounds"] == 0
    assert m["total"] == m["heights"] + m["derivatives"] + m["known_cells"]
    # A slope-limited plan builds the per-cell bounds (an f32 each): 4 bytes a cell and flags.
    roughplan.astar(t, (1.0, 1.0), (40.0, 30.0), limits=roughplan.Limits(max_slope=85.0))
    after = t.memory
    assert 4 * cells <= after["slope_bounds"] < 5 * cells
    assert after["total"] == m["total"] + after["slope_bounds"]
    # Checking a drive with the robot's limits builds the per-cell height bounds where its
    # poses stand (a tile of cells at a time).
    roughplan.Limits(robot=roughplan.Robot()).check(t, (10.0, 2.0), (10.0, 4.0))
    robot = t.memory
    assert 0 < robot["height_bounds"] < 5 * cells
    assert robot["total"] == after["total"] + robot["height_bounds"]
    assert Terrain.from_heights(h, resolution=0.5, interpolation="bilinear").memory["derivatives"] == 0
