"""Bad arguments raise the documented exception with the CLI's one-line message; expected
outcomes are statuses."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import dsp
from support import DATA, cli_error

ARENA = DATA / "movingai" / "2d" / "arena.map"


@pytest.fixture(scope="module")
def planner() -> dsp.Planner:
    return dsp.Planner(dsp.read_map(ARENA))


def one_line(e: pytest.ExceptionInfo[BaseException]) -> str:
    text = str(e.value)
    assert text and "\n" not in text
    return text


# ---- Grid --------------------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.int8, np.uint16, np.int64, np.float32, np.float64, bool])
def test_wrong_dtype(dtype: Any) -> None:
    with pytest.raises(ValueError, match="expected dtype uint8") as e:
        dsp.Grid(np.zeros((4, 4), dtype=dtype))
    one_line(e)


@pytest.mark.parametrize("shape", [(5,), (2, 3, 4, 5), (0, 4), (4, 0), ()])
def test_wrong_shape(shape: Any) -> None:
    with pytest.raises(ValueError, match="states: ") as e:
        dsp.Grid(np.zeros(shape, dtype=np.uint8))
    one_line(e)


def test_not_an_array() -> None:
    with pytest.raises(TypeError, match="expected a numpy array, got list"):
        dsp.Grid([[0, 0], [0, 0]])  # type: ignore[arg-type]


def test_non_contiguous() -> None:
    a = np.zeros((8, 8), dtype=np.uint8)
    for view in (a[:, ::2], a.T[:, :5], np.asfortranarray(np.zeros((4, 6), dtype=np.uint8))):
        with pytest.raises(ValueError, match="not C-contiguous") as e:
            dsp.Grid(view)
        one_line(e)


def test_cell_values_outside_the_states() -> None:
    a = np.zeros((4, 6), dtype=np.uint8)
    a[2, 5] = 7
    with pytest.raises(ValueError, match=r"states: cell \(5,2\) holds 7"):
        dsp.Grid(a)
    # A grid shares its array: a bad value written later is caught when a planner copies it.
    a[2, 5] = 0
    grid = dsp.Grid(a)
    a[1, 1] = 3
    with pytest.raises(ValueError, match=r"grid: cell \(1,1\) holds 3"):
        dsp.Planner(grid)


@pytest.mark.parametrize("resolution", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_resolution(resolution: float) -> None:
    with pytest.raises(ValueError, match="resolution: expected a finite number of metres > 0"):
        dsp.Grid(np.zeros((2, 2), dtype=np.uint8), resolution=resolution)


def test_bad_origin() -> None:
    s2, s3 = np.zeros((2, 2), dtype=np.uint8), np.zeros((2, 2, 2), dtype=np.uint8)
    with pytest.raises(ValueError, match="the grid is 2D"):
        dsp.Grid(s2, origin=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="the grid is 3D"):
        dsp.Grid(s3, origin=(0.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        dsp.Grid(s2, origin=(float("nan"), 0.0))


def test_from_occupancy_errors() -> None:
    with pytest.raises(ValueError, match=r"values: cell \(1,0\) holds 101"):
        dsp.Grid.from_occupancy(np.array([[0, 101]], dtype=np.int16))
    with pytest.raises(ValueError, match="expected integer occupancy"):
        dsp.Grid.from_occupancy(np.zeros((2, 2), dtype=np.float32))  # type: ignore[arg-type]
    for free, occ in ((0.7, 0.6), (float("nan"), 0.65), (-0.1, 0.5), (0.2, 1.5)):
        with pytest.raises(ValueError, match="need 0 <= free_thresh <= occupied_thresh <= 1"):
            dsp.Grid.from_occupancy(np.zeros((2, 2), dtype=np.int8), free, occ)


# ---- read_map: the CLI's messages --------------------------------------------------------------


def test_unreadable_map_is_an_os_error(tmp_path: Path) -> None:
    (tmp_path / "dir.map").mkdir()
    for path in (tmp_path / "missing.map", tmp_path / "dir.map"):
        with pytest.raises(OSError) as e:
            dsp.read_map(path)
        assert one_line(e) == cli_error(["info", "--map", str(path)])


def test_bad_map_content_is_a_value_error(tmp_path: Path) -> None:
    cases = {
        "short_row.map": "type octile\nheight 2\nwidth 3\nmap\n...\n..\n",
        "bad_char.map": "type octile\nheight 1\nwidth 3\nmap\n.x.\n",
        "no_header.map": "map\n...\n",
        "outside.3dmap": "voxel 2 2 2\n0 0 5\n",
        "junk.bt": "not an octomap\n",
        "bad.yaml": "image: nothing.pgm\nresolution: -1\n",
        "wrong.ext": "",
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(ValueError) as e:
            dsp.read_map(path)
        assert one_line(e) == cli_error(["info", "--map", str(path)]), name


def test_oversized_map_is_refused_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "huge.map"
    path.write_text("type octile\nheight 100000\nwidth 100000\nmap\n")
    with pytest.raises(ValueError, match="more than the limit"):
        dsp.read_map(path)


# ---- Planner parameters ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({"free_cost": float("nan")}, ["--free-cost", "nan"]),
        ({"unknown_cost": float("nan")}, ["--unknown-cost", "nan"]),
        ({"free_cost": float("inf")}, ["--free-cost", "inf"]),
        ({"free_cost": 0.0}, ["--free-cost", "0"]),
        ({"free_cost": 5.0, "unknown_cost": 2.0}, ["--free-cost", "5", "--unknown-cost", "2"]),
        ({"risk_radius": -1}, ["--risk-radius", "-1"]),
        ({"risk_radius": 65}, ["--risk-radius", "65"]),
    ],
)
def test_invalid_cost_parameters(kwargs: Any, flags: Any) -> None:
    grid = dsp.read_map(ARENA)
    with pytest.raises(ValueError) as e:
        dsp.Planner(grid, **kwargs)
    # The CLI's message, with the keyword arguments' names for its flags.
    cli = cli_error(["plan", "--map", str(ARENA), "--start", "1,1", "--goal", "2,2", *flags])
    for flag, kw in (("--free-cost", "free_cost"), ("--unknown-cost", "unknown_cost"),
                     ("--risk-radius", "risk_radius")):
        cli = cli.replace(flag, kw)
    assert one_line(e) == cli


def test_bad_risk_formula() -> None:
    with pytest.raises(ValueError) as e:
        dsp.Planner(dsp.read_map(ARENA), risk_formula="exact")  # type: ignore[arg-type]
    cli = cli_error(["plan", "--map", str(ARENA), "--start", "1,1", "--goal", "2,2",
                     "--risk-formula", "exact"])
    assert one_line(e) == cli.replace("--risk-formula", "risk_formula")


def test_risk_radius_must_be_an_integer() -> None:
    with pytest.raises(TypeError):
        dsp.Planner(dsp.read_map(ARENA), risk_radius=float("nan"))  # type: ignore[arg-type]


# ---- cells and points --------------------------------------------------------------------------


def test_cells_outside_the_map(planner: dsp.Planner) -> None:
    for start, goal, name, cell in [
        ((3, 3), (49, 3), "goal", "49,3"),
        ((-1, 3), (5, 5), "start", "-1,3"),
        ((3, 3), (3, 2**40), "goal", None),
    ]:
        with pytest.raises(ValueError) as e:
            planner.plan(start, goal)
        msg = one_line(e)
        if cell is not None:
            other = "3,3" if name == "goal" else "5,5"
            args = ([f"--start={cell}", f"--goal={other}"] if name == "start"
                    else [f"--start={other}", f"--goal={cell}"])
            assert msg == cli_error(["plan", "--map", str(ARENA), *args]).replace("--", "")
        else:
            assert "is outside the map, which has 49 x 49 cells" in msg
    with pytest.raises(ValueError, match="start: cell"):
        planner.set_start((100, 100))
    with pytest.raises(ValueError, match="goal: cell"):
        planner.set_goal((0, -5))
    with pytest.raises(ValueError, match="the map is 2D"):
        planner.plan((3, 3, 0), (5, 5, 0))
    with pytest.raises(ValueError, match="must be integers"):
        planner.plan((3.5, 3), (5, 5))  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        planner.plan("3,3", (5, 5))


def test_world_points_too_far_outside_the_map(planner: dsp.Planner) -> None:
    with pytest.raises(ValueError) as e:
        planner.plan_world((1.5, 1.5), (1e9, 2.0))
    cli = cli_error(["plan", "--map", str(ARENA), "--start-world", "1.5,1.5", "--goal-world", "1e+09, 2"])
    assert one_line(e) == cli.replace("--goal-world", "goal_m")
    with pytest.raises(ValueError, match="not a finite number"):
        planner.plan_world((float("nan"), 1.0), (2.0, 2.0))


def test_update_cells_errors(planner: dsp.Planner) -> None:
    ok_cells = np.array([[3, 4]], dtype=np.int32)
    ok_states = np.array([dsp.OCCUPIED], dtype=np.uint8)
    with pytest.raises(ValueError, match=r"cells\[1\]: cell \(49,0\) is outside the map"):
        planner.update_cells(np.array([[3, 3], [49, 0]]), np.array([2, 2], dtype=np.uint8))
    with pytest.raises(ValueError, match="expected integer cell indices"):
        planner.update_cells(ok_cells.astype(np.float64), ok_states)
    with pytest.raises(ValueError, match="expected shape"):
        planner.update_cells(np.array([1, 2, 3]), ok_states)
    with pytest.raises(ValueError, match="the map is 2D"):
        planner.update_cells(np.array([[1, 2, 0]]), ok_states)
    with pytest.raises(ValueError, match="to match cells"):
        planner.update_cells(ok_cells, np.array([1, 2], dtype=np.uint8))
    with pytest.raises(ValueError, match=r"states\[0\] is 3"):
        planner.update_cells(ok_cells, np.array([3], dtype=np.uint8))
    with pytest.raises(ValueError, match="expected integer states"):
        planner.update_cells(ok_cells, np.array([1.0]))
    # Nothing of a refused batch was applied: (3, 3) is still free.
    r = planner.plan((3, 3), (45, 40))
    assert r.ok and tuple(r.cells[0]) == (3, 3)


def test_update_map_mismatch(planner: dsp.Planner) -> None:
    states = dsp.read_map(ARENA).states
    with pytest.raises(ValueError, match="update_map: the new grid must have the planner's resolution"):
        planner.update_map(dsp.Grid(states, resolution=0.5))
    with pytest.raises(ValueError, match="update_map: "):
        planner.update_map(dsp.Grid(states, origin=(0.25, 0.0)))


def test_bad_max_time(planner: dsp.Planner) -> None:
    for t in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="max_time"):
            planner.plan((3, 3), (45, 40), max_time=t)


# ---- expected outcomes are statuses ------------------------------------------------------------


def test_statuses() -> None:
    states = np.zeros((10, 10), dtype=np.uint8)
    states[:, 5] = dsp.OCCUPIED
    states[0, 0] = dsp.OCCUPIED
    p = dsp.Planner(dsp.Grid(states))
    r = p.plan((1, 1), (8, 8))
    assert (r.status, r.ok, r.cost, r.cells.shape, r.points.shape) == (
        "no_path", False, float("inf"), (0, 2), (0, 2))
    assert p.plan((0, 0), (3, 3)).status == "start_occupied"
    assert p.plan((1, 1), (0, 0)).status == "goal_occupied"
    q = dsp.Planner(dsp.Grid(states))
    assert q.plan().status == "no_goal"
    q.set_goal((2, 2))
    assert q.plan().status == "no_start"
    q.set_start((1, 1))
    assert q.plan().ok
    assert set(dsp.STATUSES) >= {"ok", "no_path", "start_occupied", "goal_occupied", "interrupted"}


def test_out_of_memory_is_an_exception_not_a_crash() -> None:
    # In a child process with an address-space limit: building a planner and growing one fail
    # with MemoryError; the planner emptied by the failed update says so instead of crashing.
    import subprocess
    import sys

    p = subprocess.run([sys.executable, str(Path(__file__).with_name("out_of_memory_child.py"))],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines() == [
        "MemoryError: not enough memory to plan on 36000000 cells (about 74.1 MB)",
        "MemoryError: update_map: not enough memory (the planner was emptied)",
        "RuntimeError: the planner holds no map: an earlier update ran out of memory",
    ]


@pytest.mark.parametrize("radius", [-0.1, float("nan"), float("inf"), 6.5])
def test_bad_robot_radius_is_a_value_error(radius: float) -> None:
    grid = dsp.Grid(np.zeros((5, 5), dtype=np.uint8), resolution=0.1)  # 6.5 m: 65 cells > 64
    with pytest.raises(ValueError, match="robot_radius"):
        dsp.Planner(grid, robot_radius=radius)
