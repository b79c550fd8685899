"""Figures: hillshade and slope maps of a terrain, with paths drawn over them, and the
paper's experiment figures (time and distance against RRT* iterations and grid resolution).

Every map is drawn in the terrain frame with axes in metres and colour bars with units.
The figures are :class:`matplotlib.figure.Figure` objects made without pyplot, so importing
this module changes no global matplotlib state (no backend is chosen, no figure is
registered with pyplot) and saving works on machines without a display.
"""

from __future__ import annotations

from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import matplotlib.patheffects as pe
from matplotlib.axes import Axes
from matplotlib.colors import LightSource
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

from roughplan._native import Terrain
from roughplan.files import save_figure

#: One colour per metric, used by every figure (colour-blind-safe Okabe-Ito hues).
METRIC_COLOURS: Dict[str, str] = {
    "distance": "#0072B2",  # blue
    "height": "#E69F00",  # orange
    "slope": "#009E73",  # green
    "combined": "#CC79A7",  # pink
    "energy": "#56B4E9",  # sky blue
    "traversability": "#D55E00",  # vermilion
}

#: Line style per planner.
PLANNER_STYLES: Dict[str, str] = {"dijkstra": "-", "astar": "-", "thetastar": "-.", "rrtstar": "--"}

#: Display names.
PLANNER_NAMES: Dict[str, str] = {"dijkstra": "Dijkstra", "astar": "A*", "thetastar": "Lazy Theta*",
                                  "rrtstar": "RRT*"}


def _extent(terrain: Terrain) -> Tuple[float, float, float, float]:
    min_x, max_x, min_y, max_y = terrain.bounds
    h = 0.5 * terrain.resolution
    return (min_x - h, max_x + h, min_y - h, max_y + h)


def draw_terrain(
    ax: Axes, terrain: Terrain, layer: str = "height", alpha: float = 0.65
) -> AxesImage:
    """Draws a hillshaded height map (``layer="height"``) or a slope map (``"slope"``) on ax.

    Unknown cells are left white. Returns the image, for a colour bar (its label, with units,
    is in the image's ``colorbar_label`` attribute).
    """
    z = terrain.heights
    known = ~np.isnan(z)
    filled = np.where(known, z, np.nanmin(z) if known.any() else 0.0)
    ls = LightSource(azdeg=315, altdeg=45)
    shade = ls.hillshade(filled, vert_exag=1.0, dx=terrain.resolution, dy=terrain.resolution)
    if layer == "slope":
        values = terrain.slope_map()
        cmap, label = "magma_r", "slope angle (deg)"
        vmin, vmax = 0.0, float(np.nanpercentile(values, 99.5)) if np.isfinite(values).any() else 1.0
    elif layer == "height":
        values = z
        cmap, label = "terrain", "height (m)"
        vmin, vmax = terrain.height_range
    else:
        raise ValueError(f"layer must be 'height' or 'slope', got {layer!r}")
    ax.imshow(
        np.where(known, shade, np.nan),
        origin="lower",
        extent=_extent(terrain),
        cmap="gray",
        vmin=0,
        vmax=1,
        interpolation="nearest",
    )
    im = ax.imshow(
        np.where(known, values, np.nan),
        origin="lower",
        extent=_extent(terrain),
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        alpha=alpha,
        interpolation="nearest",
    )
    im.colorbar_label = label  # type: ignore[attr-defined]
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return im


def draw_path(
    ax: Axes,
    path: np.ndarray,
    label: Optional[str] = None,
    color: str = "#00E5FF",
    ls: str = "-",
    lw: float = 2.0,
) -> None:
    """Draws a path ((N, >=2) array, x and y in the first columns) with a dark outline so
    that it stays visible over any terrain colour."""
    p = np.asarray(path, dtype=float)
    ax.plot(
        p[:, 0],
        p[:, 1],
        color=color,
        ls=ls,
        lw=lw,
        label=label,
        path_effects=[pe.Stroke(linewidth=lw + 1.8, foreground="black", alpha=0.8), pe.Normal()],
        solid_capstyle="round",
        dash_capstyle="round",
    )


def mark_start_goal(ax: Axes, start: Sequence[float], goal: Sequence[float], legend: bool = True) -> None:
    """Marks the start (white circle) and the goal (yellow star)."""
    ax.plot([start[0]], [start[1]], marker="o", ms=9, mfc="white", mec="black", mew=1.5, ls="none",
            label="start" if legend else None, zorder=5)
    ax.plot([goal[0]], [goal[1]], marker="*", ms=15, mfc="#FFD700", mec="black", mew=1.2, ls="none",
            label="goal" if legend else None, zorder=5)


def terrain_figure(
    terrain: Terrain,
    title: str = "",
    paths: Optional[Sequence[Tuple[str, np.ndarray]]] = None,
    points: Iterable[Tuple[str, Sequence[float]]] = (),
    start: Optional[Sequence[float]] = None,
    goal: Optional[Sequence[float]] = None,
) -> Figure:
    """A two-panel figure: hillshaded height map and slope map, with optional paths
    (label, (N, >=2) array), marked points (label, (x, y)) and a start and goal."""
    fig = Figure(figsize=(13, 5.2), layout="constrained")
    axes = fig.subplots(1, 2)
    colours = ["#00E5FF", "#FF4FD8", "#FFFFFF", "#7CFC00"]
    points = list(points)
    for ax, layer in zip(axes, ("height", "slope")):
        im = draw_terrain(ax, terrain, layer)
        fig.colorbar(im, ax=ax, label=im.colorbar_label, shrink=0.85)  # type: ignore[attr-defined]
        for i, (label, path) in enumerate(paths or ()):
            draw_path(ax, path, label=label, color=colours[i % len(colours)])
        for label, (px, py) in points:
            ax.plot([px], [py], marker="o", ms=7, mec="k", ls="none", label=label)
        if start is not None and goal is not None:
            mark_start_goal(ax, start, goal)
        if paths or points or start is not None:
            ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
        ax.set_title({"height": "height (hillshade)", "slope": "slope angle"}[layer])
    if title:
        fig.suptitle(title)
    return fig


def _note(fig: Figure, text: str) -> None:
    fig.text(0.5, 0.005, text, ha="center", va="bottom", fontsize=8, color="0.3", wrap=True)


def empty_note(ax: Axes, text: str) -> None:
    """Says in the middle of a panel why it has no data (instead of leaving it blank)."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10, wrap=True,
            bbox=dict(boxstyle="round", facecolor="white", edgecolor="0.6", alpha=0.9), zorder=10)


def _boxes(ax: Axes, groups: Sequence[Sequence[float]], labels: Sequence[str], color: str,
           empty: str = "no data") -> None:
    """Box plots at positions 1..n (empty groups are skipped), with the runs as dots; without
    any data, the panel says ``empty``."""
    pos = [i + 1 for i, g in enumerate(groups) if len(g)]
    data = [list(g) for g in groups if len(g)]
    if not data:
        empty_note(ax, empty)
    if data:
        ax.boxplot(
            data,
            positions=pos,
            widths=0.55,
            patch_artist=True,
            boxprops=dict(facecolor=color, alpha=0.35, edgecolor=color),
            medianprops=dict(color="black", lw=1.5),
            whiskerprops=dict(color=color),
            capprops=dict(color=color),
            showfliers=False,  # every run is drawn as a dot
        )
        for p, g in zip(pos, data):
            jitter = np.linspace(-0.12, 0.12, len(g)) if len(g) > 1 else np.zeros(1)
            ax.plot(p + jitter, g, "o", ms=3.5, color=color, alpha=0.9, zorder=3)
    ax.set_xticks(range(1, len(labels) + 1))
    ax.set_xticklabels(labels)
    ax.set_xlim(0.4, len(labels) + 0.6)


def time_figure(
    iterations: Sequence[int],
    rrt_seconds: Sequence[Sequence[float]],
    resolutions: Sequence[float],
    dijkstra_seconds: Sequence[Sequence[float]],
    runs: int,
    note: str = "",
) -> Figure:
    """Fig. 7: planning time against RRT* iterations (left) and Dijkstra resolution (right),
    box plots over the runs."""
    fig = Figure(figsize=(12, 4.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    fig.get_layout_engine().set(rect=(0, 0.05, 1, 0.95))  # type: ignore[union-attr, call-arg]
    _boxes(a, [[1e3 * s for s in g] for g in rrt_seconds], [str(n) for n in iterations], METRIC_COLOURS["distance"])
    a.set_xlabel("RRT* iterations")
    a.set_ylabel("planning time (ms)")
    a.set_title(f"RRT* (distance metric), {runs} runs (seeds) each")
    _boxes(b, [[1e3 * s for s in g] for g in dijkstra_seconds], [f"{r:g}" for r in resolutions], "#D55E00")
    b.set_xlabel("Dijkstra grid resolution (m)")
    b.set_ylabel("planning time (ms)")
    b.set_title(f"Dijkstra (distance metric), {runs} runs each")
    for ax in (a, b):
        ax.set_yscale("log")
        ax.grid(True, which="both", axis="y", alpha=0.3)
    fig.suptitle("Fig. 7: processing time")
    if note:
        _note(fig, note)
    return fig


def distance_figure(
    iterations: Sequence[int],
    rrt_distances: Sequence[Sequence[float]],
    resolutions: Sequence[float],
    dijkstra_distances: Sequence[float],
    runs: int,
    reference_resolution: float = 0.3,
    note: str = "",
) -> Figure:
    """Fig. 8: total path distance against RRT* iterations (box plots over runs, left) and
    Dijkstra resolution (a line: Dijkstra is deterministic, right)."""
    fig = Figure(figsize=(12, 4.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    fig.get_layout_engine().set(rect=(0, 0.05, 1, 0.95))  # type: ignore[union-attr, call-arg]
    _boxes(a, rrt_distances, [str(n) for n in iterations], METRIC_COLOURS["distance"],
           empty="no RRT* run found a path from start to goal")
    ref = [d for r, d in zip(resolutions, dijkstra_distances) if abs(r - reference_resolution) < 1e-9]
    handles = [Line2D([], [], marker="s", ls="none", color=METRIC_COLOURS["distance"], alpha=0.6,
                      label=f"RRT*, {runs} runs")]
    if ref and np.isfinite(ref[0]):
        a.axhline(ref[0], color="#D55E00", ls="--", lw=1.2)
        handles.append(Line2D([], [], color="#D55E00", ls="--",
                              label=f"Dijkstra at {reference_resolution:g} m: {ref[0]:.2f} m"))
    a.legend(handles=handles, loc="upper right", fontsize=8)
    a.set_xlabel("RRT* iterations")
    a.set_ylabel("total path distance (m)")
    a.set_title("RRT* (distance metric)")
    b.plot(list(resolutions), list(dijkstra_distances), "o-", color="#D55E00", lw=2, label="Dijkstra")
    if not any(np.isfinite(d) for d in dijkstra_distances):
        empty_note(b, "Dijkstra found no path from start to goal at any resolution")
    for r, d in zip(resolutions, dijkstra_distances):
        if np.isfinite(d):
            b.annotate(f"{d:.2f}", (r, d), textcoords="offset points", xytext=(0, 7), ha="center", fontsize=8)
    b.set_xlabel("Dijkstra grid resolution (m)")
    b.set_title("Dijkstra (distance metric; deterministic)")
    b.set_xticks(list(resolutions))
    b.margins(x=0.08, y=0.25)
    b.legend(loc="best", fontsize=8)
    b.set_ylabel("total path distance (m)")
    for ax in (a, b):
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Fig. 8: total path distance")
    if note:
        _note(fig, note)
    return fig


def paths_figure(
    terrain: Terrain,
    panels: Sequence[Tuple[str, Sequence[Tuple[str, str, np.ndarray]]]],
    start: Sequence[float],
    goal: Sequence[float],
    ncols: int = 2,
    title: str = "",
    styles: Optional[Mapping[str, str]] = None,
    note: str = "",
    missing: Optional[Mapping[str, str]] = None,
) -> Figure:
    """Fig. 9: one hillshade panel per entry of ``panels`` (title, [(label, metric, path)]),
    each path in its metric's colour of :data:`METRIC_COLOURS`, start and goal marked.
    ``styles`` gives a line style per panel title (default solid); ``missing`` a text per panel
    title saying which paths are absent and why, written on the panel."""
    n = len(panels)
    nrows = int(np.ceil(n / ncols))
    min_x, max_x, min_y, max_y = terrain.bounds
    aspect = (max_y - min_y) / max(max_x - min_x, 1e-9)
    w = 6.6 * ncols
    fig = Figure(figsize=(w, nrows * 6.6 * aspect + 1.2), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if note:
        fig.get_layout_engine().set(rect=(0, 0.04, 1, 0.96))  # type: ignore[union-attr, call-arg]
    im = None
    for ax, (name, paths) in zip(axes.ravel(), panels):
        im = draw_terrain(ax, terrain, "height", alpha=0.45)
        for i, (label, metric, path) in enumerate(paths):
            if path is None or len(path) == 0:
                continue
            # Later paths thinner, so that overlapping stretches still show every colour.
            draw_path(ax, path, label=label, color=METRIC_COLOURS.get(metric, "white"),
                      ls=(styles or {}).get(name, "-"), lw=max(3.6 - 0.7 * i, 1.2))
        mark_start_goal(ax, start, goal)
        if missing and missing.get(name):
            empty_note(ax, missing[name])
        ax.set_title(name)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=8.5, frameon=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if im is not None:
        fig.colorbar(im, ax=axes.ravel().tolist(), label=im.colorbar_label, shrink=0.8)  # type: ignore[attr-defined]
    if title:
        fig.suptitle(title)
    if note:
        _note(fig, note)
    return fig


def save(fig: Figure, path: str, dpi: int = 130) -> str:
    """Saves a figure (the format from the file name's extension) through a temporary file
    renamed when complete; returns the path."""
    save_figure(fig, path, dpi=dpi)
    return path


__all__: List[str] = [
    "METRIC_COLOURS",
    "PLANNER_NAMES",
    "PLANNER_STYLES",
    "distance_figure",
    "draw_path",
    "draw_terrain",
    "empty_note",
    "mark_start_goal",
    "paths_figure",
    "save",
    "terrain_figure",
    "time_figure",
]
