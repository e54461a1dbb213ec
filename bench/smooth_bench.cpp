// dsp_smooth_bench: the smoother over the shipped maps' scenarios. For every query:
// plan (a fresh search), then smooth the path three ways (greedy shortcuts only, the refined
// polyline, the curve) and measure cost violations (smoothed cost above the plan's), length
// gain, waypoints against grid cells, and smoothing time against the plan's own time. On the 2D
// maps with r = 0, a sample of queries is also solved by Theta* (an any-angle search using the
// same line-of-sight rule) to estimate how far the polyline is from the any-angle optimum.
//
//   dsp_smooth_bench [--quick] [--data DIR] [--theta N] [--only TEXT]
//
// --quick: a few queries per map (CI smoke); --theta N: Theta* on every N-th r = 0 query (0: off);
// --only: the maps whose name contains TEXT.
// Prints one markdown table to stdout; progress to stderr.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"
#include "quantile.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using dsp::bench::quantile;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Entry {
  std::string name;
  std::string map;
  std::string scen;  ///< empty: random free pairs
  std::size_t every = 1;
  std::int32_t risk_radius = 2;
  std::size_t random_queries = 0;
};

std::vector<Entry> entries(bool quick) {
  const std::size_t k = quick ? 20 : 1;
  std::vector<Entry> out;
  const char* maps2d[] = {"arena",        "den201d",     "lak303d",
                          "Berlin_0_256", "maze512-1-0", "random512-10-0"};
  const std::size_t every2d[] = {1, 1, 2, 2, 24, 4};
  for (int r : {0, 2}) {
    for (int i = 0; i < 6; ++i) {
      const std::string m = maps2d[i];
      out.push_back({m + " r=" + std::to_string(r), "movingai/2d/" + m + ".map",
                     "movingai/2d/" + m + ".map.scen", every2d[i] * k, r});
    }
  }
  for (int r : {0, 2}) {
    out.push_back({"Simple (3D) r=" + std::to_string(r), "movingai/3d/Simple.3dmap",
                   "movingai/3d/Simple.3dmap.3dscen", 50 * k, r});
    out.push_back({"Complex (3D) r=" + std::to_string(r), "movingai/3d/Complex.3dmap",
                   "movingai/3d/Complex.3dmap.3dscen", 100 * k, r});
  }
  const std::size_t nq = quick ? 3 : 40;
  out.push_back({"depot.yaml (ROS) r=2", "rosmap/depot.yaml", "", 1, 2, nq});
  out.push_back({"turtlebot3_world.yaml (ROS) r=2", "rosmap/turtlebot3_world.yaml", "", 1, 2, nq});
  out.push_back({"geb079.bt (OctoMap) r=2", "octomap/geb079.bt", "", 1, 2, quick ? 2u : 20u});
  return out;
}

/// Random pairs of free cells (deterministic).
std::vector<dsp::io::Query> random_queries(const dsp::OccupancyGrid& grid, std::size_t n) {
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (grid[i] == dsp::CellState::free)
      free.push_back(i);
  }
  std::vector<dsp::io::Query> out;
  if (free.empty())
    return out;
  std::mt19937 rng(12);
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

/// Theta* (Nash et al. 2007) on a 2D map with r = 0 and no unknown cells: vertices are cell
/// centres, a parent is kept when the segment to it is free by the smoother's rule (asked of
/// dsp::smooth on the two-cell path). Returns the path length in cells (+inf without a path).
double theta_star(const dsp::Planner& planner, const dsp::Cell& s, const dsp::Cell& t) {
  const dsp::GridGeometry& g = planner.grid().geometry();
  const std::size_t n = g.cell_count();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> parent(n, n);
  std::vector<char> closed(n, 0);
  auto free_segment = [&](const dsp::Cell& a, const dsp::Cell& b) {
    const dsp::Cell ab[2] = {a, b};
    return dsp::smooth(planner, ab).ok();
  };
  auto euclid = [](const dsp::Cell& a, const dsp::Cell& b) {
    return std::hypot(static_cast<double>(a.x - b.x), static_cast<double>(a.y - b.y));
  };
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const std::size_t si = g.index(s);
  const std::size_t ti = g.index(t);
  dist[si] = 0.0;
  parent[si] = si;
  open.push({euclid(s, t), si});
  while (!open.empty()) {
    const auto [f, ui] = open.top();
    open.pop();
    if (closed[ui] != 0)
      continue;
    closed[ui] = 1;
    if (ui == ti)
      return dist[ti];
    const dsp::Cell u = g.cell(ui);
    const dsp::Cell pu = g.cell(parent[ui]);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const dsp::Cell v{u.x + dx, u.y + dy, 0};
        if ((dx == 0 && dy == 0) || !g.contains(v))
          continue;
        const std::size_t vi = g.index(v);
        if (closed[vi] != 0 || planner.grid()[vi] == dsp::CellState::occupied)
          continue;
        double cand = 0.0;
        std::size_t par = 0;
        if (free_segment(pu, v)) {
          cand = dist[parent[ui]] + euclid(pu, v);
          par = parent[ui];
        } else if (free_segment(u, v)) {
          cand = dist[ui] + euclid(u, v);
          par = ui;
        } else {
          continue;
        }
        if (cand < dist[vi]) {
          dist[vi] = cand;
          parent[vi] = par;
          open.push({cand + euclid(v, t), vi});
        }
      }
    }
  }
  return std::numeric_limits<double>::infinity();
}

struct Row {
  std::string name;
  std::size_t plans = 0;
  std::size_t violations = 0;  ///< smoothed cost above the plan's (any of the three)
  std::size_t failures = 0;    ///< smoothing status not ok
  double gain_greedy = 0.0, gain_poly = 0.0, gain_curve = 0.0;  ///< sums of 1 - len/grid len
  double cells = 0.0, vertices = 0.0;                           ///< sums, polyline
  double ratio_sum = 0.0;                                       ///< sum of cells / vertices
  double cost_gain = 0.0;                                       ///< sum of 1 - cost / grid cost
  std::vector<double> time_ratio;  ///< polyline smoothing time / plan time
  std::vector<double> curve_time_ratio;
  std::vector<double> greedy_time_ratio;
  std::vector<double> plan_s, smooth_s;
  std::size_t fallbacks = 0, curve_pieces = 0;
  std::size_t theta_n = 0;
  double theta_excess = 0.0;  ///< sum of polyline / Theta* - 1
  double theta_grid = 0.0;    ///< sum of grid / Theta* - 1
};

Row run_entry(const Entry& e, const std::string& data, std::size_t theta_every) {
  Row row;
  row.name = e.name;
  auto map = dsp::io::read_map(data + "/" + e.map);
  if (!map) {
    std::fprintf(stderr, "%s: %s\n", e.name.c_str(), map.error().c_str());
    std::exit(1);
  }
  std::vector<dsp::io::Query> queries;
  if (!e.scen.empty()) {
    auto read = dsp::io::read_scenario(data + "/" + e.scen);
    if (!read) {
      std::fprintf(stderr, "%s\n", read.error().c_str());
      std::exit(1);
    }
    for (std::size_t i = 0; i < read.value().size(); i += e.every)
      queries.push_back(read.value()[i]);
  } else {
    queries = random_queries(map.value(), e.random_queries);
  }
  dsp::CostParams params;
  params.risk_radius_cells = e.risk_radius;
  const bool theta = theta_every > 0 && e.risk_radius == 0 && map.value().geometry().is_2d() &&
                     map.value().count(dsp::CellState::unknown) == 0;
  dsp::Planner planner;
  if (planner.set_map(std::move(map.value()), params) != dsp::Status::ok) {
    std::fprintf(stderr, "%s: map refused\n", e.name.c_str());
    std::exit(1);
  }
  dsp::SmoothOptions greedy_only;
  greedy_only.refine = false;
  const dsp::SmoothOptions polyline;
  dsp::SmoothOptions curve;
  curve.kind = dsp::SmoothKind::curve;
  curve.spacing_m = 0.5 * planner.grid().geometry().resolution_m;
  std::size_t ok_index = 0;
  for (const dsp::io::Query& q : queries) {
    const dsp::PlanResult plan = planner.plan(q.start, q.goal);
    if (!plan.ok() || plan.cells.size() < 2)
      continue;
    ++row.plans;
    const auto t0 = Clock::now();
    const dsp::SmoothResult g = dsp::smooth(planner, plan.cells, greedy_only);
    row.greedy_time_ratio.push_back(seconds_since(t0) / std::max(plan.stats.elapsed_s, 1e-9));
    const auto t1 = Clock::now();
    const dsp::SmoothResult p = dsp::smooth(planner, plan.cells, polyline);
    const double poly_s = seconds_since(t1);
    const auto t2 = Clock::now();
    const dsp::SmoothResult c = dsp::smooth(planner, plan.cells, curve);
    const double curve_s = seconds_since(t2);
    if (!g.ok() || !p.ok() || !c.ok()) {
      ++row.failures;
      continue;
    }
    const double tol = 1e-9 * std::max(1.0, plan.cost);
    if (g.cost > plan.cost + tol || p.cost > plan.cost + tol || c.cost > plan.cost + tol)
      ++row.violations;
    row.gain_greedy += 1.0 - g.length_cells / plan.length_cells;
    row.gain_poly += 1.0 - p.length_cells / plan.length_cells;
    row.gain_curve += 1.0 - c.length_cells / plan.length_cells;
    row.cost_gain += 1.0 - p.cost / plan.cost;
    row.cells += static_cast<double>(plan.cells.size());
    row.vertices += static_cast<double>(p.vertices.size());
    row.ratio_sum +=
        static_cast<double>(plan.cells.size()) / static_cast<double>(p.vertices.size());
    row.plan_s.push_back(plan.stats.elapsed_s);
    row.smooth_s.push_back(poly_s);
    row.time_ratio.push_back(poly_s / std::max(plan.stats.elapsed_s, 1e-9));
    row.curve_time_ratio.push_back(curve_s / std::max(plan.stats.elapsed_s, 1e-9));
    row.fallbacks += c.curve_fallbacks;
    row.curve_pieces += p.vertices.size() - 1;
    if (theta && ok_index++ % theta_every == 0) {
      const double th = theta_star(planner, q.start, q.goal);
      if (std::isfinite(th) && th > 0.0) {
        ++row.theta_n;
        row.theta_excess += p.length_cells / th - 1.0;
        row.theta_grid += plan.length_cells / th - 1.0;
      }
    }
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string data = DSP_TEST_DATA_DIR;
  std::size_t theta_every = 10;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--data" && i + 1 < argc) {
      data = argv[++i];
    } else if (a == "--only" && i + 1 < argc) {
      only = argv[++i];
    } else if (a == "--theta" && i + 1 < argc) {
      theta_every = static_cast<std::size_t>(std::strtoul(argv[++i], nullptr, 10));
    } else {
      std::fprintf(stderr,
                   "usage: dsp_smooth_bench [--quick] [--data DIR] [--theta N] [--only TEXT]\n");
      return 2;
    }
  }
  std::printf(
      "| map | plans | cost violations | length gain greedy / refined / curve | cost gain | "
      "cells / vertices (mean of ratios; ratio of sums) | smoothing / plan time, median "
      "(polyline; curve) | plan, smoothing median ms | curve pieces kept | vs Theta* (polyline; "
      "grid), n | greedy only / plan time, median "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::size_t total_violations = 0;
  std::size_t total_failures = 0;
  // Pooled over every query of every map, and over the 2D Moving AI maps with r = 0.
  double all_plans = 0.0, all_ratio = 0.0, all_cells = 0.0, all_vertices = 0.0;
  std::vector<double> all_time;
  double mai_plans = 0.0, mai_gain = 0.0, mai_greedy = 0.0, mai_curve = 0.0;
  for (const Entry& e : entries(quick)) {
    if (!only.empty() && e.name.find(only) == std::string::npos)
      continue;
    std::fprintf(stderr, "%s ...\n", e.name.c_str());
    const Row r = run_entry(e, data, quick ? 0 : theta_every);
    total_violations += r.violations;
    total_failures += r.failures;
    all_plans += static_cast<double>(r.plans);
    all_ratio += r.ratio_sum;
    all_cells += r.cells;
    all_vertices += r.vertices;
    all_time.insert(all_time.end(), r.time_ratio.begin(), r.time_ratio.end());
    if (e.map.rfind("movingai/2d/", 0) == 0 && e.risk_radius == 0) {
      mai_plans += static_cast<double>(r.plans);
      mai_gain += r.gain_poly;
      mai_greedy += r.gain_greedy;
      mai_curve += r.gain_curve;
    }
    const double n = static_cast<double>(std::max<std::size_t>(r.plans, 1));
    char theta[96] = "-";
    if (r.theta_n > 0) {
      std::snprintf(theta, sizeof theta, "+%.2f%%; +%.2f%%, %zu",
                    100.0 * r.theta_excess / static_cast<double>(r.theta_n),
                    100.0 * r.theta_grid / static_cast<double>(r.theta_n), r.theta_n);
    }
    std::printf(
        "| %s | %zu | %zu | %.2f%% / %.2f%% / %.2f%% | %.2f%% | %.1fx; %.1fx | %.3f; %.3f | %.3f, "
        "%.3f | %.1f%% | %s | %.3f |\n",
        r.name.c_str(), r.plans, r.violations, 100.0 * r.gain_greedy / n, 100.0 * r.gain_poly / n,
        100.0 * r.gain_curve / n, 100.0 * r.cost_gain / n, r.ratio_sum / n,
        r.cells / std::max(r.vertices, 1.0), quantile(r.time_ratio, 0.5),
        quantile(r.curve_time_ratio, 0.5), 1e3 * quantile(r.plan_s, 0.5),
        1e3 * quantile(r.smooth_s, 0.5),
        r.curve_pieces == 0 ? 0.0
                            : 100.0 * (1.0 - static_cast<double>(r.fallbacks) /
                                                 static_cast<double>(r.curve_pieces)),
        theta, quantile(r.greedy_time_ratio, 0.5));
    std::fflush(stdout);
  }
  std::printf("\ncost violations in all: %zu; smoothing failures: %zu\n", total_violations,
              total_failures);
  std::printf(
      "pooled over %.0f plans: cells / vertices %.1fx (mean of ratios), %.1fx (ratio of "
      "sums); polyline smoothing / plan time median %.3f\n",
      all_plans, all_ratio / std::max(all_plans, 1.0), all_cells / std::max(all_vertices, 1.0),
      quantile(all_time, 0.5));
  std::printf(
      "2D Moving AI maps, r = 0, %.0f plans: mean length gain greedy %.2f%%, refined "
      "%.2f%%, curve %.2f%%\n",
      mai_plans, 100.0 * mai_greedy / std::max(mai_plans, 1.0),
      100.0 * mai_gain / std::max(mai_plans, 1.0), 100.0 * mai_curve / std::max(mai_plans, 1.0));
  return total_violations == 0 && total_failures == 0 ? 0 : 1;
}
