"""A typed use of the package: checked by mypy --strict (test_typing.py), not run by pytest."""

from typing import List, Tuple

import numpy as np
import numpy.typing as npt

import dsp


def corridor(width: int, height: int) -> npt.NDArray[np.uint8]:
    states = np.zeros((height, width), dtype=np.uint8)
    states[height // 2, 1 : width - 1] = dsp.OCCUPIED
    return states


def plan_lengths(pairs: List[Tuple[Tuple[int, int], Tuple[int, int]]]) -> List[float]:
    grid = dsp.Grid(corridor(64, 32), resolution=0.1, origin=(0.0, 0.0))
    planner = dsp.Planner(grid, free_cost=1.0, unknown_cost=100.0, risk_radius=2)
    lengths: List[float] = []
    for start, goal in pairs:
        result: dsp.Result = planner.plan(start, goal)
        if result.status == "ok":
            cells: npt.NDArray[np.int32] = result.cells
            points: npt.NDArray[np.float64] = result.points
            assert cells.shape[0] == points.shape[0]
            lengths.append(result.length_m)
    planner.update_cells(np.array([[3, 3]], dtype=np.int32), np.array([dsp.OCCUPIED], dtype=np.uint8))
    layer: npt.NDArray[np.float64] = planner.cost_layer()
    assert layer.shape == grid.shape
    world = planner.plan_world((0.15, 0.15), (6.0, 3.0), max_time=1.0)
    if world.ok:
        lengths.append(world.cost)
    ros = dsp.Grid.from_occupancy(np.full((4, 4), -1, dtype=np.int8), free_thresh=0.2)
    assert ros.states.dtype == np.uint8
    return lengths


def read(path: str) -> Tuple[int, ...]:
    return dsp.read_map(path).shape
