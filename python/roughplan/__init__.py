"""roughplan: path planning for ground robots over rough terrain.

The heavy lifting is done in Rust (the ``roughplan._native`` extension); this package
re-exports it. The pure-Python modules:

* :mod:`roughplan.problem`: terrain specs and loading, metric names, default start and goal;
* :mod:`roughplan.plot`: figures (matplotlib ``Figure`` objects; no backend is chosen);
* :mod:`roughplan.reproduce`: the paper's experiment;
* :mod:`roughplan.ros`: ROS bags in (PointCloud2, GridMap) and out (nav_msgs/Path), with the
  ``roughplan[ros]`` extra;
* :mod:`roughplan.cli`: the ``roughplan`` command line (the only module that parses arguments).

>>> import roughplan
>>> t = roughplan.Terrain.synthetic("incline:10", size=(10.0, 10.0), resolution=0.25)
>>> round(float(t.slope([3.0, 4.0])), 6)
10.0
>>> r = roughplan.dijkstra(t, (1.0, 1.0), (9.0, 9.0), metric=roughplan.Distance())
>>> r.found, r.path.shape[1]
(True, 3)
"""

from __future__ import annotations

from roughplan._native import (
    BatchSummary,
    Combined,
    Distance,
    Energy,
    Evaluation,
    HeightVariation,
    Limits,
    PlanResult,
    Quartiles,
    Robot,
    RobotPoses,
    RrtStarResult,
    SimResult,
    Slope,
    Terrain,
    Traversability,
    __version__,
    astar,
    cost_to_come,
    dijkstra,
    evaluate,
    read_las,
    rrt_star,
    shortcut,
    simulate,
    summarize,
    theta_star,
    write_las,
)
from roughplan.progress import rrt_star_batch, simulate_batch
from roughplan import ros

from roughplan.problem import CLEAN, PAPER, PAPER_GOAL, PAPER_START

__all__ = [
    "BatchSummary",
    "CLEAN",
    "Combined",
    "Distance",
    "Energy",
    "Evaluation",
    "HeightVariation",
    "Limits",
    "PAPER",
    "PAPER_GOAL",
    "PAPER_START",
    "PlanResult",
    "Quartiles",
    "Robot",
    "RobotPoses",
    "RrtStarResult",
    "SimResult",
    "Slope",
    "Terrain",
    "Traversability",
    "__version__",
    "astar",
    "cost_to_come",
    "dijkstra",
    "evaluate",
    "read_las",
    "rrt_star",
    "rrt_star_batch",
    "shortcut",
    "simulate",
    "simulate_batch",
    "summarize",
    "theta_star",
    "write_las",
]
