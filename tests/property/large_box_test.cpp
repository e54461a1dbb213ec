// Property test: maps whose padded box holds more than 2^32 cells (a vertex is a 64-bit
// index). A small walled-in region of random free and occupied cells sits in the far corner of a
// huge box of unknown space, where its vertices are above 2^32; the same region alone is a small
// map. Being walled in, it has the same costs and the same shortest paths in both: every cell's
// cost, every plan's cost and every replan after update_cells must match the small map's fresh
// planner and the Dijkstra oracle.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

struct Case {
  GridGeometry big;    // the huge box
  Cell at;             // the small map's cell (0, 0, 0) in it
  GridGeometry small;  // the walled region as a map of its own
};

GridGeometry geometry_of(std::int32_t sx, std::int32_t sy, std::int32_t sz) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = 0.1;
  return g;
}

Cell shifted(const Cell& c, const Cell& by) {
  return Cell{c.x + by.x, c.y + by.y, c.z + by.z};
}

/// The small map: an occupied shell one cell thick around random content (free, 15% occupied).
OccupancyGrid walled_region(std::mt19937& rng, const GridGeometry& g) {
  OccupancyGrid grid(g, CellState::free);
  for (const Cell& c : all_cells(g)) {
    const bool shell = c.x == 0 || c.y == 0 || c.x == g.size_x - 1 || c.y == g.size_y - 1 ||
                       (!g.is_2d() && (c.z == 0 || c.z == g.size_z - 1));
    if (shell || chance(rng, 0.15))
      grid.set(c, CellState::occupied);
  }
  return grid;
}

/// The big map: unknown everywhere but the small map's cells at `at`.
OccupancyGrid embed(const OccupancyGrid& small, const GridGeometry& big, const Cell& at) {
  OccupancyGrid grid(big, CellState::unknown);
  for (const Cell& c : all_cells(small.geometry()))
    grid.set(shifted(c, at), small.at(c));
  return grid;
}

Cell free_cell(std::mt19937& rng, const OccupancyGrid& grid) {
  const GridGeometry& g = grid.geometry();
  while (true) {
    const Cell c{uniform_int(rng, 1, g.size_x - 2), uniform_int(rng, 1, g.size_y - 2),
                 g.is_2d() ? 0 : uniform_int(rng, 1, g.size_z - 2)};
    if (grid.at(c) == CellState::free)
      return c;
  }
}

void check_case(const Case& k, std::uint32_t seed) {
  SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.big));
  std::mt19937 rng(seed);
  OccupancyGrid small = walled_region(rng, k.small);
  CostParams params;
  params.risk_radius_cells = 2;
  params.unknown_cost = 40.0;
  Planner big;
  ASSERT_EQ(big.set_map(embed(small, k.big, k.at), params), Status::ok);
  // The region's far corner is a vertex above 2^32: x + px (y + py z) in the padded box.
  const Cell corner =
      shifted(Cell{k.small.size_x - 1, k.small.size_y - 1, k.small.size_z - 1}, k.at);
  const double pad_z = k.big.is_2d() ? 0.0 : 1.0;
  const double padded_index =
      (corner.x + 1.0) +
      (k.big.size_x + 2.0) * ((corner.y + 1.0) + (k.big.size_y + 2.0) * (corner.z + pad_z));
  ASSERT_GT(padded_index, 4294967296.0) << "the case must reach past 2^32 vertices";

  for (int round = 0; round < 4; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    Planner fresh;
    ASSERT_EQ(fresh.set_map(small, params), Status::ok);
    const std::vector<double> costs = cell_costs(small, params);
    for (const Cell& c : all_cells(k.small)) {
      ASSERT_EQ(big.cell_cost(shifted(c, k.at)), costs[linear_index(k.small, c)]) << describe(c);
    }
    for (int q = 0; q < 3; ++q) {
      const Cell s = free_cell(rng, small), t = free_cell(rng, small);
      SCOPED_TRACE("plan " + describe(s) + " -> " + describe(t));
      const PlanResult r = big.plan(shifted(s, k.at), shifted(t, k.at));
      const PlanResult f = fresh.plan(s, t);
      ASSERT_EQ(std::string(to_string(r.status)), std::string(to_string(f.status)));
      const double oracle = dijkstra_cost(small, costs, s, t);
      if (oracle == kInf) {
        EXPECT_EQ(r.status, Status::no_path);
        continue;
      }
      ASSERT_TRUE(r.ok());
      EXPECT_TRUE(rel_near(oracle, r.cost, 1e-9)) << "big box vs Dijkstra";
      EXPECT_TRUE(rel_near(f.cost, r.cost, 1e-9)) << "big box vs the small map";
      // The path is legal and costs what plan() says, read back in the small map's cells.
      ASSERT_FALSE(r.cells.empty());
      double sum = 0.0;
      for (std::size_t i = 0; i + 1 < r.cells.size(); ++i) {
        const Cell a{r.cells[i].x - k.at.x, r.cells[i].y - k.at.y, r.cells[i].z - k.at.z};
        const Cell b{r.cells[i + 1].x - k.at.x, r.cells[i + 1].y - k.at.y,
                     r.cells[i + 1].z - k.at.z};
        ASSERT_TRUE(move_is_legal(small, a, b)) << describe(a) << " -> " << describe(b);
        sum += move_cost(costs, k.small, a, b);
      }
      EXPECT_TRUE(rel_near(r.cost, sum, 1e-9)) << "the path's own cost";
    }
    // Obstacles open and close inside the region (its shell stays): the next plans replan
    // incrementally in the big box and from scratch in the small map.
    std::vector<CellUpdate> updates;
    for (int i = 0; i < 12; ++i) {
      const Cell c{uniform_int(rng, 1, k.small.size_x - 2), uniform_int(rng, 1, k.small.size_y - 2),
                   k.small.is_2d() ? 0 : uniform_int(rng, 1, k.small.size_z - 2)};
      const CellState s =
          small.at(c) == CellState::occupied ? CellState::free : CellState::occupied;
      small.set(c, s);
      updates.push_back(CellUpdate{shifted(c, k.at), s});
    }
    ASSERT_EQ(big.update_cells(updates), Status::ok);
  }
}

TEST(LargeBox, PlansInAWalledRegionPast2To32Vertices3d) {
  // 2050 x 2050 x 1042 padded cells: 4.38e9.
  const Case k{geometry_of(2048, 2048, 1040), Cell{1990, 1985, 1012}, geometry_of(40, 36, 20)};
  check_case(k, 19001);
}

TEST(LargeBox, PlansInAWalledRegionPast2To32Vertices2d) {
  // A 2D box is padded along x and y only: 100002 x 45002 cells, 4.5e9.
  const Case k{geometry_of(100000, 45000, 1), Cell{99930, 44950, 0}, geometry_of(60, 45, 1)};
  check_case(k, 19002);
}

}  // namespace
}  // namespace dsp::test
