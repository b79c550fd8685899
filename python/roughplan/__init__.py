"""roughplan: path planning for ground robots over rough terrain.

The heavy lifting is done in Rust (the ``roughplan._native`` extension); this package
re-exports it and adds the command line (``roughplan``), plotting and the paper's experiment.

>>> import roughplan
>>> t = roughplan.Terrain.synthetic("incline:10", size=(10.0, 10.0), resolution=0.25)
>>> round(float(t.slope([3.0, 4.0])), 6)
10.0
>>> r = roughplan.dijkstra(t, (1.0, 1.0), (9.0, 9.0), metric=roughplan.Distance())
>>> r.found, r.path.shape[1]
(True, 3)
"""

from __future__ import annotations

from typing import Any, Dict

from roughplan._native import (
    Combined,
    Distance,
    Energy,
    HeightVariation,
    Limits,
    PlanResult,
    RrtStarResult,
    SimResult,
    Slope,
    Terrain,
    __version__,
    astar,
    cost_to_come,
    dijkstra,
    evaluate,
    read_las,
    rrt_star,
    rrt_star_batch,
    simulate,
    simulate_batch,
    summarize,
    write_las,
)

#: The paper's preprocessing of a point cloud, for ``Terrain.from_file(path, **PAPER)``:
#: a 0.1 m grid of the highest point per node, harmonic filling of interior holes, the
#: zero-phase Butterworth low-pass (order 3, cutoff 0.8 of Nyquist) and decimation by 3 (0.3 m).
PAPER: Dict[str, Any] = {
    "resolution": 0.1,
    "aggregation": "max",
    "fill": "harmonic",
    "smoothing": "paper",
    "decimate": 3,
}

#: The paper's query on its motocross field (terrain frame, metres).
PAPER_START = (13.8, -4.1)
PAPER_GOAL = (-15.0, 1.25)

__all__ = [
    "Combined",
    "Distance",
    "Energy",
    "HeightVariation",
    "Limits",
    "PAPER",
    "PAPER_GOAL",
    "PAPER_START",
    "PlanResult",
    "RrtStarResult",
    "SimResult",
    "Slope",
    "Terrain",
    "__version__",
    "astar",
    "cost_to_come",
    "dijkstra",
    "evaluate",
    "read_las",
    "rrt_star",
    "rrt_star_batch",
    "simulate",
    "simulate_batch",
    "summarize",
    "write_las",
]
