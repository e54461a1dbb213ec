"""The README's Python example runs as printed, and help() shows the docstrings."""

import contextlib
import io
import pydoc
import re
from pathlib import Path

import dsp

ROOT = Path(__file__).resolve().parents[2]


def test_readme_example_runs() -> None:
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## From Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1
    code = blocks[0]
    assert len([l for l in code.splitlines() if l.strip() and not l.startswith("import")]) <= 10
    out = io.StringIO()
    scope: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), scope)
    assert out.getvalue().startswith("ok ")
    assert scope["r"].ok


def test_help_reads_well() -> None:
    text = pydoc.render_doc(dsp.Planner, renderer=pydoc.plaintext)
    for phrase in ("D*+ planner", "plan(self", "start: object = None", "update_cells(self", "releases the GIL",
                   "ValueError", "cost_layer"):
        assert phrase in text, phrase
    assert "ROS-style occupancy" in pydoc.render_doc(dsp.Grid, renderer=pydoc.plaintext) or \
        "ROS" in (dsp.Grid.from_occupancy.__doc__ or "")
    assert "OSError" in (dsp.read_map.__doc__ or "")
    assert dsp.__doc__ and "numpy" in dsp.__doc__
