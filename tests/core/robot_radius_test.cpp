// Hand-checked cases of the robot's radius (CostParams::robot_radius_m): its validation and its
// conversion to cells, the statuses of an end in the blocked zone, a narrow door, and radius 0
// against the planner without one. The oracle comparisons on random maps are in
// tests/property (risk_bruteforce_test, dijkstra_oracle_test, map_update_test).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"

namespace dsp {
namespace {

GridGeometry geometry(std::int32_t sx, std::int32_t sy, std::int32_t sz, double res) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = res;
  return g;
}

TEST(RobotRadius, RejectsNegativeNanInfiniteAndTooLargeRadii) {
  const GridGeometry g = geometry(10, 10, 1, 0.05);
  for (const double bad : {-0.01, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    CostParams p;
    p.robot_radius_m = bad;
    EXPECT_EQ(p.validate(), Status::invalid_parameters) << bad;
    EXPECT_EQ(p.validate(g), Status::invalid_parameters) << bad;
    Planner planner;
    EXPECT_EQ(planner.set_map(OccupancyGrid(g), p), Status::invalid_parameters) << bad;
    EXPECT_FALSE(planner.has_map());
  }
  CostParams p;
  p.robot_radius_m = CostParams::kMaxRobotRadiusCells * 0.05;  // exactly the limit: accepted
  EXPECT_EQ(p.validate(g), Status::ok);
  p.robot_radius_m = (CostParams::kMaxRobotRadiusCells + 1) * 0.05;
  EXPECT_EQ(p.validate(), Status::ok);  // metres alone: no limit
  EXPECT_EQ(p.validate(g), Status::invalid_parameters);
  Planner planner;
  EXPECT_EQ(planner.set_map(OccupancyGrid(g), p), Status::invalid_parameters);
  p.robot_radius_m = 0.0;
  EXPECT_EQ(p.validate(g), Status::ok);
}

TEST(RobotRadius, SquaredCellsOfDecimalRadii) {
  const GridGeometry g = geometry(10, 10, 1, 0.05);
  EXPECT_EQ(robot_radius_d2(0.0, g), 0);
  EXPECT_EQ(robot_radius_d2(0.049, g), 0);   // below one cell: the occupied cells alone
  EXPECT_EQ(robot_radius_d2(0.05, g), 1);    // one cell: the four (six) face neighbours
  EXPECT_EQ(robot_radius_d2(0.15, g), 9);    // 0.15 / 0.05 rounds below 3 in doubles
  EXPECT_EQ(robot_radius_d2(0.3, g), 36);    // 0.3 / 0.05 likewise
  EXPECT_EQ(robot_radius_d2(0.075, g), 2);   // 1.5 cells: 2.25 -> the diagonal (d2 = 2)
  EXPECT_EQ(robot_radius_d2(0.0707, g), 1);  // just below sqrt 2 cells
  const GridGeometry coarse = geometry(10, 10, 1, 0.2);
  EXPECT_EQ(robot_radius_d2(0.6, coarse), 9);
  EXPECT_EQ(robot_radius_d2(0.25, coarse), 1);
}

TEST(RobotRadius, BlockedZoneIsTheBallAroundAnObstacleIn2dAnd3d) {
  for (const std::int32_t sz : {1, 9}) {
    const GridGeometry g = geometry(9, 9, sz, 0.1);
    OccupancyGrid grid(g, CellState::free);
    const Cell o{4, 4, sz == 1 ? 0 : 4};
    grid.set(o, CellState::occupied);
    const OccupancyGrid body = blocked_grid(grid, 0.2);  // 2 cells
    std::size_t blocked = 0;
    for (std::int32_t z = 0; z < sz; ++z) {
      for (std::int32_t y = 0; y < 9; ++y) {
        for (std::int32_t x = 0; x < 9; ++x) {
          const std::int32_t d2 =
              (x - o.x) * (x - o.x) + (y - o.y) * (y - o.y) + (z - o.z) * (z - o.z);
          const bool in = body.at(Cell{x, y, z}) == CellState::occupied;
          EXPECT_EQ(in, d2 <= 4) << x << "," << y << "," << z;
          blocked += in ? 1 : 0;
        }
      }
    }
    EXPECT_EQ(blocked, sz == 1 ? 13u : 33u);  // lattice points of the disc / ball of radius 2
  }
}

TEST(RobotRadius, UnknownCellsAndTheEdgeBlockNothing) {
  const GridGeometry g = geometry(7, 7, 1, 1.0);
  OccupancyGrid grid(g, CellState::unknown);
  CostParams p;
  p.robot_radius_m = 2.0;
  p.risk_radius_cells = 0;
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, p), Status::ok);
  for (std::int32_t y = 0; y < 7; ++y) {
    for (std::int32_t x = 0; x < 7; ++x)
      EXPECT_EQ(planner.cell_cost(Cell{x, y, 0}), p.unknown_cost);  // the edge cells too
  }
  // An unknown cell near an obstacle is blocked (it keeps C_u only out of the ball).
  grid.set(Cell{3, 3, 0}, CellState::occupied);
  ASSERT_EQ(planner.set_map(grid, p), Status::ok);
  EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{3, 5, 0})));
  EXPECT_EQ(planner.cell_cost(Cell{3, 6, 0}), p.unknown_cost);
}

TEST(RobotRadius, RiskIsMeasuredFromTheBlockedCells) {
  const GridGeometry g = geometry(11, 1, 1, 0.5);
  OccupancyGrid grid(g, CellState::free);
  grid.set(Cell{0, 0, 0}, CellState::occupied);
  CostParams p;
  p.unknown_cost = 100.0;
  p.risk_radius_cells = 2;
  p.robot_radius_m = 1.0;  // 2 cells: cells 1 and 2 blocked
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, p), Status::ok);
  EXPECT_TRUE(std::isinf(planner.cell_cost(Cell{2, 0, 0})));
  EXPECT_EQ(planner.cell_cost(Cell{3, 0, 0}), 1.0 + 100.0 / 3.0);  // d2 = 1 from cell 2
  EXPECT_EQ(planner.cell_cost(Cell{4, 0, 0}), 1.0 + 100.0 / 6.0);  // d2 = 4
  EXPECT_EQ(planner.cell_cost(Cell{5, 0, 0}), 1.0);
}

/// A wall across a room with a door `door` cells wide.
OccupancyGrid room_with_door(std::int32_t door) {
  const GridGeometry g = geometry(21, 21, 1, 0.1);
  OccupancyGrid grid(g, CellState::free);
  for (std::int32_t y = 0; y < 21; ++y) {
    if (y < 10 || y >= 10 + door)
      grid.set(Cell{10, y, 0}, CellState::occupied);
  }
  return grid;
}

TEST(RobotRadius, SmallRobotFindsTheDoorLargeOneReportsNoPath) {
  // A door of 5 free cells (0.5 m): free centres lie 0.1 .. 0.5 m from the jambs' centres. A
  // robot of radius 0.2 m leaves its middle cell (0.3 m from both jambs) open; 0.3 m closes it.
  const OccupancyGrid grid = room_with_door(5);
  const Cell start{2, 12, 0}, goal{18, 12, 0};
  CostParams p;
  p.risk_radius_cells = 0;
  for (const double radius : {0.0, 0.1, 0.2}) {
    p.robot_radius_m = radius;
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, p), Status::ok);
    const PlanResult r = planner.plan(start, goal);
    ASSERT_EQ(r.status, Status::ok) << radius;
    // The path crosses the wall's column in the door, no nearer a jamb than the radius.
    bool crossed = false;
    for (const Cell& c : r.cells) {
      if (c.x != 10)
        continue;
      crossed = true;
      EXPECT_GE(c.y, 10);
      EXPECT_LE(c.y, 14);
      const double to_jamb = std::min(c.y - 9, 15 - c.y) * 0.1;
      EXPECT_GT(to_jamb, radius - 1e-12) << radius << " at y " << c.y;
    }
    EXPECT_TRUE(crossed);
  }
  for (const double radius : {0.3, 0.5}) {
    p.robot_radius_m = radius;
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, p), Status::ok);
    EXPECT_EQ(planner.plan(start, goal).status, Status::no_path) << radius;
  }
}

TEST(RobotRadius, EndsInTheBlockedZoneHaveTheirOwnStatus) {
  OccupancyGrid grid = room_with_door(5);
  CostParams p;
  p.robot_radius_m = 0.25;
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, p), Status::ok);
  const Cell near_wall{8, 3, 0}, occupied{10, 3, 0}, open{2, 3, 0};
  EXPECT_EQ(planner.plan(near_wall, open).status, Status::start_in_clearance);
  EXPECT_EQ(planner.plan(open, near_wall).status, Status::goal_in_clearance);
  EXPECT_EQ(planner.plan(occupied, open).status, Status::start_occupied);
  EXPECT_EQ(planner.plan(open, occupied).status, Status::goal_occupied);
  EXPECT_EQ(to_string(Status::start_in_clearance), "start_in_clearance");
  EXPECT_EQ(to_string(Status::goal_in_clearance), "goal_in_clearance");
  // How far the obstacle is, for the message: 0.2 m from (8, 3) to the wall at x = 10.
  EXPECT_NEAR(obstacle_distance_m(grid, near_wall, 0.25), 0.2, 1e-12);
  EXPECT_EQ(obstacle_distance_m(grid, occupied, 0.25), 0.0);
  EXPECT_LT(obstacle_distance_m(grid, open, 0.25), 0.0);  // none within the radius
  // Freeing the wall near the start unblocks it: the next plan succeeds.
  std::vector<CellUpdate> updates;
  for (std::int32_t y = 0; y < 10; ++y)
    updates.push_back(CellUpdate{Cell{10, y, 0}, CellState::free});
  ASSERT_EQ(planner.update_cells(updates), Status::ok);
  EXPECT_EQ(planner.plan(near_wall, open).status, Status::ok);
}

TEST(RobotRadius, RadiusBelowOneCellIsTheMapWithoutOne) {
  const OccupancyGrid grid = room_with_door(3);
  CostParams none;
  CostParams tiny;
  tiny.robot_radius_m = 0.099;
  Planner a, b;
  ASSERT_EQ(a.set_map(grid, none), Status::ok);
  ASSERT_EQ(b.set_map(grid, tiny), Status::ok);
  for (std::int32_t y = 0; y < 21; ++y) {
    for (std::int32_t x = 0; x < 21; ++x)
      EXPECT_EQ(a.cell_cost(Cell{x, y, 0}), b.cell_cost(Cell{x, y, 0}));
  }
  const PlanResult ra = a.plan(Cell{2, 2, 0}, Cell{18, 18, 0});
  const PlanResult rb = b.plan(Cell{2, 2, 0}, Cell{18, 18, 0});
  ASSERT_EQ(ra.status, Status::ok);
  EXPECT_EQ(ra.cost, rb.cost);
  EXPECT_EQ(ra.cells, rb.cells);
  EXPECT_TRUE(blocked_grid(grid, 0.099) == grid);
}

}  // namespace
}  // namespace dsp
