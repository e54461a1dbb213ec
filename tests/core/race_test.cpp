// The race policy (src/detail/race.hpp) with its racers on threads of their own
// (RaceOptions::parallel): the same costs as the racers taking turns, the stop condition called
// from the caller's thread only, an interrupted parallel plan resumed.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "core/flood_map.hpp"
#include "dsp/planner.hpp"

namespace dsp {
namespace {

CostParams no_risk() {
  CostParams p;
  p.risk_radius_cells = 0;
  return p;
}

RaceOptions parallel_race() {
  RaceOptions race;
  race.parallel = true;
  race.first_alone_expansions = 0;  // the forward search joins at once
  race.repair_alone_factor = 0;     // and the fresh searches join a repair at once
  return race;
}

/// A 2D map of random walls and unknown patches, reachable or not.
OccupancyGrid random_map(std::mt19937& rng, std::int32_t n) {
  GridGeometry g;
  g.size_x = g.size_y = n;
  OccupancyGrid grid(g);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::int32_t y = 0; y < n; ++y) {
    for (std::int32_t x = 0; x < n; ++x) {
      const double r = u(rng);
      grid.set(Cell{x, y, 0}, r < 0.25   ? CellState::occupied
                              : r < 0.35 ? CellState::unknown
                                         : CellState::free);
    }
  }
  return grid;
}

TEST(ParallelRace, ReplansCostWhatTakingTurnsCosts) {
  std::mt19937 rng(7);
  int compared = 0;
  for (int episode = 0; episode < 6; ++episode) {
    const OccupancyGrid grid = random_map(rng, 120);
    Planner turns, threads;
    ASSERT_EQ(turns.set_map(grid), Status::ok);
    ASSERT_EQ(threads.set_map(grid), Status::ok);
    RaceOptions eager = parallel_race();
    eager.parallel = false;
    ASSERT_EQ(turns.set_race_options(eager), Status::ok);
    ASSERT_EQ(threads.set_race_options(parallel_race()), Status::ok);
    std::uniform_int_distribution<std::int32_t> cell(0, 119);
    const Cell start{cell(rng), cell(rng), 0}, goal{cell(rng), cell(rng), 0};
    std::vector<CellUpdate> free_ends = {{start, CellState::free}, {goal, CellState::free}};
    ASSERT_EQ(turns.update_cells(free_ends), Status::ok);
    ASSERT_EQ(threads.update_cells(free_ends), Status::ok);
    PlanResult a = turns.plan(start, goal), b = threads.plan(start, goal);
    ASSERT_EQ(a.status, b.status);
    for (int step = 0; step < 8; ++step) {
      if (a.ok()) {
        EXPECT_NEAR(a.cost, b.cost, 1e-9 * a.cost) << "episode " << episode << " step " << step;
        ++compared;
      }
      // Cells set at random, some near the path, both ways (drops and rises).
      std::vector<CellUpdate> batch;
      for (int k = 0; k < 30; ++k) {
        Cell c{cell(rng), cell(rng), 0};
        if (a.ok() && k % 2 == 0 && !a.cells.empty())
          c = a.cells[static_cast<std::size_t>(cell(rng)) % a.cells.size()];
        if (c == start || c == goal)
          continue;
        const int s = cell(rng) % 3;
        batch.push_back({c, s == 0   ? CellState::free
                            : s == 1 ? CellState::unknown
                                     : CellState::occupied});
      }
      ASSERT_EQ(turns.update_cells(batch), Status::ok);
      ASSERT_EQ(threads.update_cells(batch), Status::ok);
      a = turns.plan();
      b = threads.plan();
      ASSERT_EQ(a.status, b.status) << "episode " << episode << " step " << step;
    }
  }
  EXPECT_GT(compared, 20);
}

TEST(ParallelRace, TheStopConditionIsCalledFromTheCallersThreadOnly) {
  const OccupancyGrid grid = test::flood_map(400, 200);
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  ASSERT_EQ(planner.set_race_options(parallel_race()), Status::ok);
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<int> calls{0}, elsewhere{0};
  const StopCondition count = [&] {
    ++calls;
    if (std::this_thread::get_id() != caller)
      ++elsewhere;
    return false;
  };
  const PlanResult r = planner.plan(Cell{0, 100, 0}, Cell{399, 100, 0}, count);
  EXPECT_TRUE(r.ok() || r.status == Status::no_path);
  EXPECT_GT(calls.load(), 0);
  EXPECT_EQ(elsewhere.load(), 0);
}

TEST(ParallelRace, AnInterruptedParallelPlanResumes) {
  // A wall with one gap at its far end: every search expands most of the map.
  OccupancyGrid grid = test::flood_map(300, 150);
  grid.set(Cell{150, 299, 0}, CellState::free);
  Planner planner, reference;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  ASSERT_EQ(reference.set_map(grid, no_risk()), Status::ok);
  ASSERT_EQ(planner.set_race_options(parallel_race()), Status::ok);
  const Cell start{0, 0, 0}, goal{299, 0, 0};
  int calls = 0;
  const PlanResult stopped = planner.plan(start, goal, [&] { return ++calls > 2; });
  EXPECT_EQ(stopped.status, Status::interrupted);
  const PlanResult r = planner.plan();
  const PlanResult expected = reference.plan(start, goal);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(expected.ok());
  EXPECT_NEAR(r.cost, expected.cost, 1e-9 * expected.cost);
}

}  // namespace
}  // namespace dsp
