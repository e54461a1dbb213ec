"""Costs from Python equal the C++ planner's: the published optima of the shipped Moving AI
scenarios, and `dsp plan` on the same queries (Moving AI maps with risk, OctoMaps, ROS maps)."""

import json
import subprocess
from pathlib import Path
from typing import List, Tuple

import numpy as np
import pytest

import dsp
from support import (
    DATA,
    cli_plans,
    movingai_states,
    need_binary,
    random_free_pairs,
    same_cost,
    scenario,
)

# (map, every k-th problem of its scenario file)
MAPS_2D = [
    ("arena.map", 2),
    ("den201d.map", 2),
    ("lak303d.map", 10),
    ("Berlin_0_256.map", 10),
    ("maze512-1-0.map", 100),
    ("random512-10-0.map", 10),
]
MAPS_3D = [("Simple.3dmap", 200), ("Complex.3dmap", 400)]


def published_optimum_matches(length: float, optimum: float) -> bool:
    # The CLI's test of a scenario's optimum (plan_command.cpp): lengths agree to 1e-3.
    return abs(length - optimum) <= 1e-3 * max(1.0, abs(optimum))


@pytest.mark.parametrize("name, every", MAPS_2D + MAPS_3D)
def test_published_optima(name: str, every: int) -> None:
    three_d = name.endswith(".3dmap")
    path = DATA / "movingai" / ("3d" if three_d else "2d") / name
    problems = scenario(Path(f"{path}.{'3dscen' if three_d else 'scen'}"), every)
    planner = dsp.Planner(dsp.read_map(path), risk_radius=0)
    for start, goal, optimum in problems:
        r = planner.plan(start, goal)
        assert r.status == "ok", (start, goal)
        assert published_optimum_matches(r.length_cells, optimum), (start, goal, r, optimum)
        # Without risk and unknown cells a path's cost is its length.
        assert abs(r.cost - r.length_cells) <= 1e-9 * r.cost
        assert tuple(r.cells[0]) == tuple(start) and tuple(r.cells[-1]) == tuple(goal)


def check_against_cli(
    map_path: Path,
    grid: dsp.Grid,
    queries: List[Tuple[Tuple[int, ...], Tuple[int, ...]]],
    tmp_path: Path,
    risk_radius: int = 2,
) -> None:
    expected = cli_plans(map_path, queries, tmp_path, ["--risk-radius", str(risk_radius)])
    planner = dsp.Planner(grid, risk_radius=risk_radius)
    assert len(expected) == len(queries)
    for (start, goal), e in zip(queries, expected):
        r = planner.plan(start, goal)
        assert r.status == e["status"], (start, goal)
        if r.ok:
            assert same_cost(r.cost, e["cost"]), (start, goal, r.cost, e["cost"])
            assert same_cost(r.length_m, e["length_m"])
            np.testing.assert_array_equal(r.cells, np.array(e["cells"], dtype=np.int32))
            np.testing.assert_allclose(r.points, np.array(e["points"]), rtol=0, atol=1e-9)


@pytest.mark.parametrize("name, every", [("den201d.map", 3), ("random512-10-0.map", 40)])
def test_movingai_with_risk_equals_the_cli(name: str, every: int, tmp_path: Path) -> None:
    path = DATA / "movingai" / "2d" / name
    queries = [(s, g) for s, g, _ in scenario(Path(f"{path}.scen"), every)]
    check_against_cli(path, dsp.read_map(path), queries, tmp_path)


@pytest.mark.parametrize("name, count", [("geb079.bt", 6), ("freiburg1_360.bt", 2)])
def test_octomaps_equal_the_cli(name: str, count: int, tmp_path: Path) -> None:
    path = DATA / "octomap" / name
    grid = dsp.read_map(path)
    check_against_cli(path, grid, random_free_pairs(grid.states, count, seed=13), tmp_path)


def test_ros_map_world_queries_equal_the_cli(tmp_path: Path) -> None:
    path = DATA / "rosmap" / "turtlebot3_world.yaml"
    grid = dsp.read_map(path)
    queries = random_free_pairs(grid.states, 5, seed=3)
    check_against_cli(path, grid, queries, tmp_path)
    # plan_world from the cell centres gives the same plans as plan on the cells.
    planner = dsp.Planner(grid)
    res, (ox, oy) = grid.resolution, grid.origin
    for s, g in queries:
        by_cell = planner.plan(s, g)
        world = planner.plan_world(
            (ox + (s[0] + 0.5) * res, oy + (s[1] + 0.5) * res),
            (ox + (g[0] + 0.5) * res, oy + (g[1] + 0.5) * res),
        )
        assert world.status == by_cell.status and world.cost == by_cell.cost
        np.testing.assert_array_equal(world.cells, by_cell.cells)


@pytest.mark.parametrize("name", ["den201d.map", "maze512-1-0.map"])
def test_numpy_grid_equals_the_file(name: str) -> None:
    # The same map as a numpy array read here and as dsp.read_map's grid: the same plans.
    path = DATA / "movingai" / "2d" / name
    from_file = dsp.Planner(dsp.read_map(path))
    from_numpy = dsp.Planner(dsp.Grid(movingai_states(path)))
    for start, goal, _ in scenario(Path(f"{path}.scen"), 50):
        a, b = from_file.plan(start, goal), from_numpy.plan(start, goal)
        assert a.status == b.status == "ok"
        assert a.cost == b.cost
        np.testing.assert_array_equal(a.cells, b.cells)
        np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(from_file.cost_layer(), from_numpy.cost_layer())


def test_3d_numpy_grid_equals_the_file() -> None:
    path = DATA / "movingai" / "3d" / "Simple.3dmap"
    grid = dsp.read_map(path)
    copy = dsp.Grid(grid.states.copy())
    queries = [(s, g) for s, g, _ in scenario(Path(f"{path}.3dscen"), 500)]
    a, b = dsp.Planner(grid), dsp.Planner(copy)
    for s, g in queries:
        ra, rb = a.plan(s, g), b.plan(s, g)
        assert ra.status == rb.status and ra.cost == rb.cost
        assert ra.cells.shape[1] == 3 and ra.points.shape[1] == 3
        np.testing.assert_array_equal(ra.cells, rb.cells)


def test_world_points_past_the_edge_grow_the_map_as_the_cli_does() -> None:
    # An unbounded map: a goal past the map's edge is unknown space, not an error, in the Python
    # package as in `dsp plan --goal-world`; both plan on the same grown map.
    path = DATA / "rosmap" / "depot.yaml"
    planner = dsp.Planner(dsp.read_map(path))
    assert planner.shape == (307, 604)
    result = planner.plan_world((1.0, 1.0), (-5.0, -3.0))
    assert planner.shape == (371, 716)  # grown by whole 16-cell blocks to hold the goal
    cli = subprocess.run(
        [need_binary(), "plan", "--map", str(path), "--start-world", "1,1", "--goal-world", "-5,-3",
         "--output", "json"],
        capture_output=True, text=True, check=True,
    )
    assert "lies outside the map: it is grown with unknown cells" in cli.stderr
    line = json.loads(cli.stdout)
    assert result.status == line["status"] == "ok"
    assert result.cost == pytest.approx(line["cost"], rel=1e-12)
    np.testing.assert_array_equal(result.cells, np.array(line["cells"]))
