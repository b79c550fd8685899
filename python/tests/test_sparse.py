"""Sparse, noisy and offset clouds: the automatic resolution, the bounded fill, outlier removal
and robust aggregation (roughplan.CLEAN), and heights far from 0."""

from __future__ import annotations

import numpy as np
import pytest

import roughplan as rp

SIDE = 60.0
CORNER = 40.0  # x > 40 and y > 40 was never scanned


def surface(x, y):
    return 0.6 * np.sin(x / 7.0) + 0.4 * np.cos(y / 5.0) + 0.02 * x


def sparse_cloud(density=25.0, seed=0, corner=True):
    """A LeGO-LOAM-like map: ~density points/m^2 at random over 60 x 60 m, 1 cm of noise, the
    corner x > 40, y > 40 missing."""
    rng = np.random.default_rng(seed)
    n = int(density * SIDE * SIDE)
    xy = rng.uniform(0.0, SIDE, size=(n, 2))
    if corner:
        xy = xy[(xy[:, 0] <= CORNER) | (xy[:, 1] <= CORNER)]
    z = surface(xy[:, 0], xy[:, 1]) + rng.normal(0.0, 0.01, len(xy))
    return np.column_stack([xy, z])


@pytest.fixture(scope="module")
def sparse_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sparse") / "lego.xyz"
    np.savetxt(path, sparse_cloud(), fmt="%.4f")
    return str(path)


def node_xy(t):
    x, y = t.node_grid()
    return x, y


def test_auto_resolution_and_the_bounded_fill_make_a_sparse_cloud_plannable(sparse_file):
    t = rp.Terrain.from_file(sparse_file, resolution="auto", fill="bounded")
    assert t.point_density == pytest.approx(25.0, rel=0.05)
    assert t.resolution == pytest.approx(0.35)  # sqrt(ln 20 / 25) = 0.346, rounded up
    assert t.binning_resolution == t.resolution
    known = np.isfinite(t.heights)
    x, y = node_xy(t)
    scanned = (x <= CORNER) | (y <= CORNER)
    assert known[scanned].mean() >= 0.90, known[scanned].mean()
    # Nothing invented in the corner beyond the fill radius (1 m; a point is snapped to its
    # node, up to half a step away, and the corner's nodes start half a step inside it).
    far = (x > CORNER + 1.0 + t.resolution) & (y > CORNER + 1.0 + t.resolution)
    assert far.sum() > 1000
    assert not known[far].any()
    # A 40 m plan across the scanned part.
    r = rp.dijkstra(t, (8.0, 20.0), (48.0, 20.0), metric=rp.Distance())
    assert r.found and r.cost >= 40.0
    # Without the fill a few percent of nodes stay empty; with the paper's preprocessing the
    # 0.1 m grid is mostly empty and its holes reach the border, so the harmonic fill leaves them.
    raw = rp.Terrain.from_file(sparse_file, resolution="auto")
    assert 0.90 < np.isfinite(raw.heights)[scanned].mean() < known[scanned].mean()
    paper = rp.Terrain.from_file(sparse_file, **rp.PAPER)
    assert paper.known_fraction < 0.5


def test_clean_preset_on_the_sparse_cloud(sparse_file):
    t = rp.Terrain.from_file(sparse_file, **rp.CLEAN)
    x, y = node_xy(t)
    known = np.isfinite(t.heights)
    scanned = (x <= CORNER) | (y <= CORNER)
    assert known[scanned].mean() >= 0.90
    assert not known[(x > CORNER + 1.0 + t.resolution) & (y > CORNER + 1.0 + t.resolution)].any()
    # The heights follow the surface (the median of noisy points, smoothed).
    err = np.abs(t.heights - surface(x, y))[known]
    assert np.percentile(err, 99) < 0.05
    assert rp.dijkstra(t, (8.0, 20.0), (48.0, 20.0), metric=rp.Slope()).found


def test_a_single_wild_point_does_not_ring_through_the_smoothing_under_clean():
    pts = sparse_cloud(seed=1, corner=False)
    lo, hi = pts[:, 2].min(), pts[:, 2].max()
    spiked = np.vstack([pts, [[30.0, 30.0, 1e8]]])
    t = rp.Terrain.from_points(spiked, **rp.CLEAN)
    assert t.outliers_removed >= 1
    h_lo, h_hi = t.height_range
    assert lo - 0.05 < h_lo and h_hi < hi + 0.05, (h_lo, h_hi)
    # The same cloud under the paper's preprocessing spreads the spike far and wide.
    paper = rp.Terrain.from_points(spiked, **rp.PAPER)
    assert paper.height_range[1] > 1e6
    # Median per node alone (no outlier removal) still keeps it out wherever its node has
    # 3 or more points; outlier removal alone removes it.
    sor_only = rp.Terrain.from_points(spiked, **{**rp.CLEAN, "aggregation": "max"})
    assert sor_only.height_range[1] < hi + 0.05


def test_robust_aggregation_against_numpy():
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.integers(0, 4, 400).astype(float), rng.integers(0, 3, 400).astype(float),
                           rng.normal(0, 1, 400)])
    for agg, fn in (("median", np.median), ("percentile:90", lambda v: np.percentile(v, 90)),
                    ("percentile:12.5", lambda v: np.percentile(v, 12.5))):
        t = rp.Terrain.from_points(pts, resolution=1.0, aggregation=agg)
        for iy in range(3):
            for ix in range(4):
                sel = (pts[:, 0] == ix) & (pts[:, 1] == iy)
                assert t.heights[iy, ix] == pytest.approx(fn(pts[sel, 2]), abs=1e-12)
    with pytest.raises(ValueError, match="aggregation"):
        rp.Terrain.from_points(pts, aggregation="percentile:120")


@pytest.mark.parametrize("preset", ["PAPER", "CLEAN"])
def test_a_datum_of_1e8_changes_nothing_but_rounding(preset):
    pts = sparse_cloud(density=100.0 if preset == "PAPER" else 25.0, seed=2, corner=True)
    pts = pts[(pts[:, 0] < 30) & (pts[:, 1] < 30)]
    options = getattr(rp, preset)
    a = rp.Terrain.from_points(pts, **options)
    b = rp.Terrain.from_points(pts + [0.0, 0.0, 1e8], **options)
    assert a.shape == b.shape and a.resolution == b.resolution
    ha, hb = a.heights, b.heights
    assert (np.isnan(ha) == np.isnan(hb)).all()
    k = np.isfinite(ha)
    # The input itself is rounded to 1.5e-8 m at 1e8 m: agreement to a few of those units
    # (1e-14 of the datum; the bound was 1e-9 relative).
    assert np.abs((hb[k] - 1e8) - ha[k]).max() < 1e-6
    for metric in (rp.Distance(), rp.Slope(), rp.HeightVariation()):
        ra = rp.dijkstra(a, (3.0, 3.0), (27.0, 25.0), metric=metric)
        rb = rp.dijkstra(b, (3.0, 3.0), (27.0, 25.0), metric=metric)
        assert ra.found and rb.found
        assert rb.cost == pytest.approx(ra.cost, rel=1e-6)


def test_resolution_arguments_are_checked():
    pts = sparse_cloud(density=4.0, seed=3)
    for bad in ("fine", "0.2", True):
        with pytest.raises(ValueError, match="resolution"):
            rp.Terrain.from_points(pts, resolution=bad)
    with pytest.raises(ValueError, match="outliers"):
        rp.Terrain.from_points(pts, outliers="sor:0")
    with pytest.raises(ValueError, match="min_sectors"):
        rp.Terrain.from_points(pts, fill="bounded:1:9")
    with pytest.raises(ValueError, match="at least 9"):
        rp.Terrain.from_points(pts[:5], resolution="auto")
    t = rp.Terrain.from_points(pts, resolution=0.5)
    assert t.point_density is None and t.binning_resolution == 0.5 and t.outliers_removed == 0
    assert rp.Terrain.synthetic("flat", size=(4.0, 4.0), resolution=0.5).binning_resolution is None
