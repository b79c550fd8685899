"""Type stubs of the native extension module ``roughplan._native``."""

from __future__ import annotations

from typing import Any, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike

class Terrain:
    @staticmethod
    def from_heights(
        heights: ArrayLike,
        resolution: float,
        origin: Tuple[float, float] = (0.0, 0.0),
        *,
        interpolation: str = "bicubic",
    ) -> Terrain: ...
    @staticmethod
    def from_points(
        points: ArrayLike,
        *,
        resolution: float = 0.1,
        aggregation: str = "max",
        interpolation: str = "bicubic",
        max_cells: int = 100000000,
    ) -> Terrain: ...
    @staticmethod
    def synthetic(
        kind: str = "motocross",
        *,
        size: Optional[Tuple[float, float]] = None,
        resolution: float = 0.1,
        seed: int = 0,
        interpolation: str = "bicubic",
    ) -> Terrain: ...
    @property
    def heights(self) -> npt.NDArray[np.float64]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def bounds(self) -> Tuple[float, float, float, float]: ...
    @property
    def shape(self) -> Tuple[int, int]: ...
    @property
    def origin(self) -> Tuple[float, float]: ...
    @property
    def interpolation(self) -> str: ...
    @property
    def known_fraction(self) -> float: ...
    @property
    def dropped_points(self) -> int: ...
    @property
    def height_range(self) -> Tuple[float, float]: ...
    def height(self, xy: ArrayLike, *, strict: bool = True) -> Union[float, npt.NDArray[np.float64]]: ...
    def gradient(self, xy: ArrayLike, *, strict: bool = True) -> npt.NDArray[np.float64]: ...
    def normal(self, xy: ArrayLike, *, strict: bool = True) -> npt.NDArray[np.float64]: ...
    def slope(
        self, xy: ArrayLike, *, degrees: bool = True, strict: bool = True
    ) -> Union[float, npt.NDArray[np.float64]]: ...
    def three_point_slope(self, xy: ArrayLike, *, delta: float = 1e-3) -> npt.NDArray[np.float64]: ...
