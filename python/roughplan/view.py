"""An interactive 3D view of a terrain and paths, as one self-contained HTML file.

The file embeds plotly's JavaScript (no CDN, nothing fetched), so it opens offline in any
browser with WebGL: the terrain surface coloured by height or by slope, the planned and driven
paths draped over it, the start and the goal; hovering shows x, y, z and the slope. Drag to
turn, scroll to zoom, click a legend entry to hide a path.

Needs plotly: ``pip install 'roughplan[view]'``.

>>> import roughplan
>>> from roughplan import view
>>> t = roughplan.Terrain.synthetic("hills", size=(20.0, 20.0), resolution=0.25)
>>> r = roughplan.dijkstra(t, (-8, -8), (8, 7), metric=roughplan.Slope())
>>> view.write_html(t, [view.ViewPath("slope path", r.path)], start=(-8, -8), goal=(8, 7),
...                 out="out/hills.html")  # doctest: +SKIP
'out/hills.html'
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from roughplan._native import Terrain
from roughplan.files import atomic_write

#: Colours of the paths that do not name one, in order (bright hues that no terrain colour
#: scale here contains, so a path stays visible over any part of the surface).
PATH_COLOURS = ("#FF00FF", "#00E5FF", "#FFD700", "#FF4500", "#7CFC00", "#1E90FF", "#FF1493", "#FFFFFF")

#: The layers a terrain surface can be coloured by, with (colour scale, reversed, colour bar title).
COLOUR_LAYERS = {
    "height": ("earth", False, "height (m)"),
    "slope": ("magma", True, "slope (deg)"),
}

#: The largest number of grid nodes drawn by default (a coarser stride beyond it keeps the
#: file small and the page fast; the built-in terrain at 0.1 m has 381 x 271 nodes).
DEFAULT_MAX_NODES = 90_000


@dataclass(frozen=True)
class ViewPath:
    """A path to draw: ``points`` an (N, 2) or (N, 3) array in the terrain frame (metres;
    heights are re-read from the terrain, so a 2D path and a path with other z look alike),
    ``color`` a CSS colour (None: the next of :data:`PATH_COLOURS`), ``dash`` a plotly line
    dash ("solid", "dash", "dot", "longdash", "dashdot") and ``width`` in pixels."""

    label: str
    points: Any
    color: Optional[str] = None
    dash: str = "solid"
    width: float = 7.0


PathsArg = Union[Mapping[str, Any], Iterable[Union[ViewPath, Tuple[str, Any], Any]], None]


def _plotly() -> Any:
    try:
        import plotly.graph_objects as go  # type: ignore[import-untyped]
    except ImportError:
        raise ImportError("the 3D view needs plotly: pip install 'roughplan[view]' (or pip install plotly)") from None
    return go


def _as_paths(paths: PathsArg) -> List[ViewPath]:
    if paths is None:
        return []
    if isinstance(paths, Mapping):
        items: List[Any] = [ViewPath(str(k), v) for k, v in paths.items()]
    elif isinstance(paths, np.ndarray):
        items = [paths]
    else:
        items = list(paths)
    out = []
    for i, p in enumerate(items):
        if isinstance(p, ViewPath):
            out.append(p)
        elif isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str):
            out.append(ViewPath(p[0], p[1]))
        else:
            out.append(ViewPath(f"path {i + 1}", p))
    return out


def _xy(points: Any, label: str) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"path {label!r}: expected an (N, 2) or (N, 3) array of numbers") from None
    if p.ndim != 2 or p.shape[1] not in (2, 3) or len(p) < 1:
        raise ValueError(f"path {label!r}: expected an (N, 2) or (N, 3) array with N >= 1, got shape {p.shape}")
    if not np.isfinite(p[:, :2]).all():
        raise ValueError(f"path {label!r}: x and y must be finite")
    return p[:, :2]


def _densify(xy: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline with points added so that no piece is longer than ``spacing`` (its vertices
    kept), so a path drawn with re-read heights follows the relief between its vertices."""
    if len(xy) < 2:
        return xy
    out = [xy[:1]]
    for a, b in zip(xy[:-1], xy[1:]):
        n = max(int(math.ceil(float(np.hypot(*(b - a))) / spacing)), 1)
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def _point(p: Optional[Sequence[float]], name: str) -> Optional[Tuple[float, float]]:
    if p is None:
        return None
    try:
        x, y = (float(v) for v in list(p)[:2])
        if len(list(p)) != 2 or not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two finite numbers (x, y), got {p!r}") from None
    return (x, y)


def figure(
    terrain: Terrain,
    paths: PathsArg = None,
    *,
    start: Optional[Sequence[float]] = None,
    goal: Optional[Sequence[float]] = None,
    color_by: str = "height",
    title: Optional[str] = None,
    max_nodes: int = DEFAULT_MAX_NODES,
    vertical_exaggeration: float = 1.0,
) -> Any:
    """The plotly figure of :func:`write_html` (a ``plotly.graph_objects.Figure``).

    ``paths``: a mapping label -> points, or a sequence of :class:`ViewPath`, ``(label,
    points)`` pairs or bare point arrays. ``color_by``: "height" or "slope". Grids with more
    than ``max_nodes`` nodes are drawn every k-th node (the smallest k that fits).
    ``vertical_exaggeration`` stretches the drawn z axis only (hover shows true heights).
    """
    go = _plotly()
    if color_by not in COLOUR_LAYERS:
        raise ValueError(f"color_by must be one of {', '.join(map(repr, COLOUR_LAYERS))}, got {color_by!r}")
    if not (isinstance(max_nodes, int) and max_nodes >= 4):
        raise ValueError(f"max_nodes must be a whole number >= 4, got {max_nodes!r}")
    if not (math.isfinite(vertical_exaggeration) and vertical_exaggeration > 0):
        raise ValueError(f"vertical_exaggeration must be a number > 0, got {vertical_exaggeration!r}")
    start_xy, goal_xy = _point(start, "start"), _point(goal, "goal")
    items = _as_paths(paths)
    xys = [_xy(p.points, p.label) for p in items]

    ny, nx = terrain.shape
    k = max(1, int(math.ceil(math.sqrt(nx * ny / max_nodes))))
    ox, oy = terrain.origin
    r = terrain.resolution
    xs = ox + r * np.arange(0, nx, k)
    ys = oy + r * np.arange(0, ny, k)
    z = np.asarray(terrain.heights, dtype=float)[::k, ::k]
    gx, gy = np.meshgrid(xs, ys)
    slope = np.asarray(terrain.slope(np.column_stack([gx.ravel(), gy.ravel()]), strict=False),
                       dtype=float).reshape(z.shape)
    slope = np.where(np.isfinite(z), slope, np.nan)

    scale, reverse, bar_title = COLOUR_LAYERS[color_by]
    colour = z if color_by == "height" else slope
    finite = colour[np.isfinite(colour)]
    cmin, cmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if color_by == "slope":
        cmin = 0.0
        cmax = float(np.percentile(finite, 99.5)) if finite.size else 1.0
    cmax = cmax if cmax > cmin else cmin + 1.0
    lo, hi = terrain.height_range
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = 0.0, 1.0
    lift = max(0.01 * (hi - lo), 0.02) / vertical_exaggeration

    traces = [go.Surface(
        x=xs, y=ys, z=z, surfacecolor=colour, colorscale=scale, reversescale=reverse, cmin=cmin, cmax=cmax,
        customdata=slope[:, :, None], name="terrain", showscale=True,
        colorbar=dict(title=dict(text=bar_title), len=0.75, thickness=18),
        hovertemplate="x %{x:.2f} m<br>y %{y:.2f} m<br>z %{z:.2f} m<br>slope %{customdata[0]:.1f}°<extra>terrain</extra>",
        lighting=dict(ambient=0.6, diffuse=0.7, specular=0.05, roughness=0.9), contours=dict(),
    )]
    spacing = 0.5 * r * k
    auto = iter(PATH_COLOURS * (1 + len(items) // len(PATH_COLOURS)))
    for item, xy in zip(items, xys):
        d = _densify(xy, spacing)
        h = np.asarray(terrain.height(d, strict=False), dtype=float).reshape(-1)
        s = np.asarray(terrain.slope(d, strict=False), dtype=float).reshape(-1)
        colour_of = item.color or next(auto)
        traces.append(go.Scatter3d(
            x=d[:, 0], y=d[:, 1], z=h + lift, mode="lines", name=item.label,
            line=dict(color=colour_of, width=float(item.width), dash=item.dash),
            customdata=np.column_stack([h, s]),
            hovertemplate=("x %{x:.2f} m<br>y %{y:.2f} m<br>z %{customdata[0]:.2f} m<br>"
                           "slope %{customdata[1]:.1f}°<extra>" + _escape(item.label) + "</extra>"),
        ))
    for name, p, symbol, fill in (("start", start_xy, "circle", "#FFFFFF"), ("goal", goal_xy, "diamond", "#FFD700")):
        if p is None:
            continue
        hp = float(terrain.height([p[0], p[1]], strict=False))
        sp = float(terrain.slope([p[0], p[1]], strict=False))
        zz = (hp if math.isfinite(hp) else hi) + 3 * lift
        traces.append(go.Scatter3d(
            x=[p[0]], y=[p[1]], z=[zz], mode="markers+text", name=name, text=[name], textposition="top center",
            marker=dict(size=9, symbol=symbol, color=fill, line=dict(color="#000000", width=3)),
            customdata=[[hp, sp]],
            hovertemplate=("x %{x:.2f} m<br>y %{y:.2f} m<br>z %{customdata[0]:.2f} m<br>"
                           "slope %{customdata[1]:.1f}°<extra>" + name + "</extra>"),
        ))

    min_x, max_x, min_y, max_y = terrain.bounds
    wx, wy = max(max_x - min_x, r), max(max_y - min_y, r)
    wz = max(hi - lo, 1e-6) * vertical_exaggeration
    span = max(wx, wy)
    fig = go.Figure(data=traces)
    fig.update_layout(
        title=dict(text=title or f"{nx} x {ny} nodes at {r:g} m, coloured by {color_by}", x=0.02),
        scene=dict(
            xaxis=dict(title=dict(text="x (m)")), yaxis=dict(title=dict(text="y (m)")),
            zaxis=dict(title=dict(text="z (m)")),
            aspectmode="manual", aspectratio=dict(x=wx / span, y=wy / span, z=max(wz / span, 0.05)),
            camera=dict(eye=dict(x=-0.66, y=-0.92, z=0.66)),
        ),
        legend=dict(x=0.01, y=0.92, bgcolor="rgba(255,255,255,0.75)"),
        margin=dict(l=0, r=0, t=40, b=0),
        paper_bgcolor="#FFFFFF",
    )
    return fig


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_html(
    terrain: Terrain,
    paths: PathsArg = None,
    *,
    out: str,
    start: Optional[Sequence[float]] = None,
    goal: Optional[Sequence[float]] = None,
    color_by: str = "height",
    title: Optional[str] = None,
    max_nodes: int = DEFAULT_MAX_NODES,
    vertical_exaggeration: float = 1.0,
) -> str:
    """Writes the 3D view (see :func:`figure` for the arguments) to ``out`` as one HTML file
    with plotly's JavaScript embedded (it works offline); returns ``out``. Its folder is
    created when missing; the file appears whole or not at all."""
    fig = figure(terrain, paths, start=start, goal=goal, color_by=color_by, title=title, max_nodes=max_nodes,
                 vertical_exaggeration=vertical_exaggeration)
    out = os.fspath(out)
    if os.path.isdir(out):
        raise ValueError(f"out {out!r} is a folder: give the HTML file to write")
    folder = os.path.dirname(out)
    if folder:
        os.makedirs(folder, exist_ok=True)
    with atomic_write(out, encoding="utf-8") as f:  # the file appears whole or not at all
        fig.write_html(f, include_plotlyjs=True, full_html=True, include_mathjax=False, default_height="96vh",
                       config={"displaylogo": False, "responsive": True})
    return out


def read_path(file: str) -> np.ndarray:
    """Reads a path file: ``path.json`` or ``path.csv`` as written by ``roughplan plan``, a JSON
    list of [x, y] or [x, y, z] points, or a text table (comma- or whitespace-separated) whose
    first line may name the columns (``x``, ``y`` and optionally ``z``; without names the first
    two or three columns). Returns an (N, 2) or (N, 3) array."""
    with open(file) as f:
        text = f.read()
    if file.lower().endswith(".json"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"{file}: not valid JSON ({e})") from None
        if isinstance(data, dict) and "x" in data and "y" in data:
            cols = [data["x"], data["y"]] + ([data["z"]] if "z" in data else [])
            arr = _numbers(list(zip(*cols)), file)
        elif isinstance(data, list):
            arr = _numbers(data, file)
        else:
            raise ValueError(f"{file}: expected an object with lists 'x' and 'y' (as roughplan plan writes) "
                             f"or a list of [x, y] points")
    else:
        rows = [ln.replace(",", " ").split() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
        if not rows:
            raise ValueError(f"{file}: no points in the file")
        header = None
        try:
            [float(v) for v in rows[0]]
        except ValueError:
            header, rows = [h.strip().lower() for h in rows[0]], rows[1:]
        if header is not None:
            if "x" not in header or "y" not in header:
                raise ValueError(f"{file}: the header {' '.join(header)!r} names no 'x' and 'y' columns")
            idx = [header.index("x"), header.index("y")] + ([header.index("z")] if "z" in header else [])
        else:
            idx = list(range(min(len(rows[0]), 3)))
        try:
            arr = _numbers([[r[i] for i in idx] for r in rows], file)
        except IndexError:
            raise ValueError(f"{file}: a row has fewer columns than the header") from None
    if len(arr) < 1:
        raise ValueError(f"{file}: no points in the file")
    return arr


def _numbers(rows: Sequence[Any], file: str) -> np.ndarray:
    try:
        arr = np.asarray(rows, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{file}: expected rows of 2 or 3 numbers (x, y[, z])") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"{file}: expected rows of 2 or 3 numbers (x, y[, z]), got shape {arr.shape}")
    if not np.isfinite(arr[:, :2]).all():
        raise ValueError(f"{file}: x and y must be finite numbers")
    return arr
