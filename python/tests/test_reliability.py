"""Hostile files and arrays, outputs that are never half-written, unreachable queries reported
as such, and the Combined metric's scales made explicit."""

import json
import os
import resource
import subprocess
import sys
import time

import numpy as np
import pytest

import roughplan as rp
from roughplan import cli
from roughplan.files import atomic_write, save_figure

# ---------------------------------------------------------------------------- files


@pytest.mark.parametrize("name", ["x.ply", "x.pcd", "x.xyz", "x.csv"])
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_link_to_a_device_is_refused_at_once_naming_the_file(tmp_path, name, device):
    link = tmp_path / name
    link.symlink_to(device)
    t0 = time.perf_counter()
    with pytest.raises(OSError) as e:
        rp.Terrain.from_file(link)
    assert time.perf_counter() - t0 < 5.0  # it used to read gigabytes before failing
    assert str(link) in str(e.value) and "character device" in str(e.value)
    assert "regular file" in str(e.value)


def test_fifos_sockets_and_folders_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.xyz"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="FIFO"):
        rp.Terrain.from_file(fifo)  # opening it for reading would block until a writer came
    link = tmp_path / "pipe.ply"
    link.symlink_to(fifo)
    with pytest.raises(OSError, match="FIFO"):
        rp.Terrain.from_file(link)
    folder = tmp_path / "folder.pcd"
    folder.mkdir()
    with pytest.raises(OSError, match="a directory"):
        rp.Terrain.from_file(folder)


def test_the_read_guard_refuses_with_the_sizes_and_the_option(tmp_path):
    pts = np.random.default_rng(0).random((400, 3)) * [10, 10, 1]
    path = tmp_path / "c.xyz"
    np.savetxt(path, pts)
    size = path.stat().st_size
    lines = path.read_bytes().count(b"\n") + 1
    need = size + 24 * lines
    t = rp.Terrain.from_file(path, resolution=0.5, max_read_bytes=need)
    assert t.shape[0] > 2
    with pytest.raises(ValueError) as e:
        rp.Terrain.from_file(path, resolution=0.5, max_read_bytes=need - 1)
    msg = str(e.value)
    assert str(path) in msg and f"{need} bytes" in msg and f"{need - 1} bytes" in msg and "max_read_bytes" in msg
    with pytest.raises(ValueError, match="max_read_bytes"):
        rp.Terrain.from_file(path, max_read_bytes=-1)


def test_an_xyz_file_with_a_byte_order_mark(tmp_path):
    pts = np.random.default_rng(1).random((300, 3)) * [8, 8, 1]
    plain, bom = tmp_path / "plain.xyz", tmp_path / "bom.xyz"
    np.savetxt(plain, pts)
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    a = rp.Terrain.from_file(plain, resolution=0.5)
    b = rp.Terrain.from_file(bom, resolution=0.5)
    np.testing.assert_array_equal(a.heights, b.heights)


# ---------------------------------------------------------------------------- arrays


def test_masked_heights_are_unknown():
    h = np.arange(36, dtype=float).reshape(6, 6)
    dem = h.copy()
    dem[2, 3] = -9999.0
    masked = np.ma.masked_equal(dem, -9999.0)
    t = rp.Terrain.from_heights(masked, 1.0)
    assert np.isnan(t.heights[2, 3]) and np.isfinite(np.delete(t.heights.ravel(), 2 * 6 + 3)).all()
    assert t.known_fraction == pytest.approx(35 / 36)
    with pytest.raises(ValueError, match="unknown"):
        t.height((3.0, 2.0))
    # An integer masked array too, and the data under the mask never leaks.
    ti = rp.Terrain.from_heights(np.ma.array(np.full((4, 4), 7), mask=np.eye(4, dtype=bool)), 1.0)
    assert np.isnan(np.diag(ti.heights)).all() and (ti.heights[~np.eye(4, dtype=bool)] == 7).all()
    # The same with nodata=.
    tn = rp.Terrain.from_heights(dem, 1.0, nodata=-9999.0)
    np.testing.assert_array_equal(tn.heights, t.heights)
    # Without either, -9999 is a height (a pit), as given.
    assert rp.Terrain.from_heights(dem, 1.0).heights[2, 3] == -9999.0
    with pytest.raises(ValueError, match="nodata"):
        rp.Terrain.from_heights(dem, 1.0, nodata=float("inf"))


def test_bool_and_datetime_arrays_are_refused():
    cases = {
        "booleans": np.ones((4, 4), dtype=bool),
        "datetimes": np.full((4, 4), np.datetime64("2024-01-01")),
        "timedeltas": np.full((4, 4), np.timedelta64(3, "D")),
    }
    for what, a in cases.items():
        with pytest.raises(ValueError, match=f"heights must be real numbers, got an array of {what}"):
            rp.Terrain.from_heights(a, 1.0)
        with pytest.raises(ValueError, match=what):
            rp.Terrain.from_points(np.zeros((5, 3), dtype=a.dtype))
    with pytest.raises(ValueError, match="booleans"):
        rp.Terrain.from_heights([[True, False], [False, True]], 1.0)
    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    with pytest.raises(ValueError, match="start must be real numbers"):
        rp.dijkstra(t, np.array([True, True]), (5.0, 5.0))
    with pytest.raises(ValueError, match="path must be real numbers"):
        rp.evaluate(np.ones((3, 2), dtype=bool), t)


def test_masked_coordinates_are_refused_unless_nothing_is_masked():
    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    path = np.ma.array([[1.0, 1.0], [5.0, 5.0], [8.0, 2.0]], mask=[[0, 0], [1, 0], [0, 0]])
    with pytest.raises(ValueError, match="masked array with 1 masked value"):
        rp.evaluate(path, t)
    plain = rp.evaluate(path.data, t)
    assert rp.evaluate(np.ma.array(path.data), t).distance == plain.distance


def test_weights_and_scales_accept_any_sequence_of_three():
    t = rp.Terrain.synthetic("hills", size=(20.0, 20.0), resolution=0.5, seed=1)
    ref = rp.dijkstra(t, (-8, -8), (7, 5), metric=rp.Combined(weights=(0.5, 0.25, 0.25), scales=(1.0, 2.0, 30.0)))
    for w, s in [([0.5, 0.25, 0.25], [1.0, 2.0, 30.0]), (np.array([0.5, 0.25, 0.25]), np.array([1, 2, 30])),
                 (np.array([0.5, 0.25, 0.25], dtype=np.float32), (1, 2, 30))]:
        m = rp.Combined(weights=w, scales=s)
        assert m.weights == (0.5, 0.25, 0.25) and m.scales == (1.0, 2.0, 30.0)
        assert rp.dijkstra(t, (-8, -8), (7, 5), metric=m).cost == ref.cost
    for bad in [[0.5, 0.5], [0.2, 0.2, 0.2, 0.4], "abc", [[0.5, 0.25, 0.25]] * 2]:
        with pytest.raises(ValueError, match="weights must be three numbers"):
            rp.Combined(weights=bad)
    with pytest.raises(ValueError, match="scales"):
        rp.Combined(scales=[1.0, 2.0])


def test_threads_are_checked_before_any_thread_starts():
    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    for n in [0, -1, 257, 10_000, 2**70]:
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=r"invalid threads = .*: expected an integer from 1 to 256"):
            rp.rrt_star_batch(t, (1, 1), (8, 8), seeds=[0], iterations=10, threads=n)
        with pytest.raises(ValueError, match="invalid threads"):
            rp.simulate_batch(t, [[[1.0, 1.0], [5.0, 1.0]]], threads=n)
        assert time.perf_counter() - t0 < 2.0  # 10,000 used to take 32 s to fail while spawning


def test_messages_print_numbers_compactly_and_sizes_unsaturated():
    with pytest.raises(ValueError) as e:
        rp.Terrain.synthetic("flat", size=(1e300, 10.0), resolution=0.5)
    assert "grid of 2e+300 x 21 cells (more than 2^64 bytes)" in str(e.value)
    with pytest.raises(ValueError) as e:
        rp.Terrain.from_points(np.array([[0.0, 0.0, 0.0], [1e300, 1e300, 0.0]]))
    assert "more than 2^64 bytes" in str(e.value) and "18446744073709551615" not in str(e.value)
    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    with pytest.raises(ValueError) as e:
        rp.dijkstra(t, (1e300, 1.0), (5.0, 5.0))
    assert "1e+300" in str(e.value) and "0000000000" not in str(e.value)


# ---------------------------------------------------------------------------- outputs


def test_atomic_write_keeps_the_old_file_when_the_writer_fails(tmp_path):
    target = tmp_path / "table.md"
    target.write_text("old contents\n")
    with pytest.raises(RuntimeError):
        with atomic_write(str(target)) as f:
            f.write("half of the new ")
            raise RuntimeError("failed midway")
    assert target.read_text() == "old contents\n"
    assert sorted(os.listdir(tmp_path)) == ["table.md"]
    with atomic_write(str(target)) as f:
        f.write("new\n")
    assert target.read_text() == "new\n" and sorted(os.listdir(tmp_path)) == ["table.md"]


def test_a_figure_that_cannot_be_written_leaves_nothing(tmp_path):
    import matplotlib.pyplot as plt

    fig = plt.figure()
    with pytest.raises(OSError, match="cannot write"):
        save_figure(fig, str(tmp_path / "no" / "such" / "folder" / "f.png"))
    save_figure(fig, str(tmp_path / "f.png"))
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["f.png"]
    plt.close(fig)


def _cli(argv, file_limit=None, timeout=300):
    def limit():
        if file_limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    return subprocess.run([sys.executable, "-m", "roughplan.cli", *argv], capture_output=True, text=True,
                          timeout=timeout, preexec_fn=limit)


def _complete(path):
    """True when an output file is whole: JSON parses, CSV has a header and full rows, PNG ends."""
    data = path.read_bytes()
    if path.suffix == ".json":
        json.loads(data)
    elif path.suffix == ".csv":
        rows = data.decode().splitlines()
        assert rows and all(len(r.split(",")) == len(rows[0].split(",")) for r in rows) and data.endswith(b"\n")
    elif path.suffix == ".png":
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82")
    return True


def test_a_full_disk_leaves_no_truncated_file_and_keeps_the_old_ones(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    keep = {"notes.txt": b"mine\n", "plan.png": b"an older figure\n", "evaluation.md": b"older evaluation\n"}
    for name, data in keep.items():
        (out / name).write_bytes(data)
    # 16 KiB per file: the path and evaluation files fit, the figure does not (like a full disk).
    r = _cli(["plan", "--out", str(out)], file_limit=16 * 1024)
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot write" in lines[0] and "plan.png" in lines[0], r.stderr
    assert "File too large" in lines[0] and "Traceback" not in r.stderr
    names = sorted(os.listdir(out))
    assert not [n for n in names if n.endswith(".tmp")], names
    assert (out / "notes.txt").read_bytes() == keep["notes.txt"]
    assert (out / "plan.png").read_bytes() == keep["plan.png"]  # the old figure, not half a new one
    for name in names:
        if name not in keep:
            assert _complete(out / name), name


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder; run the tests as a user")
def test_a_read_only_folder_is_a_clear_error_and_loses_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "path.csv").write_text("old\n")
    out.chmod(0o555)
    try:
        r = _cli(["plan", "--out", str(out)])
    finally:
        out.chmod(0o755)
    assert r.returncode == 1
    assert "cannot write" in r.stderr and "Permission denied" in r.stderr
    assert sorted(os.listdir(out)) == ["path.csv"] and (out / "path.csv").read_text() == "old\n"


# ---------------------------------------------------------------------------- unreachable queries


@pytest.fixture(scope="module")
def split_terrain(tmp_path_factory):
    """A 12 x 8 m point cloud cut in two by a 1.2 m wide band without points from edge to edge:
    the band stays unknown (it reaches the border, so hole filling leaves it), no path crosses."""
    xs, ys = np.meshgrid(np.arange(0, 12.01, 0.1), np.arange(0, 8.01, 0.1))
    keep = (xs < 5.4) | (xs > 6.6)
    pts = np.column_stack([xs[keep], ys[keep], 0.05 * np.sin(xs[keep])])
    path = tmp_path_factory.mktemp("split") / "split.xyz"
    np.savetxt(path, pts)
    return str(path)


def test_plan_says_no_path_and_exits_3(split_terrain, tmp_path):
    out = tmp_path / "o"
    r = _cli(["plan", "--terrain", split_terrain, "--start", "2,4", "--goal", "10,4", "--out", str(out)])
    assert r.returncode == cli.EXIT_NO_PATH == 3, r.stderr
    assert r.stderr.strip().splitlines() == [
        "roughplan: Dijkstra found no path from 2,4 to 10,4; nothing written"]
    assert not out.exists() or not os.listdir(out)


def test_reproduce_reports_no_path_everywhere_and_exits_3(split_terrain, tmp_path):
    out = tmp_path / "r"
    r = _cli(["reproduce", "--quick", "--no-simulate", "--terrain", split_terrain, "--start", "2,4",
              "--goal", "10,4", "--out", str(out)])
    assert r.returncode == 3, r.stderr
    line = [x for x in r.stderr.splitlines() if "no path" in x]
    assert line == ["roughplan: no path from (2, 4) to (10, 4): Dijkstra (distance, height, slope, combined, "
                    "energy); RRT* (distance, height, slope, combined, energy)"], r.stderr
    report = (out / "report.md").read_text()
    assert "## No path" in report and "No path from (2, 4) to (10, 4)" in report and "status 3" in report
    for name in ["table1.md", "table1.csv", "results.json", "fig7_time.png", "fig8_distance.png", "fig9_paths.png"]:
        assert _complete(out / name), name
    results = json.loads((out / "results.json").read_text())
    assert len(results["no_path"]) == 10


def test_empty_figure_panels_say_why():
    import matplotlib.pyplot as plt

    from roughplan import plot

    t = rp.Terrain.synthetic("flat", size=(10.0, 10.0), resolution=0.5)
    fig = plot.distance_figure([100, 200], [[], []], [0.3], [float("nan")], 2)
    texts = [x.get_text() for ax in fig.axes for x in ax.texts]
    assert "no RRT* run found a path from start to goal" in texts
    assert "Dijkstra found no path from start to goal at any resolution" in texts
    fig2 = plot.paths_figure(t, [("Dijkstra planned", [])], (1, 1), (8, 8), missing={"Dijkstra planned": "no path (x)"})
    assert "no path (x)" in [x.get_text() for ax in fig2.axes for x in ax.texts]
    plt.close(fig)
    plt.close(fig2)


# ---------------------------------------------------------------------------- Combined's scales


def test_results_carry_the_combined_scales_they_used():
    t = rp.Terrain.synthetic("hills", size=(30.0, 30.0), resolution=0.5, seed=2)
    a, b = (-12, -12), (11, 10)
    lim = rp.Limits(max_slope=20.0)
    free = rp.dijkstra(t, a, b, metric=rp.Combined())
    limited = rp.dijkstra(t, a, b, metric=rp.Combined(), limits=lim)
    assert free.scales == rp.Combined().for_terrain(t).scales
    assert limited.scales == rp.Combined().for_terrain(t, lim).scales
    assert free.scales != limited.scales  # the defaults are recomputed under the limits
    # With the scales fixed, the limited path's cost is in the same units as the free one's.
    fixed = rp.Combined(scales=free.scales)
    again = rp.dijkstra(t, a, b, metric=fixed, limits=lim)
    assert again.scales == free.scales and again.cost >= free.cost - 1e-9
    ev = rp.evaluate(again.path, t, step=None, metrics=[fixed], limits=lim)
    assert ev.cost(0) == pytest.approx(again.cost, rel=1e-12)
    r = rp.rrt_star(t, a, b, metric=rp.Combined(), limits=lim, iterations=300, seed=0)
    assert r.scales == limited.scales
    assert rp.dijkstra(t, a, b).scales is None
