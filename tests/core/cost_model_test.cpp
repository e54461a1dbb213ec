// Hand-checked cases of the cost model. The cell-by-cell brute-force comparison on random grids
// is in tests/property/risk_bruteforce_test.cpp.
#include "dsp/cost_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>

namespace dsp {
namespace {

OccupancyGrid grid_2d(std::int32_t sx, std::int32_t sy) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  return OccupancyGrid(g);
}

TEST(CostParams, DefaultsAreTheReleasedOnes) {
  const CostParams p;
  EXPECT_EQ(p.free_cost, 1.0);
  EXPECT_EQ(p.unknown_cost, 10000.0);
  EXPECT_EQ(p.risk_radius_cells, 2);
  EXPECT_EQ(p.risk_formula, RiskFormula::released);
  EXPECT_EQ(p.validate(), Status::ok);
}

TEST(CostParams, RejectsBadValues) {
  auto with = [](auto change) {
    CostParams p;
    change(p);
    return p.validate();
  };
  EXPECT_EQ(with([](CostParams& p) { p.free_cost = -1.0; }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.free_cost = 0.0; }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.unknown_cost = 0.5; }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.risk_radius_cells = -1; }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.risk_radius_cells = 1000; }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.free_cost = std::nan(""); }), Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.unknown_cost = std::numeric_limits<double>::infinity(); }),
            Status::invalid_parameters);
  EXPECT_EQ(with([](CostParams& p) { p.unknown_cost = p.free_cost; }), Status::ok);
}

TEST(RiskLayer, ReleasedFormulaAroundOneObstacle) {
  OccupancyGrid g = grid_2d(7, 7);
  g.set(Cell{3, 3, 0}, CellState::occupied);
  CostParams p;  // C_u = 10000, r = 2
  const std::vector<double> c = cell_costs(g, p);
  const GridGeometry& geo = g.geometry();
  EXPECT_TRUE(std::isinf(c[geo.index(Cell{3, 3, 0})]));
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{4, 3, 0})], 1.0 + 10000.0 / 3.0);   // d^2 = 1
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{4, 4, 0})], 1.0 + 10000.0 / 4.0);   // d^2 = 2
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{5, 5, 0})], 1.0 + 10000.0 / 10.0);  // d^2 = 8, corner of box
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{1, 4, 0})], 1.0 + 10000.0 / 7.0);   // d^2 = 5
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{6, 3, 0})], 1.0);                   // outside the box
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{0, 0, 0})], 1.0);
}

TEST(RiskLayer, PaperFormulaUsesStrictRadius) {
  OccupancyGrid g = grid_2d(7, 7);
  g.set(Cell{3, 3, 0}, CellState::occupied);
  CostParams p;
  p.risk_formula = RiskFormula::paper;
  const std::vector<double> c = cell_costs(g, p);
  const GridGeometry& geo = g.geometry();
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{4, 3, 0})], 1.0 + 10000.0 / 2.0);                   // d = 1
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{4, 4, 0})], 1.0 + 10000.0 / (std::sqrt(2.0) + 1));  // d = 1.41
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{5, 3, 0})], 1.0);  // d = 2 is not < r = 2
  EXPECT_DOUBLE_EQ(c[geo.index(Cell{5, 5, 0})], 1.0);
}

TEST(RiskLayer, UnknownCellsAddRiskToUnknownCost) {
  OccupancyGrid g = grid_2d(3, 1);
  g.set(Cell{0, 0, 0}, CellState::occupied);
  g.set(Cell{1, 0, 0}, CellState::unknown);
  CostParams p;
  p.unknown_cost = 100.0;
  p.risk_radius_cells = 1;
  const std::vector<double> c = cell_costs(g, p);
  EXPECT_DOUBLE_EQ(c[1], 100.0 + 100.0 / 3.0);
  EXPECT_DOUBLE_EQ(c[2], 1.0);
}

TEST(RiskLayer, RadiusZeroMeansNoRisk) {
  OccupancyGrid g = grid_2d(3, 3);
  g.set(Cell{1, 1, 0}, CellState::occupied);
  CostParams p;
  p.risk_radius_cells = 0;
  const std::vector<double> c = cell_costs(g, p);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i != g.geometry().index(Cell{1, 1, 0})) {
      EXPECT_DOUBLE_EQ(c[i], 1.0);
    }
  }
}

TEST(RiskLayer, ObstacleDistanceIn3d) {
  GridGeometry geo;
  geo.size_x = geo.size_y = geo.size_z = 5;
  OccupancyGrid g(geo);
  g.set(Cell{0, 0, 0}, CellState::occupied);
  const std::vector<std::int32_t> d2 = obstacle_distance_sq(g, 2);
  EXPECT_EQ(d2[geo.index(Cell{0, 0, 0})], 0);
  EXPECT_EQ(d2[geo.index(Cell{1, 1, 1})], 3);
  EXPECT_EQ(d2[geo.index(Cell{2, 2, 2})], 12);
  EXPECT_EQ(d2[geo.index(Cell{3, 0, 0})], kNoObstacle);
}

TEST(Octile, ExactShortestLengthsOnAnEmptyGrid) {
  EXPECT_DOUBLE_EQ(octile_distance(0, 0, 0), 0.0);
  EXPECT_DOUBLE_EQ(octile_distance(3, 0, 0), 3.0);
  EXPECT_DOUBLE_EQ(octile_distance(-3, 2, 0), 1.0 + 2.0 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(octile_distance(1, 1, 1), std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(octile_distance(4, -2, 1), 2.0 + std::sqrt(2.0) * 1.0 + std::sqrt(3.0) * 1.0);
}

// The branch-free sort of octile_distance gives the sums of a sort by swaps, bit for bit (the
// heuristic, hence every key, must not change with it).
TEST(Octile, EqualsTheSumsOfASortBySwaps) {
  const auto by_swaps = [](std::int32_t dx, std::int32_t dy, std::int32_t dz) {
    double a = std::abs(static_cast<double>(dx));
    double b = std::abs(static_cast<double>(dy));
    double c = std::abs(static_cast<double>(dz));
    if (a < b)
      std::swap(a, b);
    if (b < c)
      std::swap(b, c);
    if (a < b)
      std::swap(a, b);
    return (a - b) + std::sqrt(2.0) * (b - c) + std::sqrt(3.0) * c;
  };
  for (std::int32_t dx = -12; dx <= 12; ++dx) {
    for (std::int32_t dy = -12; dy <= 12; ++dy) {
      for (std::int32_t dz = -12; dz <= 12; ++dz)
        ASSERT_EQ(octile_distance(dx, dy, dz), by_swaps(dx, dy, dz))
            << dx << " " << dy << " " << dz;
    }
  }
  constexpr std::int32_t big = std::numeric_limits<std::int32_t>::max();
  for (const std::int32_t a : {big, -big, big - 1, 100000, -99999, 7}) {
    for (const std::int32_t b : {0, 1, -big, 65536, -3})
      ASSERT_EQ(octile_distance(a, b, a / 2), by_swaps(a, b, a / 2)) << a << " " << b;
  }
}

}  // namespace
}  // namespace dsp
