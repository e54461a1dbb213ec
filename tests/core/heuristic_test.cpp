// The heuristic (src/detail/heuristic.hpp): admissible (h <= the exact cost from the start, by
// Dijkstra) and consistent (h(u) <= c(u, v) + h(v) for every legal move) on small random grids,
// with and without a start region and a crossing bound; and every drop of h when the start moves,
// costs near it change or the crossing bound is dropped is covered by what the heuristic returns
// for k_m.
#include "detail/heuristic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/planner_parts.hpp"

namespace dsp {
namespace {

using namespace dsp::test;
using detail::CostLayer;
using detail::StartHeuristic;

void place(StartHeuristic& h, const CostLayer& layer, const Cell& c) {
  const Padded p = padded(layer, c);
  h.set_start(layer.vertex(c), p.x, p.y, p.z);
}

/// h at every cell of the grid (linear-index order).
std::vector<double> all_h(const StartHeuristic& h, const CostLayer& layer,
                          const OccupancyGrid& grid) {
  std::vector<double> out;
  for (const Cell& c : all_cells(grid.geometry())) {
    const Padded p = padded(layer, c);
    out.push_back(h.heuristic_at(layer, p.x, p.y, p.z));
  }
  return out;
}

/// h(start) = 0, h <= the exact cost from the start, h(u) <= c(u, v) + h(v) for every legal
/// move.
void expect_admissible_and_consistent(const StartHeuristic& h, const CostLayer& layer,
                                      const OccupancyGrid& grid, const CostParams& params,
                                      const Cell& start) {
  const GridGeometry& g = grid.geometry();
  const std::vector<double> costs = expected_costs(grid, params);
  const std::vector<double> dist = distances_from(grid, costs, start);
  const std::vector<double> hv = all_h(h, layer, grid);
  EXPECT_EQ(hv[linear_index(g, start)], 0.0);
  for (const Cell& u : all_cells(g)) {
    const double hu = hv[linear_index(g, u)];
    ASSERT_GE(hu, 0.0) << describe(u);
    ASSERT_LE(hu, dist[linear_index(g, u)] + slack(hu)) << "admissible at " << describe(u);
    for (const Cell& off : neighbour_offsets(g)) {
      const Cell v = add(u, off);
      if (!move_is_legal(grid, u, v))
        continue;
      const double c = move_cost(costs, g, u, v);
      ASSERT_LE(hu, c + hv[linear_index(g, v)] + slack(hu))
          << "consistent on " << describe(u) << " -> " << describe(v);
    }
  }
}

/// A world whose start (and goal) are not occupied; the start is often in risk or unknown space.
struct Case {
  SmallWorld w;
  Cell start, goal;
};
Case random_case(std::mt19937& rng, bool three_d, bool big) {
  Case k{random_world(rng, three_d, big), {}, {}};
  if (chance(rng, 0.5))
    k.w.params.unknown_cost = 10000.0;
  k.start = random_cell(rng, k.w.grid.geometry());
  k.goal = random_cell(rng, k.w.grid.geometry());
  k.w.grid.set(k.start, chance(rng, 0.5) ? CellState::unknown : CellState::free);
  k.w.grid.set(k.goal, CellState::free);
  return k;
}

TEST(StartHeuristic, AdmissibleAndConsistentWithAndWithoutStartRegionAndCrossingBound) {
  int regions = 0, crossings = 0;
  for (std::uint32_t seed = 1; seed <= 80; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed % 3 == 0, seed % 4 == 1);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params) + "\n" +
                 render(k.w.grid));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    StartHeuristic h;
    place(h, layer, k.start);
    h.restart(layer);
    regions += h.escape().active ? 1 : 0;
    expect_admissible_and_consistent(h, layer, k.w.grid, k.w.params, k.start);
    h.build_crossing(layer, layer.vertex(k.goal), /*enabled=*/true, /*memory limit=*/0);
    crossings += h.crossing().active() ? 1 : 0;
    expect_admissible_and_consistent(h, layer, k.w.grid, k.w.params, k.start);
  }
  // Both parts of h were exercised.
  EXPECT_GT(regions, 5);
  EXPECT_GT(crossings, 5);
}

/// A world of unknown space with small patches of free cells (islands), a few occupied cells and
/// risk: the case of the island bound (a goal past the frontier, a surveyed waypoint). The start
/// is in a patch, or an unknown cell beside one or anywhere.
Case island_case(std::mt19937& rng, bool three_d) {
  const std::int32_t side = three_d ? uniform_int(rng, 6, 14) : uniform_int(rng, 10, 30);
  const GridGeometry g = random_geometry(rng, side, uniform_int(rng, side / 2, side),
                                         three_d ? uniform_int(rng, 2, 6) : 1);
  OccupancyGrid grid(g, CellState::unknown);
  const int patches = uniform_int(rng, 1, 5);
  std::vector<Cell> corners;
  for (int i = 0; i < patches; ++i) {
    const Cell lo = random_cell(rng, g);
    const Cell hi{std::min(g.size_x - 1, lo.x + uniform_int(rng, 0, 3)),
                  std::min(g.size_y - 1, lo.y + uniform_int(rng, 0, 3)),
                  std::min(g.size_z - 1, lo.z + uniform_int(rng, 0, three_d ? 2 : 0))};
    grid.fill(lo, hi, CellState::free);
    corners.push_back(lo);
  }
  for (int i = 0; i < uniform_int(rng, 0, 4); ++i)
    grid.set(random_cell(rng, g), CellState::occupied);
  CostParams params = random_params(rng, 2);
  if (chance(rng, 0.5))
    params.unknown_cost = 10000.0;
  Case k{SmallWorld{std::move(grid), params}, {}, {}};
  const Cell c = corners[static_cast<std::size_t>(uniform_int(rng, 0, patches - 1))];
  k.start = chance(rng, 0.6) ? c : random_cell(rng, g);
  if (state_at(k.w.grid, k.start) == CellState::occupied)
    k.w.grid.set(k.start, CellState::unknown);
  return k;
}

TEST(StartHeuristic, TheIslandBoundIsAdmissibleAndConsistent) {
  int active = 0, stronger = 0;
  for (std::uint32_t seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed);
    const Case k = island_case(rng, seed % 2 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params) + " start " +
                 describe(k.start) + "\n" + render(k.w.grid));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    StartHeuristic plain, island;
    place(plain, layer, k.start);
    place(island, layer, k.start);
    island.set_island(true);
    plain.restart(layer);
    island.restart(layer);
    if (!island.island().active)
      continue;
    ++active;
    expect_admissible_and_consistent(island, layer, k.w.grid, k.w.params, k.start);
    // It is what the heuristic gains: higher than without it somewhere, never lower.
    const std::vector<double> a = all_h(plain, layer, k.w.grid), b = all_h(island, layer, k.w.grid);
    bool higher = false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_GE(b[i], a[i]);
      higher = higher || b[i] > a[i];
    }
    stronger += higher ? 1 : 0;
    if (HasFatalFailure())
      return;
  }
  EXPECT_GT(active, 200) << active;
  EXPECT_GT(stronger, 180) << stronger;
}

TEST(StartHeuristic, NoIslandInALargeRegionOfLightCells) {
  // The start's light cells reach more than kIslandCells: no island bound, h as without it.
  std::mt19937 rng(3);
  const GridGeometry g = random_geometry(rng, 40, 40, 1);
  OccupancyGrid grid(g, CellState::unknown);
  grid.fill(Cell{0, 0, 0}, Cell{19, 19, 0}, CellState::free);  // 400 cells
  CostLayer layer;
  layer.build(grid, CostParams{});
  StartHeuristic h;
  place(h, layer, Cell{5, 5, 0});
  h.set_island(true);
  h.restart(layer);
  EXPECT_FALSE(h.island().active);
  // 16 x 16 = 256 cells: at the limit, still not an island; 15 x 15: an island.
  grid.fill(Cell{0, 0, 0}, Cell{39, 39, 0}, CellState::unknown);
  grid.fill(Cell{0, 0, 0}, Cell{14, 14, 0}, CellState::free);
  grid.set(Cell{30, 30, 0}, CellState::free);
  layer.build(grid, CostParams{});
  h.restart(layer);
  ASSERT_TRUE(h.island().active);
  // R: from the island's box (padded 1..15) to the lone free cell (padded 31): 16 cells on
  // each axis, octile 16 sqrt 2; psi is capped at R - sqrt 2.
  EXPECT_NEAR(h.island().reach, 16 * std::sqrt(2.0) - std::sqrt(2.0), 1e-12);
}

TEST(StartHeuristic, WithoutTheRegionTheExtraIsHalfTheStartsExcessCost) {
  std::mt19937 rng(7);
  const GridGeometry g = random_geometry(rng, 12, 12, 1);
  OccupancyGrid grid(g, CellState::free);
  CostParams params;
  params.risk_radius_cells = 0;
  CostLayer layer;
  layer.build(grid, params);
  StartHeuristic h;
  place(h, layer, Cell{5, 5, 0});
  h.restart(layer);
  // A start costing C_f: no region, E = 0, h = C_f octile.
  EXPECT_FALSE(h.escape().active);
  EXPECT_EQ(h.escape().extra, 0.0);
  const Padded p = padded(layer, Cell{8, 6, 0});
  EXPECT_DOUBLE_EQ(h.heuristic_at(layer, p.x, p.y, p.z),
                   params.free_cost * octile_distance(3, 1, 0));
}

TEST(StartHeuristic, ReturnedDropsCoverEveryDropOfH) {
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    Case k = random_case(rng, seed % 3 == 1, seed % 4 == 2);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    StartHeuristic h;
    place(h, layer, k.start);
    h.restart(layer);
    if (chance(rng, 0.5))
      h.build_crossing(layer, layer.vertex(k.goal), true, 0);
    const GridGeometry& g = k.w.grid.geometry();
    for (int step = 0; step < 6; ++step) {
      const std::vector<double> before = all_h(h, layer, k.w.grid);
      double drop = 0.0;
      const int what = uniform_int(rng, 0, 2);
      if (what == 0) {
        // The start moves to a cell that is not occupied.
        const Cell c = random_cell(rng, g);
        if (k.w.grid.at(c) == CellState::occupied)
          continue;
        k.start = c;
        place(h, layer, c);
        drop = h.sync_start(layer);
      } else if (what == 1) {
        // Costs near the start change (the start itself stays unoccupied).
        std::vector<detail::Region> regions;
        for (int n = uniform_int(rng, 1, 4); n > 0; --n) {
          const Cell c{std::clamp(k.start.x + uniform_int(rng, -2, 2), 0, g.size_x - 1),
                       std::clamp(k.start.y + uniform_int(rng, -2, 2), 0, g.size_y - 1),
                       std::clamp(k.start.z + uniform_int(rng, -1, 1), 0, g.size_z - 1)};
          if (c == k.start)
            continue;
          const CellState old = k.w.grid.at(c);
          const CellState now = random_state(rng, 0.3, 0.4);
          k.w.grid.set(c, now);
          regions.push_back(layer.region_of_change(c, old, now));
        }
        std::vector<detail::Vertex> changed;
        const bool weakened = layer.recompute_regions(k.w.grid, regions, changed);
        h.note_changes_near_start(layer, changed);
        drop = h.sync_start(layer);
        if (weakened)
          drop += h.drop_crossing(layer.params());
      } else {
        drop = h.drop_crossing(layer.params());
      }
      EXPECT_GE(drop, 0.0);
      const std::vector<double> after = all_h(h, layer, k.w.grid);
      for (std::size_t i = 0; i < after.size(); ++i) {
        if (before[i] == kInf)
          continue;
        ASSERT_LE(before[i] - after[i], drop + slack(before[i]))
            << "cell " << i << " step " << step;
      }
      expect_admissible_and_consistent(h, layer, k.w.grid, k.w.params, k.start);
    }
  }
}

}  // namespace
}  // namespace dsp
