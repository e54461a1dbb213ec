// Property tests of the smoother on random 2D and 3D maps with unknown cells and
// several cost parameters, against the independent supercover and line integral of
// smooth_oracle.hpp and the brute-force cost model of oracle.hpp:
//  - no segment's supercover holds an occupied cell or leaves the grid;
//  - the oracle's line integral equals the reported cost and is not above the plan's cost;
//  - each polyline segment costs no more than the grid path between its two vertices;
//  - start and goal kept; a polyline's vertices are cell centres of the path, in order;
//  - re-smoothing a polyline returns it unchanged;
//  - with r = 0 and no unknown cells, the polyline is never longer than the grid path;
//  - world points are origin + resolution x cell units.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"
#include "property/oracle.hpp"
#include "property/smooth_oracle.hpp"

namespace dsp::test {
namespace {

GridPoint centre_of(const Cell& c) {
  return {c.x + 0.5, c.y + 0.5, c.z + 0.5};
}

struct Counts {
  int plans = 0;
  int shortened = 0;
  int curved = 0;
};

/// One random map, a few random queries; every plan is smoothed both ways and checked.
void run_case(std::uint32_t seed, bool three_d, bool plain, Counts& counts) {
  std::mt19937 rng(seed);
  const std::int32_t sx = three_d ? uniform_int(rng, 3, 14) : uniform_int(rng, 3, 40);
  const std::int32_t sy = three_d ? uniform_int(rng, 3, 14) : uniform_int(rng, 3, 40);
  const std::int32_t sz = three_d ? uniform_int(rng, 2, 8) : 1;
  const GridGeometry g = random_geometry(rng, sx, sy, sz);
  static constexpr double kOccupied[] = {0.0, 0.1, 0.2, 0.3};
  static constexpr double kUnknown[] = {0.0, 0.05, 0.2};
  const double p_occ = kOccupied[uniform_int(rng, 0, 3)];
  const double p_unk = plain ? 0.0 : kUnknown[uniform_int(rng, 0, 2)];
  const OccupancyGrid grid = random_grid(rng, g, p_occ, p_unk);
  CostParams params = random_params(rng, 3);
  if (plain)
    params.risk_radius_cells = 0;
  SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
  const std::vector<double> costs = brute_cell_costs(grid, params);
  auto cost = [&](const Cell& c) { return costs[linear_index(g, c)]; };
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);

  for (int q = 0; q < 4; ++q) {
    const auto start = random_cell_in(rng, grid, {CellState::free, CellState::unknown});
    const auto goal = random_cell_in(rng, grid, {CellState::free, CellState::unknown});
    if (!start || !goal)
      return;
    const PlanResult plan = planner.plan(*start, *goal);
    if (!plan.ok())
      continue;
    ++counts.plans;
    SCOPED_TRACE("start " + describe(*start) + " goal " + describe(*goal));
    for (const SmoothKind kind : {SmoothKind::polyline, SmoothKind::curve}) {
      SCOPED_TRACE(std::string(to_string(kind)));
      SmoothOptions options;
      options.kind = kind;
      if (kind == SmoothKind::curve)
        options.spacing_m = g.resolution_m * uniform(rng, 0.2, 1.5);
      const SmoothResult r = smooth(planner, plan.cells, options);
      ASSERT_EQ(r.status, SmoothStatus::ok) << to_string(r.status);
      ASSERT_GE(r.vertices.size(), 1u);
      EXPECT_EQ(r.vertices.front(), centre_of(plan.cells.front()));
      EXPECT_EQ(r.vertices.back(), centre_of(plan.cells.back()));
      ASSERT_EQ(r.points.size(), r.vertices.size());
      for (std::size_t i = 0; i < r.vertices.size(); ++i) {
        EXPECT_NEAR(r.points[i].x, g.origin_m.x + r.vertices[i].x * g.resolution_m, 1e-9);
        EXPECT_NEAR(r.points[i].y, g.origin_m.y + r.vertices[i].y * g.resolution_m, 1e-9);
        EXPECT_NEAR(r.points[i].z, g.origin_m.z + r.vertices[i].z * g.resolution_m, 1e-9);
      }
      double total = 0.0;
      EXPECT_TRUE(oracle_check(g, cost, r, plan.cost, &total));
      EXPECT_TRUE(rel_near(plan.cost, r.input_cost, 1e-9));
      // The same guarantee holds through the explicit cost view.
      const SmoothResult rv = smooth(CostView{g, costs}, plan.cells, options);
      ASSERT_EQ(rv.status, SmoothStatus::ok);
      EXPECT_EQ(rv.vertices, r.vertices);

      if (kind == SmoothKind::polyline) {
        ASSERT_EQ(r.path_index.size(), r.vertices.size());
        EXPECT_EQ(r.path_index.front(), 0u);
        EXPECT_EQ(r.path_index.back(), plan.cells.size() - 1);
        // Grid cost between consecutive vertices, summed from the plan's moves.
        std::vector<double> prefix(plan.cells.size(), 0.0);
        for (std::size_t i = 1; i < plan.cells.size(); ++i)
          prefix[i] = prefix[i - 1] + move_cost(costs, g, plan.cells[i - 1], plan.cells[i]);
        for (std::size_t k = 0; k < r.vertices.size(); ++k) {
          EXPECT_EQ(r.vertices[k], centre_of(plan.cells[r.path_index[k]]));
          if (k == 0)
            continue;
          EXPECT_LT(r.path_index[k - 1], r.path_index[k]);
          ScaledPoint a{};
          ScaledPoint b{};
          ASSERT_TRUE(to_scaled(r.vertices[k - 1], a) && to_scaled(r.vertices[k], b));
          const double seg = oracle_line_integral(g, cost, a, b);
          const double budget = prefix[r.path_index[k]] - prefix[r.path_index[k - 1]];
          EXPECT_LE(seg, budget + 1e-9 * std::max(1.0, budget)) << "segment " << k;
        }
        if (r.vertices.size() < plan.cells.size())
          ++counts.shortened;
        // Re-smoothing the polyline changes nothing.
        std::vector<Cell> corners;
        for (const std::size_t i : r.path_index)
          corners.push_back(plan.cells[i]);
        const SmoothResult again = smooth(planner, corners, options);
        ASSERT_EQ(again.status, SmoothStatus::ok);
        EXPECT_EQ(again.vertices, r.vertices);
        EXPECT_FALSE(again.improved);
        if (plain) {
          EXPECT_LE(r.length_cells, plan.length_cells * (1.0 + 1e-9));
          EXPECT_TRUE(rel_near(r.length_cells * params.free_cost, total, 1e-9));
        }
      } else {
        if (r.curve_fallbacks + 1 < r.path_index.size())
          ++counts.curved;
        // The curve passes through the polyline's vertices, which are cell centres of the path.
        for (const std::size_t i : r.path_index) {
          const GridPoint c = centre_of(plan.cells[i]);
          EXPECT_NE(std::find(r.vertices.begin(), r.vertices.end(), c), r.vertices.end());
        }
        // Consecutive samples no farther apart than the spacing (a fallback keeps the chord).
        if (r.curve_fallbacks == 0) {
          for (std::size_t i = 1; i < r.vertices.size(); ++i) {
            const double dx = r.vertices[i].x - r.vertices[i - 1].x;
            const double dy = r.vertices[i].y - r.vertices[i - 1].y;
            const double dz = r.vertices[i].z - r.vertices[i - 1].z;
            EXPECT_LE(std::sqrt(dx * dx + dy * dy + dz * dz) * g.resolution_m,
                      options.spacing_m + 1e-3 * g.resolution_m);
          }
        }
      }
    }
    if (::testing::Test::HasFatalFailure())
      return;
  }
}

void run_many(std::uint32_t first, int n, bool three_d, bool plain) {
  Counts counts;
  for (int k = 0; k < n; ++k) {
    run_case(first + static_cast<std::uint32_t>(k), three_d, plain, counts);
    if (::testing::Test::HasFatalFailure())
      return;
  }
  // The property must have been exercised, not skipped: most plans are smoothed into fewer
  // vertices, and curves are kept somewhere.
  EXPECT_GT(counts.plans, n);
  EXPECT_GT(counts.shortened, counts.plans / 4);
  EXPECT_GT(counts.curved, 0);
}

TEST(SmoothProperty, RandomGrids2d) {
  run_many(120000u, 300, false, false);
}

TEST(SmoothProperty, RandomGrids3d) {
  run_many(130000u, 150, true, false);
}

TEST(SmoothProperty, WithoutRiskAndUnknownNeverLonger2d) {
  run_many(140000u, 200, false, true);
}

TEST(SmoothProperty, WithoutRiskAndUnknownNeverLonger3d) {
  run_many(150000u, 100, true, true);
}

}  // namespace
}  // namespace dsp::test
