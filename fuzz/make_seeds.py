"""Writes the seed corpora of the `las` and `geotiff` fuzz targets with roughplan's own writers:
small but complete files (a few dozen points, a few dozen pixels) that cover the readers'
branches, so the fuzzer starts from valid structure instead of random bytes.

    python fuzz/make_seeds.py        # from the repository root, with roughplan installed

Rewrites fuzz/corpus/las/seed-* and fuzz/corpus/geotiff/seed-* (the same bytes each time).
"""

from __future__ import annotations

import os
import sys
import tempfile

import numpy as np

import roughplan as rp

ROOT = os.path.dirname(os.path.abspath(__file__))


def cloud(n: int, seed: int, shift=(0.0, 0.0)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 6, n) + shift[0]
    y = rng.uniform(0, 4, n) + shift[1]
    z = np.sin(x - shift[0]) + 0.1 * (y - shift[1])
    return np.round(np.column_stack([x, y, z]), 3)


def las_seeds(folder: str) -> None:
    cls = np.array([2, 2, 5, 1] * 10)
    rn = np.array([1, 1, 2, 1] * 10)
    nr = np.array([1, 2, 2, 1] * 10)
    cases = [
        ("seed-pf6.las", dict(point_format=6), cloud(40, 1)),
        ("seed-pf6-classes-returns.las", dict(point_format=6, classification=cls.tolist(), return_number=rn.tolist(),
                                              number_of_returns=nr.tolist()), cloud(40, 2)),
        ("seed-pf0.las", dict(point_format=0, classification=cls.tolist()), cloud(40, 3)),
        ("seed-pf1.las", dict(point_format=1), cloud(40, 4)),
        ("seed-pf3.las", dict(point_format=3), cloud(40, 5)),
        ("seed-pf8.las", dict(point_format=8), cloud(40, 6)),
        ("seed-utm-epsg.las", dict(crs="EPSG:32723"), cloud(40, 7, (5e5, 7e6))),
        ("seed-wkt.las", dict(crs='LOCAL_CS["local",UNIT["metre",1]]'), cloud(40, 8)),
        ("seed-pf6.laz", dict(point_format=6, classification=cls.tolist()), cloud(40, 9)),
        ("seed-pf1.laz", dict(point_format=1), cloud(40, 10)),
    ]
    for name, kwargs, pts in cases:
        kwargs.setdefault("compress", name.endswith(".laz"))
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, name)
            rp.write_las(path, pts, **kwargs)
            back, _ = rp.read_las(path)
            assert np.allclose(back, pts, atol=1e-3), name
            with open(path, "rb") as f:
                data = f.read()
        with open(os.path.join(folder, os.path.splitext(name)[0] + ("-laz" if name.endswith(".laz") else "")),
                  "wb") as f:
            f.write(data)


def geotiff_seeds(folder: str) -> None:
    rng = np.random.default_rng(0)
    h = rng.uniform(100, 120, (6, 7))
    holes = h.copy()
    holes[2, 3] = np.nan
    holes[0, 0] = np.nan
    cases = [
        ("seed-f64-deflate", h, dict(), None),
        ("seed-f32-lzw", h, dict(sample="float32", compression="lzw"), None),
        ("seed-f64-none", h, dict(compression="none"), None),
        ("seed-pixel-is-point", h, dict(pixel_is_point=True), None),
        ("seed-nodata", holes, dict(), None),
        ("seed-utm-epsg", h, dict(), "EPSG:32723"),
    ]
    for name, heights, kwargs, crs in cases:
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "src.las")
            ny, nx = heights.shape
            origin = (5e5, 7e6) if crs else (0.0, 0.0)
            t = rp.Terrain.from_heights(heights, 0.5, origin)
            if crs:
                # A CRS travels with a terrain read from a file: go through a LAS of the nodes.
                x, y = t.node_grid()
                pts = np.column_stack([x.ravel(), y.ravel(), heights.ravel()])
                rp.write_las(src, pts, crs=crs)
                t = rp.Terrain.from_file(src, resolution=0.5)
                assert t.crs == crs and t.shape == (ny, nx)
            path = os.path.join(tmp, "dem.tif")
            t.write_geotiff(path, **kwargs)
            back = rp.Terrain.from_file(path)
            assert back.shape == t.shape, name
            with open(path, "rb") as f:
                data = f.read()
        with open(os.path.join(folder, name), "wb") as f:
            f.write(data)


def main() -> int:
    for target, make in (("las", las_seeds), ("geotiff", geotiff_seeds)):
        folder = os.path.join(ROOT, "corpus", target)
        os.makedirs(folder, exist_ok=True)
        make(folder)
        names = sorted(n for n in os.listdir(folder) if n.startswith("seed-"))
        sizes = [os.path.getsize(os.path.join(folder, n)) for n in names]
        print(f"{target}: {len(names)} seeds, {min(sizes)}..{max(sizes)} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
