// The smoother's hand-made cases: corners between occupied cells, risk bands and
// unknown holes that the grid path went around, straight corridors, the curve's local
// fallback, and every kind of bad input. Paths are checked with the independent supercover and
// line integral of property/smooth_oracle.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"
#include "property/smooth_oracle.hpp"

namespace dsp {
namespace {

using test::oracle_check;

/// A 2D grid from text rows (row i is y = i): '.' free, '#' occupied, '?' unknown.
OccupancyGrid grid_from(const std::vector<std::string>& rows) {
  GridGeometry g;
  g.size_x = static_cast<std::int32_t>(rows.front().size());
  g.size_y = static_cast<std::int32_t>(rows.size());
  OccupancyGrid grid(g);
  for (std::int32_t y = 0; y < g.size_y; ++y) {
    for (std::int32_t x = 0; x < g.size_x; ++x) {
      const char c = rows[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      grid.set({x, y, 0}, c == '#'   ? CellState::occupied
                          : c == '?' ? CellState::unknown
                                     : CellState::free);
    }
  }
  return grid;
}

CostParams no_risk() {
  CostParams p;
  p.risk_radius_cells = 0;
  return p;
}

struct Planned {
  Planner planner;
  PlanResult plan;
};

Planned plan_on(const OccupancyGrid& grid, const CostParams& params, Cell start, Cell goal) {
  Planned p;
  EXPECT_EQ(p.planner.set_map(grid, params), Status::ok);
  p.plan = p.planner.plan(start, goal);
  EXPECT_TRUE(p.plan.ok());
  return p;
}

auto planner_cost(const Planner& planner) {
  return [&planner](const Cell& c) { return planner.cell_cost(c); };
}

/// Length of r (cell units) inside cells for which `inside` holds, by the oracle's line
/// integral of their indicator (a piece along a face of such a cell counts; a corner touch,
/// of length 0, does not).
template <class Pred>
double length_inside(const GridGeometry& g, const SmoothResult& r, Pred inside) {
  auto indicator = [&](const Cell& c) { return inside(c) ? 1.0 : 0.0; };
  double total = 0.0;
  for (std::size_t i = 1; i < r.vertices.size(); ++i) {
    test::ScaledPoint a{};
    test::ScaledPoint b{};
    EXPECT_TRUE(test::to_scaled(r.vertices[i - 1], a) && test::to_scaled(r.vertices[i], b));
    total += test::oracle_line_integral(g, indicator, a, b);
  }
  return total;
}

TEST(Smooth, DiagonalThroughACornerBetweenTwoOccupiedCellsIsRefused) {
  // The straight line from (0,0) to (3,3) passes through the corner (2,2) shared by the two
  // occupied cells (2,1) and (1,2).
  const OccupancyGrid grid = grid_from({
      "....",
      "..#.",
      ".#..",
      "....",
  });
  Planned p = plan_on(grid, no_risk(), {0, 0, 0}, {3, 3, 0});
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.vertices.size(), 2u);
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
  // The corner move itself, given as a path, is refused as input.
  const std::vector<Cell> corner{{1, 1, 0}, {2, 2, 0}};
  EXPECT_EQ(smooth(p.planner, corner).status, SmoothStatus::blocked_segment);
}

TEST(Smooth, DiagonalThroughACornerBetweenTwoOccupiedVoxelsIsRefused) {
  GridGeometry g;
  g.size_x = 4;
  g.size_y = 4;
  g.size_z = 4;
  OccupancyGrid grid(g);
  // The line from (0,0,0) to (3,3,3) passes through the point (2,2,2), the only point the
  // closed boxes of voxels (2,1,2) and (1,2,1) share.
  grid.set({2, 1, 2}, CellState::occupied);
  grid.set({1, 2, 1}, CellState::occupied);
  Planned p = plan_on(grid, no_risk(), {0, 0, 0}, {3, 3, 3});
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.vertices.size(), 2u);
  EXPECT_TRUE(oracle_check(g, planner_cost(p.planner), r, p.plan.cost));
  const std::vector<Cell> straight{{0, 0, 0}, {3, 3, 3}};
  EXPECT_EQ(smooth(p.planner, straight).status, SmoothStatus::blocked_segment);
}

TEST(Smooth, ShortcutAcrossAnUnknownHoleTheGridPathWentAroundIsRefused) {
  const OccupancyGrid grid = grid_from({
      "..............",
      "..............",
      ".....????.....",
      ".....????.....",
      ".....????.....",
      "..............",
      "..............",
  });
  Planned p = plan_on(grid, no_risk(), {0, 3, 0}, {13, 3, 0});
  ASSERT_LT(p.plan.cost, 100.0);  // the grid path went around the hole
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
  EXPECT_EQ(length_inside(grid.geometry(), r,
                          [&](const Cell& c) { return grid.at(c) == CellState::unknown; }),
            0.0);
  EXPECT_LT(r.length_cells, p.plan.length_cells);
  EXPECT_LT(r.vertices.size(), p.plan.cells.size());
}

TEST(Smooth, ShortcutAcrossARiskBandTheGridPathWentAroundIsRefused) {
  // An explicit cost view: a band of cost 100 at x = 10, y in [0, 6]; the path goes over it.
  GridGeometry g;
  g.size_x = 20;
  g.size_y = 9;
  std::vector<double> costs(g.cell_count(), 1.0);
  for (std::int32_t y = 0; y <= 6; ++y)
    costs[g.index({10, y, 0})] = 100.0;
  std::vector<Cell> path;
  for (std::int32_t y = 0; y <= 8; ++y)
    path.push_back({0, y, 0});
  for (std::int32_t x = 1; x <= 19; ++x)
    path.push_back({x, 8, 0});
  for (std::int32_t y = 7; y >= 0; --y)
    path.push_back({19, y, 0});
  const CostView view{g, costs};
  const SmoothResult r = smooth(view, path);
  ASSERT_TRUE(r.ok());
  auto cost = [&](const Cell& c) { return costs[g.index(c)]; };
  EXPECT_TRUE(oracle_check(g, cost, r, r.input_cost));
  EXPECT_EQ(length_inside(g, r, [&](const Cell& c) { return cost(c) > 1.0; }), 0.0);
  EXPECT_LT(r.length_cells, r.input_length_cells);
  // Without the band, the same path becomes one straight segment.
  const std::vector<double> flat(g.cell_count(), 1.0);
  const SmoothResult straight = smooth(CostView{g, flat}, path);
  ASSERT_TRUE(straight.ok());
  EXPECT_EQ(straight.vertices.size(), 2u);
}

TEST(Smooth, RiskBandOfTheCostModelIsNotCut) {
  // A wall with a gap far from the straight line: the grid path keeps away from the wall's risk
  // where it can; the smoothed path never costs more, by the oracle.
  const OccupancyGrid grid = grid_from({
      "......................",
      "......................",
      "..........#...........",
      "..........#...........",
      "..........#...........",
      "..........#...........",
      "......................",
      "......................",
  });
  CostParams params;
  params.risk_radius_cells = 3;
  params.unknown_cost = 50.0;
  Planned p = plan_on(grid, params, {0, 4, 0}, {21, 4, 0});
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
  EXPECT_LE(r.cost, p.plan.cost * (1.0 + 1e-12));
}

TEST(Smooth, StraightCorridorBecomesOneSegment) {
  const OccupancyGrid grid = grid_from({
      "##############################",
      "..............................",
      "##############################",
  });
  CostParams params;  // r = 2: the corridor's cells all carry risk
  Planned p = plan_on(grid, params, {0, 1, 0}, {29, 1, 0});
  ASSERT_EQ(p.plan.cells.size(), 30u);
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.vertices.size(), 2u);
  EXPECT_TRUE(r.improved);
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
  EXPECT_DOUBLE_EQ(r.length_cells, 29.0);
}

TEST(Smooth, StraightDiagonalAndVerticalCorridorsBecomeOneSegment3d) {
  GridGeometry g;
  g.size_x = 12;
  g.size_y = 12;
  g.size_z = 12;
  g.resolution_m = 0.25;
  OccupancyGrid grid(g);
  Planned p = plan_on(grid, CostParams{}, {1, 1, 1}, {10, 10, 10});
  const SmoothResult r = smooth(p.planner, p.plan.cells);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.vertices.size(), 2u);
  EXPECT_TRUE(oracle_check(g, planner_cost(p.planner), r, p.plan.cost));
  EXPECT_NEAR(r.length_m, 9.0 * std::sqrt(3.0) * 0.25, 1e-12);
  // A shaft one voxel wide (walls all around): one segment.
  OccupancyGrid shaft(g, CellState::occupied);
  for (std::int32_t z = 0; z < 12; ++z)
    shaft.set({5, 5, z}, CellState::free);
  Planned q = plan_on(shaft, CostParams{}, {5, 5, 0}, {5, 5, 11});
  const SmoothResult s = smooth(q.planner, q.plan.cells);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s.vertices.size(), 2u);
  EXPECT_TRUE(oracle_check(g, planner_cost(q.planner), s, q.plan.cost));
}

TEST(Smooth, StartAndGoalOnlyOrOneCell) {
  const OccupancyGrid grid = grid_from({"...", "...", "..."});
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  const std::vector<Cell> one{{1, 1, 0}};
  const SmoothResult r1 = smooth(planner, one);
  ASSERT_TRUE(r1.ok());
  EXPECT_EQ(r1.vertices.size(), 1u);
  EXPECT_FALSE(r1.improved);
  EXPECT_EQ(r1.cost, 0.0);
  const std::vector<Cell> two{{0, 0, 0}, {1, 1, 0}};
  const SmoothResult r2 = smooth(planner, two);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2.vertices.size(), 2u);
  EXPECT_FALSE(r2.improved);
  EXPECT_NEAR(r2.cost, std::sqrt(2.0), 1e-15);
}

TEST(Smooth, CurveFallsBackToThePolylineInATightCorner) {
  // A corridor one cell wide with a right-angle turn: any curve round the corner leaves it.
  const OccupancyGrid grid = grid_from({
      "##########",
      "........##",
      "#######.##",
      "#######.##",
      "#######.##",
      "#######...",
  });
  Planned p = plan_on(grid, no_risk(), {0, 1, 0}, {9, 5, 0});
  SmoothOptions options;
  options.kind = SmoothKind::curve;
  options.spacing_m = 0.3;
  const SmoothResult r = smooth(p.planner, p.plan.cells, options);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.kind, SmoothKind::curve);
  EXPECT_GE(r.curve_fallbacks, 1u);
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
}

TEST(Smooth, CurveIsKeptInTheOpen) {
  const OccupancyGrid grid = grid_from({
      "....................",
      "....................",
      "....................",
      "....................",
      "....................",
      "....................",
      "..........#.........",
      "..........#.........",
      "..........#.........",
      "..........#.........",
  });
  Planned p = plan_on(grid, no_risk(), {2, 9, 0}, {18, 9, 0});
  SmoothOptions options;
  options.kind = SmoothKind::curve;
  options.spacing_m = 0.5;
  const SmoothResult r = smooth(p.planner, p.plan.cells, options);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.improved);
  EXPECT_LT(r.curve_fallbacks + 1, r.path_index.size());
  EXPECT_GT(r.vertices.size(), r.path_index.size());
  EXPECT_TRUE(oracle_check(grid.geometry(), planner_cost(p.planner), r, p.plan.cost));
}

TEST(Smooth, BadInputGivesAStatus) {
  const OccupancyGrid grid = grid_from({
      "....",
      ".#..",
      "....",
  });
  Planner empty;
  const std::vector<Cell> path{{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(smooth(empty, path).status, SmoothStatus::no_map);
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  EXPECT_EQ(smooth(planner, std::vector<Cell>{}).status, SmoothStatus::empty_path);
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 0, 0}, {4, 0, 0}}).status,
            SmoothStatus::cell_out_of_map);
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 0, 0}, {0, 0, 1}}).status,
            SmoothStatus::cell_out_of_map);
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 0, 0}, {1, 1, 0}}).status,
            SmoothStatus::occupied_cell);
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 0, 0}, {0, 0, 0}}).status,
            SmoothStatus::repeated_cell);
  // Not neighbours, and the segment between them meets the occupied cell.
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 1, 0}, {3, 1, 0}}).status,
            SmoothStatus::blocked_segment);
  // Not neighbours but a free segment: accepted (an earlier polyline's vertices).
  EXPECT_EQ(smooth(planner, std::vector<Cell>{{0, 0, 0}, {3, 0, 0}}).status, SmoothStatus::ok);
  SmoothOptions bad;
  bad.spacing_m = -1.0;
  EXPECT_EQ(smooth(planner, path, bad).status, SmoothStatus::invalid_options);
  bad.spacing_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(smooth(planner, path, bad).status, SmoothStatus::invalid_options);
  bad.spacing_m = 1e-6;
  bad.kind = SmoothKind::curve;
  EXPECT_EQ(smooth(planner, path, bad).status, SmoothStatus::invalid_options);
  // Explicit cost views: wrong size, NaN or negative costs.
  const GridGeometry& g = grid.geometry();
  std::vector<double> costs(g.cell_count() - 1, 1.0);
  EXPECT_EQ(smooth(CostView{g, costs}, path).status, SmoothStatus::invalid_costs);
  costs.assign(g.cell_count(), 1.0);
  costs[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(smooth(CostView{g, costs}, path).status, SmoothStatus::invalid_costs);
  costs[3] = -1.0;
  EXPECT_EQ(smooth(CostView{g, costs}, path).status, SmoothStatus::invalid_costs);
  EXPECT_EQ(smooth(CostView{GridGeometry{}, {}}, path).status, SmoothStatus::invalid_costs);
  for (const SmoothStatus s :
       {SmoothStatus::ok, SmoothStatus::no_map, SmoothStatus::invalid_options,
        SmoothStatus::invalid_costs, SmoothStatus::grid_too_large, SmoothStatus::empty_path,
        SmoothStatus::cell_out_of_map, SmoothStatus::occupied_cell, SmoothStatus::repeated_cell,
        SmoothStatus::blocked_segment}) {
    EXPECT_NE(to_string(s), "unknown_status");
  }
}

}  // namespace
}  // namespace dsp
