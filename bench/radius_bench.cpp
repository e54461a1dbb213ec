// The robot radius's price at set-up: Planner::set_map (the cost layer's build: codes, risk and,
// with a radius, the blocked zone) on one map with robot radius 0 and with a radius of --cells
// cells, interleaved run by run so that both see the same machine load; the medians and their
// ratio, and the cost layer's bytes (Planner::memory_bytes) of each. Wall time and the thread's
// CPU time (less sensitive to other processes on a shared machine). The grid is copied outside
// the timing.
//
//   dsp_radius_bench --map tests/data/octomap/freiburg1_360.bt [--cells 3] [--runs 5]
//                    [--only 0|1 (one case alone, e.g. under perf stat)]
//   dsp_radius_bench --map FILE --check N [--cells C] [--scen FILE]
//     instead: N queries (the Moving AI scenario's, else random pairs of cells that are not
//     occupied, seeded) planned with the radius against a fresh planner without one on
//     blocked_grid(map) (the dilated map); every cost must be equal (exit status 1 otherwise),
//     an end in the clearance being start/goal_occupied on the dilated map.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"
#include "dsp/planner.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The check mode (see the file comment).
int check_queries(const dsp::OccupancyGrid& grid, const dsp::CostParams& with, int n,
                  const std::string& scen) {
  std::vector<std::pair<dsp::Cell, dsp::Cell>> queries;
  if (!scen.empty()) {
    auto read = dsp::io::read_scenario(scen);
    if (!read) {
      std::fprintf(stderr, "dsp_radius_bench: %s\n", read.error().c_str());
      return 2;
    }
    const std::vector<dsp::io::Query>& all = read.value();
    const std::size_t every = std::max<std::size_t>(1, all.size() / static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < all.size(); i += every)
      queries.emplace_back(all[i].start, all[i].goal);
  } else {
    const dsp::GridGeometry& g = grid.geometry();
    std::uint64_t state = 12345;
    const auto next = [&](std::int32_t m) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return static_cast<std::int32_t>((state >> 33) % static_cast<std::uint64_t>(m));
    };
    const auto cell = [&] {
      for (;;) {
        const dsp::Cell c{next(g.size_x), next(g.size_y), next(g.size_z)};
        if (grid.at(c) == dsp::CellState::free)
          return c;
      }
    };
    for (int i = 0; i < n; ++i)
      queries.emplace_back(cell(), cell());
  }
  dsp::Planner a, b;
  dsp::CostParams none = with;
  none.robot_radius_m = 0.0;
  if (a.set_map(grid, with) != dsp::Status::ok ||
      b.set_map(dsp::blocked_grid(grid, with.robot_radius_m), none) != dsp::Status::ok) {
    std::fprintf(stderr, "dsp_radius_bench: set_map failed\n");
    return 2;
  }
  std::size_t ok = 0, clear = 0, none_found = 0, bad = 0;
  for (const auto& [s, t] : queries) {
    const dsp::PlanResult ra = a.plan(s, t);
    const dsp::PlanResult rb = b.plan(s, t);
    dsp::Status expect = rb.status;
    if (expect == dsp::Status::start_occupied && grid.at(s) != dsp::CellState::occupied)
      expect = dsp::Status::start_in_clearance;
    if (expect == dsp::Status::goal_occupied && grid.at(t) != dsp::CellState::occupied)
      expect = dsp::Status::goal_in_clearance;
    const bool same = ra.status == expect && (!ra.ok() || ra.cost == rb.cost);
    if (!same) {
      ++bad;
      std::fprintf(
          stderr, "query (%d,%d,%d) -> (%d,%d,%d): %s %.17g vs fresh on the dilated map %s %.17g\n",
          s.x, s.y, s.z, t.x, t.y, t.z, std::string(dsp::to_string(ra.status)).c_str(), ra.cost,
          std::string(dsp::to_string(rb.status)).c_str(), rb.cost);
    }
    if (ra.ok())
      ++ok;
    else if (ra.status == dsp::Status::no_path)
      ++none_found;
    else
      ++clear;
  }
  std::printf(
      "%zu queries, robot radius %g m: %zu paths, %zu no path, %zu ends in the clearance; "
      "%zu differ from a fresh search on the dilated map\n",
      queries.size(), with.robot_radius_m, ok, none_found, clear, bad);
  return bad == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map;
  double cells = 3.0;
  int runs = 5;
  int only = -1;  // --only 0 or 1: that case alone (for perf stat)
  int check = 0;
  std::string scen;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--map")
      map = argv[i + 1];
    else if (flag == "--cells")
      cells = std::atof(argv[i + 1]);
    else if (flag == "--runs")
      runs = std::atoi(argv[i + 1]);
    else if (flag == "--only")
      only = std::atoi(argv[i + 1]);
    else if (flag == "--check")
      check = std::atoi(argv[i + 1]);
    else if (flag == "--scen")
      scen = argv[i + 1];
  }
  if (map.empty() || runs < 1 || !(cells >= 0.0)) {
    std::fprintf(stderr,
                 "usage: dsp_radius_bench --map FILE [--cells C (default 3)] [--runs N (5)]\n");
    return 2;
  }
  auto read = dsp::io::read_map(map);
  if (!read) {
    std::fprintf(stderr, "dsp_radius_bench: %s\n", read.error().c_str());
    return 2;
  }
  const dsp::OccupancyGrid grid = std::move(read.value());
  const double res = grid.geometry().resolution_m;
  dsp::CostParams with;
  with.robot_radius_m = cells * res;
  const dsp::CostParams without;
  if (check > 0)
    return check_queries(grid, with, check, scen);
  std::vector<double> t0, t1, c0, c1;
  std::size_t bytes0 = 0, bytes1 = 0;
  for (int run = 0; run < runs; ++run) {
    for (int k = 0; k < 2; ++k) {
      const bool radius = (run + k) % 2 == 1;  // alternate which goes first
      if (only >= 0 && radius != (only == 1))
        continue;
      dsp::OccupancyGrid copy = grid;
      dsp::Planner planner;
      const auto start = Clock::now();
      const double cpu_start = cpu_seconds();
      const dsp::Status st = planner.set_map(std::move(copy), radius ? with : without);
      const double s = std::chrono::duration<double>(Clock::now() - start).count();
      (radius ? c1 : c0).push_back(cpu_seconds() - cpu_start);
      if (st != dsp::Status::ok) {
        std::fprintf(stderr, "dsp_radius_bench: set_map: %s\n",
                     std::string(dsp::to_string(st)).c_str());
        return 1;
      }
      (radius ? t1 : t0).push_back(s);
      (radius ? bytes1 : bytes0) = planner.memory_bytes();
    }
  }
  if (only >= 0) {
    const std::vector<double>& t = only == 1 ? t1 : t0;
    std::printf("set_map, robot radius %g cells: median %.3f s\n", only == 1 ? cells : 0.0,
                median(t));
    return 0;
  }
  const double m0 = median(t0), m1 = median(t1);
  std::printf("%s: %d x %d x %d cells at %g m, %d runs each\n", map.c_str(), grid.geometry().size_x,
              grid.geometry().size_y, grid.geometry().size_z, res, runs);
  std::printf("set_map, robot radius 0: median %.3f s (min %.3f), planner %.1f MB\n", m0,
              *std::min_element(t0.begin(), t0.end()), static_cast<double>(bytes0) / 1e6);
  std::printf("set_map, robot radius %g cells (%g m): median %.3f s (min %.3f), planner %.1f MB\n",
              cells, with.robot_radius_m, m1, *std::min_element(t1.begin(), t1.end()),
              static_cast<double>(bytes1) / 1e6);
  std::printf("ratio of the medians: %.3f wall, %.3f CPU (CPU medians %.3f / %.3f s)\n", m1 / m0,
              median(c1) / median(c0), median(c1), median(c0));
  return 0;
}
