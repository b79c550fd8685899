"""Draws docs/img/sparse_fill.png: a sparse LeGO-LOAM-like cloud (25 points/m^2 over 60 x 60 m,
the corner x > 40, y > 40 never scanned, one wild return at z = 1e8 m) under the paper's
preprocessing and under roughplan.CLEAN, with a 40 m Dijkstra path where one exists.

    python scripts/sparse_figure.py [OUT.png]
"""

from __future__ import annotations

import io
import sys

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

import roughplan as rp
from roughplan.plot import draw_path, draw_terrain, mark_start_goal


def cloud(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 60.0, size=(int(25 * 60 * 60), 2))
    xy = xy[(xy[:, 0] <= 40.0) | (xy[:, 1] <= 40.0)]
    z = 0.6 * np.sin(xy[:, 0] / 7.0) + 0.4 * np.cos(xy[:, 1] / 5.0) + 0.02 * xy[:, 0]
    z += rng.normal(0.0, 0.01, len(z))
    pts = np.column_stack([xy, z])
    return np.vstack([pts, [[20.0, 30.0, 1e8]]])


def main(out: str = "docs/img/sparse_fill.png") -> None:
    pts = cloud()
    start, goal = (8.0, 20.0), (48.0, 20.0)
    cases = [("paper's preprocessing (0.1 m bins, harmonic fill)", rp.PAPER),
             ("roughplan.CLEAN (auto resolution, SOR, median, bounded fill)", rp.CLEAN)]
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (title, options) in zip(axes, cases):
        t = rp.Terrain.from_points(pts, **options)
        lo, hi = t.height_range
        known = 100 * t.known_fraction
        draw_terrain(ax, t)
        try:
            r = rp.dijkstra(t, start, goal, metric=rp.Distance())
            found = r.found
        except ValueError:  # start or goal on unknown ground
            found = False
        if found:
            draw_path(ax, r.path, label=f"Dijkstra, {r.cost:.1f} m")
        mark_start_goal(ax, start, goal, legend=False)
        ax.set_title(f"{title}\n{t.resolution:g} m, {known:.0f}% known, heights {lo:.3g}..{hi:.3g} m, "
                     f"{'path found' if found else 'no path'}", fontsize=8.5)
        ax.set_xlim(-1, 61)
        ax.set_ylim(-1, 61)
        if found:
            ax.legend(loc="upper left", fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=72, format="png")
    buf.seek(0)
    # A 128-colour palette keeps the picture small for the README.
    Image.open(buf).convert("RGB").quantize(colors=128).save(out, optimize=True)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
