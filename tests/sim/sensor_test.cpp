// The simulated range sensor: occlusion, range, coverage, unknown truth and the change list.
#include "dsp/sim/sensor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "property/oracle.hpp"

namespace dsp::sim {
namespace {

using test::all_cells;
using test::describe;

GridGeometry geometry(std::int32_t sx, std::int32_t sy, std::int32_t sz = 1) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  return g;
}

double distance(const Cell& a, const Cell& b) {
  const double dx = a.x - b.x;
  const double dy = a.y - b.y;
  const double dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// Every cell with its centre within R of `robot` is free in `map` (the truth being all free).
void expect_full_coverage(const OccupancyGrid& map, const Cell& robot, double range) {
  std::size_t missed = 0;
  for (const Cell& c : all_cells(map.geometry())) {
    const double d = distance(c, robot);
    if (d <= range && map.at(c) != CellState::free) {
      if (++missed <= 5) {
        ADD_FAILURE() << "cell " << describe(c) << " at distance " << d << " <= R = " << range
                      << " not observed from " << describe(robot);
      }
    }
    if (d > range) {
      EXPECT_EQ(map.at(c), CellState::unknown)
          << "cell " << describe(c) << " at distance " << d << " > R = " << range << " observed";
    }
  }
  EXPECT_EQ(missed, 0u) << "R = " << range;
}

TEST(Sensor, RayCountGrowsWithTheRange) {
  EXPECT_EQ(ray_count(10.0, false), static_cast<std::size_t>(std::ceil(40.0 * M_PI)));
  EXPECT_EQ(ray_count(10.0, true), static_cast<std::size_t>(std::ceil(800.0 * M_PI)));
  EXPECT_EQ(ray_count(0.1, false), 8u);
  EXPECT_EQ(ray_count(0.1, true), 26u);
}

TEST(Sensor, OpenSpace2dEveryCellWithinRangeIsObserved) {
  for (const double range : {0.5, 1.0, 1.5, 2.0, 2.9, 3.7, 5.0, 8.0, 12.5, 20.0, 31.0}) {
    const OccupancyGrid truth(geometry(71, 71), CellState::free);
    OccupancyGrid map(truth.geometry(), CellState::unknown);
    const Cell robot{35, 35, 0};
    const std::vector<CellUpdate> changes = sense(truth, map, robot, range);
    expect_full_coverage(map, robot, range);
    EXPECT_EQ(changes.size(), map.count(CellState::free));
  }
}

TEST(Sensor, OpenSpace2dNearTheBorder) {
  const OccupancyGrid truth(geometry(30, 20), CellState::free);
  for (const Cell robot : {Cell{0, 0, 0}, Cell{29, 19, 0}, Cell{3, 19, 0}}) {
    OccupancyGrid map(truth.geometry(), CellState::unknown);
    (void)sense(truth, map, robot, 9.0);
    expect_full_coverage(map, robot, 9.0);
  }
}

TEST(Sensor, OpenSpace3dEveryCellWithinRangeIsObserved) {
  for (const double range : {0.5, 1.0, 1.5, 1.8, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0, 12.0}) {
    const OccupancyGrid truth(geometry(27, 27, 27), CellState::free);
    OccupancyGrid map(truth.geometry(), CellState::unknown);
    const Cell robot{13, 13, 13};
    (void)sense(truth, map, robot, range);
    expect_full_coverage(map, robot, range);
  }
}

TEST(Sensor, OpenSpace3dNearTheBorderAndOffCentre) {
  const OccupancyGrid truth(geometry(20, 15, 6), CellState::free);
  for (const Cell robot : {Cell{0, 0, 0}, Cell{19, 14, 5}, Cell{7, 3, 2}}) {
    OccupancyGrid map(truth.geometry(), CellState::unknown);
    (void)sense(truth, map, robot, 7.3);
    expect_full_coverage(map, robot, 7.3);
  }
}

TEST(Sensor, AWallBlocksSight2d) {
  OccupancyGrid truth(geometry(31, 31), CellState::free);
  for (std::int32_t y = 0; y < 31; ++y)
    truth.set(Cell{20, y, 0}, CellState::occupied);
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  const Cell robot{12, 15, 0};
  const double range = 14.0;
  (void)sense(truth, map, robot, range);
  std::size_t wall_seen = 0;
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.x > 20) {
      EXPECT_EQ(map.at(c), CellState::unknown) << "seen through the wall: " << describe(c);
    } else if (c.x == 20) {
      EXPECT_NE(map.at(c), CellState::free) << describe(c);
      wall_seen += map.at(c) == CellState::occupied;
      if (distance(c, robot) <= 9.0) {  // the wall straight ahead is seen
        EXPECT_EQ(map.at(c), CellState::occupied) << describe(c);
      }
    } else if (distance(c, robot) <= range) {
      EXPECT_EQ(map.at(c), CellState::free) << "not seen in front of the wall: " << describe(c);
    }
  }
  EXPECT_GE(wall_seen, 19u);  // |y - 15| <= sqrt(14^2 - 8^2) = 11.5: 23 cells in range
}

TEST(Sensor, AWallBlocksSight3d) {
  OccupancyGrid truth(geometry(20, 20, 8), CellState::free);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.y == 12)
      truth.set(c, CellState::occupied);
  }
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  const Cell robot{10, 6, 3};
  (void)sense(truth, map, robot, 10.0);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.y > 12) {
      EXPECT_EQ(map.at(c), CellState::unknown) << "seen through the wall: " << describe(c);
    } else if (c.y == 12) {
      EXPECT_NE(map.at(c), CellState::free) << describe(c);
    } else if (distance(c, robot) <= 10.0) {
      EXPECT_EQ(map.at(c), CellState::free) << describe(c);
    }
  }
  EXPECT_EQ(map.at(Cell{10, 12, 3}), CellState::occupied);
}

// A diagonal wall (x + y == 15) has only corner contacts between its cells: rays through those
// corners (the 45-degree rays exist: the ray count is a multiple of 8) must not pass.
TEST(Sensor, ADiagonalWallIsSealedAtItsCorners) {
  const double range = 10.15;
  ASSERT_EQ(ray_count(range, false) % 8, 0u);
  OccupancyGrid truth(geometry(25, 25), CellState::free);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.x + c.y == 15)
      truth.set(c, CellState::occupied);
  }
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  const Cell robot{3, 3, 0};  // the 45-degree ray passes the corner between (7,7) and (8,8)
  (void)sense(truth, map, robot, range);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.x + c.y > 15) {
      EXPECT_EQ(map.at(c), CellState::unknown) << "seen through the diagonal wall: " << describe(c);
    }
  }
  EXPECT_EQ(map.at(Cell{7, 7, 0}), CellState::free);
  EXPECT_EQ(map.at(Cell{7, 8, 0}), CellState::occupied);
  EXPECT_EQ(map.at(Cell{8, 7, 0}), CellState::occupied);
}

// The digital plane x + y + z == 18 touches itself only along edges and at corners.
TEST(Sensor, ADiagonalPlaneIsSealed3d) {
  OccupancyGrid truth(geometry(16, 16, 16), CellState::free);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.x + c.y + c.z == 18)
      truth.set(c, CellState::occupied);
  }
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  (void)sense(truth, map, Cell{4, 4, 4}, 12.0);
  std::size_t plane_seen = 0;
  for (const Cell& c : all_cells(truth.geometry())) {
    if (c.x + c.y + c.z > 18) {
      EXPECT_EQ(map.at(c), CellState::unknown) << "seen through the plane: " << describe(c);
    }
    plane_seen += map.at(c) == CellState::occupied;
  }
  EXPECT_GT(plane_seen, 20u);
}

TEST(Sensor, RangeLimitHoldsWithObstacles) {
  std::mt19937 rng(7);
  OccupancyGrid truth = test::random_grid(rng, geometry(40, 40), 0.1, 0.0);
  const Cell robot{20, 20, 0};
  truth.set(robot, CellState::free);
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  (void)sense(truth, map, robot, 6.5);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (map.at(c) != CellState::unknown) {
      EXPECT_LE(distance(c, robot), 6.5) << describe(c);
      EXPECT_EQ(map.at(c), truth.at(c)) << "observed a wrong state at " << describe(c);
    }
  }
}

// Truth-unknown cells are opaque and never observed: a prior that says "occupied" everywhere
// keeps saying so there (and behind them), while the visible free cells are corrected.
TEST(Sensor, UnknownTruthIsOpaqueAndUnobserved) {
  OccupancyGrid truth(geometry(30, 30), CellState::free);
  for (std::int32_t y = 0; y < 30; ++y)
    truth.set(Cell{18, y, 0}, CellState::unknown);
  for (std::int32_t y = 14; y <= 16; ++y)
    truth.set(Cell{5, y, 0}, CellState::unknown);
  OccupancyGrid map(truth.geometry(), CellState::occupied);
  const Cell robot{10, 15, 0};
  (void)sense(truth, map, robot, 12.0);
  for (const Cell& c : all_cells(truth.geometry())) {
    if (truth.at(c) == CellState::unknown || c.x > 18) {
      EXPECT_EQ(map.at(c), CellState::occupied) << "observed " << describe(c);
    }
  }
  EXPECT_EQ(map.at(Cell{17, 15, 0}), CellState::free);
  EXPECT_EQ(map.at(Cell{6, 15, 0}), CellState::free);
  EXPECT_EQ(map.at(Cell{5, 12, 0}), CellState::free);
  // In the shadow of the unknown cells (5, 14..16):
  EXPECT_EQ(map.at(Cell{4, 15, 0}), CellState::occupied);
  EXPECT_EQ(map.at(Cell{3, 15, 0}), CellState::occupied);
}

TEST(Sensor, TheRobotsOwnCellIsSeen) {
  OccupancyGrid truth(geometry(5, 5), CellState::occupied);
  truth.set(Cell{2, 2, 0}, CellState::free);
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  map.set(Cell{2, 2, 0}, CellState::occupied);  // a wrong prior
  const std::vector<CellUpdate> changes = sense(truth, map, Cell{2, 2, 0}, 0.5);
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].cell, (Cell{2, 2, 0}));
  EXPECT_EQ(changes[0].state, CellState::free);
  EXPECT_EQ(map.at(Cell{2, 2, 0}), CellState::free);
  // Range 1: the four face neighbours (occupied) are seen, the diagonal ones are beyond 1.
  OccupancyGrid map1(truth.geometry(), CellState::unknown);
  (void)sense(truth, map1, Cell{2, 2, 0}, 1.0);
  EXPECT_EQ(map1.count(CellState::occupied), 4u);
  EXPECT_EQ(map1.count(CellState::free), 1u);
}

// The returned changes are exactly the cells whose state changed, each once, with the new state,
// appended to what the vector held; a second look from the same cell changes nothing.
TEST(Sensor, ChangesAreExactlyTheChangedCells) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const bool three_d = trial % 2 == 1;
    const GridGeometry g = three_d ? geometry(14, 12, 9) : geometry(40, 30);
    OccupancyGrid truth = test::random_grid(rng, g, 0.15, 0.05);
    OccupancyGrid map = test::random_grid(rng, g, 0.2, 0.5);
    const Cell robot = test::random_cell(rng, g);
    truth.set(robot, CellState::free);
    const OccupancyGrid before = map;
    std::vector<CellUpdate> changes = {CellUpdate{Cell{0, 0, 0}, CellState::unknown}};
    const double range = test::uniform(rng, 1.0, 9.0);
    sense(truth, map, robot, range, changes);
    ASSERT_FALSE(changes.empty());
    EXPECT_EQ(changes.front().cell, (Cell{0, 0, 0}));  // kept: appended, not cleared
    changes.erase(changes.begin());

    std::vector<std::size_t> listed;
    for (const CellUpdate& u : changes) {
      ASSERT_TRUE(g.contains(u.cell));
      listed.push_back(g.index(u.cell));
      EXPECT_EQ(map.at(u.cell), u.state) << describe(u.cell);
      EXPECT_EQ(u.state, truth.at(u.cell)) << describe(u.cell);
      EXPECT_LE(distance(u.cell, robot), range) << describe(u.cell);
    }
    std::vector<std::size_t> differing;
    for (std::size_t i = 0; i < map.size(); ++i) {
      if (map[i] != before[i])
        differing.push_back(i);
    }
    std::sort(listed.begin(), listed.end());
    EXPECT_TRUE(std::adjacent_find(listed.begin(), listed.end()) == listed.end())
        << "a cell is listed twice";
    EXPECT_EQ(listed, differing) << "trial " << trial;
    EXPECT_TRUE(sense(truth, map, robot, range).empty()) << "trial " << trial;
  }
}

TEST(Sensor, ProgrammerErrorsThrow) {
  const OccupancyGrid truth(geometry(5, 5), CellState::free);
  OccupancyGrid other(geometry(5, 6), CellState::unknown);
  OccupancyGrid map(truth.geometry(), CellState::unknown);
  EXPECT_THROW((void)sense(truth, other, Cell{1, 1, 0}, 3.0), std::invalid_argument);
  EXPECT_THROW((void)sense(truth, map, Cell{5, 1, 0}, 3.0), std::invalid_argument);
  EXPECT_THROW((void)sense(truth, map, Cell{1, 1, 0}, 0.0), std::invalid_argument);
  EXPECT_THROW((void)sense(truth, map, Cell{1, 1, 0}, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace dsp::sim
