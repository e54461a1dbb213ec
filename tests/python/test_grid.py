"""dsp.Grid, Grid.from_occupancy and dsp.read_map."""

import re
from pathlib import Path

import numpy as np
import pytest

import dsp
from support import DATA, movingai_states


def test_cell_states_are_the_core_values() -> None:
    assert (dsp.FREE, dsp.UNKNOWN, dsp.OCCUPIED) == (0, 1, 2)


def test_grid_shares_the_array() -> None:
    states = np.zeros((3, 5), dtype=np.uint8)
    grid = dsp.Grid(states, resolution=0.5, origin=(1.0, -2.0))
    assert grid.shape == (3, 5)
    assert grid.resolution == 0.5
    assert grid.origin == (1.0, -2.0)
    assert not grid.is_3d
    assert np.shares_memory(grid.states, states)
    states[2, 4] = dsp.OCCUPIED  # cell (4, 2)
    assert grid.states[2, 4] == dsp.OCCUPIED


def test_3d_grid() -> None:
    states = np.zeros((4, 3, 5), dtype=np.uint8)
    grid = dsp.Grid(states, origin=(0.0, 0.0, 1.5))
    assert grid.shape == (4, 3, 5)
    assert grid.origin == (0.0, 0.0, 1.5)
    assert grid.is_3d


def test_planner_keeps_its_own_copy() -> None:
    states = np.zeros((10, 10), dtype=np.uint8)
    planner = dsp.Planner(dsp.Grid(states), risk_radius=0)
    states[:, 5] = dsp.OCCUPIED  # a wall, after the planner copied the grid
    assert planner.plan((0, 0), (9, 0)).ok
    assert not dsp.Planner(dsp.Grid(states), risk_radius=0).plan((0, 0), (9, 0)).ok


@pytest.mark.parametrize("name", ["arena.map", "den201d.map", "maze512-1-0.map"])
def test_read_map_matches_an_independent_reader(name: str) -> None:
    path = DATA / "movingai" / "2d" / name
    grid = dsp.read_map(path)
    expected = movingai_states(path)
    assert grid.states.dtype == np.uint8
    assert grid.states.flags.c_contiguous
    np.testing.assert_array_equal(grid.states, expected)
    assert grid.resolution == 1.0 and grid.origin == (0.0, 0.0)


def test_read_map_every_format() -> None:
    shapes = {
        "movingai/3d/Simple.3dmap": (105, 132, 105),
        "rosmap/turtlebot3_world.yaml": None,
        "octomap/geb079.bt": (39, 187, 487),
    }
    for rel, shape in shapes.items():
        grid = dsp.read_map(str(DATA / rel))
        if shape is not None:
            assert grid.shape == shape
        assert grid.states.max() <= dsp.OCCUPIED
    # .3dmap: listed voxels occupied, the rest free (checked against the file's own lines).
    path = DATA / "movingai" / "3d" / "Simple.3dmap"
    grid = dsp.read_map(path)
    voxels = np.loadtxt(path, skiprows=1, dtype=np.int64).reshape(-1, 3)
    expected = np.zeros(grid.shape, dtype=np.uint8)
    expected[voxels[:, 2], voxels[:, 1], voxels[:, 0]] = dsp.OCCUPIED
    np.testing.assert_array_equal(grid.states, expected)


def test_read_map_grid_outlives_nothing() -> None:
    # The array of a read map owns the reader's grid: it stays valid after the Grid is gone.
    states = dsp.read_map(DATA / "movingai" / "2d" / "arena.map").states
    expected = movingai_states(DATA / "movingai" / "2d" / "arena.map")
    np.testing.assert_array_equal(states, expected)


def test_from_occupancy_is_the_trinary_rule() -> None:
    rng = np.random.default_rng(7)
    values = rng.integers(-1, 101, size=(40, 30)).astype(np.int8)
    grid = dsp.Grid.from_occupancy(values, free_thresh=0.25, occupied_thresh=0.65, resolution=0.05)
    p = values.astype(np.float64) / 100.0
    expected = np.where(
        values < 0,
        dsp.UNKNOWN,
        np.where(p > 0.65, dsp.OCCUPIED, np.where(p < 0.25, dsp.FREE, dsp.UNKNOWN)),
    )
    np.testing.assert_array_equal(grid.states, expected)
    assert grid.resolution == 0.05
    # Any integer dtype and layout: a transposed int64 view gives the transposed grid.
    t = dsp.Grid.from_occupancy(values.T.astype(np.int64), free_thresh=0.25, occupied_thresh=0.65)
    np.testing.assert_array_equal(t.states, expected.T)


def test_from_occupancy_matches_the_ros_reader() -> None:
    # depot.yaml (trinary, free 0.25, occupied 0.65): its image as map_server's occupancy values
    # (0 free, 100 occupied, -1 unknown, row 0 at the bottom) gives the reader's grid.
    ros = dsp.read_map(DATA / "rosmap" / "depot.yaml")
    occupancy = np.select(
        [ros.states == dsp.FREE, ros.states == dsp.OCCUPIED], [0, 100], default=-1
    ).astype(np.int8)
    grid = dsp.Grid.from_occupancy(occupancy, free_thresh=0.25, occupied_thresh=0.65)
    np.testing.assert_array_equal(grid.states, ros.states)
    # and the reader's grid is the image read here: p = (255 - pixel) / 255, bottom row first.
    pgm = (DATA / "rosmap" / "depot.pgm").read_bytes()
    header = re.match(rb"P5\s+(\d+)\s+(\d+)\s+(\d+)\s", pgm)
    assert header is not None and header.group(3) == b"255"
    width, height = int(header.group(1)), int(header.group(2))
    data = pgm[header.end() : header.end() + width * height]
    pixels = np.frombuffer(data, dtype=np.uint8).reshape(height, width)
    p = (255.0 - pixels[::-1]) / 255.0
    expected = np.where(p > 0.65, dsp.OCCUPIED, np.where(p < 0.25, dsp.FREE, dsp.UNKNOWN))
    np.testing.assert_array_equal(ros.states, expected)


def test_read_map_accepts_path_objects(tmp_path: Path) -> None:
    path = tmp_path / "tiny.map"
    path.write_text("type octile\nheight 2\nwidth 3\nmap\n..@\n?..\n")
    grid = dsp.read_map(path)
    np.testing.assert_array_equal(grid.states, [[0, 0, 2], [1, 0, 0]])


def _room_with_door(door: int) -> dsp.Grid:
    """A wall across a 21 x 21 room at x = 10 with a door of `door` cells from y = 10."""
    states = np.zeros((21, 21), dtype=np.uint8)
    states[:10, 10] = dsp.OCCUPIED
    states[10 + door :, 10] = dsp.OCCUPIED
    return dsp.Grid(states, resolution=0.1)


def test_robot_radius_finds_the_door_or_reports_no_path() -> None:
    grid = _room_with_door(5)  # free centres 0.1 .. 0.5 m from the jambs'
    small = dsp.Planner(grid, risk_radius=0, robot_radius=0.2).plan((2, 12), (18, 12))
    assert small.ok
    # The path crosses the wall's column in the door's middle cell, 0.3 m from both jambs.
    assert [tuple(c) for c in small.cells if c[0] == 10] == [(10, 12)]
    large = dsp.Planner(grid, risk_radius=0, robot_radius=0.3).plan((2, 12), (18, 12))
    assert large.status == "no_path"


def test_an_end_within_the_robot_radius_has_its_own_status_and_message() -> None:
    planner = dsp.Planner(_room_with_door(5), robot_radius=0.25)
    r = planner.plan((8, 3), (2, 3))
    assert r.status == "start_in_clearance"
    assert not r.ok and r.cells.shape[0] == 0
    assert "start" in r.message and "0.2 m" in r.message and "0.25 m" in r.message
    g = planner.plan((2, 3), (8, 3))
    assert g.status == "goal_in_clearance" and "goal" in g.message
    assert planner.plan((10, 3), (2, 3)).status == "start_occupied"
    assert planner.plan((2, 3), (2, 5)).message == ""
    assert "start_in_clearance" in dsp.STATUSES and "goal_in_clearance" in dsp.STATUSES
