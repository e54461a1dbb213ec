#!/usr/bin/env python3
"""Plans on a map with the dsp Python package, prints the result and saves a picture of the
cost layer C(v) (free or unknown cost plus the risk near obstacles), the path and, when the
package has path smoothing (Result.smoothed), the smoothed path. Headless (matplotlib's Agg).

    python3 examples/python/plan_and_plot.py                      # den201d, 4,8 -> 33,24
    python3 examples/python/plan_and_plot.py --map tests/data/rosmap/turtlebot3_world.yaml \
        --start-world -1.9,-0.5 --goal-world 1.9,0.5 --out turtlebot.png
"""

import argparse
from pathlib import Path
from typing import Any, Optional, Sequence

import matplotlib  # type: ignore[import]

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # type: ignore[import]  # noqa: E402
import numpy as np  # noqa: E402

import dsp  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def numbers(text: str) -> Sequence[float]:
    return [float(v) for v in text.split(",")]


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--map", default=str(ROOT / "tests/data/movingai/2d/den201d.map"))
    ap.add_argument("--start", default="4,8", help="cell x,y")
    ap.add_argument("--goal", default="33,24", help="cell x,y")
    ap.add_argument("--start-world", help="x,y in metres (instead of --start)")
    ap.add_argument("--goal-world", help="x,y in metres (instead of --goal)")
    ap.add_argument("--risk-radius", type=int, default=2)
    ap.add_argument("--out", default="plan.png")
    args = ap.parse_args(argv)

    grid = dsp.read_map(args.map)
    if grid.is_3d:
        ap.error("this example draws 2D maps")
    planner = dsp.Planner(grid, risk_radius=args.risk_radius)
    if args.start_world and args.goal_world:
        result = planner.plan_world(numbers(args.start_world), numbers(args.goal_world))
    else:
        start = tuple(int(v) for v in numbers(args.start))
        goal = tuple(int(v) for v in numbers(args.goal))
        result = planner.plan(start, goal)
    print(result)
    if not result.ok:
        print(f"no path: {result.status}")
        return 1
    print(f"cost {result.cost:.3f}, {len(result.cells)} cells, {result.length_m:.3f} m, "
          f"{result.expansions} expansions in {result.time_s * 1e3:.2f} ms")

    # The picture, in metres: the cost layer (log scale; occupied cells black), then the paths.
    layer = planner.cost_layer()
    ny, nx = layer.shape
    res, (ox, oy) = grid.resolution, grid.origin
    extent = (ox, ox + nx * res, oy, oy + ny * res)
    fig, ax = plt.subplots(figsize=(8, 8 * ny / max(nx, ny) + 0.5))
    cmap = plt.get_cmap("viridis").copy()  # free dark, risk green, unknown yellow
    cmap.set_bad("black")
    shown = np.log10(layer)  # +inf (occupied) is drawn in the "bad" colour
    # Moving AI maps have row 0 at the top; ROS and OctoMap maps have y up.
    y_up = not args.map.endswith(".map")
    image = ax.imshow(shown, cmap=cmap, origin="lower" if y_up else "upper",
                      extent=extent if y_up else (extent[0], extent[1], extent[3], extent[2]),
                      interpolation="nearest")
    fig.colorbar(image, ax=ax, fraction=0.046, label="log10 C(v)")
    pts = result.points
    ax.plot(pts[:, 0], pts[:, 1], color="tab:red", lw=2, label="D*+ path")
    smoothed: Any = getattr(result, "smoothed", None)  # once path smoothing has landed
    if smoothed is not None and len(smoothed):
        sm = np.asarray(smoothed, dtype=np.float64)
        ax.plot(sm[:, 0], sm[:, 1], color="white", lw=2, ls="--", label="smoothed")
    ax.plot(*pts[0], "o", color="tab:red")
    ax.plot(*pts[-1], "s", color="tab:red")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{Path(args.map).name}: cost {result.cost:.1f}, {result.length_m:.2f} m")
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
