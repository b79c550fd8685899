"""ROS bags in and out: point clouds and elevation maps from a robot's log, the planned path back.

Needs the optional extra ``roughplan[ros]`` (the pure-Python ``rosbags`` package; no ROS install).
ROS 1 bags (``.bag`` files, ``#ROSBAG V2.0``) and ROS 2 bags (a folder with ``metadata.yaml``
and ``.db3`` or ``.mcap`` storage, or one such storage file) are read alike.

* :func:`read_bag` reads ``sensor_msgs/msg/PointCloud2`` (x, y, z in any field order, datatype,
  point step and byte order) or ``grid_map_msgs/msg/GridMap`` (one layer, column- or row-major,
  circular-buffer start indices) from one topic. ``Terrain.from_file("run.bag", topic=...)``
  calls it and bins or processes the result like any other file.
* :func:`write_path_bag` writes a planned path as ``nav_msgs/msg/Path`` to a new bag.

Bad input raises :class:`ValueError` naming the bag, the topic and what was wrong; a missing
bag :class:`FileNotFoundError`; a missing ``rosbags`` an :class:`ImportError` saying what to
install.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import shutil
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Tuple, Union

import numpy as np

from roughplan.geo import headings_deg

POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
GRID_MAP = "grid_map_msgs/msg/GridMap"
PATH = "nav_msgs/msg/Path"
#: The message types a terrain can be read from.
TERRAIN_TYPES = (POINTCLOUD2, GRID_MAP)

PathLike = Union[str, "os.PathLike[str]"]

_INSTALL = "pip install 'roughplan[ros]'"

# grid_map_msgs is not among rosbags' built-in types. Its definitions (the package's .msg files):
# in ROS 1 the header sits in GridMapInfo, in ROS 2 in GridMap itself.
_GRID_MAP_ROS1 = {
    "grid_map_msgs/msg/GridMapInfo": (
        "Header header\nfloat64 resolution\nfloat64 length_x\nfloat64 length_y\ngeometry_msgs/Pose pose\n"
    ),
    "grid_map_msgs/msg/GridMap": (
        "grid_map_msgs/GridMapInfo info\nstring[] layers\nstring[] basic_layers\n"
        "std_msgs/Float32MultiArray[] data\nuint16 outer_start_index\nuint16 inner_start_index\n"
    ),
}
_GRID_MAP_ROS2 = {
    "grid_map_msgs/msg/GridMapInfo": (
        "float64 resolution\nfloat64 length_x\nfloat64 length_y\ngeometry_msgs/Pose pose\n"
    ),
    "grid_map_msgs/msg/GridMap": (
        "std_msgs/Header header\ngrid_map_msgs/GridMapInfo info\nstring[] layers\nstring[] basic_layers\n"
        "std_msgs/Float32MultiArray[] data\nuint16 outer_start_index\nuint16 inner_start_index\n"
    ),
}

# sensor_msgs/PointField datatypes and their numpy codes.
_POINT_FIELD_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _rosbags() -> Any:
    try:
        import rosbags  # noqa: F401
        import rosbags.highlevel  # noqa: F401
        import rosbags.rosbag1  # noqa: F401
        import rosbags.rosbag2  # noqa: F401
        import rosbags.typesys  # noqa: F401
    except ImportError as e:
        raise ImportError(f"ROS bags need the rosbags package, which is not installed: {_INSTALL}") from e
    return rosbags


def typestore(ros: int = 2) -> Any:
    """A rosbags typestore of ROS 1 (Noetic) or ROS 2 (the latest) types, with
    ``grid_map_msgs/msg/GridMap`` and ``GridMapInfo`` of that ROS version registered."""
    if ros not in (1, 2):
        raise ValueError(f"ros must be 1 or 2, got {ros!r}")
    _rosbags()
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros == 1 else Stores.LATEST)
    types: Dict[str, Any] = {}
    for name, text in (_GRID_MAP_ROS1 if ros == 1 else _GRID_MAP_ROS2).items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


# --------------------------------------------------------------------------- recognising bags


def bag_kind(path: PathLike) -> int:
    """1 for a ROS 1 bag, 2 for a ROS 2 bag (a folder with ``metadata.yaml``, or one ``.db3`` /
    ``.mcap`` storage file), recognised by content. Anything else is a :class:`ValueError` that
    says what the path holds; a missing path :class:`FileNotFoundError`."""
    p = Path(path)
    if p.is_dir():
        if (p / "metadata.yaml").is_file():
            return 2
        raise ValueError(f"{p}: a folder without metadata.yaml is not a ROS 2 bag")
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file or folder")
    if not p.is_file():
        raise ValueError(f"{p}: not a regular file or a ROS 2 bag folder")
    with open(p, "rb") as f:
        head = f.read(16)
    ext = p.suffix
    if head.startswith(b"#ROSBAG V2.0"):
        kind, name, want = 1, "ROS 1 bag", ".bag"
    elif head.startswith(b"#ROSBAG V"):
        version = head[len(b"#ROSBAG V"):].split(b"\n")[0].decode("ascii", "replace")
        raise ValueError(f"{p}: a ROS 1 bag of format version {version}; only version 2.0 is read")
    elif head.startswith(b"\x89MCAP"):
        kind, name, want = 2, "MCAP", ".mcap"
    elif head.startswith(b"SQLite format 3\0"):
        kind, name, want = 2, "SQLite (ROS 2 bag)", ".db3"
    else:
        raise ValueError(
            f"{p}: byte offset 0: not a ROS bag (it starts with {head[:12]!r}; a ROS 1 bag starts with "
            f"'#ROSBAG V2.0', a ROS 2 bag is a folder with metadata.yaml or a .db3 / .mcap file)"
        )
    if ext != want:
        said = {".bag": "ROS 1 bag", ".mcap": "MCAP", ".db3": "SQLite (ROS 2 bag)"}.get(ext.lower())
        if said and ext.lower() != want:
            raise ValueError(f"{p}: byte offset 0: the extension {ext} says {said} but the content is {name}; "
                             f"rename the file or check it")
        raise ValueError(f"{p}: the content is a {name}, which the bag reader opens by its extension: "
                         f"rename the file to end in {want}")
    return kind


# --------------------------------------------------------------------------- reading


@contextlib.contextmanager
def _open(path: Path) -> Iterator[Any]:
    """An open rosbags ``AnyReader`` on ``path``, its errors as :class:`ValueError` naming it."""
    kind = bag_kind(path)
    _rosbags()
    from rosbags.highlevel import AnyReader

    reader = AnyReader([path], default_typestore=typestore(kind))
    try:
        reader.open()
    except Exception as e:  # rosbags raises its own errors, sqlite3's and struct's for damaged files
        raise ValueError(f"{path}: cannot read the ROS {kind} bag ({_reason(e)}): is it truncated or damaged?") from e
    try:
        yield reader
    finally:
        with contextlib.suppress(Exception):
            reader.close()


def _reason(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def topics(path: PathLike) -> Dict[str, Tuple[str, int]]:
    """The bag's topics: ``{topic: (message type, message count)}``."""
    p = Path(path)
    with _open(p) as reader:
        out: Dict[str, Tuple[str, int]] = {}
        for c in reader.connections:
            msgtype, n = out.get(c.topic, (c.msgtype, 0))
            out[c.topic] = (msgtype, n + c.msgcount)
        return out


def _describe(found: Dict[str, Tuple[str, int]]) -> str:
    if not found:
        return "the bag has no topics"
    return "the bag has " + ", ".join(f"{t} ({m}, {n} messages)" for t, (m, n) in sorted(found.items()))


def _choose_topic(path: Path, reader: Any, topic: Optional[str]) -> Tuple[str, str, List[Any]]:
    found: Dict[str, Tuple[str, int]] = {}
    for c in reader.connections:
        _, n = found.get(c.topic, (c.msgtype, 0))
        found[c.topic] = (c.msgtype, n + c.msgcount)
    if topic is not None:
        if topic not in found:
            raise ValueError(f"{path}: no topic {topic!r}; {_describe(found)}")
        msgtype = found[topic][0]
        if msgtype not in TERRAIN_TYPES:
            raise ValueError(f"{path}: topic {topic!r} holds {msgtype}; a terrain is read from "
                             f"{' or '.join(TERRAIN_TYPES)}")
    else:
        usable = sorted(t for t, (m, _) in found.items() if m in TERRAIN_TYPES)
        if not usable:
            raise ValueError(f"{path}: no {' or '.join(TERRAIN_TYPES)} topic; {_describe(found)}")
        if len(usable) > 1:
            raise ValueError(f"{path}: several topics hold terrain ({', '.join(usable)}): choose one with topic=")
        topic = usable[0]
        msgtype = found[topic][0]
    connections = [c for c in reader.connections if c.topic == topic]
    return topic, msgtype, connections


def _messages(path: Path, reader: Any, topic: str, connections: List[Any], message: Optional[int]) -> List[Any]:
    """The topic's messages in time order, deserialised: all of them, or the one at index
    ``message`` (negative counts from the end)."""
    total = sum(c.msgcount for c in connections)
    if total == 0:
        raise ValueError(f"{path}: topic {topic!r} has no messages")
    if message is not None:
        if isinstance(message, bool) or not isinstance(message, (int, np.integer)):
            raise ValueError(f"message must be a whole number (an index into the topic's messages), got {message!r}")
        if not -total <= message < total:
            raise ValueError(f"{path}: message {message} is out of range: topic {topic!r} has {total} messages "
                             f"(0..{total - 1}, or -1 for the last)")
        wanted: Optional[int] = message % total
    else:
        wanted = None
    out = []
    try:
        for i, (c, _, raw) in enumerate(reader.messages(connections=connections)):
            if wanted is not None and i != wanted:
                continue
            try:
                out.append(reader.deserialize(raw, c.msgtype))
            except Exception as e:
                raise ValueError(f"{path}: topic {topic!r}, message {i}: cannot decode the {c.msgtype} "
                                 f"({_reason(e)})") from e
            if wanted is not None:
                break
    except ValueError:
        raise
    except Exception as e:
        raise ValueError(f"{path}: topic {topic!r}: cannot read the messages ({_reason(e)}): is the bag "
                         f"truncated or damaged?") from e
    if wanted is not None and not out:
        raise ValueError(f"{path}: topic {topic!r}: message {message} could not be read (the bag holds fewer "
                         f"messages than its index says: truncated?)")
    return out


def pointcloud2_xyz(msg: Any, where: str = "PointCloud2") -> np.ndarray:
    """The x, y, z of every point of a ``sensor_msgs/msg/PointCloud2`` message as an (N, 3)
    float64 array, NaN points included (``height * width`` rows, in the message's order).

    The fields may come in any order and at any offsets within ``point_step``, as any of the
    eight PointField datatypes, big- or little-endian; rows may be padded (``row_step``); a
    field with ``count`` > 1 gives its first element. The bytes are decoded at once through a
    numpy structured dtype. ``where`` names the message in errors."""
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in "xyz" if n not in fields]
    if missing:
        have = ", ".join(f.name for f in msg.fields) or "none"
        raise ValueError(f"{where}: no {', '.join(missing)} field (the fields are {have})")
    step, width, height, row_step = int(msg.point_step), int(msg.width), int(msg.height), int(msg.row_step)
    order = ">" if msg.is_bigendian else "<"
    formats, offsets = [], []
    for name in "xyz":
        f = fields[name]
        code = _POINT_FIELD_TYPES.get(int(f.datatype))
        if code is None:
            raise ValueError(f"{where}: field {name} has datatype {f.datatype}; expected a PointField type 1..8 "
                             f"(INT8 .. FLOAT64)")
        if int(f.count) < 1:
            raise ValueError(f"{where}: field {name} has count {f.count}; expected at least 1")
        size = np.dtype(code).itemsize
        if int(f.offset) + size > step:
            raise ValueError(f"{where}: field {name} (offset {f.offset}, {size} bytes) does not fit in "
                             f"point_step {step}")
        formats.append(order + code)
        offsets.append(int(f.offset))
    n = width * height
    raw = msg.data
    if isinstance(raw, (bytes, bytearray, memoryview)):
        data = np.frombuffer(raw, dtype=np.uint8)
    else:
        data = np.asarray(raw, dtype=np.uint8).reshape(-1)
    if n == 0:
        return np.empty((0, 3))
    if row_step < width * step:
        raise ValueError(f"{where}: row_step {row_step} is shorter than width {width} x point_step {step}")
    need = (height - 1) * row_step + width * step
    if data.size < need:
        raise ValueError(f"{where}: {data.size} data bytes, but {height} rows of {width} points "
                         f"(point_step {step}, row_step {row_step}) need {need}")
    if row_step != width * step and height > 1:
        # Padded rows: keep the first width * point_step bytes of each row.
        padded = np.zeros(height * row_step, dtype=np.uint8)
        k = min(data.size, padded.size)
        padded[:k] = data[:k]
        data = padded.reshape(height, row_step)[:, : width * step].reshape(-1)
    dtype = np.dtype({"names": ["x", "y", "z"], "formats": formats, "offsets": offsets, "itemsize": step})
    rec = np.frombuffer(np.ascontiguousarray(data[: n * step]).tobytes(), dtype=dtype, count=n)
    return np.column_stack([rec["x"].astype(np.float64), rec["y"].astype(np.float64),
                            rec["z"].astype(np.float64)])


def _grid_frame(msg: Any) -> str:
    header = getattr(msg, "header", None) or getattr(msg.info, "header", None)
    return str(header.frame_id) if header is not None else ""


def grid_map_heights(msg: Any, layer: str = "elevation",
                     where: str = "GridMap") -> Tuple[np.ndarray, float, Tuple[float, float]]:
    """One layer of a ``grid_map_msgs/msg/GridMap`` as ``(heights, resolution, origin)`` in the
    form of ``Terrain.from_heights``: ``heights[iy, ix]`` at ``(origin[0] + ix * r, origin[1] +
    iy * r)``, NaN where the map has no data.

    grid_map's conventions: the matrix has ``length_x / r`` rows along x and ``length_y / r``
    columns along y, index (0, 0) at the corner of largest x and y; its data is column-major
    (or row-major when the layout's first dimension is labelled ``row_index``); the circular
    buffer's storage starts at row ``outer_start_index``, column ``inner_start_index``; the
    pose's position is the map's centre. A pose with a rotation is refused."""
    info = msg.info
    r = float(info.resolution)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"{where}: resolution {r}; expected a positive number of metres")
    lx, ly = float(info.length_x), float(info.length_y)
    nx, ny = round(lx / r), round(ly / r)
    if not (math.isfinite(lx) and math.isfinite(ly)) or abs(nx * r - lx) > 1e-6 * max(r, lx) \
            or abs(ny * r - ly) > 1e-6 * max(r, ly):
        raise ValueError(f"{where}: length {lx} x {ly} m is not a whole number of {r} m cells")
    if nx < 2 or ny < 2:
        raise ValueError(f"{where}: the map is {nx} x {ny} cells; a terrain needs at least 2 x 2")
    q = info.pose.orientation
    quat = (float(q.x), float(q.y), float(q.z), float(q.w))
    if quat != (0.0, 0.0, 0.0, 0.0) and not (max(abs(v) for v in quat[:3]) <= 1e-9 and abs(abs(quat[3]) - 1) <= 1e-9):
        raise ValueError(f"{where}: the map's pose is rotated (orientation {quat}); grid_map maps are "
                         f"axis-aligned with their frame: expected the identity quaternion")
    layers = [str(name) for name in msg.layers]
    if layer not in layers:
        raise ValueError(f"{where}: no layer {layer!r}; the layers are {', '.join(layers) or 'none'} "
                         f"(choose one with layer=)")
    k = layers.index(layer)
    if k >= len(msg.data):
        raise ValueError(f"{where}: layer {layer!r} is number {k} but the message holds {len(msg.data)} data arrays")
    array = msg.data[k]
    values = np.asarray(array.data, dtype=np.float32).reshape(-1)
    dims = list(array.layout.dim)
    row_major = False
    if dims:
        if len(dims) != 2:
            raise ValueError(f"{where}: layer {layer!r} has {len(dims)} layout dimensions; expected 2")
        labels = (str(dims[0].label), str(dims[1].label))
        row_major = labels[0] == "row_index"
        outer, inner = (nx, ny) if row_major else (ny, nx)
        if (int(dims[0].size), int(dims[1].size)) != (outer, inner):
            raise ValueError(f"{where}: layer {layer!r} has layout {labels[0] or '?'} {dims[0].size} x "
                             f"{labels[1] or '?'} {dims[1].size}, but the map is {nx} x {ny} cells "
                             f"({lx} x {ly} m at {r} m)")
    start = int(array.layout.data_offset)
    if values.size < start + nx * ny:
        raise ValueError(f"{where}: layer {layer!r} holds {values.size} values (data_offset {start}); the "
                         f"{nx} x {ny} map needs {start + nx * ny}")
    v = values[start: start + nx * ny].astype(np.float64)
    # m[i, j]: storage row i (along -x), column j (along -y).
    m = v.reshape(nx, ny) if row_major else v.reshape(ny, nx).T
    s0, s1 = int(msg.outer_start_index), int(msg.inner_start_index)
    if not (0 <= s0 < nx and 0 <= s1 < ny):
        raise ValueError(f"{where}: start index ({s0}, {s1}) is outside the {nx} x {ny} map")
    # Unwrapped index u = (storage - start) mod size, so unwrapped[u] = storage[(u + start) mod size].
    unwrapped = np.roll(m, (-s0, -s1), axis=(0, 1))
    # Unwrapped (i, j) lies at x = cx + lx/2 - r/2 - i r, y = cy + ly/2 - r/2 - j r: flip both
    # axes for increasing x and y, and transpose to rows along y.
    heights = np.ascontiguousarray(unwrapped[::-1, ::-1].T)
    cx, cy = float(info.pose.position.x), float(info.pose.position.y)
    origin = (cx - lx / 2 + r / 2, cy - ly / 2 + r / 2)
    return heights, r, origin


def read_bag(path: PathLike, *, topic: Optional[str] = None, message: Optional[int] = None,
             layer: Optional[str] = None) -> Dict[str, Any]:
    """Reads a terrain from a ROS bag: the ``topic`` (default: the bag's only PointCloud2 or
    GridMap topic), all its messages or the one at index ``message`` (-1: the last).

    Returns a dict with ``kind`` ("points" or "grid"), ``topic``, ``msgtype``, ``frame_id``,
    ``messages`` (how many were used) and:

    * for PointCloud2: ``points``, an (N, 3) float64 array of every message's points merged,
      without the NaN / infinite ones (``dropped`` counts them). Merged messages must share one
      frame_id (no transforms are applied).
    * for GridMap: ``heights``, ``resolution``, ``origin`` as :func:`grid_map_heights` gives them
      for ``layer`` (default "elevation"), from the one message chosen, by default the last
      (the latest map).
    """
    p = Path(path)
    with _open(p) as reader:
        topic, msgtype, connections = _choose_topic(p, reader, topic)
        if layer is not None and msgtype != GRID_MAP:
            raise ValueError(f"layer applies to GridMap topics; {topic!r} holds {msgtype}")
        if msgtype == GRID_MAP and message is None:
            message = -1
        msgs = _messages(p, reader, topic, connections, message)
    out: Dict[str, Any] = {"topic": topic, "msgtype": msgtype, "messages": len(msgs)}
    if msgtype == GRID_MAP:
        where = f"{p}: topic {topic!r}"
        heights, r, origin = grid_map_heights(msgs[0], layer or "elevation", where)
        out.update(kind="grid", heights=heights, resolution=r, origin=origin, frame_id=_grid_frame(msgs[0]),
                   layer=layer or "elevation")
        return out
    frames = list(dict.fromkeys(str(m.header.frame_id) for m in msgs))
    if len(frames) > 1:
        raise ValueError(f"{p}: topic {topic!r}: the clouds are in different frames ({', '.join(map(repr, frames))}); "
                         f"roughplan applies no transforms: choose one message with message=")
    parts = []
    first = 0 if message is None else int(message) % max(sum(c.msgcount for c in connections), 1)
    for i, m in enumerate(msgs):
        parts.append(pointcloud2_xyz(m, f"{p}: topic {topic!r}, message {first + i}"))
    xyz = np.concatenate(parts) if parts else np.empty((0, 3))
    finite = np.isfinite(xyz).all(axis=1)
    out.update(kind="points", points=np.ascontiguousarray(xyz[finite]), dropped=int((~finite).sum()),
               frame_id=frames[0] if frames else "")
    if not finite.any():
        raise ValueError(f"{p}: topic {topic!r}: no point with finite x, y, z in {len(msgs)} message(s) "
                         f"({xyz.shape[0]} points)")
    return out


# What Terrain.from_file read from bags lately, so the command line can name the frame of the
# terrain it planned on without reading the bag twice.
_RECENT: "OrderedDict[Tuple[str, Optional[str], Optional[int], Optional[str]], Dict[str, Any]]" = OrderedDict()


def _terrain_source(path: str, topic: Optional[str], message: Optional[int],
                    layer: Optional[str]) -> Tuple[Any, ...]:
    """For ``Terrain.from_file``: ``("points", xyz)`` or ``("grid", heights, resolution, origin)``,
    NaN / infinite points kept so that the terrain counts them in ``dropped_points``."""
    d = read_bag(path, topic=topic, message=message, layer=layer)
    info = {k: v for k, v in d.items() if k not in ("points", "heights")}
    key = (os.path.abspath(path), topic, message, layer)
    _RECENT[key] = info
    while len(_RECENT) > 8:
        _RECENT.popitem(last=False)
    if d["kind"] == "grid":
        return ("grid", d["heights"], d["resolution"], d["origin"])
    pts = d["points"]
    if d["dropped"]:
        pts = np.concatenate([pts, np.full((d["dropped"], 3), np.nan)])
    return ("points", pts)


def source_info(path: PathLike, *, topic: Optional[str] = None, message: Optional[int] = None,
                layer: Optional[str] = None) -> Dict[str, Any]:
    """What :func:`read_bag` says about a bag's terrain (topic, msgtype, frame_id, messages, ...)
    without the data; from the last ``Terrain.from_file`` of the same bag when there was one."""
    key = (os.path.abspath(os.fspath(path)), topic, message, layer)
    if key in _RECENT:
        return dict(_RECENT[key])
    d = read_bag(path, topic=topic, message=message, layer=layer)
    return {k: v for k, v in d.items() if k not in ("points", "heights")}


def is_bag(path: PathLike) -> bool:
    """True when ``path`` looks like a ROS bag: a folder with ``metadata.yaml``, or a file that
    starts with a bag's, MCAP's or SQLite's signature or ends in .bag, .mcap or .db3."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    if p.suffix.lower() in (".bag", ".mcap", ".db3"):
        return True
    try:
        with open(p, "rb") as f:
            head = f.read(16)
    except OSError:
        return False
    return head.startswith((b"#ROSBAG V", b"\x89MCAP", b"SQLite format 3\0"))


# --------------------------------------------------------------------------- writing

_counter = itertools.count()


def path_message(path_xyz: Any, *, frame_id: str = "map", stamp: Optional[float] = None, ros: int = 2,
                 store: Any = None) -> Any:
    """A ``nav_msgs/msg/Path`` message of the path's vertices: one PoseStamped per vertex at
    (x, y, z) (z = 0 for an (N, 2) path), oriented by the yaw of travel (the direction of the
    segment leaving the vertex, as in path.csv's heading) as the quaternion (0, 0, sin(yaw/2),
    cos(yaw/2)); every header has ``frame_id`` and ``stamp`` (seconds, default now)."""
    p = np.asarray(path_xyz, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3) or len(p) == 0:
        raise ValueError(f"path must be an (N, 2) or (N, 3) array of vertices with N >= 1, got shape {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("path has a NaN or infinite coordinate")
    if not isinstance(frame_id, str) or not frame_id:
        raise ValueError(f"frame_id must be a non-empty string, got {frame_id!r}")
    t = time.time() if stamp is None else float(stamp)
    if not (math.isfinite(t) and 0 <= t < 2**32):
        raise ValueError(f"stamp must be seconds since 1970 in [0, 2^32), got {stamp!r}")
    store = store or typestore(ros)
    types = store.types
    sec = int(math.floor(t))
    nanosec = min(int(round((t - sec) * 1e9)), 999_999_999)
    stamp_msg = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def header(seq: int) -> Any:
        if ros == 1:
            return types["std_msgs/msg/Header"](seq=seq, stamp=stamp_msg, frame_id=frame_id)
        return types["std_msgs/msg/Header"](stamp=stamp_msg, frame_id=frame_id)

    yaw = np.radians(headings_deg(p))
    z = p[:, 2] if p.shape[1] > 2 else np.zeros(len(p))
    point, quat = types["geometry_msgs/msg/Point"], types["geometry_msgs/msg/Quaternion"]
    pose, stamped = types["geometry_msgs/msg/Pose"], types["geometry_msgs/msg/PoseStamped"]
    poses = [
        stamped(header=header(i), pose=pose(
            position=point(x=float(p[i, 0]), y=float(p[i, 1]), z=float(z[i])),
            orientation=quat(x=0.0, y=0.0, z=math.sin(yaw[i] / 2), w=math.cos(yaw[i] / 2))))
        for i in range(len(p))
    ]
    return types[PATH](header=header(0), poses=poses)


def write_path_bag(out: PathLike, path_xyz: Any, *, topic: str = "/path", frame_id: str = "map",
                   stamp: Optional[float] = None, storage: str = "sqlite3") -> str:
    """Writes a planned path as one ``nav_msgs/msg/Path`` message (see :func:`path_message`) on
    ``topic`` to a new bag: a ROS 1 bag when ``out`` ends in ``.bag``, else a ROS 2 bag folder
    with ``storage`` "sqlite3" (.db3) or "mcap". An existing ``out`` is never overwritten
    (:class:`FileExistsError`); the bag appears complete or not at all. Returns ``out``."""
    target = Path(out)
    ros = 1 if target.suffix.lower() == ".bag" else 2
    if target.suffix.lower() in (".db3", ".mcap"):
        raise ValueError(f"{target}: a ROS 2 bag is a folder; give the folder's name (without {target.suffix}) "
                         f"and storage='{'mcap' if target.suffix.lower() == '.mcap' else 'sqlite3'}'")
    if storage not in ("sqlite3", "mcap"):
        raise ValueError(f"storage must be 'sqlite3' or 'mcap', got {storage!r}")
    if not isinstance(topic, str) or not topic.startswith("/"):
        raise ValueError(f"topic must be a ROS topic name starting with '/', got {topic!r}")
    if os.path.lexists(target):
        raise FileExistsError(f"{target} exists already: roughplan does not overwrite it; choose a new name")
    _rosbags()
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    store = typestore(ros)
    msg = path_message(path_xyz, frame_id=frame_id, stamp=stamp, ros=ros, store=store)
    raw = store.serialize_ros1(msg, PATH) if ros == 1 else store.serialize_cdr(msg, PATH)
    t = msg.header.stamp
    timestamp = int(t.sec) * 1_000_000_000 + int(t.nanosec)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"cannot write {target}: the folder {parent} does not exist")
    scratch = parent / f".{target.name}.{os.getpid()}-{next(_counter)}.tmp"
    scratch.mkdir()
    try:
        inner = scratch / target.name
        if ros == 1:
            w1 = Writer1(inner)
            w1.open()
            try:
                c1 = w1.add_connection(topic, PATH, typestore=store)
                w1.write(c1, timestamp, raw)
            finally:
                w1.close()
        else:
            plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
            w2 = Writer2(inner, version=9, storage_plugin=plugin)
            w2.open()
            try:
                c2 = w2.add_connection(topic, PATH, typestore=store)
                w2.write(c2, timestamp, raw)
            finally:
                w2.close()
        if os.path.lexists(target):
            raise FileExistsError(f"{target} appeared while the bag was written: roughplan does not overwrite it")
        os.rename(inner, target)
    except OSError as e:
        if isinstance(e, FileExistsError):
            raise
        raise OSError(e.errno, f"cannot write {target}: {e.strerror or e}; nothing was written there") from e
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return str(out)


def read_path_bag(path: PathLike, *, topic: Optional[str] = None) -> Tuple[np.ndarray, np.ndarray, str]:
    """Reads a ``nav_msgs/msg/Path`` back (the last message of ``topic``, default the only Path
    topic): ``(xyz (N, 3), yaw (N,) radians, frame_id)``."""
    p = Path(path)
    with _open(p) as reader:
        found = {c.topic: c.msgtype for c in reader.connections}
        if topic is None:
            paths = sorted(t for t, m in found.items() if m == PATH)
            if len(paths) != 1:
                raise ValueError(f"{p}: {'no' if not paths else 'several'} {PATH} topics "
                                 f"({', '.join(paths) or 'none'}): choose one with topic=")
            topic = paths[0]
        elif found.get(topic) != PATH:
            raise ValueError(f"{p}: no {PATH} topic {topic!r}; the topics are {', '.join(sorted(found)) or 'none'}")
        connections = [c for c in reader.connections if c.topic == topic]
        (msg,) = _messages(p, reader, topic, connections, -1)
    xyz = np.array([[q.pose.position.x, q.pose.position.y, q.pose.position.z] for q in msg.poses], dtype=float)
    yaw = np.array([2 * math.atan2(q.pose.orientation.z, q.pose.orientation.w) for q in msg.poses], dtype=float)
    return xyz.reshape(-1, 3), yaw, str(msg.header.frame_id)


__all__ = [
    "GRID_MAP",
    "PATH",
    "POINTCLOUD2",
    "TERRAIN_TYPES",
    "bag_kind",
    "grid_map_heights",
    "is_bag",
    "path_message",
    "pointcloud2_xyz",
    "read_bag",
    "read_path_bag",
    "source_info",
    "topics",
    "typestore",
    "write_path_bag",
]
