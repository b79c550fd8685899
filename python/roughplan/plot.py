"""Figures: hillshade and slope maps of a terrain, with paths drawn over them.

Every figure is drawn in the terrain frame with axes in metres and colour bars with units.
Uses matplotlib's non-interactive Agg backend, so it works on machines without a display.
"""

from __future__ import annotations

from typing import Iterable, Optional, Sequence, Tuple

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402

from roughplan._native import Terrain  # noqa: E402


def node_grid(terrain: Terrain) -> Tuple[np.ndarray, np.ndarray]:
    """(X, Y) coordinates of every grid node, each of shape ``terrain.shape``."""
    ny, nx = terrain.shape
    ox, oy = terrain.origin
    r = terrain.resolution
    return np.meshgrid(ox + r * np.arange(nx), oy + r * np.arange(ny))


def slope_map(terrain: Terrain) -> np.ndarray:
    """Slope angle in degrees at every node (NaN where unknown)."""
    x, y = node_grid(terrain)
    xy = np.column_stack([x.ravel(), y.ravel()])
    return np.asarray(terrain.slope(xy, strict=False)).reshape(terrain.shape)


def _extent(terrain: Terrain) -> Tuple[float, float, float, float]:
    min_x, max_x, min_y, max_y = terrain.bounds
    h = 0.5 * terrain.resolution
    return (min_x - h, max_x + h, min_y - h, max_y + h)


def draw_terrain(ax: "plt.Axes", terrain: Terrain, layer: str = "height") -> "matplotlib.image.AxesImage":
    """Draws a hillshaded height map (``layer="height"``) or a slope map (``"slope"``) on ax.

    Unknown cells are left white. Returns the image, for a colour bar.
    """
    z = terrain.heights
    known = ~np.isnan(z)
    filled = np.where(known, z, np.nanmin(z) if known.any() else 0.0)
    ls = LightSource(azdeg=315, altdeg=45)
    shade = ls.hillshade(filled, vert_exag=1.0, dx=terrain.resolution, dy=terrain.resolution)
    if layer == "slope":
        values = slope_map(terrain)
        cmap, label = "magma_r", "slope (deg)"
        vmin, vmax = 0.0, float(np.nanpercentile(values, 99.5)) if np.isfinite(values).any() else 1.0
    else:
        values = z
        cmap, label = "terrain", "height (m)"
        vmin, vmax = terrain.height_range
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
        alpha=0.65,
        interpolation="nearest",
    )
    im.colorbar_label = label  # type: ignore[attr-defined]
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return im


def terrain_figure(
    terrain: Terrain,
    title: str = "",
    paths: Optional[Sequence[Tuple[str, np.ndarray]]] = None,
    points: Iterable[Tuple[str, Sequence[float]]] = (),
) -> "plt.Figure":
    """A two-panel figure: hillshaded height map and slope map, with optional paths
    (label, (N, >=2) array) and marked points (label, (x, y))."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), constrained_layout=True)
    for ax, layer in zip(axes, ("height", "slope")):
        im = draw_terrain(ax, terrain, layer)
        fig.colorbar(im, ax=ax, label=im.colorbar_label, shrink=0.85)  # type: ignore[attr-defined]
        for label, path in paths or ():
            p = np.asarray(path)
            ax.plot(p[:, 0], p[:, 1], lw=1.8, label=label)
        for label, (px, py) in points:
            ax.plot([px], [py], marker="o", ms=7, mec="k", ls="none", label=label)
        if paths or points:
            ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
        ax.set_title({"height": "height (hillshade)", "slope": "slope angle"}[layer])
    if title:
        fig.suptitle(title)
    return fig
