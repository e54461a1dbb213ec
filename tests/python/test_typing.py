"""The stubs: mypy --strict accepts typed code using the package and rejects a misuse, and
mypy's stubtest finds the stubs in step with the built module."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def mypy(*args: str) -> "subprocess.CompletedProcess[str]":
    pytest.importorskip("mypy")
    env = dict(os.environ)
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir", os.devnull, *args],
        capture_output=True, text=True, env=env, cwd=HERE)


def test_typed_example_and_the_example_script_pass_mypy_strict() -> None:
    p = mypy(str(HERE / "typed_example.py"), str(ROOT / "examples" / "python" / "plan_and_plot.py"))
    assert p.returncode == 0, p.stdout + p.stderr


def test_mypy_rejects_misuse(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import dsp\n"
        "import numpy as np\n"
        "p = dsp.Planner(dsp.Grid(np.zeros((2, 2), dtype=np.uint8)), risk_formula='exact')\n"
        "r = p.plan((0, 0), (1, 1))\n"
        "n: int = r.cost\n"
        "if r.status == 'found':\n"
        "    pass\n"
    )
    p = mypy(str(bad))
    assert p.returncode != 0
    out = p.stdout
    assert 'bad.py:3: error' in out  # not a risk formula
    assert 'bad.py:5: error' in out  # cost is a float
    assert 'bad.py:6: error' in out  # not a status name (--strict-equality)


def test_stubtest() -> None:
    pytest.importorskip("mypy")
    p = subprocess.run([sys.executable, "-m", "mypy.stubtest", "dsp._dsp",
                        "--allowlist", str(HERE / "stubtest_allowlist.txt")],
                       capture_output=True, text=True, cwd=HERE)
    assert p.returncode == 0, p.stdout + p.stderr
