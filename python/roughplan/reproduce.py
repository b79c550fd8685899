"""The paper's experiment (Viana et al., SBAI 2021, section 5) on any terrain.

:func:`run` plans, measures and draws everything the paper reports and writes it to a folder:

* Fig. 7 (``fig7_time.png``): planning time against RRT* iterations and Dijkstra resolution;
* Fig. 8 (``fig8_distance.png``): total path distance against the same;
* Fig. 9 (``fig9_paths.png``): the Dijkstra and RRT* paths of the four metrics over the terrain
  (and the driven paths when ``roughplan.simulate`` exists);
* Table 1 (``table1.md``, ``table1.csv``): every planner × metric measured by one evaluator at
  one step, beside the paper's numbers on the paper's field;
* ``report.md`` tying it together, and ``results.json`` with every number.

>>> from roughplan import reproduce
>>> cfg = reproduce.Config.make(quick=True, out="out/quick")  # doctest: +SKIP
>>> summary = reproduce.run(cfg)  # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

import roughplan
from roughplan import problem
from roughplan.files import atomic_write
from roughplan.progress import StageProgress
from roughplan.report import fmt, markdown_table, write_csv

#: Table 1's metrics: the paper's four, then energy as an extra row group.
PAPER_METRICS = ("distance", "height", "slope", "combined")
TABLE_METRICS = PAPER_METRICS + ("energy",)
PLANNERS = ("dijkstra", "thetastar", "rrtstar")
PLANNER_NAMES = {"dijkstra": "Dijkstra", "thetastar": "Lazy Theta*", "rrtstar": "RRT*"}

#: The paper's Table 1 (paper.md section 5): (distance m, height m, inclination deg, max angle
#: deg), planned (Matlab estimate) and driven (simulation).
PAPER_TABLE1: Dict[Tuple[str, str], Dict[str, Tuple[float, float, float, float]]] = {
    ("rrtstar", "distance"): {"planned": (30.121, 15.697, 4329.90, 39.63), "driven": (32.603, 4.811, 1699.24, 39.75)},
    ("rrtstar", "height"): {"planned": (36.197, 5.370, 1675.27, 26.43), "driven": (37.579, 3.720, 661.48, 33.55)},
    ("rrtstar", "slope"): {"planned": (35.680, 6.051, 1612.19, 26.32), "driven": (36.304, 4.077, 642.55, 32.20)},
    ("rrtstar", "combined"): {"planned": (33.922, 6.031, 1953.91, 32.42), "driven": (36.157, 3.728, 701.90, 36.01)},
    ("dijkstra", "distance"): {"planned": (31.944, 10.318, 3297.49, 56.36), "driven": (34.628, 4.670, 964.68, 38.64)},
    ("dijkstra", "height"): {"planned": (39.163, 5.297, 1522.69, 26.72), "driven": (40.203, 3.638, 657.80, 32.04)},
    ("dijkstra", "slope"): {"planned": (40.848, 5.578, 1503.57, 25.81), "driven": (40.446, 3.661, 632.75, 31.63)},
    ("dijkstra", "combined"): {"planned": (35.193, 5.614, 1904.28, 26.50), "driven": (36.576, 3.668, 719.23, 32.93)},
}
#: The paper's field is recognised by this file name.
PAPER_FIELD_NAME = "campinhoremaster3"

#: (column, label, unit) of the evaluator's measures in Table 1.
COLUMN_NAMES = {"distance_m": "total distance", "height_m": "total height",
                "inclination_deg": "total inclination", "max_angle_deg": "max angle"}

MEASURES = (
    ("distance_m", "distance", "m"),
    ("height_m", "height", "m"),
    ("inclination_deg", "inclination", "deg"),
    ("max_angle_deg", "max angle", "deg"),
)

TABLE_COLUMNS = [
    "planner", "metric", "found", "step_m",
    "distance_m", "height_m", "inclination_deg", "max_angle_deg", "energy_j", "combined_cost",
    "planar_length_m", "samples",
    "planning_s", "planner_cost",
    "own_cost_distance", "own_cost_height", "own_cost_slope", "own_cost_combined", "own_cost_energy",
    "iterations", "rrt_seed", "rrt_runs", "rrt_found", "rrt_cost_min", "rrt_cost_median", "rrt_cost_max",
    "rrt_seconds_median",
    "paper_distance_m", "paper_height_m", "paper_inclination_deg", "paper_max_angle_deg",
    "paper_driven_distance_m", "paper_driven_height_m", "paper_driven_inclination_deg", "paper_driven_max_angle_deg",
    "driven_outcome", "driven_distance_m", "driven_height_m", "driven_inclination_deg", "driven_max_angle_deg",
    "driven_max_cross_track_m", "driven_max_tilt", "driven_error",
]


@dataclass
class Config:
    """Everything :func:`run` needs; build it with :meth:`make` for the defaults."""

    out: str
    terrain: Optional[str] = None
    start: Optional[Tuple[float, float]] = None
    goal: Optional[Tuple[float, float]] = None
    runs: int = 5
    quick: bool = False
    threads: Optional[int] = None
    paper_reference: bool = False
    iterations_sweep: List[int] = field(default_factory=lambda: [500, 1000, 2000, 5000, 10000, 20000])
    resolutions: List[float] = field(default_factory=lambda: [0.1, 0.2, 0.3, 0.4, 0.5])
    table_iterations: int = 10000
    #: the grid of Table 1, Fig. 9 and RRT* (metres; "auto": chosen from the point density when
    #: the terrain is loaded, then this number)
    resolution: Union[float, str] = 0.3
    step: float = problem.DEFAULT_STEP
    simulate: bool = True
    preprocess: str = "paper"
    progress: bool = True
    max_slope: Optional[float] = None
    #: plan under this robot's footprint limits and drive with its geometry (the fields of
    #: ``roughplan.Robot``; None: plan for a point, drive the default robot)
    robot: Optional[Dict[str, float]] = None
    #: the TOML file the robot came from (for the command line), if any
    robot_config: Optional[str] = None
    #: also write the 3D view of Fig. 9's paths to this HTML file (needs plotly)
    html: Optional[str] = None
    #: options of the terrain file's reader (``Terrain.from_file``): a ROS bag's ``topic``,
    #: ``message`` and ``layer``
    source: Dict[str, Any] = field(default_factory=dict)

    @classmethod
    def make(
        cls,
        out: str,
        terrain: Optional[str] = None,
        start: Optional[Tuple[float, float]] = None,
        goal: Optional[Tuple[float, float]] = None,
        runs: Optional[int] = None,
        quick: bool = False,
        threads: Optional[int] = None,
        paper_reference: Optional[bool] = None,
        iterations: Optional[int] = None,
        step: float = problem.DEFAULT_STEP,
        simulate: bool = True,
        preprocess: str = "paper",
        progress: bool = True,
        max_slope: Optional[float] = None,
        robot: Optional[roughplan.Robot] = None,
        robot_config: Optional[str] = None,
        source: Optional[Dict[str, Any]] = None,
        resolution: Union[float, str, None] = None,
    ) -> "Config":
        """The full experiment, or with ``quick`` a small one (iterations 250..2000, resolutions
        0.2/0.3/0.5 m, 2 runs, 2000 RRT* iterations for Table 1). ``paper_reference=None``
        detects the paper's field by its file name."""
        if paper_reference is None:
            paper_reference = bool(terrain) and PAPER_FIELD_NAME in os.path.basename(str(terrain))
        c = cls(out=out, terrain=terrain, start=start, goal=goal, quick=quick, threads=threads,
                paper_reference=bool(paper_reference), step=step, simulate=simulate, preprocess=preprocess,
                progress=progress, max_slope=max_slope, source=dict(source or {}),
                robot=robot.to_dict() if robot is not None else None, robot_config=robot_config)
        if quick:
            c.iterations_sweep = [250, 500, 1000, 2000]
            c.resolutions = [0.2, 0.3, 0.5]
            c.runs = 2
            c.table_iterations = 2000
        if runs is not None:
            c.runs = runs
        if iterations is not None:
            c.table_iterations = iterations
        if resolution is not None:
            c.resolution = resolution
        c.add_resolution_to_sweep()
        return c

    def add_resolution_to_sweep(self) -> None:
        """Puts the main resolution (once it is a number) into the Dijkstra sweep."""
        r = self.resolution
        if not isinstance(r, str) and all(abs(r - x) > 1e-12 for x in self.resolutions):
            self.resolutions = sorted(self.resolutions + [float(r)])

    def command(self) -> str:
        """The command line that runs this configuration."""
        parts = ["roughplan", "reproduce"]
        if self.terrain:
            parts += ["--terrain", self.terrain]
        for name in ("topic", "message", "layer"):
            if self.source.get(name) is not None:
                parts += [f"--{name}", str(self.source[name])]
        if self.start:
            parts += ["--start", f"{self.start[0]:g},{self.start[1]:g}"]
        if self.goal:
            parts += ["--goal", f"{self.goal[0]:g},{self.goal[1]:g}"]
        if self.quick:
            parts.append("--quick")
        if self.preprocess != "paper":
            parts += ["--preprocess", self.preprocess]
        if self.resolution != 0.3:
            parts += ["--resolution", self.resolution if isinstance(self.resolution, str) else f"{self.resolution:g}"]
        parts += ["--runs", str(self.runs)]
        if self.table_iterations != (2000 if self.quick else 10000):
            parts += ["--iterations", str(self.table_iterations)]
        if self.threads:
            parts += ["--threads", str(self.threads)]
        if self.step != problem.DEFAULT_STEP:
            parts += ["--step", f"{self.step:g}"]
        if self.paper_reference:
            parts.append("--paper-reference")
        if self.max_slope is not None:
            parts += ["--max-slope", f"{self.max_slope:g}"]
        if self.robot_config:
            parts += ["--robot-config", self.robot_config]
        elif self.robot is not None:
            parts.append("--robot")
        if not self.simulate:
            parts.append("--no-simulate")
        parts += ["--out", self.out]
        if self.html:
            parts += ["--html", self.html]
        return " ".join(parts)


# --------------------------------------------------------------------------- building blocks


def planning_metrics(planner: str, terrain: roughplan.Terrain, limits: Optional[Any] = None) -> Dict[str, Any]:
    """The metric objects a planner plans Table 1 with (the combined scales fixed for the
    terrain under ``limits``; RRT*'s height metric with the subsampled rule)."""
    return {m: problem.make_metric(m, planner, terrain, limits=limits) for m in TABLE_METRICS}


@dataclass(frozen=True)
class PathMeasures:
    """The paper's four Table 1 measures of a path."""

    distance_m: float
    height_m: float
    inclination_deg: float
    max_angle_deg: float

    @classmethod
    def of(cls, e: roughplan.Evaluation) -> "PathMeasures":
        return cls(e.distance, e.height_variation, e.inclination_deg, e.max_slope_deg)

    def columns(self, prefix: str = "") -> Dict[str, Any]:
        """The measures as table columns, each name prefixed by ``prefix``."""
        return {prefix + f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Measures(PathMeasures):
    """Everything the one evaluator measures of a planned path at one step."""

    energy_j: float
    combined_cost: Optional[float]
    planar_length_m: float
    samples: int

    @classmethod
    def of(cls, e: roughplan.Evaluation) -> "Measures":
        """From an evaluation whose first metric (if any) is the fixed combined metric."""
        return cls(e.distance, e.height_variation, e.inclination_deg, e.max_slope_deg, e.energy_j,
                   e.cost(0) if e.costs else None, e.planar_length, e.samples)


@dataclass(frozen=True)
class RrtRuns:
    """A batch of RRT* runs behind one Table 1 row: its size and cost and time statistics."""

    iterations: int
    runs: int
    found: int
    cost_min: Optional[float]
    cost_median: Optional[float]
    cost_max: Optional[float]
    seconds_median: Optional[float]

    @classmethod
    def of(cls, iterations: int, summary: roughplan.BatchSummary) -> "RrtRuns":
        c, t = summary.cost, summary.seconds
        return cls(iterations, summary.runs, summary.found, c.min if c else None, c.median if c else None,
                   c.max if c else None, t.median if t else None)

    def columns(self) -> Dict[str, Any]:
        return {"iterations": self.iterations, "rrt_runs": self.runs, "rrt_found": self.found,
                "rrt_cost_min": self.cost_min, "rrt_cost_median": self.cost_median,
                "rrt_cost_max": self.cost_max, "rrt_seconds_median": self.seconds_median}


@dataclass(frozen=True)
class Driven:
    """How the simulated robot drove a path, and the driven path's measures (None when the
    evaluator could not measure it: ``error`` says why)."""

    outcome: str
    max_cross_track_m: Optional[float]
    max_tilt: Optional[float]
    measures: Optional[PathMeasures] = None
    error: Optional[str] = None

    def columns(self) -> Dict[str, Any]:
        out: Dict[str, Any] = {"driven_outcome": self.outcome, "driven_max_cross_track_m": self.max_cross_track_m,
                               "driven_max_tilt": self.max_tilt}
        if self.measures is not None:
            out.update(self.measures.columns("driven_"))
        if self.error is not None:
            out["driven_error"] = self.error
        return out


@dataclass
class Table1Row:
    """One planner x metric row of Table 1."""

    planner: str
    metric: str
    found: bool
    step_m: float
    planning_s: Optional[float] = None
    planner_cost: Optional[float] = None
    measures: Optional[Measures] = None
    #: The path's cost in each of its planner's metrics on its own vertices, by metric name.
    own_costs: Dict[str, float] = field(default_factory=dict)
    rrt: Optional[RrtRuns] = None
    rrt_seed: Optional[int] = None
    paper: Optional[PathMeasures] = None
    paper_driven: Optional[PathMeasures] = None
    driven: Optional[Driven] = None
    driven_error: Optional[str] = None

    def columns(self) -> Dict[str, Any]:
        """The row as the columns of table1.csv (:data:`TABLE_COLUMNS`; absent ones left out)."""
        out: Dict[str, Any] = {"planner": self.planner, "metric": self.metric, "found": self.found,
                               "step_m": self.step_m}
        if self.planning_s is not None:
            out["planning_s"] = self.planning_s
        if self.planner_cost is not None or self.planner == "dijkstra":
            out["planner_cost"] = self.planner_cost
        if self.measures is not None:
            out.update(self.measures.columns())
        out.update({f"own_cost_{name}": c for name, c in self.own_costs.items()})
        if self.rrt is not None:
            out.update(self.rrt.columns())
        if self.rrt_seed is not None:
            out["rrt_seed"] = self.rrt_seed
        if self.paper is not None:
            out.update(self.paper.columns("paper_"))
        if self.paper_driven is not None:
            out.update(self.paper_driven.columns("paper_driven_"))
        if self.driven is not None:
            out.update(self.driven.columns())
        if self.driven_error is not None:
            out["driven_error"] = self.driven_error
        return {c: out[c] for c in TABLE_COLUMNS if c in out}


def measure(path: np.ndarray, terrain: roughplan.Terrain, step: float, fixed: Sequence[Any]) -> Measures:
    """The one evaluator's Table 1 measures of a path at ``step`` (``fixed``: the fixed
    combined metric, or nothing)."""
    return Measures.of(roughplan.evaluate(path, terrain, step=step, metrics=list(fixed)))


def own_costs(path: np.ndarray, terrain: roughplan.Terrain, metrics: Dict[str, Any],
              step: Optional[float] = None) -> Dict[str, float]:
    """The path's cost in each of its planner's metrics in the planner's own sampling (what
    planners minimise), by metric name: on its own vertices (``step=None``), or, for Lazy
    Theta*, which costs a segment over pieces no longer than a grid diagonal, at that step."""
    e = roughplan.evaluate(path, terrain, step=step, metrics=list(metrics.values()))
    return {name: float(c) for name, (_, c) in zip(metrics, e.costs)}


def median_run(runs: Sequence[Any]) -> Optional[Any]:
    """The median-cost run among the found ones (the lower middle one for an even count)."""
    found = sorted((r for r in runs if r.found), key=lambda r: r.cost)
    return found[(len(found) - 1) // 2] if found else None


def _finite(values: Sequence[float]) -> List[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


def _median(values: Sequence[float]) -> float:
    v = _finite(values)
    return float(np.median(v)) if v else float("nan")


def machine() -> Dict[str, Any]:
    import matplotlib

    try:
        load = os.getloadavg()
    except (AttributeError, OSError):
        load = None
    return {
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "roughplan": roughplan.__version__,
        "numpy": np.__version__,
        "matplotlib": matplotlib.__version__,
        "load_average_at_start": list(load) if load else None,
    }


def simulation_available() -> bool:
    return hasattr(roughplan, "simulate")


def drive(terrain: roughplan.Terrain, path: np.ndarray, step: float,
          robot: Optional[roughplan.Robot] = None) -> Tuple[Driven, np.ndarray]:
    """Drives a path with ``roughplan.simulate`` (the robot's geometry, default the
    EspeleoRobô) and measures the driven path with the same evaluator, resampled every ``step``
    metres of arc length first (``SimResult.driven_path_resampled``). Returns the result and
    the driven x, y."""
    sim = roughplan.simulate(terrain, path, robot=robot)
    traj = np.asarray(sim.trajectory, dtype=float)
    outcome, cross, tilt = str(sim.outcome), _float(sim.max_cross_track_error), _float(sim.max_tilt)
    try:
        e = roughplan.evaluate(sim.driven_path_resampled(step), terrain, step=step)
        driven = Driven(outcome, cross, tilt, measures=PathMeasures.of(e))
    except ValueError as ex:
        driven = Driven(outcome, cross, tilt, error=" ".join(str(ex).split()))
    return driven, traj[:, 1:3]


def _float(v: Any) -> Optional[float]:
    try:
        return None if v is None else float(v)
    except (TypeError, ValueError):
        return None


# --------------------------------------------------------------------------- the experiment


def run(config: Config) -> Dict[str, Any]:
    """Runs the experiment described by ``config`` and writes its outputs to ``config.out``.
    Returns the results (also written to ``results.json``)."""
    t_begin = time.perf_counter()
    os.makedirs(config.out, exist_ok=True)
    spec = config.terrain or problem.DEFAULT_TERRAIN
    mach = machine()
    timings: Dict[str, float] = {}

    t0 = time.perf_counter()
    terrain = problem.load_terrain(spec, config.resolution, config.preprocess, config.source)
    timings["terrain"] = time.perf_counter() - t0
    if config.resolution == "auto":
        # The automatic choice becomes the experiment's resolution (and joins the sweep).
        config.resolution = float(terrain.resolution)
        config.add_resolution_to_sweep()
    if config.start is None or config.goal is None:
        ds, dg = problem.default_query(terrain)
        start = config.start or ds
        goal = config.goal or dg
    else:
        start, goal = config.start, config.goal
    problem.check_point(terrain, start, "start")
    problem.check_point(terrain, goal, "goal")
    simulate = config.simulate and simulation_available()
    seeds = list(range(config.runs))
    # The paper planned without limits; --max-slope plans every path under a slope limit (the
    # simulated robot cannot climb much beyond atan(friction) = 45 degrees).
    robot = roughplan.Robot(**config.robot) if config.robot is not None else None
    limits = (roughplan.Limits(max_slope=config.max_slope, robot=robot)
              if config.max_slope is not None or robot is not None else None)

    total = (len(config.iterations_sweep) * config.runs + len(config.resolutions) * config.runs
             + len(TABLE_METRICS) * (2 + config.runs) + (3 * len(TABLE_METRICS) if simulate else 0) + 3)
    bar = StageProgress(total, enabled=config.progress, desc="reproduce")
    log = sys.stderr if config.progress else None
    if log:
        print(f"roughplan reproduce: {spec} at {terrain.resolution:g} m ({terrain.shape[1]} x {terrain.shape[0]} "
              f"nodes), start {start}, goal {goal}, {config.runs} runs, {mach['cpu_count']} cores"
              f"{', quick' if config.quick else ''}", file=log)
        if terrain.point_density is not None:
            print(f"resolution auto: {terrain.binning_resolution:g} m from a density of "
                  f"{terrain.point_density:.1f} points/m^2", file=log)

    # ---- Figs. 7 and 8: RRT* against iterations
    t0 = time.perf_counter()
    distance = roughplan.Distance()
    rrt_sweep = []
    for n in config.iterations_sweep:
        bar.stage(f"Fig. 7/8: RRT* {n} iterations x {config.runs}")
        runs = roughplan.rrt_star_batch(terrain, start, goal, seeds=seeds, threads=config.threads,
                                        iterations=n, metric=distance, limits=limits, progress=bar.callback())
        entries = []
        for r in runs:
            d = roughplan.evaluate(r.path, terrain, step=config.step).distance if r.found else float("nan")
            entries.append({"seed": r.seed, "found": r.found, "seconds": r.seconds,
                            "cost": r.cost if r.found else float("nan"), "distance_m": d})
        rrt_sweep.append({"iterations": n, "runs": entries})
        if not bar.interactive:  # a live bar has counted the runs as they finished
            bar.advance(config.runs)
    timings["rrt_sweep"] = time.perf_counter() - t0

    # ---- Figs. 7 and 8: Dijkstra against resolution
    t0 = time.perf_counter()
    dijkstra_sweep = []
    for res in config.resolutions:
        bar.stage(f"Fig. 7/8: Dijkstra {res:g} m x {config.runs}")
        tl = time.perf_counter()
        t_r = terrain if abs(res - float(config.resolution)) < 1e-12 else problem.load_terrain(spec, res, config.preprocess, config.source)
        load_s = time.perf_counter() - tl if t_r is not terrain else timings["terrain"]
        entry: Dict[str, Any] = {"resolution_m": res, "shape": list(t_r.shape), "terrain_seconds": load_s,
                                 "seconds": [], "found": False, "distance_m": float("nan"),
                                 "cost": float("nan"), "nodes_expanded": 0}
        try:
            result = None
            for _ in seeds:
                result = roughplan.dijkstra(t_r, start, goal, metric=distance, limits=limits)
                entry["seconds"].append(result.seconds)
            if result is not None and result.found:
                entry.update(found=True, cost=result.cost, nodes_expanded=result.nodes_expanded,
                             distance_m=roughplan.evaluate(result.path, t_r, step=config.step).distance)
        except ValueError as ex:  # the start or goal on an unknown cell of this grid
            entry["error"] = " ".join(str(ex).split())
        dijkstra_sweep.append(entry)
        bar.advance(config.runs)
    timings["dijkstra_sweep"] = time.perf_counter() - t0

    # ---- Table 1 and Fig. 9
    t0 = time.perf_counter()
    fixed = [problem.make_metric("combined", "dijkstra", terrain)]
    plan_metrics = {p: planning_metrics(p, terrain, limits) for p in PLANNERS}
    table: List[Table1Row] = []
    paths: Dict[Tuple[str, str], np.ndarray] = {}
    for m in TABLE_METRICS:
        bar.stage(f"Table 1: Dijkstra {m}")
        dj = roughplan.dijkstra(terrain, start, goal, metric=plan_metrics["dijkstra"][m], limits=limits)
        row = Table1Row("dijkstra", m, dj.found, config.step, planning_s=dj.seconds,
                        planner_cost=dj.cost if dj.found else None)
        if dj.found:
            paths[("dijkstra", m)] = dj.path
            row.measures = measure(dj.path, terrain, config.step, fixed)
            row.own_costs = own_costs(dj.path, terrain, plan_metrics["dijkstra"])
        table.append(row)
        bar.advance(1)

        bar.stage(f"Table 1: Lazy Theta* {m}")
        t = roughplan.theta_star(terrain, start, goal, metric=plan_metrics["thetastar"][m], limits=limits)
        row = Table1Row("thetastar", m, t.found, config.step, planning_s=t.seconds,
                        planner_cost=t.cost if t.found else None)
        if t.found:
            paths[("thetastar", m)] = t.path
            row.measures = measure(t.path, terrain, config.step, fixed)
            row.own_costs = own_costs(t.path, terrain, plan_metrics["thetastar"],
                                      step=math.sqrt(2.0) * terrain.resolution)
        table.append(row)
        bar.advance(1)

        bar.stage(f"Table 1: RRT* {m}, {config.table_iterations} iterations x {config.runs}")
        runs = roughplan.rrt_star_batch(terrain, start, goal, seeds=seeds, threads=config.threads,
                                        iterations=config.table_iterations, metric=plan_metrics["rrtstar"][m],
                                        limits=limits, progress=bar.callback())
        best = median_run(runs)
        row = Table1Row("rrtstar", m, best is not None, config.step,
                        rrt=RrtRuns.of(config.table_iterations, roughplan.summarize(runs)))
        if best is not None:
            paths[("rrtstar", m)] = best.path
            row.planning_s, row.planner_cost, row.rrt_seed = best.seconds, best.cost, best.seed
            row.measures = measure(best.path, terrain, config.step, fixed)
            row.own_costs = own_costs(best.path, terrain, plan_metrics["rrtstar"])
        table.append(row)
        if not bar.interactive:  # a live bar has counted the runs as they finished
            bar.advance(config.runs)
    table.sort(key=lambda r: (PLANNERS.index(r.planner), TABLE_METRICS.index(r.metric)))
    timings["table1"] = time.perf_counter() - t0

    if config.paper_reference:
        for row in table:
            ref = PAPER_TABLE1.get((row.planner, row.metric))
            if ref:
                row.paper = PathMeasures(*ref["planned"])
                row.paper_driven = PathMeasures(*ref["driven"])

    # ---- driving the paths
    driven: Dict[Tuple[str, str], np.ndarray] = {}
    if simulate:
        t0 = time.perf_counter()
        for row in table:
            key = (row.planner, row.metric)
            bar.stage(f"simulation: {PLANNER_NAMES[key[0]]} {key[1]}")
            if key in paths:
                try:
                    row.driven, driven[key] = drive(terrain, paths[key], config.step, robot)
                except (ValueError, RuntimeError) as ex:
                    row.driven_error = " ".join(str(ex).split())
            bar.advance(1)
        timings["simulation"] = time.perf_counter() - t0
    rows = [row.columns() for row in table]

    # ---- outputs
    t0 = time.perf_counter()
    results: Dict[str, Any] = {
        "config": {**asdict(config), "command": config.command()},
        "terrain": {"spec": spec, "resolution_m": terrain.resolution, "shape": list(terrain.shape),
                    "bounds_m": list(terrain.bounds), "known_fraction": terrain.known_fraction,
                    "height_range_m": list(terrain.height_range),
                    "preprocess": None if problem.is_synthetic(spec) else config.preprocess},
        "start": list(start),
        "goal": list(goal),
        "machine": mach,
        "simulation": simulate,
        "rrt_sweep": rrt_sweep,
        "dijkstra_sweep": dijkstra_sweep,
        "table1": rows,
        "combined_scales": list(getattr(fixed[0], "scales", None) or ()),
        "no_path": [[r["planner"], r["metric"]] for r in rows if not r.get("found")],
    }
    figures = write_figures(config, terrain, start, goal, results, paths, driven, bar)
    if config.html:
        bar.stage("3D view")
        write_view(config.html, terrain, start, goal, paths, driven, spec)
    bar.close("figures written")
    results["figures"] = figures
    results["checks"] = checks(results)
    write_csv(os.path.join(config.out, "table1.csv"), rows, TABLE_COLUMNS)
    with atomic_write(os.path.join(config.out, "table1.md")) as f:
        f.write(table1_markdown(results))
    timings["outputs"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_begin
    results["timings_s"] = timings
    with atomic_write(os.path.join(config.out, "report.md")) as f:
        f.write(report_markdown(results))
    with atomic_write(os.path.join(config.out, "results.json")) as f:
        json.dump(_jsonable(results), f, indent=1)
    if config.progress:
        print(summary_text(results), file=sys.stdout)
    if results["no_path"]:
        print(f"roughplan: {no_path_text(results)}", file=sys.stderr)
    return results


def fmt_xy(p: Sequence[float]) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def no_path_text(results: Dict[str, Any]) -> str:
    """One line naming the planner and metric pairs that found no path, or ""."""
    missing = results.get("no_path") or []
    if not missing:
        return ""
    by: Dict[str, List[str]] = {}
    for planner, metric in missing:
        by.setdefault(PLANNER_NAMES[planner], []).append(metric)
    which = "; ".join(f"{p} ({', '.join(ms)})" for p, ms in by.items())
    lim = results["config"].get("max_slope")
    under = f" under a max slope of {lim:g} deg" if lim is not None else ""
    return f"no path from {fmt_xy(results['start'])} to {fmt_xy(results['goal'])}{under}: {which}"


def no_path_section(results: Dict[str, Any]) -> List[str]:
    text = no_path_text(results)
    if not text:
        return []
    return ["## No path", "",
            f"**{text[0].upper() + text[1:]}.** Their rows of Table 1 are empty (–) and their panels of "
            "Fig. 9 say so; the command exits with status 3.", ""]


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


# --------------------------------------------------------------------------- figures


def write_figures(
    config: Config,
    terrain: roughplan.Terrain,
    start: Tuple[float, float],
    goal: Tuple[float, float],
    results: Dict[str, Any],
    paths: Dict[Tuple[str, str], np.ndarray],
    driven: Dict[Tuple[str, str], np.ndarray],
    bar: Optional[StageProgress] = None,
) -> Dict[str, str]:
    from roughplan import plot

    bar = bar or StageProgress(3, enabled=False)
    bar.stage("Fig. 7")
    mach = results["machine"]
    threads = config.threads or mach["cpu_count"]
    its = [e["iterations"] for e in results["rrt_sweep"]]
    res = [e["resolution_m"] for e in results["dijkstra_sweep"]]
    note7 = (f"Times of this library (Rust, release build) on this machine ({mach['cpu_count']} cores, RRT* runs "
             f"{threads} at a time, each timed in its own thread); not the paper's Matlab times. "
             f"Dijkstra time excludes building the grid.")
    fig = plot.time_figure(
        its, [[r["seconds"] for r in e["runs"]] for e in results["rrt_sweep"]],
        res, [e["seconds"] for e in results["dijkstra_sweep"]], config.runs, note=note7)
    f7 = plot.save(fig, os.path.join(config.out, "fig7_time.png"))
    bar.advance(1)
    bar.stage("Fig. 8")

    note8 = (f"Distance = the evaluator's 3D length at a {config.step:g} m step, heights re-read from the terrain the "
             f"path was planned on (RRT*: the {float(config.resolution):g} m heightfield; Dijkstra: each grid's own).")
    rrt_d = [_finite([r["distance_m"] for r in e["runs"]]) for e in results["rrt_sweep"]]
    fig = plot.distance_figure(its, rrt_d, res, [e["distance_m"] for e in results["dijkstra_sweep"]], config.runs,
                               reference_resolution=float(config.resolution), note=note8)
    f8 = plot.save(fig, os.path.join(config.out, "fig8_distance.png"))
    bar.advance(1)
    bar.stage("Fig. 9")

    def labelled(planner: str, source: Dict[Tuple[str, str], np.ndarray], col: str) -> List[Tuple[str, str, np.ndarray]]:
        out = []
        for m in PAPER_METRICS:
            if (planner, m) in source:
                row = next(r for r in results["table1"] if r["planner"] == planner and r["metric"] == m)
                d = row.get(col)
                label = f"{m} ({d:.1f} m)" if isinstance(d, float) and math.isfinite(d) else m
                out.append((label, m, source[(planner, m)]))
        return out

    def absent(planner: str, source: Dict[Tuple[str, str], np.ndarray], why: str) -> str:
        gone = [m for m in PAPER_METRICS if (planner, m) not in source]
        return f"{why} ({', '.join(gone)})" if gone else ""

    panels = []
    missing: Dict[str, str] = {}
    for p in PLANNERS:
        name = PLANNER_NAMES[p]
        iters = f", median of {config.runs} runs at {config.table_iterations} iterations" if p == "rrtstar" else \
            f" on the {float(config.resolution):g} m grid"
        title = f"{name} planned{iters}"
        panels.append((title, labelled(p, paths, "distance_m")))
        missing[title] = absent(p, paths, f"no path from {fmt_xy(start)} to {fmt_xy(goal)}")
        if driven:
            dtitle = f"{name} driven in simulation"
            panels.append((dtitle, labelled(p, driven, "driven_distance_m")))
            missing[dtitle] = absent(p, driven, "not driven: no planned path or the simulation failed")
    fig = plot.paths_figure(terrain, panels, start, goal, ncols=2,
                            title=f"Fig. 9: paths of the four metrics on {os.path.basename(results['terrain']['spec'])}",
                            note="" if driven else "Driven paths: the simulation is not available in this build.",
                            missing=missing)
    f9 = plot.save(fig, os.path.join(config.out, "fig9_paths.png"))
    bar.advance(1)
    return {"fig7": os.path.basename(f7), "fig8": os.path.basename(f8), "fig9": os.path.basename(f9)}


def write_view(
    out: str,
    terrain: roughplan.Terrain,
    start: Tuple[float, float],
    goal: Tuple[float, float],
    paths: Dict[Tuple[str, str], np.ndarray],
    driven: Dict[Tuple[str, str], np.ndarray],
    spec: str,
) -> str:
    """The 3D view of Fig. 9 (every planned path, and the driven ones) as one offline HTML file."""
    from roughplan import view
    from roughplan.plot import METRIC_COLOURS

    items = []
    for (planner, m), p in sorted(paths.items(), key=lambda kv: (PLANNERS.index(kv[0][0]), TABLE_METRICS.index(kv[0][1]))):
        items.append(view.ViewPath(f"{PLANNER_NAMES[planner]} {m}", p, color=METRIC_COLOURS[m],
                                   dash="dash" if planner == "rrtstar" else "solid"))
        if (planner, m) in driven:
            items.append(view.ViewPath(f"{PLANNER_NAMES[planner]} {m}, driven", driven[(planner, m)],
                                       color=METRIC_COLOURS[m], dash="dot", width=4.0))
    title = f"Fig. 9 in 3D: {os.path.basename(spec)} at {terrain.resolution:g} m"
    return view.write_html(terrain, items, out=out, start=start, goal=goal, title=title)


# --------------------------------------------------------------------------- checks ("reading")


def _row(rows: List[Dict[str, Any]], planner: str, metric: str) -> Optional[Dict[str, Any]]:
    return next((r for r in rows if r["planner"] == planner and r["metric"] == metric and r.get("found")), None)


def checks(results: Dict[str, Any]) -> List[Dict[str, Any]]:
    """The automatic reading: each claim of the paper, whether it holds here, and the numbers."""
    rows = results["table1"]
    out: List[Dict[str, Any]] = []

    def add(claim: str, holds: Optional[bool], detail: str) -> None:
        out.append({"claim": claim, "holds": holds, "detail": detail})

    own_column = (("distance", "distance_m"), ("height", "height_m"), ("slope", "inclination_deg"),
                  ("slope", "max_angle_deg"))
    for p in PLANNERS:
        name = PLANNER_NAMES[p]
        for metric, col in own_column:
            what = COLUMN_NAMES[col]
            cand = {m: _row(rows, p, m) for m in PAPER_METRICS}
            vals = {m: r[col] for m, r in cand.items() if r is not None and r.get(col) is not None}
            claim = f"{name}: the {metric} path has the least {what} of the four {name} paths"
            if metric not in vals:
                add(claim, None, "no path")
                continue
            best = min(vals, key=lambda m: vals[m])
            holds = vals[metric] <= vals[best] + 1e-9
            detail = ", ".join(f"{m} {v:.3f}" for m, v in vals.items())
            if not holds:
                detail += f" (least: the {best} path)"
            add(claim, holds, detail)
    # The planners' own measure (each path on its own vertices, in its planner's metrics).
    for p, why in (("dijkstra", "grid optimality"), ("rrtstar", "what RRT* minimises, approximately")):
        for metric in PAPER_METRICS:
            col = f"own_cost_{metric}"
            vals = {m: r[col] for m in PAPER_METRICS if (r := _row(rows, p, m)) is not None and col in r}
            if metric in vals:
                best = min(vals, key=lambda m: vals[m])
                holds = vals[metric] <= vals[best] * (1 + 1e-9) + 1e-12
                detail = ", ".join(f"{m} {v:.3f}" for m, v in vals.items())
                if not holds:
                    detail += f" (least: the {best} path)"
                add(f"{PLANNER_NAMES[p]}: the {metric} path has the least {metric} cost on its own vertices ({why})",
                    holds, detail)
    rd, dd = _row(rows, "rrtstar", "distance"), _row(rows, "dijkstra", "distance")
    td = _row(rows, "thetastar", "distance")
    if rd and dd:
        add("RRT* distance (distance metric) <= Dijkstra distance, by the evaluator", rd["distance_m"] <= dd["distance_m"],
            f"RRT* {rd['distance_m']:.3f} m vs Dijkstra {dd['distance_m']:.3f} m (planners' own costs: "
            f"RRT* {rd['planner_cost']:.3f}, Dijkstra {dd['planner_cost']:.3f})")
    if td and dd:
        add("Lazy Theta* distance (distance metric) <= Dijkstra distance, by the evaluator",
            td["distance_m"] <= dd["distance_m"],
            f"Lazy Theta* {td['distance_m']:.3f} m vs Dijkstra {dd['distance_m']:.3f} m (planners' own costs: "
            f"Lazy Theta* {td['planner_cost']:.3f}, Dijkstra {dd['planner_cost']:.3f})")
    if td and rd:
        add("Lazy Theta* distance (distance metric) <= RRT*'s median-run distance, by the evaluator",
            td["distance_m"] <= rd["distance_m"],
            f"Lazy Theta* {td['distance_m']:.3f} m in {td['planning_s']:.3f} s vs RRT* {rd['distance_m']:.3f} m "
            f"in {rd['planning_s']:.3f} s")
    sweep = sorted((e for e in results["dijkstra_sweep"] if e.get("found")), key=lambda e: e["resolution_m"])
    if len(sweep) >= 2:
        ds = [e["distance_m"] for e in sweep]
        monotone = all(a >= b - 1e-9 for a, b in zip(ds, ds[1:]))
        add(f"Dijkstra distance grows as the grid gets finer ({sweep[0]['resolution_m']:g} m vs "
            f"{sweep[-1]['resolution_m']:g} m)", ds[0] > ds[-1],
            ", ".join(f"{e['resolution_m']:g} m: {e['distance_m']:.3f}" for e in sweep)
            + ("" if monotone else " (not monotone)"))
    meds = [(e["iterations"], _median([r["distance_m"] for r in e["runs"]])) for e in results["rrt_sweep"]]
    meds = [(n, d) for n, d in meds if math.isfinite(d)]
    if len(meds) >= 2:
        holds = meds[-1][1] <= meds[0][1]
        monotone = all(a[1] >= b[1] - 1e-9 for a, b in zip(meds, meds[1:]))
        add(f"RRT* median distance decreases with iterations ({meds[0][0]} vs {meds[-1][0]})", holds,
            ", ".join(f"{n}: {d:.3f}" for n, d in meds) + ("" if monotone else " (not monotone)"))
    drove = [r for r in rows if r.get("found") and (r.get("driven_outcome") or r.get("driven_error"))]
    if results.get("simulation") and drove:
        cfg = results["config"]
        under = ("the robot's limits" if cfg.get("robot") is not None
                 else f"a {cfg['max_slope']:g}-degree slope limit" if cfg.get("max_slope") is not None
                 else "no limits")
        per = []
        for p in PLANNERS:
            mine = [r for r in drove if r["planner"] == p]
            if mine:
                ok = [r for r in mine if r.get("driven_outcome") == "goal_reached"]
                bad = ", ".join(f"{r['metric']} {r.get('driven_outcome') or 'not driven'}" for r in mine
                                if r.get("driven_outcome") != "goal_reached")
                per.append(f"{PLANNER_NAMES[p]} {len(ok)} of {len(mine)}" + (f" ({bad})" if bad else ""))
        reached = sum(1 for r in drove if r.get("driven_outcome") == "goal_reached")
        add(f"every path planned under {under} reaches the goal in the simulation", reached == len(drove),
            f"{reached} of {len(drove)} paths reached the goal: " + "; ".join(per))
    if results["config"]["paper_reference"] and dd:
        res = results["terrain"]["resolution_m"]
        add(f"Dijkstra distance at {res:g} m is about 32 m (paper 31.944 m)", abs(dd["distance_m"] - 31.944) <= 1.0,
            f"{dd['distance_m']:.3f} m by the evaluator, {dd['planner_cost']:.3f} m planner's own cost")
    return out


# --------------------------------------------------------------------------- text outputs


def table1_markdown(results: Dict[str, Any]) -> str:
    rows = results["table1"]
    paper = results["config"]["paper_reference"]
    sim = results["simulation"]
    step = results["config"]["step"]
    header = ["planner", "metric", "distance (m)", "height (m)", "inclination (deg)", "max angle (deg)",
              "energy (J)", "planning time (s)"]
    if paper:
        header += ["paper: distance", "paper: height", "paper: inclination (max)"]
    if sim:
        header += ["driven: distance", "driven: height", "driven: inclination (max)", "outcome"]
        if paper:
            header += ["paper driven: distance", "paper driven: height", "paper driven: inclination (max)"]
    body = []
    for r in rows:
        line = [PLANNER_NAMES[r["planner"]], r["metric"], fmt(r.get("distance_m")), fmt(r.get("height_m")),
                fmt(r.get("inclination_deg"), 1), fmt(r.get("max_angle_deg"), 2), fmt(r.get("energy_j"), 1),
                fmt(r.get("planning_s"), 4)]
        if paper:
            line += [fmt(r.get("paper_distance_m")), fmt(r.get("paper_height_m")),
                     _inc(r.get("paper_inclination_deg"), r.get("paper_max_angle_deg"))]
        if sim:
            line += [fmt(r.get("driven_distance_m")), fmt(r.get("driven_height_m")),
                     _inc(r.get("driven_inclination_deg"), r.get("driven_max_angle_deg")),
                     r.get("driven_outcome") or r.get("driven_error") or "–"]
            if paper:
                line += [fmt(r.get("paper_driven_distance_m")), fmt(r.get("paper_driven_height_m")),
                         _inc(r.get("paper_driven_inclination_deg"), r.get("paper_driven_max_angle_deg"))]
        body.append(line)
    cfg = results["config"]
    notes = [
        "# Table 1",
        "",
        f"Terrain `{results['terrain']['spec']}` at {results['terrain']['resolution_m']:g} m; start "
        f"({results['start'][0]:g}, {results['start'][1]:g}), goal ({results['goal'][0]:g}, {results['goal'][1]:g}).",
        "",
        markdown_table(header, body, "ll" + "r" * (len(header) - 2)),
        "",
        f"Every path is measured by one evaluator (`roughplan.evaluate`) at a fixed step of {step:g} m: each "
        f"segment is cut into pieces of at most {step:g} m and heights are re-read from the "
        f"{results['terrain']['resolution_m']:g} m heightfield. distance = 3D length; height = the height-variation "
        f"metric (paper's three-point rule over each piece's planar length); inclination = the slope metric "
        f"(θ1 + θm + θ2 + max) summed over the pieces; max angle = the steepest slope anywhere along the path "
        f"(exact, not sampled); "
        f"energy = the energy metric (30 kg).",
        "",
        f"Dijkstra: the {cfg['resolution']:g} m 8-connected grid. Lazy Theta*: any-angle paths through the same "
        f"grid's nodes, each straight segment costed by the metric and checked against the limits (height planned "
        f"with the subsampled rule, as for RRT*). RRT*: {cfg['table_iterations']} iterations, "
        f"the median-cost run of {cfg['runs']} seeds (0..{cfg['runs'] - 1}); the height metric planned with the "
        f"subsampled rule (RRT*'s segments are long). Combined: weights 1/3 each, each cost divided by the "
        f"terrain's mean cost per metre of it (scales {', '.join(f'{s:.4g}' for s in results['combined_scales'])}). "
        f"Energy is an extra row group (not in the paper). Planning time is the planner's own time, without "
        f"building the grid.",
    ]
    if paper:
        notes += ["", "Paper columns: the paper's Table 1 (Matlab estimates, each with its own sampling of the "
                      "path, so their height and inclination totals are not on our evaluator's scale)."]
    if sim:
        notes += ["", f"Driven columns: `roughplan.simulate` drives each path; the trajectory (sampled every "
                      f"time step, far denser than {step:g} m) is first resampled every {step:g} m of arc length, "
                      f"then measured by the same evaluator. A planned path's segments are cut into ceil(L / "
                      f"{step:g} m) pieces instead, so its pieces are a little shorter on average (a 0.3 m grid "
                      f"diagonal gives five of 0.085 m): its inclination total, a sum over pieces, comes out a few "
                      f"per cent larger than a driven path's along the same line."]
    return "\n".join(notes) + "\n"


def _inc(total: Any, mx: Any) -> str:
    if total is None or (isinstance(total, float) and not math.isfinite(total)):
        return "–"
    return f"{total:.1f} ({fmt(mx, 2)})"


def report_markdown(results: Dict[str, Any]) -> str:
    cfg = results["config"]
    mach = results["machine"]
    t = results["terrain"]
    tim = results["timings_s"]
    figs = results["figures"]
    load = mach["load_average_at_start"]
    lines = [
        "# Reproduction of the paper's experiment",
        "",
        "Viana et al., *Análise e Comparação dos Algoritmos RRT\\* e Dijkstra para Planejamento de Caminhos em "
        "Terrenos Acidentados* (SBAI 2021), section 5, re-run with roughplan.",
        "",
        f"Command: `{cfg['command']}`",
        "",
        "## Parameters",
        "",
        markdown_table(["parameter", "value"], [
            ["terrain", f"`{t['spec']}`" + (f" (preprocessing: {t['preprocess']})" if t["preprocess"] else "")],
            ["grid", f"{t['shape'][1]} x {t['shape'][0]} nodes at {t['resolution_m']:g} m, "
                     f"{100 * t['known_fraction']:.1f}% known, heights {t['height_range_m'][0]:.2f}..{t['height_range_m'][1]:.2f} m"],
            ["bounds", "x {:.2f}..{:.2f} m, y {:.2f}..{:.2f} m".format(*t["bounds_m"])],
            ["start, goal", f"({results['start'][0]:g}, {results['start'][1]:g}), ({results['goal'][0]:g}, {results['goal'][1]:g})"],
            ["runs per configuration", f"{cfg['runs']} (RRT* seeds 0..{cfg['runs'] - 1})"],
            ["Fig. 7/8 RRT* iterations", ", ".join(str(n) for n in cfg["iterations_sweep"])],
            ["Fig. 7/8 Dijkstra resolutions", ", ".join(f"{r:g} m" for r in cfg["resolutions"])],
            ["Table 1 RRT* iterations", str(cfg["table_iterations"])],
            ["evaluator step", f"{cfg['step']:g} m"],
            ["slope limit when planning", "none (as the paper)" if cfg.get("max_slope") is None
             else f"{cfg['max_slope']:g} deg"],
            ["robot limits when planning", "none (planned for a point)" if cfg.get("robot") is None
             else "roll {max_roll_deg:g}, pitch up {max_pitch_up_deg:g}, pitch down {max_pitch_down_deg:g} deg, "
                  "step {max_step:g} m, clearance {min_clearance:g} m (docs/traversability.md)".format(**cfg["robot"])],
            ["RRT* threads", str(cfg["threads"] or f"all ({mach['cpu_count']})")],
            ["quick", "yes" if cfg["quick"] else "no"],
            ["paper's numbers shown", "yes" if cfg["paper_reference"] else "no"],
            ["simulation", "yes" if results["simulation"] else "not available in this build" if cfg["simulate"]
             else "skipped (--no-simulate)"],
        ], "ll"),
        "",
        *no_path_section(results),
        "## Machine and versions",
        "",
        markdown_table(["", ""], [
            ["cores (os.cpu_count())", str(mach["cpu_count"])],
            ["platform", mach["platform"]],
            ["processor", mach["processor"]],
            ["load average at start (1, 5, 15 min)", ", ".join(f"{x:.2f}" for x in load) if load else "–"],
            ["Python", mach["python"]],
            ["roughplan", mach["roughplan"]],
            ["numpy", mach["numpy"]],
            ["matplotlib", mach["matplotlib"]],
        ], "ll"),
        "",
        "## Time taken",
        "",
        markdown_table(["stage", "seconds"], [[k.replace("_", " "), f"{v:.2f}"] for k, v in tim.items()], "lr"),
        "",
        "## Fig. 7: processing time",
        "",
        f"![Fig. 7]({figs['fig7']})",
        "",
        "Planning time of RRT* (distance metric) against the number of iterations, and of Dijkstra against the "
        "grid resolution. These are this library's times on this machine, not the paper's Matlab times.",
        "",
        fig7_table(results),
        "",
        "## Fig. 8: total path distance",
        "",
        f"![Fig. 8]({figs['fig8']})",
        "",
        fig8_table(results),
        "",
        "## Fig. 9: the paths",
        "",
        f"![Fig. 9]({figs['fig9']})",
        "",
        "## Table 1",
        "",
        table1_markdown(results).split("\n", 2)[2].strip(),
        "",
        "## Reading",
        "",
    ]
    for c in results["checks"]:
        mark = {True: "holds", False: "**does not hold**", None: "n/a"}[c["holds"]]
        lines.append(f"- {c['claim']}: {mark}. {c['detail']}.")
    lines += ["", reading_notes(results), ""]
    return "\n".join(lines)


def reading_notes(results: Dict[str, Any]) -> str:
    notes = []
    failed = [c["claim"] for c in results["checks"] if c["holds"] is False]
    if any("total inclination" in c for c in failed):
        notes.append(
            "Why the slope path need not have the least total inclination at a fixed step: the paper's slope "
            "metric costs a segment θ1 + θm + θ2 + max whatever its length, so a planner minimises the angles "
            "summed per segment (on the grid a diagonal edge costs what an axis edge costs). Cut into pieces of "
            "one length, the same sum becomes a length-weighted integral of the slope along the path, which the "
            "height-variation metric (∫‖∇h‖ ds) minimises nearly directly. Measured on each path's own vertices "
            "instead (the `own_cost_*` columns of table1.csv), each metric's own Dijkstra path is best by "
            "construction.")
    if any(c.startswith("RRT*: the slope path") for c in failed):
        notes.append(
            "RRT* plans the slope metric on its own long segments (up to the steer length): θ is read at the two "
            "ends and the midpoint only, so steep stretches between them go unseen (the height metric has a "
            "subsampled rule for this; the slope metric has none), which is why RRT*'s slope path can cross "
            "steeper ground than its height path.")
    if any("RRT* distance" in c for c in failed):
        notes.append("RRT* took a longer route than Dijkstra here by the evaluator's distance.")
    if any("grid gets finer" in c for c in failed):
        notes.append(
            "The Dijkstra distance does not grow as the grid gets finer on this terrain: a finer 8-connected grid "
            "also lets the path run closer to straight, which shortens it; the paper's effect (finer grids capture "
            "more relief) needs relief that the coarser grids smooth away.")
    notes.append(
        "RRT*'s own cost of a path is measured on its long segments, so it misses relief between the vertices; "
        "the evaluator at a fixed step does not, hence the gap between `planner_cost` and `distance_m` for RRT* "
        "in table1.csv.")
    return "\n\n".join(notes)


def fig7_table(results: Dict[str, Any]) -> str:
    rows = []
    for e in results["rrt_sweep"]:
        s = [r["seconds"] for r in e["runs"]]
        rows.append([f"RRT* {e['iterations']} iterations", f"{1e3 * _median(s):.2f}", f"{1e3 * min(s):.2f}",
                     f"{1e3 * max(s):.2f}", f"{sum(r['found'] for r in e['runs'])}/{len(e['runs'])}"])
    for e in results["dijkstra_sweep"]:
        s = e["seconds"] or [float("nan")]
        rows.append([f"Dijkstra {e['resolution_m']:g} m ({e['shape'][1]} x {e['shape'][0]} nodes)",
                     f"{1e3 * _median(s):.2f}", f"{1e3 * min(s):.2f}", f"{1e3 * max(s):.2f}",
                     "yes" if e["found"] else "no"])
    return markdown_table(["configuration", "median (ms)", "min (ms)", "max (ms)", "found"], rows)


def fig8_table(results: Dict[str, Any]) -> str:
    rows = []
    for e in results["rrt_sweep"]:
        d = _finite([r["distance_m"] for r in e["runs"]])
        rows.append([f"RRT* {e['iterations']} iterations", fmt(_median(d)), fmt(min(d) if d else None),
                     fmt(max(d) if d else None)])
    for e in results["dijkstra_sweep"]:
        rows.append([f"Dijkstra {e['resolution_m']:g} m", fmt(e["distance_m"]), "", ""])
    return markdown_table(["configuration", "distance median (m)", "min (m)", "max (m)"], rows)


def summary_text(results: Dict[str, Any]) -> str:
    out = results["config"]["out"]
    lines = [
        "",
        f"roughplan reproduce: done in {results['timings_s']['total']:.1f} s "
        f"({results['machine']['cpu_count']} cores)",
        "Table 1 (evaluator at {:g} m):".format(results["config"]["step"]),
        f"  {'planner':9s} {'metric':9s} {'distance':>9s} {'height':>8s} {'inclin.':>9s} {'max deg':>8s} {'time s':>8s}",
    ]
    for r in results["table1"]:
        lines.append(
            f"  {PLANNER_NAMES[r['planner']]:9s} {r['metric']:9s} {fmt(r.get('distance_m')):>9s} "
            f"{fmt(r.get('height_m')):>8s} {fmt(r.get('inclination_deg'), 1):>9s} {fmt(r.get('max_angle_deg'), 2):>8s} "
            f"{fmt(r.get('planning_s'), 4):>8s}")
    lines.append("The paper's claims here (see report.md for the numbers and the reasons):")
    for c in results["checks"]:
        mark = {True: "yes", False: "NO ", None: "n/a"}[c["holds"]]
        lines.append(f"  [{mark}] {c['claim']}")
    lines.append(f"wrote {', '.join(os.path.join(out, f) for f in results['figures'].values())}, "
                 f"{os.path.join(out, 'table1.md')}, {os.path.join(out, 'table1.csv')}, "
                 f"{os.path.join(out, 'report.md')} and {os.path.join(out, 'results.json')}")
    return "\n".join(lines)
