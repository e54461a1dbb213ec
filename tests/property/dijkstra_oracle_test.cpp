// Property test: Planner::plan(start, goal) against a plain Dijkstra over the contract's cost
// model (oracle.hpp) on random 2D and 3D grids, including unreachable goals, occupied ends and
// cells outside the map; every returned path is checked for legality and consistency.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

/// A start or goal for a query: mostly a passable cell, sometimes an occupied one or one outside
/// the map.
Cell random_endpoint(std::mt19937& rng, const OccupancyGrid& grid) {
  const double u = uniform(rng, 0.0, 1.0);
  if (u < 0.06) {
    return random_outside_cell(rng, grid.geometry());
  }
  if (u < 0.14) {
    if (const auto c = random_cell_in(rng, grid, {CellState::occupied})) {
      return *c;
    }
  }
  if (const auto c = random_cell_in(rng, grid, {CellState::free, CellState::unknown})) {
    return *c;
  }
  return random_cell(rng, grid.geometry());
}

struct MapCase {
  std::uint32_t seed;
  OccupancyGrid grid;
  CostParams params;
};

MapCase random_map_case(std::uint32_t seed, bool three_d) {
  std::mt19937 rng(seed);
  std::int32_t sx = 0;
  std::int32_t sy = 0;
  std::int32_t sz = 1;
  if (three_d) {
    sx = uniform_int(rng, 1, 12);
    sy = uniform_int(rng, 1, 12);
    sz = uniform_int(rng, 2, 8);
  } else if (chance(rng, 0.1)) {
    sx = 1;  // a corridor one cell wide (or a single cell)
    sy = uniform_int(rng, 1, 40);
  } else if (chance(rng, 0.05)) {
    sx = uniform_int(rng, 40, 90);  // a few larger maps: long paths, many equal-cost ties
    sy = uniform_int(rng, 40, 90);
  } else {
    sx = uniform_int(rng, 1, 40);
    sy = uniform_int(rng, 1, 40);
  }
  static constexpr double kOccupied[] = {0.0, 0.1, 0.2, 0.3, 0.45};
  static constexpr double kUnknown[] = {0.0, 0.05, 0.2, 0.5};
  const double p_occ = kOccupied[uniform_int(rng, 0, 4)];
  const double p_unk = kUnknown[uniform_int(rng, 0, 3)];
  const GridGeometry g = random_geometry(rng, sx, sy, sz);
  OccupancyGrid grid = random_grid(rng, g, p_occ, p_unk);
  const CostParams params = random_params(rng, 3);
  return MapCase{seed, std::move(grid), params};
}

/// A race in which the forward search joins at once and turns are a few expansions long, so that
/// on these small maps every part of plan()'s race (detail/race.cpp) is exercised: the forward
/// search winning, with its bound installed in the backward search, and proving that there is no
/// path.
RaceOptions eager_race(std::mt19937& rng) {
  RaceOptions race;
  race.first_alone_expansions = static_cast<std::uint64_t>(uniform_int(rng, 0, 3));
  race.repair_alone_factor = 0;
  race.turn_expansions = static_cast<std::uint64_t>(uniform_int(rng, 1, 16));
  return race;
}

/// Runs three queries on one planner (a fresh one, then the same goal from another start, then a
/// new goal) and checks each against the oracle; with `eager`, under eager_race().
void run_map_case(const MapCase& mc, int& failing_cases, bool eager = false,
                  int* forward_wins = nullptr) {
  SCOPED_TRACE("seed " + std::to_string(mc.seed) + " grid " + describe(mc.grid.geometry()) + " " +
               describe(mc.params));
  const bool had_failure = ::testing::Test::HasFailure();
  std::mt19937 rng(mc.seed ^ 0x9e3779b9u);
  const std::vector<double> costs = brute_cell_costs(mc.grid, mc.params);
  const OccupancyGrid body = brute_blocked_grid(mc.grid, mc.params.robot_radius_m);
  Planner planner;
  planner.set_region_bound(mc.seed % 2 == 0);  // the region bound in half of the cases
  ASSERT_EQ(planner.set_map(mc.grid, mc.params), Status::ok);
  if (eager) {
    RaceOptions race = eager_race(rng);
    // The racers on threads of their own in the other half (not with the region bound).
    race.parallel = mc.seed % 2 == 1;
    ASSERT_EQ(planner.set_race_options(race), Status::ok);
  }

  Cell goal = random_endpoint(rng, mc.grid);
  for (int q = 0; q < 3; ++q) {
    Cell start = random_endpoint(rng, mc.grid);
    if (q == 2) {
      goal = random_endpoint(rng, mc.grid);
    }
    if (chance(rng, 0.05)) {
      start = goal;
    }
    SCOPED_TRACE("query " + std::to_string(q) + " start " + describe(start) + " goal " +
                 describe(goal));
    const Expectation e = expected_plan(mc.grid, body, costs, start, goal);
    const PlanResult r = planner.plan(start, goal);
    check_plan(r, body, costs, start, goal, e);
    if (forward_wins != nullptr) {
      *forward_wins += static_cast<int>(r.stats.forward_wins);
    }
    if (::testing::Test::HasFatalFailure()) {
      break;
    }
  }
  if (!had_failure && ::testing::Test::HasFailure()) {
    ADD_FAILURE() << "grid:\n" << render(mc.grid);
    ++failing_cases;
  }
}

TEST(DijkstraOracle, RandomGrids2d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 1000 && failing_cases < 3; ++k) {
    run_map_case(random_map_case(10000u + k, false), failing_cases);
  }
}

TEST(DijkstraOracle, RandomGrids3d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 600 && failing_cases < 3; ++k) {
    run_map_case(random_map_case(20000u + k, true), failing_cases);
  }
}

TEST(DijkstraOracle, RandomGrids2dEagerRace) {
  int failing_cases = 0, forward_wins = 0;
  for (std::uint32_t k = 0; k < 1000 && failing_cases < 3; ++k) {
    run_map_case(random_map_case(15000u + k, false), failing_cases, true, &forward_wins);
  }
  EXPECT_GT(forward_wins, 300) << "the forward search won too few plans to test its bound";
}

TEST(DijkstraOracle, RandomGrids3dEagerRace) {
  int failing_cases = 0, forward_wins = 0;
  for (std::uint32_t k = 0; k < 600 && failing_cases < 3; ++k) {
    run_map_case(random_map_case(25000u + k, true), failing_cases, true, &forward_wins);
  }
  EXPECT_GT(forward_wins, 200) << "the forward search won too few plans to test its bound";
}

/// random_map_case with a robot radius of 0 to 4 cells and sparser obstacles (a ball of a few
/// cells around each).
MapCase radius_map_case(std::uint32_t seed, bool three_d) {
  MapCase mc = random_map_case(seed, three_d);
  std::mt19937 rng(seed ^ 0x5bd1e995u);
  const GridGeometry& g = mc.grid.geometry();
  for (const Cell& c : all_cells(g)) {
    if (mc.grid.at(c) == CellState::occupied && chance(rng, 0.8))
      mc.grid.set(c, CellState::free);
  }
  mc.params.robot_radius_m = random_robot_radius(rng, g);
  return mc;
}

TEST(DijkstraOracle, RandomGrids2dWithRobotRadius) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 600 && failing_cases < 3; ++k) {
    run_map_case(radius_map_case(50000u + k, false), failing_cases, k % 2 == 1);
  }
}

TEST(DijkstraOracle, RandomGrids3dWithRobotRadius) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 300 && failing_cases < 3; ++k) {
    run_map_case(radius_map_case(55000u + k, true), failing_cases, k % 2 == 1);
  }
}

/// Mostly unknown space with scattered known cells: most goals lie in a small island of light
/// cells or in unknown space beside some, where the forward search has the island bound
/// (heuristic.hpp) and its exact costs become the backward search's bound.
MapCase island_map_case(std::uint32_t seed, bool three_d) {
  std::mt19937 rng(seed);
  const GridGeometry g =
      three_d ? random_geometry(rng, uniform_int(rng, 4, 12), uniform_int(rng, 4, 12),
                                uniform_int(rng, 2, 6))
              : random_geometry(rng, uniform_int(rng, 8, 40), uniform_int(rng, 8, 40), 1);
  static constexpr double kUnknown[] = {0.7, 0.85, 0.95};
  OccupancyGrid grid = random_grid(rng, g, 0.05, kUnknown[uniform_int(rng, 0, 2)]);
  CostParams params = random_params(rng, 2);
  if (chance(rng, 0.5))
    params.unknown_cost = 10000.0;
  return MapCase{seed, std::move(grid), params};
}

TEST(DijkstraOracle, IslandWorldsEagerRace) {
  int failing_cases = 0, forward_wins = 0;
  for (std::uint32_t k = 0; k < 800 && failing_cases < 3; ++k)
    run_map_case(island_map_case(35000u + k, k % 2 == 1), failing_cases, true, &forward_wins);
  EXPECT_GT(forward_wins, 200) << "the forward search won too few plans to test its bound";
}

TEST(DijkstraOracle, WithoutRiskAndUnknownCellsTheCostIsTheLength) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 300 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 30000u + k;
    std::mt19937 rng(seed);
    const bool three_d = k % 3 == 0;
    const GridGeometry g =
        three_d ? random_geometry(rng, uniform_int(rng, 2, 10), uniform_int(rng, 2, 10),
                                  uniform_int(rng, 2, 6))
                : random_geometry(rng, uniform_int(rng, 2, 40), uniform_int(rng, 2, 40), 1);
    const OccupancyGrid grid = random_grid(rng, g, uniform(rng, 0.0, 0.35), 0.0);
    CostParams params;
    params.risk_radius_cells = 0;
    params.risk_formula = chance(rng, 0.5) ? RiskFormula::released : RiskFormula::paper;
    const auto start = random_cell_in(rng, grid, {CellState::free});
    const auto goal = random_cell_in(rng, grid, {CellState::free});
    if (!start || !goal) {
      continue;
    }
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " start " +
                 describe(*start) + " goal " + describe(*goal));
    const bool had_failure = HasFailure();
    const std::vector<double> costs = brute_cell_costs(grid, params);
    const Expectation e = expected_plan(grid, costs, *start, *goal);
    Planner planner;
    planner.set_region_bound(seed % 2 == 0);  // the region bound in half of the cases
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    const PlanResult r = planner.plan(*start, *goal);
    check_plan(r, grid, costs, *start, *goal, e);
    if (r.ok()) {
      EXPECT_TRUE(rel_near(r.length_cells, r.cost, 1e-9)) << "cost vs length";
    }
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid:\n" << render(grid);
      ++failing_cases;
    }
  }
}

/// Octile distance in cell units, computed here: sqrt3 * c + sqrt2 * (b - c) + (a - b) for the
/// sorted absolute differences a >= b >= c.
double octile(const Cell& a, const Cell& b) {
  std::int32_t d[3] = {std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)};
  std::sort(d, d + 3);
  return std::sqrt(3.0) * d[0] + std::sqrt(2.0) * (d[1] - d[0]) + (d[2] - d[1]);
}

TEST(DijkstraOracle, EmptyGridCostIsOctileDistanceTimesFreeCost) {
  for (std::uint32_t k = 0; k < 100; ++k) {
    const std::uint32_t seed = 40000u + k;
    std::mt19937 rng(seed);
    const bool three_d = k % 2 == 0;
    const GridGeometry g =
        three_d ? random_geometry(rng, uniform_int(rng, 1, 12), uniform_int(rng, 1, 12),
                                  uniform_int(rng, 2, 12))
                : random_geometry(rng, uniform_int(rng, 1, 60), uniform_int(rng, 1, 60), 1);
    const OccupancyGrid grid(g, CellState::free);
    CostParams params = random_params(rng, 3);
    const Cell start = random_cell(rng, g);
    const Cell goal = random_cell(rng, g);
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params) +
                 " start " + describe(start) + " goal " + describe(goal));
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    const PlanResult r = planner.plan(start, goal);
    ASSERT_EQ(r.status, Status::ok);
    const double expected = params.free_cost * octile(start, goal);
    check_path(r, grid, brute_cell_costs(grid, params), start, goal, expected);
    EXPECT_TRUE(rel_near(octile(start, goal),
                         octile_distance(goal.x - start.x, goal.y - start.y, goal.z - start.z),
                         1e-12));
  }
}

TEST(DijkstraOracle, BoxRuleForbidsCuttingCorners) {
  // 2D: a diagonal move between two occupied cells is illegal; the path must go around.
  //   . #
  //   # .
  {
    GridGeometry g;
    g.size_x = 2;
    g.size_y = 2;
    OccupancyGrid grid(g, CellState::free);
    grid.set(Cell{1, 0, 0}, CellState::occupied);
    grid.set(Cell{0, 1, 0}, CellState::occupied);
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, CostParams{}), Status::ok);
    EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{1, 1, 0}).status, Status::no_path);
  }
  // 3D: one occupied cell of the 2x2x2 box is enough to forbid the sqrt 3 move.
  for (std::int32_t i = 1; i < 7; ++i) {
    GridGeometry g;
    g.size_x = 2;
    g.size_y = 2;
    g.size_z = 2;
    OccupancyGrid grid(g, CellState::free);
    const Cell blocker{i & 1, (i >> 1) & 1, (i >> 2) & 1};
    grid.set(blocker, CellState::occupied);
    CostParams params;
    params.risk_radius_cells = 0;
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    const PlanResult r = planner.plan(Cell{0, 0, 0}, Cell{1, 1, 1});
    SCOPED_TRACE("blocker " + describe(blocker));
    ASSERT_EQ(r.status, Status::ok);
    const std::vector<double> costs = brute_cell_costs(grid, params);
    check_path(r, grid, costs, Cell{0, 0, 0}, Cell{1, 1, 1},
               dijkstra_cost(grid, costs, Cell{0, 0, 0}, Cell{1, 1, 1}));
    EXPECT_GT(r.cells.size(), 2u);
  }
}

}  // namespace
}  // namespace dsp::test
