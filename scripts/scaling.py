#!/usr/bin/env python3
"""Scaling benchmark of `dsp plan`: plan time, expansions and peak memory against map size.

Generates square 2D Moving AI maps and 3D Warframe maps of growing size (a fixed-seed scatter of
about 10% occupied cells plus walls with gaps), plans QUERIES far-apart random free start/goal
pairs on each with `dsp plan --queries FILE --output json`, and measures every run as its own
child process (peak RSS: ru_maxrss via /usr/bin/time -f %M, see run_measured). Then the memory target rows: one query each
on a 100x100x10 free grid, a 896x390x255 sparse scatter and tests/data/octomap/freiburg1_360.bt.

Writes every measurement, the machine and the git commit to --out (JSON), a markdown table to
stdout and --md, and (only with --plot, which needs matplotlib) a log-log plot. Measuring uses the
standard library only; when the running python lacks matplotlib, the plot is drawn by
/usr/bin/python3 (Debian's python3-matplotlib) from the JSON file.

MB here is 2^20 bytes (ru_maxrss is in KiB); "build s" is the wall time of the `dsp plan`
process minus the sum of its queries' time_s (process start, map load, cost and risk layers,
planner arrays, output); "load s" is the wall time of `dsp info` on the same map (start + load).

Examples:
  python3 scripts/scaling.py --quick                       # tiny sizes, a few seconds
  python3 scripts/scaling.py --dsp build/dsp --out docs/scaling.json --plot docs/scaling.png
  /usr/bin/python3 scripts/scaling.py --from-json docs/scaling.json --plot docs/scaling.png
"""
import argparse
import json
import math
import os
import platform
import random
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
MIB = 1024.0 * 1024.0

# (width = height) of the 2D maps; (x, y, z) of the 3D maps
SIZES_2D = [256, 512, 1024, 2048, 4096]
SIZES_3D = [(32, 32, 16), (64, 64, 32), (128, 128, 32), (256, 256, 64), (512, 512, 64)]
QUICK_2D = [32, 64, 128]
QUICK_3D = [(16, 16, 8), (32, 32, 8), (32, 32, 16)]

TARGETS = [
    # name, target MB, kind
    ("100x100x10 free grid (.3dmap)", 30.0, "free3d"),
    ("896x390x255 sparse scatter (.3dmap)", 1200.0, "sparse3d"),
    ("freiburg1_360.bt (OctoMap)", 600.0, "freiburg"),
]


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- measuring


# Peak RSS must come from a process that was forked by a small process: Linux carries the
# high-water RSS of the memory image a process had before exec into its ru_maxrss, and a child of
# this script starts as a (vfork) copy of it, so os.wait4 on a direct child reports at least this
# script's own peak (17 MB or more, 90 MB after making a big map). /usr/bin/time (a 1 MB image)
# forks the child itself and reports its ru_maxrss; without it a bare python -S does the same.
RSS_HELPER = r"""
import os, sys
pid = os.fork()
if pid == 0:
    try:
        os.execv(sys.argv[2], sys.argv[2:])
    finally:
        os._exit(127)
_, status, ru = os.wait4(pid, 0)
code = os.waitstatus_to_exitcode(status)
with open(sys.argv[1], "w") as f:
    f.write(f"{ru.ru_maxrss} 0 {ru.ru_utime} {ru.ru_stime} {code}\n")
sys.exit(code if code >= 0 else 128 - code)
"""
TIME = "/usr/bin/time"


def rss_method():
    return TIME + " -f '%M %e %U %S %x'" if os.access(TIME, os.X_OK) else "python3 -S fork helper"


def run_measured(cmd, timeout_s):
    """Runs cmd as one child process (of a small wrapper that measures it); returns exit code,
    wall s, user s, sys s, peak RSS MB, stdout, stderr."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, \
            tempfile.NamedTemporaryFile("r", prefix="scaling-rss-") as rss:
        if os.access(TIME, os.X_OK):
            wrapped = [TIME, "-f", "%M %e %U %S %x", "-o", rss.name] + cmd
        else:
            wrapped = [sys.executable, "-S", "-E", "-c", RSS_HELPER, rss.name] + cmd
        t0 = time.perf_counter()
        p = subprocess.Popen(wrapped, stdout=out, stderr=err, start_new_session=True)
        killed = []

        def kill():
            killed.append(True)
            os.killpg(p.pid, 9)
        timer = threading.Timer(timeout_s, kill)
        timer.start()
        try:
            p.wait()
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        # the last line: "maxrss_kb elapsed user sys exit" (time puts a note above it on failure)
        fields = (rss.read().strip().splitlines() or [""])[-1].split()
        try:
            maxrss_kb, _, user, sys_s, code = (float(v) for v in fields[:5])
            code = int(code)
        except ValueError:
            maxrss_kb, user, sys_s, code = float("nan"), None, None, p.returncode
        out.seek(0)
        err.seek(0)
        return {
            "cmd": cmd,
            "rc": code,
            "killed_after_s": timeout_s if killed else None,
            "wall_s": wall,
            "user_s": user,
            "sys_s": sys_s,
            "peak_rss_mb": maxrss_kb / 1024.0,  # KiB on Linux
            "stdout": out.read().decode(errors="replace"),
            "stderr": err.read().decode(errors="replace").strip(),
        }


def wait_for_dsp(dsp, tries=10):
    """The other engineer may be rebuilding build/dsp: wait until it runs."""
    for i in range(tries):
        if os.access(dsp, os.X_OK):
            r = subprocess.run([dsp, "--help"], capture_output=True)
            if r.returncode == 0:
                return
        log(f"{dsp} missing or failing, retrying in 60 s ({i + 1}/{tries})")
        time.sleep(60)
    sys.exit(f"{dsp} does not run")


def dsp_info(dsp, map_path, timeout_s):
    r = run_measured([dsp, "info", "--map", map_path], timeout_s)
    info = {"load_s": r["wall_s"], "load_peak_rss_mb": r["peak_rss_mb"], "rc": r["rc"]}
    m = re.search(r"takes about ([0-9.]+) MB", r["stdout"])
    if m:
        info["estimate_mb"] = float(m.group(1))
    m = re.search(r"cells: (\d+) free, (\d+) unknown, (\d+) occupied", r["stdout"])
    if m:
        info["free"], info["unknown"], info["occupied"] = map(int, m.groups())
    m = re.search(r"grid (\d+) x (\d+) x (\d+) cells", r["stdout"])
    if m:
        info["size"] = list(map(int, m.groups()))
    if r["rc"] != 0:
        info["error"] = r["stderr"]
    return info


MAX_MEMORY = []  # ["--max-memory", MB] when given


def dsp_plan(dsp, map_path, args, timeout_s, limit=True):
    """One `dsp plan --output json` process; per-query results without the path cells."""
    r = run_measured([dsp, "plan", "--map", map_path, "--output", "json"] +
                     (MAX_MEMORY if limit else []) + args, timeout_s)
    queries = []
    for line in r["stdout"].splitlines():
        if line.strip():
            d = json.loads(line)
            queries.append({k: d.get(k) for k in
                            ("query", "start", "goal", "status", "cost", "length", "expansions",
                             "time_s")})
    res = {"cmd": " ".join(r["cmd"]), "rc": r["rc"], "wall_s": r["wall_s"],
           "user_s": r["user_s"], "sys_s": r["sys_s"], "peak_rss_mb": r["peak_rss_mb"],
           "queries": queries}
    if r["killed_after_s"]:
        res["error"] = f"killed after {r['killed_after_s']} s"
    elif r["rc"] != 0:
        res["error"] = r["stderr"] or f"exit status {r['rc']}"
    return res


def baseline_rss(a):
    """Peak RSS of `dsp plan` on an 8x8 free map: the program's own footprint (libraries)."""
    path = os.path.join(a.tmp, "base8x8.map")
    with open(path, "w") as f:
        f.write("type octile\nheight 8\nwidth 8\nmap\n" + "........\n" * 8)
    return dsp_plan(a.dsp, path, ["--start", "0,0", "--goal", "7,7"], a.timeout)["peak_rss_mb"]


def summarize(plan, cells, base_mb=None):
    q = [x for x in plan["queries"] if x["time_s"] is not None]
    times = [x["time_s"] for x in q]
    exps = [x["expansions"] for x in q]
    s = {"cells": cells, "peak_rss_mb": plan["peak_rss_mb"],
         "bytes_per_cell": plan["peak_rss_mb"] * MIB / cells,
         "bytes_per_cell_above_base": None if base_mb is None else
         (plan["peak_rss_mb"] - base_mb) * MIB / cells,
         "statuses": {}}
    for x in plan["queries"]:
        s["statuses"][x["status"]] = s["statuses"].get(x["status"], 0) + 1
    if q:
        s["plan_median_s"] = statistics.median(times)
        s["plan_max_s"] = max(times)
        s["expansions_median"] = statistics.median(exps)
        s["mexp_per_s"] = sum(exps) / max(sum(times), 1e-12) / 1e6
        s["build_s"] = plan["wall_s"] - sum(times)
    return s


# ---------------------------------------------------------------- maps


def gaps(rng, length, count, width):
    """`count` random gap intervals [a, a + width) along an axis of `length` cells."""
    return [(a, a + width) for a in (rng.randrange(0, max(1, length - width)) for _ in range(count))]


def make_2d(path, n, seed, density):
    """An n x n Moving AI map: a scatter of `density` plus three walls with four gaps each."""
    rng = random.Random(seed)
    thr = int(round(density * 256))
    table = bytes(ord("@") if b < thr else ord(".") for b in range(256))
    grid = bytearray(rng.randbytes(n * n).translate(table))
    width = max(2, n // 64)
    for wx in (n // 4, n // 2, 3 * n // 4):
        for y in range(n):
            grid[y * n + wx] = ord("@")
        for a, b in gaps(rng, n, 4, width):
            for y in range(a, b):
                for x in range(max(0, wx - 2), min(n, wx + 3)):
                    grid[y * n + x] = ord(".")
    with open(path, "w") as f:
        f.write(f"type octile\nheight {n}\nwidth {n}\nmap\n")
        for y in range(n):
            f.write(grid[y * n:(y + 1) * n].decode())
            f.write("\n")
    return lambda x, y: grid[y * n + x] == ord(".")


def make_3d(path, sx, sy, sz, seed, density, wall=True):
    """A Warframe .3dmap: a scatter of `density` plus (wall) a wall at x = sx/2 with four holes."""
    rng = random.Random(seed)
    total = sx * sy * sz
    occ = bytearray(total)  # index x + sx * (y + sy * z)
    if density >= 0.02:
        thr = int(round(density * 256))
        occ = bytearray(rng.randbytes(total).translate(bytes(1 if b < thr else 0
                                                             for b in range(256))))
    elif density > 0:
        for i in rng.sample(range(total), int(density * total)):
            occ[i] = 1
    if wall:
        wx = sx // 2
        hy, hz = max(2, sy // 16), max(2, sz // 8)
        holes = [(rng.randrange(0, sy - hy), rng.randrange(0, sz - hz)) for _ in range(4)]
        for z in range(sz):
            for y in range(sy):
                occ[wx + sx * (y + sy * z)] = 1
        for y0, z0 in holes:
            for z in range(z0, z0 + hz):
                for y in range(y0, y0 + hy):
                    for x in range(max(0, wx - 2), min(sx, wx + 3)):
                        occ[x + sx * (y + sy * z)] = 0
    with open(path, "w") as f:
        f.write(f"voxel {sx} {sy} {sz}\n")
        lines = []
        i = occ.find(1)
        while i >= 0:
            x, r = i % sx, i // sx
            lines.append(f"{x} {r % sy} {r // sy}\n")
            if len(lines) >= 100000:
                f.write("".join(lines))
                lines = []
            i = occ.find(1, i + 1)
        f.write("".join(lines))
    return lambda x, y, z: occ[x + sx * (y + sy * z)] == 0


def far_pairs(rng, dims, is_free, count, min_frac=0.6):
    """`count` pairs of free cells at least min_frac of the diagonal apart (rejection sampling)."""
    diag = math.sqrt(sum(d * d for d in dims))
    out = []
    tries = 0
    while len(out) < count:
        tries += 1
        frac = min_frac if tries < 100000 else 0.0
        a = [rng.randrange(d) for d in dims]
        b = [rng.randrange(d) for d in dims]
        if not (is_free(*a) and is_free(*b)):
            continue
        if math.dist(a, b) >= frac * diag:
            out.append((a, b))
    return out


def write_queries(path, pairs):
    with open(path, "w") as f:
        for a, b in pairs:
            f.write(" ".join(map(str, a + b)) + "\n")


# ---------------------------------------------------------------- series and targets


def run_series(a, tmp, kind, sizes):
    rows = []
    for k, size in enumerate(sizes):
        if kind == "2d":
            dims = [size, size]
            name = f"{size}x{size}"
            path = os.path.join(tmp, f"scatter{size}.map")
        else:
            dims = list(size)
            name = "x".join(map(str, size))
            path = os.path.join(tmp, f"scatter{name}.3dmap")
        cells = math.prod(dims)
        log(f"[{kind} {name}] generating map ({cells} cells)")
        t0 = time.perf_counter()
        if kind == "2d":
            is_free = make_2d(path, size, a.seed + k, a.density_2d)
        else:
            is_free = make_3d(path, *size, a.seed + k, a.density_3d)
        gen_s = time.perf_counter() - t0
        qpath = path + ".queries"
        write_queries(qpath, far_pairs(random.Random(a.seed * 1000 + k), dims, is_free,
                                       a.queries))
        del is_free
        wait_for_dsp(a.dsp)
        info = dsp_info(a.dsp, path, a.timeout)
        log(f"[{kind} {name}] dsp plan, {a.queries} queries")
        plan = dsp_plan(a.dsp, path, ["--queries", qpath, "--max-time", str(a.max_time)],
                        a.timeout)
        row = {"kind": kind, "name": name, "dims": dims, "generate_s": gen_s,
               "map_bytes": os.path.getsize(path), "info": info, "plan": plan}
        row.update(summarize(plan, cells, a.base_mb))
        row["load_s"] = info.get("load_s")
        rows.append(row)
        if "error" in plan:
            log(f"[{kind} {name}] ERROR {plan['error']}")
        log(f"[{kind} {name}] plan median {row.get('plan_median_s', float('nan')) * 1e3:.1f} ms, "
            f"{row.get('expansions_median', 0):.0f} expansions, build "
            f"{row.get('build_s', float('nan')):.2f} s, peak {row['peak_rss_mb']:.1f} MB, "
            f"statuses {row['statuses']}")
        if not a.keep_maps:
            os.remove(path)
    return rows


def probe_free_cells(a, path, dims, count):
    """Free cells without risk of a map we did not make: plan c -> c + x one cell; a cost of
    exactly C_f = 1 means both cells are free and carry no risk."""
    rng = random.Random(a.seed)
    probes = []
    for _ in range(count):
        c = [rng.randrange(dims[0] - 1)] + [rng.randrange(d) for d in dims[1:]]
        probes.append((c, [c[0] + 1] + c[1:]))
    qpath = os.path.join(a.tmp, "probe.queries")
    write_queries(qpath, probes)
    plan = dsp_plan(a.dsp, path, ["--queries", qpath], a.timeout, limit=False)
    return [q["start"] for q in plan["queries"]
            if q["status"] == "ok" and abs(q["cost"] - 1.0) < 1e-9]


FREIBURG_SIZE = [365, 395, 228]
FREIBURG_PAIR = ([319, 344, 141], [37, 128, 45])  # what probe_free_cells picks at seed 1


def run_targets(a, tmp, which):
    rows = []
    for name, target_mb, kind in TARGETS:
        if kind not in which:
            continue
        log(f"[target {name}] preparing")
        if kind == "free3d":
            path = os.path.join(tmp, "free100x100x10.3dmap")
            with open(path, "w") as f:
                f.write("voxel 100 100 10\n")
            query = ["--start", "0,0,0", "--goal", "99,99,9"]
        elif kind == "sparse3d":
            path = os.path.join(tmp, "sparse896x390x255.3dmap")
            dims = (896, 390, 255)
            is_free = make_3d(path, *dims, a.seed, a.density_sparse, wall=False)
            (s, g), = far_pairs(random.Random(a.seed), list(dims), is_free, 1, 0.3)
            del is_free
            query = ["--start", ",".join(map(str, s)), "--goal", ",".join(map(str, g))]
        else:
            path = os.path.join(ROOT, "tests", "data", "octomap", "freiburg1_360.bt")
            info = dsp_info(a.dsp, path, a.timeout)
            free = probe_free_cells(a, path, info.get("size", FREIBURG_SIZE), 400)
            if len(free) >= 2:  # the farthest apart pair of probed free cells
                s, g = max(((p, q) for i, p in enumerate(free) for q in free[i + 1:]),
                           key=lambda pq: math.dist(*pq))
            else:  # the probe did not run (too little memory): the pair it finds on 24 GB
                log("probing freiburg1_360.bt found no free cells; using the stored pair")
                s, g = FREIBURG_PAIR
            query = ["--start", ",".join(map(str, s)), "--goal", ",".join(map(str, g))]
        wait_for_dsp(a.dsp)
        info = dsp_info(a.dsp, path, a.timeout)
        log(f"[target {name}] dsp plan {' '.join(query)}")
        plan = dsp_plan(a.dsp, path, query + ["--max-time", str(a.max_time)], a.timeout)
        cells = math.prod(info["size"]) if "size" in info else None
        row = {"name": name, "target_mb": target_mb, "map": path, "info": info, "plan": plan,
               "cells": cells, "peak_rss_mb": plan["peak_rss_mb"]}
        if "error" in plan:
            msg = plan["error"].split(": ", 2)[-1].replace("|", "/")  # without "dsp: MAP: "
            row["result"] = ("refused: " if "--max-memory" in msg else "error: ") + msg
            row["pass"] = False
        else:
            row.update(summarize(plan, cells, a.base_mb))
            row["pass"] = plan["peak_rss_mb"] <= target_mb
        log(f"[target {name}] peak {plan['peak_rss_mb']:.1f} MB (target {target_mb:.0f} MB): "
            f"{'pass' if row['pass'] else 'FAIL'} {plan.get('error', '')}")
        if kind == "sparse3d" and not a.keep_maps:
            os.remove(path)
        rows.append(row)
    return rows


# ---------------------------------------------------------------- machine


def machine():
    m = {"nproc": len(os.sched_getaffinity(0)), "platform": platform.platform()}
    try:
        with open("/proc/cpuinfo") as f:
            names = re.findall(r"^model name\s*:\s*(.*)$", f.read(), re.M)
        m["cpu"] = names[0] if names else None
    except OSError:
        m["cpu"] = None
    try:
        with open("/proc/meminfo") as f:
            kb = int(re.search(r"MemTotal:\s*(\d+) kB", f.read()).group(1))
        m["ram_gb"] = kb / 1024 / 1024
    except (OSError, AttributeError):
        m["ram_gb"] = None
    return m


def git_info():
    def git(*args):
        r = subprocess.run(["git", "-C", ROOT] + list(args), capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else None
    dirty = git("status", "--porcelain", "--", "src", "include", "apps", "CMakeLists.txt")
    return {"commit": git("rev-parse", "HEAD"), "sources_dirty": bool(dirty)}


# ---------------------------------------------------------------- reporting


def fmt(v, spec, missing="–"):
    return missing if v is None else format(v, spec)


def series_table(rows):
    out = ["| map | cells | plan median ms | expansions median | Mexp/s | load s | build s "
           "| peak MB | bytes/cell | above base | dsp info estimate MB | statuses |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ms = r.get("plan_median_s")
        out.append(
            f"| {r['name']} | {r['cells']:,} | {fmt(ms and ms * 1e3, '.2f')} | "
            f"{fmt(r.get('expansions_median'), ',.0f')} | {fmt(r.get('mexp_per_s'), '.2f')} | "
            f"{fmt(r.get('load_s'), '.2f')} | {fmt(r.get('build_s'), '.2f')} | "
            f"{r['peak_rss_mb']:.1f} | {r['bytes_per_cell']:.1f} | "
            f"{fmt(r.get('bytes_per_cell_above_base'), '.1f')} | "
            f"{fmt(r['info'].get('estimate_mb'), '.1f')} | "
            f"{', '.join(f'{k} {v}' for k, v in r['statuses'].items())} |")
    return out


def slope_note(rows, label):
    """Log-log slopes between the two largest sizes and the marginal bytes per cell."""
    ok = [r for r in rows if r.get("plan_median_s")]
    if len(ok) < 2:
        return []
    a, b = ok[-2], ok[-1]
    lc = math.log(b["cells"] / a["cells"])
    t = math.log(b["plan_median_s"] / a["plan_median_s"]) / lc
    m = math.log(b["peak_rss_mb"] / a["peak_rss_mb"]) / lc
    marg = (b["peak_rss_mb"] - a["peak_rss_mb"]) * MIB / (b["cells"] - a["cells"])
    return [f"{label}: from {a['name']} to {b['name']}, plan time grows as cells^{t:.2f}, "
            f"peak memory as cells^{m:.2f}; marginal memory {marg:.1f} bytes per cell."]


def markdown(res):
    mach, g = res["machine"], res["git"]
    lines = ["# Scaling of `dsp plan`", "",
             f"`{res['command']}` — {res['date']}, commit {g['commit'][:12] if g['commit'] else '?'}"
             f"{' (sources modified)' if g['sources_dirty'] else ''}; {mach['nproc']} cores "
             f"({mach['cpu']}), {fmt(mach['ram_gb'], '.1f')} GB RAM; `{os.path.relpath(res['dsp'], ROOT)}` "
             f"built {res.get('dsp_mtime')}"
             f"{' (REBUILT during the run)' if res.get('dsp_rebuilt_during_run') else ''}.", "",
             f"Maps: fixed-seed scatter ({res['params']['density_2d']:.0%} of cells in 2D, "
             f"{res['params']['density_3d']:.0%} in 3D) plus walls with four gaps (three in 2D, "
             f"one in 3D); {res['params']['queries']} random free start/goal pairs per map at "
             f"least 0.6 of the diagonal apart; risk radius 2 (default costs). One `dsp plan` "
             f"process per map; peak = its ru_maxrss ({res.get('rss_method')}; MB = 2^20 bytes); load s = `dsp info` "
             f"wall time; build s = `dsp plan` wall time minus its queries' time_s; "
             f"Mexp/s = all expansions / all plan time; above base = (peak − "
             f"{fmt(res.get('base_rss_mb'), '.1f')} MB, the peak on an 8×8 map) / cells.", ""]
    for kind, title in (("2d", "2D (8-connected)"), ("3d", "3D (26-connected)")):
        rows = [r for r in res["series"] if r["kind"] == kind]
        if rows:
            lines += [f"## {title}", ""] + series_table(rows) + [""]
            lines += slope_note(rows, title) + [""]
    if res["targets"]:
        lines += ["## Memory targets (peak RSS of one `dsp plan` query)", "",
                  "| map | cells | dsp info estimate MB | target MB | measured peak MB "
                  "| plan ms | expansions | result |", "|---|---|---|---|---|---|---|---|"]
        for t in res["targets"]:
            ms = t.get("plan_median_s")
            result = t.get("result") or ("pass" if t["pass"] else "FAIL")
            lines.append(
                f"| {t['name']} | {fmt(t['cells'], ',')} | "
                f"{fmt(t['info'].get('estimate_mb'), '.1f')} | {t['target_mb']:.0f} | "
                f"{t['peak_rss_mb']:.1f} | {fmt(ms and ms * 1e3, '.1f')} | "
                f"{fmt(t.get('expansions_median'), ',.0f')} | {result} |")
        lines.append("")
    lines += ["![plan time and peak memory against cells](scaling.png)", ""]
    return "\n".join(lines)


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(11, 4.5))
    for kind, label, colour in (("2d", "2D", "tab:blue"), ("3d", "3D", "tab:orange")):
        rows = [r for r in res["series"] if r["kind"] == kind and r.get("plan_median_s")]
        if not rows:
            continue
        c = [r["cells"] for r in rows]
        ax_t.loglog(c, [r["plan_median_s"] * 1e3 for r in rows], "o-", color=colour,
                    label=f"{label} plan (median)")
        ax_t.loglog(c, [r["build_s"] * 1e3 for r in rows], "s--", color=colour, alpha=0.6,
                    label=f"{label} load + build")
        ax_m.loglog(c, [r["peak_rss_mb"] for r in rows], "o-", color=colour, label=f"{label} peak RSS")
    targets = [t for t in res["targets"] if t.get("cells")]
    if targets:
        ax_m.loglog([t["cells"] for t in targets], [t["peak_rss_mb"] for t in targets], "k^",
                    label="target rows, measured")
        ax_m.loglog([t["cells"] for t in targets], [t["target_mb"] for t in targets], "r_",
                    markersize=18, markeredgewidth=2, label="target rows, target")
        for t in targets:
            ax_m.annotate(t["name"].split(" (")[0].replace(" sparse scatter", ""),
                          (t["cells"], t["peak_rss_mb"]), textcoords="offset points",
                          xytext=(0, -12), ha="center", fontsize=7)
    allc = [r["cells"] for r in res["series"]] + [t["cells"] for t in targets]
    if allc:
        lo, hi = min(allc), max(allc)
        base = res.get("base_rss_mb") or 0.0
        xs = [lo * (hi / lo) ** (i / 50) for i in range(51)]
        # The reference line: the largest map's bytes per cell above the baseline (a search that
        # touches most of its map), measured, not assumed.
        largest = max(res["series"], key=lambda r: r["cells"], default=None)
        per_cell = largest["bytes_per_cell_above_base"] if largest else 0.0
        if per_cell > 0:
            ax_m.loglog(xs, [base + per_cell * x / MIB for x in xs], ":", color="grey",
                        label=f"{base:.0f} MB + {per_cell:.1f} bytes/cell")
    ax_t.set_xlabel("cells")
    ax_t.set_ylabel("ms")
    ax_t.set_title("time per query (median) and load + build")
    ax_m.set_xlabel("cells")
    ax_m.set_ylabel("MB (2^20 bytes)")
    ax_m.set_title("peak RSS of dsp plan")
    for ax in (ax_t, ax_m):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    g = res["git"]["commit"]
    fig.suptitle(f"dsp plan scaling — {res['machine']['nproc']} cores, commit "
                 f"{g[:10] if g else '?'}, {res['date']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def draw(res_path, res, png):
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        other = "/usr/bin/python3"
        if os.path.realpath(sys.executable) != os.path.realpath(other) and os.path.exists(other):
            log(f"no matplotlib here; plotting with {other}")
            subprocess.run([other, os.path.abspath(__file__), "--from-json", res_path,
                            "--plot", png, "--md", ""], check=True, stdout=subprocess.DEVNULL)
            return
        sys.exit("--plot needs matplotlib (apt-get install python3-matplotlib)")
    plot(res, png)
    log(f"wrote {png}")


# ---------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dsp", default=os.path.join(ROOT, "build", "dsp"))
    ap.add_argument("--out", help="JSON results (default docs/scaling.json; "
                                  "/tmp/scaling-quick.json with --quick)")
    ap.add_argument("--md", help="markdown table (default docs/scaling.md; "
                                 "/tmp/scaling-quick.md with --quick; '' for none)")
    ap.add_argument("--plot", help="PNG plot (needs matplotlib)")
    ap.add_argument("--quick", action="store_true", help="tiny sizes only, a smoke check")
    ap.add_argument("--from-json", help="no measuring: tables and plot from this results file")
    ap.add_argument("--sizes-2d", help="override the 2D sizes, e.g. 256,1024")
    ap.add_argument("--sizes-3d", help="override the 3D sizes, e.g. 32x32x16,128x128x32")
    ap.add_argument("--queries", type=int, default=5, help="queries per map")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--density-2d", type=float, default=0.10)
    ap.add_argument("--density-3d", type=float, default=0.10)
    ap.add_argument("--density-sparse", type=float, default=0.001,
                    help="scatter of the 896x390x255 target map")
    ap.add_argument("--max-time", type=float, default=60.0, help="dsp plan --max-time per query")
    ap.add_argument("--timeout", type=float, default=900.0, help="kill a dsp process after this")
    ap.add_argument("--max-memory", type=float,
                    help="pass --max-memory MB to dsp plan (default: dsp's own, 80%% of RAM)")
    ap.add_argument("--no-targets", action="store_true")
    ap.add_argument("--keep-maps", action="store_true", help="keep the generated maps")
    a = ap.parse_args()
    if a.out is None:
        a.out = "/tmp/scaling-quick.json" if a.quick else os.path.join(ROOT, "docs", "scaling.json")
    if a.md is None:
        a.md = "/tmp/scaling-quick.md" if a.quick else os.path.join(ROOT, "docs", "scaling.md")

    if a.from_json:
        with open(a.from_json) as f:
            res = json.load(f)
        if a.md:
            with open(a.md, "w") as f:
                f.write(markdown(res))
        if a.plot:
            draw(a.from_json, res, a.plot)
        else:
            print(markdown(res))
        return

    a.dsp = os.path.abspath(a.dsp)
    if a.max_memory:
        MAX_MEMORY[:] = ["--max-memory", str(a.max_memory)]
    wait_for_dsp(a.dsp)
    mtime_start = os.path.getmtime(a.dsp)
    a.tmp = tempfile.mkdtemp(prefix="scaling-")
    log(f"maps in {a.tmp}")
    t_start = time.time()
    sizes_2d = QUICK_2D if a.quick else SIZES_2D
    sizes_3d = QUICK_3D if a.quick else SIZES_3D
    if a.sizes_2d is not None:
        sizes_2d = [int(v) for v in a.sizes_2d.split(",") if v]
    if a.sizes_3d is not None:
        sizes_3d = [tuple(int(d) for d in v.split("x")) for v in a.sizes_3d.split(",") if v]
    try:
        a.base_mb = baseline_rss(a)
        log(f"baseline peak RSS {a.base_mb:.1f} MB")
        series = run_series(a, a.tmp, "2d", sizes_2d)
        series += run_series(a, a.tmp, "3d", sizes_3d)
        which = set() if a.no_targets else ({"free3d"} if a.quick else
                                            {"free3d", "sparse3d", "freiburg"})
        targets = run_targets(a, a.tmp, which)
    finally:
        if not a.keep_maps:
            shutil.rmtree(a.tmp, ignore_errors=True)
    argv = [os.path.relpath(sys.argv[0], ROOT) if os.path.exists(sys.argv[0]) else sys.argv[0]]
    res = {
        "command": "python3 " + " ".join(argv + sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M", time.localtime(t_start)),
        "total_s": time.time() - t_start,
        "dsp": a.dsp,
        "dsp_mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(mtime_start)),
        "dsp_rebuilt_during_run": os.path.getmtime(a.dsp) != mtime_start,
        "machine": machine(),
        "base_rss_mb": a.base_mb,
        "rss_method": rss_method(),
        "git": git_info(),
        "params": {"queries": a.queries, "seed": a.seed, "density_2d": a.density_2d,
                   "density_3d": a.density_3d, "density_sparse": a.density_sparse,
                   "risk_radius": 2, "max_time_s": a.max_time, "quick": a.quick},
        "series": series,
        "targets": targets,
    }
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1)
    log(f"wrote {a.out}")
    md = markdown(res)
    print(md)
    if a.md:
        with open(a.md, "w") as f:
            f.write(md)
        log(f"wrote {a.md}")
    if a.plot:
        draw(a.out, res, a.plot)
    # A smoke run (CI) must fail when a query did not plan or a memory target was missed.
    bad = [s["name"] for s in series if set(s.get("statuses") or {"none": 1}) != {"ok"}]
    bad += [t["name"] for t in targets if not t.get("pass")]
    if bad:
        log("failed: " + ", ".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
