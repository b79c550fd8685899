"""Survey formats in and out: LAS/LAZ and GeoTIFF DEMs, checked against independent libraries
(laspy + lazrs for LAS/LAZ, tifffile and rasterio for GeoTIFF) and world coordinates kept exact."""

from __future__ import annotations

import numpy as np
import pytest

import roughplan as rp

laspy = pytest.importorskip("laspy", reason="laspy is in the test extras: pip install .[test]")
tifffile = pytest.importorskip("tifffile", reason="tifffile is in the test extras")

SHIFT = (5e5, 7e6)


def survey(seed: int = 0, n: int = 20_000, shift=(0.0, 0.0)):
    """A terrain-like cloud with classes (1 unclassified, 2 ground, 5 vegetation above it)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 24, n)
    y = rng.uniform(0, 16, n)
    cls = rng.choice(np.array([1, 2, 2, 5], dtype=np.uint8), n)
    z = np.sin(0.3 * x) + 0.1 * y + np.where(cls == 5, 2.5, 0.0)
    # Millimetre quantisation, as stored in the files, so comparisons are exact.
    pts = np.round(np.column_stack([x, y, z]), 3)
    pts[:, 0] += shift[0]
    pts[:, 1] += shift[1]
    return pts, cls


def laspy_write(path, pts, cls, *, offset, scale=0.001, point_format=6, returns=None):
    header = laspy.LasHeader(point_format=point_format, version="1.4")
    header.offsets = np.array(offset, dtype=float)
    header.scales = np.array([scale] * 3)
    las = laspy.LasData(header)
    las.x, las.y, las.z = pts[:, 0], pts[:, 1], pts[:, 2]
    las.classification = cls
    if returns is not None:
        las.return_number, las.number_of_returns = returns
    las.write(str(path))


def lazrs_available() -> bool:
    try:
        return laspy.LazBackend.LazrsParallel.is_available() or laspy.LazBackend.Lazrs.is_available()
    except AttributeError:  # pragma: no cover - older laspy
        return False


@pytest.mark.parametrize("ext", ["las", "laz"])
def test_las_written_by_laspy_is_read_and_filtered_by_class(tmp_path, ext):
    if ext == "laz" and not lazrs_available():
        pytest.skip("lazrs (LAZ backend of laspy) is not installed")
    pts, cls = survey(1, shift=SHIFT)
    path = tmp_path / f"survey.{ext}"
    laspy_write(path, pts, cls, offset=(SHIFT[0], SHIFT[1], 0.0))
    # Every point back, to the bit of laspy's own scaled coordinates.
    got, info = rp.read_las(path)
    ref = laspy.read(str(path))
    want = np.column_stack([ref.x, ref.y, ref.z])
    np.testing.assert_array_equal(got, want)
    assert info["points_in_file"] == len(pts) and info["compressed"] == (ext == "laz")
    # Ground only: the same terrain as binning laspy's ground points ourselves.
    ground = want[np.asarray(ref.classification) == 2]
    t = rp.Terrain.from_file(path, classes=[2], resolution=0.25)
    g, _ = rp.read_las(path, classes=[2])
    np.testing.assert_array_equal(g, ground)
    # The streamed grid is the grid of laspy's ground points.
    ref_t = rp.Terrain.from_points(ground, resolution=0.25)
    assert t.origin == ref_t.origin
    np.testing.assert_array_equal(t.heights, ref_t.heights)
    assert t.bounds[0] > 4e5 and t.bounds[2] > 6e6


def test_our_las_and_laz_are_read_by_laspy(tmp_path):
    pts, cls = survey(2, n=5000, shift=SHIFT)
    rn = np.ones(len(pts), dtype=np.int64)
    for ext in ["las", "laz"]:
        if ext == "laz" and not lazrs_available():
            continue
        path = tmp_path / f"ours.{ext}"
        rp.write_las(path, pts, classification=cls.tolist(), return_number=rn.tolist(), crs="EPSG:32723")
        ref = laspy.read(str(path))
        np.testing.assert_allclose(np.column_stack([ref.x, ref.y, ref.z]), pts, rtol=0, atol=5e-4)
        np.testing.assert_array_equal(np.asarray(ref.classification), cls)
        assert ref.header.point_format.id == 6
        back, info = rp.read_las(path)
        assert info["crs"] == "EPSG:32723"
        np.testing.assert_allclose(back, pts, rtol=0, atol=5e-4)


def test_returns_filter_matches_laspy(tmp_path):
    pts, cls = survey(3, n=4000)
    rng = np.random.default_rng(0)
    nr = rng.integers(1, 4, len(pts))
    rn = np.array([rng.integers(1, k + 1) for k in nr])
    path = tmp_path / "returns.las"
    laspy_write(path, pts, cls, offset=(0.0, 0.0, 0.0), returns=(rn, nr))
    for returns, mask in [("first", rn == 1), ("last", rn == nr), ([2, 3], (rn == 2) | (rn == 3))]:
        got, info = rp.read_las(path, returns=returns)
        np.testing.assert_allclose(got, pts[mask], atol=1e-9)
        assert info["points_kept"] == mask.sum()


def test_malformed_las_says_which_file_and_what(tmp_path):
    pts, cls = survey(4, n=3000)
    good = tmp_path / "good.las"
    rp.write_las(good, pts, classification=cls.tolist())
    data = good.read_bytes()
    cut = tmp_path / "cut.las"
    cut.write_bytes(data[: len(data) - 50])
    with pytest.raises(ValueError, match=r"cut\.las: .*truncated"):
        rp.Terrain.from_file(cut)
    mislabelled = tmp_path / "cloud.pcd"
    mislabelled.write_bytes(data)
    with pytest.raises(ValueError, match=r"extension \.pcd says PCD but the content is LAS/LAZ"):
        rp.Terrain.from_file(mislabelled)
    # The content decides when the extension names nothing.
    renamed = tmp_path / "cloud.bin"
    renamed.write_bytes(data)
    assert rp.Terrain.from_file(renamed, resolution=0.5).shape == rp.Terrain.from_file(good, resolution=0.5).shape
    with pytest.raises(ValueError, match="classes"):
        rp.Terrain.from_file(good, classes=[300])
    with pytest.raises(ValueError, match="returns"):
        rp.Terrain.from_file(good, returns="second")
    with pytest.raises(ValueError, match="none of the 3000 points passes the filter"):
        rp.Terrain.from_file(good, classes=[9])


# --- GeoTIFF -------------------------------------------------------------------------------


def geokeys(epsg: int, raster_type: int):
    return [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, raster_type, 3072, 0, 1, epsg]


def tifffile_dem(path, data, *, x0, y_top, res, epsg=32723, raster_type=1, nodata=None, **kw):
    tags = [
        (33550, "d", 3, (res, res, 0.0), False),
        (33922, "d", 6, (0.0, 0.0, 0.0, x0, y_top, 0.0), False),
        (34735, "H", 16, geokeys(epsg, raster_type), False),
    ]
    if nodata is not None:
        tags.append((42113, "s", 0, str(nodata), False))
    tifffile.imwrite(str(path), data, extratags=tags, **kw)


@pytest.mark.parametrize(
    "dtype,layout,compression",
    [
        ("float32", {"tile": (16, 16)}, "zlib"),
        ("float64", {"rowsperstrip": 7}, "lzw"),
        ("int16", {"tile": (32, 16)}, "lzw"),
        ("uint16", {}, None),
        ("float32", {"rowsperstrip": 3}, "zlib"),
    ],
)
def test_geotiff_written_by_tifffile(tmp_path, dtype, layout, compression):
    rng = np.random.default_rng(5)
    ny, nx = 37, 45
    data = (rng.uniform(100, 900, (ny, nx))).astype(dtype)
    data[3, 4] = -9999 if np.dtype(dtype).kind != "u" else 0
    nodata = -9999 if np.dtype(dtype).kind != "u" else 0
    path = tmp_path / "dem.tif"
    if compression == "lzw":
        pytest.importorskip("imagecodecs", reason="tifffile needs imagecodecs to write LZW")
    tifffile_dem(path, data, x0=SHIFT[0], y_top=SHIFT[1], res=0.5, nodata=nodata,
                 compression=compression, **layout)
    t = rp.Terrain.from_file(path)
    assert t.crs == "EPSG:32723"
    assert t.shape == (ny, nx) and t.resolution == 0.5
    # PixelIsArea: the first node (top-left pixel's centre) is half a pixel in; row 0 is the top.
    assert t.origin == (SHIFT[0] + 0.25, SHIFT[1] - (ny - 1) * 0.5 - 0.25)
    want = data[::-1].astype(float)
    want[want == nodata] = np.nan
    np.testing.assert_array_equal(t.heights, want)
    # PixelIsPoint: the tiepoint is the pixel's centre.
    tifffile_dem(path, data, x0=SHIFT[0], y_top=SHIFT[1], res=0.5, raster_type=2, nodata=nodata,
                 compression=compression, **layout)
    assert rp.Terrain.from_file(path).origin == (SHIFT[0], SHIFT[1] - (ny - 1) * 0.5)


def test_geotiff_without_geokeys_or_rotated_is_refused(tmp_path):
    data = np.zeros((8, 8), dtype="float32")
    path = tmp_path / "plain.tif"
    tifffile.imwrite(str(path), data, extratags=[
        (33550, "d", 3, (1.0, 1.0, 0.0), False), (33922, "d", 6, (0, 0, 0, 10.0, 20.0, 0), False)])
    with pytest.raises(ValueError, match=r"plain\.tif: GeoTIFF tags: no GeoKeyDirectory"):
        rp.Terrain.from_file(path)
    rotated = tmp_path / "rotated.tif"
    m = [0.9, 0.1, 0, 10.0, 0.1, -0.9, 0, 20.0, 0, 0, 0, 0, 0, 0, 0, 1]
    tifffile.imwrite(str(rotated), data, extratags=[
        (34264, "d", 16, m, False), (34735, "H", 16, geokeys(32723, 1), False)])
    with pytest.raises(ValueError, match="rotated or sheared"):
        rp.Terrain.from_file(rotated)


def test_our_geotiff_layers_open_in_independent_readers(tmp_path):
    pts, _ = survey(6, n=30_000, shift=SHIFT)
    las = tmp_path / "s.las"
    rp.write_las(las, pts, crs="EPSG:32723")
    t = rp.Terrain.from_file(las, resolution=0.5)
    assert t.crs == "EPSG:32723"
    cost = rp.cost_to_come(t, (t.bounds[0] + 3, t.bounds[2] + 3))
    assert np.isfinite(cost).sum() > 100
    layers = {"heights.tif": None, "cost.tif": cost}
    for name, layer in layers.items():
        path = tmp_path / name
        t.write_geotiff(path, layer, compression="lzw" if layer is not None else "deflate")
        want = t.heights if layer is None else layer
        # tifffile: the pixels, top row first, and our tags.
        with tifffile.TiffFile(str(path)) as tf:
            page = tf.pages[0]
            np.testing.assert_array_equal(page.asarray(), want[::-1])
            scale = page.tags["ModelPixelScaleTag"].value
            tie = page.tags["ModelTiepointTag"].value
            assert scale[0] == scale[1] == 0.5
            assert tie[3] == t.bounds[0] - 0.25 and tie[4] == t.bounds[3] + 0.25
        if layer is None:
            # Back through our reader: the same grid. (A cost layer holds inf at unreachable
            # nodes, which is no height.)
            back = rp.Terrain.from_file(path)
            assert back.origin == t.origin and back.crs == "EPSG:32723"
            np.testing.assert_array_equal(back.heights, want)
    rasterio = pytest.importorskip("rasterio", reason="rasterio (GDAL) did not install here")
    with rasterio.open(str(tmp_path / "heights.tif")) as ds:
        assert ds.crs.to_epsg() == 32723
        a = ds.read(1)
        np.testing.assert_array_equal(a, t.heights[::-1])
        # GDAL's transform maps pixel corners: the top-left corner is half a pixel out.
        tr = ds.transform
        assert (tr.a, tr.e) == (0.5, -0.5) and (tr.b, tr.d) == (0.0, 0.0)
        assert tr.c == t.bounds[0] - 0.25 and tr.f == t.bounds[3] + 0.25
        # The centre of pixel (row 0, col 0) is our node (0, ny - 1).
        x, y = ds.xy(0, 0)
        assert (x, y) == (t.bounds[0], t.bounds[3])
        assert np.isnan(ds.nodata)


# --- world coordinates ---------------------------------------------------------------------


def test_a_shifted_survey_plans_the_same_path_shifted_from_every_format(tmp_path):
    pts, _ = survey(7, n=40_000)
    shifted = pts + np.array([SHIFT[0], SHIFT[1], 0.0])
    start, goal = np.array([2.0, 2.0]), np.array([21.0, 13.0])

    def plan(t, offset):
        return rp.dijkstra(t, start + offset, goal + offset, metric=rp.Distance())

    base = rp.Terrain.from_points(pts, resolution=0.25)
    ref = plan(base, np.zeros(2))
    assert ref.found
    off = np.array(SHIFT)
    # LAS stores millimetre integers from an offset: the same coordinates in both frames.
    for name, offset, write in [
        ("a.las", (SHIFT[0] - 1000.0, SHIFT[1] + 500.0, 0.0), None),
        ("b.laz", (SHIFT[0], SHIFT[1], 0.0), None),
    ]:
        path = tmp_path / name
        rp.write_las(path, shifted, offset=offset)
        t = rp.Terrain.from_file(path, resolution=0.25)
        r = plan(t, off)
        np.testing.assert_allclose(r.path[:, :2] - off, ref.path[:, :2], rtol=0, atol=1e-6)
        assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost
    # A DEM of the base terrain written at the shifted position.
    dem = tmp_path / "dem.tif"
    data = base.heights[::-1]
    b = base.bounds
    tifffile_dem(dem, data, x0=b[0] + SHIFT[0] - 0.125, y_top=b[3] + SHIFT[1] + 0.125, res=0.25)
    t = rp.Terrain.from_file(dem)
    r = plan(t, off)
    np.testing.assert_allclose(r.path[:, :2] - off, ref.path[:, :2], rtol=0, atol=1e-6)
    assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost
    # ROS bags (when the ros extra is installed): the cloud as a PointCloud2 of float64 fields
    # (float32 cannot hold UTM coordinates to the millimetre) in a ROS 1 and a ROS 2 bag.
    try:
        import rosbags  # noqa: F401
    except ImportError:
        return
    import bagfiles as bf

    f64 = (("x", bf.FLOAT64, 0), ("y", bf.FLOAT64, 8), ("z", bf.FLOAT64, 16))
    for name in ("cloud.bag", "cloud2"):
        v = bf.version_of(tmp_path / name)
        msg = bf.cloud(bf.store_for(v), v, shifted, fields=f64, point_step=24)
        bag = bf.write(tmp_path / name, [("/points", rp.ros.POINTCLOUD2, msg)])
        t = rp.Terrain.from_file(bag, resolution=0.25)
        r = plan(t, off)
        np.testing.assert_allclose(r.path[:, :2] - off, ref.path[:, :2], rtol=0, atol=1e-6)
        assert abs(r.cost - ref.cost) <= 1e-9 * ref.cost
    # A GridMap of the base terrain centred at the shifted position, with a circular-buffer
    # start; it stores float32, so its reference is the base terrain in float32.
    base32 = rp.Terrain.from_heights(base.heights.astype(np.float32), 0.25, base.origin)
    ref32 = plan(base32, np.zeros(2))
    ny, nx = base.shape
    centre = (b[0] + (nx - 1) * 0.125 + SHIFT[0], b[2] + (ny - 1) * 0.125 + SHIFT[1])

    def height(x, y):
        return float(base32.heights[round((y - SHIFT[1] - b[2]) / 0.25), round((x - SHIFT[0] - b[0]) / 0.25)])

    gm = bf.grid_map(bf.store_for(2), 2, height, nx=nx, ny=ny, resolution=0.25, centre=centre, start=(17, 5))
    bag = bf.write(tmp_path / "map2", [("/elevation_map", rp.ros.GRID_MAP, gm)])
    t = rp.Terrain.from_file(bag)
    assert t.shape == base.shape
    np.testing.assert_allclose(np.array(t.origin) - off, base.origin, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(t.heights, base32.heights)
    r = plan(t, off)
    np.testing.assert_allclose(r.path[:, :2] - off, ref32.path[:, :2], rtol=0, atol=1e-6)
    assert abs(r.cost - ref32.cost) <= 1e-9 * ref32.cost


# --- command line --------------------------------------------------------------------------


def test_plan_from_a_laz_writes_a_georeferenced_path_and_layers(tmp_path, capsys):
    import json

    from roughplan import cli

    pts, cls = survey(8, n=30_000, shift=SHIFT)
    laz = tmp_path / "survey.laz"
    rp.write_las(laz, pts, classification=cls.tolist(), crs="EPSG:32723")
    out = tmp_path / "out"
    start = f"{SHIFT[0] + 2},{SHIFT[1] + 2}"
    goal = f"{SHIFT[0] + 21},{SHIFT[1] + 13}"
    code = cli.main(["plan", "--terrain", str(laz), "--classes", "2", "--resolution", "0.5",
                     "--preprocess", "none", "--start", start, "--goal", goal,
                     "--geotiff", "heights", "--geotiff", "cost", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "path.geojson").read_text())
    assert doc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32723"
    line = np.array(doc["features"][0]["geometry"]["coordinates"])
    csv = np.loadtxt(out / "path.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(line, csv[:, :3])
    assert line[0, 0] > 4e5 and line[0, 1] > 6e6
    t = rp.Terrain.from_file(laz, classes=[2], resolution=0.5)
    heights = rp.Terrain.from_file(out / "heights.tif")
    assert heights.crs == "EPSG:32723" and heights.origin == t.origin
    np.testing.assert_array_equal(heights.heights, t.heights)
    cost = tifffile.imread(str(out / "cost_to_come.tif"))[::-1]
    want = rp.cost_to_come(t, [float(v) for v in start.split(",")], metric=rp.Distance())
    np.testing.assert_array_equal(cost, want)
    # A bad class list is one line on stderr and exit code 2.
    code = cli.main(["plan", "--terrain", str(laz), "--classes", "two", "--out", str(out)])
    assert code == 2 and "--classes" in capsys.readouterr().err
