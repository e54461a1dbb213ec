#!/usr/bin/env python3
"""Draws the plots of BENCHMARKS.md and the README from BENCHMARKS.md's own tables.

The figures are read from the markdown (one source: the tables hold the measurements, the plots
only show them), so a re-measured table is re-plotted with

  /usr/bin/python3 scripts/plot_benchmarks.py            # writes docs/plots/*.png

Needs matplotlib (Debian's python3-matplotlib). Exits 1 when a table it plots is missing or
malformed.
"""

import argparse
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def table_after(text: str, heading: str, *header: str) -> list[list[str]]:
    """The rows (cells stripped) of the first table under `heading` whose header starts with the
    columns `header`."""
    start = text.find(heading)
    if start < 0:
        raise ValueError(f"no section {heading!r}")
    rows: list[list[str]] = []
    in_table = False
    for line in text[start:].splitlines()[1:]:
        if line.startswith("## "):
            break
        if not line.startswith("|"):
            if in_table:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not in_table:
            in_table = tuple(cells[: len(header)]) == header
            continue
        if set(cells[0]) <= set("-: "):
            continue
        rows.append(cells)
    if not rows:
        raise ValueError(f"no table starting with {header!r} under {heading!r}")
    return rows


def number(cell: str) -> float:
    m = re.match(r"[-+]?[0-9][0-9,]*\.?[0-9]*", cell.replace("**", ""))
    if not m:
        raise ValueError(f"not a number: {cell!r}")
    return float(m.group(0).replace(",", ""))


def plot_first_plans(text: str, out: Path) -> None:
    rows = table_after(text, "## First plans against a textbook A", "map")
    rows = [r for r in rows if r[0] and not r[0].startswith("all")]
    names = [r[0].replace(".map", "").replace(".3dmap", "").replace(".yaml", "") for r in rows]
    dsp = [number(r[2]) for r in rows]
    astar = [number(r[5]) for r in rows]
    order = sorted(range(len(rows)), key=lambda i: astar[i])
    fig, ax = plt.subplots(figsize=(7.5, 4.6), dpi=110)
    y = list(range(len(order)))
    ax.barh([v + 0.2 for v in y], [astar[i] for i in order], height=0.4, color="#999999",
            label="textbook A*")
    ax.barh([v - 0.2 for v in y], [dsp[i] for i in order], height=0.4, color="#1f6fd1",
            label="dsp")
    ax.set_yticks(y)
    ax.set_yticklabels([names[i] for i in order])
    ax.set_xscale("log")
    ax.set_xlabel("median first-plan time, ms (log scale; 50 random pairs per map)")
    ax.set_title("First plans: dsp against a textbook A* on the same queries")
    ax.legend(loc="lower right")
    ax.grid(axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def plot_mine(text: str, out: Path) -> None:
    rows = table_after(text, "## Mine scale", "resolution", "build")
    rows = [r for r in rows if len(r) >= 10 and r[1] in ("blocks", "dense")]
    if not rows:
        raise ValueError("no blocks/dense rows in the mine table")
    fig, (ta, ma) = plt.subplots(1, 2, figsize=(8.5, 3.6), dpi=110)
    res = sorted({r[0] for r in rows}, reverse=True)
    width = 0.38
    for k, build in enumerate(("blocks", "dense")):
        sel = {r[0]: r for r in rows if r[1] == build}
        xs = [i + (k - 0.5) * width for i in range(len(res))]
        colour = "#1f6fd1" if build == "blocks" else "#999999"
        label = "block storage" if build == "blocks" else "dense arrays"
        ta.bar(xs, [number(sel[r][3]) for r in res], width, color=colour, label=label)
        ma.bar(xs, [number(sel[r][4]) for r in res], width, color=colour, label=label)
    for ax, title in ((ta, "set-up time, s"), (ma, "set-up peak RSS, MB")):
        ax.set_xticks(range(len(res)))
        ax.set_xticklabels([f"{r} mine" for r in res])
        ax.set_yscale("log")
        ax.set_title(title)
        ax.grid(axis="y", which="both", alpha=0.3)
    ta.legend(loc="upper left")
    fig.suptitle("The 500 m mine: read, grid and cost layer (dsp plan's set-up)")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--benchmarks", default=str(ROOT / "BENCHMARKS.md"))
    ap.add_argument("--out-dir", default=str(ROOT / "docs" / "plots"))
    args = ap.parse_args()
    text = Path(args.benchmarks).read_text()
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    try:
        plot_first_plans(text, out / "first_plans.png")
        plot_mine(text, out / "mine_setup.png")
    except ValueError as e:
        print(f"plot_benchmarks: {e}", file=sys.stderr)
        return 1
    print(f"plot_benchmarks: wrote {out / 'first_plans.png'} and {out / 'mine_setup.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
