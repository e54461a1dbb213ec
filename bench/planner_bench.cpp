// Micro benchmarks of dsp::core on shipped benchmark maps. Run: ./build/bench/dsp_bench
// (compare ratios from one run; use --benchmark_repetitions=5 and read medians).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"

namespace {

const std::string kData = DSP_TEST_DATA_DIR;

struct Problem {
  dsp::OccupancyGrid grid;
  std::vector<dsp::io::Query> queries;
};

const Problem& problem(const std::string& map, const std::string& scen) {
  static std::vector<std::pair<std::string, Problem>> cache;
  for (const auto& [name, p] : cache) {
    if (name == map)
      return p;
  }
  auto g = dsp::io::read_map(kData + map);
  auto q = dsp::io::read_scenario(kData + scen);
  if (!g || !q)
    std::abort();
  cache.emplace_back(map, Problem{g.value(), q.value()});
  return cache.back().second;
}

const Problem& random512() {
  return problem("/movingai/2d/random512-10-0.map", "/movingai/2d/random512-10-0.map.scen");
}
const Problem& complex3d() {
  return problem("/movingai/3d/Complex.3dmap", "/movingai/3d/Complex.3dmap.3dscen");
}

/// Fresh searches over the last (longest) scenarios of a map.
void run_fresh(benchmark::State& state, const Problem& p, double risk_radius) {
  dsp::CostParams params;
  params.risk_radius_cells = static_cast<std::int32_t>(risk_radius);
  dsp::Planner planner;
  planner.set_map(p.grid, params);
  std::size_t i = p.queries.size() - 100;
  std::uint64_t expansions = 0;
  for (auto _ : state) {
    const auto& q = p.queries[i];
    if (++i == p.queries.size())
      i = p.queries.size() - 100;
    planner.set_goal(q.goal);  // a fresh search every time
    planner.set_start(q.start);
    const dsp::PlanResult r = planner.plan();
    benchmark::DoNotOptimize(r.cost);
    expansions += r.stats.expansions;
  }
  state.counters["expansions/plan"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kAvgIterations);
  state.counters["expansions/s"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kIsRate);
}

void BM_FreshPlan_Random512(benchmark::State& state) {
  run_fresh(state, random512(), static_cast<double>(state.range(0)));
}
BENCHMARK(BM_FreshPlan_Random512)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_FreshPlan_Complex3d(benchmark::State& state) {
  run_fresh(state, complex3d(), static_cast<double>(state.range(0)));
}
BENCHMARK(BM_FreshPlan_Complex3d)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

/// A robot's replan: one obstacle appears on the current path, then the path is planned again,
/// incrementally (the same planner) or from scratch (arg 1: a new search on the changed map).
void BM_ReplanAfterObstacle(benchmark::State& state) {
  const bool fresh = state.range(0) == 1;
  const Problem& p = random512();
  const auto& q = p.queries.back();
  dsp::Planner planner;
  planner.set_map(p.grid);
  const dsp::PlanResult first = planner.plan(q.start, q.goal);
  if (!first.ok())
    std::abort();
  const dsp::Cell blocker = first.cells[first.cells.size() / 2];
  bool blocked = false;
  std::uint64_t expansions = 0;
  for (auto _ : state) {
    blocked = !blocked;
    const dsp::CellUpdate u{blocker, blocked ? dsp::CellState::occupied : dsp::CellState::free};
    planner.update_cells(std::span<const dsp::CellUpdate>(&u, 1));
    if (fresh)
      planner.set_goal(q.goal);
    const dsp::PlanResult r = planner.plan();
    benchmark::DoNotOptimize(r.cost);
    expansions += r.stats.expansions;
  }
  state.SetLabel(fresh ? "fresh search" : "incremental");
  state.counters["expansions/plan"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ReplanAfterObstacle)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// Building the cost layer (states + risk) of a whole map.
void BM_SetMap(benchmark::State& state) {
  const Problem& p = state.range(0) == 0 ? random512() : complex3d();
  dsp::CostParams params;
  params.risk_radius_cells = static_cast<std::int32_t>(state.range(1));
  for (auto _ : state) {
    dsp::Planner planner;
    benchmark::DoNotOptimize(planner.set_map(p.grid, params));
  }
  state.SetLabel(state.range(0) == 0 ? "random512 2D" : "Complex 3D");
  state.counters["cells"] = static_cast<double>(p.grid.size());
}
BENCHMARK(BM_SetMap)->Args({0, 2})->Args({1, 2})->Args({1, 5})->Unit(benchmark::kMillisecond);

/// A local map update: a 3x3x3 block of cells becomes occupied, then free again.
void BM_UpdateCells3d(benchmark::State& state) {
  const Problem& p = complex3d();
  dsp::Planner planner;
  planner.set_map(p.grid);
  std::vector<dsp::CellUpdate> block, clear;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x) {
        block.push_back({dsp::Cell{50 + x, 60 + y, 50 + z}, dsp::CellState::occupied});
        clear.push_back({dsp::Cell{50 + x, 60 + y, 50 + z}, dsp::CellState::free});
      }
  bool on = false;
  for (auto _ : state) {
    on = !on;
    benchmark::DoNotOptimize(planner.update_cells(on ? block : clear));
  }
}
BENCHMARK(BM_UpdateCells3d)->Unit(benchmark::kMicrosecond);

/// A square N x N map (random obstacles) that grows by a strip of 8 columns per step, with a
/// search in place: update_map() against set_map() of the grown map (a rebuild, as the released
/// D*+ does). The caller's construction of the new grid is not timed. Arg: N.
dsp::OccupancyGrid random_square(std::int32_t sx, std::int32_t sy, unsigned seed) {
  dsp::GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  dsp::OccupancyGrid grid(g);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    seed = seed * 1664525u + 1013904223u;
    grid.set(g.cell(i), (seed >> 24) < 26 ? dsp::CellState::occupied : dsp::CellState::free);
  }
  return grid;
}

void BM_GrowthStep(benchmark::State& state) {
  const auto n = static_cast<std::int32_t>(state.range(0));
  const bool rebuild = state.range(1) != 0;
  constexpr std::int32_t kStrip = 8;
  const std::int32_t steps = 64;
  const dsp::OccupancyGrid world = random_square(n + kStrip * steps, n, 7);
  const auto crop = [&](std::int32_t width) {
    dsp::GridGeometry g = world.geometry();
    g.size_x = width;
    dsp::OccupancyGrid out(g);
    for (std::int32_t y = 0; y < n; ++y)
      for (std::int32_t x = 0; x < width; ++x)
        out.set(dsp::Cell{x, y, 0}, world.at(dsp::Cell{x, y, 0}));
    return out;
  };
  dsp::Planner planner;
  std::int32_t width = n;
  const dsp::Cell goal{n / 2, n / 2, 0}, start{n / 2 + 20, n / 2 + 20, 0};
  for (auto _ : state) {
    state.PauseTiming();
    if (width == n || width >= n + kStrip * steps) {  // start over
      width = n;
      dsp::OccupancyGrid first = crop(width);
      first.set(goal, dsp::CellState::free);
      first.set(start, dsp::CellState::free);
      planner.set_map(std::move(first));
      benchmark::DoNotOptimize(planner.plan(start, goal).cost);
    }
    width += kStrip;
    dsp::OccupancyGrid next = crop(width);
    state.ResumeTiming();
    if (rebuild) {
      benchmark::DoNotOptimize(planner.set_map(std::move(next)));
    } else {
      benchmark::DoNotOptimize(planner.update_map(std::move(next)));
    }
  }
  state.counters["new_cells"] = static_cast<double>(kStrip) * n;
}
BENCHMARK(BM_GrowthStep)
    ->ArgsProduct({{256, 512, 1024, 2048}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(64);

}  // namespace

BENCHMARK_MAIN();
