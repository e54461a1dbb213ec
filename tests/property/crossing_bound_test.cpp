// The heuristic's crossing bound (Planner::set_crossing_bound): with it, every plan and replan
// still costs what Dijkstra finds, on random 2D and 3D grids with much unknown space, while the
// start moves along the path and cells turn free, unknown and occupied (each of which may weaken
// the bound, which the planner must then drop with k_m absorbing the drop).
#include <gtest/gtest.h>

#include <random>
#include <utility>

#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp {
namespace {

using namespace dsp::test;

void run_case(std::uint32_t seed, bool three_d, int& failing) {
  std::mt19937 rng(seed);
  const GridGeometry g =
      random_geometry(rng, uniform_int(rng, 6, three_d ? 12 : 30),
                      uniform_int(rng, 6, three_d ? 12 : 30), three_d ? uniform_int(rng, 3, 6) : 1);
  OccupancyGrid grid = random_grid(rng, g, uniform(rng, 0.0, 0.2), uniform(rng, 0.2, 0.6));
  CostParams params = random_params(rng, 2);
  if (chance(rng, 0.5))
    params.unknown_cost = 10000.0;
  const auto random_cell = [&] {
    return Cell{uniform_int(rng, 0, g.size_x - 1), uniform_int(rng, 0, g.size_y - 1),
                uniform_int(rng, 0, g.size_z - 1)};
  };
  Cell start = random_cell(), goal = random_cell();
  grid.set(start, CellState::free);
  grid.set(goal, chance(rng, 0.5) ? CellState::free : CellState::unknown);
  Planner planner;
  planner.set_crossing_bound(true, /*after_expansions=*/uniform_int(rng, 0, 20));
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);
  ASSERT_EQ(planner.set_goal(goal), Status::ok);
  ASSERT_EQ(planner.set_start(start), Status::ok);
  for (int step = 0; step < 8; ++step) {
    SCOPED_TRACE("seed " + std::to_string(seed) + " step " + std::to_string(step) + " " +
                 describe(params) + " " + describe(g));
    const PlanResult r = planner.plan();
    const double expected = dijkstra_cost(grid, params, start, goal);
    const bool ok_expected = std::isfinite(expected) && grid.at(start) != CellState::occupied &&
                             grid.at(goal) != CellState::occupied;
    if (ok_expected) {
      EXPECT_EQ(r.status, Status::ok);
      EXPECT_TRUE(rel_near(expected, r.cost, 1e-9)) << "incremental with the bound vs Dijkstra";
    } else {
      EXPECT_NE(r.status, Status::ok);
    }
    EXPECT_EQ(r.stats.safety_restarts, 0u);
    if (::testing::Test::HasFailure()) {
      ++failing;
      return;
    }
    // Move the start a few cells along the path, then change cells, often near the path.
    if (r.ok() && r.cells.size() > 2) {
      start = r.cells[std::min<std::size_t>(r.cells.size() - 1,
                                            static_cast<std::size_t>(uniform_int(rng, 0, 3)))];
      ASSERT_EQ(planner.set_start(start), Status::ok);
    }
    std::vector<CellUpdate> batch;
    const int n = uniform_int(rng, 1, 8);
    for (int i = 0; i < n; ++i) {
      Cell c = random_cell();
      if (r.ok() && chance(rng, 0.6))
        c = r.cells[static_cast<std::size_t>(
            uniform_int(rng, 0, static_cast<std::int32_t>(r.cells.size()) - 1))];
      if (c == start)
        continue;
      const double u = uniform(rng, 0.0, 1.0);
      const CellState s =
          u < 0.4 ? CellState::free : (u < 0.7 ? CellState::unknown : CellState::occupied);
      batch.push_back(CellUpdate{c, s});
      grid.set(c, s);
    }
    ASSERT_EQ(planner.update_cells(batch), Status::ok);
  }
}

TEST(CrossingBound, PlansAndReplansEqualDijkstra2d) {
  int failing = 0;
  for (std::uint32_t seed = 1; seed <= 300 && failing < 3; ++seed)
    run_case(seed, false, failing);
  EXPECT_EQ(failing, 0);
}

TEST(CrossingBound, PlansAndReplansEqualDijkstra3d) {
  int failing = 0;
  for (std::uint32_t seed = 1; seed <= 150 && failing < 3; ++seed)
    run_case(seed, true, failing);
  EXPECT_EQ(failing, 0);
}

/// Plans start -> goal on `grid` without and with the crossing bound; both must find a path of
/// the same cost, and the bound must save at least 9 expansions in 10. Returns both results.
/// The forward search is off in both (RaceOptions), so that the counts are the backward search's
/// with and without the bound: on these maps the forward search floods too (every route crosses
/// the unknown cells), and beside it the comparison would measure the race's turns instead.
std::pair<PlanResult, PlanResult> plan_without_and_with_bound(const OccupancyGrid& grid,
                                                              const Cell& start, const Cell& goal) {
  Planner plain, bounded;
  RaceOptions backward_only;
  backward_only.forward_search = false;
  EXPECT_EQ(plain.set_race_options(backward_only), Status::ok);
  EXPECT_EQ(bounded.set_race_options(backward_only), Status::ok);
  bounded.set_crossing_bound(true);
  EXPECT_EQ(plain.set_map(grid), Status::ok);
  EXPECT_EQ(bounded.set_map(grid), Status::ok);
  PlanResult a = plain.plan(start, goal);
  PlanResult b = bounded.plan(start, goal);
  EXPECT_TRUE(a.ok());
  EXPECT_TRUE(b.ok());
  EXPECT_TRUE(rel_near(a.cost, b.cost, 1e-9));
  EXPECT_LE(10 * b.stats.expansions, a.stats.expansions)
      << "with the bound " << b.stats.expansions << ", without " << a.stats.expansions;
  return {std::move(a), std::move(b)};
}

// A goal behind a band of unknown cells (a poorly mapped wall): without the bound the search
// from the goal expands every free cell on its side cheaper than the crossing.
TEST(CrossingBound, GoalBehindUnknownBandNeedsFewExpansions) {
  GridGeometry g;
  g.size_x = g.size_y = 400;
  OccupancyGrid grid(g, CellState::free);
  for (std::int32_t y = 0; y < g.size_y; ++y) {
    for (std::int32_t x = 195; x < 200; ++x)
      grid.set(Cell{x, y, 0}, CellState::unknown);
  }
  const Cell start{100, 200, 0}, goal{300, 150, 0};
  const auto [a, b] = plan_without_and_with_bound(grid, start, goal);
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(rel_near(dijkstra_cost(grid, CostParams{}, start, goal), b.cost, 1e-9));
  EXPECT_GT(b.stats.crossing_visits, 0u);
}

// The same in 3D: a slab of unknown cells 3 thick across a 120 x 120 x 16 box.
TEST(CrossingBound, GoalBehindUnknownSlab3dNeedsFewExpansions) {
  GridGeometry g;
  g.size_x = g.size_y = 120;
  g.size_z = 16;
  OccupancyGrid grid(g, CellState::free);
  for (std::int32_t z = 0; z < g.size_z; ++z) {
    for (std::int32_t y = 0; y < g.size_y; ++y) {
      for (std::int32_t x = 58; x < 61; ++x)
        grid.set(Cell{x, y, z}, CellState::unknown);
    }
  }
  plan_without_and_with_bound(grid, Cell{20, 60, 8}, Cell{100, 40, 8});
}

}  // namespace
}  // namespace dsp
