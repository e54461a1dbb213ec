"""Map updates from Python against fresh planners, and cost_layer() against a brute force of the
cost model (README, "The cost model")."""

import itertools
from pathlib import Path

import numpy as np
import pytest

import dsp
from support import DATA, scenario


def fresh_cost(states: np.ndarray, start: tuple, goal: tuple, **kw: object) -> dsp.Result:
    return dsp.Planner(dsp.Grid(states.copy()), **kw).plan(start, goal)  # type: ignore[arg-type]


def close(a: float, b: float) -> bool:
    if a == b:
        return True
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_update_cells_equals_a_fresh_planner(seed: int) -> None:
    path = DATA / "movingai" / "2d" / "random512-10-0.map"
    truth = dsp.read_map(path).states.copy()
    start, goal, _ = max(scenario(Path(f"{path}.scen"), 1), key=lambda p: p[2])
    planner = dsp.Planner(dsp.Grid(truth.copy()))
    rng = np.random.default_rng(seed)
    r = planner.plan(start, goal)
    assert r.ok
    for batch in range(8):
        # clumps of cells across the current path, to random states; the robot moves on.
        cells = set()
        for _ in range(4):
            cx, cy = r.cells[rng.integers(len(r.cells))]
            for _ in range(8):
                cells.add((int(np.clip(cx + rng.integers(-3, 4), 0, 511)),
                           int(np.clip(cy + rng.integers(-3, 4), 0, 511))))
        cells.discard(tuple(goal))
        xy = np.array(sorted(cells), dtype=np.int64)
        states = rng.choice([dsp.FREE, dsp.UNKNOWN, dsp.OCCUPIED], size=len(xy)).astype(np.uint8)
        start = tuple(int(v) for v in r.cells[min(len(r.cells) - 1, 5)])
        keep = ~np.all(xy == np.array(start), axis=1)
        xy, states = xy[keep], states[keep]
        truth[xy[:, 1], xy[:, 0]] = states
        planner.set_start(start)
        planner.update_cells(xy, states)
        r = planner.plan()
        f = fresh_cost(truth, start, goal)
        assert r.status == f.status, batch
        if not r.ok:
            # blocked in: free the clump and go on
            truth[xy[:, 1], xy[:, 0]] = dsp.FREE
            planner.update_cells(xy, np.zeros(len(xy), dtype=np.uint8))
            r = planner.plan()
            assert r.ok
            continue
        assert close(r.cost, f.cost), (batch, r.cost, f.cost)
        np.testing.assert_array_equal(planner.cost_layer(), dsp.Planner(dsp.Grid(truth.copy())).cost_layer())


def test_update_cells_3d_and_layouts() -> None:
    path = DATA / "movingai" / "3d" / "Simple.3dmap"
    truth = dsp.read_map(path).states.copy()
    start, goal, _ = scenario(Path(f"{path}.3dscen"), 1)[1000]
    planner = dsp.Planner(dsp.Grid(truth.copy()))
    r = planner.plan(start, goal)
    assert r.ok
    mid = r.cells[len(r.cells) // 2]
    block = np.array([mid + d for d in itertools.product((-1, 0, 1), repeat=3)])
    cells = np.asfortranarray(block.astype(np.int32))  # any integer dtype and layout
    states = np.full(len(block), dsp.OCCUPIED, dtype=np.int64)
    planner.update_cells(cells, states)
    truth[block[:, 2], block[:, 1], block[:, 0]] = dsp.OCCUPIED
    r = planner.plan()
    f = fresh_cost(truth, start, goal)
    assert r.status == f.status == "ok" and close(r.cost, f.cost)


def test_update_map_grows_the_map() -> None:
    path = DATA / "movingai" / "2d" / "den201d.map"
    full = dsp.read_map(path).states.copy()
    # A cropped map with its origin where the crop starts, then the whole map.
    x0, y0 = 5, 3
    inside = [p for p in scenario(Path(f"{path}.scen"), 1) if min(p[0][0], p[1][0]) >= x0 and min(p[0][1], p[1][1]) >= y0]
    start, goal, _ = max(inside, key=lambda p: p[2])
    crop = np.ascontiguousarray(full[y0:, x0:])
    planner = dsp.Planner(dsp.Grid(crop, origin=(float(x0), float(y0))))
    s, g = (start[0] - x0, start[1] - y0), (goal[0] - x0, goal[1] - y0)
    first = planner.plan(s, g)
    planner.update_map(dsp.Grid(full))
    assert planner.shape == full.shape
    assert planner.start == tuple(start) and planner.goal == tuple(goal)
    r = planner.plan()
    f = fresh_cost(full, start, goal)
    assert first.ok and r.ok and close(r.cost, f.cost)
    np.testing.assert_array_equal(planner.cost_layer(), dsp.Planner(dsp.Grid(full)).cost_layer())


def brute_force_costs(states: np.ndarray, c_f: float, c_u: float, r: int, formula: str) -> np.ndarray:
    """C(v) from the README's contract, by looping over the (2r+1)^d window of offsets."""
    occupied = states == dsp.OCCUPIED
    risk = np.zeros(states.shape)
    for offset in itertools.product(range(-r, r + 1), repeat=states.ndim):
        d2 = sum(o * o for o in offset)
        if formula == "released":
            value = c_u / (d2 + 2)
        elif np.sqrt(d2) < r:
            value = c_u / (np.sqrt(d2) + 1)
        else:
            continue
        # occupied cell at v + offset (inside the grid only)
        src = tuple(slice(max(o, 0), n + min(o, 0)) for o, n in zip(offset, states.shape))
        dst = tuple(slice(max(-o, 0), n + min(-o, 0)) for o, n in zip(offset, states.shape))
        shifted = np.zeros(states.shape, dtype=bool)
        shifted[dst] = occupied[src]
        risk = np.where(shifted, np.maximum(risk, value), risk)
    base = np.where(states == dsp.FREE, c_f, c_u)
    return np.where(occupied, np.inf, base + risk)


@pytest.mark.parametrize("formula", ["released", "paper"])
@pytest.mark.parametrize("shape", [(60, 70), (9, 12, 11)])
def test_cost_layer_is_the_cost_model(formula: str, shape: tuple) -> None:
    rng = np.random.default_rng(len(shape))
    states = rng.choice([0, 1, 2], p=[0.8, 0.1, 0.1], size=shape).astype(np.uint8)
    for r in (0, 1, 3):
        planner = dsp.Planner(dsp.Grid(states), free_cost=2.0, unknown_cost=50.0, risk_radius=r,
                              risk_formula=formula)  # type: ignore[arg-type]
        layer = planner.cost_layer()
        assert layer.shape == shape and layer.dtype == np.float64
        expected = brute_force_costs(states, 2.0, 50.0, r, formula)
        np.testing.assert_allclose(layer, expected, rtol=1e-12)
        assert np.array_equal(np.isinf(layer), states == dsp.OCCUPIED)


def test_interrupted_plan_resumes() -> None:
    states = np.zeros((700, 700), dtype=np.uint8)
    states[1:699, 350] = dsp.OCCUPIED
    planner = dsp.Planner(dsp.Grid(states), risk_radius=0)
    r = planner.plan((10, 350), (690, 350), max_time=1e-6)
    assert r.status == "interrupted" and not r.ok
    while r.status == "interrupted":
        r = planner.plan(max_time=10.0)
    f = fresh_cost(states, (10, 350), (690, 350), risk_radius=0)
    assert r.ok and close(r.cost, f.cost)


def test_memory_bytes_counts_the_grid_copy() -> None:
    states = np.zeros((300, 200), dtype=np.uint8)
    states[::7, ::5] = dsp.OCCUPIED  # obstacles everywhere: every block of the map is allocated
    planner = dsp.Planner(dsp.Grid(states))
    before = planner.memory_bytes()
    assert before >= states.size * 3  # the copy (1 byte) and the cost codes (2 bytes) per cell
    planner.plan((1, 1), (199, 299))
    assert planner.memory_bytes() > before  # the search state of the touched cells
    # Unknown space is held in shared blocks: a map of it costs a small part of that.
    rock = dsp.Planner(dsp.Grid(np.ones((300, 200), dtype=np.uint8)))
    assert rock.memory_bytes() < states.size // 4
