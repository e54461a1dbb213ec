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

// ---- the robot's radius: a ball stamped around every occupied cell, then the cost model ----

/// Sparser obstacles than random_density, so that a ball of a few cells leaves room.
double radius_density(std::mt19937& rng) {
  static constexpr double kDensities[] = {0.0, 0.01, 0.03, 0.06, 0.12, 0.3};
  return kDensities[uniform_int(rng, 0, 5)];
}

TEST(RiskBruteforce, RobotRadiusBlocksTheStampedBallsAndRiskStartsOutsideThem) {
  int failing_cases = 0;
  std::size_t blocked_not_occupied = 0;
  for (std::int32_t k = 0; k < 400 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 5000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const Shape s = random_shape(rng, k);
    const GridGeometry g = random_geometry(rng, s.sx, s.sy, s.sz);
    const OccupancyGrid grid = random_grid(rng, g, radius_density(rng), uniform(rng, 0.0, 0.4));
    CostParams params = random_params(rng, 4);
    params.risk_formula = k % 2 == 0 ? RiskFormula::released : RiskFormula::paper;
    params.robot_radius_m = random_robot_radius(rng, g);
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();

    const OccupancyGrid body = brute_blocked_grid(grid, params.robot_radius_m);
    ASSERT_TRUE(blocked_grid(grid, params.robot_radius_m) == body) << "dsp::blocked_grid";
    blocked_not_occupied += body.count(CellState::occupied) - grid.count(CellState::occupied);
    const std::vector<double> expected = brute_cell_costs(grid, params);
    expect_costs_equal(expected, cell_costs(grid, params), body, "dsp::cell_costs");
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    expect_costs_equal(expected, planner_costs(planner), body, "Planner::cell_cost");
    EXPECT_TRUE(planner.grid() == grid) << "the planner's grid is the map, not the stamped one";
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid:\n" << render(grid);
      ++failing_cases;
    }
  }
  EXPECT_GT(blocked_not_occupied, 1000u) << "too few cells blocked by a radius to test it";
}

TEST(RiskBruteforce, RobotRadiusCostsStayExactAfterUpdates) {
  int failing_cases = 0;
  for (std::int32_t k = 0; k < 300 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 6000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const Shape s = random_shape(rng, k);
    const GridGeometry g = random_geometry(rng, s.sx, s.sy, s.sz);
    OccupancyGrid model = random_grid(rng, g, radius_density(rng), 0.1);
    CostParams params = random_params(rng, 4);
    params.robot_radius_m = random_robot_radius(rng, g);
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();

    Planner planner;
    ASSERT_EQ(planner.set_map(model, params), Status::ok);
    const std::vector<Cell> cells = all_cells(g);
    const std::int32_t n = static_cast<std::int32_t>(model.size());
    for (int step = 0; step < 6; ++step) {
      SCOPED_TRACE("update step " + std::to_string(step));
      // A few cells: new obstacles block their ball, freed ones unblock what no other occupied
      // cell still blocks.
      std::vector<CellUpdate> updates;
      for (std::int32_t j = uniform_int(rng, 1, std::max(1, n / 8)); j > 0; --j) {
        const Cell c = cells[static_cast<std::size_t>(uniform_int(rng, 0, n - 1))];
        CellState next = random_state(rng, 0.1, 0.2);
        if (model.at(c) == CellState::occupied && chance(rng, 0.6))
          next = chance(rng, 0.8) ? CellState::free : CellState::unknown;
        updates.push_back(CellUpdate{c, next});
        model.set(c, next);
      }
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
      ASSERT_TRUE(planner.grid() == model);
      const OccupancyGrid body = brute_blocked_grid(model, params.robot_radius_m);
      expect_costs_equal(brute_cell_costs(model, params), planner_costs(planner), body,
                         "Planner::cell_cost after update_cells");
      Planner fresh;
      ASSERT_EQ(fresh.set_map(model, params), Status::ok);
      for (const Cell& c : cells) {
        if (planner.cell_cost(c) != fresh.cell_cost(c)) {
          ADD_FAILURE() << "cell " << describe(c) << ": after updates " << planner.cell_cost(c)
                        << ", fresh " << fresh.cell_cost(c);
          break;
        }
      }
      if (HasFailure())
        break;
    }
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "grid after the updates:\n" << render(model);
      ++failing_cases;
    }
  }
}

TEST(RiskBruteforce, FreeingAnObstacleUnblocksOnlyWhatNoOtherBlocks) {
  for (const std::int32_t sz : {1, 9}) {
    GridGeometry g;
    g.size_x = 15;
    g.size_y = 11;
    g.size_z = sz;
    g.resolution_m = 0.1;
    OccupancyGrid grid(g, CellState::free);
    const std::int32_t z = sz == 1 ? 0 : 4;
    const Cell a{5, 5, z}, b{8, 5, z};  // balls of 2 cells overlap between them
    grid.set(a, CellState::occupied);
    grid.set(b, CellState::occupied);
    CostParams params;
    params.robot_radius_m = 0.2;
    SCOPED_TRACE("sz=" + std::to_string(sz));
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{7, 5, z})));  // both balls
    EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{3, 5, z})));  // a's alone
    const CellUpdate free_a{a, CellState::free};
    ASSERT_EQ(planner.update_cells({&free_a, 1}), Status::ok);
    grid.set(a, CellState::free);
    EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{7, 5, z})));  // still b's
    EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{6, 5, z})));  // b's too (2 cells)
    EXPECT_TRUE(std::isfinite(planner.cell_cost(Cell{5, 5, z})));
    EXPECT_TRUE(std::isfinite(planner.cell_cost(Cell{3, 5, z})));
    expect_costs_equal(brute_cell_costs(grid, params), planner_costs(planner),
                       brute_blocked_grid(grid, params.robot_radius_m), "after freeing a");
  }
}

/// Maps of several blocks (16 x 16 cells in 2D, 8 x 8 x 8 in 3D), most of them uniformly
/// unknown, a few known ones with obstacles near their faces: the blocks the cost layer computes
/// at all (within the risk radius plus the robot's of a known block) and the recomputations it
/// skips as unknown rock must reach as far as the robot's ball.
TEST(RiskBruteforce, RobotRadiusReachesIntoUnknownBlocks) {
  int failing_cases = 0;
  for (std::int32_t k = 0; k < 60 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 7000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const bool three_d = k % 2 == 1;
    const std::int32_t side = three_d ? 8 : 16;
    const GridGeometry g =
        three_d ? random_geometry(rng, 3 * side + uniform_int(rng, 0, 3), 2 * side, side + 2)
                : random_geometry(rng, 3 * side + uniform_int(rng, 0, 5), 2 * side + 3, 1);
    OccupancyGrid model(g, CellState::unknown);
    // One or two known blocks, with obstacles on their faces.
    for (int b = uniform_int(rng, 1, 2); b > 0; --b) {
      const Cell lo{side * uniform_int(rng, 0, 2), side * uniform_int(rng, 0, 1), 0};
      const Cell hi{std::min(lo.x + side, g.size_x) - 1, std::min(lo.y + side, g.size_y) - 1,
                    std::min(lo.z + side, g.size_z) - 1};
      model.fill(lo, hi, CellState::free);
      for (int o = uniform_int(rng, 1, 6); o > 0; --o) {
        Cell c{uniform_int(rng, lo.x, hi.x), uniform_int(rng, lo.y, hi.y),
               uniform_int(rng, lo.z, hi.z)};
        switch (uniform_int(rng, 0, 3)) {  // onto a face
          case 0:
            c.x = chance(rng, 0.5) ? lo.x : hi.x;
            break;
          case 1:
            c.y = chance(rng, 0.5) ? lo.y : hi.y;
            break;
          case 2:
            if (three_d)
              c.z = chance(rng, 0.5) ? lo.z : hi.z;
            break;
          default:
            break;
        }
        model.set(c, CellState::occupied);
      }
    }
    CostParams params = random_params(rng, 2);
    params.risk_radius_cells = uniform_int(rng, 0, 2);
    params.robot_radius_m = uniform(rng, 1.0, 7.0) * g.resolution_m;
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();
    Planner planner;
    ASSERT_EQ(planner.set_map(model, params), Status::ok);
    expect_costs_equal(brute_cell_costs(model, params), planner_costs(planner),
                       brute_blocked_grid(model, params.robot_radius_m), "set_map");
    // Obstacles freed and added on the faces, one batch at a time.
    for (int step = 0; step < 3 && !HasFailure(); ++step) {
      std::vector<CellUpdate> updates;
      for (const Cell& c : all_cells(g)) {
        if (model.at(c) == CellState::occupied && chance(rng, 0.5)) {
          updates.push_back(CellUpdate{c, CellState::free});
        } else if (model.at(c) == CellState::free && chance(rng, 0.01)) {
          updates.push_back(CellUpdate{c, CellState::occupied});
        }
      }
      for (const CellUpdate& u : updates)
        model.set(u.cell, u.state);
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
      expect_costs_equal(brute_cell_costs(model, params), planner_costs(planner),
                         brute_blocked_grid(model, params.robot_radius_m),
                         "update step " + std::to_string(step));
    }
    if (!had_failure && HasFailure())
      ++failing_cases;
  }
}

TEST(RiskBruteforce, LargeRobotRadiiUpToTheLimit) {
  for (std::int32_t k = 0; k < 24; ++k) {
    const std::uint32_t seed = 8000u + static_cast<std::uint32_t>(k);
    std::mt19937 rng(seed);
    const bool three_d = k % 3 == 2;
    const GridGeometry g =
        three_d ? random_geometry(rng, uniform_int(rng, 10, 30), uniform_int(rng, 10, 30),
                                  uniform_int(rng, 2, 20))
                : random_geometry(rng, uniform_int(rng, 20, 140), uniform_int(rng, 20, 140), 1);
    const OccupancyGrid grid = random_grid(rng, g, 0.002, 0.2);
    CostParams params = random_params(rng, 3);
    const double cells =
        three_d ? uniform(rng, 4.0, 12.0)
                : (k % 3 == 0 ? CostParams::kMaxRobotRadiusCells : uniform(rng, 4.0, 64.0));
    params.robot_radius_m = cells * g.resolution_m;
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const OccupancyGrid body = brute_blocked_grid(grid, params.robot_radius_m);
    ASSERT_TRUE(blocked_grid(grid, params.robot_radius_m) == body);
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    expect_costs_equal(brute_cell_costs(grid, params), planner_costs(planner), body, "set_map");
  }
}

}  // namespace
}  // namespace dsp::test
