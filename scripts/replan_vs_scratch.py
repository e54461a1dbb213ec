#!/usr/bin/env python3
"""Incremental replanning against planning from scratch, with `dsp plan --updates`.

Plans one query, writes an update file of BATCHES batches, each putting a clump of about CELLS
occupied cells across the current path at a new place (and freeing the previous clump), then
runs `dsp plan --updates` incrementally and with --from-scratch and prints the medians.

Example:
  scripts/replan_vs_scratch.py --map tests/data/movingai/2d/random512-10-0.map \
      --start 10,10 --goal 500,500 --batches 20 --cells 30
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile


def run_dsp(dsp, args):
    out = subprocess.run([dsp] + args, check=True, capture_output=True, text=True)
    return [json.loads(line) for line in out.stdout.splitlines() if line.strip()]


def clump(centre, cells, three_d, avoid):
    """About `cells` cells around `centre` (a ball of the right volume), minus `avoid`."""
    radius = (cells / (4.0 / 3.0 * math.pi)) ** (1 / 3) if three_d else math.sqrt(cells / math.pi)
    r = int(math.ceil(radius))
    out = []
    rng_z = range(-r, r + 1) if three_d else [0]
    for dz in rng_z:
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                if dx * dx + dy * dy + dz * dz <= radius * radius:
                    c = (centre[0] + dx, centre[1] + dy, centre[2] + dz if three_d else 0)
                    if c not in avoid:
                        out.append(c)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--dsp", default=os.path.join(os.path.dirname(__file__), "..", "build", "dsp"))
    ap.add_argument("--map", required=True)
    ap.add_argument("--start", required=True)
    ap.add_argument("--goal", required=True)
    ap.add_argument("--batches", type=int, default=20)
    ap.add_argument("--cells", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--extra", default="", help="more dsp plan flags, e.g. '--risk-radius 0'")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    base = ["plan", "--map", a.map, "--start", a.start, "--goal", a.goal, "--output", "json"]
    base += a.extra.split()
    first = run_dsp(a.dsp, base)[0]
    if first["status"] != "ok":
        sys.exit(f"no first path: {first['status']}")
    path = [tuple(c) for c in first["cells"]]
    three_d = len(path[0]) == 3
    ends = {path[0] if three_d else (*path[0], 0), path[-1] if three_d else (*path[-1], 0)}
    info = subprocess.run([a.dsp, "info", "--map", a.map], check=True, capture_output=True,
                          text=True).stdout
    size = [int(v) for v in info.split("grid ")[1].split(" cells")[0].split(" x ")]

    def text(c):
        return " ".join(map(str, c if three_d else c[:2]))

    lines, previous = [], []
    for _ in range(a.batches):
        # A clump centred on a path cell between 20% and 80% of the way, clipped to the map.
        p = path[int(len(path) * (0.2 + 0.6 * rng.random()))]
        centre = p if three_d else (p[0], p[1], 0)
        blocked = [c for c in clump(centre, a.cells, three_d, ends)
                   if all(0 <= v < n for v, n in zip(c, size))]
        lines += [text(c) + " free" for c in previous]
        lines += [text(c) + " occupied" for c in blocked]
        lines.append("---")
        previous = blocked
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
        f.write("\n".join(lines) + "\n")
        updates = f.name
    inc = run_dsp(a.dsp, base + ["--updates", updates])
    scratch = run_dsp(a.dsp, base + ["--updates", updates, "--from-scratch"])
    os.unlink(updates)
    for i, (x, y) in enumerate(zip(inc, scratch)):
        if x["status"] != y["status"] or (x["status"] == "ok" and
                                          abs(x["cost"] - y["cost"]) > 1e-9 * y["cost"]):
            sys.exit(f"stage {i}: incremental {x['status']} {x['cost']} vs scratch "
                     f"{y['status']} {y['cost']}")

    def med(rows, key):
        return statistics.median(r[key] for r in rows)

    stages_i, stages_s = inc[1:], scratch[1:]
    n_cells = sum(1 for line in lines if line != "---") / max(1, a.batches)
    print(f"{a.map}: {a.batches} batches, {n_cells:.0f} changed cells per batch on average, "
          f"first path {len(path)} cells; all {len(inc)} stage costs equal")
    print(f"  incremental: replan median {1e3 * med(stages_i, 'time_s'):.3f} ms, "
          f"map update median {1e3 * med(stages_i, 'update_time_s'):.3f} ms, "
          f"expansions median {med(stages_i, 'expansions'):.0f}")
    print(f"  from scratch: plan median {1e3 * med(stages_s, 'time_s'):.3f} ms, "
          f"map rebuild median {1e3 * med(stages_s, 'update_time_s'):.3f} ms, "
          f"expansions median {med(stages_s, 'expansions'):.0f}")
    ti = [r["time_s"] + r["update_time_s"] for r in stages_i]
    ts = [r["time_s"] + r["update_time_s"] for r in stages_s]
    print(f"  search only: {med(stages_s, 'time_s') / med(stages_i, 'time_s'):.1f}x faster; "
          f"with the map update / rebuild: "
          f"{statistics.median(ts) / statistics.median(ti):.1f}x faster")


if __name__ == "__main__":
    main()
