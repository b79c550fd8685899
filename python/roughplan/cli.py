"""The ``roughplan`` command line."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import List, Optional, Sequence

import numpy as np

from roughplan._native import Terrain


class UsageError(Exception):
    """A bad command-line argument: reported as one line, exit code 2."""


def parse_xy(text: str, name: str) -> tuple:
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


def load_terrain(spec: Optional[str], resolution: Optional[float]) -> Terrain:
    """Loads ``synthetic:KIND`` (default: the built-in motocross-like field) or a point-cloud file."""
    spec = spec or "synthetic:motocross"
    if spec.startswith("synthetic:"):
        return Terrain.synthetic(spec[len("synthetic:"):], resolution=resolution or 0.1, seed=0)
    if not os.path.exists(spec):
        raise UsageError(f"--terrain {spec!r}: no such file (give a .pcd/.ply/.xyz/.csv point cloud or synthetic:KIND)")
    return Terrain.from_file(spec, resolution=resolution or 0.1)  # type: ignore[attr-defined]


def terrain_summary(terrain: Terrain, name: str) -> dict:
    from roughplan.plot import slope_map

    slopes = slope_map(terrain)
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
    from roughplan.plot import terrain_figure

    terrain = load_terrain(args.terrain, args.resolution)
    os.makedirs(args.out, exist_ok=True)
    name = args.terrain or "synthetic:motocross"
    summary = terrain_summary(terrain, name)
    fig = terrain_figure(terrain, title=f"{name}: {terrain.shape[1]} x {terrain.shape[0]} nodes at {terrain.resolution} m")
    png = os.path.join(args.out, "terrain.png")
    fig.savefig(png, dpi=130)
    with open(os.path.join(args.out, "terrain.json"), "w") as f:
        json.dump(summary, f, indent=2)
    b = summary["bounds_m"]
    print(f"terrain {name}: {terrain.shape[1]} x {terrain.shape[0]} nodes at {terrain.resolution} m")
    print(f"  x {b['min_x']:.2f}..{b['max_x']:.2f} m, y {b['min_y']:.2f}..{b['max_y']:.2f} m")
    print(f"  heights {summary['height_range_m'][0]:.2f}..{summary['height_range_m'][1]:.2f} m, "
          f"{100 * summary['known_fraction']:.1f}% of cells known")
    s = summary["slope_deg"]
    print(f"  slope mean {s['mean']:.1f} deg, 95th percentile {s['p95']:.1f} deg, max {s['max']:.1f} deg")
    print(f"wrote {png} and {os.path.join(args.out, 'terrain.json')}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="roughplan",
        description="Path planning for ground robots over rough terrain.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("terrain", help="load a terrain and write a hillshade/slope map and a summary")
    t.add_argument("--terrain", help="point-cloud file (.pcd/.ply/.xyz/.csv) or synthetic:KIND "
                   "(flat, incline:DEG, hills, ridges, motocross); default synthetic:motocross")
    t.add_argument("--resolution", type=float, help="grid resolution in metres (default 0.1)")
    t.add_argument("--out", default="out", help="output folder (default: out)")
    t.set_defaults(func=cmd_terrain)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except UsageError as e:
        print(f"roughplan: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        print(f"roughplan: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
