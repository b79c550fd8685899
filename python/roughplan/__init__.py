"""roughplan: path planning for ground robots over rough terrain.

The heavy lifting is done in Rust (the ``roughplan._native`` extension); this package
re-exports it and adds the command line (``roughplan``), plotting and the paper's experiment.

>>> import roughplan
>>> t = roughplan.Terrain.synthetic("incline:10", size=(10.0, 10.0), resolution=0.25)
>>> round(float(t.slope([3.0, 4.0])), 6)
10.0
"""

from __future__ import annotations

from roughplan._native import Terrain, __version__

__all__ = [
    "Terrain",
    "__version__",
]
