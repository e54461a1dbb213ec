"""The GIL is released while planning: two plans run at once and Python goes on meanwhile."""

import threading
import time
from typing import List, Optional

import numpy as np

import dsp

N = 1300


def flood_planner() -> dsp.Planner:
    # A wall cuts the map in two: the planner's searches, from the goal and from the start, each
    # expand the cells of their half before one of them says no_path (the region bound, off by
    # default, would prove it from the map's regions at once).
    states = np.zeros((N, N), dtype=np.uint8)
    states[:, 2 * N // 3] = dsp.OCCUPIED
    return dsp.Planner(dsp.Grid(states), region_bound=False)


def test_two_plans_overlap_and_python_keeps_running() -> None:
    planners = [flood_planner(), flood_planner()]
    results: List[Optional[dsp.Result]] = [None, None]
    spans = [[0.0, 0.0], [0.0, 0.0]]

    def work(i: int) -> None:
        spans[i][0] = time.perf_counter()
        results[i] = planners[i].plan((N - 2, N - 2), (1, 1))
        spans[i][1] = time.perf_counter()

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    ticks = [time.perf_counter()]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        time.sleep(0.001)
        ticks.append(time.perf_counter())
    for t in threads:
        t.join()
    assert all(r is not None and r.status == "no_path" for r in results)
    shortest = min(r.time_s for r in results if r is not None)
    assert shortest > 0.05  # long enough to tell a held GIL from scheduling noise
    # Held GIL: the main thread could not run for the whole of each plan.
    longest_pause = float(np.max(np.diff(ticks)))
    assert longest_pause < 0.5 * shortest, (longest_pause, shortest)
    # The two plans overlapped: each started before the other ended.
    assert max(s[0] for s in spans) < min(s[1] for s in spans)
    assert results[0] is not None and results[1] is not None
    assert results[0].expansions == results[1].expansions


def test_one_planner_from_two_threads_serialises() -> None:
    planner = flood_planner()
    expected = flood_planner().plan((1, 1), (N // 2, N // 3))
    errors: List[BaseException] = []
    costs: List[float] = []

    def work() -> None:
        try:
            for _ in range(3):
                r = planner.plan((1, 1), (N // 2, N // 3))
                costs.append(r.cost)
                planner.update_cells(np.array([[N // 2, 10]]), np.array([dsp.OCCUPIED], dtype=np.uint8))
                planner.update_cells(np.array([[N // 2, 10]]), np.array([dsp.FREE], dtype=np.uint8))
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(costs) == 9 and all(abs(c - expected.cost) <= 1e-9 * expected.cost for c in costs)
