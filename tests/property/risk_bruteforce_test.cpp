// Property test: the risk layer and cell costs of the library against the brute-force evaluation
// of the contract in oracle.hpp, cell by cell, on random 2D and 3D grids, before and after cell
// updates.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

struct Shape {
  std::int32_t sx, sy, sz;
};

/// Sizes covering 1-cell, 1-wide and 1-high grids, 2D and 3D.
Shape random_shape(std::mt19937& rng, std::int32_t case_index) {
  switch (case_index % 10) {
    case 0:
      return {1, 1, 1};
    case 1:
      return {1, uniform_int(rng, 1, 30), 1};
    case 2:
      return {uniform_int(rng, 1, 30), 1, 1};
    case 3:
      return {1, 1, uniform_int(rng, 2, 12)};
    case 4:
      return {1, uniform_int(rng, 1, 10), uniform_int(rng, 2, 10)};
    case 5:
    case 6:
      return {uniform_int(rng, 1, 10), uniform_int(rng, 1, 10), uniform_int(rng, 2, 8)};
    default:
      return {uniform_int(rng, 1, 35), uniform_int(rng, 1, 35), 1};
  }
}

double random_density(std::mt19937& rng) {
  static constexpr double kDensities[] = {0.0, 0.02, 0.1, 0.25, 0.5, 0.8, 1.0};
  return kDensities[uniform_int(rng, 0, 6)];
}

/// Compares every cell's C(v) of `actual` with the oracle (occupied cells must be +infinity).
void expect_costs_equal(const std::vector<double>& expected, const std::vector<double>& actual,
                        const OccupancyGrid& grid, const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  int reported = 0;
  for (std::size_t i = 0; i < expected.size() && reported < 5; ++i) {
    if (grid[i] == CellState::occupied) {
      if (!(std::isinf(actual[i]) && actual[i] > 0)) {
        ADD_FAILURE() << what << ": occupied cell " << i << " has cost " << actual[i];
        ++reported;
      }
      continue;
    }
    const auto r = rel_near(expected[i], actual[i], 1e-12);
    if (!r) {
      ADD_FAILURE() << what << ": cell " << i << " " << describe(all_cells(grid.geometry())[i])
                    << ": " << r.message();
      ++reported;
    }
  }
}

std::vector<double> planner_costs(const Planner& planner) {
  std::vector<double> out;
  for (const Cell& c : all_cells(planner.grid().geometry())) {
    out.push_back(planner.cell_cost(c));
  }
  return out;
}

TEST(RiskBruteforce, ObstacleDistanceSqMatchesBruteForce) {
  int failing_cases = 0;
  for (std::int32_t k = 0; k < 400 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 1000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const Shape s = random_shape(rng, k);
    const GridGeometry g = random_geometry(rng, s.sx, s.sy, s.sz);
    const OccupancyGrid grid = random_grid(rng, g, random_density(rng), 0.15);
    const std::int32_t r = uniform_int(rng, 0, 4);
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) +
                 " r=" + std::to_string(r));
    const bool had_failure = HasFailure();

    const std::vector<std::int32_t> expected = brute_obstacle_distance_sq(grid, r);
    const std::vector<std::int32_t> actual = obstacle_distance_sq(grid, r);
    ASSERT_EQ(actual.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      if (actual[i] != expected[i]) {
        ADD_FAILURE() << "cell " << describe(all_cells(g)[i]) << ": expected " << expected[i]
                      << ", actual " << actual[i];
        break;
      }
    }
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid:\n" << render(grid);
      ++failing_cases;
    }
  }
}

TEST(RiskBruteforce, CellCostsMatchBruteForceForBothFormulas) {
  int failing_cases = 0;
  for (std::int32_t k = 0; k < 400 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 2000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const Shape s = random_shape(rng, k);
    const GridGeometry g = random_geometry(rng, s.sx, s.sy, s.sz);
    const OccupancyGrid grid = random_grid(rng, g, random_density(rng), uniform(rng, 0.0, 0.4));
    CostParams params = random_params(rng, 4);
    params.risk_formula = k % 2 == 0 ? RiskFormula::released : RiskFormula::paper;
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();

    const std::vector<double> expected = brute_cell_costs(grid, params);
    expect_costs_equal(expected, cell_costs(grid, params), grid, "dsp::cell_costs");

    // The per-cell functions, fed with the oracle's squared distance.
    const std::vector<std::int32_t> d2 = brute_obstacle_distance_sq(grid, params.risk_radius_cells);
    const std::vector<double> risk = brute_risk(grid, params);
    for (std::size_t i = 0; i < d2.size(); ++i) {
      if (grid[i] == CellState::occupied) {
        continue;
      }
      ASSERT_TRUE(rel_near(risk[i], risk_cost(d2[i], params), 1e-12))
          << "risk_cost(" << d2[i] << ") at cell " << i;
      ASSERT_TRUE(rel_near(expected[i], dsp::cell_cost(grid[i], d2[i], params), 1e-12))
          << "cell_cost(state, " << d2[i] << ") at cell " << i;
    }
    EXPECT_TRUE(std::isinf(dsp::cell_cost(CellState::occupied, 0, params)));

    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    expect_costs_equal(expected, planner_costs(planner), grid, "Planner::cell_cost");
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid:\n" << render(grid);
      ++failing_cases;
    }
  }
}

TEST(RiskBruteforce, PlannerCostsStayExactAfterUpdates) {
  int failing_cases = 0;
  for (std::int32_t k = 0; k < 300 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 3000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const Shape s = random_shape(rng, k);
    const GridGeometry g = random_geometry(rng, s.sx, s.sy, s.sz);
    OccupancyGrid model = random_grid(rng, g, random_density(rng), 0.1);
    CostParams params = random_params(rng, 4);
    params.risk_formula = k % 2 == 0 ? RiskFormula::released : RiskFormula::paper;
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();

    Planner planner;
    ASSERT_EQ(planner.set_map(model, params), Status::ok);
    const std::vector<Cell> cells = all_cells(g);
    const std::int32_t n = static_cast<std::int32_t>(model.size());
    for (int step = 0; step < 6; ++step) {
      SCOPED_TRACE("update step " + std::to_string(step));
      // A batch of distinct cells; about half of the occupied cells picked are freed, which
      // must remove their risk from the neighbourhood.
      std::set<std::size_t> picked;
      const std::int32_t count = uniform_int(rng, 1, std::max(1, n / 3));
      std::vector<CellUpdate> updates;
      for (std::int32_t j = 0; j < count; ++j) {
        const std::size_t i = static_cast<std::size_t>(uniform_int(rng, 0, n - 1));
        if (!picked.insert(i).second) {
          continue;
        }
        const Cell c = cells[i];
        CellState next = random_state(rng, 0.3, 0.2);
        if (model.at(c) == CellState::occupied && chance(rng, 0.6)) {
          next = chance(rng, 0.8) ? CellState::free : CellState::unknown;
        }
        updates.push_back(CellUpdate{c, next});
        model.set(c, next);
      }
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
      ASSERT_TRUE(planner.grid() == model) << "Planner::grid() differs from the updated map";
      expect_costs_equal(brute_cell_costs(planner.grid(), params), planner_costs(planner), model,
                         "Planner::cell_cost after update_cells");
      if (HasFailure()) {
        break;
      }
    }
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid after the updates:\n" << render(model);
      ++failing_cases;
    }
  }
}

TEST(RiskBruteforce, FreeingTheOnlyObstacleRemovesAllRisk) {
  for (const RiskFormula formula : {RiskFormula::released, RiskFormula::paper}) {
    for (const std::int32_t sz : {1, 7}) {
      GridGeometry g;
      g.size_x = 9;
      g.size_y = 9;
      g.size_z = sz;
      OccupancyGrid grid(g, CellState::free);
      const Cell o{4, 4, sz == 1 ? 0 : 3};
      grid.set(o, CellState::occupied);
      CostParams params;
      params.free_cost = 1.5;
      params.unknown_cost = 100.0;
      params.risk_radius_cells = 4;
      params.risk_formula = formula;
      SCOPED_TRACE(describe(params) + " sz=" + std::to_string(sz));

      Planner planner;
      ASSERT_EQ(planner.set_map(grid, params), Status::ok);
      expect_costs_equal(brute_cell_costs(grid, params), planner_costs(planner), grid, "before");
      // A neighbour of the obstacle carries risk before the update...
      EXPECT_GT(planner.cell_cost(Cell{o.x + 1, o.y, o.z}), params.free_cost);

      const CellUpdate update{o, CellState::free};
      ASSERT_EQ(planner.update_cells({&update, 1}), Status::ok);
      // ... and no cell does after it.
      for (const Cell& c : all_cells(g)) {
        EXPECT_EQ(planner.cell_cost(c), params.free_cost) << describe(c);
      }
    }
  }
}

TEST(RiskBruteforce, OutsideOfTheGridProducesNoRisk) {
  for (const RiskFormula formula : {RiskFormula::released, RiskFormula::paper}) {
    GridGeometry g;
    g.size_x = 3;
    g.size_y = 2;
    g.size_z = 2;
    const OccupancyGrid grid(g, CellState::free);
    CostParams params;
    params.risk_radius_cells = 3;
    params.risk_formula = formula;
    for (const double c : cell_costs(grid, params)) {
      EXPECT_EQ(c, params.free_cost);
    }
    for (const std::int32_t d2 : obstacle_distance_sq(grid, 3)) {
      EXPECT_EQ(d2, kNoObstacle);
    }
  }
}

}  // namespace
}  // namespace dsp::test
