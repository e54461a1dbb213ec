"""Path smoothing from Python (Planner.plan(smooth=...), Planner.smooth, Result.smoothed): the
same vertices and costs as `dsp plan --smooth` (the C++ smoother's own property tests check the
guarantee against an independent supercover and line integral), the guarantee's visible parts
(ends kept, cost never above the plan's, smoothing a polyline again changes nothing), and the
errors."""

from pathlib import Path
from typing import List, Sequence, Tuple

import numpy as np
import pytest

import dsp
from support import DATA, cli_plans, scenario

DEN = DATA / "movingai" / "2d" / "den201d.map"
SIMPLE = DATA / "movingai" / "3d" / "Simple.3dmap"


def queries_of(path: Path, every: int, limit: int) -> List[Tuple[Tuple[int, ...], Tuple[int, ...]]]:
    suffix = ".3dscen" if path.suffix == ".3dmap" else ".scen"
    return [(s, g) for s, g, _ in scenario(Path(f"{path}{suffix}"), every)][:limit]


@pytest.mark.parametrize(
    "path, every, limit, kind, extra",
    [
        (DEN, 7, 25, "polyline", []),
        (DEN, 11, 15, "curve", []),
        (DEN, 13, 10, "curve", ["--smooth-spacing", "0.3"]),
        (SIMPLE, 9, 12, "polyline", []),
        (SIMPLE, 17, 6, "curve", []),
    ],
)
def test_equals_the_cli(
    path: Path, every: int, limit: int, kind: str, extra: Sequence[str], tmp_path: Path
) -> None:
    queries = queries_of(path, every, limit)
    expected = cli_plans(path, queries, tmp_path, ["--risk-radius", "2", "--smooth", kind, *extra])
    spacing = float(extra[1]) if extra else 0.0
    planner = dsp.Planner(dsp.read_map(path), risk_radius=2)
    checked = 0
    for (start, goal), e in zip(queries, expected):
        r = planner.plan(start, goal, smooth=kind, smooth_spacing=spacing)  # type: ignore[arg-type]
        assert r.status == e["status"]
        if not r.ok:
            assert r.smoothed is None
            continue
        s = r.smoothed
        assert s is not None and s.ok and s.status == "ok" and s.kind == kind
        js = e["smoothed"]
        np.testing.assert_allclose(s.cells_xyz, np.array(js["cells_xyz"]), rtol=0, atol=1e-9)
        np.testing.assert_allclose(s.points, np.array(js["points"]), rtol=0, atol=1e-9)
        assert s.cost == pytest.approx(js["cost"], rel=1e-12)
        assert s.length_m == pytest.approx(js["length_m"], rel=1e-12)
        # The guarantee's visible part: the ends kept, never costlier than the grid path.
        np.testing.assert_array_equal(s.cells_xyz[0], r.cells[0] + 0.5)
        np.testing.assert_array_equal(s.cells_xyz[-1], r.cells[-1] + 0.5)
        assert s.input_cost == pytest.approx(r.cost, rel=1e-9)
        assert s.cost <= r.cost * (1 + 1e-9)
        assert s.length_m <= r.length_m * (1 + 1e-9) or kind == "curve"
        checked += 1
    assert checked >= len(queries) // 2


def test_smoothing_a_polyline_again_changes_nothing() -> None:
    planner = dsp.Planner(dsp.read_map(DEN), risk_radius=2)
    for start, goal in queries_of(DEN, 5, 20):
        r = planner.plan(start, goal)
        if not r.ok:
            continue
        first = planner.smooth(r.cells)
        assert first.ok and first.cost <= r.cost * (1 + 1e-9)
        again = planner.smooth(r.cells[first.path_index])
        assert again.ok
        np.testing.assert_array_equal(again.cells_xyz, first.cells_xyz)
        assert again.cost == pytest.approx(first.cost, rel=1e-12)


def test_no_smoothing_unless_asked_and_none_without_a_path() -> None:
    states = np.zeros((8, 8), dtype=np.uint8)
    states[:, 4] = dsp.OCCUPIED
    planner = dsp.Planner(dsp.Grid(states))
    assert planner.plan((1, 1), (2, 6)).smoothed is None
    r = planner.plan((1, 1), (6, 6), smooth="polyline")
    assert r.status == "no_path" and r.smoothed is None
    r = planner.plan((1, 1), (2, 6), smooth="polyline")
    assert r.smoothed is not None and r.smoothed.ok


def test_a_straight_corridor_is_one_segment() -> None:
    states = np.full((5, 20), dsp.OCCUPIED, dtype=np.uint8)
    states[2, 1:19] = dsp.FREE
    planner = dsp.Planner(dsp.Grid(states, resolution=0.5), risk_radius=0)
    r = planner.plan((1, 2), (18, 2), smooth="polyline")
    assert r.smoothed is not None
    np.testing.assert_array_equal(r.smoothed.cells_xyz, [[1.5, 2.5], [18.5, 2.5]])
    assert r.smoothed.length_m == pytest.approx(17 * 0.5)


def test_a_path_through_an_obstacle_is_refused_with_a_status() -> None:
    states = np.zeros((6, 6), dtype=np.uint8)
    states[2, 2] = dsp.OCCUPIED
    planner = dsp.Planner(dsp.Grid(states))
    s = planner.smooth(np.array([[0, 2], [4, 2]]))  # the segment crosses the occupied cell
    assert s.status == "blocked_segment" and not s.ok and len(s.points) == 0
    assert planner.smooth(np.array([[0, 0], [9, 9]])).status == "cell_out_of_map"
    assert planner.smooth(np.zeros((0, 2), dtype=np.int64)).status == "empty_path"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"smooth": "spline"}, "smooth: expected 'polyline' or 'curve', got 'spline'"),
        ({"smooth": "curve", "smooth_spacing": -1.0}, "smooth_spacing: expected a finite number"),
        ({"smooth": "curve", "smooth_spacing": float("nan")}, "smooth_spacing: expected a finite"),
        ({"smooth": "polyline", "smooth_spacing": 0.5}, "smooth_spacing needs smooth='curve'"),
        ({"smooth_spacing": 0.5}, "smooth_spacing needs smooth='curve'"),
    ],
)
def test_bad_smooth_arguments(kwargs: dict, message: str) -> None:  # type: ignore[type-arg]
    planner = dsp.Planner(dsp.Grid(np.zeros((4, 4), dtype=np.uint8)))
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        planner.plan((0, 0), (3, 3), **kwargs)


def test_bad_smooth_cells() -> None:
    planner = dsp.Planner(dsp.Grid(np.zeros((4, 4), dtype=np.uint8)))
    with pytest.raises(ValueError, match="cells: expected shape"):
        planner.smooth(np.zeros((3,), dtype=np.int64))
    with pytest.raises(ValueError, match="cells: expected integer"):
        planner.smooth(np.zeros((3, 2), dtype=np.float64))
    with pytest.raises(ValueError, match=r"cells: expected shape \(N, 2\) for a 2D map"):
        planner.smooth(np.zeros((3, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="kind: expected 'polyline' or 'curve'"):
        planner.smooth(np.zeros((2, 2), dtype=np.int64), kind="bezier")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="spacing needs kind='curve'"):
        planner.smooth(np.zeros((2, 2), dtype=np.int64), spacing=1.0)
