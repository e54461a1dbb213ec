// The forward bound (src/detail/forward_bound.hpp), checked against Dijkstra on small random
// grids: after a forward search (D* Lite with start and goal swapped) it is 0 at the start,
// exact on the vertices the forward search expanded, admissible (<= the exact cost from the
// start) and consistent (h(u) <= c(u, v) + h(v) for every legal move) everywhere; after the start
// moves to an expanded vertex it is admissible and consistent for the new start, and the drop it
// returns covers every drop of h; after costs rise it stays admissible and consistent for the new
// costs; and a backward search with it finds the Dijkstra cost.
#include "detail/forward_bound.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "core/planner_parts.hpp"
#include "detail/dstar_lite.hpp"

namespace dsp {
namespace {

using namespace dsp::test;
using detail::CostLayer;
using detail::DStarLite;
using detail::ForwardBound;

void place_start(DStarLite& d, const CostLayer& layer, const Cell& c) {
  const Padded p = padded(layer, c);
  d.set_start(layer.vertex(c), p.x, p.y, p.z);
}

/// The bound at every cell (linear-index order), and which cells are exact.
struct Bounds {
  std::vector<double> h;
  std::vector<bool> exact;
};
Bounds all_bounds(const ForwardBound& b, const CostLayer& layer, const OccupancyGrid& grid) {
  Bounds out;
  for (const Cell& c : all_cells(grid.geometry())) {
    const Padded p = padded(layer, c);
    const ForwardBound::Value v = b.at(layer, layer.vertex(c), p.x, p.y, p.z);
    out.h.push_back(v.h);
    out.exact.push_back(v.exact);
  }
  return out;
}

/// 0 at `start`, <= the exact cost from it, consistent over every legal move.
void expect_admissible_and_consistent(const std::vector<double>& hv, const OccupancyGrid& grid,
                                      const CostParams& params, const Cell& start) {
  const GridGeometry& g = grid.geometry();
  const std::vector<double> costs = expected_costs(grid, params);
  const std::vector<double> dist = distances_from(grid, costs, start);
  EXPECT_EQ(hv[linear_index(g, start)], 0.0);
  for (const Cell& u : all_cells(g)) {
    const double hu = hv[linear_index(g, u)];
    ASSERT_GE(hu, 0.0) << describe(u);
    ASSERT_LE(hu, dist[linear_index(g, u)] + slack(hu)) << "admissible at " << describe(u);
    for (const Cell& off : neighbour_offsets(g)) {
      const Cell v = add(u, off);
      if (!move_is_legal(grid, u, v))
        continue;
      ASSERT_LE(hu, move_cost(costs, g, u, v) + hv[linear_index(g, v)] + slack(hu))
          << "consistent on " << describe(u) << " -> " << describe(v);
    }
  }
}

struct Case {
  SmallWorld w;
  Cell start, goal;
};
Case random_case(std::mt19937& rng, std::uint32_t seed) {
  Case k{random_world(rng, seed % 3 == 0, seed % 4 == 1), {}, {}};
  if (chance(rng, 0.5))
    k.w.params.unknown_cost = 10000.0;
  k.start = random_cell(rng, k.w.grid.geometry());
  k.goal = random_cell(rng, k.w.grid.geometry());
  k.w.grid.set(k.start, chance(rng, 0.5) ? CellState::unknown : CellState::free);
  k.w.grid.set(k.goal, chance(rng, 0.5) ? CellState::unknown : CellState::free);
  return k;
}

/// A backward search from the goal with the forward search's bound installed (the forward
/// search ran from the goal's side: start and goal swapped). Returns false when the forward
/// search found no path.
bool search_with_bound(DStarLite& backward, const CostLayer& layer, const Case& k) {
  DStarLite forward;
  forward.reset(layer.box_size());
  forward.set_lazy_escape(false);  // as the planner's forward search (dstar_lite.hpp says why)
  place_start(forward, layer, k.goal);
  forward.set_goal(layer.vertex(k.start));
  forward.initialise(layer);
  EXPECT_EQ(forward.compute_shortest_path(layer, {}, {}), DStarLite::RunEnd::finished);
  if (forward.search().g(layer.vertex(k.goal)) == CostLayer::kInf)
    return false;
  backward.reset(layer.box_size());
  place_start(backward, layer, k.start);
  backward.set_goal(layer.vertex(k.goal));
  backward.initialise(layer);
  backward.install_forward(std::move(forward));
  return true;
}

TEST(ForwardBound, ExactWhereExpandedAdmissibleAndConsistentEverywhere) {
  int bounds = 0, exact_cells = 0, inexact_cells = 0;
  for (std::uint32_t seed = 1; seed <= 120; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params) + "\n" +
                 render(k.w.grid));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    DStarLite backward;
    if (!search_with_bound(backward, layer, k))
      continue;
    ASSERT_TRUE(backward.forward().active());
    ++bounds;
    const Bounds b = all_bounds(backward.forward(), layer, k.w.grid);
    const std::vector<double> dist =
        distances_from(k.w.grid, expected_costs(k.w.grid, k.w.params), k.start);
    const GridGeometry& g = k.w.grid.geometry();
    EXPECT_NEAR(backward.forward().c_star(), dist[linear_index(g, k.goal)],
                slack(dist[linear_index(g, k.goal)]));
    for (std::size_t i = 0; i < b.h.size(); ++i) {
      if (b.exact[i]) {
        ++exact_cells;
        ASSERT_NEAR(b.h[i], dist[i], slack(dist[i])) << "exact at " << describe(all_cells(g)[i]);
      } else {
        ++inexact_cells;
      }
    }
    expect_admissible_and_consistent(b.h, k.w.grid, k.w.params, k.start);
  }
  EXPECT_GT(bounds, 60);
  EXPECT_GT(exact_cells, 1000);
  EXPECT_GT(inexact_cells, 1000);
}

TEST(ForwardBound, StartMovesKeepItValidAndTheReturnedDropCoversEveryDrop) {
  int moves = 0, dropped = 0;
  for (std::uint32_t seed = 1; seed <= 80; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    DStarLite backward;
    if (!search_with_bound(backward, layer, k))
      continue;
    // Copies of the bound, moved step by step, as DStarLite::sync_start moves its own.
    ForwardBound b = backward.forward();
    for (int step = 0; step < 5 && b.active(); ++step) {
      const std::vector<double> before = all_bounds(b, layer, k.w.grid).h;
      const Cell to = random_cell(rng, k.w.grid.geometry());
      if (k.w.grid.at(to) == CellState::occupied)
        continue;
      const double drop = b.move_start(layer.vertex(to));
      const std::vector<double> after =
          b.active() ? all_bounds(b, layer, k.w.grid).h : std::vector<double>(before.size(), 0.0);
      if (!b.active()) {
        ++dropped;
      } else {
        ++moves;
        expect_admissible_and_consistent(after, k.w.grid, k.w.params, to);
      }
      for (std::size_t i = 0; i < before.size(); ++i)
        ASSERT_LE(before[i] - after[i], drop + slack(before[i])) << "drop at cell " << i;
    }
  }
  EXPECT_GT(moves, 20);
  EXPECT_GT(dropped, 20);
}

TEST(ForwardBound, RisingCostsKeepItAdmissibleAndConsistent) {
  int checked = 0;
  for (std::uint32_t seed = 1; seed <= 80; ++seed) {
    std::mt19937 rng(seed);
    Case k = random_case(rng, seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    DStarLite backward;
    if (!search_with_bound(backward, layer, k))
      continue;
    // Free cells become unknown or occupied, unknown ones occupied: every cost rises or stays
    // (more obstacles mean more risk, never less).
    OccupancyGrid raised = k.w.grid;
    for (const Cell& c : all_cells(raised.geometry())) {
      if (c == k.start || c == k.goal || !chance(rng, 0.15))
        continue;
      if (raised.at(c) == CellState::free)
        raised.set(c, chance(rng, 0.5) ? CellState::unknown : CellState::occupied);
      else if (raised.at(c) == CellState::unknown)
        raised.set(c, CellState::occupied);
    }
    std::vector<detail::Vertex> changed;
    layer.recompute_costs(
        raised,
        {Cell{0, 0, 0}, Cell{raised.geometry().size_x - 1, raised.geometry().size_y - 1,
                             raised.geometry().size_z - 1}},
        changed);
    EXPECT_FALSE(layer.take_lowered()) << "no cost dropped";
    expect_admissible_and_consistent(all_bounds(backward.forward(), layer, raised).h, raised,
                                     k.w.params, k.start);
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

TEST(ForwardBound, TheBackwardSearchWithItFindsTheDijkstraCost) {
  int paths = 0;
  for (std::uint32_t seed = 1; seed <= 150; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params) + "\n" +
                 render(k.w.grid));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    DStarLite backward;
    if (!search_with_bound(backward, layer, k))
      continue;
    ASSERT_EQ(backward.compute_shortest_path(layer, {}, {}), DStarLite::RunEnd::finished);
    const std::vector<double> dist =
        distances_from(k.w.grid, expected_costs(k.w.grid, k.w.params), k.start);
    const double want = dist[linear_index(k.w.grid.geometry(), k.goal)];
    const double got = backward.search().g(layer.vertex(k.start));
    ASSERT_NEAR(got, want, slack(want));
    PlanResult r;
    ASSERT_TRUE(backward.extract_path(layer, k.w.grid.geometry(), r));
    EXPECT_NEAR(r.cost, want, slack(want));
    ++paths;
  }
  EXPECT_GT(paths, 80);
}

// The planner races a forward search on every plan; a new search releases the bound, which keeps
// its page table, and the next install hands that table to the forward search that won, so that
// the forward search after it runs in it without making one (a made table of a small map is
// committed and filled at once). Each search in a handed-back table finds the Dijkstra cost.
TEST(ForwardBound, AReleasedBoundHandsItsPageTableToTheNextForwardSearch) {
  int checked = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params) + "\n" +
                 render(k.w.grid));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    const std::vector<double> dist =
        distances_from(k.w.grid, expected_costs(k.w.grid, k.w.params), k.start);
    const double want = dist[linear_index(k.w.grid.geometry(), k.goal)];
    if (want == CostLayer::kInf)
      continue;
    DStarLite backward;
    backward.reset(layer.box_size());
    DStarLite forward;  // the planner's forward search: reset once, reused while it has a table
    forward.reset(layer.box_size());
    for (int plan = 0; plan < 3; ++plan) {
      SCOPED_TRACE("plan " + std::to_string(plan));
      ASSERT_EQ(forward.search().capacity(), backward.search().capacity());
      forward.set_lazy_escape(false);
      place_start(forward, layer, k.goal);
      forward.set_goal(layer.vertex(k.start));
      forward.initialise(layer);
      ASSERT_EQ(forward.compute_shortest_path(layer, {}, {}), DStarLite::RunEnd::finished);
      place_start(backward, layer, k.start);
      backward.set_goal(layer.vertex(k.goal));
      backward.initialise(layer);  // releases the bound of the plan before
      backward.install_forward(std::move(forward));
      if (plan > 0)
        EXPECT_EQ(forward.search().capacity(), backward.search().capacity());
      else
        EXPECT_EQ(forward.search().capacity(), 0u);  // the bound had no table yet
      ASSERT_EQ(backward.compute_shortest_path(layer, {}, {}), DStarLite::RunEnd::finished);
      ASSERT_NEAR(backward.search().g(layer.vertex(k.start)), want, slack(want));
      if (forward.search().capacity() == 0)
        forward.reset(layer.box_size());
    }
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

}  // namespace
}  // namespace dsp
