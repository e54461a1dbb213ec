"""Shared helpers of the Python tests: paths, independent readers of the shipped text formats,
and the C++ planner run through the `dsp` program (the reference the bindings must match)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import pytest

import dsp

DATA = Path(os.environ.get("DSP_TEST_DATA_DIR", Path(__file__).resolve().parents[1] / "data"))
BINARY = os.environ.get("DSP_BINARY", "")


def need_binary() -> str:
    if not BINARY or not Path(BINARY).exists():
        pytest.skip("the dsp program is not built (DSP_BINARY)")
    return BINARY


def movingai_states(path: Path) -> np.ndarray:
    """A Moving AI .map read here, independently of dsp.io: states[y, x], row 0 the top row."""
    lines = path.read_text().splitlines()
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    assert lines[3].strip() == "map"
    rows = lines[4 : 4 + height]
    table = np.full(256, 255, dtype=np.uint8)
    for ch in ".GSW":
        table[ord(ch)] = dsp.FREE
    for ch in "@OT":
        table[ord(ch)] = dsp.OCCUPIED
    table[ord("?")] = dsp.UNKNOWN
    raw = np.frombuffer("".join(r[:width] for r in rows).encode(), dtype=np.uint8)
    states = table[raw].reshape(height, width)
    assert (states != 255).all()
    return np.ascontiguousarray(states)


def scenario(path: Path, every: int = 1) -> List[Tuple[Tuple[int, ...], Tuple[int, ...], float]]:
    """Every `every`-th problem of a .scen (2D) or .3dscen (3D) file: (start, goal, optimum)."""
    problems = []
    lines = [l for l in path.read_text().splitlines()[1:] if l.strip()]
    three_d = path.suffix == ".3dscen"
    if three_d:
        lines = lines[1:]  # the map's name
    for line in lines:
        f = line.split()
        if three_d:
            s, g, opt = tuple(map(int, f[0:3])), tuple(map(int, f[3:6])), float(f[6])
        else:
            s, g, opt = (int(f[4]), int(f[5])), (int(f[6]), int(f[7])), float(f[8])
        problems.append((s, g, opt))
    return problems[::every]


def cli_plans(
    map_path: Path,
    queries: Sequence[Tuple[Sequence[int], Sequence[int]]],
    tmp_path: Path,
    extra: Sequence[str] = (),
) -> List[Dict[str, Any]]:
    """The C++ planner's answers (`dsp plan --queries ... --output json`), in query order."""
    binary = need_binary()
    qfile = tmp_path / "queries.txt"
    qfile.write_text("".join(" ".join(map(str, [*s, *g])) + "\n" for s, g in queries))
    out = subprocess.run(
        [binary, "plan", "--map", str(map_path), "--queries", str(qfile), "--output", "json", *extra],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines()]


def cli_error(args: Sequence[str]) -> str:
    """The one-line message `dsp` prints for bad input (exit status 2), without 'dsp: '."""
    binary = need_binary()
    p = subprocess.run([binary, *args], capture_output=True, text=True)
    assert p.returncode == 2, p
    line = p.stderr.strip()
    assert line.startswith("dsp: ") and "\n" not in line, line
    return line[len("dsp: ") :]


def random_free_pairs(
    states: np.ndarray, count: int, seed: int
) -> List[Tuple[Tuple[int, ...], Tuple[int, ...]]]:
    """`count` pairs of random free cells (x, y[, z]) of a states array."""
    rng = np.random.default_rng(seed)
    free = np.argwhere(states == dsp.FREE)  # rows (y, x) or (z, y, x)
    pairs = []
    for _ in range(count):
        a, b = free[rng.integers(len(free), size=2)]
        pairs.append((tuple(int(v) for v in a[::-1]), tuple(int(v) for v in b[::-1])))
    return pairs


def same_cost(a: float, b: Optional[float]) -> bool:
    return b is not None and abs(a - b) <= 1e-9 * max(1.0, abs(b))
