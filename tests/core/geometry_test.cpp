#include "dsp/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "dsp/grid.hpp"

namespace dsp {
namespace {

GridGeometry make(std::int32_t sx, std::int32_t sy, std::int32_t sz, double res, Point origin) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = res;
  g.origin_m = origin;
  return g;
}

TEST(GridGeometry, IndexAndCellAreInverse) {
  const GridGeometry g = make(7, 5, 3, 1.0, {});
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    const Cell c = g.cell(i);
    ASSERT_TRUE(g.contains(c));
    EXPECT_EQ(g.index(c), i);
  }
  EXPECT_EQ(g.index(Cell{1, 2, 1}), 1u + 7u * (2u + 5u * 1u));
}

TEST(GridGeometry, WorldPositionIsCellCentre) {
  const GridGeometry g = make(10, 20, 1, 0.05, Point{-10.0, -5.0, 0.0});
  const Point p = g.to_world(Cell{3, 4, 0});
  EXPECT_DOUBLE_EQ(p.x, -10.0 + 3.5 * 0.05);
  EXPECT_DOUBLE_EQ(p.y, -5.0 + 4.5 * 0.05);
  EXPECT_DOUBLE_EQ(p.z, 0.5 * 0.05);
}

TEST(GridGeometry, WorldToCellRoundTripsAndRejectsOutside) {
  const GridGeometry g = make(6, 4, 3, 0.25, Point{1.0, 2.0, -1.0});
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    const Cell c = g.cell(i);
    const auto back = g.to_cell(g.to_world(c));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, c);
  }
  // The cell's box is half-open: its minimum corner belongs to it, its maximum does not.
  EXPECT_EQ(g.to_cell(Point{1.0, 2.0, -1.0}), (Cell{0, 0, 0}));
  EXPECT_FALSE(g.to_cell(Point{1.0 + 6 * 0.25, 2.1, -0.9}).has_value());
  EXPECT_FALSE(g.to_cell(Point{0.99, 2.1, -0.9}).has_value());
  EXPECT_FALSE(g.to_cell(Point{1.1, 2.1, -1.01}).has_value());
  EXPECT_FALSE(g.to_cell(Point{std::nan(""), 2.1, -0.9}).has_value());
}

TEST(GridGeometry, TwoDimensionalGridIgnoresZ) {
  const GridGeometry g = make(3, 3, 1, 1.0, {});
  EXPECT_TRUE(g.is_2d());
  EXPECT_EQ(g.to_cell(Point{1.5, 2.5, 123.0}), (Cell{1, 2, 0}));
}

TEST(GridGeometry, Validity) {
  EXPECT_TRUE(make(1, 1, 1, 1.0, {}).valid());
  EXPECT_FALSE(make(0, 1, 1, 1.0, {}).valid());
  EXPECT_FALSE(make(1, -1, 1, 1.0, {}).valid());
  EXPECT_FALSE(make(1, 1, 0, 1.0, {}).valid());
  EXPECT_FALSE(make(1, 1, 1, 0.0, {}).valid());
  EXPECT_FALSE(make(1, 1, 1, -1.0, {}).valid());
  EXPECT_FALSE(make(1, 1, 1, std::numeric_limits<double>::infinity(), {}).valid());
  EXPECT_FALSE(make(1, 1, 1, 1.0, Point{std::nan(""), 0, 0}).valid());
  EXPECT_FALSE(make(100000, 100000, 1000, 1.0, {}).valid());  // too many cells
}

TEST(OccupancyGrid, IsAValueWithContiguousStorage) {
  const GridGeometry g = make(4, 3, 2, 1.0, {});
  OccupancyGrid a(g, CellState::unknown);
  EXPECT_EQ(a.size(), 24u);
  EXPECT_EQ(a.count(CellState::unknown), 24u);
  a.set(Cell{3, 2, 1}, CellState::occupied);
  EXPECT_EQ(a[g.index(Cell{3, 2, 1})], CellState::occupied);
  OccupancyGrid b = a;
  b.set(Cell{0, 0, 0}, CellState::free);
  EXPECT_EQ(a.at(Cell{0, 0, 0}), CellState::unknown);
  EXPECT_NE(a, b);
  EXPECT_EQ(b.count(CellState::free), 1u);
  EXPECT_THROW(OccupancyGrid(make(0, 1, 1, 1.0, {})), std::invalid_argument);
}

TEST(OccupancyGrid, TakesCellsOfTheRightCount) {
  const GridGeometry g = make(3, 2, 1, 1.0, {});
  std::vector<CellState> cells(6, CellState::free);
  cells[4] = CellState::occupied;
  const OccupancyGrid grid(g, cells);
  EXPECT_EQ(grid.dense(), cells);
  EXPECT_EQ(grid.at(Cell{1, 1, 0}), CellState::occupied);
  EXPECT_EQ(grid.count(CellState::free), 5u);
  EXPECT_THROW(OccupancyGrid(g, std::vector<CellState>(5)), std::invalid_argument);
  EXPECT_THROW(OccupancyGrid(make(0, 1, 1, 1.0, {}), std::vector<CellState>{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace dsp
