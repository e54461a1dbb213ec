# Type stubs of the extension module dsp._dsp (bindings/python/src). Kept in step with the
# bindings: tests/python/test_typing.py runs mypy's stubtest on the built module.
import os
from typing import Final, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

FREE: Final[int]
UNKNOWN: Final[int]
OCCUPIED: Final[int]

_StatusName = Literal[
    "ok",
    "no_path",
    "start_occupied",
    "goal_occupied",
    "start_out_of_map",
    "goal_out_of_map",
    "cell_out_of_map",
    "invalid_parameters",
    "no_map",
    "no_start",
    "no_goal",
    "interrupted",
    "map_mismatch",
    "out_of_memory",
    "start_in_clearance",
    "goal_in_clearance",
]
STATUSES: Final[Tuple[_StatusName, ...]]
__version__: Final[str]

_Cell = Union[Tuple[int, int], Tuple[int, int, int], Sequence[int]]
_WorldPoint = Union[Tuple[float, float], Tuple[float, float, float], Sequence[float]]

class Grid:
    """An occupancy grid sharing a C-contiguous uint8 array (ny, nx) or (nz, ny, nx)."""

    def __init__(
        self,
        states: npt.NDArray[np.uint8],
        resolution: float = 1.0,
        origin: Optional[Sequence[float]] = None,
    ) -> None: ...
    @staticmethod
    def from_occupancy(
        values: npt.NDArray[np.integer[npt.NBitBase]],
        free_thresh: float = 0.196,
        occupied_thresh: float = 0.65,
        resolution: float = 1.0,
        origin: Optional[Sequence[float]] = None,
    ) -> Grid: ...
    @property
    def states(self) -> npt.NDArray[np.uint8]: ...
    @property
    def shape(self) -> Tuple[int, ...]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> Tuple[float, ...]: ...
    @property
    def is_3d(self) -> bool: ...

def read_map(path: Union[str, os.PathLike[str]], max_grid_bytes: int = ...) -> Grid: ...

_SmoothStatusName = Literal[
    "ok",
    "no_map",
    "invalid_options",
    "invalid_costs",
    "grid_too_large",
    "empty_path",
    "cell_out_of_map",
    "occupied_cell",
    "repeated_cell",
    "blocked_segment",
]

class Smoothed:
    """A smoothed path: Planner.smooth(), or Result.smoothed after plan(smooth=...)."""

    @property
    def status(self) -> _SmoothStatusName: ...
    @property
    def ok(self) -> bool: ...
    @property
    def kind(self) -> Literal["polyline", "curve"]: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    @property
    def cells_xyz(self) -> npt.NDArray[np.float64]: ...
    @property
    def path_index(self) -> npt.NDArray[np.int64]: ...
    @property
    def cost(self) -> float: ...
    @property
    def length_cells(self) -> float: ...
    @property
    def length_m(self) -> float: ...
    @property
    def input_cost(self) -> float: ...
    @property
    def improved(self) -> bool: ...
    @property
    def curve_fallbacks(self) -> int: ...

class Result:
    """The outcome of Planner.plan()."""

    @property
    def status(self) -> _StatusName: ...
    @property
    def ok(self) -> bool: ...
    @property
    def cost(self) -> float: ...
    @property
    def length_cells(self) -> float: ...
    @property
    def length_m(self) -> float: ...
    @property
    def cells(self) -> npt.NDArray[np.int32]: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    @property
    def expansions(self) -> int: ...
    @property
    def safety_restarts(self) -> int: ...
    @property
    def message(self) -> str: ...
    @property
    def fresh_wins(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def smoothed(self) -> Optional[Smoothed]: ...

class Planner:
    """The D*+ planner on a copy of a Grid; every call releases the GIL."""

    def __init__(
        self,
        grid: Grid,
        free_cost: float = 1.0,
        unknown_cost: float = 10000.0,
        risk_radius: int = 2,
        risk_formula: Literal["released", "paper"] = "released",
        crossing_bound: bool = False,
        robot_radius: float = 0.0,
                region_bound: bool = False,
    ) -> None: ...
    def plan(
        self,
        start: Optional[_Cell] = None,
        goal: Optional[_Cell] = None,
        max_time: Optional[float] = None,
        smooth: Optional[Literal["polyline", "curve"]] = None,
        smooth_spacing: float = 0.0,
    ) -> Result: ...
    def plan_world(
        self,
        start_m: _WorldPoint,
        goal_m: _WorldPoint,
        max_time: Optional[float] = None,
        smooth: Optional[Literal["polyline", "curve"]] = None,
        smooth_spacing: float = 0.0,
    ) -> Result: ...
    def smooth(
        self,
        cells: npt.ArrayLike,
        kind: Literal["polyline", "curve"] = "polyline",
        spacing: float = 0.0,
    ) -> Smoothed: ...
    def set_start(self, cell: _Cell) -> None: ...
    def set_goal(self, cell: _Cell) -> None: ...
    def update_cells(
        self,
        cells: npt.ArrayLike,
        states: npt.ArrayLike,
    ) -> None: ...
    def update_map(self, grid: Grid) -> None: ...
    def cost_layer(self) -> npt.NDArray[np.float64]: ...
    def memory_bytes(self) -> int: ...
    @property
    def start(self) -> Optional[Tuple[int, ...]]: ...
    @property
    def goal(self) -> Optional[Tuple[int, ...]]: ...
    @property
    def shape(self) -> Tuple[int, ...]: ...
