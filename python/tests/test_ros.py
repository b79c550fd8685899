"""ROS bags in and out (the ros extra): PointCloud2 and GridMap terrains from ROS 1 and ROS 2
bags that the tests write with rosbags, against oracles built independently of the reader
(struct-packed points, grid_map's index formulas cell by cell), the planned path as
nav_msgs/Path, and the malformed cases."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import roughplan as rp

pytest.importorskip("rosbags", reason="rosbags is in the test extras (and the ros extra): pip install .[test]")

import bagfiles as bf  # noqa: E402
from roughplan import ros  # noqa: E402


def cloud_points(seed: int, n: int = 600) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 12, n)
    y = rng.uniform(0, 8, n)
    return np.column_stack([x, y, np.sin(0.5 * x) + 0.2 * y])


LAYOUTS = {
    # What most drivers publish.
    "standard": dict(fields=bf.STANDARD, point_step=16),
    # z before x, y last, an intensity field between, float64, a wide point, big-endian.
    "reordered_f64_big_endian": dict(
        fields=(("z", bf.FLOAT64, 0), ("intensity", bf.FLOAT32, 8), ("x", bf.FLOAT64, 12), ("y", bf.FLOAT64, 28)),
        point_step=40, bigendian=True),
    # Integer coordinates, an organised 2-row cloud with padded rows.
    "int32_organised_padded": dict(
        fields=(("x", bf.INT32, 4), ("y", bf.INT32, 12), ("z", bf.INT32, 0), ("ring", bf.UINT16, 8)),
        point_step=20, height=2, row_pad=6),
}


def expected(xyz: np.ndarray, layout: str) -> np.ndarray:
    """What the fields can hold: float32 rounding, or whole numbers for the int32 layout."""
    if layout == "standard":
        return xyz.astype(np.float32).astype(np.float64)
    return xyz


@pytest.mark.parametrize("name,storage", bf.KINDS)
@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_pointcloud2_of_any_layout_is_read_from_ros1_and_ros2_bags(tmp_path, name, storage, layout):
    xyz = cloud_points(1)
    if layout.startswith("int32"):
        xyz = np.round(xyz * [10, 10, 100])  # decimetres and centimetres as integers
    v = bf.version_of(Path(name))
    store = bf.store_for(v)
    msg = bf.cloud(store, v, xyz, **LAYOUTS[layout])
    path = bf.write(tmp_path / name, [("/points", ros.POINTCLOUD2, msg)], storage=storage)
    d = ros.read_bag(path)
    assert d["kind"] == "points" and d["topic"] == "/points" and d["frame_id"] == "map" and d["dropped"] == 0
    np.testing.assert_array_equal(d["points"], expected(xyz, layout))
    # Terrain.from_file bins them exactly as from_points bins the oracle's points.
    res = 2.0 if layout.startswith("int32") else 0.5
    t = rp.Terrain.from_file(path, resolution=res)
    ref = rp.Terrain.from_points(expected(xyz, layout), resolution=res)
    assert t.origin == ref.origin and t.crs is None
    np.testing.assert_array_equal(t.heights, ref.heights)
    assert rp.Terrain.from_file(path, topic="/points", resolution=res, crs="EPSG:32632").crs == "EPSG:32632"


def test_nan_points_of_a_non_dense_cloud_are_dropped_and_counted(tmp_path):
    xyz = cloud_points(2)
    xyz[::7, 2] = np.nan
    xyz[3, 0] = np.inf
    bad = ~np.isfinite(xyz).all(axis=1)
    store = bf.store_for(2)
    msg = bf.cloud(store, 2, xyz)
    assert not msg.is_dense
    path = bf.write(tmp_path / "nan", [("/cloud", ros.POINTCLOUD2, msg)])
    d = ros.read_bag(path)
    assert d["dropped"] == bad.sum() and len(d["points"]) == (~bad).sum()
    t = rp.Terrain.from_file(path, resolution=0.5)
    assert t.dropped_points == bad.sum()
    ref = rp.Terrain.from_points(xyz[~bad].astype(np.float32).astype(float), resolution=0.5)
    np.testing.assert_array_equal(t.heights, ref.heights)


@pytest.mark.parametrize("name,storage", bf.KINDS[:2])
def test_messages_are_merged_or_one_is_chosen(tmp_path, name, storage):
    v = bf.version_of(Path(name))
    store = bf.store_for(v)
    parts = [cloud_points(10 + k, 200) + [0, 0, k] for k in range(3)]
    msgs = [("/c", ros.POINTCLOUD2, bf.cloud(store, v, p)) for p in parts]
    path = bf.write(tmp_path / name, msgs, storage=storage)
    as32 = [p.astype(np.float32).astype(float) for p in parts]
    d = ros.read_bag(path)
    assert d["messages"] == 3
    np.testing.assert_array_equal(d["points"], np.concatenate(as32))
    np.testing.assert_array_equal(ros.read_bag(path, message=1)["points"], as32[1])
    np.testing.assert_array_equal(ros.read_bag(path, message=-1)["points"], as32[2])
    t = rp.Terrain.from_file(path, message=0, resolution=0.5)
    np.testing.assert_array_equal(t.heights, rp.Terrain.from_points(as32[0], resolution=0.5).heights)
    with pytest.raises(ValueError, match=r"message 3 is out of range: topic '/c' has 3 messages"):
        rp.Terrain.from_file(path, message=3)
    # Clouds in different frames are not merged (no transforms are applied).
    other = bf.write(tmp_path / f"frames{Path(name).suffix}", [
        ("/c", ros.POINTCLOUD2, bf.cloud(store, v, parts[0], frame="odom")),
        ("/c", ros.POINTCLOUD2, bf.cloud(store, v, parts[1], frame="base_link"))], storage=storage)
    with pytest.raises(ValueError, match=r"different frames \('odom', 'base_link'\).*message="):
        ros.read_bag(other)
    assert ros.read_bag(other, message=1)["frame_id"] == "base_link"


def test_the_topic_is_named_or_the_only_one_and_errors_name_the_topics(tmp_path):
    store = bf.store_for(1)
    xyz = cloud_points(3)
    gm = bf.grid_map(store, 1, lambda x, y: x + y, nx=6, ny=5, resolution=0.5, centre=(1.0, 2.0))
    path = bf.write(tmp_path / "multi.bag", [
        ("/cloud", ros.POINTCLOUD2, bf.cloud(store, 1, xyz)),
        ("/map", ros.GRID_MAP, gm),
        ("/note", "std_msgs/msg/String", bf.string(store, "hello")),
    ])
    assert ros.topics(path) == {"/cloud": (ros.POINTCLOUD2, 1), "/map": (ros.GRID_MAP, 1),
                                "/note": ("std_msgs/msg/String", 1)}
    with pytest.raises(ValueError, match=r"several topics hold terrain \(/cloud, /map\): choose one with topic="):
        rp.Terrain.from_file(path)
    with pytest.raises(ValueError) as e:
        rp.Terrain.from_file(path, topic="/elevation_map")
    msg = str(e.value)
    assert "multi.bag: no topic '/elevation_map'" in msg
    assert f"/cloud ({ros.POINTCLOUD2}, 1 messages)" in msg and "/map (" in msg and "/note (" in msg
    with pytest.raises(ValueError, match=r"topic '/note' holds std_msgs/msg/String"):
        rp.Terrain.from_file(path, topic="/note")
    assert rp.Terrain.from_file(path, topic="/map").shape == (5, 6)
    with pytest.raises(ValueError, match="layer applies to GridMap topics"):
        rp.Terrain.from_file(path, topic="/cloud", layer="elevation")
    only_note = bf.write(tmp_path / "note.bag", [("/note", "std_msgs/msg/String", bf.string(store, "x"))])
    with pytest.raises(ValueError, match=r"note\.bag: no sensor_msgs/msg/PointCloud2 or grid_map_msgs/msg/GridMap "
                                         r"topic; the bag has /note \(std_msgs/msg/String, 1 messages\)"):
        rp.Terrain.from_file(only_note)
    # The bag options on a file that is not a bag.
    xyz_file = tmp_path / "c.xyz"
    np.savetxt(xyz_file, xyz)
    with pytest.raises(ValueError, match=r"c\.xyz: topic applies to ROS bags only"):
        rp.Terrain.from_file(xyz_file, topic="/cloud")


def surface(x: float, y: float) -> float:
    return 0.01 * (x - 5e5) + 0.02 * (y - 7e6) + math.sin(0.7 * x) * math.cos(0.3 * y)


@pytest.mark.parametrize("name,storage", bf.KINDS)
@pytest.mark.parametrize("start,row_major", [((0, 0), False), ((3, 5), False), ((7, 1), True)])
def test_grid_map_with_circular_buffer_start_indices_matches_the_direct_oracle(tmp_path, name, storage, start,
                                                                                row_major):
    v = bf.version_of(Path(name))
    store = bf.store_for(v)
    nx, ny, res, centre = 12, 9, 0.25, (5e5 + 3.0, 7e6 - 2.0)
    gm = bf.grid_map(store, v, surface, nx=nx, ny=ny, resolution=res, centre=centre, start=start,
                     layers=("traversability", "elevation"), row_major=row_major, frame="odom")
    path = bf.write(tmp_path / name, [("/elevation_map", ros.GRID_MAP, gm)], storage=storage)
    t = rp.Terrain.from_file(path)
    assert t.shape == (ny, nx) and t.resolution == res
    # The smallest-x, smallest-y cell centre is half a cell in from the map's edge.
    assert t.origin == (centre[0] - nx * res / 2 + res / 2, centre[1] - ny * res / 2 + res / 2)
    # Every node holds the layer's value at its own position (to float32's last bit: the
    # writer computed the positions its own way; neighbouring cells differ by more than 1e-3).
    x, y = t.node_grid()
    want = np.vectorize(surface)(x, y) + 1.0  # "elevation" is layer 1
    np.testing.assert_allclose(t.heights, want, rtol=0, atol=1e-6)
    other = rp.Terrain.from_file(path, layer="traversability")
    np.testing.assert_allclose(other.heights, want - 1.0, rtol=0, atol=1e-6)
    d = ros.read_bag(path)
    assert d["kind"] == "grid" and d["frame_id"] == "odom" and d["layer"] == "elevation"
    with pytest.raises(ValueError, match=r"no layer 'height'; the layers are traversability, elevation"):
        rp.Terrain.from_file(path, layer="height")


def test_grid_map_unknown_cells_processing_and_refusals(tmp_path):
    store = bf.store_for(2)

    def holes(x, y):  # an interior hole, which harmonic filling closes
        return float("nan") if abs(x) < 0.5 and abs(y) < 0.3 else x * 0.1

    gm = bf.grid_map(store, 2, holes, nx=20, ny=16, resolution=0.25, centre=(0.0, 0.0), start=(4, 9))
    path = bf.write(tmp_path / "holes", [("/map", ros.GRID_MAP, gm)])
    raw = rp.Terrain.from_file(path)
    assert 0 < raw.known_fraction < 1
    filled = rp.Terrain.from_file(path, fill="harmonic")
    assert filled.known_fraction == 1.0
    assert rp.Terrain.from_file(path, resolution=0.5).resolution == 0.5
    # The latest map by default; an earlier one by index.
    two = bf.write(tmp_path / "two", [
        ("/map", ros.GRID_MAP, bf.grid_map(store, 2, lambda x, y: 1.0, nx=4, ny=4, resolution=1.0, centre=(0, 0))),
        ("/map", ros.GRID_MAP, bf.grid_map(store, 2, lambda x, y: 2.0, nx=4, ny=4, resolution=1.0, centre=(0, 0))),
    ])
    assert np.all(rp.Terrain.from_file(two).heights == 2.0)
    assert np.all(rp.Terrain.from_file(two, message=0).heights == 1.0)
    yawed = bf.write(tmp_path / "yawed", [("/map", ros.GRID_MAP, bf.grid_map(
        store, 2, lambda x, y: 0.0, nx=4, ny=4, resolution=1.0, centre=(0, 0),
        orientation=(0.0, 0.0, math.sin(0.2), math.cos(0.2))))])
    with pytest.raises(ValueError, match=r"yawed: topic '/map': the map's pose is rotated"):
        rp.Terrain.from_file(yawed)


@pytest.mark.parametrize("name,storage", bf.KINDS)
def test_the_path_is_written_as_nav_msgs_path_and_never_over_a_file(tmp_path, name, storage):
    from rosbags.highlevel import AnyReader

    xyz = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 1.5], [1.0, 1.0, 1.5], [1.0, 3.0, 2.0], [-2.0, 3.0, 2.5]])
    out = tmp_path / name
    assert ros.write_path_bag(out, xyz, frame_id="odom", stamp=1700000000.25, storage=storage) == str(out)
    # Read back with rosbags itself, not with our reader.
    with AnyReader([out], default_typestore=ros.typestore(bf.version_of(out))) as reader:
        (conn,) = reader.connections
        assert conn.topic == "/path" and conn.msgtype == ros.PATH
        (msg,) = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert msg.header.frame_id == "odom" and msg.header.stamp.sec == 1700000000
    assert abs(msg.header.stamp.nanosec - 250_000_000) <= 1
    got = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in msg.poses])
    np.testing.assert_array_equal(got, xyz)
    yaws = [bf.yaw_of(p.pose.orientation) for p in msg.poses]
    # Along +x+y, (repeated point keeps it), +y, -x, and the last vertex keeps the last segment's.
    np.testing.assert_allclose(yaws, [math.pi / 4, math.pi / 4, math.pi / 2, math.pi, math.pi], atol=1e-12)
    for p in msg.poses:
        q = p.pose.orientation
        assert q.x == 0 and q.y == 0 and abs(q.z ** 2 + q.w ** 2 - 1) < 1e-12
        assert p.header.frame_id == "odom"
    back, yaw, frame = ros.read_path_bag(out)
    np.testing.assert_array_equal(back, xyz)
    assert frame == "odom"
    # Never overwritten; nothing left behind.
    before = sorted((p.relative_to(tmp_path), p.stat().st_size) for p in tmp_path.rglob("*"))
    with pytest.raises(FileExistsError, match="exists already"):
        ros.write_path_bag(out, xyz)
    assert sorted((p.relative_to(tmp_path), p.stat().st_size) for p in tmp_path.rglob("*")) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    with pytest.raises(ValueError, match="NaN or infinite"):
        ros.write_path_bag(tmp_path / "nan.bag", np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(ValueError, match="a ROS 2 bag is a folder"):
        ros.write_path_bag(tmp_path / "x.mcap", xyz)


def test_malformed_bags_name_the_file_and_what_is_wrong(tmp_path):
    store = bf.store_for(1)
    good = bf.write(tmp_path / "good.bag", [("/c", ros.POINTCLOUD2, bf.cloud(store, 1, cloud_points(4)))])
    data = good.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"cut\.bag: .*(truncated|damaged)"):
        rp.Terrain.from_file(cut)
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"this is no bag\n" * 10)
    with pytest.raises(ValueError, match=r"garbage\.bag: byte offset 0: not a ROS bag"):
        rp.Terrain.from_file(garbage)
    # Extension and content that disagree.
    as_las = tmp_path / "run.las"
    as_las.write_bytes(data)
    with pytest.raises(ValueError, match=r"extension \.las says LAS/LAZ but the content is ROS 1 bag"):
        rp.Terrain.from_file(as_las)
    las = tmp_path / "s.las"
    rp.write_las(las, cloud_points(5))
    las_as_bag = tmp_path / "s.bag"
    las_as_bag.write_bytes(las.read_bytes())
    with pytest.raises(ValueError, match=r"extension \.bag says ROS 1 bag but the content is LAS/LAZ"):
        rp.Terrain.from_file(las_as_bag)
    # A ROS 2 folder whose storage file is gone, and one whose database is cut short.
    folder = bf.write(tmp_path / "r2", [("/c", ros.POINTCLOUD2, bf.cloud(bf.store_for(2), 2, cloud_points(6)))])
    db = folder / "r2.db3"
    whole = db.read_bytes()
    db.write_bytes(whole[:1000])
    with pytest.raises(ValueError, match=r"r2: .*(truncated|damaged)"):
        rp.Terrain.from_file(folder)
    db.unlink()
    with pytest.raises(ValueError, match=r"r2: "):
        rp.Terrain.from_file(folder)
    # A cloud without z.
    noz = bf.write(tmp_path / "noz.bag", [("/c", ros.POINTCLOUD2, bf.cloud(
        store, 1, cloud_points(7), fields=(("x", bf.FLOAT32, 0), ("y", bf.FLOAT32, 4)), point_step=8))])
    with pytest.raises(ValueError, match=r"noz\.bag: topic '/c', message 0: no z field \(the fields are x, y\)"):
        rp.Terrain.from_file(noz)
    # A data array shorter than the header says.
    short = bf.cloud(store, 1, cloud_points(8, 50))
    short.width = 60
    short.row_step = 60 * short.point_step
    sb = bf.write(tmp_path / "short.bag", [("/c", ros.POINTCLOUD2, short)])
    with pytest.raises(ValueError, match=r"800 data bytes, but 1 rows of 60 points .* need 960"):
        rp.Terrain.from_file(sb)


def test_without_rosbags_the_error_says_what_to_install(tmp_path, monkeypatch):
    store = bf.store_for(1)
    path = bf.write(tmp_path / "a.bag", [("/c", ros.POINTCLOUD2, bf.cloud(store, 1, cloud_points(9)))])
    for mod in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.setitem(sys.modules, mod, None)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(ImportError, match=r"pip install 'roughplan\[ros\]'"):
        rp.Terrain.from_file(path)
    with pytest.raises(ImportError, match=r"pip install 'roughplan\[ros\]'"):
        ros.write_path_bag(tmp_path / "p.bag", np.zeros((2, 3)))


def test_plan_reads_a_bag_and_writes_the_path_bag(tmp_path, capsys):
    from roughplan import cli

    store = bf.store_for(2)
    xyz = cloud_points(11, 3000)
    path = bf.write(tmp_path / "run", [("/velodyne_points", ros.POINTCLOUD2, bf.cloud(store, 2, xyz, frame="odom"))])
    out = tmp_path / "out"
    path_bag = tmp_path / "path.bag"
    args = ["plan", "--terrain", str(path), "--topic", "/velodyne_points", "--resolution", "0.5",
            "--preprocess", "none", "--start", "1,1", "--goal", "11,7", "--out", str(out), "--path-bag", str(path_bag)]
    code = cli.main(args)
    assert code == 0, capsys.readouterr().err
    assert "path.bag (the path as nav_msgs/Path on /path, frame odom)" in capsys.readouterr().out
    back, yaw, frame = ros.read_path_bag(path_bag)
    csv = np.loadtxt(out / "path.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(back, csv[:, :3])
    np.testing.assert_allclose(np.degrees(yaw), csv[:, 3], atol=1e-9)
    assert frame == "odom"
    ev = json.loads((out / "evaluation.json").read_text())
    assert ev["terrain"]["spec"] == str(path)
    # The path bag is never overwritten: refused before planning.
    code = cli.main(args)
    assert code == 2 and "exists already" in capsys.readouterr().err
    # A missing topic: a bad argument (exit 2), the bag's topics named.
    code = cli.main(["plan", "--terrain", str(path), "--topic", "/map", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "--terrain" in err and "no topic '/map'" in err and "/velodyne_points" in err


def test_reproduce_and_view_take_the_bag_options(tmp_path):
    from roughplan import cli, reproduce

    args = cli.build_parser().parse_args(["reproduce", "--terrain", "run.bag", "--topic", "/map", "--layer", "z"])
    assert (args.topic, args.layer, args.message) == ("/map", "z", None)
    cfg = reproduce.Config.make(out=str(tmp_path), terrain="run.bag", source=cli.source_options(args))
    assert "--topic /map --layer z" in cfg.command()
    args = cli.build_parser().parse_args(["view", "--terrain", "run2", "--topic", "/c", "--message", "-1"])
    assert cli.source_options(args) == {"topic": "/c", "message": -1}


def test_hostile_pointcloud2_headers_are_refused_with_the_reason():
    store = bf.store_for(2)
    pf = store.types["sensor_msgs/msg/PointField"]

    def msg(**change):
        m = bf.cloud(store, 2, cloud_points(12, 10))
        for k, v in change.items():
            setattr(m, k, v)
        return m

    cases = [
        (msg(point_step=0), r"field x \(offset 0, 4 bytes\) does not fit in point_step 0"),
        (msg(width=10**9, row_step=16 * 10**9), r"160 data bytes, but 1 rows of 1000000000 points"),
        (msg(row_step=8), r"row_step 8 is shorter than width 10 x point_step 16"),
        (msg(fields=[pf(name="x", offset=0, datatype=9, count=1), pf(name="y", offset=4, datatype=7, count=1),
                     pf(name="z", offset=8, datatype=7, count=1)]), r"field x has datatype 9"),
        (msg(fields=[pf(name="x", offset=0, datatype=7, count=0), pf(name="y", offset=4, datatype=7, count=1),
                     pf(name="z", offset=8, datatype=7, count=1)]), r"field x has count 0"),
        (msg(fields=[pf(name="x", offset=14, datatype=7, count=1), pf(name="y", offset=4, datatype=7, count=1),
                     pf(name="z", offset=8, datatype=7, count=1)]), r"field x \(offset 14, 4 bytes\) does not fit"),
    ]
    for m, pattern in cases:
        with pytest.raises(ValueError, match=pattern):
            ros.pointcloud2_xyz(m, "hostile")
    # An empty cloud is no points, not an error.
    assert ros.pointcloud2_xyz(msg(width=0, row_step=0, data=np.zeros(0, np.uint8))).shape == (0, 3)
