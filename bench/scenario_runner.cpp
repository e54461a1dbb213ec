// dsp_scenarios: the scenario runner. Runs the Moving AI 2D and Warframe 3D scenarios, OctoMap
// files and update batches, and prints per map: load, cost-layer (grid + risk) and plan times
// (median and 95th percentile), expansions per second, the ratio against a textbook A* on the same
// queries, incremental replan against a fresh search after a batch of changed cells across the
// path, and peak memory. Each map runs in a child process, so its peak memory is its own.
//
//   dsp_scenarios [--suite quick|full] [--only TEXT] [--json FILE] [--data DIR]
//
// --only runs the entries whose name contains TEXT.
//
// Progress goes to stderr; the table to stdout; --json writes one object per map.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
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

struct Entry {
  std::string name;
  std::string map;   ///< relative to the data directory
  std::string scen;  ///< empty: `random_queries` random pairs of free cells
  std::size_t every = 1;
  std::size_t random_queries = 0;
  std::int32_t risk_radius = 2;
  std::size_t replans = 10;  ///< the last (longest) queries also get update batches
};

std::vector<Entry> suite(const std::string& name) {
  if (name == "quick") {
    return {{"arena (2D, 49x49)", "movingai/2d/arena.map", "movingai/2d/arena.map.scen", 10},
            {"Simple (3D)", "movingai/3d/Simple.3dmap", "movingai/3d/Simple.3dmap.3dscen", 500}};
  }
  return {
      {"random512-10-0", "movingai/2d/random512-10-0.map", "movingai/2d/random512-10-0.map.scen",
       8},
      {"random512-10-0 r=0", "movingai/2d/random512-10-0.map",
       "movingai/2d/random512-10-0.map.scen", 8, 0, 0},
      {"maze512-1-0", "movingai/2d/maze512-1-0.map", "movingai/2d/maze512-1-0.map.scen", 120},
      {"Berlin_0_256", "movingai/2d/Berlin_0_256.map", "movingai/2d/Berlin_0_256.map.scen", 8},
      {"lak303d", "movingai/2d/lak303d.map", "movingai/2d/lak303d.map.scen", 4},
      {"Simple (3D)", "movingai/3d/Simple.3dmap", "movingai/3d/Simple.3dmap.3dscen", 50},
      {"Complex (3D)", "movingai/3d/Complex.3dmap", "movingai/3d/Complex.3dmap.3dscen", 200},
      {"Complex (3D) r=0", "movingai/3d/Complex.3dmap", "movingai/3d/Complex.3dmap.3dscen", 200, 0,
       0},
      {"geb079.bt (OctoMap)", "octomap/geb079.bt", "", 1, 6},
      {"freiburg1_360.bt (OctoMap)", "octomap/freiburg1_360.bt", "", 1, 2, 2, 1},
  };
}

/// Free cell pairs, deterministic.
std::vector<dsp::io::Query> random_queries(const dsp::OccupancyGrid& grid, std::size_t n) {
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < grid.size(); ++i)
    if (grid[i] == dsp::CellState::free)
      free.push_back(i);
  std::vector<dsp::io::Query> out;
  if (free.size() < 2)
    return out;
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, free.size() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    dsp::io::Query q;
    q.start = grid.geometry().cell(free[pick(rng)]);
    q.goal = grid.geometry().cell(free[pick(rng)]);
    q.three_d = !grid.geometry().is_2d();
    out.push_back(q);
  }
  return out;
}

/// Where along the path an update batch lands: "near" is where a robot's sensor sees changes, a
/// tenth of the way along (at least 4 cells ahead of the start); "mid" is the middle of the path.
enum class Where { near, mid };

/// About 30 cells in a ball (29 in a disc of radius 3 in 2D, 33 in a ball of radius 2 in 3D)
/// around a cell of `path`, start and goal excluded.
std::vector<dsp::CellUpdate> clump(const std::vector<dsp::Cell>& path, const dsp::GridGeometry& g,
                                   dsp::CellState s, Where where) {
  std::vector<dsp::CellUpdate> out;
  const std::size_t at =
      where == Where::mid ? path.size() / 2
                          : std::min(path.size() / 2, std::max<std::size_t>(4, path.size() / 10));
  const dsp::Cell c = path[at];
  const std::int32_t r = g.is_2d() ? 3 : 2;
  for (std::int32_t dz = g.is_2d() ? 0 : -r; dz <= (g.is_2d() ? 0 : r); ++dz)
    for (std::int32_t dy = -r; dy <= r; ++dy)
      for (std::int32_t dx = -r; dx <= r; ++dx) {
        const dsp::Cell v{c.x + dx, c.y + dy, c.z + dz};
        if (dx * dx + dy * dy + dz * dz > (g.is_2d() ? 9 : 4) || !g.contains(v) ||
            v == path.front() || v == path.back())
          continue;
        out.push_back({v, s});
      }
  return out;
}

/// Runs one map; returns its JSON object (peak memory added by the parent).
nlohmann::ordered_json run_entry(const Entry& e, const std::string& data) {
  nlohmann::ordered_json j;
  j["map"] = e.name;
  auto t0 = Clock::now();
  auto map = dsp::io::read_map(data + "/" + e.map);
  if (!map) {
    j["error"] = map.error();
    return j;
  }
  j["load_s"] = seconds_since(t0);
  j["cells"] = map.value().size();
  std::vector<dsp::io::Query> queries;
  if (!e.scen.empty()) {
    auto read = dsp::io::read_scenario(data + "/" + e.scen);
    if (!read) {
      j["error"] = read.error();
      return j;
    }
    for (std::size_t i = 0; i < read.value().size(); i += e.every)
      queries.push_back(read.value()[i]);
  } else {
    queries = random_queries(map.value(), e.random_queries);
  }
  dsp::CostParams params;
  params.risk_radius_cells = e.risk_radius;
  j["risk_radius"] = e.risk_radius;
  dsp::Planner planner;
  t0 = Clock::now();
  if (planner.set_map(map.value(), params) != dsp::Status::ok) {
    j["error"] = "set_map failed";
    return j;
  }
  j["grid_and_risk_s"] = seconds_since(t0);

  std::vector<double> plan_s, astar_s;
  std::uint64_t expansions = 0, mismatches = 0;
  double search_s = 0.0;
  dsp::bench::TextbookAStar astar(map.value(), params);
  std::vector<double> replan_s[2], fresh_s[2];
  for (std::size_t i = 0; i < queries.size(); ++i) {
    if (i % 16 == 0)
      std::fprintf(stderr, "\r  %s: query %zu/%zu   ", e.name.c_str(), i, queries.size());
    const dsp::io::Query& q = queries[i];
    planner.set_goal(q.goal);  // a fresh search
    const dsp::PlanResult r = planner.plan(q.start, q.goal);
    plan_s.push_back(r.stats.elapsed_s);
    expansions += r.stats.expansions;
    search_s += r.stats.elapsed_s;
    t0 = Clock::now();
    const dsp::bench::AStarResult a = astar.search(q.start, q.goal);
    astar_s.push_back(seconds_since(t0));
    if (a.found != r.ok() || (r.ok() && std::abs(a.cost - r.cost) > 1e-9 * std::max(1.0, a.cost)))
      ++mismatches;
    if (i + e.replans >= queries.size() && r.ok() && r.cells.size() > 8) {
      // A batch of about 30 cells across the path, near the robot and in the middle: the
      // incremental replan against a fresh search on the changed map; then the cells are
      // restored and the search is made fresh again.
      for (const Where where : {Where::near, Where::mid}) {
        const auto block = clump(r.cells, map.value().geometry(), dsp::CellState::occupied, where);
        std::vector<dsp::CellUpdate> restore;
        for (const dsp::CellUpdate& u : block)
          restore.push_back({u.cell, planner.grid().at(u.cell)});
        planner.update_cells(block);
        const dsp::PlanResult inc = planner.plan();
        planner.set_goal(q.goal);
        const dsp::PlanResult fresh = planner.plan();
        if (inc.status != fresh.status ||
            (inc.ok() && std::abs(inc.cost - fresh.cost) > 1e-9 * fresh.cost))
          ++mismatches;
        replan_s[static_cast<int>(where)].push_back(inc.stats.elapsed_s);
        fresh_s[static_cast<int>(where)].push_back(fresh.stats.elapsed_s);
        planner.update_cells(restore);
        planner.set_goal(q.goal);
        (void)planner.plan();
      }
    }
  }
  std::fprintf(stderr, "\r  %s: %zu queries done          \n", e.name.c_str(), queries.size());
  j["queries"] = queries.size();
  j["plan_median_s"] = quantile(plan_s, 0.5);
  j["plan_p95_s"] = quantile(plan_s, 0.95);
  j["expansions_per_s"] = search_s > 0 ? static_cast<double>(expansions) / search_s : 0.0;
  j["astar_median_s"] = quantile(astar_s, 0.5);
  j["astar_over_dsp"] =
      quantile(plan_s, 0.5) > 0 ? quantile(astar_s, 0.5) / quantile(plan_s, 0.5) : 0.0;
  j["replans"] = replan_s[0].size();
  j["replan_near_median_s"] = quantile(replan_s[0], 0.5);
  j["fresh_near_median_s"] = quantile(fresh_s[0], 0.5);
  j["replan_mid_median_s"] = quantile(replan_s[1], 0.5);
  j["fresh_mid_median_s"] = quantile(fresh_s[1], 0.5);
  j["cost_mismatches"] = mismatches;
  j["planner_bytes"] = planner.memory_bytes();
  return j;
}

/// Runs `e` in a child process; adds its peak resident memory.
nlohmann::ordered_json run_isolated(const Entry& e, const std::string& data) {
  int fds[2];
  if (::pipe(fds) != 0)
    return run_entry(e, data);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const std::string out = run_entry(e, data).dump();
    const ssize_t written = ::write(fds[1], out.data(), out.size());
    ::_exit(written == static_cast<ssize_t>(out.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;)
    text.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  struct rusage usage {};
  ::wait4(pid, &status, 0, &usage);
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(text);
  } catch (const std::exception&) {
    j["map"] = e.name;
    j["error"] = "the child process failed (status " + std::to_string(status) + ")";
  }
  j["peak_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  std::string suite_name = "full", json_path, data = DSP_TEST_DATA_DIR, only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--suite" || a == "--json" || a == "--data" || a == "--only") && i + 1 < argc) {
      (a == "--suite"  ? suite_name
       : a == "--json" ? json_path
       : a == "--only" ? only
                       : data) = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: dsp_scenarios [--suite quick|full] [--only TEXT] [--json FILE] "
                   "[--data DIR]\n");
      return 2;
    }
  }
  if (suite_name != "quick" && suite_name != "full") {
    std::fprintf(stderr, "dsp_scenarios: --suite: expected 'quick' or 'full'\n");
    return 2;
  }
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  std::vector<Entry> entries = suite(suite_name);
  std::erase_if(entries, [&](const Entry& e) { return e.name.find(only) == std::string::npos; });
  if (entries.empty()) {
    std::fprintf(stderr, "dsp_scenarios: --only '%s' matches no entry of the suite\n",
                 only.c_str());
    return 2;
  }
  for (std::size_t k = 0; k < entries.size(); ++k) {
    std::fprintf(stderr, "[%zu/%zu] %s\n", k + 1, entries.size(), entries[k].name.c_str());
    all.push_back(run_isolated(entries[k], data));
  }
  std::printf(
      "| map | cells | r | load s | grid+risk s | queries | plan median ms | p95 ms | "
      "Mexp/s | A* median ms | A*/dsp | replans | near: replan / fresh ms | mid: replan / fresh "
      "ms | peak MB | cost mismatches |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int failures = 0;
  for (const auto& j : all) {
    if (j.contains("error")) {
      std::printf("| %s | error: %s |\n", j["map"].get<std::string>().c_str(),
                  j["error"].get<std::string>().c_str());
      ++failures;
      continue;
    }
    std::printf(
        "| %s | %zu | %d | %.3f | %.3f | %zu | %.3f | %.3f | %.2f | %.3f | %.2f | %zu | %.3f / "
        "%.3f | %.3f / %.3f | %.0f | %llu |\n",
        j["map"].get<std::string>().c_str(), j["cells"].get<std::size_t>(),
        j["risk_radius"].get<int>(), j["load_s"].get<double>(), j["grid_and_risk_s"].get<double>(),
        j["queries"].get<std::size_t>(), 1e3 * j["plan_median_s"].get<double>(),
        1e3 * j["plan_p95_s"].get<double>(), j["expansions_per_s"].get<double>() / 1e6,
        1e3 * j["astar_median_s"].get<double>(), j["astar_over_dsp"].get<double>(),
        j["replans"].get<std::size_t>(), 1e3 * j["replan_near_median_s"].get<double>(),
        1e3 * j["fresh_near_median_s"].get<double>(), 1e3 * j["replan_mid_median_s"].get<double>(),
        1e3 * j["fresh_mid_median_s"].get<double>(), j["peak_rss_mb"].get<double>(),
        static_cast<unsigned long long>(j["cost_mismatches"].get<std::uint64_t>()));
    failures += j["cost_mismatches"].get<std::uint64_t>() != 0;
  }
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << all.dump(2) << '\n';
    if (!out) {
      std::fprintf(stderr, "dsp_scenarios: cannot write %s\n", json_path.c_str());
      return 2;
    }
  }
  return failures == 0 ? 0 : 1;
}
