#!/usr/bin/env python3
"""Mine-scale maps: `dsp info`, `dsp plan` on synthetic mines, 0.4 to 0.1 m.

Generates the mines of bench/mine_gen.cpp (dsp_mine_gen) as OctoMap .bt files at 0.4, 0.2 and
0.1 m, cached under build/mines/ (made again when the generator is newer or its arguments
differ). `--layout` picks the mine: `lattice` (the default; 500 m x 500 m x 30 m, two levels of
straight 4 m drifts over a grid of junctions, shafts, unseen wall patches, a frontier; files
mine_R.*), `irregular` (three levels of winding drifts off a spiral decline, ramps, branches,
cross-cuts, dead ends, plugs of unknown cells across drifts on the routes, a frontier; files
irregular_R.*) or `both`. Then, for each layout, resolution and binary, one process at a time:

  1. `dsp info --map M`: the read (dsp's "read in ... ms"), its cell counts (checked against the
     generator's), the planner's memory estimate;
  2. `dsp plan --map M --queries Q --output json`: the generator's first plans across the mine
     (lattice: four across both levels and through shafts and a goal in unknown space past the
     frontier; irregular: across the three levels, along the middle one, to a dead end behind two
     plugs of unknown cells, past the frontier);
  3. `dsp plan --map M --queries R --updates U --output json`: the first query's robot, replanned
     after each batch of changes near it (a wall patch seen, a boulder, a rockfall, cleared).

Every process runs under `/usr/bin/time -v` (wall time, peak RSS; a fork helper measures the same
when it is missing). "set-up" is the plan process's wall time minus its searches' time_s: process
start, read, the planner's grid and cost layer, output. A map the binary refuses (e.g. 0.1 m
today: more cells than a grid indexes) is a result, its message recorded as the status.

Per layout, three tables (maps and processes, first plans, replans), then one row per plan of
every process ("every plan"): what its JSON line says but its arrays (status, cost, length,
expansions, time, safety_restarts, fresh_wins, and any field the build adds, e.g. the bound's
bound_*), with "path cells" (the path's moves: cells - 1) and expansions per path cell.

`--compare PATH2` runs a second binary (e.g. the dense build of an earlier commit) on the same
files in the same run, right after the first on each map, and adds a row of ratios (dsp /
compare: below 1 means --dsp is faster or smaller) and checks that both find the same cost for
every query and stage. `--quick` is a tiny mine of each layout at two resolutions (a few
seconds): the smoke run ctest runs, which fails when a count differs from the generator's, a
query finds no path or a process fails; times are never checked. `--determinism` (ctest too)
only runs the generator: each layout's quick mine twice, the same bytes, and another seed,
another map.

Examples:
  /usr/bin/python3 scripts/mine_bench.py --quick
  /usr/bin/python3 scripts/mine_bench.py --resolutions 0.4,0.2,0.1 --json build/mines/run.json
  /usr/bin/python3 scripts/mine_bench.py --layout irregular --resolutions 0.4,0.2
  /usr/bin/python3 scripts/mine_bench.py --dsp build/dsp --compare /tmp/dense-22e97d6/dsp
"""
import argparse
import hashlib
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
MIB = 1024.0 * 1024.0
TIME = "/usr/bin/time"

# The generator's arguments beyond --resolution, per layout: the mine (its defaults), or a
# tiny one.
LAYOUTS = ("lattice", "irregular")
FULL_MINE = {"lattice": [], "irregular": ["--layout", "irregular"]}
QUICK_MINE = {
    "lattice": ["--box", "100,100,24", "--spacing", "30", "--margin", "20", "--jitter", "4",
                "--shafts", "2"],
    "irregular": ["--layout", "irregular", "--box", "160,120,30", "--margin", "16",
                  "--decline-radius", "10", "--branches", "4", "--cross-cuts", "2",
                  "--grade", "0.25"],
}
FULL_RESOLUTIONS = [0.4, 0.2, 0.1]
QUICK_RESOLUTIONS = [0.8, 0.4]

# Short names of the generator's queries, per layout (its .json has the long ones).
QUERY_NAMES = {
    "lattice": ["robot to far corner", "upper level", "lower to upper", "upper to lower",
                "goal in unknown"],
    "irregular": ["robot to upper far corner", "middle level", "lowest to upper",
                  "behind two plugs", "goal in unknown"],
}

# What `dsp plan --output json` reports per plan beyond these is listed too, as it comes (e.g. the
# bound's bound_* fields, where the build has them); arrays are left out, an object's scalars
# come as object_field.
PLAN_SKIP = {"cells", "points", "smoothed", "start", "goal"}
PLAN_SHOWN = ["query", "stage", "status", "cost", "length", "length_m", "path_cells",
              "expansions", "expansions_per_path_cell", "time_s", "update_time_s",
              "safety_restarts", "fresh_wins", "optimal"]


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- measuring

# Without /usr/bin/time: a small process forks the child and reports its ru_maxrss (a child of
# this script would carry this script's own high-water RSS into its ru_maxrss; scripts/scaling.py).
RSS_HELPER = r"""
import os, sys, time
t0 = time.monotonic()
pid = os.fork()
if pid == 0:
    try:
        os.execv(sys.argv[2], sys.argv[2:])
    finally:
        os._exit(127)
_, status, ru = os.wait4(pid, 0)
code = os.waitstatus_to_exitcode(status)
with open(sys.argv[1], "w") as f:
    f.write(f"Maximum resident set size (kbytes): {ru.ru_maxrss}\n"
            f"User time (seconds): {ru.ru_utime}\nSystem time (seconds): {ru.ru_stime}\n"
            f"Elapsed (wall clock) time (h:mm:ss or m:ss): 0:{time.monotonic() - t0:.2f}\n"
            f"Exit status: {code}\n")
sys.exit(code if code >= 0 else 128 - code)
"""


def parse_elapsed(text):
    """'1:02:03.4' or '2:03.45' -> seconds."""
    s = 0.0
    for part in text.split(":"):
        s = s * 60 + float(part)
    return s


def run_measured(cmd, timeout_s):
    """Runs cmd under /usr/bin/time -v; returns rc, wall s, peak RSS MB, stdout, stderr."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, \
            tempfile.NamedTemporaryFile("r", prefix="mine-bench-time-") as tv:
        if os.access(TIME, os.X_OK):
            wrapped = [TIME, "-v", "-o", tv.name] + cmd
        else:
            wrapped = [sys.executable, "-S", "-E", "-c", RSS_HELPER, tv.name] + cmd
        t0 = time.perf_counter()
        p = subprocess.Popen(wrapped, stdout=out, stderr=err, start_new_session=True)
        try:
            p.wait(timeout=timeout_s)
            killed = False
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, 9)
            p.wait()
            killed = True
        outer_wall = time.perf_counter() - t0
        report = tv.read()
        out.seek(0)
        err.seek(0)
        stdout = out.read().decode(errors="replace")
        stderr = err.read().decode(errors="replace").strip()
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", report)
    rss_mb = int(m.group(1)) / 1024.0 if m else None
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([0-9:.]+)", report)
    wall = parse_elapsed(m.group(1)) if m else outer_wall
    m = re.search(r"Exit status: (-?\d+)", report)
    rc = int(m.group(1)) if m else p.returncode
    cpu = [re.search(rf"{k} time \(seconds\): ([0-9.]+)", report) for k in ("User", "System")]
    cpu_s = sum(float(c.group(1)) for c in cpu) if all(cpu) else None
    return {"cmd": " ".join(cmd), "rc": rc, "killed": killed, "wall_s": wall, "cpu_s": cpu_s,
            "peak_rss_mb": rss_mb, "stdout": stdout, "stderr": stderr}


def mem_available_mb():
    try:
        with open("/proc/meminfo") as f:
            return int(re.search(r"MemAvailable:\s*(\d+) kB", f.read()).group(1)) / 1024.0
    except (OSError, AttributeError):
        return None


def error_text(r, map_path=None):
    if r["killed"]:
        return "killed after the timeout"
    text = r["stderr"].splitlines()[-1] if r["stderr"] else f"exit status {r['rc']}"
    if map_path:  # "dsp: /long/path/mine_0.1.bt: ..." -> "mine_0.1.bt: ..."
        text = text.replace("dsp: " + map_path, os.path.basename(map_path))
    return text.replace("|", "/")


# ---------------------------------------------------------------- the mine


def mine_args(a, layout):
    return (QUICK_MINE if a.quick else FULL_MINE)[layout]


def generate(a, layout, res):
    """The mine of `layout` at `res` metres, cached: its manifest (the generator's JSON)."""
    os.makedirs(a.cache, exist_ok=True)
    tag = ("quick_" if a.quick else "") + f"{res:g}"
    prefix = os.path.join(a.cache, ("mine" if layout == "lattice" else layout) + f"_{tag}")
    args = ["--resolution", f"{res:g}", "--out", prefix] + mine_args(a, layout)
    manifest = prefix + ".json"
    stamp = prefix + ".args"
    fresh = (os.path.exists(manifest) and os.path.exists(stamp) and not a.regenerate
             and os.path.getmtime(manifest) >= os.path.getmtime(a.gen))
    if fresh:
        with open(stamp) as f:
            fresh = f.read() == " ".join(args)
    if not fresh:
        log(f"[{layout} {res:g} m] generating: {os.path.basename(a.gen)} {' '.join(args)}")
        r = subprocess.run([a.gen] + args, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"{a.gen} failed: {r.stderr.strip()}")
        log(r.stdout.strip())
        with open(stamp, "w") as f:
            f.write(" ".join(args))
    with open(manifest) as f:
        m = json.load(f)
    m["generator_args"] = args
    m["layout"] = layout
    return m


def check_determinism(a, layouts):
    """The generator twice with the same arguments (the quick mines at 0.8 m, into the same
    prefix): the same bytes in every file (the .json but its timings); seed 2: another map."""
    failures = []

    def digests(prefix, args):
        r = subprocess.run([a.gen] + args, capture_output=True, text=True)
        if r.returncode != 0:
            failures.append(f"{' '.join(args)}: {r.stderr.strip()}")
            return {}
        out = {}
        for ext in (".bt", ".queries", ".robot.queries", ".updates"):
            with open(prefix + ext, "rb") as f:
                out[ext] = hashlib.sha256(f.read()).hexdigest()
        with open(prefix + ".json") as f:
            j = json.load(f)
        for k in ("generate_s", "classify_s"):
            j.pop(k, None)
        out[".json"] = hashlib.sha256(json.dumps(j, sort_keys=True).encode()).hexdigest()
        return out

    with tempfile.TemporaryDirectory(prefix="mine-determinism-") as d:
        for layout in layouts:
            prefix = os.path.join(d, layout)
            args = ["--resolution", "0.8", "--out", prefix] + QUICK_MINE[layout]
            first, again = digests(prefix, args), digests(prefix, args)
            other = digests(prefix, args + ["--seed", "2"])
            if not first or not again or not other:
                continue
            differ = [ext for ext in first if first[ext] != again[ext]]
            log(f"[{layout}] same seed twice: " +
                ("the same bytes" if not differ else "differ in " + ", ".join(differ)) +
                f" (.bt sha256 {first['.bt'][:16]}); seed 2: " +
                ("another map" if other[".bt"] != first[".bt"] else "the same map"))
            if differ:
                failures.append(f"{layout}: the same arguments twice differ in "
                                f"{', '.join(differ)}")
            if other[".bt"] == first[".bt"]:
                failures.append(f"{layout}: seeds 1 and 2 give the same map")
    return failures


# ---------------------------------------------------------------- one binary on one mine


def plan_lines(stdout):
    """Every plan's JSON line but its arrays, with path_cells (moves: cells - 1) and expansions
    per path cell added."""
    out = []
    for line in stdout.splitlines():
        if line.strip().startswith("{"):
            d = json.loads(line)
            x = {}
            for k, v in d.items():
                if k in PLAN_SKIP or isinstance(v, list):
                    continue
                if isinstance(v, dict):  # e.g. {"bound": {"memory_bytes": ...}}: bound_memory_bytes
                    x.update({f"{k}_{kk}": vv for kk, vv in v.items()
                              if not isinstance(vv, (list, dict))})
                else:
                    x[k] = v
            cells = d.get("cells")
            x["path_cells"] = len(cells) - 1 if cells else None
            x["expansions_per_path_cell"] = (x["expansions"] / x["path_cells"]
                                             if x["path_cells"] and x.get("expansions")
                                             is not None else None)
            for k in ("stage", "update_time_s"):
                x.setdefault(k, None)
            out.append(x)
    return out


def measure(a, dsp, mine):
    files = mine["files"]
    row = {"binary": dsp}
    info = run_measured([dsp, "info", "--map", files["map"]], a.timeout)
    row["info"] = {k: info[k] for k in ("cmd", "rc", "wall_s", "cpu_s", "peak_rss_mb")}
    if info["rc"] != 0:
        row["info"]["error"] = error_text(info, files["map"])
    else:
        text = info["stdout"]
        m = re.search(r"read in ([0-9.]+) ms", text)
        row["info"]["read_ms"] = float(m.group(1)) if m else None
        m = re.search(r"cells: (\d+) free, (\d+) unknown, (\d+) occupied", text)
        if m:
            row["info"]["free"], row["info"]["unknown"], row["info"]["occupied"] = \
                map(int, m.groups())
        m = re.search(r"takes about ([0-9.]+) MB", text)
        row["info"]["estimate_mb"] = float(m.group(1)) if m else None

    # The machine is shared: do not start a run that cannot fit (dsp's own bound is 80% of RAM).
    estimate = row["info"].get("estimate_mb")
    # Set-up alone: the robot's start to the cell next to it (read, grid and cost layer, a
    # search of a few cells), so that set-up memory and search memory can be told apart.
    s0 = mine["queries"][0]["start"]
    setup_queries = os.path.join(a.cache, os.path.basename(files["map"]) + ".setup.queries")
    with open(setup_queries, "w") as f:
        f.write("# the robot's start to the next cell: set-up alone\n" +
                " ".join(map(str, s0 + [s0[0] + 1] + s0[1:])) + "\n")
    runs = [("setup", ["--queries", setup_queries], 2.5),
            ("plan", ["--queries", files["queries"]], 2.5)]
    if not a.no_updates:
        runs.append(("updates", ["--queries", files["robot_queries"],
                                 "--updates", files["updates"]], 3.5))
    for name, args, factor in runs:
        need = estimate * 1e6 / MIB * factor if estimate else 0.0
        avail = mem_available_mb()
        if need and avail is not None and need > avail and not a.force:
            row[name] = {"rc": None, "error": f"skipped: needs about {need:.0f} MB, "
                                              f"{avail:.0f} MB available (--force runs it)"}
            log(f"  {name}: {row[name]['error']}")
            continue
        log(f"  dsp plan ({name}) ...")
        r = run_measured([dsp, "plan", "--map", files["map"], "--output", "json"] + args,
                         a.timeout)
        res = {k: r[k] for k in ("cmd", "rc", "wall_s", "cpu_s", "peak_rss_mb")}
        res["lines"] = plan_lines(r["stdout"])
        if r["rc"] != 0:
            res["error"] = error_text(r, files["map"])
        else:
            res["search_s"] = sum(x["time_s"] or 0.0 for x in res["lines"])
            res["setup_s"] = res["wall_s"] - res["search_s"] - sum(
                x["update_time_s"] or 0.0 for x in res["lines"])
        row[name] = res
    return row


def cost_differences(mine, rows):
    """With --compare: every query and stage must cost the same in both binaries."""
    out = []
    for part in ("plan", "updates"):
        got = []
        for row in rows:
            res = row.get(part) or {}
            got.append({(x["query"], x.get("stage")): (x["status"], x["cost"])
                        for x in res.get("lines", [])} if res.get("rc") == 0 else None)
        if len(got) < 2 or None in got:
            continue
        for key, (status, cost) in got[0].items():
            other = got[1].get(key)
            if other is None or other[0] != status or (
                    cost is not None and other[1] is not None and
                    abs(cost - other[1]) > 1e-9 * max(1.0, abs(cost))):
                out.append(f"{part}: query {key[0]} stage {key[1]}: {status} {cost} against "
                           f"{other}")
    return out


def status_of(row):
    errors = {}
    for part in ("info", "setup", "plan", "updates"):
        e = row.get(part, {}).get("error")
        if e:
            errors.setdefault(e, []).append(part)
    if not errors:
        return "ok"
    return "; ".join(f"{', '.join(parts)}: {e}" for e, parts in errors.items())


def problems(mine, row):
    """What the smoke run fails on: counts that differ, queries without a path, crashes."""
    out = []
    info = row["info"]
    if "free" in info and (info["free"], info["occupied"]) != (mine["free"], mine["occupied"]):
        out.append(f"dsp info counts {info['free']} free / {info['occupied']} occupied, the "
                   f"generator {mine['free']} / {mine['occupied']}")
    for part in ("setup", "plan", "updates"):
        res = row.get(part)
        if not res or res.get("rc") is None:
            continue
        if res["rc"] != 0:
            out.append(f"{part}: {res.get('error')}")
        for x in res["lines"]:
            if x["status"] != "ok":
                out.append(f"{part}: query {x['query']} stage {x.get('stage')}: {x['status']}")
    return out


# ---------------------------------------------------------------- tables


def fnum(v, spec):
    return "–" if v is None else format(v, spec)


def mega(n):
    if n is None:
        return "–"
    return (f"{n / 1e9:.2f} G" if n >= 1e9 else f"{n / 1e6:.2f} M" if n >= 1e6 else
            f"{n / 1e3:.0f} k" if n >= 1e4 else f"{n:,}")


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def cell_ratio(v):
    return "–" if v is None else f"×{v:.2f}"


def first_plan(res, q):
    if not res or "lines" not in res:
        return None
    for x in res["lines"]:
        if x["query"] == q and (x.get("stage") in (None, 0)):
            return x
    return None


def layout_tables(names, mines, query_names):
    """The three tables of one layout's mines: maps and processes, first plans, replans."""
    out = []
    # 1. maps and processes
    def ok(res):
        return res if res and res.get("rc") == 0 else {}

    def cols(row):
        """The numbers of table 1, in its column order (None when not measured)."""
        info, setup, plan = ok(row["info"]), ok(row.get("setup")), ok(row.get("plan"))
        return [info.get("read_ms"), info.get("peak_rss_mb"), setup.get("wall_s"),
                setup.get("cpu_s"), setup.get("peak_rss_mb"), plan.get("wall_s"),
                plan.get("cpu_s"), plan.get("search_s"), plan.get("peak_rss_mb")]

    specs = [(",.0f", " ms"), (",.0f", " MB"), (".2f", " s"), (".2f", " s"), (",.0f", " MB"),
             (".2f", " s"), (".2f", " s"), (".2f", " s"), (",.0f", " MB")]
    out.append("| resolution | binary | cells in box | mapped free / occupied | file | read "
               "(`dsp info`) | `dsp info` peak | set-up alone | its CPU | its peak | `dsp plan`, "
               "5 queries | its CPU | searches | peak memory | status |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for entry in mines:
        mine = entry["mine"]
        rows = entry["rows"]
        res_m = f"{mine['params']['resolution_m']:g} m"
        for i, row in enumerate(rows):
            nums = " | ".join("–" if v is None else format(v, f) + u
                              for v, (f, u) in zip(cols(row), specs))
            out.append(f"| {res_m} | {names[i]} | {mega(mine['cells_in_box'])} | "
                       f"{mega(mine['free'])} / {mega(mine['occupied'])} | "
                       f"{mine['file_bytes'] / 1e6:.2f} MB | {nums} | {status_of(row)} |")
        if len(rows) == 2:
            nums = " | ".join(cell_ratio(ratio(x, y)) for x, y in zip(cols(rows[0]),
                                                                   cols(rows[1])))
            out.append(f"| {res_m} | {names[0]} / {names[1]} | | | | {nums} | |")
    out.append("")
    # 2. first plans: time / expansions per query
    nq = max((len(e["mine"]["queries"]) for e in mines), default=0)
    out.append("| resolution | binary | " + " | ".join(
        f"{i + 1}: {query_names[i] if i < len(query_names) else ''}" for i in range(nq)) + " |")
    out.append("|---|---|" + "---|" * nq)
    for entry in mines:
        mine, rows = entry["mine"], entry["rows"]
        firsts = [[first_plan(row.get("plan"), q) for q in range(nq)] for row in rows]
        for i, row in enumerate(rows):
            cells = []
            for x in firsts[i]:
                cells.append("–" if x is None else
                             (f"{x['time_s']:.2f} s, {mega(x['expansions'])}" +
                              ("" if x["status"] == "ok" else f" ({x['status']})")))
            out.append(f"| {mine['params']['resolution_m']:g} m | {names[i]} | " +
                       " | ".join(cells) + " |")
        if len(rows) == 2:
            cells = [cell_ratio(ratio(x and x["time_s"], y and y["time_s"]))
                     for x, y in zip(*firsts)]
            out.append(f"| {mine['params']['resolution_m']:g} m | {names[0]} / {names[1]} | " +
                       " | ".join(cells) + " |")
    out.append("")
    # 3. replans after the updates near the robot (query 1)
    nb = max((len(e["mine"].get("updates", [])) for e in mines), default=0)
    out.append("| resolution | binary | process | its CPU | peak memory | first plan | " +
               " | ".join(f"batch {b + 1}: update + replan" for b in range(nb)) + " |")
    out.append("|---|---|---|---|---|---|" + "---|" * nb)
    for entry in mines:
        mine, rows = entry["mine"], entry["rows"]
        stages_all = []
        for i, row in enumerate(rows):
            up = row.get("updates") or {}
            lines = {x["stage"]: x for x in up.get("lines", [])}
            stages = [lines.get(s) for s in range(nb + 1)]
            stages_all.append(stages)
            cells = []
            for s, x in enumerate(stages):
                if x is None:
                    cells.append("–")
                elif s == 0:
                    cells.append(f"{x['time_s']:.2f} s, {mega(x['expansions'])}")
                else:
                    cells.append(f"{(x['update_time_s'] or 0) * 1e3:.1f} + "
                                 f"{x['time_s'] * 1e3:.1f} ms, {mega(x['expansions'])}" +
                                 ("" if x["status"] == "ok" else f" ({x['status']})"))
            done = up.get("rc") == 0
            out.append(f"| {mine['params']['resolution_m']:g} m | {names[i]} | "
                       f"{fnum(up.get('wall_s') if done else None, '.1f')} s | "
                       f"{fnum(up.get('cpu_s') if done else None, '.1f')} s | "
                       f"{fnum(up.get('peak_rss_mb') if done else None, ',.0f')} MB | " +
                       " | ".join(cells) + " |")
        if len(rows) == 2:
            ua, ub = rows[0].get("updates") or {}, rows[1].get("updates") or {}
            done = ua.get("rc") == 0 and ub.get("rc") == 0
            cells = [cell_ratio(ratio(x and x["time_s"], y and y["time_s"]))
                     for x, y in zip(*stages_all)]
            whole = [cell_ratio(ratio(ua.get(k), ub.get(k)) if done else None)
                     for k in ("wall_s", "cpu_s", "peak_rss_mb")]
            out.append(f"| {mine['params']['resolution_m']:g} m | {names[0]} / {names[1]} | " +
                       " | ".join(whole + cells) + " |")
    return out


def fvalue(v):
    """A per-plan value as it comes: integers with separators, floats to 4 significant digits."""
    if v is None:
        return "–"
    if isinstance(v, bool) or isinstance(v, str):
        return str(v)
    if isinstance(v, int):
        return f"{v:,}"
    return f"{v:.4g}" if abs(v) < 1e3 else f"{v:,.0f}"


def plan_table(run):
    """Every plan of every process, one row each: what the plan's JSON line says (its arrays
    left out), the path's moves and the expansions per path move."""
    lines = [(entry, i, part, x) for entry in run["mines"] for i, row in enumerate(entry["rows"])
             for part in ("plan", "updates") for x in (row.get(part) or {}).get("lines", [])]
    extra = sorted({k for *_, x in lines for k in x} - set(PLAN_SHOWN))
    shown = [k for k in PLAN_SHOWN if any(x.get(k) is not None for *_, x in lines)] + extra
    heads = {"path_cells": "path cells", "expansions_per_path_cell": "expansions / path cell",
             "time_s": "plan ms", "update_time_s": "update ms", "length": "length (cells)"}
    out = ["| layout | resolution | binary | run | " +
           " | ".join(heads.get(k, k) for k in shown) + " |",
           "|---|---|---|---|" + "---|" * len(shown)]
    for entry, i, part, x in lines:
        mine = entry["mine"]
        vals = []
        for k in shown:
            v = x.get(k)
            if k == "query" and v is not None:
                names = QUERY_NAMES.get(mine["layout"], [])
                v = f"{v + 1}: {names[v]}" if v < len(names) else str(v + 1)
            elif k == "expansions_per_path_cell" and v is not None:
                v = round(v)
            elif k in ("time_s", "update_time_s") and v is not None:
                v = f"{v * 1e3:.2f}"
            vals.append(fvalue(v))
        out.append(f"| {mine['layout']} | {mine['params']['resolution_m']:g} m | "
                   f"{run['names'][i]} | {part} | " + " | ".join(vals) + " |")
    return out


def markdown(run):
    out = []
    for layout in LAYOUTS:
        mines = [e for e in run["mines"] if e["mine"]["layout"] == layout]
        if mines:
            out += [f"### {layout} mine", ""] + layout_tables(run["names"], mines,
                                                              QUERY_NAMES[layout]) + [""]
    out += ["### every plan", ""] + plan_table(run)
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- main


def git_commit():
    r = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                       text=True)
    return r.stdout.strip() if r.returncode == 0 else None


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dsp", default=os.path.join(ROOT, "build", "dsp"), help="the dsp binary")
    ap.add_argument("--compare", help="a second dsp binary, run on the same files in the same run")
    ap.add_argument("--names", help="labels of the two binaries, NEW,OLD (default: their paths)")
    ap.add_argument("--gen", default=os.path.join(ROOT, "build", "bench", "dsp_mine_gen"),
                    help="the generator (dsp_mine_gen)")
    ap.add_argument("--resolutions", help="metres, comma-separated (default 0.4,0.2,0.1; "
                                          "--quick: 0.8,0.4)")
    ap.add_argument("--layout", choices=LAYOUTS + ("both",),
                    help="the generator's layout: lattice, irregular or both (default lattice; "
                         "--quick: both)")
    ap.add_argument("--quick", action="store_true", help="a tiny mine: the smoke run")
    ap.add_argument("--determinism", action="store_true",
                    help="only check that the generator gives the same bytes for the same "
                         "arguments (each layout's quick mine, twice) and another map for "
                         "another seed; --dsp is not run")
    ap.add_argument("--cache", help="where the mines are kept (default build/mines)")
    ap.add_argument("--regenerate", action="store_true", help="make the mines again")
    ap.add_argument("--no-updates", action="store_true", help="skip the --updates runs")
    ap.add_argument("--force", action="store_true",
                    help="run even when the memory estimate exceeds MemAvailable")
    ap.add_argument("--timeout", type=float, default=1800.0, help="kill a process after S s")
    ap.add_argument("--json", help="write every measurement here")
    ap.add_argument("--md", help="write the tables here too")
    a = ap.parse_args()
    a.cache = os.path.abspath(a.cache or os.path.join(ROOT, "build", "mines"))
    a.gen = os.path.abspath(a.gen)
    layouts = (LAYOUTS if (a.layout or ("both" if a.quick else "lattice")) == "both" else
               (a.layout or "lattice",))
    if a.determinism:
        if not os.access(a.gen, os.X_OK):
            sys.exit(f"{a.gen}: not an executable (cmake --build build --target dsp_mine_gen)")
        failures = check_determinism(a, layouts if a.layout else LAYOUTS)
        if failures:
            log("failed:\n  " + "\n  ".join(failures))
            sys.exit(1)
        return
    binaries = [os.path.abspath(a.dsp)] + ([os.path.abspath(a.compare)] if a.compare else [])
    for b in binaries + [a.gen]:
        if not os.access(b, os.X_OK):
            sys.exit(f"{b}: not an executable (build it: cmake --build build -j2 --target dsp "
                     f"dsp_mine_gen)")
    names = a.names.split(",") if a.names else [
        os.path.relpath(b, ROOT) if b.startswith(ROOT + os.sep) else b for b in binaries]
    if len(names) != len(binaries):
        sys.exit("--names: one label per binary")
    resolutions = ([float(v) for v in a.resolutions.split(",") if v] if a.resolutions else
                   QUICK_RESOLUTIONS if a.quick else FULL_RESOLUTIONS)

    run = {"names": names, "binaries": binaries, "commit": git_commit(),
           "machine": {"platform": platform.platform(), "nproc": os.cpu_count(),
                       "loadavg_start": os.getloadavg()},
           "date": time.strftime("%Y-%m-%d %H:%M:%S"), "mines": []}
    failures = []
    for layout in layouts:
        for res in resolutions:
            mine = generate(a, layout, res)
            entry = {"mine": mine, "rows": []}
            at = f"{layout} {res:g} m"
            for name, dsp in zip(names, binaries):
                log(f"[{at}] {name}")
                row = measure(a, dsp, mine)
                entry["rows"].append(row)
                log(f"  {status_of(row)}; plan "
                    f"{fnum(row.get('plan', {}).get('wall_s'), '.1f')} s, peak "
                    f"{fnum(row.get('plan', {}).get('peak_rss_mb'), ',.0f')} MB")
                if a.quick:
                    failures += [f"{at}, {name}: {p}" for p in problems(mine, row)]
                else:  # a refusal is a result; a wrong count is not
                    failures += [f"{at}, {name}: {p}" for p in problems(mine, row)
                                 if p.startswith("dsp info counts")]
            failures += [f"{at}: {p}" for p in cost_differences(mine, entry["rows"])]
            run["mines"].append(entry)
    run["machine"]["loadavg_end"] = os.getloadavg()
    table = markdown(run)
    print(table)
    if a.md:
        with open(a.md, "w") as f:
            f.write(table)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(run, f, indent=1)
    if failures:
        log("failed:\n  " + "\n  ".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main()
