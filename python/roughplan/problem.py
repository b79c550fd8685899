"""A planning problem: the terrain (from a spec string), the start and goal, and the metric.

What the command line and :mod:`roughplan.reproduce` both need, as a library: terrain specs
(``synthetic:KIND`` or a point-cloud file) and their loading at a final resolution, the metric
objects for the metric names, the default start and goal of a terrain, and the check that a
point lies on known ground. Bad values raise :class:`ValueError` (a missing file:
:class:`FileNotFoundError`) naming the value and what was expected.

>>> from roughplan import problem
>>> t = problem.load_terrain("synthetic:hills", 0.5)
>>> start, goal = problem.default_query(t)
>>> problem.check_point(t, start, "start")
>>> problem.check_point(t, (100.0, 0.0), "goal")
Traceback (most recent call last):
...
ValueError: goal 100,0 is outside the terrain (x -20.00..20.00 m, y -20.00..20.00 m)
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Dict, Optional, Sequence, Tuple, Union, cast

import numpy as np

from roughplan._native import (
    Combined,
    Distance,
    Energy,
    HeightVariation,
    Limits,
    Robot,
    Slope,
    Terrain,
    Traversability,
)

#: The metric names (of the command line and of :func:`make_metric`).
METRICS = ("distance", "height", "slope", "combined", "energy", "traversability")
#: The planner names.
PLANNERS = ("dijkstra", "astar", "thetastar", "rrtstar")
#: The default terrain: the built-in synthetic motocross-like field.
DEFAULT_TERRAIN = "synthetic:motocross"
#: The default final grid resolution, metres (the paper's).
DEFAULT_RESOLUTION = 0.3
#: The default resampling step of the evaluator, metres.
DEFAULT_STEP = 0.1

#: The paper's preprocessing of a point cloud, for ``Terrain.from_file(path, **PAPER)``:
#: a 0.1 m grid of the highest point per node, harmonic filling of interior holes, the
#: zero-phase Butterworth low-pass (order 3, cutoff 0.8 of Nyquist) and decimation by 3 (0.3 m).
PAPER: Dict[str, Any] = {
    "resolution": 0.1,
    "aggregation": "max",
    "fill": "harmonic",
    "smoothing": "paper",
    "decimate": 3,
}

#: The preprocessing for real clouds, sparse and noisy (a SLAM map, a survey), for
#: ``Terrain.from_file(path, **CLEAN)``: statistical outlier removal (16 neighbours, 3 standard
#: deviations, as PCL's StatisticalOutlierRemoval), a binning step chosen from the point density
#: (``"auto"``: most nodes of the scanned area get a point), the median height per node, the
#: fill bounded by the data (a node is filled when known nodes within 1 m surround it in 6 of 8
#: sectors; unscanned areas stay unknown) and the paper's zero-phase Butterworth smoothing.
CLEAN: Dict[str, Any] = {
    "resolution": "auto",
    "outliers": "sor",
    "aggregation": "median",
    "fill": "bounded",
    "smoothing": "paper",
    "decimate": 1,
}

#: The preprocessing names of :func:`file_options` (and of ``--preprocess``).
PREPROCESS = ("paper", "clean", "none")

#: The paper's query on its motocross field (terrain frame, metres).
PAPER_START = (13.8, -4.1)
PAPER_GOAL = (-15.0, 1.25)

Point = Tuple[float, float]
Metric = Union[Distance, HeightVariation, Slope, Combined, Energy, Traversability]
#: A resolution: metres, or ``"auto"`` (chosen from the point density).
Resolution = Union[float, str]


class SparseTerrainWarning(UserWarning):
    """A point cloud too sparse for the grid: most of the grid's cells have no data."""


def file_options(resolution: Resolution, preprocess: str = "paper") -> Dict[str, Any]:
    """``Terrain.from_file`` keyword arguments that give a grid of final resolution ``resolution``
    (metres, or ``"auto"``: binned at a step chosen from the point density, not decimated).

    ``preprocess="paper"``: the paper's pipeline (:data:`PAPER`: highest point per cell,
    harmonic hole filling, zero-phase Butterworth), binning at 0.1 m and decimating by
    ``round(R / 0.1)`` when R is a whole multiple of 0.1 m (0.3 m: the paper's bin 0.1,
    decimate 3), else binning at R without decimation. ``"clean"``: :data:`CLEAN` (outlier
    removal, median per cell, bounded fill, Butterworth) binned at R. ``"none"``: highest point
    per cell of an R grid, no filling, no smoothing (cells without points stay unknown).
    """
    if not (resolution == "auto" or (isinstance(resolution, (int, float)) and not isinstance(resolution, bool)
                                      and resolution > 0)):
        raise ValueError(f"resolution must be 'auto' or a number of metres > 0, got {resolution!r}")
    if preprocess == "none":
        return {"resolution": resolution, "aggregation": "max"}
    if preprocess == "clean":
        return {**CLEAN, "resolution": resolution}
    if preprocess != "paper":
        raise ValueError(f"preprocess must be one of {', '.join(map(repr, PREPROCESS))}, got {preprocess!r}")
    if resolution == "auto":
        return {**PAPER, "resolution": "auto", "decimate": 1}
    assert not isinstance(resolution, str)
    base = float(PAPER["resolution"])
    k = round(resolution / base)
    if k >= 1 and abs(k * base - resolution) < 1e-6:
        return {**PAPER, "resolution": base, "decimate": int(k)}
    return {**PAPER, "resolution": resolution, "decimate": 1}


def is_synthetic(spec: Optional[str]) -> bool:
    """True for ``synthetic:KIND`` specs (and for ``None``, the default synthetic terrain)."""
    return (spec or DEFAULT_TERRAIN).startswith("synthetic:")


def load_terrain(spec: Optional[str], resolution: Optional[Resolution] = None, preprocess: str = "paper",
                 source: Optional[Dict[str, Any]] = None) -> Terrain:
    """Loads ``synthetic:KIND`` (default: the built-in motocross-like field) or a file (a point
    cloud, a DEM or a ROS bag, preprocessed by :func:`file_options`) at final resolution
    ``resolution`` (default 0.3 m; ``"auto"``: from the point density, see
    ``Terrain.point_density``; a synthetic terrain then has the default). A file whose grid is
    mostly unknown gives a :class:`SparseTerrainWarning` that says what to try."""
    spec = spec or DEFAULT_TERRAIN
    r: Resolution = resolution or DEFAULT_RESOLUTION
    if spec.startswith("synthetic:"):
        res = DEFAULT_RESOLUTION if r == "auto" else cast(float, r)
        return Terrain.synthetic(spec[len("synthetic:"):], resolution=res, seed=0)
    if not (os.path.isfile(spec) or os.path.isfile(os.path.join(spec, "metadata.yaml"))):
        raise FileNotFoundError(
            f"terrain {spec!r}: no such file (give a point cloud (.pcd/.ply/.xyz/.csv/.las/.laz), a GeoTIFF "
            f"DEM, a ROS bag (.bag, or a ROS 2 bag folder) or synthetic:KIND)"
        )
    # ``source``: options of the reader: LAS/LAZ filters (``classes``, ``returns``), a CRS
    # (``crs``), and for ROS bags ``topic``, ``message`` and ``layer``.
    terrain = Terrain.from_file(spec, **file_options(r, preprocess), **(source or {}))
    if terrain.known_fraction < 0.25:
        warnings.warn(sparse_message(terrain, r, preprocess), SparseTerrainWarning, stacklevel=2)
    return terrain


def sparse_message(terrain: Terrain, resolution: Resolution, preprocess: str) -> str:
    """What :func:`load_terrain` warns when most of a terrain's grid is unknown, with a hint
    that works: a coarser final resolution under the paper's preprocessing still bins at
    0.1 m (it only decimates), so the hint is the binning step chosen from the density."""
    known = f"only {100 * terrain.known_fraction:.0f}% of the grid's cells have data"
    binned = terrain.binning_resolution
    if resolution == "auto":
        return (f"{known} at the automatic resolution ({binned:g} m): the points cover a small part of "
                "their bounding box, or sparsely")
    step = f"{binned:g} m" if binned is not None else f"{resolution:g} m"
    why = (" (the paper's preprocessing bins at 0.1 m whatever the final resolution, and decimates)"
           if preprocess == "paper" and binned is not None and abs(binned - 0.1) < 1e-9 else "")
    return (f"{known}: the cloud is sparser than its {step} binning grid{why}; try resolution 'auto' "
            "(a binning step chosen from the point density) or the 'clean' preprocessing "
            "(--resolution auto, --preprocess clean)")


def check_point(terrain: Terrain, xy: Point, name: str) -> None:
    """Raises ValueError unless ``xy`` (called ``name`` in the message) lies on a known part
    of the terrain."""
    min_x, max_x, min_y, max_y = terrain.bounds
    x, y = xy
    if not (min_x <= x <= max_x and min_y <= y <= max_y):
        raise ValueError(
            f"{name} {x:g},{y:g} is outside the terrain (x {min_x:.2f}..{max_x:.2f} m, "
            f"y {min_y:.2f}..{max_y:.2f} m)"
        )
    if not np.isfinite(float(terrain.height([x, y], strict=False))):
        raise ValueError(f"{name} {x:g},{y:g} lies on a part of the terrain without data (unknown cells)")


def default_query(terrain: Terrain) -> Tuple[Point, Point]:
    """The paper's start and goal when both lie on the terrain (the paper's field and the
    built-in synthetic one), else two known points near either end of the longer axis.
    Raises ValueError when no point of the terrain has a height."""
    s, g = PAPER_START, PAPER_GOAL
    known = np.isfinite(np.asarray(terrain.height([s, g], strict=False), dtype=float))
    if known.all():
        return (float(s[0]), float(s[1])), (float(g[0]), float(g[1]))
    min_x, max_x, min_y, max_y = terrain.bounds
    cx, cy = 0.5 * (min_x + max_x), 0.5 * (min_y + max_y)
    if max_x - min_x >= max_y - min_y:
        wanted = [(min_x + 0.1 * (max_x - min_x), cy), (max_x - 0.1 * (max_x - min_x), cy)]
    else:
        wanted = [(cx, min_y + 0.1 * (max_y - min_y)), (cx, max_y - 0.1 * (max_y - min_y))]
    x, y = terrain.node_grid()
    xy = np.column_stack([x.ravel(), y.ravel()])
    ok = np.isfinite(np.asarray(terrain.height(xy, strict=False), dtype=float))
    if not ok.any():
        raise ValueError("no point of the terrain has a height (too few known cells); give a start and a goal "
                         "on known ground or a coarser resolution")
    kx, ky = xy[ok, 0], xy[ok, 1]
    out = []
    for wx, wy in wanted:
        i = int(np.argmin((kx - wx) ** 2 + (ky - wy) ** 2))
        out.append((float(kx[i]), float(ky[i])))
    return out[0], out[1]


def make_metric(
    name: str,
    planner: str,
    terrain: Terrain,
    weights: Optional[Sequence[float]] = None,
    limits: Optional[Limits] = None,
    robot: Optional[Robot] = None,
) -> Metric:
    """The metric object for a metric name (one of :data:`METRICS`) and a planner (one of
    :data:`PLANNERS`). RRT* and Lazy Theta* plan the height metric with the subsampled rule
    (their segments are long: the three-point rule would jump over relief); grid planners use the paper's
    three-point rule. The combined metric's scales are fixed for the terrain (under
    ``limits``), so an evaluator measures with the same scales the planner used; four
    ``weights`` add the traversability term. The traversability metric (and that term) is for
    ``robot``, else the robot of ``limits``, else the default robot."""
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r} (expected one of {', '.join(PLANNERS)})")
    if name == "distance":
        return Distance()
    if name == "height":
        return HeightVariation(rule="subsampled" if planner in ("rrtstar", "thetastar") else "three_point")
    if name == "slope":
        return Slope()
    if robot is None and limits is not None:
        robot = limits.robot
    if name == "combined":
        if weights is not None and len(weights) == 4:
            c = Combined(weights=weights, traversability=Traversability(robot=robot))
        else:
            c = Combined(weights=weights) if weights else Combined()
        return c.for_terrain(terrain, limits)
    if name == "traversability":
        return Traversability(robot=robot)
    if name == "energy":
        return Energy()
    raise ValueError(f"unknown metric {name!r} (expected one of {', '.join(METRICS)})")


__all__ = [
    "CLEAN",
    "DEFAULT_RESOLUTION",
    "DEFAULT_STEP",
    "DEFAULT_TERRAIN",
    "METRICS",
    "PAPER",
    "PAPER_GOAL",
    "PAPER_START",
    "PLANNERS",
    "PREPROCESS",
    "Resolution",
    "SparseTerrainWarning",
    "check_point",
    "default_query",
    "file_options",
    "is_synthetic",
    "load_terrain",
    "make_metric",
    "sparse_message",
]
