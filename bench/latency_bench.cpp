// dsp_latency: first plans timed query by query against a textbook A*.
//
//   dsp_latency [--pairs N] [--seed S] [--only TEXT] [--quick] [--json FILE]
//               [--max-query-seconds S] [--runs R] [--repeat-below S] [--check-optimum K]
//               [--data DIR]
//
// Every shipped real map (tests/data: the OctoMaps, the ROS maps, the Warframe 3D maps and the
// Moving AI 2D maps), the default cost model (C_f = 1, C_u = 10000, r = 2, released formula).
// Per map: the map is read, the A* (bench/textbook_astar.hpp) precomputes its cost layer and one
// dsp::Planner gets set_map(), all outside the timing; then N seeded random pairs of free cells,
// each kept only when the A* finds a path (moves are symmetric, so the pair is mutually
// reachable). Each query runs the A* (search() timed) and then dsp (set_goal, a fresh search, and
// set_start untimed; plan() timed), interleaved query by query in one process. Aggregates are
// quantiles over the map's queries; ratios are taken per query (dsp time / A* time) and then their
// quantiles. A query whose two searches both take less than --repeat-below (50 ms) runs --runs
// (3) times, alternating, and each keeps its fastest run: on the shared 2-core machine a search of
// 0.05 ms sometimes measures 4-25 ms (the process was descheduled), noise that the target's 1 ms
// margin cannot absorb. The fixed queries of the repro (/work/shared/repro/plan-tail) run on
// freiburg1_360.bt and are reported apart.
//
// Only the public API is used (dsp/dsp.hpp, dsp::Planner, the dsp::io readers), so the program
// measures whatever the planner core becomes.
//
// --max-query-seconds S stops a dsp plan() after S seconds (a StopCondition): such a query counts
// as a failure to meet the target, at its time (>= S), and its cost is not compared.
// --check-optimum K first runs the A* with r = 0 on every K-th problem of the selected maps'
// Moving AI scenario files and compares its cost with the published optimum (the anchor must be
// right before it is fast); 0 skips it.
//
// Reproducing: a map's pairs depend only on --seed, the map's name and --pairs (and --quick), so
// `--only NAME` replays one map. Exit code: 0 when every compared cost matched (1e-9 relative) and
// the A* met every published optimum, 1 otherwise, 2 on a usage or data error. Progress goes to
// stderr, Markdown tables to stdout.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"
#include "quantile.hpp"
#include "textbook_astar.hpp"

namespace {

using dsp::bench::quantile;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// A map of the run: its name (the file name), path and scenario file (empty when none).
struct MapSpec {
  std::string name;
  std::string path;
  std::string scen;
};

/// The shipped real maps, in a fixed order: OctoMaps, ROS maps, Warframe 3D, Moving AI 2D (each
/// group sorted by file name). `quick` keeps the small ones.
std::vector<MapSpec> shipped_maps(const std::string& data, bool quick) {
  namespace fs = std::filesystem;
  std::vector<MapSpec> out;
  const auto group = [&](const std::string& dir, const std::string& ext, const std::string& scen) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(data + "/" + dir, ec))
      if (e.is_regular_file() && e.path().extension() == ext)
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& p : files) {
      const std::string s = p.string() + scen;
      out.push_back(
          {p.filename().string(), p.string(), !scen.empty() && fs::exists(s) ? s : std::string()});
    }
  };
  group("octomap", ".bt", "");
  group("rosmap", ".yaml", "");
  group("movingai/3d", ".3dmap", ".3dscen");
  group("movingai/2d", ".map", ".scen");
  if (quick) {
    // A few seconds in all: the small maps of each kind but the OctoMaps.
    const std::vector<std::string> keep = {"turtlebot3_world.yaml", "Simple.3dmap", "arena.map",
                                           "den201d.map", "lak303d.map"};
    std::erase_if(out, [&](const MapSpec& m) {
      return std::find(keep.begin(), keep.end(), m.name) == keep.end();
    });
  }
  return out;
}

/// The fixed queries of the repro (/work/shared/repro/plan-tail/README.md): freiburg1_360.bt.
struct FixedQuery {
  std::string map;
  dsp::Cell start, goal;
};
const std::vector<FixedQuery> kFixed = {
    {"freiburg1_360.bt", {162, 73, 187}, {125, 196, 25}},
    {"freiburg1_360.bt", {49, 317, 163}, {136, 132, 65}},
};

/// One query: both searches' outcomes.
struct Record {
  std::string map;
  bool fixed = false;
  bool three_d = false;
  dsp::Cell start, goal;
  double dsp_s = 0.0;
  std::uint64_t dsp_expansions = 0;
  dsp::Status dsp_status = dsp::Status::no_map;
  double dsp_cost = 0.0;
  double astar_s = 0.0;
  std::uint64_t astar_expansions = 0;
  bool astar_found = false;
  double astar_cost = 0.0;
  int runs = 0;  ///< timed runs of both searches; the times are each one's fastest

  [[nodiscard]] bool interrupted() const { return dsp_status == dsp::Status::interrupted; }
  /// Costs agree (both found, within 1e-9 relative, or neither found). Interrupted: not compared.
  [[nodiscard]] bool cost_match() const {
    if (interrupted())
      return true;
    const bool ok = dsp_status == dsp::Status::ok;
    if (ok != astar_found)
      return false;
    return !ok || dsp_cost == astar_cost ||
           std::abs(dsp_cost - astar_cost) <=
               1e-9 * std::max(std::abs(dsp_cost), std::abs(astar_cost));
  }
  [[nodiscard]] double ratio() const { return dsp_s / std::max(astar_s, 1e-9); }
  /// Slower than the target: dsp > A* + 1 ms (an interrupted query always is).
  [[nodiscard]] bool slow() const { return interrupted() || dsp_s > astar_s + 1e-3; }
};

std::string cell_text(const dsp::Cell& c, bool three_d) {
  return three_d ? std::to_string(c.x) + "," + std::to_string(c.y) + "," + std::to_string(c.z)
                 : std::to_string(c.x) + "," + std::to_string(c.y);
}

/// How a query is timed.
struct Timing {
  double cap_s = 0.0;  ///< stop dsp's plan() after this many seconds; 0: never
  /// A query whose two times are both below `repeat_below_s` runs `runs` times in all (the A*
  /// and dsp alternating) and keeps each one's fastest run: a descheduled process on the shared
  /// machine adds 4-25 ms to a 0.05 ms search, which is noise against the 1 ms margin.
  int runs = 3;
  double repeat_below_s = 0.05;
};

/// Runs the A* (timed), then, when `dsp_always` or the A* found a path, dsp's fresh first plan
/// (plan() timed; stopped after the cap), repeated as `timing` says.
Record run_query(const std::string& map, dsp::Planner& planner, dsp::bench::TextbookAStar& astar,
                 const dsp::Cell& start, const dsp::Cell& goal, const Timing& timing,
                 bool dsp_always) {
  Record r;
  r.map = map;
  r.three_d = !planner.grid().geometry().is_2d();
  r.start = start;
  r.goal = goal;
  for (int run = 0; run < std::max(1, timing.runs); ++run) {
    auto t0 = Clock::now();
    const dsp::bench::AStarResult a = astar.search(start, goal);
    const double astar_s = seconds_since(t0);
    if (run == 0) {
      r.astar_found = a.found;
      r.astar_cost = a.cost;
      r.astar_expansions = a.expansions;
      r.astar_s = astar_s;
      if (!a.found && !dsp_always)
        return r;
    }
    r.astar_s = std::min(r.astar_s, astar_s);
    planner.set_goal(goal);  // resets the search: a first plan
    planner.set_start(start);
    Clock::time_point deadline{};
    dsp::StopCondition stop;
    if (timing.cap_s > 0)
      stop = [&deadline] { return Clock::now() > deadline; };
    t0 = Clock::now();
    deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(timing.cap_s));
    const dsp::PlanResult p = planner.plan(stop);
    const double dsp_s = seconds_since(t0);
    if (run == 0) {
      r.dsp_s = dsp_s;
      r.dsp_status = p.status;
      r.dsp_cost = p.cost;
      r.dsp_expansions = p.stats.expansions;
    }
    r.dsp_s = std::min(r.dsp_s, dsp_s);
    r.runs = run + 1;
    if (r.interrupted() || r.dsp_s >= timing.repeat_below_s || r.astar_s >= timing.repeat_below_s)
      break;
  }
  return r;
}

/// The planner's race settings (--first-alone, --forward-weight, --no-forward): the defaults
/// unless given, so that the benchmark can measure the settings it chose them by.
dsp::RaceOptions g_race;

/// What a map's run gives.
struct MapRun {
  std::string name;
  std::size_t cells = 0;
  double load_s = 0.0, set_map_s = 0.0, astar_setup_s = 0.0;
  std::size_t unreachable = 0;  ///< random pairs dropped: the A* found no path
  std::size_t drawn_short = 0;  ///< pairs asked for but not found reachable in the attempts
  std::vector<Record> random, fixed;
};

/// The map's own seed: --seed mixed with the map's name (FNV-1a), so --only replays a map.
std::uint64_t map_seed(std::uint64_t seed, const std::string& name) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char ch : name) {
    h ^= static_cast<unsigned char>(ch);
    h *= 1099511628211ull;
  }
  return h ^ (seed * 0x9E3779B97F4A7C15ull);
}

/// Reads `m`, builds the A* and the planner, runs `pairs` random queries and the fixed ones.
/// Returns false (with a message on stderr) when the map cannot be read or installed.
bool run_map(const MapSpec& m, std::size_t pairs, std::uint64_t seed, const Timing& timing,
             bool quick, MapRun& out) {
  out.name = m.name;
  auto t0 = Clock::now();
  auto read = dsp::io::read_map(m.path);
  if (!read) {
    std::fprintf(stderr, "dsp_latency: %s\n", read.error().c_str());
    return false;
  }
  out.load_s = seconds_since(t0);
  dsp::OccupancyGrid grid = std::move(read.value());
  out.cells = grid.size();
  const dsp::CostParams params;  // C_f = 1, C_u = 10000, r = 2, released
  t0 = Clock::now();
  dsp::bench::TextbookAStar astar(grid, params);
  out.astar_setup_s = seconds_since(t0);
  std::vector<std::uint32_t> free_cells;
  for (std::size_t i = 0; i < grid.size(); ++i)
    if (grid[i] == dsp::CellState::free)
      free_cells.push_back(static_cast<std::uint32_t>(i));
  const dsp::GridGeometry geo = grid.geometry();
  dsp::Planner planner;
  t0 = Clock::now();
  if (planner.set_map(std::move(grid), params) != dsp::Status::ok) {
    std::fprintf(stderr, "dsp_latency: %s: set_map failed\n", m.name.c_str());
    return false;
  }
  out.set_map_s = seconds_since(t0);
  if (planner.set_race_options(g_race) != dsp::Status::ok) {
    std::fprintf(stderr, "dsp_latency: invalid race options\n");
    return false;
  }
  if (free_cells.size() < 2) {
    std::fprintf(stderr, "dsp_latency: %s: fewer than two free cells\n", m.name.c_str());
    return false;
  }
  std::mt19937_64 rng(map_seed(seed, m.name));
  std::uniform_int_distribution<std::size_t> pick(0, free_cells.size() - 1);
  const std::size_t max_attempts = 20 * pairs + 100;
  for (std::size_t attempt = 0; out.random.size() < pairs && attempt < max_attempts; ++attempt) {
    const dsp::Cell s = geo.cell(free_cells[pick(rng)]);
    const dsp::Cell g = geo.cell(free_cells[pick(rng)]);
    if (s == g)
      continue;
    std::fprintf(stderr, "\r  %s: query %zu/%zu   ", m.name.c_str(), out.random.size() + 1, pairs);
    Record r = run_query(m.name, planner, astar, s, g, timing, false);
    if (!r.astar_found) {
      ++out.unreachable;
      continue;
    }
    out.random.push_back(std::move(r));
  }
  out.drawn_short = pairs - out.random.size();
  if (!quick)
    for (const FixedQuery& f : kFixed)
      if (f.map == m.name && geo.contains(f.start) && geo.contains(f.goal)) {
        std::fprintf(stderr, "\r  %s: fixed query %s -> %s   ", m.name.c_str(),
                     cell_text(f.start, true).c_str(), cell_text(f.goal, true).c_str());
        out.fixed.push_back(run_query(m.name, planner, astar, f.start, f.goal, timing, true));
      }
  std::fprintf(stderr, "\r  %s: %zu queries done                              \n", m.name.c_str(),
               out.random.size() + out.fixed.size());
  return true;
}

/// The A* with r = 0 against the published optima of every `every`-th problem of a scenario
/// file (tolerance 1e-3 relative, as tests/integration/movingai_benchmark_test.cpp). Returns the
/// number of problems checked; adds the failures to `off`.
std::size_t check_optimum(const MapSpec& m, std::size_t every, std::vector<std::string>& off) {
  auto map = dsp::io::read_map(m.path);
  auto scen = dsp::io::read_scenario(m.scen);
  if (!map || !scen) {
    off.push_back(m.name + ": " + (!map ? map.error() : scen.error()));
    return 0;
  }
  dsp::CostParams params;
  params.risk_radius_cells = 0;
  dsp::bench::TextbookAStar astar(map.value(), params);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < scen.value().size(); i += every) {
    const dsp::io::Query& q = scen.value()[i];
    if (!q.optimal_length)
      continue;
    const dsp::bench::AStarResult a = astar.search(q.start, q.goal);
    ++checked;
    const double opt = *q.optimal_length;
    if (!a.found || std::abs(a.cost - opt) > 1e-3 * std::max(1.0, opt)) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s problem %zu: A* %s %.6f, published %.6f", m.name.c_str(),
                    i, a.found ? "cost" : "no path", a.cost, opt);
      off.push_back(buf);
    }
  }
  return checked;
}

// ---- report ----------------------------------------------------------------------------------

std::string count_text(std::size_t n) {
  char buf[32];
  if (n >= 1000000)
    std::snprintf(buf, sizeof buf, "%.1f M", static_cast<double>(n) / 1e6);
  else if (n >= 1000)
    std::snprintf(buf, sizeof buf, "%.0f k", static_cast<double>(n) / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%zu", n);
  return buf;
}

/// Milliseconds with 3 significant digits (at least 0.001).
std::string ms_text(double s) {
  const double ms = 1e3 * s;
  char buf[32];
  if (ms >= 100)
    std::snprintf(buf, sizeof buf, "%.0f", ms);
  else if (ms >= 10)
    std::snprintf(buf, sizeof buf, "%.1f", ms);
  else if (ms >= 1)
    std::snprintf(buf, sizeof buf, "%.2f", ms);
  else
    std::snprintf(buf, sizeof buf, "%.3f", ms);
  return buf;
}

std::string ratio_text(double r) {
  char buf[32];
  if (r >= 100)
    std::snprintf(buf, sizeof buf, "%.0f", r);
  else if (r >= 10)
    std::snprintf(buf, sizeof buf, "%.1f", r);
  else
    std::snprintf(buf, sizeof buf, "%.2f", r);
  return buf;
}

/// One row of the per-map table over `rs`.
void print_row(const std::string& label, const std::string& cells, const std::vector<Record>& rs) {
  std::vector<double> dsp_s, astar_s, ratio;
  std::size_t slow = 0, interrupted = 0, mismatches = 0;
  for (const Record& r : rs) {
    dsp_s.push_back(r.dsp_s);
    astar_s.push_back(r.astar_s);
    ratio.push_back(r.ratio());
    slow += r.slow();
    interrupted += r.interrupted();
    mismatches += !r.cost_match();
  }
  std::string costs = mismatches == 0 ? "all equal" : std::to_string(mismatches) + " MISMATCHED";
  if (interrupted != 0)
    costs += " (" + std::to_string(interrupted) + " interrupted, not compared)";
  std::printf("| %s | %s | %zu | %s | %s | %s | %s | %s | %s | %s | %s | %s | %zu | %zu | %s |\n",
              label.c_str(), cells.c_str(), rs.size(), ms_text(quantile(dsp_s, 0.5)).c_str(),
              ms_text(quantile(dsp_s, 0.95)).c_str(), ms_text(quantile(dsp_s, 0.99)).c_str(),
              ms_text(quantile(dsp_s, 1.0)).c_str(), ms_text(quantile(astar_s, 0.5)).c_str(),
              ratio_text(quantile(ratio, 0.5)).c_str(), ratio_text(quantile(ratio, 0.95)).c_str(),
              ratio_text(quantile(ratio, 0.99)).c_str(), ratio_text(quantile(ratio, 1.0)).c_str(),
              slow, interrupted, costs.c_str());
}

void print_query_row(const Record& r, bool with_cost) {
  std::string dsp_ms = ms_text(r.dsp_s);
  if (r.interrupted())
    dsp_ms = "≥ " + dsp_ms + " (interrupted)";
  std::printf("| %s | %s -> %s | %s | %llu | %s | %llu | %s |", r.map.c_str(),
              cell_text(r.start, r.three_d).c_str(), cell_text(r.goal, r.three_d).c_str(),
              dsp_ms.c_str(), static_cast<unsigned long long>(r.dsp_expansions),
              ms_text(r.astar_s).c_str(), static_cast<unsigned long long>(r.astar_expansions),
              ratio_text(r.ratio()).c_str());
  if (with_cost) {
    if (r.interrupted())
      std::printf(" not compared (A* %.6g) |", r.astar_cost);
    else
      std::printf(" %s (%.6g) |", r.cost_match() ? "equal" : "MISMATCH", r.dsp_cost);
  }
  std::printf("\n");
}

nlohmann::ordered_json record_json(const Record& r) {
  const auto cell = [&](const dsp::Cell& c) {
    return r.three_d ? nlohmann::ordered_json::array({c.x, c.y, c.z})
                     : nlohmann::ordered_json::array({c.x, c.y});
  };
  nlohmann::ordered_json j;
  j["map"] = r.map;
  j["fixed"] = r.fixed;
  j["start"] = cell(r.start);
  j["goal"] = cell(r.goal);
  j["dsp_s"] = r.dsp_s;
  j["dsp_expansions"] = r.dsp_expansions;
  j["dsp_status"] = std::string(dsp::to_string(r.dsp_status));
  j["astar_s"] = r.astar_s;
  j["astar_expansions"] = r.astar_expansions;
  j["dsp_cost"] = r.dsp_status == dsp::Status::ok ? nlohmann::ordered_json(r.dsp_cost) : nullptr;
  j["astar_cost"] = r.astar_found ? nlohmann::ordered_json(r.astar_cost) : nullptr;
  j["runs"] = r.runs;
  j["cost_match"] =
      r.interrupted() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.cost_match());
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dsp_latency: first plans timed query by query against a textbook A*"};
  std::size_t pairs = 50, optimum_every = 10;
  std::uint64_t seed = 1;
  std::string only, json_path, data = DSP_TEST_DATA_DIR;
  bool quick = false;
  Timing timing;
  app.add_option("--pairs", pairs, "random reachable pairs per map (--quick: 8 unless given)")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the random pairs")->capture_default_str();
  app.add_option("--only", only, "only the maps whose name contains TEXT");
  app.add_flag("--quick", quick, "a few pairs on the small maps only (CI's smoke run)");
  app.add_option("--json", json_path, "also write one record per query to FILE");
  app.add_option("--max-query-seconds", timing.cap_s,
                 "stop a dsp plan after S seconds (counted as slow, cost not compared); 0: never")
      ->capture_default_str();
  app.add_option("--runs", timing.runs,
                 "timed runs of a query whose two searches both take less than --repeat-below "
                 "(each keeps its fastest)")
      ->capture_default_str();
  app.add_option("--repeat-below", timing.repeat_below_s, "seconds; see --runs")
      ->capture_default_str();
  app.add_option("--check-optimum", optimum_every,
                 "check the A* (r = 0) against the published optima of every K-th scenario "
                 "problem of the selected maps first; 0: skip")
      ->capture_default_str();
  app.add_option("--data", data, "the test data directory")->capture_default_str();
  bool no_forward = false;
  app.add_option("--first-alone", g_race.first_alone_expansions,
                 "RaceOptions: expansions of the backward search before the forward search joins")
      ->capture_default_str();
  app.add_option("--forward-weight", g_race.forward_weight,
                 "RaceOptions: the forward search's share of the work")
      ->capture_default_str();
  app.add_flag("--no-forward", no_forward, "RaceOptions: no forward search (the backward alone)");
  app.add_flag("--parallel", g_race.parallel,
               "RaceOptions: the racing searches on threads of their own");
  CLI11_PARSE(app, argc, argv);
  g_race.forward_search = !no_forward;
  if (quick && app.count("--pairs") == 0)
    pairs = 8;
  const double cap_s = timing.cap_s;
  if (cap_s < 0) {
    std::fprintf(stderr, "dsp_latency: --max-query-seconds must be >= 0\n");
    return 2;
  }

  std::vector<MapSpec> maps = shipped_maps(data, quick);
  std::erase_if(maps, [&](const MapSpec& m) { return m.name.find(only) == std::string::npos; });
  if (maps.empty()) {
    std::fprintf(stderr, "dsp_latency: no map in %s matches '%s'\n", data.c_str(), only.c_str());
    return 2;
  }
  const auto t_start = Clock::now();

  // The anchor first: the A* must find the published optima.
  std::size_t optimum_checked = 0;
  std::vector<std::string> optimum_off;
  if (optimum_every > 0)
    for (const MapSpec& m : maps)
      if (!m.scen.empty()) {
        std::fprintf(stderr, "A* against the published optima: %s\n", m.name.c_str());
        optimum_checked += check_optimum(m, optimum_every, optimum_off);
      }

  std::vector<MapRun> runs;
  for (std::size_t k = 0; k < maps.size(); ++k) {
    std::fprintf(stderr, "[%zu/%zu] %s\n", k + 1, maps.size(), maps[k].name.c_str());
    MapRun run;
    if (!run_map(maps[k], pairs, seed, timing, quick, run))
      return 2;
    for (Record& r : run.fixed)
      r.fixed = true;
    runs.push_back(std::move(run));
  }
  const double wall_s = seconds_since(t_start);
  char cap_buf[32];
  std::snprintf(cap_buf, sizeof cap_buf, "%g s", cap_s);
  const std::string cap_text = cap_s > 0 ? cap_buf : "nothing";

  std::printf(
      "dsp_latency%s: seed %llu, %zu reachable random pairs per map, dsp plan() capped at %s, "
      "queries whose two searches take < %g ms timed as the best of %d runs each, C_f = 1, "
      "C_u = 10000, r = 2 (released); %.0f s\n\n",
      quick ? " --quick" : "", static_cast<unsigned long long>(seed), pairs, cap_text.c_str(),
      1e3 * timing.repeat_below_s, std::max(1, timing.runs), wall_s);
  std::printf(
      "| map | cells | queries | dsp median ms | p95 | p99 | worst | A\\* median ms | dsp/A\\* "
      "median | p95 | p99 | worst | dsp > A\\* + 1 ms | interrupted | costs |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<Record> all;
  std::size_t mismatches = 0;
  for (const MapRun& run : runs) {
    print_row(run.name, count_text(run.cells), run.random);
    all.insert(all.end(), run.random.begin(), run.random.end());
    for (const Record& r : run.random)
      mismatches += !r.cost_match();
    for (const Record& r : run.fixed)
      mismatches += !r.cost_match();
  }
  if (runs.size() > 1)
    print_row("all maps", "", all);

  std::printf(
      "\nThe 3 worst queries of each map (largest dsp time - A\\* time):\n\n"
      "| map | start -> goal | dsp ms | dsp expansions | A\\* ms | A\\* expansions | dsp/A\\* |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const MapRun& run : runs) {
    std::vector<Record> rs = run.random;
    std::sort(rs.begin(), rs.end(), [](const Record& a, const Record& b) {
      return a.dsp_s - a.astar_s > b.dsp_s - b.astar_s;
    });
    for (std::size_t i = 0; i < std::min<std::size_t>(3, rs.size()); ++i)
      print_query_row(rs[i], false);
  }

  bool any_fixed = false;
  for (const MapRun& run : runs)
    any_fixed = any_fixed || !run.fixed.empty();
  if (any_fixed) {
    std::printf(
        "\nFixed queries (two queries that once flooded, /work/shared/repro/plan-tail):\n\n"
        "| map | start -> goal | dsp ms | dsp expansions | A\\* ms | A\\* expansions | dsp/A\\* | "
        "cost |\n|---|---|---|---|---|---|---|---|\n");
    for (const MapRun& run : runs)
      for (const Record& r : run.fixed)
        print_query_row(r, true);
  }

  std::printf(
      "\nSet-up per map (outside the timing): read s, set_map s (dsp's grid + risk), the A\\*'s "
      "cost layer s, random pairs dropped because the A\\* found no path:\n\n"
      "| map | read s | set_map s | A\\* cost layer s | unreachable pairs dropped |\n"
      "|---|---|---|---|---|\n");
  for (const MapRun& run : runs) {
    const std::string short_of = run.drawn_short == 0
                                     ? std::string()
                                     : " (and " + std::to_string(run.drawn_short) +
                                           " pairs short of --pairs: attempts exhausted)";
    std::printf("| %s | %.3f | %.3f | %.3f | %zu%s |\n", run.name.c_str(), run.load_s,
                run.set_map_s, run.astar_setup_s, run.unreachable, short_of.c_str());
  }
  std::printf("\n");
  if (optimum_every > 0)
    std::printf(
        "The A\\* (r = 0) against the published optima, 1 scenario problem in %zu: %zu checked, "
        "%zu off (1e-3 relative)\n",
        optimum_every, optimum_checked, optimum_off.size());
  for (const std::string& s : optimum_off)
    std::printf("- OPTIMUM: %s\n", s.c_str());
  if (mismatches != 0)
    std::printf("COST MISMATCHES: %zu (dsp against the A*, 1e-9 relative)\n", mismatches);

  if (!json_path.empty()) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const MapRun& run : runs) {
      for (const Record& r : run.random)
        j.push_back(record_json(r));
      for (const Record& r : run.fixed)
        j.push_back(record_json(r));
    }
    std::ofstream out(json_path);
    out << j.dump(1) << '\n';
    if (!out) {
      std::fprintf(stderr, "dsp_latency: cannot write %s\n", json_path.c_str());
      return 2;
    }
  }
  return mismatches == 0 && optimum_off.empty() ? 0 : 1;
}
