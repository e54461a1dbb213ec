// The heuristic (src/detail/heuristic.hpp): admissible (h <= the exact cost from the start, by
// Dijkstra) and consistent (h(u) <= c(u, v) + h(v) for every legal move) on small random grids,
// with and without a start region and a crossing bound; and every drop of h when the start moves,
// costs near it change or the crossing bound is dropped is covered by what the heuristic returns
// for k_m.
#include "detail/heuristic.hpp"

#include <gtest/gtest.h>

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
