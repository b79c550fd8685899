"""Georeferenced outputs: the planned path as GeoJSON, with the terrain's CRS."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Optional

import numpy as np


def path_geojson(path: np.ndarray, crs: Optional[str], properties: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """A GeoJSON FeatureCollection holding the path as one LineString of (x, y, z).

    Coordinates are the terrain's own (roughplan never reprojects). An EPSG CRS is given as a
    named CRS (``urn:ogc:def:crs:EPSG::CODE``, as GDAL and QGIS read it); a WKT CRS as the
    foreign member ``crs_wkt``. Without a CRS there is no ``crs`` member.
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] < 3:
        raise ValueError(f"path must have shape (N, 3), got {p.shape}")
    if not np.isfinite(p[:, :3]).all():
        raise ValueError("path has a NaN or infinite coordinate")
    coords = [[float(x), float(y), float(z)] for x, y, z in p[:, :3]]
    doc: Dict[str, Any] = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                # A one-point path (start == goal) is a Point: a LineString needs two positions.
                "geometry": {"type": "LineString", "coordinates": coords}
                if len(coords) >= 2
                else {"type": "Point", "coordinates": coords[0] if coords else []},
                "properties": dict(properties or {}),
            }
        ],
    }
    if crs:
        code = crs.upper().removeprefix("EPSG:") if crs.upper().startswith("EPSG:") else None
        if code is not None and code.isdigit():
            doc["crs"] = {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{code}"}}
        else:
            doc["crs_wkt"] = crs
    return doc


def headings_deg(path: np.ndarray) -> np.ndarray:
    """Heading of travel at each vertex in degrees, counter-clockwise from +x, in (-180, 180]:
    the direction of the segment leaving the vertex (the last vertex keeps the previous one;
    repeated points keep the heading before them)."""
    p = np.asarray(path, dtype=float)
    n = len(p)
    out = np.zeros(n)
    if n < 2:
        return out
    d = np.diff(p[:, :2], axis=0)
    h = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    moving = np.hypot(d[:, 0], d[:, 1]) > 0
    last = float(h[moving][0]) if moving.any() else 0.0
    for i in range(n - 1):
        if moving[i]:
            last = float(h[i])
        out[i] = last
    out[-1] = out[-2]
    return out


def write_path_geojson(path: np.ndarray, out_path: str, crs: Optional[str],
                       properties: Optional[Dict[str, Any]] = None) -> str:
    """Writes :func:`path_geojson` to ``out_path`` (through a temporary file renamed at the end)."""
    props = {k: v for k, v in (properties or {}).items()
             if not (isinstance(v, float) and not math.isfinite(v))}
    doc = path_geojson(path, crs, props)
    tmp = f"{out_path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, out_path)
    return out_path
