"""Experiments at scale: planner sweeps from a TOML spec, run in this process or on Dask, stored
job by job in a SQLite database with OMPL's benchmark schema, with OMPL-format text logs and
Planner Arena-style plots.

>>> import roughplan.bench as bench
>>> spec = bench.parse_spec('''
... name = "doc"
... seeds = [0]
... metrics = ["distance"]
... [[terrains]]
... name = "slope"
... synthetic = "incline:10"
... size = [8.0, 8.0]
... resolution = 0.5
... [queries]
... pairs = [[[1.0, 1.0], [7.0, 7.0]]]
... [[planners]]
... type = "dijkstra"
... ''')
>>> len(bench.expand(spec))
1
>>> [r["solved"] for r in bench.run(spec, progress=False)]
[True]

A spec lists terrains, queries, planners with parameter grids, metrics, limits and seeds; the
run is their cross product (see ``docs/bench.md`` for the format). Every job has a key, a hash
of everything that decides its result (terrain, query, planner, parameters, metric, limits,
seed); a finished job is committed to the database at once, in one transaction, so a rerun of
the same spec skips the jobs already stored, and a run killed at any moment loses no finished
job and stores none twice.

Engines: the default runs the jobs on a pool of threads in this process (the native planners
release the GIL); ``dask="local:N"`` starts a Dask ``LocalCluster`` of N worker processes;
``dask="tcp://HOST:8786"`` uses a running cluster. Each terrain goes to each worker once
(scattered with ``broadcast=True`` and built once per worker), and every engine builds it
from the same heights, so costs and paths are identical, bit for bit, whatever the engine.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import itertools
import json
import logging
import math
import os
import platform
import socket
import sqlite3
import sys
import threading
import time
import uuid
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

import roughplan
from roughplan._native import Terrain
from roughplan.problem import file_options, make_metric

if sys.version_info >= (3, 11):
    import tomllib as _toml
else:  # pragma: no cover - exercised on Python 3.9 and 3.10
    import tomli as _toml


class SpecError(ValueError):
    """A spec that cannot be run: the message names the entry, the value and what was expected."""


#: Planner types a spec may list.
PLANNER_TYPES = ("dijkstra", "astar", "theta_star", "rrt_star")
#: Metric names a spec may list.
METRIC_NAMES = ("distance", "height", "slope", "combined", "energy", "traversability")
#: RRT* parameters a spec may set (each a value or a list of values: a grid axis).
RRT_STAR_PARAMS = ("iterations", "informed", "goal_bias", "goal_radius", "steer_length", "gamma", "radius")
#: Progress samples stored per RRT* run (the best cost every ``iterations / N`` iterations).
PROGRESS_SAMPLES = 100

#: OMPL's planner status enum (``ompl::base::PlannerStatus``), in its order.
STATUS_VALUES = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
)
STATUS_TIMEOUT = 4
STATUS_EXACT = 6
STATUS_INFEASIBLE = 9

#: Per-run properties as OMPL's logs name them (``name TYPE``); the database column is the
#: name with spaces replaced by ``_``, as ``ompl_benchmark_statistics.py`` makes it. The first
#: ones are OMPL's standard fields, the rest are this library's (every evaluator column).
RUN_PROPERTIES: Tuple[Tuple[str, str], ...] = (
    ("time", "REAL"),
    ("status", "ENUM"),
    ("solved", "BOOLEAN"),
    ("approximate solution", "BOOLEAN"),
    ("solution length", "REAL"),
    ("solution segments", "INTEGER"),
    ("graph states", "INTEGER"),
    ("graph motions", "INTEGER"),
    ("cost", "REAL"),
    ("best cost", "REAL"),
    ("nodes expanded", "INTEGER"),
    ("iterations", "INTEGER"),
    ("seed", "INTEGER"),
    ("metric", "TEXT"),
    ("evaluated cost", "REAL"),
    ("distance", "REAL"),
    ("planar length", "REAL"),
    ("height variation", "REAL"),
    ("inclination deg", "REAL"),
    ("max slope deg", "REAL"),
    ("energy j", "REAL"),
    ("samples", "INTEGER"),
    ("wall time", "REAL"),
    ("job key", "TEXT"),
)
#: Progress properties of RRT* runs, as OMPL's RRT* reports them (``time`` first).
PROGRESS_PROPERTIES: Tuple[Tuple[str, str], ...] = (("time", "REAL"), ("iterations", "INTEGER"),
                                                    ("best cost", "REAL"))
#: Experiment properties (extra columns of ``experiments``).
EXPERIMENT_PROPERTIES: Tuple[Tuple[str, str], ...] = (
    ("experiment_key", "TEXT"),
    ("terrain", "TEXT"),
    ("start_x", "REAL"),
    ("start_y", "REAL"),
    ("goal_x", "REAL"),
    ("goal_y", "REAL"),
)


def column(name: str) -> str:
    """The database column of an OMPL property name (``"solution length"`` -> ``solution_length``)."""
    return "_".join(name.split())


RUN_COLUMNS: Tuple[str, ...] = tuple(column(n) for n, _ in RUN_PROPERTIES)


# --------------------------------------------------------------------------- the spec


@dataclasses.dataclass(frozen=True)
class TerrainSpec:
    """One terrain of a spec: synthetic (kind, size, resolution, seed) or a point-cloud file."""

    name: str
    params: Tuple[Tuple[str, Any], ...]  # canonical, sorted; decides the heights

    @property
    def key(self) -> str:
        return _hash({"terrain": dict(self.params)})

    def describe(self) -> str:
        return json.dumps(dict(self.params), sort_keys=True, separators=(",", ":"))


@dataclasses.dataclass(frozen=True)
class MetricSpec:
    name: str
    params: Tuple[Tuple[str, Any], ...] = ()

    @property
    def label(self) -> str:
        if not self.params:
            return self.name
        return f"{self.name}(" + ",".join(f"{k}={_fmt(v)}" for k, v in self.params) + ")"


@dataclasses.dataclass(frozen=True)
class PlannerSpec:
    type: str
    params: Tuple[Tuple[str, Any], ...] = ()  # one point of the grid, sorted

    def label(self, metric: MetricSpec) -> str:
        p = dict(self.params)
        name = self.type + ("_informed" if p.get("informed") else "")
        rest = [f"{k}={_fmt(v)}" for k, v in self.params if k != "informed"]
        return f"{name}[{metric.label}]" + (" " + " ".join(rest) if rest else "")


@dataclasses.dataclass(frozen=True)
class Spec:
    """A parsed spec: the lists whose cross product is the run."""

    name: str
    terrains: Tuple[TerrainSpec, ...]
    queries: Mapping[str, Any]  # the top-level [queries] table
    terrain_queries: Mapping[str, Mapping[str, Any]]  # per-terrain [terrains.queries]
    planners: Tuple[PlannerSpec, ...]
    metrics: Tuple[MetricSpec, ...]
    seeds: Tuple[int, ...]
    max_slope: Optional[float] = None
    no_go: Tuple[Tuple[Tuple[float, float], ...], ...] = ()
    time_limit: Optional[float] = None
    step: float = 0.1
    text: str = ""
    #: The robot whose limits every planner keeps (``[limits] robot``): every field of
    #: ``roughplan.Robot``, sorted, the defaults filled in; None for a point robot.
    robot: Optional[Tuple[Tuple[str, float], ...]] = None


@dataclasses.dataclass(frozen=True)
class Job:
    """One planner run: everything that decides its result, and where it is stored."""

    key: str
    experiment: str
    experiment_key: str
    terrain: TerrainSpec
    start: Tuple[float, float]
    goal: Tuple[float, float]
    planner: PlannerSpec
    metric: MetricSpec
    seed: int
    max_slope: Optional[float]
    no_go: Tuple[Tuple[Tuple[float, float], ...], ...]
    time_limit: Optional[float]
    step: float
    robot: Optional[Tuple[Tuple[str, float], ...]] = None

    @property
    def config_name(self) -> str:
        return self.planner.label(self.metric)

    @property
    def config_settings(self) -> str:
        """OMPL's settings text: each common property line ``k = v`` followed by ``;``."""
        return "".join(f"{k} = {v}\n;" for k, v in self.common_properties())

    def common_properties(self) -> List[Tuple[str, str]]:
        props = [("planner", self.planner.type), ("metric", self.metric.label)]
        props += [(k, _fmt(v)) for k, v in self.planner.params]
        return sorted(props)


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _hash(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def load_spec(path: Union[str, "os.PathLike[str]"]) -> Spec:
    """Reads and checks a spec file (TOML)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise OSError(f"cannot read the spec {os.fspath(path)!r}: {e.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(f"the spec {os.fspath(path)!r} is not UTF-8 text") from None
    return parse_spec(text, source=os.fspath(path))


def parse_spec(text: str, source: str = "spec") -> Spec:
    """Parses and checks a spec given as TOML text."""
    try:
        d = _toml.loads(text)
    except _toml.TOMLDecodeError as e:
        raise SpecError(f"{source}: not valid TOML: {e}") from None
    known = {"name", "seeds", "runs", "metrics", "step", "limits", "terrains", "queries", "planners"}
    _no_unknown(d, known, source)
    name = d.get("name", "bench")
    # No whitespace: OMPL's log reader takes an experiment name's last word.
    if not isinstance(name, str) or not name or any(c.isspace() or c in ";/" for c in name):
        raise SpecError(f"{source}: name must be a non-empty string without spaces, ';' or '/', got {name!r}")

    if "seeds" in d and "runs" in d:
        raise SpecError(f"{source}: give seeds = [...] or runs = N, not both")
    if "seeds" in d:
        seeds = d["seeds"]
        if not isinstance(seeds, list) or not seeds or not all(_is_count(s) for s in seeds):
            raise SpecError(f"{source}: seeds must be a non-empty list of integers >= 0, got {seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise SpecError(f"{source}: seeds must not repeat, got {seeds!r}")
        seed_list = tuple(int(s) for s in seeds)
    else:
        runs = d.get("runs", 1)
        if not _is_count(runs) or runs < 1:
            raise SpecError(f"{source}: runs must be an integer >= 1, got {runs!r}")
        seed_list = tuple(range(int(runs)))

    step = d.get("step", 0.1)
    if not _is_number(step) or not step > 0:
        raise SpecError(f"{source}: step (the evaluator's resampling step, metres) must be > 0, got {step!r}")

    limits = d.get("limits", {})
    if not isinstance(limits, dict):
        raise SpecError(f"{source}: [limits] must be a table, got {limits!r}")
    _no_unknown(limits, {"max_slope", "no_go", "time_limit", "robot"}, f"{source} [limits]")
    max_slope = limits.get("max_slope")
    if max_slope is not None and (not _is_number(max_slope) or not 0 < max_slope < 90):
        raise SpecError(f"{source}: limits.max_slope must be an angle in degrees in (0, 90), got {max_slope!r}")
    time_limit = limits.get("time_limit")
    if time_limit is not None and (not _is_number(time_limit) or not time_limit > 0):
        raise SpecError(f"{source}: limits.time_limit must be a number of seconds > 0, got {time_limit!r}")
    no_go = tuple(_polygon(p, f"{source}: limits.no_go[{i}]") for i, p in enumerate(limits.get("no_go", [])))
    robot = _robot(limits.get("robot", False), f"{source}: limits.robot")

    metrics = d.get("metrics", ["distance"])
    if not isinstance(metrics, list) or not metrics:
        raise SpecError(f"{source}: metrics must be a non-empty list, got {metrics!r}")
    metric_specs = tuple(_metric(m, f"{source}: metrics[{i}]") for i, m in enumerate(metrics))
    if len(set(metric_specs)) != len(metric_specs):
        raise SpecError(f"{source}: metrics must not repeat, got {metrics!r}")

    terrains = d.get("terrains")
    if not isinstance(terrains, list) or not terrains:
        raise SpecError(f"{source}: at least one [[terrains]] entry is needed")
    terrain_specs: List[TerrainSpec] = []
    terrain_queries: Dict[str, Mapping[str, Any]] = {}
    for i, t in enumerate(terrains):
        for ts in _terrains(t, f"{source}: terrains[{i}]"):
            if any(o.name == ts.name for o in terrain_specs):
                raise SpecError(f"{source}: terrains[{i}]: the name {ts.name!r} is used twice")
            terrain_specs.append(ts)
            if "queries" in t:
                terrain_queries[ts.name] = _queries(t["queries"], f"{source}: terrains[{i}].queries")
    queries = d.get("queries")
    if queries is not None:
        queries = _queries(queries, f"{source}: [queries]")
    for ts in terrain_specs:
        if queries is None and ts.name not in terrain_queries:
            raise SpecError(f"{source}: terrain {ts.name!r} has no queries (give [queries] or its own queries)")

    planners = d.get("planners")
    if not isinstance(planners, list) or not planners:
        raise SpecError(f"{source}: at least one [[planners]] entry is needed")
    planner_specs: List[PlannerSpec] = []
    for i, p in enumerate(planners):
        for ps in _planners(p, f"{source}: planners[{i}]"):
            if ps not in planner_specs:
                planner_specs.append(ps)

    return Spec(
        name=name,
        terrains=tuple(terrain_specs),
        queries=queries or {},
        terrain_queries=terrain_queries,
        planners=tuple(planner_specs),
        metrics=metric_specs,
        seeds=seed_list,
        max_slope=None if max_slope is None else float(max_slope),
        no_go=no_go,
        time_limit=None if time_limit is None else float(time_limit),
        step=float(step),
        text=text,
        robot=robot,
    )


def _robot(v: Any, where: str) -> Optional[Tuple[Tuple[str, float], ...]]:
    """``[limits] robot``: false (a point robot), true (the default robot) or a table of
    ``roughplan.Robot`` fields; returns every field of the robot, sorted."""
    if v is False:
        return None
    if v is True:
        fields: Dict[str, Any] = {}
    elif isinstance(v, dict):
        fields = v
        bad = [k for k, x in v.items() if isinstance(x, bool) or not _is_number(x)]
        if bad:
            raise SpecError(f"{where}.{bad[0]} must be a number, got {v[bad[0]]!r}")
    else:
        raise SpecError(f"{where} must be true, false or a table of robot fields (e.g. max_step = 0.1), got {v!r}")
    try:
        r = roughplan.Robot(**fields)
    except TypeError:
        known = sorted(roughplan.Robot().to_dict())
        unknown = sorted(set(fields) - set(known))
        raise SpecError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))} "
                        f"(expected some of {', '.join(known)})") from None
    except ValueError as e:
        raise SpecError(f"{where}: {e}") from None
    return tuple(sorted(r.to_dict().items()))


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**63


def _no_unknown(d: Mapping[str, Any], known: Iterable[str], where: str) -> None:
    extra = sorted(set(d) - set(known))
    if extra:
        raise SpecError(f"{where}: unknown key(s) {', '.join(map(repr, extra))} (expected {', '.join(sorted(known))})")


def _point(p: Any, where: str) -> Tuple[float, float]:
    if not (isinstance(p, list) and len(p) == 2 and all(_is_number(v) for v in p)):
        raise SpecError(f"{where}: expected a point [x, y] of two finite numbers, got {p!r}")
    return (float(p[0]), float(p[1]))


def _polygon(p: Any, where: str) -> Tuple[Tuple[float, float], ...]:
    if not isinstance(p, list) or len(p) < 3:
        raise SpecError(f"{where}: expected a polygon of at least 3 points [[x, y], ...], got {p!r}")
    return tuple(_point(q, where) for q in p)


def _as_list(v: Any) -> List[Any]:
    return v if isinstance(v, list) else [v]


def _metric(m: Any, where: str) -> MetricSpec:
    if isinstance(m, str):
        m = {"name": m}
    if not isinstance(m, dict) or "name" not in m:
        raise SpecError(f"{where}: expected a metric name or {{ name = ..., ... }}, got {m!r}")
    name = m["name"]
    if name not in METRIC_NAMES:
        raise SpecError(f"{where}: unknown metric {name!r} (expected one of {', '.join(METRIC_NAMES)})")
    allowed = {"combined": {"weights"}, "energy": {"mass", "gravity", "rolling_resistance"}}.get(name, set())
    _no_unknown(m, {"name"} | allowed, where)
    params: List[Tuple[str, Any]] = []
    for k in sorted(allowed & set(m)):
        v = m[k]
        if k == "weights":
            if not (isinstance(v, list) and len(v) in (3, 4) and all(_is_number(w) and w > 0 for w in v)
                    and abs(sum(v) - 1.0) <= 1e-6):
                raise SpecError(f"{where}: weights must be three numbers > 0 summing to 1 (distance, height, "
                                f"slope), or four with the traversability term's, got {v!r}")
            params.append((k, tuple(float(w) for w in v)))
        else:
            if not _is_number(v) or not v > 0:
                raise SpecError(f"{where}: {k} must be a number > 0, got {v!r}")
            params.append((k, float(v)))
    return MetricSpec(name, tuple(params))


def _terrains(t: Any, where: str) -> List[TerrainSpec]:
    if not isinstance(t, dict):
        raise SpecError(f"{where}: expected a table, got {t!r}")
    _no_unknown(t, {"name", "synthetic", "file", "size", "resolution", "seed", "preprocess",
                    "interpolation", "queries"}, where)
    if ("synthetic" in t) == ("file" in t):
        raise SpecError(f"{where}: give exactly one of synthetic = \"KIND\" or file = \"PATH\"")
    interpolation = t.get("interpolation", "bicubic")
    if interpolation not in ("bicubic", "bilinear"):
        raise SpecError(f"{where}: interpolation must be \"bicubic\" or \"bilinear\", got {interpolation!r}")
    resolutions = _as_list(t.get("resolution", 0.3))
    if not resolutions or not all(_is_number(r) and r > 0 for r in resolutions):
        raise SpecError(f"{where}: resolution must be a number > 0 or a list of them, got {t.get('resolution')!r}")
    out = []
    for r in resolutions:
        params: Dict[str, Any] = {"resolution": float(r), "interpolation": interpolation}
        if "synthetic" in t:
            kind = t["synthetic"]
            if not isinstance(kind, str):
                raise SpecError(f"{where}: synthetic must be a kind name, got {kind!r}")
            _no_unknown(t, {"name", "synthetic", "size", "resolution", "seed", "interpolation", "queries"}, where)
            seed = t.get("seed", 0)
            if not _is_count(seed):
                raise SpecError(f"{where}: seed must be an integer >= 0, got {seed!r}")
            params.update(synthetic=kind, seed=int(seed))
            if "size" in t:
                params["size"] = list(_point(t["size"], f"{where}: size"))
            name = t.get("name", kind)
        else:
            path = t["file"]
            if not isinstance(path, str) or not path:
                raise SpecError(f"{where}: file must be a path, got {path!r}")
            _no_unknown(t, {"name", "file", "resolution", "preprocess", "interpolation", "queries"}, where)
            preprocess = t.get("preprocess", "paper")
            if preprocess not in ("paper", "none"):
                raise SpecError(f"{where}: preprocess must be \"paper\" or \"none\", got {preprocess!r}")
            params.update(file=path, preprocess=preprocess)
            name = t.get("name", os.path.splitext(os.path.basename(path))[0])
        if not isinstance(name, str) or not name or any(c.isspace() or c in ";/" for c in name):
            raise SpecError(f"{where}: name must be a non-empty string without spaces, ';' or '/', got {name!r}")
        if len(resolutions) > 1:
            name = f"{name}@{_fmt(float(r))}"
        out.append(TerrainSpec(name, tuple(sorted(params.items()))))
    return out


def _queries(q: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(q, dict):
        raise SpecError(f"{where}: expected a table with pairs and/or random, got {q!r}")
    _no_unknown(q, {"pairs", "random", "min_distance", "seed"}, where)
    pairs = q.get("pairs", [])
    if not isinstance(pairs, list):
        raise SpecError(f"{where}: pairs must be a list of [[sx, sy], [gx, gy]], got {pairs!r}")
    checked = []
    for i, p in enumerate(pairs):
        if not (isinstance(p, list) and len(p) == 2):
            raise SpecError(f"{where}: pairs[{i}] must be [[sx, sy], [gx, gy]], got {p!r}")
        checked.append((_point(p[0], f"{where}: pairs[{i}] start"), _point(p[1], f"{where}: pairs[{i}] goal")))
    n = q.get("random", 0)
    if not _is_count(n):
        raise SpecError(f"{where}: random must be a number of pairs >= 0, got {n!r}")
    min_distance = q.get("min_distance", 0.0)
    if not _is_number(min_distance) or min_distance < 0:
        raise SpecError(f"{where}: min_distance must be a number of metres >= 0, got {min_distance!r}")
    seed = q.get("seed", 0)
    if not _is_count(seed):
        raise SpecError(f"{where}: seed must be an integer >= 0, got {seed!r}")
    if not checked and n == 0:
        raise SpecError(f"{where}: no queries: give pairs = [...] or random = N")
    return {"pairs": checked, "random": int(n), "min_distance": float(min_distance), "seed": int(seed)}


def _planners(p: Any, where: str) -> List[PlannerSpec]:
    if not isinstance(p, dict) or "type" not in p:
        raise SpecError(f"{where}: expected a table with type = one of {', '.join(PLANNER_TYPES)}, got {p!r}")
    kind = p["type"]
    if kind not in PLANNER_TYPES:
        raise SpecError(f"{where}: unknown planner type {kind!r} (expected one of {', '.join(PLANNER_TYPES)})")
    allowed = RRT_STAR_PARAMS if kind == "rrt_star" else ()
    _no_unknown(p, {"type", *allowed}, where)
    axes: List[Tuple[str, List[Any]]] = []
    for k in sorted(set(p) - {"type"}):
        values = _as_list(p[k])
        if not values:
            raise SpecError(f"{where}: {k} must not be an empty list")
        for v in values:
            _check_param(k, v, where)
        axes.append((k, [bool(v) if k == "informed" else (int(v) if k == "iterations" else float(v))
                         for v in values]))
    out = []
    for combo in itertools.product(*[vals for _, vals in axes]):
        out.append(PlannerSpec(kind, tuple(sorted(zip([k for k, _ in axes], combo)))))
    return out


def _check_param(k: str, v: Any, where: str) -> None:
    if k == "informed":
        ok = isinstance(v, bool)
        expected = "true or false"
    elif k == "iterations":
        ok = _is_count(v) and v >= 1
        expected = "an integer >= 1"
    elif k == "goal_bias":
        ok = _is_number(v) and 0 <= v <= 1
        expected = "a number in [0, 1]"
    else:
        ok = _is_number(v) and v > 0
        expected = "a number > 0"
    if not ok:
        raise SpecError(f"{where}: {k} must be {expected} (or a list of them), got {v!r}")


# --------------------------------------------------------------------------- terrains


@dataclasses.dataclass(frozen=True)
class TerrainData:
    """What a worker needs to build a terrain: its heights and grid. Every engine builds the
    terrain from this, so every engine plans on the same heightfield."""

    key: str
    heights: np.ndarray
    resolution: float
    origin: Tuple[float, float]
    interpolation: str


def terrain_data(spec: TerrainSpec) -> TerrainData:
    """Builds a spec's terrain (synthetic, or a file read and preprocessed) and returns its grid."""
    p = dict(spec.params)
    r = float(p["resolution"])
    interp = str(p["interpolation"])
    try:
        if "synthetic" in p:
            size = tuple(p["size"]) if "size" in p else None
            t = Terrain.synthetic(p["synthetic"], size=size, resolution=r, seed=p["seed"], interpolation=interp)
        else:
            if not os.path.isfile(p["file"]):
                raise OSError(f"terrain {spec.name!r}: no such file {p['file']!r}")
            t = Terrain.from_file(p["file"], interpolation=interp, **file_options(r, p["preprocess"]))
    except ValueError as e:
        raise SpecError(f"terrain {spec.name!r}: {e}") from None
    return TerrainData(spec.key, t.heights, t.resolution, t.origin, t.interpolation)


_TERRAIN_CACHE: Dict[str, Terrain] = {}
_TERRAIN_LOCK = threading.Lock()


def _terrain(data: TerrainData) -> Terrain:
    """The terrain of ``data``, built once per process (worker) and cached by its key."""
    with _TERRAIN_LOCK:
        t = _TERRAIN_CACHE.get(data.key)
        if t is None:
            t = Terrain.from_heights(data.heights, data.resolution, data.origin, interpolation=data.interpolation)
            _TERRAIN_CACHE[data.key] = t
        return t


def _limits(max_slope: Optional[float], no_go: Sequence[Sequence[Tuple[float, float]]],
            robot: Optional[Tuple[Tuple[str, float], ...]] = None) -> Any:
    return roughplan.Limits(max_slope=max_slope, no_go=[list(p) for p in no_go],
                            robot=None if robot is None else roughplan.Robot(**dict(robot)))


def random_queries(terrain: Terrain, n: int, min_distance: float, seed: int, limits: Any = None,
                   where: str = "queries") -> List[Tuple[Tuple[float, float], Tuple[float, float]]]:
    """``n`` start-goal pairs on grid nodes of known ground, seeded: each start is a known node
    drawn uniformly, each goal a node drawn uniformly among those reachable from it on the grid
    (finite cost-to-come under ``limits``) at least ``min_distance`` metres away in the plane."""
    rng = np.random.default_rng(seed)
    h = terrain.heights
    ny, nx = h.shape
    ox, oy = terrain.origin
    r = terrain.resolution
    xs = ox + r * np.arange(nx)
    ys = oy + r * np.arange(ny)
    known = np.flatnonzero(np.isfinite(h).ravel())
    if known.size == 0:
        raise SpecError(f"{where}: the terrain has no known ground to draw queries on")
    gy, gx = np.meshgrid(ys, xs, indexing="ij")
    out = []
    # One field for every draw, written over by each call (no fresh memory per draw).
    field = np.empty((ny, nx))
    for _ in range(n):
        for _attempt in range(200):
            i = int(known[rng.integers(known.size)])
            start = (float(xs[i % nx]), float(ys[i // nx]))
            try:
                ctc = roughplan.cost_to_come(terrain, start, metric=roughplan.Distance(), limits=limits, out=field)
            except ValueError:  # a start the limits exclude (too steep, in a no-go zone): draw again
                continue
            ok = np.isfinite(ctc) & (np.hypot(gx - start[0], gy - start[1]) >= min_distance)
            cand = np.flatnonzero(ok.ravel())
            if cand.size:
                j = int(cand[rng.integers(cand.size)])
                out.append((start, (float(xs[j % nx]), float(ys[j // nx]))))
                break
        else:
            raise SpecError(f"{where}: found no pair of connected known nodes at least {min_distance:g} m apart "
                            f"in 200 draws (lower min_distance)")
    return out


# --------------------------------------------------------------------------- jobs


def expand(spec: Spec, data: Optional[Mapping[str, TerrainData]] = None) -> List[Job]:
    """The spec's jobs, in a fixed order: terrains x queries x planners x metrics x seeds.
    ``data`` (terrain key -> :class:`TerrainData`) avoids building terrains again."""
    data = dict(data or {})
    jobs: List[Job] = []
    limits = _limits(spec.max_slope, spec.no_go, spec.robot)
    for ts in spec.terrains:
        q = spec.terrain_queries.get(ts.name, spec.queries)
        if ts.key not in data:
            data[ts.key] = terrain_data(ts)
        t = _terrain(data[ts.key])
        pairs = list(q["pairs"])
        for i, pair in enumerate(pairs):
            for what, xy in zip(("start", "goal"), pair):
                _check_on_terrain(t, xy, f"terrain {ts.name!r}: queries pair {i} {what}")
        if q["random"]:
            pairs += random_queries(t, q["random"], q["min_distance"], q["seed"], limits,
                                    where=f"terrain {ts.name!r} queries")
        for qi, (start, goal) in enumerate(pairs):
            setup = {"terrain": dict(ts.params), "start": start, "goal": goal, "max_slope": spec.max_slope,
                     "no_go": spec.no_go, "time_limit": spec.time_limit, "step": spec.step}
            if spec.robot is not None:  # (so that the keys of a spec without a robot stay as they were)
                setup["robot"] = dict(spec.robot)
            exp_key = _hash(setup)
            exp_name = f"{spec.name}/{ts.name}/q{qi}"
            for ps in spec.planners:
                for ms in spec.metrics:
                    for seed in spec.seeds:
                        key = _hash({"experiment": exp_key, "planner": ps.type, "params": dict(ps.params),
                                     "metric": [ms.name, dict(ms.params)], "seed": seed})
                        jobs.append(Job(key, exp_name, exp_key, ts, start, goal, ps, ms, seed, spec.max_slope,
                                        spec.no_go, spec.time_limit, spec.step, spec.robot))
    return jobs


def _check_on_terrain(t: Terrain, xy: Tuple[float, float], where: str) -> None:
    min_x, max_x, min_y, max_y = t.bounds
    if not (min_x <= xy[0] <= max_x and min_y <= xy[1] <= max_y):
        raise SpecError(f"{where} ({xy[0]:g}, {xy[1]:g}) is outside the terrain (x {min_x:.2f}..{max_x:.2f} m, "
                        f"y {min_y:.2f}..{max_y:.2f} m)")
    if not math.isfinite(float(t.height(list(xy), strict=False))):
        raise SpecError(f"{where} ({xy[0]:g}, {xy[1]:g}) lies on a part of the terrain without data")


# A spec's planner types by the names `roughplan plan` gives them.
_PROBLEM_PLANNER = {"dijkstra": "dijkstra", "astar": "astar", "theta_star": "thetastar", "rrt_star": "rrtstar"}


def _metric_object(ms: MetricSpec, planner: str, terrain: Terrain, limits: Any) -> Any:
    """The metric of a job, as ``roughplan plan`` makes it (RRT* plans height with the
    subsampled rule; the combined metric's scales are fixed for the terrain)."""
    p = dict(ms.params)
    if ms.name == "energy" and p:
        return roughplan.Energy(**p)
    return make_metric(ms.name, _PROBLEM_PLANNER[planner], terrain, weights=p.get("weights"), limits=limits)


def run_job(job: Job, data: TerrainData) -> Dict[str, Any]:
    """Runs one job (in any process) and returns its stored values, path and progress, and the
    CPU time the job took in its thread (``cpu_time``, not stored: the Dask engine sizes its
    chunks by it)."""
    t0 = time.perf_counter()
    c0 = time.thread_time()
    terrain = _terrain(data)
    limits = _limits(job.max_slope, job.no_go, job.robot)
    metric = _metric_object(job.metric, job.planner.type, terrain, limits)
    p = dict(job.planner.params)
    values: Dict[str, Any] = {c: None for c in RUN_COLUMNS}
    progress: List[Tuple[float, int, Optional[float]]] = []
    r: Union[roughplan.RrtStarResult, roughplan.PlanResult]
    if job.planner.type == "rrt_star":
        iterations = int(p.get("iterations", 10_000))
        every = max(1, iterations // PROGRESS_SAMPLES)
        kw = {k: p[k] for k in ("goal_bias", "goal_radius", "steer_length", "gamma", "radius") if k in p}
        r = roughplan.rrt_star(terrain, job.start, job.goal, metric=metric, limits=limits, iterations=iterations,
                               time_budget=job.time_limit, seed=job.seed, informed=bool(p.get("informed", False)),
                               history_every=every, **kw)
        hist = np.asarray(r.cost_history)
        done = int(r.iterations)
        for i, c in enumerate(hist):
            it = min((i + 1) * every, done)
            # The planner records the best cost per iteration, not a clock: the time of a
            # sample is the run's time scaled by the iterations done (iterations take about
            # equally long).
            progress.append((r.seconds * it / max(done, 1), it, float(c) if math.isfinite(c) else None))
        values.update(iterations=done, graph_states=int(r.nodes), graph_motions=max(int(r.nodes) - 1, 0),
                      nodes_expanded=int(r.nodes_expanded),
                      best_cost=float(r.cost) if r.found else None,
                      status=STATUS_EXACT if r.found else STATUS_TIMEOUT)
    else:
        fn = {"dijkstra": roughplan.dijkstra, "astar": roughplan.astar, "theta_star": roughplan.theta_star}
        g = fn[job.planner.type](terrain, job.start, job.goal, metric=metric, limits=limits)
        values.update(graph_states=int(g.nodes_expanded), nodes_expanded=int(g.nodes_expanded),
                      status=STATUS_EXACT if g.found else STATUS_INFEASIBLE)
        r = g
    path = np.ascontiguousarray(r.path, dtype=np.float64)
    values.update(time=float(r.seconds), solved=bool(r.found), approximate_solution=False, seed=job.seed,
                  metric=job.metric.label, job_key=job.key)
    if r.found:
        ev = roughplan.evaluate(path, terrain, step=job.step, metrics=[metric])
        values.update(cost=float(r.cost), solution_length=float(ev.distance),
                      solution_segments=int(len(path) - 1), evaluated_cost=float(ev.cost(0)),
                      distance=float(ev.distance), planar_length=float(ev.planar_length),
                      height_variation=float(ev.height_variation), inclination_deg=float(ev.inclination_deg),
                      max_slope_deg=float(ev.max_slope_deg), energy_j=float(ev.energy_j), samples=int(ev.samples))
    values["wall_time"] = time.perf_counter() - t0
    # The planners run in the calling thread (a single run uses no thread pool), so this is
    # the job's whole CPU time.
    cpu_time = time.thread_time() - c0
    return {"key": job.key, "values": values, "path": path, "progress": progress, "cpu_time": cpu_time}


# --------------------------------------------------------------------------- storage


_SCHEMA = """
CREATE TABLE IF NOT EXISTS experiments
    (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512),
    totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER,
    version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT,
    date DATETIME, seed VARCHAR(24), setup TEXT);
CREATE TABLE IF NOT EXISTS plannerConfigs
    (id INTEGER PRIMARY KEY AUTOINCREMENT,
    name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE IF NOT EXISTS enums
    (name VARCHAR(512), value INTEGER, description TEXT,
    PRIMARY KEY (name, value));
CREATE TABLE IF NOT EXISTS runs
    (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS progress
    (runid INTEGER, time REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""


class Store:
    """The results database: OMPL's benchmark schema (experiments, plannerConfigs, enums,
    runs, progress; run and progress properties as columns, as ``ompl_benchmark_statistics.py``
    makes them), plus a ``paths`` table with each run's path. One transaction per job."""

    def __init__(self, path: Union[str, "os.PathLike[str]"]):
        self.path = os.fspath(path)
        try:
            self.conn = sqlite3.connect(self.path, isolation_level=None)
            self.conn.execute("PRAGMA journal_mode = WAL")
        except sqlite3.DatabaseError as e:
            raise OSError(f"cannot open the results database {self.path!r}: {e}") from None
        # In WAL mode, NORMAL commits without a sync: a committed job survives the process being
        # killed (SIGKILL), and only a power cut or an OS crash may lose the last commits.
        self.conn.execute("PRAGMA synchronous = NORMAL")
        self.conn.execute("PRAGMA foreign_keys = ON")
        self.conn.execute("PRAGMA busy_timeout = 10000")
        with self._tx():
            self._create()
        self._experiments: Dict[str, int] = {}
        self._planners: Dict[Tuple[str, str], int] = {}

    def _tx(self) -> "_Transaction":
        return _Transaction(self.conn)

    def _create(self) -> None:
        c = self.conn
        try:
            for stmt in _SCHEMA.split(";"):
                if stmt.strip():
                    c.execute(stmt)
        except sqlite3.DatabaseError as e:
            raise OSError(f"{self.path!r} is not a results database: {e}") from None
        # Experiment properties in sorted order, as OMPL's log reader adds them.
        for table, props in (("experiments", tuple(sorted(EXPERIMENT_PROPERTIES))), ("runs", RUN_PROPERTIES),
                             ("progress", PROGRESS_PROPERTIES)):
            have = {row[1] for row in c.execute(f"PRAGMA table_info({table})")}
            for name, kind in props:
                if column(name) not in have:
                    c.execute(f"ALTER TABLE {table} ADD {column(name)} {kind}")
        c.execute("CREATE UNIQUE INDEX IF NOT EXISTS runs_job_key ON runs(job_key)")
        c.execute("CREATE UNIQUE INDEX IF NOT EXISTS experiments_key ON experiments(experiment_key)")
        c.execute("CREATE TABLE IF NOT EXISTS paths (runid INTEGER PRIMARY KEY, path BLOB, "
                  "FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE)")
        for value, desc in enumerate(STATUS_VALUES):
            c.execute("INSERT OR IGNORE INTO enums VALUES (?, ?, ?)", ("status", value, desc))

    def stored_keys(self) -> set:
        return {row[0] for row in self.conn.execute("SELECT job_key FROM runs WHERE job_key IS NOT NULL")}

    def _experiment_id(self, job: Job, runcount: int) -> int:
        eid = self._experiments.get(job.experiment_key)
        if eid is None:
            row = self.conn.execute("SELECT id FROM experiments WHERE experiment_key = ?",
                                    (job.experiment_key,)).fetchone()
            if row is None:
                setup = json.dumps({"terrain": dict(job.terrain.params), "terrain_name": job.terrain.name,
                                    "start": job.start, "goal": job.goal, "max_slope": job.max_slope,
                                    "no_go": job.no_go, "time_limit": job.time_limit, "step": job.step,
                                    "robot": None if job.robot is None else dict(job.robot)},
                                   sort_keys=True, indent=1) + "\n"  # as OMPL stores multi-line values
                cur = self.conn.execute(
                    "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, version, hostname,"
                    " cpuinfo, date, seed, setup, experiment_key, terrain, start_x, start_y, goal_x, goal_y)"
                    " VALUES (?, 0, ?, 0, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (job.experiment, job.time_limit or 0.0, runcount, f"roughplan {roughplan.__version__}",
                     socket.gethostname(), _cpuinfo(), datetime.datetime.now().strftime("%Y-%m-%d %H:%M:%S"),
                     str(job.seed), setup, job.experiment_key, job.terrain.name, job.start[0], job.start[1],
                     job.goal[0], job.goal[1]))
                eid = _rowid(cur)
            else:
                eid = int(row[0])
        return eid

    def _planner_id(self, job: Job) -> int:
        k = (job.config_name, job.config_settings)
        pid = self._planners.get(k)
        if pid is None:
            row = self.conn.execute("SELECT id FROM plannerConfigs WHERE name = ? AND settings = ?", k).fetchone()
            if row is None:
                pid = _rowid(self.conn.execute("INSERT INTO plannerConfigs VALUES (NULL, ?, ?)", k))
            else:
                pid = int(row[0])
        return pid

    def add(self, job: Job, result: Mapping[str, Any], runcount: int) -> bool:
        """Stores one finished job in one transaction; False if its key was already stored."""
        with self._tx():
            if self.conn.execute("SELECT 1 FROM runs WHERE job_key = ?", (job.key,)).fetchone():
                return False
            eid = self._experiment_id(job, runcount)
            pid = self._planner_id(job)
            v = result["values"]
            cols = ["experimentid", "plannerid", *RUN_COLUMNS]
            vals = [eid, pid] + [_sql_value(v[c]) for c in RUN_COLUMNS]
            cur = self.conn.execute(f"INSERT INTO runs ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})",
                                    vals)
            rid = _rowid(cur)
            path = np.ascontiguousarray(result["path"], dtype="<f8")
            self.conn.execute("INSERT INTO paths VALUES (?, ?)", (rid, path.tobytes()))
            self.conn.executemany("INSERT OR IGNORE INTO progress (runid, time, iterations, best_cost) "
                                  "VALUES (?, ?, ?, ?)", [(rid, t, i, c) for t, i, c in result["progress"]])
            self.conn.execute("UPDATE experiments SET totaltime = totaltime + ? WHERE id = ?",
                              (float(v["wall_time"] or 0.0), eid))
        # Only after the commit: a rolled-back transaction must not leave ids in the caches.
        self._experiments[job.experiment_key] = eid
        self._planners[(job.config_name, job.config_settings)] = pid
        return True

    def close(self) -> None:
        self.conn.close()


def _rowid(cur: sqlite3.Cursor) -> int:
    """The id of the row an INSERT just added (set after every successful INSERT)."""
    rid = cur.lastrowid
    if rid is None:  # pragma: no cover - sqlite3 sets it after every INSERT
        raise RuntimeError("the results database returned no row id for an INSERT")
    return int(rid)


class _Transaction:
    def __init__(self, conn: sqlite3.Connection):
        self.conn = conn

    def __enter__(self) -> "_Transaction":
        self.conn.execute("BEGIN IMMEDIATE")
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        self.conn.execute("COMMIT" if exc_type is None else "ROLLBACK")


def _sql_value(v: Any) -> Any:
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _cpuinfo() -> str:
    return f"{platform.machine()} {platform.processor() or platform.system()}, {os.cpu_count()} cores\n"


def load_records(db: Union[str, "os.PathLike[str]", sqlite3.Connection],
                 keys: Optional[Sequence[str]] = None) -> List[Dict[str, Any]]:
    """The runs stored in a results database as records (dicts): every run column, the
    experiment and planner configuration names, the path (an (N, 3) array) and the progress
    (a list of (time, iterations, best cost)). With ``keys``, those jobs in that order."""
    conn = db if isinstance(db, sqlite3.Connection) else sqlite3.connect(os.fspath(db))
    try:
        cols = ", ".join(f"runs.{c}" for c in RUN_COLUMNS)
        rows = conn.execute(
            f"SELECT runs.id, experiments.name, experiments.experiment_key, plannerConfigs.name, paths.path, {cols}"
            " FROM runs"
            " JOIN experiments ON experiments.id = runs.experimentid"
            " JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid"
            " LEFT JOIN paths ON paths.runid = runs.id ORDER BY runs.id").fetchall()
        progress: Dict[int, List[Tuple[float, int, Optional[float]]]] = {}
        for rid, t, it, c in conn.execute("SELECT runid, time, iterations, best_cost FROM progress "
                                          "ORDER BY runid, time"):
            progress.setdefault(rid, []).append((t, it, c))
    finally:
        if not isinstance(db, sqlite3.Connection):
            conn.close()
    out = []
    for row in rows:
        rid, exp, exp_key, planner, blob = row[:5]
        rec: Dict[str, Any] = dict(zip(RUN_COLUMNS, row[5:]))
        rec["solved"] = bool(rec["solved"])
        rec["approximate_solution"] = bool(rec["approximate_solution"])
        rec.update(experiment=exp, experiment_key=exp_key, planner=planner, run_id=rid, progress=progress.get(rid, []),
                   path=np.frombuffer(blob or b"", dtype="<f8").reshape(-1, 3).copy())
        out.append(rec)
    if keys is not None:
        by_key = {r["job_key"]: r for r in out}
        out = [by_key[k] for k in keys if k in by_key]
    return out


# --------------------------------------------------------------------------- engines


class _Progress:
    """A tqdm bar with ETA on a terminal; otherwise a plain line every ``every`` seconds."""

    def __init__(self, total: int, done: int, enabled: Optional[bool], every: float = 10.0):
        self.total, self.done, self.every = total, done, every
        self.t0 = time.monotonic()
        self.last = self.t0
        self.start_done = done
        self.enabled = True if enabled is None else enabled
        self.bar = None
        if self.enabled and sys.stderr.isatty():
            from tqdm import tqdm  # type: ignore[import-untyped]

            try:
                width = os.get_terminal_size(sys.stderr.fileno()).columns
            except (OSError, ValueError):
                width = 0
            # A terminal that reports no width (some ptys) gets 80 columns, not an empty bar.
            self.bar = tqdm(total=total, initial=done, unit="job", file=sys.stderr, dynamic_ncols=width > 0,
                            ncols=None if width > 0 else 80)
        elif self.enabled:
            print(f"bench: {total} jobs, {done} already stored, {total - done} to run", file=sys.stderr, flush=True)

    def update(self) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
            return
        now = time.monotonic()
        if self.enabled and (now - self.last >= self.every or self.done == self.total):
            self.last = now
            elapsed = now - self.t0
            ran = self.done - self.start_done
            eta = elapsed / ran * (self.total - self.done) if ran else float("nan")
            print(f"bench: {self.done}/{self.total} jobs ({100 * self.done / max(self.total, 1):.0f}%), "
                  f"{elapsed:.1f} s elapsed, ETA {eta:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_threads(jobs: Sequence[Job], data: Mapping[str, TerrainData], threads: Optional[int],
                 on_done: Callable[[Job, Dict[str, Any]], None]) -> None:
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

    n = threads or os.cpu_count() or 1
    with ThreadPoolExecutor(max_workers=n) as ex:
        pending = {}
        todo = iter(jobs)
        try:
            # At most 2n jobs in flight: a Ctrl-C then cancels the rest without waiting for them.
            for job in itertools.islice(todo, 2 * n):
                pending[ex.submit(run_job, job, data[job.terrain.key])] = job
            while pending:
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for f in done:
                    job = pending.pop(f)
                    on_done(job, f.result())
                    nxt = next(todo, None)
                    if nxt is not None:
                        pending[ex.submit(run_job, nxt, data[nxt.terrain.key])] = nxt
        except KeyboardInterrupt:
            for f in pending:
                f.cancel()
            # Store the jobs that were already running when they finish, then stop.
            for f, job in list(pending.items()):
                if not f.cancelled():
                    try:
                        on_done(job, f.result())
                    except Exception:
                        pass
            raise


def local_cluster(n: int, **kwargs: Any) -> Any:
    """A Dask ``LocalCluster`` of ``n`` single-thread worker processes set up for planner jobs
    (what ``dask="local:N"`` starts; ``kwargs`` go to ``LocalCluster``).

    Dask's defaults are made for tasks of Python code and big data, and cost planner jobs,
    which run in native code, time on a two-core machine: each worker's statistical profiler
    samples its threads every 10 ms, every process checks its event loop every 20 ms and its
    memory every 100 ms, and workers run with ``MALLOC_TRIM_THRESHOLD_=65536``, which also
    stops glibc from adapting its mmap threshold. Here the profiler is off, the checks run
    every second or two, and the allocator keeps its defaults (the other variables Dask sets,
    such as ``OMP_NUM_THREADS=1``, are kept). A worker's memory limit still holds. The
    scheduler runs without the active memory manager (its one policy drops replicas, and the
    terrains are broadcast to every worker on purpose), the dashboard and the system monitor's
    disk reads. Measured in docs/bench.md."""
    try:
        import dask.config
        from distributed import LocalCluster
    except ImportError:
        raise SpecError("the Dask engine needs dask and distributed: pip install 'roughplan[dask]'") from None
    dask_environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", None) or {})
    environ = {k: v for k, v in dask_environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    lean = {
        "distributed.worker.profile.enabled": False,
        "distributed.admin.tick.interval": "1s",
        "distributed.worker.memory.monitor-interval": "1s",
        "distributed.admin.system-monitor.interval": "2s",
        "distributed.admin.system-monitor.disk": False,
        # The active memory manager's one policy drops "superfluous" replicas: the terrains
        # are broadcast to every worker on purpose.
        "distributed.scheduler.active-memory-manager.start": False,
        "distributed.nanny.pre-spawn-environ": environ,
    }
    # No Bokeh dashboard (nothing shows its address). Its HTTP server (health, metrics) still
    # listens, on a free port: without an address it would take 8787, which a second cluster
    # would find in use.
    options: Dict[str, Any] = {"threads_per_worker": 1, "processes": True, "dashboard_address": ":0"}
    options.update(kwargs)
    options["scheduler_kwargs"] = {"dashboard": False, **(options.get("scheduler_kwargs") or {})}
    # A nanny writes its variables into this process's environment for good, and the workers
    # it spawns inherit them: the trim variable an earlier cluster of Dask's left there (its
    # value as Dask sets it) is taken out while the workers start, then put back.
    trim = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    left_by_dask = trim is not None and trim == str(dask_environ.get("MALLOC_TRIM_THRESHOLD_"))
    try:
        if left_by_dask:
            del os.environ["MALLOC_TRIM_THRESHOLD_"]
        # The nannies and the scheduler read the configuration when they start.
        with dask.config.set(lean):
            return LocalCluster(n_workers=n, **options)
    finally:
        if left_by_dask:
            os.environ["MALLOC_TRIM_THRESHOLD_"] = trim  # type: ignore[assignment]


def _dask_client(dask: Any) -> Tuple[Any, Any, bool]:
    """A Dask client for ``"local:N"``, an address (``"tcp://HOST:8786"``) or a ready Client;
    the LocalCluster it started (or None); and whether to close them afterwards."""
    try:
        from distributed import Client
    except ImportError:
        raise SpecError("the Dask engine needs dask and distributed: pip install 'roughplan[dask]'") from None
    if isinstance(dask, Client):
        return dask, None, False
    if not isinstance(dask, str):
        raise SpecError(f"dask must be 'local:N', a scheduler address such as 'tcp://HOST:8786', or a Client, "
                        f"got {dask!r}")
    if dask.startswith("local:"):
        n = dask[len("local:"):]
        if not n.isdigit() or int(n) < 1:
            raise SpecError(f"dask 'local:N' needs N >= 1 worker processes, got {dask!r}")
        cluster = local_cluster(int(n))
        return Client(cluster), cluster, True
    if "://" not in dask:
        raise SpecError(f"dask must be 'local:N' or a scheduler address such as 'tcp://HOST:8786', got {dask!r}")
    try:
        return Client(dask, timeout=30), None, True
    except OSError as e:
        raise OSError(f"cannot reach the Dask scheduler at {dask!r}: {e}") from None


def run_jobs(jobs: Sequence[Job], data: TerrainData) -> List[Dict[str, Any]]:
    """Runs jobs of one terrain one after the other (a chunk, on a Dask worker)."""
    return [run_job(j, data) for j in jobs]


# How much CPU time a chunk of jobs on Dask should take, once the jobs' times are known: enough
# that the cost of sending it and its results (on the 2-core machine about 2-3 ms of CPU in the
# client and the worker; 12-14 ms when chunks were Dask tasks) is a small part of it, little
# enough that a finished job is stored soon after it finishes. CPU, not wall time: a loaded
# machine stretches a job's wall time, not its CPU, nor the CPU a chunk costs.
CHUNK_SECONDS = 1.0
# The smallest chunk at the end of a sweep, in CPU time: jobs shorter than this go a few per
# chunk, which costs the last workers to finish at most this much waiting for each other.
TAIL_SECONDS = 0.05


class _Chunker:
    """Cuts the jobs into chunks for Dask workers, each of one terrain, in submission order, as workers ask.

    ``chunk`` fixes the size. By default a chunk is the smaller of half the remaining jobs'
    fair share per worker (guided self-scheduling: chunks shrink as the sweep ends, so no
    worker idles while another runs a long chunk) and as many jobs as take about
    :data:`CHUNK_SECONDS` at the mean CPU time of the jobs finished so far (one job while none has
    finished), so that short jobs share a chunk's cost and long ones go one per chunk and are
    stored as each finishes; but never fewer jobs than take :data:`TAIL_SECONDS` (so short jobs
    do not end the sweep one per chunk).
    """

    def __init__(self, jobs: Sequence[Job], workers: int, chunk: Optional[int],
                 seconds: Optional[float] = None, tail: Optional[float] = None) -> None:
        by_terrain: Dict[str, List[Job]] = {}
        for j in jobs:
            by_terrain.setdefault(j.terrain.key, []).append(j)
        self.groups = [g for g in by_terrain.values()]
        self.workers = max(1, workers)
        self.chunk = chunk
        self.seconds = CHUNK_SECONDS if seconds is None else seconds
        self.tail = TAIL_SECONDS if tail is None else tail
        self.remaining = len(jobs)
        self.times = 0.0
        self.timed = 0

    def finished(self, seconds: float) -> None:
        """Records the (CPU) time a finished job took inside its worker."""
        if math.isfinite(seconds) and seconds >= 0.0:
            self.times += seconds
            self.timed += 1

    def size(self) -> int:
        if self.chunk:
            return self.chunk
        fair = self.remaining // (2 * self.workers)
        if not self.timed:
            return 1
        mean = self.times / self.timed
        if mean <= 0.0:
            return max(1, fair)
        return max(1, int(self.tail / mean), min(fair, int(self.seconds / mean)))

    def next(self) -> Optional[List[Job]]:
        while self.groups and not self.groups[0]:
            self.groups.pop(0)
        if not self.groups:
            return None
        g = self.groups[0]
        n = min(self.size(), len(g))
        out, self.groups[0] = g[:n], g[n:]
        self.remaining -= n
        return out


# How long the Dask engine waits for news before it checks the cluster: whether each worker it
# runs chunks on is still there (a worker that vanished without its connections closing sends
# no error), and whether new workers joined (they are put to work). It also checks every
# _DASK_SCAN_SECONDS while chunks come back, for new workers. A chunk is sent again at most
# _DASK_RESUBMITS times after the workers running it were lost; with no worker at all for
# _DASK_NO_WORKER_SECONDS the run stops with an error.
_DASK_WATCH_SECONDS = 10.0
_DASK_SCAN_SECONDS = 5.0
_DASK_RESUBMITS = 3
_DASK_NO_WORKER_SECONDS = 120.0
# How long to wait for a worker to answer through the scheduler (after a direct call failed).
_DASK_PING_SECONDS = 10.0

_log = logging.getLogger("roughplan.bench")


def _job_seconds(result: Mapping[str, Any]) -> float:
    """What a finished job cost its worker, for sizing chunks: its CPU time (a worker of an
    older roughplan, on a cluster of one's own, reports only its wall time)."""
    cpu = result.get("cpu_time")
    if cpu is None:
        cpu = result["values"].get("wall_time")
    return float(cpu or 0.0)


class _WorkerGone(RuntimeError):
    """A worker that is closing refused a chunk (its threads take no more work): the worker is
    lost to the run, the jobs did not fail."""


class _Runner:
    """What the Dask engine keeps on each worker for a run (a Dask actor): the run's terrains,
    received once when it is made, and :meth:`run_chunk`, which the client calls on the worker
    directly. A call costs a fifth of the CPU of a Dask task (no task on the scheduler, no
    scheduling, two messages), which is why chunks are not tasks (docs/bench.md)."""

    def __init__(self, *data: TerrainData) -> None:
        from distributed import get_worker

        self.data = {d.key: d for d in data}
        # The worker's own threads (--nthreads), the ones its tasks would run on. (A plain
        # method of an actor would run on the worker's one actor thread.)
        self.pool = get_worker().executors["default"]

    async def run_chunk(self, jobs: List[Job]) -> List[Dict[str, Any]]:
        import asyncio

        try:
            running = asyncio.get_running_loop().run_in_executor(self.pool, run_jobs, jobs,
                                                                 self.data[jobs[0].terrain.key])
        except RuntimeError as e:  # "cannot schedule new futures after shutdown"
            raise _WorkerGone(f"the worker is closing: {e}") from None
        return await running


@dataclasses.dataclass(eq=False)
class _Actor:
    """A worker's :class:`_Runner`, as the client sees it."""

    address: str
    future: Any  # the actor's task: its key names the actor on the worker
    slots: int  # chunks in flight at most: two per thread of the worker (one running, one waiting)
    direct: bool  # calls go straight to the worker (else through the scheduler)
    ready: bool = False
    calls: int = 0
    reached: bool = False  # a direct call has come back


@dataclasses.dataclass(eq=False)
class _Pending:
    """A chunk sent and not yet back."""

    jobs: List[Job]
    resent: int = 0


class _DaskRun:
    """The Dask engine: one :class:`_Runner` actor per worker, and the chunks of jobs sent to
    them as they need them (two per worker thread in flight), each chunk's results stored as
    soon as it comes back.

    The calls run as coroutines on this client's event loop and put what happens on a queue
    that the calling thread reads (the callbacks never touch another client's loop: the hang of
    docs/bench.md). A call that fails for want of its worker (a closed connection, an actor
    the worker no longer has) loses that worker: its chunks go to the other workers (at most
    :data:`_DASK_RESUBMITS` times each), and a worker that is still there, or a new one, gets a
    new actor. A chunk is stored once, whichever call brings it back first. An error inside a
    job is raised here, as the in-process engine raises it."""

    def __init__(self, client: Any, jobs: Sequence[Job], data: Mapping[str, TerrainData], chunk: Optional[int],
                 on_done: Callable[[Job, Dict[str, Any]], None]) -> None:
        import queue

        self.client = client
        self.on_done = on_done
        self.run_id = uuid.uuid4().hex[:12]
        # Each terrain goes to every worker once; a worker that joins later gets it as the
        # argument of its actor.
        self.scattered = [client.scatter(d, broadcast=True, hash=False) for d in data.values()]
        self.events: "queue.Queue[Tuple[Any, ...]]" = queue.Queue()
        self.ids = itertools.count()
        self.actors: Dict[str, _Actor] = {}
        self.pending: Dict[int, _Pending] = {}
        self.calls: Dict[int, Tuple[int, _Actor, bool]] = {}
        self.resend: List[int] = []
        self.cut_all = False
        # Workers not to make an actor on again in this run (closing, or it failed there), and why.
        self.unfit: Dict[str, BaseException] = {}
        # Straight to the workers unless the client was told not to (the first failed call
        # of a worker that still answers the scheduler turns it off for that worker).
        self.direct = client.direct_to_workers is not False
        workers = self._workers()
        self.chunker = _Chunker(jobs, sum(workers.values()), chunk)
        for address, threads in workers.items():
            self._add_actor(address, threads)

    # ----------------------------------------------------------------- the cluster

    def _workers(self) -> Dict[str, int]:
        """The workers the scheduler lists, with their threads."""
        info = self.client.scheduler_info().get("workers", {})
        return {a: max(1, int(w.get("nthreads") or 1)) for a, w in info.items()}

    def _add_actor(self, address: str, threads: int) -> None:
        key = f"roughplan-runner-{self.run_id}-{next(self.ids)}"
        f = self.client.submit(_Runner, *self.scattered, key=key, actor=True, workers=[address],
                               allow_other_workers=False, pure=False)
        actor = _Actor(address, f, 2 * threads, self.direct)
        self.actors[address] = actor
        # Runs on this client's event loop.
        f.add_done_callback(lambda f: self.events.put(("actor", actor)))

    def _drop(self, actor: _Actor, why: str, failed: Optional[int] = None) -> None:
        """Gives up an actor: its chunks (``failed``, the chunk of the call that failed, and those
        of its calls still out) go to the other workers."""
        if self.actors.get(actor.address) is not actor:
            return
        del self.actors[actor.address]
        try:
            self.client.cancel([actor.future])
        except Exception as e:  # the scheduler is gone too: the next call says so
            _log.debug("Dask engine: cannot release the actor on %s: %s", actor.address, e)
        out = ([] if failed is None else [failed]) + [cid for cid, a, _ in self.calls.values() if a is actor]
        lost = [cid for cid in dict.fromkeys(out) if cid in self.pending]
        # (An actor never made, on a worker that was going away when it was asked for, is no news.)
        _log.log(logging.WARNING if actor.ready or lost else logging.INFO,
                 "Dask engine: the worker %s is lost to this run (%s); %d chunk(s) of it go to other workers",
                 actor.address, why, len(lost))
        for cid in lost:
            p = self.pending[cid]
            p.resent += 1
            if p.resent > _DASK_RESUBMITS:
                raise RuntimeError(f"the Dask engine lost the workers running the chunk of {len(p.jobs)} jobs "
                                   f"starting at job {p.jobs[0].key} {p.resent} times (last: {why}); the jobs "
                                   f"stored so far are kept")
            if cid not in self.resend:
                self.resend.append(cid)

    def _scan(self) -> None:
        """Drops the actors of workers the scheduler no longer lists, and puts new workers to work."""
        workers = self._workers()
        for actor in list(self.actors.values()):
            if actor.address not in workers:
                self._drop(actor, "the scheduler no longer lists it")
        for address, threads in workers.items():
            if address not in self.actors and address not in self.unfit:
                self._add_actor(address, threads)

    def _answers_via_scheduler(self, address: str) -> bool:
        import asyncio

        async def ping() -> Any:
            return await asyncio.wait_for(self.client.scheduler.proxy(msg={"op": "identity"}, worker=address),
                                          _DASK_PING_SECONDS)

        try:
            self.client.sync(ping)
            return True
        except Exception:
            return False

    # ----------------------------------------------------------------- chunks

    def _next_chunk(self) -> Optional[int]:
        while self.resend:
            cid = self.resend.pop(0)
            if cid in self.pending:
                return cid
        if self.cut_all:
            return None
        jobs = self.chunker.next()
        if jobs is None:
            self.cut_all = True
            return None
        cid = next(self.ids)
        self.pending[cid] = _Pending(jobs)
        return cid

    def _top_up(self) -> None:
        for actor in list(self.actors.values()):
            while actor.ready and actor.calls < actor.slots:
                cid = self._next_chunk()
                if cid is None:
                    return
                self._send(actor, cid)

    def _send(self, actor: _Actor, cid: int) -> None:
        from distributed.protocol import to_serialize

        call = next(self.ids)
        address, direct = actor.address, actor.direct
        self.calls[call] = (cid, actor, direct)
        actor.calls += 1
        client, events = self.client, self.events
        msg = {"actor": actor.future.key, "function": "run_chunk", "args": [to_serialize(self.pending[cid].jobs)],
               "kwargs": {}}

        async def go() -> None:
            try:
                if direct:
                    r = await client.rpc(address).actor_execute(**msg)
                else:
                    r = await client.scheduler.proxy(msg={"op": "actor_execute", **msg}, worker=address)
            except BaseException as e:  # the call failed, not the jobs: the worker is lost
                events.put(("lost", call, e))
                if not isinstance(e, Exception):
                    raise
                return
            if r.get("status") == "OK":
                events.put(("done", call, r["result"]))
            else:
                events.put(("error", call, r.get("exception")))

        client.loop.add_callback(go)

    # ----------------------------------------------------------------- what comes back

    def _handle(self, event: Tuple[Any, ...], interrupted: bool = False) -> None:
        what = event[0]
        if what == "actor":
            made: _Actor = event[1]
            if self.actors.get(made.address) is not made:
                return
            status = made.future.status
            if status == "finished":
                made.ready = True
            elif status == "error" and not interrupted:
                e = made.future.exception()
                self.unfit[made.address] = e
                self._drop(made, f"its actor could not be made: {type(e).__name__}: {e}")
                if not self.actors and set(self._workers()) <= set(self.unfit):
                    raise e  # no worker can run the jobs (roughplan missing there, say)
            else:
                self._drop(made, f"its actor is {status}")
            return
        cid, actor, direct = self.calls.pop(event[1])
        current = self.actors.get(actor.address) is actor
        if current:
            actor.calls -= 1
        if what == "done":
            actor.reached = actor.reached or direct
            # Whichever call brings a chunk back first stores it; a later one is stale.
            p = self.pending.pop(cid, None)
            if p is None:
                return
            results = event[2]
            if len(results) != len(p.jobs) or any(r["key"] != j.key for r, j in zip(results, p.jobs)):
                raise RuntimeError(f"a Dask worker sent back other results than the chunk's {len(p.jobs)} jobs "
                                   f"starting at job {p.jobs[0].key}")
            for job, result in zip(p.jobs, results):
                self.chunker.finished(_job_seconds(result))
                self.on_done(job, result)
        elif interrupted:
            return
        elif what == "error" and not isinstance(event[2], _WorkerGone):
            e = event[2]
            raise e if isinstance(e, BaseException) else RuntimeError(f"a Dask worker's chunk failed: {e!r}")
        elif current:
            e = event[2]
            why = f"{type(e).__name__}: {e}"
            if direct and not actor.direct:
                # Sent straight to the worker before another call found that it cannot be reached so.
                if cid in self.pending:
                    self.resend.insert(0, cid)
            elif (direct and not actor.reached and isinstance(e, OSError)
                  and self._answers_via_scheduler(actor.address)):
                # The worker is there but this process cannot reach it: through the scheduler.
                _log.warning("Dask engine: cannot reach the worker %s directly (%s); its chunks go through "
                             "the scheduler", actor.address, why)
                actor.direct = False
                if cid in self.pending:
                    self.resend.insert(0, cid)
            else:
                # A worker that is still there (an actor it lost) gets a new actor; not one
                # that is closing.
                if isinstance(e, _WorkerGone):
                    self.unfit[actor.address] = e
                self._drop(actor, why, cid)
                self._scan()

    # ----------------------------------------------------------------- the run

    def run(self) -> None:
        import queue

        try:
            last_scan = time.monotonic()
            no_worker_since: Optional[float] = None
            self._top_up()
            while self.pending or not self.cut_all:
                try:
                    event = self.events.get(timeout=_DASK_WATCH_SECONDS)
                except queue.Empty:
                    event = None
                now = time.monotonic()
                if event is not None:
                    self._handle(event)
                    while True:
                        try:
                            self._handle(self.events.get_nowait())
                        except queue.Empty:
                            break
                if event is None or now - last_scan >= _DASK_SCAN_SECONDS:
                    self._scan()
                    last_scan = now
                if self.actors:
                    no_worker_since = None
                elif no_worker_since is None:
                    no_worker_since = now
                elif now - no_worker_since >= _DASK_NO_WORKER_SECONDS:
                    raise RuntimeError(f"the Dask engine has had no worker for {now - no_worker_since:.0f} s; "
                                       f"{sum(len(p.jobs) for p in self.pending.values())} jobs sent and "
                                       f"{self.chunker.remaining} not sent are left; the jobs stored so far "
                                       f"are kept" + "".join(f"; {a}: {e}" for a, e in self.unfit.items()))
                self._top_up()
        except KeyboardInterrupt:
            # Store the chunks that came back, then stop.
            while True:
                try:
                    self._handle(self.events.get_nowait(), interrupted=True)
                except queue.Empty:
                    break
                except Exception:
                    pass
            raise
        finally:
            try:
                self.client.cancel([a.future for a in self.actors.values()] + self.scattered)
            except Exception as e:
                _log.debug("Dask engine: cannot release the run's actors and terrains: %s", e)


def _run_dask(jobs: Sequence[Job], data: Mapping[str, TerrainData], dask: Any, chunk: Optional[int],
              on_done: Callable[[Job, Dict[str, Any]], None]) -> None:
    client, cluster, close = _dask_client(dask)
    try:
        _DaskRun(client, jobs, data, chunk, on_done).run()
    finally:
        if close:
            client.close()
            if cluster is not None:
                cluster.close()


def run(spec: Union[Spec, str, "os.PathLike[str]"], out: Optional[Union[str, "os.PathLike[str]"]] = None, *,
        threads: Optional[int] = None, dask: Any = None, chunk: Optional[int] = None,
        progress: Optional[bool] = None, logs: bool = True, plots: bool = False) -> List[Dict[str, Any]]:
    """Runs a spec (a :class:`Spec` or the path of a TOML file) and returns one record per job
    (see :func:`load_records`), in the spec's job order.

    ``out``: a folder for ``results.db`` (OMPL's benchmark schema), ``logs/*.log`` (OMPL's log
    format, one per experiment) and, with ``plots=True``, ``plots/*.png``. Jobs already in its
    database are not run again. Without ``out`` the results are kept in memory only.
    ``threads``: the in-process engine's pool size (default: all cores); ``dask``: ``"local:N"``,
    a scheduler address or a ``distributed.Client``; ``chunk``: jobs per Dask chunk (default:
    about a second of jobs each, shrinking as the sweep ends).
    ``progress``: a bar on a terminal, plain lines otherwise (default on); False for none.
    A Ctrl-C stops the run after storing the jobs that finished, then raises KeyboardInterrupt.
    """
    if not isinstance(spec, Spec):
        spec = load_spec(spec)
    if threads is not None and (not _is_count(threads) or threads < 1):
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if chunk is not None and (not _is_count(chunk) or chunk < 1):
        raise ValueError(f"chunk must be an integer >= 1 (jobs per Dask chunk), got {chunk!r}")
    if out is not None:
        out = os.fspath(out)
        if os.path.exists(out) and not os.path.isdir(out):
            raise OSError(f"--out {out!r} exists and is not a folder")
        os.makedirs(out, exist_ok=True)
        store = Store(os.path.join(out, "results.db"))
    else:
        store = Store(":memory:")
    try:
        data: Dict[str, TerrainData] = {}
        for ts in spec.terrains:
            data[ts.key] = terrain_data(ts)
        jobs = expand(spec, data)
        runcount = len(spec.seeds)
        stored = store.stored_keys()
        todo = [j for j in jobs if j.key not in stored]
        bar = _Progress(len(jobs), len(jobs) - len(todo), progress)

        def on_done(job: Job, result: Dict[str, Any]) -> None:
            store.add(job, result, runcount)
            bar.update()

        try:
            if todo:
                needed = {j.terrain.key for j in todo}
                if dask is None:
                    _run_threads(todo, {k: data[k] for k in needed}, threads, on_done)
                else:
                    _run_dask(todo, {k: data[k] for k in needed}, dask, chunk, on_done)
        finally:
            bar.close()
            if out is not None and logs:
                write_logs(store.conn, os.path.join(out, "logs"))
        if out is not None and plots:
            plot(store.conn, os.path.join(out, "plots"))
        return load_records(store.conn, [j.key for j in jobs])
    finally:
        store.close()


# --------------------------------------------------------------------------- OMPL logs


def _log_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else "inf")
    return str(v)


def _slug(name: str, key: Optional[str]) -> str:
    base = "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
    return f"{base}-{key[:8]}" if key else base


def write_logs(db: Union[str, "os.PathLike[str]", sqlite3.Connection], folder: Union[str, "os.PathLike[str]"]
               ) -> List[str]:
    """Writes one OMPL-format benchmark log per experiment of the database into ``folder``
    (``ompl_benchmark_statistics.py`` reads them). Returns the files written."""
    conn = db if isinstance(db, sqlite3.Connection) else sqlite3.connect(os.fspath(db))
    folder = os.fspath(folder)
    os.makedirs(folder, exist_ok=True)
    written = []
    cols = ", ".join(RUN_COLUMNS)
    try:
        exps = conn.execute("SELECT id, name, totaltime, timelimit, memorylimit, runcount, version, hostname, "
                            "cpuinfo, date, seed, setup, experiment_key, terrain, start_x, start_y, goal_x, goal_y "
                            "FROM experiments ORDER BY id").fetchall()
        for (eid, name, total, tlim, mlim, runcount, version, host, cpu, date, seed, setup, ekey, terrain,
             sx, sy, gx, gy) in exps:
            lib, _, ver = (version or "roughplan 0").partition(" ")
            lines = [f"{lib} version {ver}", f"Experiment {name}", f"{len(EXPERIMENT_PROPERTIES)} experiment properties"]
            for (pname, ptype), val in zip(EXPERIMENT_PROPERTIES, (ekey, terrain, sx, sy, gx, gy)):
                lines.append(f"{pname} {ptype} = {_log_value(val)}")
            lines += [f"Running on {host}", f"Starting at {date}", "<<<|", *setup.splitlines(), "|>>>",
                      "<<<|", *(cpu or "").splitlines(), "|>>>", f"{seed} is the random seed",
                      f"{_log_value(tlim)} seconds per run", f"{_log_value(mlim)} MB per run",
                      f"{runcount} runs per planner", f"{_log_value(total)} seconds spent to collect the data",
                      "1 enum type", "status|" + "|".join(STATUS_VALUES)]
            planners = conn.execute("SELECT DISTINCT plannerConfigs.id, plannerConfigs.name, plannerConfigs.settings "
                                    "FROM runs JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid "
                                    "WHERE runs.experimentid = ? ORDER BY plannerConfigs.id", (eid,)).fetchall()
            lines.append(f"{len(planners)} planners")
            for pid, pname, settings in planners:
                common = [s.rstrip("\n") for s in (settings or "").split("\n;") if s]
                lines += [pname, f"{len(common)} common properties", *common,
                          f"{len(RUN_PROPERTIES)} properties for each run",
                          *[f"{n} {t}" for n, t in RUN_PROPERTIES]]
                runs = conn.execute(f"SELECT id, {cols} FROM runs WHERE experimentid = ? AND plannerid = ? "
                                    "ORDER BY id", (eid, pid)).fetchall()
                lines.append(f"{len(runs)} runs")
                for row in runs:
                    lines.append("".join(f"{_log_value(v)}; " for v in row[1:]))
                prog = {rid: conn.execute("SELECT time, iterations, best_cost FROM progress WHERE runid = ? "
                                          "ORDER BY time", (rid,)).fetchall() for rid, *_ in runs}
                if any(prog.values()):
                    lines += [f"{len(PROGRESS_PROPERTIES)} progress properties for each run",
                              *[f"{n} {t}" for n, t in PROGRESS_PROPERTIES], f"{len(runs)} runs"]
                    for rid, *_ in runs:
                        lines.append("".join("".join(f"{_log_value(v)}," for v in s) + ";" for s in prog[rid]))
                lines.append(".")
            path = os.path.join(folder, f"{_slug(name, ekey)}.log")
            tmp = path + ".tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            os.replace(tmp, path)
            written.append(path)
    finally:
        if not isinstance(db, sqlite3.Connection):
            conn.close()
    return written


# --------------------------------------------------------------------------- plots


def plot_data(db: Union[str, "os.PathLike[str]", sqlite3.Connection]) -> Dict[str, Dict[str, Any]]:
    """What :func:`plot` draws, per experiment: per planner configuration the run times, the
    costs of solved runs and the success rate; and per RRT* configuration the median best
    cost at each progress sample (iterations -> median over runs that have a solution)."""
    recs = load_records(db)
    names: Dict[str, set] = {}
    for r in recs:
        names.setdefault(r["experiment"], set()).add(r["experiment_key"])
    out: Dict[str, Dict[str, Any]] = {}
    for r in recs:
        # Two experiments of one name (a spec name reused with other contents) stay apart.
        label = r["experiment"] if len(names[r["experiment"]]) == 1 else f"{r['experiment']} [{r['experiment_key'][:8]}]"
        e = out.setdefault(label, {"key": r["experiment_key"], "time": {}, "cost": {}, "success": {},
                                   "metric": {}, "convergence": {}})
        p = r["planner"]
        e["time"].setdefault(p, []).append(r["time"])
        e["metric"][p] = r["metric"]
        e["cost"].setdefault(p, [])
        if r["solved"]:
            e["cost"][p].append(r["cost"])
        e["success"].setdefault(p, []).append(1.0 if r["solved"] else 0.0)
        if r["progress"]:
            e["convergence"].setdefault(p, {})
            for _, it, c in r["progress"]:
                e["convergence"][p].setdefault(it, []).append(c)
    for e in out.values():
        e["success"] = {p: float(np.mean(v)) for p, v in e["success"].items()}
        conv = {}
        for p, by_it in e["convergence"].items():
            its = sorted(by_it)
            med = [float(np.median([c for c in by_it[i] if c is not None])) if any(c is not None for c in by_it[i])
                   else float("nan") for i in its]
            conv[p] = (np.array(its, dtype=float), np.array(med))
        e["convergence"] = conv
    return out


def plot(db: Union[str, "os.PathLike[str]", sqlite3.Connection], folder: Union[str, "os.PathLike[str]"]
         ) -> List[str]:
    """Planner Arena-style figures, one PNG per experiment: box plots of time and of cost per
    planner configuration (cost per metric), the success rate, and the median RRT* best cost
    against iterations from the progress table. Returns the files written."""
    import matplotlib
    from matplotlib.figure import Figure  # no pyplot: no backend is chosen, the user's is left alone

    # Horizontal box plots: ``orientation`` since matplotlib 3.10 (``vert`` is deprecated there).
    major, minor = (int(x) for x in matplotlib.__version__.split(".")[:2])
    horizontal: Dict[str, Any] = {"orientation": "horizontal"} if (major, minor) >= (3, 10) else {"vert": False}
    folder = os.fspath(folder)
    os.makedirs(folder, exist_ok=True)
    written = []
    for name, e in plot_data(db).items():
        planners = list(e["time"])
        metrics = sorted(set(e["metric"].values()))
        conv_metrics = [m for m in metrics if any(e["metric"][p] == m for p in e["convergence"])]
        n_panels = 2 + len(metrics) + len(conv_metrics)
        ncols = 2
        nrows = (n_panels + 1) // 2
        fig = Figure(figsize=(12, 3.6 * nrows))
        axes = fig.subplots(nrows, ncols, squeeze=False)
        flat = list(axes.ravel())
        ax = flat.pop(0)
        ax.boxplot([e["time"][p] for p in planners], **horizontal)
        ax.set_yticks(range(1, len(planners) + 1), planners, fontsize=7)
        ax.set_xlabel("planning time (s)")
        ax.set_title("time")
        ax = flat.pop(0)
        ax.barh(range(len(planners)), [100 * e["success"][p] for p in planners], color="#0072B2")
        ax.set_yticks(range(len(planners)), planners, fontsize=7)
        ax.set_xlim(0, 100)
        ax.set_xlabel("solved (%)")
        ax.set_title("success rate")
        for m in metrics:
            ax = flat.pop(0)
            ps = [p for p in planners if e["metric"][p] == m]
            data = [e["cost"][p] if e["cost"][p] else [float("nan")] for p in ps]
            ax.boxplot(data, **horizontal)
            ax.set_yticks(range(1, len(ps) + 1), ps, fontsize=7)
            ax.set_xlabel(f"cost ({m})")
            ax.set_title(f"cost, metric {m}")
        for m in conv_metrics:
            ax = flat.pop(0)
            for p, (its, med) in e["convergence"].items():
                if e["metric"][p] == m:
                    ax.plot(its, med, label=p)
            ax.set_xlabel("iterations")
            ax.set_ylabel(f"median best cost ({m})")
            ax.set_title(f"RRT* convergence, metric {m}")
            ax.legend(fontsize=6)
        for ax in flat:
            ax.set_visible(False)
        fig.suptitle(name)
        fig.tight_layout()
        path = os.path.join(folder, f"{_slug(name.split(' [')[0], e['key'])}.png")
        fig.savefig(path, dpi=100)
        written.append(path)
    return written


__all__ = [
    "Job", "MetricSpec", "PlannerSpec", "Spec", "SpecError", "Store", "TerrainData", "TerrainSpec",
    "expand", "load_records", "load_spec", "parse_spec", "plot", "plot_data", "random_queries", "run",
    "run_job", "run_jobs", "terrain_data", "write_logs",
]
