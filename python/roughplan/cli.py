"""The ``roughplan`` command line: ``terrain``, ``plan``, ``reproduce``, ``bench``, ``view`` and
``traversability-check``.

Bad arguments are reported as one line on stderr (``roughplan: error: ...``) with a non-zero
exit code, never a traceback. Exit codes: 0 done, 1 bad input or a file that cannot be read or
written, 2 a bad argument, 3 no path (``EXIT_NO_PATH``), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import textwrap
import warnings
from typing import Any, Dict, List, NoReturn, Optional, Sequence, Tuple, Union

import numpy as np

import roughplan
from roughplan import problem
from roughplan._native import Terrain
from roughplan.geo import headings_deg, write_path_geojson
from roughplan.files import atomic_write

from roughplan.problem import (
    DEFAULT_RESOLUTION,
    DEFAULT_STEP,
    DEFAULT_TERRAIN,
    METRICS,
    PLANNERS,
    is_synthetic,
    make_metric,
)


class UsageError(Exception):
    """A bad command-line argument: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (raised, so ``main`` reports them)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


# --------------------------------------------------------------------------- argument parsing


#: Exit status when the query has no path (plan), or some planner and metric found none (reproduce).
EXIT_NO_PATH = 3


def parse_xy(text: str, name: str) -> Tuple[float, float]:
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise UsageError(f"--{name} must be X,Y (two numbers separated by a comma), got {text!r}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise UsageError(f"--{name} must be finite, got {text!r}")
    return (x, y)


def parse_weights(text: str) -> Tuple[float, ...]:
    """``b1,b2,b3`` or ``b1,b2,b3,b4``: three weights > 0 (distance, height, slope), or four with
    the robot's traversability term, summing to 1 (within 1e-6; then normalised exactly)."""
    parts = text.split(",")
    try:
        if len(parts) not in (3, 4):
            raise ValueError
        w = [float(p) for p in parts]
    except ValueError:
        raise UsageError(
            f"--weights must be three numbers b1,b2,b3 (distance, height, slope) or four b1,b2,b3,b4 "
            f"(and traversability), got {text!r}"
        ) from None
    if not all(math.isfinite(v) and v > 0 for v in w):
        raise UsageError(f"--weights must all be > 0 (the paper's beta_i > 0), got {text!r}")
    total = sum(w)
    if abs(total - 1.0) > 1e-6:
        raise UsageError(f"--weights must sum to 1, got {text!r} (sum {total:g})")
    return tuple(v / total for v in w)


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def resolution_arg(text: str) -> Union[float, str]:
    """``--resolution``: a number of metres > 0, or ``auto`` (from the point density)."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return positive_float(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or a number of metres > 0, got {text!r}") from None


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a whole number > 0, got {text!r}")
    return v


def nonnegative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return v


def confidence_arg(text: str) -> Optional[float]:
    if text.strip().lower() == "none":
        return None
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'none' or a number between 0 and 1, got {text!r}") from None
    if not 0.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"expected 'none' or a number between 0 and 1 (exclusive), got {text!r}")
    return v


def slope_degrees(text: str) -> float:
    v = positive_float(text)
    if v >= 90:
        raise argparse.ArgumentTypeError(f"expected an angle in degrees in (0, 90), got {text!r}")
    return v


# --------------------------------------------------------------------------- terrains


def file_options(resolution: problem.Resolution, preprocess: str = "paper") -> Dict[str, Any]:
    """:func:`roughplan.problem.file_options`, with a bad ``preprocess`` as a usage error."""
    try:
        return problem.file_options(resolution, preprocess)
    except ValueError as e:
        raise UsageError(f"--{e}") from None


def source_options(args: argparse.Namespace) -> Dict[str, Any]:
    """``Terrain.from_file`` keyword arguments from ``--classes``, ``--returns``, ``--crs`` and
    the bag options ``--topic``, ``--message``, ``--layer``."""
    out: Dict[str, Any] = {}
    classes = getattr(args, "classes", None)
    if classes:
        try:
            out["classes"] = [int(c) for c in classes.split(",")]
        except ValueError:
            raise UsageError(f"--classes {classes!r}: expected LAS class codes separated by commas, e.g. 2 or 2,9")
    returns = getattr(args, "returns", None)
    if returns:
        out["returns"] = returns if returns in ("all", "first", "last") else [
            int(r) for r in returns.split(",") if r.strip().isdigit()] or returns
    crs = getattr(args, "crs", None)
    if crs:
        out["crs"] = crs
    for name in ("topic", "message", "layer"):
        value = getattr(args, name, None)
        if value is not None:
            out[name] = value
    return out


def add_bag_options(p: argparse.ArgumentParser) -> None:
    """``--topic``, ``--message`` and ``--layer``: what to read from a ROS bag ``--terrain``."""
    p.add_argument("--topic", metavar="/TOPIC",
                   help="ROS bag input: the PointCloud2 or GridMap topic (default: the bag's only one)")
    p.add_argument("--message", type=int, metavar="N",
                   help="ROS bag input: use only the topic's message N (0 = first, -1 = last; default: all "
                        "clouds merged, or the last map)")
    p.add_argument("--layer", metavar="NAME",
                   help="ROS bag GridMap input: the layer to read (default elevation)")


def check_path_bag_target(out: str) -> None:
    """Fails early (before any planning) when the path bag cannot be written to ``out``."""
    from roughplan import ros

    try:
        ros._rosbags()
    except ImportError as e:
        raise UsageError(f"--path-bag: {e}") from None
    if os.path.lexists(out):
        raise UsageError(f"--path-bag {out!r} exists already: roughplan does not overwrite it; choose a new name")
    if out.lower().endswith((".db3", ".mcap")):
        raise UsageError(f"--path-bag {out!r}: a ROS 2 bag is a folder: give the folder's name without the "
                         f"extension (or end it in .bag for a ROS 1 bag)")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise UsageError(f"--path-bag {out!r}: the folder {parent} does not exist")


def load_terrain(spec: Optional[str], resolution: Optional[problem.Resolution], preprocess: str = "paper",
                 source: Optional[Dict[str, Any]] = None) -> Terrain:
    """:func:`roughplan.problem.load_terrain`, a missing file as a usage error, a sparse
    terrain's warning as one line on stderr, and the automatic resolution's choice printed."""
    file_options(resolution or DEFAULT_RESOLUTION, preprocess)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", problem.SparseTerrainWarning)
        try:
            terrain = problem.load_terrain(spec, resolution, preprocess, source)
        except FileNotFoundError as e:
            raise UsageError(f"--{e}") from None
        except ValueError as e:
            if source:
                raise UsageError(f"--terrain {spec!r}: {e}") from None
            raise
    for w in caught:
        warn(str(w.message))
    describe_preprocessing(terrain, resolution)
    return terrain


def describe_preprocessing(terrain: Terrain, resolution: Optional[problem.Resolution]) -> None:
    """Prints what the automatic resolution chose and how many outliers were removed."""
    if resolution == "auto" and terrain.point_density is None and terrain.binning_resolution is None:
        print(f"resolution auto: a synthetic terrain or a DEM keeps {terrain.resolution:g} m")
    if terrain.point_density is not None and terrain.binning_resolution is not None:
        print(f"resolution auto: {terrain.binning_resolution:g} m from a density of "
              f"{terrain.point_density:.1f} points/m^2 (so that about 95% of the scanned nodes get a point)")
    if terrain.outliers_removed:
        print(f"outliers: removed {terrain.outliers_removed} point(s) (statistical outlier removal)")


def warn(message: str) -> None:
    print(f"roughplan: warning: {message}", file=sys.stderr)


def check_point(terrain: Terrain, xy: Tuple[float, float], name: str) -> None:
    """:func:`roughplan.problem.check_point` as a usage error naming the option ``--NAME``."""
    try:
        problem.check_point(terrain, xy, name)
    except ValueError as e:
        raise UsageError(f"--{e}") from None


def default_query(terrain: Terrain) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """:func:`roughplan.problem.default_query` as a usage error when the terrain has no known point."""
    try:
        return problem.default_query(terrain)
    except ValueError as e:
        raise UsageError(f"{e} (--start, --goal, --resolution)") from None


def write_path(path: np.ndarray, out_dir: str, meta: Dict[str, Any]) -> Tuple[str, str]:
    """Writes path.csv (x, y, z, heading_deg) and path.json (the same columns and ``meta``)."""
    p = np.asarray(path, dtype=float)
    h = headings_deg(p)
    csv_path = os.path.join(out_dir, "path.csv")
    with atomic_write(csv_path) as f:
        f.write("x,y,z,heading_deg\n")
        for (x, y, z), hd in zip(p[:, :3], h):
            f.write(f"{float(x)!r},{float(y)!r},{float(z)!r},{float(hd)!r}\n")
    json_path = os.path.join(out_dir, "path.json")
    with atomic_write(json_path) as f:
        json.dump(
            {
                **meta,
                "frame": "terrain frame, metres; heading in degrees counter-clockwise from +x",
                "points": len(p),
                "x": p[:, 0].tolist(),
                "y": p[:, 1].tolist(),
                "z": p[:, 2].tolist(),
                "heading_deg": h.tolist(),
            },
            f,
            indent=1,
        )
    return csv_path, json_path


# --------------------------------------------------------------------------- subcommands


def terrain_summary(terrain: Terrain, name: str) -> dict:
    slopes = terrain.slope_map()
    lo, hi = terrain.height_range
    min_x, max_x, min_y, max_y = terrain.bounds
    return {
        "terrain": name,
        "shape": list(terrain.shape),
        "resolution_m": terrain.resolution,
        "bounds_m": {"min_x": min_x, "max_x": max_x, "min_y": min_y, "max_y": max_y},
        "height_range_m": [lo, hi],
        "known_fraction": terrain.known_fraction,
        "slope_deg": {
            "mean": float(np.nanmean(slopes)),
            "p95": float(np.nanpercentile(slopes, 95)),
            "max": float(np.nanmax(slopes)),
        },
    }


def cmd_terrain(args: argparse.Namespace) -> int:
    from roughplan.plot import save, terrain_figure

    terrain = load_terrain(args.terrain, args.resolution, args.preprocess, source_options(args))
    os.makedirs(args.out, exist_ok=True)
    name = args.terrain or DEFAULT_TERRAIN
    summary = terrain_summary(terrain, name)
    fig = terrain_figure(terrain, title=f"{name}: {terrain.shape[1]} x {terrain.shape[0]} nodes at {terrain.resolution:g} m")
    png = save(fig, os.path.join(args.out, "terrain.png"))
    with atomic_write(os.path.join(args.out, "terrain.json")) as f:
        json.dump(summary, f, indent=2)
    b = summary["bounds_m"]
    print(f"terrain {name}: {terrain.shape[1]} x {terrain.shape[0]} nodes at {terrain.resolution:g} m")
    print(f"  x {b['min_x']:.2f}..{b['max_x']:.2f} m, y {b['min_y']:.2f}..{b['max_y']:.2f} m")
    print(f"  heights {summary['height_range_m'][0]:.2f}..{summary['height_range_m'][1]:.2f} m, "
          f"{100 * summary['known_fraction']:.1f}% of cells known")
    s = summary["slope_deg"]
    print(f"  slope mean {s['mean']:.1f} deg, 95th percentile {s['p95']:.1f} deg, max {s['max']:.1f} deg")
    print(f"wrote {png} and {os.path.join(args.out, 'terrain.json')}")
    return 0


def evaluation_markdown(ev: Dict[str, Any]) -> str:
    e = ev["evaluation"]
    p = ev["planner"]
    rows = [
        ("total distance (3D)", f"{e['distance_m']:.3f}", "m"),
        ("planar length", f"{e['planar_length_m']:.3f}", "m"),
        ("total height variation", f"{e['height_variation_m']:.3f}", "m"),
        ("total inclination (slope metric summed)", f"{e['inclination_deg']:.2f}", "deg"),
        ("max slope angle", f"{e['max_slope_deg']:.2f}", "deg"),
        ("energy (30 kg)", f"{e['energy_j']:.1f}", "J"),
    ]
    lines = [
        f"# Path evaluation: {p['name']}, {ev['metric']} metric",
        "",
        f"Terrain `{ev['terrain']['spec']}` at {ev['terrain']['resolution_m']:g} m; start "
        f"({ev['start'][0]:g}, {ev['start'][1]:g}), goal ({ev['goal'][0]:g}, {ev['goal'][1]:g}).",
        "",
        f"Evaluated by the one evaluator at a fixed step of {e['step_m']:g} m "
        f"({e['samples']} samples; heights re-read from the terrain).",
        "",
        "| quantity | value | unit |",
        "|---|---:|---|",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines += [
        "",
        f"Cost of the path in every metric at the {e['step_m']:g} m step:",
        "",
        "| metric | cost |",
        "|---|---:|",
    ]
    lines += [f"| {k} | {v:.4f} |" for k, v in e["costs"].items()]
    lines += [
        "",
        "Planner:",
        "",
        "| planner | metric | own cost | cost re-measured on its vertices | nodes expanded | time (s) |",
        "|---|---|---:|---:|---:|---:|",
        f"| {p['name']} | {ev['metric']} | {p['cost']:.4f} | {p['cost_on_own_vertices']:.4f} | "
        f"{p['nodes_expanded']} | {p['seconds']:.4f} |",
        "",
    ]
    return "\n".join(lines)


def robot_of_args(args: argparse.Namespace) -> Optional[roughplan.Robot]:
    """The robot of ``--robot`` (the EspeleoRobô's defaults) or ``--robot-config FILE.toml``."""
    from roughplan.traversability import load_robot_config

    path = getattr(args, "robot_config", None)
    if path is not None:
        if not os.path.isfile(path):
            raise UsageError(f"--robot-config {path!r}: no such file")
        try:
            return load_robot_config(path)
        except ValueError as e:
            raise UsageError(f"--robot-config: {e}") from None
    return roughplan.Robot() if getattr(args, "robot", False) else None


def add_robot_options(parser: argparse.ArgumentParser, what: str) -> None:
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--robot", action="store_true",
                   help=f"{what} the EspeleoRobô's footprint limits (roll, pitch, step between wheels, "
                        "belly clearance; see docs/traversability.md)")
    g.add_argument("--robot-config", metavar="FILE.toml",
                   help="as --robot with the robot's fields from a TOML file (any of chassis_length, ..., "
                        "max_roll_deg, max_pitch_up_deg, max_pitch_down_deg, max_step, min_clearance)")


def cmd_plan(args: argparse.Namespace) -> int:
    from roughplan.plot import PLANNER_NAMES, save, terrain_figure

    if args.weights is not None and args.metric != "combined":
        raise UsageError("--weights only applies to --metric combined")
    if args.planner != "rrtstar":
        for opt, val in (("--iterations", args.iterations), ("--seed", args.seed),
                         ("--goal-radius", args.goal_radius)):
            if val is not None:
                raise UsageError(f"{opt} only applies to --planner rrtstar")
        if args.informed:
            raise UsageError("--informed only applies to --planner rrtstar")
    weights = parse_weights(args.weights) if args.weights is not None else None
    start = parse_xy(args.start, "start") if args.start else None
    goal = parse_xy(args.goal, "goal") if args.goal else None
    if args.html:
        check_html_target(args.html)
    if args.path_bag:
        check_path_bag_target(args.path_bag)
        if not args.path_topic.startswith("/"):
            raise UsageError(f"--path-topic {args.path_topic!r}: a ROS topic name starts with '/', e.g. /path")
    terrain = load_terrain(args.terrain, args.resolution, args.preprocess, source_options(args))
    if start is None or goal is None:
        ds, dg = default_query(terrain)
        start, goal = start or ds, goal or dg
    check_point(terrain, start, "start")
    check_point(terrain, goal, "goal")
    robot = robot_of_args(args)
    limits = (roughplan.Limits(max_slope=args.max_slope, robot=robot)
              if args.max_slope is not None or robot is not None else None)
    metric = make_metric(args.metric, args.planner, terrain, weights, limits, robot=robot)

    r: Union[roughplan.PlanResult, roughplan.RrtStarResult]
    if args.planner == "rrtstar":
        iterations = args.iterations if args.iterations is not None else 10000
        seed = args.seed if args.seed is not None else 0
        r = roughplan.rrt_star(
            terrain, start, goal, metric=metric, limits=limits, iterations=iterations, seed=seed,
            informed=args.informed, goal_radius=args.goal_radius if args.goal_radius is not None else 0.5,
        )
        extra: Dict[str, Any] = {"iterations": r.iterations, "seed": r.seed, "informed": r.informed,
                                 "steer_length_m": r.steer_length, "tree_nodes": r.nodes}
    else:
        fn = {"dijkstra": roughplan.dijkstra, "astar": roughplan.astar,
              "thetastar": roughplan.theta_star}[args.planner]
        r = fn(terrain, start, goal, metric=metric, limits=limits)
        extra = {}
    name = PLANNER_NAMES[args.planner]
    if not r.found:
        hint = " (try more --iterations)" if args.planner == "rrtstar" else ""
        lim = f" under a max slope of {args.max_slope:g} deg" if args.max_slope is not None else ""
        print(f"roughplan: {name} found no path from {start[0]:g},{start[1]:g} to {goal[0]:g},{goal[1]:g}"
              f"{lim}{hint}; nothing written", file=sys.stderr)
        return EXIT_NO_PATH

    os.makedirs(args.out, exist_ok=True)
    eval_metrics: List[Any] = [roughplan.Distance(), roughplan.HeightVariation(), roughplan.Slope(),
                    make_metric("combined", args.planner, terrain, weights, limits, robot=robot), roughplan.Energy()]
    eval_names = ["distance", "height", "slope", "combined", "energy"]
    if robot is not None or args.metric == "traversability" or (weights is not None and len(weights) == 4):
        eval_metrics.append(make_metric("traversability", args.planner, terrain, limits=limits, robot=robot))
        eval_names.append("traversability")
    e = roughplan.evaluate(r.path, terrain, step=args.step, metrics=eval_metrics, limits=limits)
    own = roughplan.evaluate(r.path, terrain, step=None, metrics=[metric], limits=limits)
    costs = {name: cost for name, (_, cost) in zip(eval_names, e.costs)}
    spec = args.terrain or DEFAULT_TERRAIN
    ev: Dict[str, Any] = {
        "terrain": {"spec": spec, "resolution_m": terrain.resolution, "shape": list(terrain.shape),
                    "bounds_m": list(terrain.bounds),
                    "preprocess": None if is_synthetic(spec) else args.preprocess},
        "start": list(start),
        "goal": list(goal),
        "metric": args.metric,
        "weights": list(weights) if weights else None,
        "max_slope_deg": args.max_slope,
        "planner": {
            "name": name,
            "cost": r.cost,
            "cost_on_own_vertices": own.cost(0),
            "found": r.found,
            "nodes_expanded": r.nodes_expanded,
            "seconds": r.seconds,
            **extra,
        },
        "evaluation": {
            "step_m": args.step,
            "distance_m": e.distance,
            "planar_length_m": e.planar_length,
            "height_variation_m": e.height_variation,
            "inclination_deg": e.inclination_deg,
            "max_slope_deg": e.max_slope_deg,
            "energy_j": e.energy_j,
            "samples": e.samples,
            "costs": costs,
        },
    }
    meta = {"planner": name, "metric": args.metric, "cost": r.cost, "start": list(start), "goal": list(goal),
            "terrain": spec}
    csv_path, json_path = write_path(r.path, args.out, meta)
    write_path_geojson(r.path, os.path.join(args.out, "path.geojson"), terrain.crs, meta)
    for layer in args.geotiff or []:
        if layer == "heights":
            terrain.write_geotiff(os.path.join(args.out, "heights.tif"))
        elif layer == "slope":
            terrain.write_geotiff(os.path.join(args.out, "slope.tif"), terrain.slope_map())
        elif layer == "cost":
            terrain.write_geotiff(os.path.join(args.out, "cost_to_come.tif"),
                                  roughplan.cost_to_come(terrain, start, metric=metric, limits=limits))
    written_bag = write_path_bag(args, r.path) if args.path_bag else None
    with atomic_write(os.path.join(args.out, "evaluation.json")) as f:
        json.dump(ev, f, indent=2)
    with atomic_write(os.path.join(args.out, "evaluation.md")) as f:
        f.write(evaluation_markdown(ev))
    title = (f"{name}, {args.metric} metric on {spec} ({terrain.resolution:g} m): "
             f"{e.distance:.2f} m, max slope {e.max_slope_deg:.1f} deg")
    fig = terrain_figure(terrain, title=title, paths=[(f"{name} path ({args.metric})", r.path)],
                         start=start, goal=goal)
    png = save(fig, os.path.join(args.out, "plan.png"))

    print(f"{name} on {spec} at {terrain.resolution:g} m, {args.metric} metric: "
          f"{'found' if r.found else 'no path'} in {r.seconds:.3f} s, cost {r.cost:.4f}, "
          f"{len(r.path)} vertices")
    print(f"  evaluated at {args.step:g} m: distance {e.distance:.3f} m, height {e.height_variation:.3f} m, "
          f"inclination {e.inclination_deg:.1f} deg, max slope {e.max_slope_deg:.2f} deg, "
          f"energy {e.energy_j:.1f} J")
    print(f"wrote {csv_path}, {json_path}, {os.path.join(args.out, 'evaluation.json')}, "
          f"{os.path.join(args.out, 'evaluation.md')} and {png}")
    if written_bag:
        print(f"wrote {written_bag} (the path as nav_msgs/Path on {args.path_topic}, frame {written_bag_frame(args)})")
    if args.html:
        from roughplan import view

        colour = view.PATH_COLOURS[0]
        html = view.write_html(terrain, [view.ViewPath(f"{name} path ({args.metric})", r.path, color=colour)],
                               out=args.html, start=start, goal=goal, color_by=args.color_by, title=title)
        print(f"wrote {html} (3D view, opens offline in a browser)")
    return 0


def written_bag_frame(args: argparse.Namespace) -> str:
    """The frame_id of the path bag: ``--frame-id``, else the frame of the bag the terrain was
    read from, else "map"."""
    if args.frame_id:
        return str(args.frame_id)
    spec = args.terrain
    if spec and not is_synthetic(spec):
        from roughplan import ros

        if ros.is_bag(spec):
            src = source_options(args)
            info = ros.source_info(spec, topic=src.get("topic"), message=src.get("message"), layer=src.get("layer"))
            if info.get("frame_id"):
                return str(info["frame_id"])
    return "map"


def write_path_bag(args: argparse.Namespace, path: np.ndarray) -> str:
    """Writes the planned path to ``--path-bag`` as ``nav_msgs/Path``."""
    from roughplan import ros

    try:
        return ros.write_path_bag(args.path_bag, path, topic=args.path_topic, frame_id=written_bag_frame(args))
    except FileExistsError as e:
        raise UsageError(f"--path-bag: {e}") from None


def cmd_reproduce(args: argparse.Namespace) -> int:
    from roughplan import reproduce

    start = parse_xy(args.start, "start") if args.start else None
    goal = parse_xy(args.goal, "goal") if args.goal else None
    if args.terrain and not is_synthetic(args.terrain) and not (
            os.path.isfile(args.terrain) or os.path.isfile(os.path.join(args.terrain, "metadata.yaml"))):
        raise UsageError(f"--terrain {args.terrain!r}: no such file (give a point cloud, a GeoTIFF DEM, a ROS bag "
                         f"or synthetic:KIND)")
    config = reproduce.Config.make(
        terrain=args.terrain,
        start=start,
        goal=goal,
        runs=args.runs,
        quick=args.quick,
        threads=args.threads,
        out=args.out,
        paper_reference=True if args.paper_reference else None,
        iterations=args.iterations,
        step=args.step,
        simulate=not args.no_simulate,
        preprocess=args.preprocess,
        max_slope=args.max_slope,
        robot=robot_of_args(args),
        robot_config=args.robot_config,
        source=source_options(args),
        resolution=args.resolution,
    )
    if args.html:
        check_html_target(args.html)
        config.html = args.html
    results = reproduce.run(config)
    return EXIT_NO_PATH if results["no_path"] else 0


def check_html_target(out: str) -> None:
    """Fails early (before any planning) when the 3D view cannot be written to ``out``."""
    try:
        import plotly  # type: ignore[import-untyped]  # noqa: F401
    except ImportError:
        raise UsageError("--html needs plotly: pip install 'roughplan[view]' (or pip install plotly)") from None
    if os.path.isdir(out):
        raise UsageError(f"--html {out!r} is a folder: give the HTML file to write, e.g. {os.path.join(out, 'view.html')}")
    if not out.lower().endswith((".html", ".htm")):
        raise UsageError(f"--html {out!r}: the file name must end in .html")


def cmd_view(args: argparse.Namespace) -> int:
    from roughplan import view
    from roughplan.plot import METRIC_COLOURS, PLANNER_NAMES

    check_html_target(args.out)
    if os.path.abspath(args.out) in {os.path.abspath(p) for p in args.path}:
        raise UsageError(f"--out {args.out!r} is one of the --path files: it would be overwritten")
    plan = bool(args.planner or args.metric)
    if not plan:
        for opt, val in (("--weights", args.weights), ("--max-slope", args.max_slope),
                         ("--iterations", args.iterations), ("--seed", args.seed)):
            if val is not None:
                raise UsageError(f"{opt} only applies when planning (give --planner or --metric)")
        if args.simulate:
            raise UsageError("--simulate only applies when planning (give --planner or --metric)")
    planner = args.planner or "dijkstra"
    metrics = args.metric or ["distance"]
    if args.weights is not None and "combined" not in metrics:
        raise UsageError("--weights only applies to --metric combined")
    if planner != "rrtstar" and (args.iterations is not None or args.seed is not None):
        raise UsageError("--iterations and --seed only apply to --planner rrtstar")
    weights = parse_weights(args.weights) if args.weights is not None else None
    start = parse_xy(args.start, "start") if args.start else None
    goal = parse_xy(args.goal, "goal") if args.goal else None
    files = [(p, view.read_path(p)) for p in args.path]
    terrain = load_terrain(args.terrain, args.resolution, args.preprocess, source_options(args))
    if plan and (start is None or goal is None):
        ds, dg = default_query(terrain)
        start, goal = start or ds, goal or dg
    for xy, name in ((start, "start"), (goal, "goal")):
        if xy is not None:
            check_point(terrain, xy, name)
    items: List[Any] = [view.ViewPath(os.path.basename(p), xy) for p, xy in files]
    if plan:
        assert start is not None and goal is not None
        limits = roughplan.Limits(max_slope=args.max_slope) if args.max_slope is not None else None
        planned = []
        for m in dict.fromkeys(metrics):
            metric = make_metric(m, planner, terrain, weights, limits)
            if planner == "rrtstar":
                r: Any = roughplan.rrt_star(terrain, start, goal, metric=metric, limits=limits,
                                            iterations=args.iterations or 10000, seed=args.seed or 0)
            else:
                fn = roughplan.dijkstra if planner == "dijkstra" else roughplan.astar
                r = fn(terrain, start, goal, metric=metric, limits=limits)
            if not r.found:
                warn(f"{PLANNER_NAMES[planner]} found no path for the {m} metric")
                continue
            print(f"{PLANNER_NAMES[planner]}, {m} metric: cost {r.cost:.4f}, {len(r.path)} vertices")
            planned.append((m, r.path))
            items.append(view.ViewPath(f"{PLANNER_NAMES[planner]} {m}", r.path, color=METRIC_COLOURS[m],
                                       dash="dash" if planner == "rrtstar" else "solid"))
        if args.simulate and planned:
            runs = roughplan.simulate_batch(terrain, [p for _, p in planned], progress=True)
            for (m, _), sim in zip(planned, runs):
                print(f"  driven {m}: {sim.outcome}, {sim.distance_driven:.2f} m")
                items.append(view.ViewPath(f"driven {m} ({sim.outcome})", sim.driven_path,
                                           color=METRIC_COLOURS[m], dash="dot", width=5.0))
    spec = args.terrain or DEFAULT_TERRAIN
    title = f"{spec}: {terrain.shape[1]} x {terrain.shape[0]} nodes at {terrain.resolution:g} m"
    out = view.write_html(terrain, items, out=args.out, start=start, goal=goal, color_by=args.color_by,
                          title=title, vertical_exaggeration=args.vertical_exaggeration)
    print(f"wrote {out} (3D view, opens offline in a browser)")
    return 0


# --------------------------------------------------------------------------- the parser

_TERRAIN_HELP = ("a point cloud (.pcd/.ply/.xyz/.csv/.las/.laz), a GeoTIFF DEM, a ROS bag (.bag or a ROS 2 "
                 "bag folder; see --topic) or synthetic:KIND (flat, incline:DEG, hills, ridges, motocross); "
                 "default synthetic:motocross (x -19..19 m, y -13.5..13.5 m)")
_PREPROCESS_HELP = (
    "for files: 'paper' (default) = the paper's pipeline: highest point per cell, harmonic hole "
    "filling, zero-phase Butterworth; to reach the final --resolution R it bins at 0.1 m and "
    "decimates by round(R/0.1) when R is a multiple of 0.1 m (0.3 m = bin 0.1, decimate 3, as in "
    "the paper), else it bins at R without decimation. 'clean' = for sparse, noisy real clouds: "
    "statistical outlier removal, median per cell, the fill bounded by the data (unscanned areas "
    "stay unknown), Butterworth; bins at R. 'none' = highest point per R cell, no filling or "
    "smoothing. Ignored for synthetic terrains"
)
_RESOLUTION_HELP = ("; 'auto' bins at a step chosen from the point density (about 95%% of the scanned "
                    "cells get a point) and prints it")

_PLAN_EPILOG = """\
outputs (in --out):
  path.csv, path.json   the path: x, y, z (m) and heading (deg, counter-clockwise from +x)
  evaluation.json/.md   the evaluator's table at --step (distance, height, inclination, max
                        slope, energy, every metric's cost) and the planner's own cost
  plan.png              the path over a hillshade and a slope map

the height metric: Dijkstra/A* use the paper's three-point rule; RRT* uses the subsampled
rule (its segments are long). The combined metric's three costs are divided by the terrain's
mean cost per metre of each, so the weights mean what they say.

examples:
  roughplan plan --out out/plan
  roughplan plan --planner astar --metric slope --max-slope 30 --out out/slope
  roughplan plan --planner rrtstar --metric combined --weights 0.5,0.25,0.25 --iterations 20000 --seed 3 --out out/rrt
  roughplan plan --terrain ../shared/data/campinhoremaster3.pcd --start 13.8,-4.1 --goal -15,1.25 --metric height --out out/field
"""

_REPRODUCE_EPILOG = """\
what it does (the paper's section 5, on the given terrain or the built-in synthetic one):
  Fig. 7  fig7_time.png      planning time vs RRT* iterations (500 ... 20000) and vs Dijkstra
                             resolution (0.1 ... 0.5 m), --runs runs each (distance metric)
  Fig. 8  fig8_distance.png  total path distance vs the same (RRT*: box plots over the runs)
  Fig. 9  fig9_paths.png     Dijkstra and RRT* paths for the distance, height, slope and
                             combined metrics over the terrain (and the driven paths when the
                             simulation is available)
  Table 1 table1.md/.csv     every planner x metric measured by one evaluator at --step, with
                             the planning time (and the paper's numbers on the paper's field)
  report.md                  all of it with the parameters, machine and versions
  results.json               every number behind the figures

Dijkstra plans on the 0.3 m grid (as in the paper); RRT* on the same heightfield, --runs seeds,
the median-cost run per metric; RRT* plans the height metric with the subsampled rule.

examples:
  roughplan reproduce --out out/repro
  roughplan reproduce --quick --out out/quick
  roughplan reproduce --terrain ../shared/data/campinhoremaster3.pcd --start 13.8,-4.1 --goal -15,1.25 --out out/paper
"""


def cmd_traversability_check(args: argparse.Namespace) -> int:
    from roughplan import traversability

    terrains = [t.strip() for t in args.terrains.split(",") if t.strip()] if args.terrains else None
    for t in terrains or []:
        if not is_synthetic(t):
            raise UsageError(f"--terrains {t!r}: expected synthetic:KIND (the paper field has --paper-field)")
    if args.paper_field is not None and not os.path.isfile(args.paper_field):
        raise UsageError(f"--paper-field {args.paper_field!r}: no such file")
    robot = robot_of_args(args)
    report = traversability.traversability_check(
        robot=robot, drives=args.drives, seed=args.seed, terrains=terrains,
        paper_field=args.paper_field, paper_share=0.0 if args.no_paper else 0.4,
        threads=args.threads, progress=True, choose=not args.no_choose,
        log=lambda m: print(m, file=sys.stderr), path_drives=args.path_drives, rounds=args.rounds,
        path_precision=args.path_precision, confidence=args.confidence)
    os.makedirs(args.out, exist_ok=True)
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted(report.outcomes().items()))
    md = "\n".join([
        "# Traversability check", "",
        f"{len(report.drives)} drives ({outcomes}) on {', '.join(report.terrains)}"
        + (f"; skipped: {', '.join(report.skipped)}" if report.skipped else "") + ".",
        f"Seed {report.seed}; {report.meta['date']}; {report.meta['machine']}; "
        f"{report.seconds:.0f} s. Limits chosen on the training half, figures on the held-out half.",
        "", report.markdown(), "",
        "Held-out half, per terrain:", "", report.per_terrain_markdown(), "",
        "Held-out half, random drives and path pieces apart:", "", report.per_kind_markdown(), "",
        f"Choice rule: {report.meta['choice rule']}. The choice on the training half: "
        f"{report.meta['chosen on training']}.", "",
        "Chosen after each round: " + "; ".join(f"({traversability._describe(r)})" for r in report.history),
        "", f"Chosen: `{report.chosen!r}`", "",
        f"Consistency: {report.check_mismatches} drive(s) where the pose features and "
        "`Limits(robot=...).check` disagree.", ""])
    with atomic_write(os.path.join(args.out, "check.md")) as f:
        f.write(md)
    with atomic_write(os.path.join(args.out, "check.json")) as f:
        json.dump(report.to_dict(), f, indent=1)
    print(md)
    print(f"wrote {os.path.join(args.out, 'check.md')} and check.json")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from roughplan import bench

    spec = bench.load_spec(args.spec)
    try:
        records = bench.run(spec, args.out, threads=args.threads, dask=args.dask,
                            progress=False if args.quiet else None, plots=not args.no_plots)
    except KeyboardInterrupt:
        print(f"roughplan: interrupted; the finished jobs are stored in {os.path.join(args.out, 'results.db')} "
              "(run the same command again to resume)", file=sys.stderr)
        return 130
    solved = sum(1 for r in records if r["solved"])
    print(f"{len(records)} jobs ({solved} solved) in {os.path.join(args.out, 'results.db')}; OMPL logs in "
          f"{os.path.join(args.out, 'logs')}" + ("" if args.no_plots else f", plots in {os.path.join(args.out, 'plots')}"))
    return 0


_BENCH_EPILOG = """\
examples:
  roughplan bench benches/specs/quick.toml --out out/quick
  roughplan bench benches/specs/quick.toml --out out/quick --dask local:2
  roughplan bench spec.toml --out out/big --dask tcp://scheduler-host:8786

Rerunning the same command skips the jobs already stored in DIR/results.db (OMPL's benchmark
database: open it in Planner Arena). See docs/bench.md for the spec format.
"""


_VIEW_EPILOG = """\
the view: drag to turn, scroll to zoom, hover for x, y, z (m) and slope (deg), click a legend
entry to hide a path. Path heights are re-read from the terrain, so the lines lie on the surface.

examples:
  roughplan view --out out/view.html
  roughplan view --metric distance --metric slope --color-by slope --simulate --out out/metrics.html
  roughplan view --planner rrtstar --metric height --iterations 20000 --out out/rrt.html
  roughplan view --terrain ../shared/data/campinhoremaster3.pcd --path out/field/path.csv --out out/field.html
"""


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="roughplan",
        description="Path planning for ground robots over rough terrain.",
        epilog=textwrap.dedent("""\
            subcommands:
              terrain    a terrain's hillshade/slope map and summary
              plan       plan one path and evaluate it
              reproduce  the paper's experiment (Figs. 7-9, Table 1, report)
              bench      a planner sweep from a TOML spec, stored in OMPL's benchmark database
              view       a 3D view of a terrain and paths (one offline HTML file)
              traversability-check
                         robot limits and slope limits against the physics simulation

            run 'roughplan SUBCOMMAND --help' for each one's options and examples.

            exit status: 0 done; 1 bad input, a file that cannot be read or written; 2 a bad
            argument; 3 no path between start and goal (plan), or for some planner and
            metric (reproduce: everything else is still written); 130 interrupted (Ctrl-C)."""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"roughplan {roughplan.__version__}")
    sub = p.add_subparsers(dest="command", required=True,
                           metavar="{terrain,plan,reproduce,bench,view,traversability-check}")

    t = sub.add_parser(
        "terrain", help="load a terrain and write a hillshade/slope map and a summary",
        description="Loads a terrain and writes terrain.png (hillshade and slope maps) and terrain.json.",
        epilog="examples:\n  roughplan terrain --out out\n"
               "  roughplan terrain --terrain ../shared/data/campinhoremaster3.pcd --resolution 0.3 --out out/field\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    t.add_argument("--terrain", help=_TERRAIN_HELP)
    t.add_argument("--resolution", type=resolution_arg, default=0.1,
                   help="final grid resolution in metres (default 0.1)" + _RESOLUTION_HELP)
    t.add_argument("--preprocess", choices=problem.PREPROCESS, default="paper", help=_PREPROCESS_HELP)
    add_bag_options(t)
    t.add_argument("--out", default="out", help="output folder (default: out)")
    t.set_defaults(func=cmd_terrain)

    pl = sub.add_parser(
        "plan", help="plan a path, evaluate it, and draw it",
        description="Plans one path over a terrain with Dijkstra, A* or RRT* under a mobility metric,\n"
                    "evaluates it with the one evaluator and draws it.",
        epilog=_PLAN_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    pl.add_argument("--terrain", help=_TERRAIN_HELP)
    pl.add_argument("--resolution", type=resolution_arg, default=DEFAULT_RESOLUTION,
                    help="final grid resolution in metres (default 0.3, the paper's); see --preprocess"
                         + _RESOLUTION_HELP)
    pl.add_argument("--preprocess", choices=problem.PREPROCESS, default="paper", help=_PREPROCESS_HELP)
    pl.add_argument("--start", metavar="X,Y",
                    help="start in the terrain frame, metres (default: the paper's 13.8,-4.1 when it "
                         "lies on the terrain, else a point near one end)")
    pl.add_argument("--goal", metavar="X,Y", help="goal, metres (default: the paper's -15,1.25, or near the other end)")
    pl.add_argument("--planner", choices=PLANNERS, default="dijkstra", help="default dijkstra")
    pl.add_argument("--metric", choices=METRICS, default="distance",
                    help="distance (3D length), height (height variation), slope, combined "
                         "(b1 distance + b2 height + b3 slope, each on a per-metre scale), energy "
                         "(30 kg robot) or traversability (metres weighted by the robot's roll, pitch, "
                         "step and clearance relative to its limits; the --robot / --robot-config "
                         "robot, else the default); default distance")
    pl.add_argument("--weights", metavar="B1,B2,B3[,B4]",
                    help="combined metric weights > 0 summing to 1 (default 1/3,1/3,1/3); a fourth adds the "
                         "robot's traversability term (the --robot / --robot-config robot, else the default)")
    pl.add_argument("--max-slope", type=slope_degrees, metavar="DEG",
                    help="hard limit: never cross slopes steeper than DEG degrees")
    pl.add_argument("--iterations", type=positive_int, metavar="N", help="RRT* iterations (default 10000)")
    pl.add_argument("--seed", type=nonnegative_int, metavar="S", help="RRT* random seed (default 0)")
    pl.add_argument("--goal-radius", type=positive_float, metavar="M",
                    help="RRT* goal region radius in metres (default 0.5)")
    pl.add_argument("--informed", action="store_true", help="informed RRT* (ellipse sampling once a path exists)")
    pl.add_argument("--step", type=positive_float, default=DEFAULT_STEP, metavar="M",
                    help="the evaluator's resampling step in metres (default 0.1)")
    pl.add_argument("--classes", metavar="C1,C2",
                    help="LAS/LAZ input: keep only these classes (e.g. 2 for ground)")
    pl.add_argument("--returns", metavar="first|last|N,M", help="LAS/LAZ input: keep only these returns")
    pl.add_argument("--crs", metavar="EPSG:CODE",
                    help="CRS of the input when the file carries none (recorded in path.geojson and GeoTIFFs)")
    pl.add_argument("--geotiff", action="append", choices=("heights", "slope", "cost"),
                    help="also write this layer as a GeoTIFF with the terrain's georeferencing (repeatable)")
    add_bag_options(pl)
    pl.add_argument("--path-bag", metavar="FILE.bag|FOLDER",
                    help="also write the path as nav_msgs/Path to this new ROS bag (.bag: ROS 1; else a ROS 2 "
                         "bag folder); never overwrites; needs pip install 'roughplan[ros]'")
    pl.add_argument("--path-topic", default="/path", metavar="/TOPIC",
                    help="topic of the path in --path-bag (default /path)")
    pl.add_argument("--frame-id", metavar="FRAME",
                    help="frame_id of the path in --path-bag (default: the frame of the --terrain bag's "
                         "messages, else map)")
    pl.add_argument("--out", default="out", help="output folder (default: out)")
    pl.add_argument("--html", metavar="FILE.html",
                    help="also write the 3D view of the terrain and the path (one offline HTML file; needs plotly)")
    pl.add_argument("--color-by", choices=("height", "slope"), default="height",
                    help="the 3D view's surface colour (default height)")
    add_robot_options(pl, "plan under")
    pl.set_defaults(func=cmd_plan)

    r = sub.add_parser(
        "reproduce", help="run the paper's experiment: Figs. 7-9, Table 1 and a report",
        description="Runs the paper's whole experiment (section 5) and writes figures, Table 1 and report.md.",
        epilog=_REPRODUCE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("--terrain", help="a point cloud, GeoTIFF DEM or ROS bag file (or ROS 2 bag folder), or "
                                     "synthetic:KIND; default the built-in synthetic motocross-like terrain")
    add_bag_options(r)
    r.add_argument("--resolution", type=resolution_arg, default=None,
                   help="the grid of Table 1, Fig. 9 and RRT* in metres (default 0.3, the paper's; added to the "
                        "Dijkstra resolution sweep)" + _RESOLUTION_HELP)
    r.add_argument("--preprocess", choices=problem.PREPROCESS, default="paper",
                   help="for files: the paper's preprocessing (default), clean or none; see 'roughplan plan --help'")
    r.add_argument("--start", metavar="X,Y", help="start, metres (default: the paper's 13.8,-4.1 when on the terrain)")
    r.add_argument("--goal", metavar="X,Y", help="goal, metres (default: the paper's -15,1.25 when on the terrain)")
    r.add_argument("--runs", type=positive_int, default=None,
                   help="runs (RRT* seeds 0..runs-1) per configuration (default 5; 2 with --quick)")
    r.add_argument("--iterations", type=positive_int, metavar="N", default=None,
                   help="RRT* iterations for Table 1 and Fig. 9 (default 10000; 1000 with --quick)")
    r.add_argument("--quick", action="store_true",
                   help="a small version that takes seconds: RRT* 250, 500, 1000, 2000 iterations, Dijkstra "
                        "0.2, 0.3, 0.5 m, 2 runs, 2000 RRT* iterations for Table 1")
    r.add_argument("--threads", type=positive_int, default=None,
                   help="threads for the RRT* batches (default: all cores)")
    r.add_argument("--step", type=positive_float, default=DEFAULT_STEP, metavar="M",
                   help="the one evaluator's resampling step in metres (default 0.1)")
    r.add_argument("--paper-reference", action="store_true",
                   help="show the paper's Table 1 numbers beside ours (automatic when the terrain file "
                        "is campinhoremaster3)")
    r.add_argument("--max-slope", type=slope_degrees, metavar="DEG", default=None,
                   help="plan every path under this maximum slope angle (default: no limit, as the paper); "
                        "with about 35 the simulated robot can drive the paths")
    r.add_argument("--no-simulate", action="store_true",
                   help="skip driving the paths even when the simulation is available")
    r.add_argument("--out", default="out/reproduce", help="output folder (default: out/reproduce)")
    r.add_argument("--html", metavar="FILE.html",
                   help="also write the 3D view of Fig. 9's planned and driven paths (one offline HTML file; "
                        "needs plotly)")
    add_robot_options(r, "plan every path under")
    r.set_defaults(func=cmd_reproduce)

    tc = sub.add_parser(
        "traversability-check",
        help="the calibration experiment: robot footprint limits and slope limits against the simulation",
        description="Drives random short straight segments (seeded; 1-3 m) in the physics simulation on the\n"
                    "paper's field (when ../shared/data/campinhoremaster3.pcd exists) and on synthetic hills,\n"
                    "ridges and motocross, then in rounds 1-3 m pieces of paths planned under the limits\n"
                    "chosen so far, and compares what the simulated robot did with the robot's limits\n"
                    "(chosen on one half of the drives) and with blanket slope limits of 25-45 degrees, on\n"
                    "the other half. Writes check.md (the table) and check.json (every drive).",
        epilog="examples:\n  roughplan traversability-check --out out/check\n"
               "  roughplan traversability-check --drives 40 --path-drives 0 --no-paper --out out/check-small\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tc.add_argument("--drives", type=positive_int, default=400, help="drives in all (default 400)")
    tc.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    tc.add_argument("--paper-field", metavar="FILE", default=None,
                    help="the paper's point cloud (default ../shared/data/campinhoremaster3.pcd)")
    tc.add_argument("--no-paper", action="store_true", help="synthetic terrains only")
    tc.add_argument("--terrains", metavar="SPEC,SPEC", default=None,
                    help="synthetic terrains (default synthetic:hills,synthetic:ridges,synthetic:motocross)")
    tc.add_argument("--threads", type=positive_int, default=None, help="simulation threads (default: all cores)")
    tc.add_argument("--path-drives", type=nonnegative_int, default=400,
                    help="pieces of planned paths driven in each round (default 400; 0: random drives only)")
    tc.add_argument("--rounds", type=nonnegative_int, default=3,
                    help="rounds of planning under the limits chosen so far, driving the paths' pieces and "
                         "choosing again (default 3)")
    tc.add_argument("--path-precision", type=float, default=0.99,
                    help="the precision the chosen limits must be shown to reach (see --confidence) on the "
                         "training path pieces on their own (default 0.99)")
    tc.add_argument("--confidence", type=confidence_arg, default=0.95,
                    help="the limits are chosen on the one-sided lower confidence bound (Clopper-Pearson) "
                         "of their training precision at this confidence (default 0.95); 'none': on the "
                         "precision itself")
    tc.add_argument("--no-choose", action="store_true",
                    help="report the given robot's limits without choosing new ones")
    add_robot_options(tc, "report (and start from)")
    tc.add_argument("--out", default="out/traversability", help="output folder (default: out/traversability)")
    tc.set_defaults(func=cmd_traversability_check)

    b = sub.add_parser(
        "bench", help="run a planner sweep from a TOML spec (resumable; in-process or on Dask)",
        description="Runs the cross product of a spec's terrains, queries, planners, metrics and seeds.\n"
                    "Each finished job is stored at once in DIR/results.db (OMPL's benchmark schema);\n"
                    "OMPL-format logs go to DIR/logs and plots to DIR/plots.",
        epilog=_BENCH_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    b.add_argument("spec", metavar="SPEC.toml", help="the experiment spec (see docs/bench.md)")
    b.add_argument("--out", required=True, metavar="DIR", help="output folder (results.db, logs/, plots/)")
    b.add_argument("--dask", metavar="local:N|tcp://HOST:8786",
                   help="run on Dask: a LocalCluster of N worker processes, or a running cluster's scheduler "
                        "(needs pip install 'roughplan[dask]'); default: threads in this process")
    b.add_argument("--threads", type=positive_int, default=None,
                   help="threads of the in-process engine (default: all cores)")
    b.add_argument("--no-plots", action="store_true", help="do not draw plots")
    b.add_argument("--quiet", action="store_true", help="no progress output")
    b.set_defaults(func=cmd_bench)

    v = sub.add_parser(
        "view", help="write a 3D view of a terrain and paths as one offline HTML file",
        description="Writes an interactive 3D view (plotly, JavaScript embedded: it opens offline) of a terrain,\n"
                    "with path files drawn over it and, with --planner or --metric, paths planned on it.",
        epilog=_VIEW_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    v.add_argument("--terrain", help=_TERRAIN_HELP)
    add_bag_options(v)
    v.add_argument("--resolution", type=resolution_arg, default=DEFAULT_RESOLUTION,
                   help="final grid resolution in metres (default 0.3)" + _RESOLUTION_HELP)
    v.add_argument("--preprocess", choices=problem.PREPROCESS, default="paper", help=_PREPROCESS_HELP)
    v.add_argument("--path", action="append", default=[], metavar="FILE",
                   help="a path to draw: path.csv or path.json from 'roughplan plan', or a table of x,y[,z] "
                        "(repeat for more)")
    v.add_argument("--planner", choices=PLANNERS, help="plan the query with this planner (default dijkstra "
                                                        "when --metric is given)")
    v.add_argument("--metric", choices=METRICS, action="append",
                   help="plan the query under this metric (repeat for more; default distance when --planner "
                        "is given)")
    v.add_argument("--start", metavar="X,Y", help="start, metres (default when planning: as 'roughplan plan')")
    v.add_argument("--goal", metavar="X,Y", help="goal, metres")
    v.add_argument("--weights", metavar="B1,B2,B3", help="combined metric weights (see 'roughplan plan --help')")
    v.add_argument("--max-slope", type=slope_degrees, metavar="DEG", help="plan under this slope limit")
    v.add_argument("--iterations", type=positive_int, metavar="N", help="RRT* iterations (default 10000)")
    v.add_argument("--seed", type=nonnegative_int, metavar="S", help="RRT* random seed (default 0)")
    v.add_argument("--simulate", action="store_true", help="also drive the planned paths and draw the driven ones")
    v.add_argument("--color-by", choices=("height", "slope"), default="height",
                   help="surface colour: height (default) or slope angle")
    v.add_argument("--vertical-exaggeration", type=positive_float, default=1.0, metavar="K",
                   help="stretch the drawn height axis K times (hover still shows true heights; default 1)")
    v.add_argument("--out", default="out/view.html", help="the HTML file to write (default: out/view.html)")
    v.set_defaults(func=cmd_view)
    return p


_XY_OPTIONS = ("--start", "--goal", "--weights")


def _join_negative_values(argv: Sequence[str]) -> List[str]:
    """``--goal -15,1.25`` as ``--goal=-15,1.25``: argparse would take ``-15,1.25`` for an option."""
    out: List[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok in _XY_OPTIONS and i + 1 < len(argv) and re.match(r"^-[\d.]", argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else list(argv)))
        return int(args.func(args))
    except UsageError as e:
        print(f"roughplan: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        msg = " ".join(str(e).split())
        print(f"roughplan: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("roughplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
