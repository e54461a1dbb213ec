#!/usr/bin/env python3
"""The two targets of the Python bindings, measured against the C++ program.

overhead: every K-th query of the 512x512 Moving AI scenario files (maze512-1-0,
  random512-10-0), r = 2, in file order on one planner, as `dsp plan --scen --output json` runs
  them. Per query: the wall time of `Planner.plan()` seen from Python (perf_counter around the
  call: argument checks, GIL release, the search, the Result's numpy arrays) against the C++
  search time of the same query in `dsp plan` (its time_s) and inside Python (Result.time_s).
  ROUNDS rounds alternate the program and Python; a query's time is its median over the rounds,
  and the table gives the median over the queries.
memory: one plan on a 4096x4096 grid (a fixed-seed 10% scatter of occupied cells, corner to
  corner) from Python on a numpy array (np.load of a .npy file, dsp.Grid over it, dsp.Planner,
  plan) against `dsp plan` on the same map as a Moving AI .map file; each run is its own process,
  peak RSS from /usr/bin/time -f %M. Python is measured with the array kept alive and with it
  dropped once the planner has its copy, and bare (the interpreter with numpy and dsp imported).

Needs the module (PYTHONPATH=build/python or an installed package) and numpy; run with Debian's
interpreter:
  PYTHONPATH=build/python /usr/bin/python3 bench/python_bindings.py --dsp build/dsp
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

import numpy as np

import dsp

ROOT = Path(__file__).resolve().parents[1]
MAPS = [("maze512-1-0.map", 20), ("random512-10-0.map", 4)]


def scenario(path: Path, every: int) -> List[Tuple[Tuple[int, int], Tuple[int, int]]]:
    rows = [l.split() for l in path.read_text().splitlines()[1:] if l.strip()]
    return [((int(f[4]), int(f[5])), (int(f[6]), int(f[7]))) for f in rows][::every]


def cli_times(binary: str, map_path: Path, every: int) -> List[float]:
    out = subprocess.run(
        [binary, "plan", "--map", str(map_path), "--scen", f"{map_path}.scen", "--every",
         str(every), "--output", "json"], check=True, capture_output=True, text=True).stdout
    return [json.loads(l)["time_s"] for l in out.splitlines()]


def python_times(map_path: Path, every: int) -> Tuple[List[float], List[float]]:
    planner = dsp.Planner(dsp.read_map(map_path))
    wall, inside = [], []
    for start, goal in scenario(Path(f"{map_path}.scen"), every):
        t0 = time.perf_counter()
        r = planner.plan(start, goal)
        wall.append(time.perf_counter() - t0)
        inside.append(r.time_s)
    return wall, inside


def overhead(binary: str, rounds: int) -> None:
    print("| map (queries) | `dsp plan` time_s median | Python plan() wall median | ratio | "
          "Result.time_s median | median of per-query wall / time_s | median wall - time_s |")
    print("|---|---|---|---|---|---|---|")
    for name, every in MAPS:
        path = ROOT / "tests" / "data" / "movingai" / "2d" / name
        cli, wall, inside = [], [], []
        for _ in range(rounds):
            cli.append(cli_times(binary, path, every))
            w, i = python_times(path, every)
            wall.append(w)
            inside.append(i)
        per_query = lambda runs: [statistics.median(q) for q in zip(*runs)]  # noqa: E731
        c, w, i = per_query(cli), per_query(wall), per_query(inside)
        ratio = statistics.median(a / b for a, b in zip(w, i))
        extra = statistics.median(a - b for a, b in zip(w, i))
        mc, mw, mi = statistics.median(c), statistics.median(w), statistics.median(i)
        print(f"| {name} ({len(c)}) | {mc * 1e3:.2f} ms | {mw * 1e3:.2f} ms | {mw / mc:.3f} | "
              f"{mi * 1e3:.2f} ms | {ratio:.4f} | {extra * 1e6:.1f} µs |")


def write_movingai(states: np.ndarray, path: Path) -> None:
    chars = np.array([ord("."), ord("?"), ord("@")], dtype=np.uint8)[states]
    lines = np.concatenate([chars, np.full((states.shape[0], 1), ord("\n"), dtype=np.uint8)], axis=1)
    header = f"type octile\nheight {states.shape[0]}\nwidth {states.shape[1]}\nmap\n".encode()
    path.write_bytes(header + lines.tobytes())


def peak_rss_mib(cmd: Sequence[str], env: Dict[str, str]) -> Tuple[float, str]:
    # Through /usr/bin/time -f %M (KiB): Linux carries a process's peak RSS across exec, so a
    # child forked straight from this (large) script would start at this script's RSS.
    with tempfile.NamedTemporaryFile("r") as rss:
        p = subprocess.run(["/usr/bin/time", "-o", rss.name, "-f", "%M", *cmd], env=env,
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit(f"{cmd} failed ({p.returncode}): {p.stderr}")
        return int(rss.read().split()[-1]) / 1024.0, p.stdout.strip()


CHILD = """
import sys, numpy as np, dsp
mode, npy, start, goal = sys.argv[1], sys.argv[2], eval(sys.argv[3]), eval(sys.argv[4])
if mode != "bare":
    states = np.load(npy)
    planner = dsp.Planner(dsp.Grid(states))
    if mode == "drop":
        del states
    r = planner.plan(start, goal)
    print(r.status, r.cost, r.expansions, planner.memory_bytes())
"""


def memory(binary: str, size: int) -> None:
    rng = np.random.default_rng(0)
    states = (rng.random((size, size)) < 0.10).astype(np.uint8) * np.uint8(dsp.OCCUPIED)
    start, goal = (2, 2), (size - 3, size - 3)
    states[start[1], start[0]] = states[goal[1], goal[0]] = dsp.FREE
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        npy, mapfile = Path(tmp) / "grid.npy", Path(tmp) / "grid.map"
        np.save(npy, states)
        write_movingai(states, mapfile)
        del states
        rows = []
        cli, out = peak_rss_mib([binary, "plan", "--map", str(mapfile), "--start",
                                 f"{start[0]},{start[1]}", "--goal", f"{goal[0]},{goal[1]}"], env)
        rows.append(("`dsp plan` on the .map file", cli, out))
        arena = ROOT / "tests" / "data" / "movingai" / "2d" / "arena.map"
        cli_bare, _ = peak_rss_mib([binary, "plan", "--map", str(arena), "--start", "3,3", "--goal",
                                    "45,40"], env)
        for mode, what in (("keep", "Python, numpy array kept"),
                           ("drop", "Python, array dropped after Planner()"),
                           ("bare", "Python bare (import numpy, dsp)")):
            rss, out = peak_rss_mib([sys.executable, "-c", CHILD, mode, str(npy), repr(start),
                                     repr(goal)], env)
            rows.append((what, rss, out))
    # Net of each process's own baseline: the program on a 49x49 map, the interpreter with numpy
    # and dsp imported.
    py_bare = rows[-1][1]
    print(f"| {size}x{size}, corner to corner | peak RSS | vs `dsp plan` | above its baseline | "
          f"vs `dsp plan` above its baseline | output |")
    print("|---|---|---|---|---|---|")
    for i, (what, rss, out) in enumerate(rows):
        base = cli_bare if i == 0 else py_bare
        net = rss - base
        print(f"| {what} | {rss:.1f} MiB | {rss / cli:.3f} | {net:.1f} MiB | "
              f"{net / (cli - cli_bare):.3f} | {out[:60]} |")
    print(f"(baselines: `dsp plan` on arena.map {cli_bare:.1f} MiB, Python bare {py_bare:.1f} MiB)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["overhead", "memory", "both"], nargs="?", default="both")
    ap.add_argument("--dsp", default=str(ROOT / "build" / "dsp"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--size", type=int, default=4096)
    args = ap.parse_args()
    if args.what in ("overhead", "both"):
        overhead(args.dsp, args.rounds)
    if args.what in ("memory", "both"):
        memory(args.dsp, args.size)


if __name__ == "__main__":
    main()
