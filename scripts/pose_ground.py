#!/usr/bin/env python3
"""Which ground should the robot's pose rest on? Pose variants judged on a calibration run's
drives without simulating again.

    python3 scripts/pose_ground.py --check OUT/check.json [--variants bilinear,bicubic,...]

The outcomes of a ``roughplan traversability-check`` run's drives (driven or not) do not depend
on the pose model, so each variant's worst pose values are computed again for every drive by a
NumPy re-implementation of ``Robot::pose`` (the wheels as vertical discs on 7 samples of their
centre line, the chassis plane resting on the wheel centres, the step between neighbouring
wheels, the belly's clearance over a 7 x 5 grid; see docs/traversability.md), the limits are
chosen again on the training half by :func:`roughplan.traversability.choose_limits` (the
bound rule, ``path_precision=0.99``) and reported on the held-out half, and the Dijkstra
distance path under the blanket 35 degree slope limit (the paper's field, its start and goal)
is checked segment by segment against the choice.

Variants differ in the ground the wheels and the belly rest on (``bicubic``: the field's
bicubic patches; ``bilinear``: the nodes' bilinear interpolant, the model ``Terrain.pose``
uses; ``triangles``: the simulation's collider, two triangles a cell split along the diagonal
from node (ix + 1, iy) to (ix, iy + 1)), in samples across the wheel's width and in the belly's
grid.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

import roughplan as rp
from roughplan import traversability as tv

#: Along-track offsets of a wheel's samples, fractions of its radius (as ``Robot::pose``).
PATCH_ALONG = np.array([-0.9, -0.6, -0.3, 0.0, 0.3, 0.6, 0.9])
NEIGHBOURS = ((0, 1), (1, 2), (3, 4), (4, 5))
TRIPLES = list(itertools.combinations(range(6), 3))

#: name: (ground under the wheels, ground under the belly, offsets across the wheel as
#: fractions of half its width, belly grid)
VARIANTS: Dict[str, Dict[str, Any]] = {
    "bicubic": {"wheels": "bicubic", "belly": "bicubic"},
    "triangles": {"wheels": "triangles", "belly": "triangles"},
    "triangle wheels, bicubic belly": {"wheels": "triangles", "belly": "bicubic"},
    "bicubic wheels, triangle belly": {"wheels": "bicubic", "belly": "triangles"},
    "bicubic, wheel width": {"wheels": "bicubic", "belly": "bicubic", "across": (-1.0, 0.0, 1.0)},
    "bicubic, wheel width 0.6": {"wheels": "bicubic", "belly": "bicubic", "across": (-0.6, 0.0, 0.6)},
    "bicubic, belly 13 x 9": {"wheels": "bicubic", "belly": "bicubic", "belly_grid": (13, 9)},
    "triangles, wheel width": {"wheels": "triangles", "belly": "triangles", "across": (-1.0, 0.0, 1.0)},
    "bilinear": {"wheels": "bilinear", "belly": "bilinear"},
    "bilinear, wheel width": {"wheels": "bilinear", "belly": "bilinear", "across": (-1.0, 0.0, 1.0)},
    "bilinear, wheel width 0.6": {"wheels": "bilinear", "belly": "bilinear", "across": (-0.6, 0.0, 0.6)},
    "bilinear, belly 13 x 9": {"wheels": "bilinear", "belly": "bilinear", "belly_grid": (13, 9)},
}


class Ground:
    """Heights of one terrain under three interpolations of its nodes."""

    def __init__(self, terrain: rp.Terrain) -> None:
        self.terrain = terrain
        self.nodes = np.asarray(terrain.heights, float)
        self.res = terrain.resolution
        self.ox, self.oy = terrain.origin

    def height(self, xy: np.ndarray, kind: str) -> np.ndarray:
        xy = np.asarray(xy, float)
        if kind == "bicubic":
            return np.asarray(self.terrain.height(xy.reshape(-1, 2), strict=False)).reshape(xy.shape[:-1])
        ny, nx = self.nodes.shape
        gx, gy = (xy[..., 0] - self.ox) / self.res, (xy[..., 1] - self.oy) / self.res
        ix = np.clip(np.floor(gx).astype(int), 0, nx - 2)
        iy = np.clip(np.floor(gy).astype(int), 0, ny - 2)
        fx, fy = gx - ix, gy - iy
        h = self.nodes
        h00, h10, h01, h11 = h[iy, ix], h[iy, ix + 1], h[iy + 1, ix], h[iy + 1, ix + 1]
        if kind == "bilinear":
            a = (1 - fx) * h00 + fx * h10
            b = (1 - fx) * h01 + fx * h11
            return np.asarray((1 - fy) * a + fy * b)
        if kind == "triangles":
            lower = h00 + fx * (h10 - h00) + fy * (h01 - h00)
            upper = h11 + (1 - fx) * (h01 - h11) + (1 - fy) * (h10 - h11)
            return np.where(fx + fy <= 1, lower, upper)
        raise ValueError(f"ground {kind!r}: expected bicubic, bilinear or triangles")


def resting_plane(p: np.ndarray) -> np.ndarray:
    """``(N, 6, 3)`` wheel centres in the chassis frame -> ``(N, 3)`` planes ``a, b, c``
    (``z = a + b u + c v``): the lowest plane over the origin that no centre lies above, the
    least tilted among equals (``resting_plane`` in Rust)."""
    n = p.shape[0]
    tol = 1e-9 * np.maximum(1.0, np.abs(p).reshape(n, -1).max(axis=1))
    best = np.full((n, 3), np.nan)
    best[:, 0] = np.inf
    best_tilt = np.full(n, np.inf)

    def cross(s: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.asarray(s[:, 0] * t[:, 1] - s[:, 1] * t[:, 0])

    for i, j, k in TRIPLES:
        a, b, c = p[:, i], p[:, j], p[:, k]
        d1, d2, d3 = cross(a, b), cross(b, c), cross(c, a)
        t = 1e-12 * (abs(d1) + abs(d2) + abs(d3))
        holds = ((d1 >= -t) & (d2 >= -t) & (d3 >= -t)) | ((d1 <= t) & (d2 <= t) & (d3 <= t))
        du1, dv1, dz1 = (b - a).T
        du2, dv2, dz2 = (c - a).T
        det = du1 * dv2 - du2 * dv1
        scale = (abs(du1) + abs(dv1)) * (abs(du2) + abs(dv2))
        ok = holds & (abs(det) > 1e-9 * scale) & (scale > 0)
        det = np.where(ok, det, 1.0)
        pb = (dz1 * dv2 - dz2 * dv1) / det
        pc = (du1 * dz2 - du2 * dz1) / det
        pa = a[:, 2] - pb * a[:, 0] - pc * a[:, 1]
        plane_z = pa[:, None] + pb[:, None] * p[:, :, 0] + pc[:, None] * p[:, :, 1]
        ok &= ~(p[:, :, 2] > plane_z + tol[:, None]).any(axis=1)
        tilt = np.hypot(pb, pc)
        better = ok & ((pa < best[:, 0] - tol) | ((pa <= best[:, 0] + tol) & (tilt < best_tilt)))
        best[better] = np.stack([pa, pb, pc], 1)[better]
        best_tilt = np.where(better, tilt, best_tilt)
    if not np.isfinite(best).all():
        raise ArithmeticError("no resting plane found for some poses")
    return best


def poses(ground: Ground, xy: np.ndarray, yaw: np.ndarray, robot: rp.Robot,
          variant: Optional[Dict[str, Any]] = None) -> Dict[str, np.ndarray]:
    """Roll and pitch (degrees), step and clearance (m) of the poses at ``xy`` ``(N, 2)``
    heading ``yaw`` ``(N,)``, the wheels and belly on the variant's ground (default: the
    nodes' bilinear surface, the model of ``Terrain.pose``)."""
    v = {"wheels": "bilinear", "belly": "bilinear", **(variant or {})}
    xy = np.asarray(xy, float)
    yaw = np.broadcast_to(np.asarray(yaw, float), xy.shape[:1])
    n = xy.shape[0]
    r, w = robot.wheel_radius, robot.wheel_width
    hx, hy = 0.5 * robot.wheelbase, 0.5 * robot.track_width
    wheels = np.array([[hx, hy], [0, hy], [-hx, hy], [hx, -hy], [0, -hy], [-hx, -hy]])
    s, c = np.sin(yaw), np.cos(yaw)

    def world(u: np.ndarray, q: np.ndarray) -> np.ndarray:
        shape = (n,) + (1,) * u.ndim
        cs, sn = c.reshape(shape), s.reshape(shape)
        x = xy[:, 0].reshape(shape) + u * cs - q * sn
        y = xy[:, 1].reshape(shape) + u * sn + q * cs
        return np.stack(np.broadcast_arrays(x, y), -1)

    across = np.asarray(v.get("across", (0.0,)), float)
    u = wheels[:, 0][:, None, None] + PATCH_ALONG[None, :, None] * r + 0.0 * across
    q = wheels[:, 1][:, None, None] + 0.0 * PATCH_ALONG[None, :, None] + across * 0.5 * w
    lift = np.sqrt(r * r - (PATCH_ALONG * r) ** 2)[None, None, :, None]
    z = (ground.height(world(u, q), v["wheels"]) + lift).max(axis=(2, 3))
    plane = resting_plane(np.concatenate([np.broadcast_to(wheels, (n, 6, 2)), z[..., None]], -1))
    a, b, cc = plane.T
    gaps = a[:, None] + b[:, None] * wheels[:, 0] + cc[:, None] * wheels[:, 1] - z
    step = np.max([np.abs(gaps[:, i] - gaps[:, j]) for i, j in NEIGHBOURS], axis=0)
    tilt_cos = 1.0 / np.sqrt(1.0 + b * b + cc * cc)
    na, nc = v.get("belly_grid", (7, 5))
    bu, bv = np.meshgrid(robot.chassis_length * (np.arange(na) / (na - 1) - 0.5),
                         robot.chassis_width * (np.arange(nc) / (nc - 1) - 0.5), indexing="ij")
    bottom = (a[:, None, None] + b[:, None, None] * bu + cc[:, None, None] * bv
              + ((robot.ground_clearance - r) / tilt_cos)[:, None, None])
    clearance = ((bottom - ground.height(world(bu, bv), v["belly"]))
                 * tilt_cos[:, None, None]).reshape(n, -1).min(axis=1)
    return {"roll_deg": np.degrees(np.arctan(cc / np.sqrt(1.0 + b * b))),
            "pitch_deg": np.degrees(np.arctan(b)), "step": step, "clearance": clearance}


def polyline_features(ground: Ground, robot: rp.Robot, points: np.ndarray,
                      variant: Optional[Dict[str, Any]] = None) -> Dict[str, float]:
    """The worst pose values over a polyline's segments, each at its own heading, at the
    planners' pose spacing (:func:`roughplan.traversability.polyline_features`)."""
    pts: List[np.ndarray] = []
    yaws: List[np.ndarray] = []
    for a, b in zip(points[:-1], points[1:]):
        if float(np.hypot(*(b - a))) == 0.0:
            continue
        p, yaw = tv.pose_points(robot, a, b)
        pts.append(p)
        yaws.append(np.full(len(p), yaw))
    o = poses(ground, np.vstack(pts), np.concatenate(yaws), robot, variant)
    return {"max_roll_deg": float(np.max(np.abs(o["roll_deg"]))),
            "max_pitch_up_deg": float(max(0.0, np.max(o["pitch_deg"]))),
            "max_pitch_down_deg": float(max(0.0, np.max(-o["pitch_deg"]))),
            "max_step": float(np.max(o["step"])),
            "min_clearance": float(np.min(o["clearance"]))}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", required=True, help="a check.json of roughplan traversability-check")
    ap.add_argument("--field", default=tv.PAPER_FIELD, help="the paper's point cloud (default %(default)s)")
    ap.add_argument("--variants", help="comma-separated names (default: all of " + ", ".join(VARIANTS) + ")")
    args = ap.parse_args(argv)
    names = args.variants.split(",") if args.variants else list(VARIANTS)
    unknown = [x for x in names if x not in VARIANTS]
    if unknown:
        print(f"pose_ground.py: unknown variant(s) {unknown}; expected some of {list(VARIANTS)}", file=sys.stderr)
        return 2
    with open(args.check) as fh:
        data = json.load(fh)
    robot = rp.Robot(**{k: v for k, v in data["given"].items()})
    grounds: Dict[str, Ground] = {}

    def ground_of(name: str) -> Ground:
        if name not in grounds:
            grounds[name] = Ground(tv._load(name if name.startswith("synthetic:") else args.field, 0.3))
        return grounds[name]

    path35 = None
    if os.path.isfile(args.field):
        field = ground_of("paper field").terrain
        path35 = np.asarray(rp.dijkstra(field, rp.PAPER_START, rp.PAPER_GOAL,
                                        limits=rp.Limits(max_slope=35.0)).path)[:, :2]
    print("| pose variant | chosen: roll, pitch up, pitch down, step, clearance | TP | FP | FN | TN | "
          "precision | recall | 35 deg path segments refused |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in names:
        v = VARIANTS[name]
        drives = []
        for d in data["drives"]:
            pts = np.asarray(d["points"] if d["points"] is not None else [d["start"], d["end"]], float)
            f = polyline_features(ground_of(d["terrain"]), robot, pts, v)
            within = {s: d[f"within_slope_{int(s)}"] for s in tv.SLOPE_LIMITS}
            drives.append(tv.Drive(d["terrain"], tuple(d["start"]), tuple(d["end"]), d["outcome"], f,
                                   within, d["train"], d["kind"], d["points"], d["round"]))
        chosen = tv.choose_limits([d for d in drives if d.train], robot, path_precision=0.99)
        held = [d for d in drives if not d.train]
        h = tv.Confusion.of(np.array([tv.keeps_limits(d.features, chosen) for d in held]),
                            np.array([d.driven for d in held]))
        refused = "n/a"
        if path35 is not None:
            g = ground_of("paper field")
            refused = str(sum(not tv.keeps_limits(polyline_features(g, robot, np.array([a, b]), v), chosen)
                              for a, b in zip(path35[:-1], path35[1:])))
        print(f"| {name} | {chosen.max_roll_deg:g}, {chosen.max_pitch_up_deg:g}, {chosen.max_pitch_down_deg:g} deg, "
              f"{chosen.max_step:g} m, {chosen.min_clearance:g} m | {h.tp} | {h.fp} | {h.fn} | {h.tn} | "
              f"{100 * h.precision:.1f} % | {100 * h.recall:.1f} % | {refused} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
