"""Writes the ROS bags the tests read: PointCloud2 messages packed point by point with
``struct`` (an encoder independent of the reader's numpy dtypes) and GridMap messages laid out
cell by cell from grid_map's own index formulas, through rosbags' writers."""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Any, Callable, Iterable, List, Sequence, Tuple

import numpy as np

from roughplan import ros

# PointField datatype -> struct code.
STRUCT = {1: "b", 2: "B", 3: "h", 4: "H", 5: "i", 6: "I", 7: "f", 8: "d"}
FLOAT32, FLOAT64, INT32, UINT16 = 7, 8, 5, 4

#: x, y, z float32 at 0, 4, 8 in a 16-byte point: what most drivers publish.
STANDARD = (("x", FLOAT32, 0), ("y", FLOAT32, 4), ("z", FLOAT32, 8))


def header(store: Any, ros_version: int, frame: str, stamp: int = 0) -> Any:
    t = store.types
    time = t["builtin_interfaces/msg/Time"](sec=stamp, nanosec=0)
    if ros_version == 1:
        return t["std_msgs/msg/Header"](seq=0, stamp=time, frame_id=frame)
    return t["std_msgs/msg/Header"](stamp=time, frame_id=frame)


def cloud(store: Any, ros_version: int, xyz: np.ndarray, *, fields: Sequence[Tuple[str, int, int]] = STANDARD,
          point_step: int = 16, bigendian: bool = False, height: int = 1, row_pad: int = 0,
          frame: str = "map", filler: float = 7.0) -> Any:
    """A PointCloud2 of ``xyz`` ((N, 3), N divisible by ``height``) with the given fields
    (name, datatype, offset); fields other than x, y, z hold ``filler``."""
    n = len(xyz)
    width = n // height
    assert width * height == n
    row_step = width * point_step + row_pad
    buf = bytearray(height * row_step)
    order = ">" if bigendian else "<"
    for k in range(n):
        r, c = divmod(k, width)
        base = r * row_step + c * point_step
        for name, datatype, offset in fields:
            v = float(xyz[k, "xyz".index(name)]) if name in ("x", "y", "z") else filler
            code = STRUCT[datatype]
            struct.pack_into(order + code, buf, base + offset, v if code in "fd" else int(v))
    t = store.types
    pf = t["sensor_msgs/msg/PointField"]
    return t[ros.POINTCLOUD2](
        header=header(store, ros_version, frame), height=height, width=width,
        fields=[pf(name=name, offset=off, datatype=dt, count=1) for name, dt, off in fields],
        is_bigendian=bigendian, point_step=point_step, row_step=row_step,
        data=np.frombuffer(bytes(buf), dtype=np.uint8), is_dense=bool(np.isfinite(xyz).all()))


def grid_map(store: Any, ros_version: int, value: Callable[[float, float], float], *, nx: int, ny: int,
             resolution: float, centre: Tuple[float, float], start: Tuple[int, int] = (0, 0),
             layers: Sequence[str] = ("elevation",), row_major: bool = False, frame: str = "map",
             orientation: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)) -> Any:
    """A GridMap of nx cells along x by ny along y whose layer k holds ``value(x, y) + k`` at
    every cell's centre, the position of storage cell (row r, column c) computed as grid_map
    does: unwrapped i = (r - start[0]) mod nx, x = cx + lx/2 - r/2 - i * res (likewise y)."""
    lx, ly = nx * resolution, ny * resolution
    m = np.empty((nx, ny), dtype=np.float32)
    for r in range(nx):
        for c in range(ny):
            i = (r - start[0]) % nx
            j = (c - start[1]) % ny
            x = centre[0] + lx / 2 - resolution / 2 - i * resolution
            y = centre[1] + ly / 2 - resolution / 2 - j * resolution
            m[r, c] = value(x, y)
    t = store.types
    dim = t["std_msgs/msg/MultiArrayDimension"]
    arrays = []
    for k in range(len(layers)):
        v = m + np.float32(k)
        if row_major:
            layout = [dim(label="row_index", size=nx, stride=nx * ny), dim(label="column_index", size=ny, stride=ny)]
            flat = v.reshape(-1)  # C order: row by row
        else:
            layout = [dim(label="column_index", size=ny, stride=nx * ny), dim(label="row_index", size=nx, stride=nx)]
            flat = v.T.reshape(-1)  # column by column
        arrays.append(t["std_msgs/msg/Float32MultiArray"](
            layout=t["std_msgs/msg/MultiArrayLayout"](dim=layout, data_offset=0), data=flat.astype(np.float32)))
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=centre[0], y=centre[1], z=0.0),
        orientation=t["geometry_msgs/msg/Quaternion"](x=orientation[0], y=orientation[1], z=orientation[2],
                                                       w=orientation[3]))
    info_args = dict(resolution=resolution, length_x=lx, length_y=ly, pose=pose)
    if ros_version == 1:
        info = t["grid_map_msgs/msg/GridMapInfo"](header=header(store, 1, frame), **info_args)
        return t[ros.GRID_MAP](info=info, layers=list(layers), basic_layers=[], data=arrays,
                               outer_start_index=start[0], inner_start_index=start[1])
    info = t["grid_map_msgs/msg/GridMapInfo"](**info_args)
    return t[ros.GRID_MAP](header=header(store, 2, frame), info=info, layers=list(layers), basic_layers=[],
                           data=arrays, outer_start_index=start[0], inner_start_index=start[1])


def string(store: Any, text: str) -> Any:
    return store.types["std_msgs/msg/String"](data=text)


def write(path: Path, messages: Iterable[Tuple[str, str, Any]], *, storage: str = "sqlite3") -> Path:
    """Writes (topic, msgtype, message) triples to a new bag: ROS 1 for a .bag path, else a ROS 2
    folder of ``storage``. The messages must come from :func:`store_for` of that version."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    ros_version = version_of(path)
    store = store_for(ros_version)
    items: List[Tuple[str, str, Any]] = list(messages)
    if ros_version == 1:
        w1 = Writer1(path)
        w1.open()
        conns1: dict = {}
        for k, (topic, msgtype, msg) in enumerate(items):
            if topic not in conns1:
                conns1[topic] = w1.add_connection(topic, msgtype, typestore=store)
            w1.write(conns1[topic], (k + 1) * 1000, store.serialize_ros1(msg, msgtype))
        w1.close()
        return path
    w2 = Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3)
    w2.open()
    conns2: dict = {}
    for k, (topic, msgtype, msg) in enumerate(items):
        if topic not in conns2:
            conns2[topic] = w2.add_connection(topic, msgtype, typestore=store)
        w2.write(conns2[topic], (k + 1) * 1000, store.serialize_cdr(msg, msgtype))
    w2.close()
    return path


_STORES: dict = {}


def store_for(ros_version: int) -> Any:
    if ros_version not in _STORES:
        _STORES[ros_version] = ros.typestore(ros_version)
    return _STORES[ros_version]


def version_of(path: Path) -> int:
    return 1 if Path(path).suffix == ".bag" else 2


#: (file name, storage) of the three kinds of bag the tests write.
KINDS = [("run.bag", "sqlite3"), ("run2", "sqlite3"), ("run_mcap", "mcap")]


def yaw_of(q: Any) -> float:
    return 2 * math.atan2(q.z, q.w)
