"""Type stubs of the native extension module ``roughplan._native``."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

from typing import final

_ArrayLike = npt.ArrayLike

@final
class Terrain:
    @staticmethod
    def from_heights(
        heights: _ArrayLike,
        resolution: float,
        origin: Tuple[float, float] = ...,
        *,
        interpolation: str = "bicubic",
        nodata: Optional[float] = None,
    ) -> Terrain: ...
    @staticmethod
    def from_points(
        points: _ArrayLike,
        *,
        resolution: Union[float, str, None] = None,
        aggregation: str = "max",
        fill: Optional[str] = None,
        smoothing: Optional[str] = None,
        decimate: int = 1,
        interpolation: str = "bicubic",
        max_cells: int = ...,
        outliers: Optional[str] = None,
    ) -> Terrain: ...
    @staticmethod
    def from_file(
        path: Union[str, "os.PathLike[str]"],
        *,
        resolution: Union[float, str, None] = None,
        aggregation: str = "max",
        fill: Optional[str] = None,
        smoothing: Optional[str] = None,
        decimate: int = 1,
        interpolation: str = "bicubic",
        max_cells: int = ...,
        max_read_bytes: int = ...,
        classes: Optional[Sequence[int]] = None,
        returns: Union[None, str, Sequence[int]] = None,
        crs: Optional[str] = None,
        topic: Optional[str] = None,
        message: Optional[int] = None,
        layer: Optional[str] = None,
        outliers: Optional[str] = None,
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
    def memory(self) -> Dict[str, int]: ...
    @property
    def known_fraction(self) -> float: ...
    @property
    def dropped_points(self) -> int: ...
    @property
    def height_range(self) -> Tuple[float, float]: ...
    @property
    def binning_resolution(self) -> Optional[float]: ...
    @property
    def point_density(self) -> Optional[float]: ...
    @property
    def outliers_removed(self) -> int: ...
    @property
    def crs(self) -> Optional[str]: ...
    def write_geotiff(
        self,
        path: Union[str, "os.PathLike[str]"],
        layer: Optional[_ArrayLike] = None,
        *,
        sample: str = "float64",
        compression: str = "deflate",
        pixel_is_point: bool = False,
    ) -> None: ...
    def node_grid(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def slope_map(self, *, degrees: bool = True) -> npt.NDArray[np.float64]: ...
    def height(self, xy: _ArrayLike, *, strict: bool = True) -> Union[float, npt.NDArray[np.float64]]: ...
    def gradient(self, xy: _ArrayLike, *, strict: bool = True) -> npt.NDArray[np.float64]: ...
    def normal(self, xy: _ArrayLike, *, strict: bool = True) -> npt.NDArray[np.float64]: ...
    def slope(
        self, xy: _ArrayLike, *, degrees: bool = True, strict: bool = True
    ) -> Union[float, npt.NDArray[np.float64]]: ...
    def three_point_slope(self, xy: _ArrayLike, *, delta: float = 1e-3) -> npt.NDArray[np.float64]: ...
    def pose(
        self, xy: _ArrayLike, yaw: Union[float, Sequence[float]], robot: Optional[Robot] = None
    ) -> RobotPoses: ...

@final
class Traversability:
    def __new__(cls, robot: Optional[Robot] = None, weight: float = 4.0) -> Traversability: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def weight(self) -> float: ...

@final
class Robot:
    def __new__(
        cls,
        *,
        chassis_length: Optional[float] = None,
        chassis_width: Optional[float] = None,
        chassis_height: Optional[float] = None,
        mass: Optional[float] = None,
        wheel_radius: Optional[float] = None,
        wheel_width: Optional[float] = None,
        wheelbase: Optional[float] = None,
        track_width: Optional[float] = None,
        ground_clearance: Optional[float] = None,
        max_roll_deg: Optional[float] = None,
        max_pitch_up_deg: Optional[float] = None,
        max_pitch_down_deg: Optional[float] = None,
        max_step: Optional[float] = None,
        min_clearance: Optional[float] = None,
    ) -> Robot: ...
    @property
    def chassis_length(self) -> float: ...
    @property
    def chassis_width(self) -> float: ...
    @property
    def chassis_height(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def wheel_width(self) -> float: ...
    @property
    def wheelbase(self) -> float: ...
    @property
    def track_width(self) -> float: ...
    @property
    def ground_clearance(self) -> float: ...
    @property
    def max_roll_deg(self) -> float: ...
    @property
    def max_pitch_up_deg(self) -> float: ...
    @property
    def max_pitch_down_deg(self) -> float: ...
    @property
    def max_step(self) -> float: ...
    @property
    def min_clearance(self) -> float: ...
    @property
    def footprint_length(self) -> float: ...
    @property
    def pose_spacing(self) -> float: ...
    def to_dict(self) -> Dict[str, float]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class RobotPoses:
    def __len__(self) -> int: ...
    @property
    def known(self) -> npt.NDArray[np.bool_]: ...
    @property
    def allowed(self) -> npt.NDArray[np.bool_]: ...
    @property
    def violations(self) -> List[Optional[str]]: ...
    @property
    def roll_deg(self) -> npt.NDArray[np.float64]: ...
    @property
    def pitch_deg(self) -> npt.NDArray[np.float64]: ...
    @property
    def step(self) -> npt.NDArray[np.float64]: ...
    @property
    def clearance(self) -> npt.NDArray[np.float64]: ...
    @property
    def roughness(self) -> npt.NDArray[np.float64]: ...
    @property
    def height(self) -> npt.NDArray[np.float64]: ...
    @property
    def wheel_support(self) -> npt.NDArray[np.float64]: ...

@final
class Distance:
    def __new__(cls) -> Distance: ...

@final
class HeightVariation:
    def __new__(cls, rule: str = "three_point", step: Optional[float] = None) -> HeightVariation: ...
    @property
    def rule(self) -> str: ...

@final
class Slope:
    def __new__(cls, rule: str = "analytic", delta: float = ...) -> Slope: ...

@final
class Combined:
    def __new__(
        cls,
        weights: Optional[_ArrayLike] = None,
        scales: Optional[_ArrayLike] = None,
        traversability: Optional[Traversability] = None,
    ) -> Combined: ...
    def for_terrain(self, terrain: Terrain, limits: Optional[Limits] = None) -> Combined: ...
    @property
    def weights(self) -> Tuple[float, ...]: ...
    @property
    def scales(self) -> Optional[Tuple[float, float, float]]: ...
    @property
    def traversability(self) -> Optional[Traversability]: ...

@final
class Energy:
    def __new__(cls, mass: float = 30.0, gravity: float = 9.81, rolling_resistance: float = 0.1) -> Energy: ...
    @property
    def mass(self) -> float: ...

_Metric = Union[Distance, HeightVariation, Slope, Combined, Energy, Traversability, str]

@final
class Limits:
    def __new__(
        cls,
        max_slope: Optional[float] = None,
        no_go: Sequence[_ArrayLike] = ...,
        robot: Optional[Robot] = None,
    ) -> Limits: ...
    @property
    def max_slope(self) -> Optional[float]: ...
    @property
    def robot(self) -> Optional[Robot]: ...
    @property
    def no_go_count(self) -> int: ...
    def check(self, terrain: Terrain, a: _ArrayLike, b: _ArrayLike) -> Optional[Dict[str, Any]]: ...

@final
class PlanResult:
    @property
    def path(self) -> npt.NDArray[np.float64]: ...
    @property
    def cost(self) -> float: ...
    @property
    def found(self) -> bool: ...
    @property
    def nodes_expanded(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def planner(self) -> str: ...
    @property
    def metric(self) -> str: ...
    @property
    def scales(self) -> Optional[Tuple[float, float, float]]: ...
    def __bool__(self) -> bool: ...

@final
class RrtStarResult:
    @property
    def path(self) -> npt.NDArray[np.float64]: ...
    @property
    def cost(self) -> float: ...
    @property
    def found(self) -> bool: ...
    @property
    def seconds(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def nodes(self) -> int: ...
    @property
    def nodes_expanded(self) -> int: ...
    @property
    def cost_history(self) -> npt.NDArray[np.float64]: ...
    @property
    def informed(self) -> bool: ...
    @property
    def steer_length(self) -> float: ...
    @property
    def gamma(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def metric(self) -> str: ...
    @property
    def scales(self) -> Optional[Tuple[float, float, float]]: ...
    @property
    def planner(self) -> str: ...
    @property
    def tree_vertices(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def tree_parents(self) -> Optional[npt.NDArray[np.int64]]: ...
    def __bool__(self) -> bool: ...

def dijkstra(
    terrain: Terrain,
    start: _ArrayLike,
    goal: _ArrayLike,
    *,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
) -> PlanResult: ...
def astar(
    terrain: Terrain,
    start: _ArrayLike,
    goal: _ArrayLike,
    *,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
) -> PlanResult: ...
def theta_star(
    terrain: Terrain,
    start: _ArrayLike,
    goal: _ArrayLike,
    *,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
) -> PlanResult: ...
def shortcut(
    path: Union[_ArrayLike, PlanResult, RrtStarResult],
    terrain: Terrain,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
) -> PlanResult: ...
def cost_to_come(
    terrain: Terrain,
    start: _ArrayLike,
    *,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
    out: Optional[npt.NDArray[np.float64]] = None,
) -> npt.NDArray[np.float64]:
    """The whole cost-to-come field from `start`: a (ny, nx) array of each node's least cost
    (inf where unreachable). With `out` (a writeable, C-contiguous float64 array of shape
    (ny, nx)) the field is written into it and `out` is returned: the same values bit for bit,
    whatever `out` held, without fresh memory for each call. The GIL is released while the
    search runs: other threads must not use `out` until the call returns."""
    ...
def rrt_star(
    terrain: Terrain,
    start: _ArrayLike,
    goal: _ArrayLike,
    *,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
    iterations: int = 10000,
    time_budget: Optional[float] = None,
    steer_length: Optional[float] = None,
    gamma: Optional[float] = None,
    radius: Optional[float] = None,
    goal_radius: float = 0.5,
    goal_bias: float = 0.05,
    seed: int = 0,
    informed: bool = False,
    keep_tree: bool = False,
    history_every: int = 1,
) -> RrtStarResult: ...
def rrt_star_batch(
    terrain: Terrain,
    start: _ArrayLike,
    goal: _ArrayLike,
    *,
    seeds: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
    metric: Optional[_Metric] = None,
    limits: Optional[Limits] = None,
    iterations: int = 10000,
    time_budget: Optional[float] = None,
    steer_length: Optional[float] = None,
    gamma: Optional[float] = None,
    radius: Optional[float] = None,
    goal_radius: float = 0.5,
    goal_bias: float = 0.05,
    informed: bool = False,
    keep_tree: bool = False,
    history_every: int = 1,
) -> List[RrtStarResult]: ...
def read_las(
    path: Union[str, "os.PathLike[str]"],
    *,
    classes: Optional[Sequence[int]] = None,
    returns: Union[None, str, Sequence[int]] = None,
) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
def write_las(
    path: Union[str, "os.PathLike[str]"],
    points: _ArrayLike,
    *,
    classification: Optional[Sequence[int]] = None,
    return_number: Optional[Sequence[int]] = None,
    number_of_returns: Optional[Sequence[int]] = None,
    scale: Tuple[float, float, float] = ...,
    offset: Optional[Tuple[float, float, float]] = None,
    crs: Optional[str] = None,
    point_format: int = 6,
    compress: Optional[bool] = None,
) -> None: ...
@final
class Quartiles:
    @property
    def min(self) -> float: ...
    @property
    def q1(self) -> float: ...
    @property
    def median(self) -> float: ...
    @property
    def q3(self) -> float: ...
    @property
    def max(self) -> float: ...

@final
class BatchSummary:
    @property
    def runs(self) -> int: ...
    @property
    def found(self) -> int: ...
    @property
    def cost(self) -> Optional[Quartiles]: ...
    @property
    def seconds(self) -> Optional[Quartiles]: ...

@final
class Evaluation:
    @property
    def distance(self) -> float: ...
    @property
    def planar_length(self) -> float: ...
    @property
    def height_variation(self) -> float: ...
    @property
    def inclination_deg(self) -> float: ...
    @property
    def max_slope_deg(self) -> float: ...
    @property
    def energy_j(self) -> float: ...
    @property
    def samples(self) -> int: ...
    @property
    def step(self) -> Optional[float]: ...
    @property
    def costs(self) -> List[Tuple[str, float]]: ...
    def cost(self, index: int) -> float: ...

def summarize(results: Sequence[RrtStarResult]) -> BatchSummary: ...
def evaluate(
    path: _ArrayLike,
    terrain: Terrain,
    *,
    step: Optional[float] = None,
    metrics: Sequence[_Metric] = ...,
    limits: Optional[Limits] = None,
) -> Evaluation: ...

@final
class SimResult:
    @property
    def outcome(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def trajectory(self) -> npt.NDArray[np.float64]: ...
    @property
    def columns(self) -> List[str]: ...
    @property
    def driven_path(self) -> npt.NDArray[np.float64]: ...
    def driven_path_resampled(self, spacing: float) -> npt.NDArray[np.float64]: ...
    @property
    def max_cross_track_error(self) -> float: ...
    @property
    def mean_cross_track_error(self) -> float: ...
    @property
    def rms_cross_track_error(self) -> float: ...
    @property
    def max_tilt(self) -> float: ...
    @property
    def max_roll(self) -> float: ...
    @property
    def max_pitch(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def progress(self) -> float: ...
    @property
    def path_length(self) -> float: ...
    @property
    def final_goal_distance(self) -> float: ...
    @property
    def distance_driven(self) -> float: ...
    @property
    def recoveries(self) -> int: ...
    @property
    def wall_seconds(self) -> float: ...
    @property
    def real_time_factor(self) -> float: ...

def simulate(
    terrain: Terrain,
    path: _ArrayLike,
    *,
    robot: Union[Robot, Dict[str, float], None] = None,
    controller: Optional[Dict[str, float]] = None,
    dt: float = ...,
    max_time: float = 300.0,
    model: str = "physics",
    tip_limit: float = 60.0,
    stuck_time: float = 5.0,
    terrain_subdivision: int = 1,
) -> SimResult: ...
def simulate_batch(
    terrain: Terrain,
    paths: Sequence[_ArrayLike],
    *,
    robot: Union[Robot, Dict[str, float], None] = None,
    controller: Optional[Dict[str, float]] = None,
    dt: float = ...,
    max_time: float = 300.0,
    model: str = "physics",
    tip_limit: float = 60.0,
    stuck_time: float = 5.0,
    terrain_subdivision: int = 1,
    threads: Optional[int] = None,
) -> List[SimResult]: ...
