// The region bound (src/detail/region_bound.hpp), checked against Dijkstra on grids of several
// tiles and blocks in 2D and 3D (random obstacles and unknown space, walls with gaps, tunnels in
// unknown rock so that whole tiles are rock): 0 at the source, admissible (<= the exact cost from
// the source) and consistent (h(u) <= c(u, v) + h(v) for every legal move) at every cell; after
// the source moves, the drop the heuristic is told of (the old bound at the new source) covers
// every drop; on a winding tunnel it is far above the octile bound (it sees the walls); and a
// plug of unknown cells across a tunnel, thinner than a block, counts.
#include "detail/region_bound.hpp"

#include <gtest/gtest.h>

#include "dsp/planner.hpp"

#include <random>
#include <string>
#include <vector>

#include "core/planner_parts.hpp"

namespace dsp {
namespace {

using namespace dsp::test;
using detail::CostLayer;
using detail::RegionBound;
using detail::RegionGraph;

/// h at every cell (linear-index order), +infinity where the cell is blocked.
std::vector<double> all_values(const RegionBound& b, const CostLayer& layer,
                               const OccupancyGrid& grid) {
  std::vector<double> out;
  for (const Cell& c : all_cells(grid.geometry())) {
    const Padded p = padded(layer, c);
    const std::uint16_t code = layer.code_at(p.x, p.y, p.z);
    out.push_back(code == 0 ? kInf : b.at(layer, p.x, p.y, p.z, code));
  }
  return out;
}

void solve_at(RegionBound& b, const RegionGraph& g, const CostLayer& layer, const Cell& s) {
  const Padded p = padded(layer, s);
  b.solve(g, layer, p.x, p.y, p.z);
}

/// 0 at `start`, <= the exact cost from it, consistent over every legal move.
void expect_admissible_and_consistent(const std::vector<double>& hv, const OccupancyGrid& grid,
                                      const std::vector<double>& costs,
                                      const std::vector<double>& dist, const Cell& start) {
  const GridGeometry& g = grid.geometry();
  EXPECT_EQ(hv[linear_index(g, start)], 0.0);
  for (const Cell& u : all_cells(g)) {
    if (grid.at(u) == CellState::occupied)
      continue;
    const double hu = hv[linear_index(g, u)];
    ASSERT_GE(hu, 0.0) << describe(u);
    const double du = dist[linear_index(g, u)];
    if (du < kInf) {
      ASSERT_LE(hu, du + slack(du)) << "admissible at " << describe(u);
    }
    for (const Cell& off : neighbour_offsets(g)) {
      const Cell v = add(u, off);
      if (!move_is_legal(grid, u, v))
        continue;
      const double hv_v = hv[linear_index(g, v)];
      if (hv_v == kInf)
        continue;  // then u, a neighbour, is unreachable too: h(u) is +infinity or anything
      ASSERT_LE(hu, move_cost(costs, g, u, v) + hv_v + slack(hu))
          << "consistent on " << describe(u) << " -> " << describe(v);
    }
  }
}

/// Several tiles in each direction: random obstacles and unknown cells, sometimes walls with a
/// few gaps (so that routes wind), sometimes tunnels in unknown rock (so that whole tiles hold no
/// light cell).
SmallWorld tiled_world(std::mt19937& rng, bool three_d, int kind) {
  const GridGeometry g =
      three_d ? random_geometry(rng, uniform_int(rng, 20, 72), uniform_int(rng, 20, 72),
                                uniform_int(rng, 3, 40))
              : random_geometry(rng, uniform_int(rng, 30, 140), uniform_int(rng, 30, 140), 1);
  SmallWorld w{random_grid(rng, g, uniform(rng, 0.0, 0.2), uniform(rng, 0.0, 0.3)),
               random_params(rng, 3)};
  if (chance(rng, 0.5))
    w.params.unknown_cost = 10000.0;
  OccupancyGrid& grid = w.grid;
  if (kind == 1) {
    // Walls across x every few cells, each with one or two gaps.
    for (std::int32_t x = 5; x < g.size_x; x += uniform_int(rng, 4, 12)) {
      const std::int32_t gap = uniform_int(rng, 0, g.size_y - 1);
      for (const Cell& c : all_cells(g)) {
        if (c.x == x && std::abs(c.y - gap) > 1)
          grid.set(c, CellState::occupied);
      }
    }
  } else if (kind == 2) {
    // Unknown rock with a tunnel of free cells along a random walk.
    for (const Cell& c : all_cells(g))
      grid.set(c, CellState::unknown);
    Cell c{0, uniform_int(rng, 0, g.size_y - 1), uniform_int(rng, 0, g.size_z - 1)};
    for (int step = 0; step < 40 * (g.size_x + g.size_y); ++step) {
      for (std::int32_t dz = -1; dz <= 1; ++dz) {
        for (std::int32_t dy = -1; dy <= 1; ++dy) {
          for (std::int32_t dx = -1; dx <= 1; ++dx) {
            const Cell n{c.x + dx, c.y + dy, c.z + dz};
            if (inside(g, n))
              grid.set(n, chance(rng, 0.03) ? CellState::occupied : CellState::free);
          }
        }
      }
      const int axis = uniform_int(rng, 0, three_d ? 2 : 1);
      const std::int32_t d = chance(rng, 0.6) ? 1 : -1;
      Cell n = c;
      (axis == 0 ? n.x : axis == 1 ? n.y : n.z) += d;
      if (inside(g, n))
        c = n;
    }
  }
  return w;
}

TEST(RegionBound, AdmissibleAndConsistentOnGridsOfSeveralTiles) {
  int checked = 0, rock_graphs = 0, several_regions = 0;
  for (std::uint32_t seed = 1; seed <= 90; ++seed) {
    std::mt19937 rng(seed);
    const bool three_d = seed % 2 == 0;
    const SmallWorld w = tiled_world(rng, three_d, static_cast<int>(seed % 3));
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(w.params));
    CostLayer layer;
    layer.build(w.grid, w.params);
    RegionGraph graph;
    graph.build(layer);
    ASSERT_TRUE(graph.built());
    if (!graph.rock_sides().empty())
      ++rock_graphs;
    if (graph.regions().size() > 3)
      ++several_regions;
    const std::vector<double> costs = expected_costs(w.grid, w.params);
    for (int s = 0; s < 2; ++s) {
      const std::optional<Cell> start =
          random_cell_in(rng, w.grid, {CellState::free, CellState::unknown});
      if (!start)
        continue;
      RegionBound b;
      solve_at(b, graph, layer, *start);
      ASSERT_TRUE(b.active());
      const std::vector<double> dist = distances_from(w.grid, costs, *start);
      expect_admissible_and_consistent(all_values(b, layer, w.grid), w.grid, costs, dist, *start);
      ++checked;
    }
  }
  EXPECT_GT(checked, 150);
  EXPECT_GT(rock_graphs, 20);
  EXPECT_GT(several_regions, 20);
}

TEST(RegionBound, TheOldBoundAtTheNewSourceCoversEveryDrop) {
  int moves = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    const SmallWorld w = tiled_world(rng, seed % 2 == 0, static_cast<int>(seed % 3));
    SCOPED_TRACE("seed " + std::to_string(seed));
    CostLayer layer;
    layer.build(w.grid, w.params);
    RegionGraph graph;
    graph.build(layer);
    const std::optional<Cell> a = random_cell_in(rng, w.grid, {CellState::free});
    const std::optional<Cell> b = random_cell_in(rng, w.grid, {CellState::free});
    if (!a || !b)
      continue;
    RegionBound old_bound, new_bound;
    solve_at(old_bound, graph, layer, *a);
    solve_at(new_bound, graph, layer, *b);
    const Padded pb = padded(layer, *b);
    const double drop = old_bound.at(layer, pb.x, pb.y, pb.z, layer.code_at(pb.x, pb.y, pb.z));
    if (drop == kInf)
      continue;  // b unreachable from a: the search starts afresh (DStarLite::sync_start)
    const std::vector<double> before = all_values(old_bound, layer, w.grid);
    const std::vector<double> after = all_values(new_bound, layer, w.grid);
    for (std::size_t i = 0; i < before.size(); ++i) {
      if (before[i] < kInf) {
        ASSERT_LE(before[i] - after[i], drop + slack(before[i])) << "cell " << i;
      }
    }
    ++moves;
  }
  EXPECT_GT(moves, 40);
}

TEST(RegionBound, SeesTheWallsOfAWindingTunnel) {
  // A 2D serpentine: walls across y with gaps at alternating ends, so that the route from the
  // bottom left to the top left runs the full width once per wall.
  const std::int32_t n = 128;
  OccupancyGrid grid(GridGeometry{n, n, 1, 1.0, Point{}}, CellState::free);
  for (std::int32_t y = 8; y < n; y += 8) {
    const bool gap_right = (y / 8) % 2 == 1;
    for (std::int32_t x = 0; x < n; ++x) {
      if (gap_right ? x < n - 3 : x > 2)
        grid.set(Cell{x, y, 0}, CellState::occupied);
    }
  }
  CostParams params;
  params.risk_radius_cells = 0;
  CostLayer layer;
  layer.build(grid, params);
  RegionGraph graph;
  graph.build(layer);
  RegionBound b;
  const Cell start{1, 1, 0}, goal{1, n - 2, 0};
  solve_at(b, graph, layer, start);
  const std::vector<double> dist = distances_from(grid, expected_costs(grid, params), start);
  const Padded p = padded(layer, goal);
  const double h = b.at(layer, p.x, p.y, p.z, layer.code_at(p.x, p.y, p.z));
  const double exact = dist[linear_index(grid.geometry(), goal)];
  const double octile = octile_distance(goal.x - start.x, goal.y - start.y, 0);
  // The straight line is 125 cells, the route about 15 widths of the map. The bound loses the
  // U-turns that fall inside one tile (at the gaps: both sides of such a region's doors lie on
  // one face, a box gap of a few cells), about half of the route here; the octile bound sees none
  // of the walls.
  EXPECT_LE(h, exact + slack(exact));
  EXPECT_GT(h, 5.0 * octile);
  EXPECT_GT(h, 0.4 * exact);
}

TEST(RegionBound, CountsAPlugOfUnknownCellsAcrossATunnel) {
  // A straight 3D tunnel of free cells through occupied rock, 5 x 5 cells across, with a plug of
  // unknown cells 2 cells thick inside one block: every path from one end to the other crosses
  // at least 2 unknown cells.
  const std::int32_t n = 80;
  OccupancyGrid grid(GridGeometry{n, 9, 9, 1.0, Point{}}, CellState::occupied);
  for (std::int32_t x = 0; x < n; ++x) {
    for (std::int32_t y = 2; y <= 6; ++y) {
      for (std::int32_t z = 2; z <= 6; ++z)
        grid.set(Cell{x, y, z}, x == 42 || x == 43 ? CellState::unknown : CellState::free);
    }
  }
  CostParams params;
  params.unknown_cost = 1000.0;
  CostLayer layer;
  layer.build(grid, params);
  RegionGraph graph;
  graph.build(layer);
  RegionBound b;
  const Cell start{1, 4, 4}, goal{78, 4, 4};
  solve_at(b, graph, layer, start);
  const std::vector<double> dist = distances_from(grid, expected_costs(grid, params), start);
  const Padded p = padded(layer, goal);
  const double h = b.at(layer, p.x, p.y, p.z, layer.code_at(p.x, p.y, p.z));
  const double exact = dist[linear_index(grid.geometry(), goal)];
  EXPECT_LE(h, exact + slack(exact));
  EXPECT_GT(h, 1000.0);  // at least one unknown cell's cost: the plug is seen
  EXPECT_GT(h, 0.9 * exact);
}

// The graph is made by a plan in proportion to its work (detail/heuristic.hpp): a short plan on
// a map whose graph is estimated dear does not make it; on a map whose graph is estimated below
// the allowance a plan past the first 32 / 128 expansions makes it at once; costs are the same.
TEST(RegionBound, AShortPlanDoesNotPayForADearGraph) {
  // A free 400 x 400 square (625 blocks with storage of their own: a graph estimated at 40 k
  // expansions) with a wall between start and goal: the plan goes around it, past the first 32
  // expansions but far below the graph's estimate.
  const std::int32_t n = 400;
  OccupancyGrid grid(GridGeometry{n, n, 1, 1.0, Point{}}, CellState::free);
  for (std::int32_t y = 150; y <= 250; ++y)
    grid.set(Cell{35, y, 0}, CellState::occupied);
  CostParams params;
  params.risk_radius_cells = 0;
  CostLayer layer;
  layer.build(grid, params);
  ASSERT_GT(RegionGraph::build_work(layer), 8 * 2048u);  // well past the allowance
  Planner planner;
  planner.set_region_bound(true);
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);
  const PlanResult r = planner.plan(Cell{10, 200, 0}, Cell{60, 200, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.stats.expansions, 64u);
  EXPECT_EQ(r.stats.bound_build_s, 0.0);  // the graph was not made
}

TEST(RegionBound, APlanMakesACheapGraphAtOnce) {
  // A tunnel of free cells through occupied rock: a few blocks, far below the allowance, and a
  // plan of a few hundred expansions along it.
  const std::int32_t n = 400;
  OccupancyGrid grid(GridGeometry{n, 5, 5, 1.0, Point{}}, CellState::occupied);
  for (std::int32_t x = 0; x < n; ++x)
    grid.set(Cell{x, 2, 2}, CellState::free);
  CostParams params;
  params.risk_radius_cells = 0;
  CostLayer layer;
  layer.build(grid, params);
  ASSERT_LT(RegionGraph::build_work(layer), 2048u);
  Planner planner;
  planner.set_region_bound(true);
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);
  const PlanResult r = planner.plan(Cell{0, 2, 2}, Cell{n - 1, 2, 2});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.cost, n - 1.0, 1e-9);
  EXPECT_GT(r.stats.bound_build_s, 0.0);  // made during the plan
}

}  // namespace
}  // namespace dsp
