// The D* Lite search (src/detail/dstar_lite.hpp) over a cost layer: a fresh search finds the
// Dijkstra cost and a path of that cost, and leaves D* Lite's invariant (rhs = min over
// successors of c + g, up to 2^-40 of it, the goal's rhs 0; queued exactly when g != rhs); after
// cost changes and start moves, the repair and the next search give what a fresh search gives.
#include "detail/dstar_lite.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/planner_parts.hpp"

namespace dsp {
namespace {

using namespace dsp::test;
using detail::CostLayer;
using detail::DStarLite;

void place_start(DStarLite& d, const CostLayer& layer, const Cell& c) {
  const Padded p = padded(layer, c);
  d.set_start(layer.vertex(c), p.x, p.y, p.z);
}

/// D* Lite's invariant over every vertex of the window.
void expect_invariant(const DStarLite& d, const CostLayer& layer, const OccupancyGrid& grid) {
  for (const Cell& c : all_cells(grid.geometry())) {
    const detail::Vertex v = layer.vertex(c);
    const detail::Values x = d.search().values(v);
    double rhs = 0.0;
    if (v != d.goal_v()) {
      rhs = kInf;
      detail::Hood h;
      layer.gather(v, h);
      for (const detail::Move& m : layer.moves()) {
        const double e = layer.edge(h, m);
        if (e != kInf)
          rhs = std::min(rhs, e + d.search().g(CostLayer::neighbour(v, m)));
      }
    }
    // rhs is the least successor value, or above it by at most 2^-40 of itself (a lowering by
    // less than rounding is not applied: dstar_lite.cpp).
    if (rhs == kInf) {
      ASSERT_EQ(x.rhs, kInf) << "rhs of " << describe(c);
    } else {
      ASSERT_GE(x.rhs, rhs) << "rhs of " << describe(c);
      ASSERT_LE(x.rhs - rhs, 0x1p-40 * x.rhs) << "rhs of " << describe(c);
    }
    ASSERT_EQ(d.search().queued(v), x.g != x.rhs) << "queued iff inconsistent: " << describe(c);
  }
}

/// Runs the search as plan() does on its first attempt; returns the start's g.
double run_search(DStarLite& d, const CostLayer& layer, const detail::SearchOptions& options,
                  bool repairing) {
  if (d.fresh())
    d.initialise(layer);
  else
    d.sync_start(layer);
  d.begin_plan();
  EXPECT_EQ(d.compute_shortest_path(layer, options, {}, false, repairing),
            DStarLite::RunEnd::finished);
  return d.search().g(d.start_v());
}

struct Case {
  SmallWorld w;
  Cell start, goal;
};
Case random_case(std::mt19937& rng, bool three_d) {
  Case k{random_world(rng, three_d), {}, {}};
  k.start = random_cell(rng, k.w.grid.geometry());
  k.goal = random_cell(rng, k.w.grid.geometry());
  k.w.grid.set(k.start, chance(rng, 0.7) ? CellState::free : CellState::unknown);
  k.w.grid.set(k.goal, CellState::free);
  return k;
}

TEST(DStarLite, FreshSearchEqualsDijkstraAndKeepsTheInvariant) {
  int paths = 0;
  for (std::uint32_t seed = 1; seed <= 80; ++seed) {
    std::mt19937 rng(seed);
    const Case k = random_case(rng, seed % 3 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    detail::SearchOptions options;
    options.use_crossing = seed % 2 == 0;
    options.crossing_trigger = static_cast<std::uint64_t>(uniform_int(rng, 0, 10));
    DStarLite d;
    d.reset(layer.box_size());
    d.set_goal(layer.vertex(k.goal));
    place_start(d, layer, k.start);
    const double g = run_search(d, layer, options, false);
    const double expected =
        dijkstra_cost(k.w.grid, expected_costs(k.w.grid, k.w.params), k.start, k.goal);
    EXPECT_TRUE(rel_near(expected, g, 1e-9));
    if (expected != kInf) {
      PlanResult out;
      ASSERT_TRUE(d.extract_path(layer, k.w.grid.geometry(), out));
      EXPECT_EQ(out.cells.front(), k.start);
      EXPECT_EQ(out.cells.back(), k.goal);
      EXPECT_TRUE(rel_near(expected, out.cost, 1e-9));
      ++paths;
    }
    // Only the start's key ends the loop: the invariant holds at every vertex regardless.
    expect_invariant(d, layer, k.w.grid);
  }
  EXPECT_GT(paths, 40);
}

TEST(DStarLite, RepairAfterChangesEqualsAFreshSearch) {
  int repaired = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    Case k = random_case(rng, seed % 3 == 2);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(k.w.params));
    CostLayer layer;
    layer.build(k.w.grid, k.w.params);
    detail::SearchOptions options;
    options.use_crossing = seed % 2 == 1;
    options.crossing_trigger = static_cast<std::uint64_t>(uniform_int(rng, 0, 10));
    DStarLite d;
    d.reset(layer.box_size());
    d.set_goal(layer.vertex(k.goal));
    place_start(d, layer, k.start);
    run_search(d, layer, options, false);
    const GridGeometry& g = k.w.grid.geometry();
    for (int step = 0; step < 6; ++step) {
      // Some cells change (never the start or the goal), and sometimes the start moves.
      std::vector<detail::Region> regions;
      for (int n = uniform_int(rng, 1, 4); n > 0; --n) {
        const Cell c = random_cell(rng, g);
        if (c == k.start || c == k.goal)
          continue;
        const CellState old = k.w.grid.at(c);
        const CellState now = random_state(rng, 0.3, 0.3);
        if (old == now)
          continue;
        k.w.grid.set(c, now);
        regions.push_back(layer.region_of_change(c, old, now));
      }
      std::vector<detail::Vertex> changed;
      if (layer.recompute_regions(k.w.grid, regions, changed))
        d.note_weakened();
      d.repair(layer, changed, {});
      if (chance(rng, 0.5)) {
        const Cell c = random_cell(rng, g);
        if (k.w.grid.at(c) != CellState::occupied && !(c == k.goal)) {
          k.start = c;
          place_start(d, layer, c);
        }
      }
      const double g_repaired = run_search(d, layer, options, true);
      DStarLite fresh;
      fresh.reset(layer.box_size());
      fresh.set_goal(layer.vertex(k.goal));
      place_start(fresh, layer, k.start);
      const double g_fresh = run_search(fresh, layer, options, false);
      EXPECT_TRUE(rel_near(g_fresh, g_repaired, 1e-9)) << "step " << step;
      EXPECT_TRUE(
          rel_near(dijkstra_cost(k.w.grid, expected_costs(k.w.grid, k.w.params), k.start, k.goal),
                   g_repaired, 1e-9))
          << "step " << step;
      expect_invariant(d, layer, k.w.grid);
      ++repaired;
    }
  }
  EXPECT_GT(repaired, 300);
}

TEST(DStarLite, BeforeTheFirstSearchRepairDoesNothing) {
  std::mt19937 rng(3);
  const Case k = random_case(rng, false);
  CostLayer layer;
  layer.build(k.w.grid, k.w.params);
  DStarLite d;
  d.reset(layer.box_size());
  d.set_goal(layer.vertex(k.goal));
  place_start(d, layer, k.start);
  ASSERT_TRUE(d.fresh());
  d.repair(layer, {layer.vertex(k.start)}, {});
  EXPECT_TRUE(d.fresh());
  EXPECT_EQ(d.search().size(), 0u);
  EXPECT_EQ(d.stats().queue_updates, 0u);
}

// The queue against a sorted list: random keys (many equal k1, k2 of both signs), updates up and
// down, removals; every pop gives the least key (bit for bit as given) and the values of its
// vertex, and the slots of the vertices still queued follow their entries through the moves.
TEST(SearchState, QueuePopsInKeyOrderThroughUpdatesAndRemovals) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> pick(0, 999);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  detail::SearchState q;
  q.reset(1000);
  std::vector<detail::Key> key(1000);
  std::vector<bool> queued(1000, false);
  const auto random_key = [&] {
    const double k1 = std::floor(unit(rng) * 20.0) * 0.5;  // ties of k1
    const double k2 = unit(rng) < 0.5 ? -1.0 / (1.0 + 100.0 * unit(rng)) : 1.0 + unit(rng);
    return detail::Key{k1, k2};
  };
  for (int step = 0; step < 20000; ++step) {
    const auto v = static_cast<std::uint32_t>(pick(rng));
    if (unit(rng) < 0.8) {
      key[v] = random_key();
      q.set_queued(v, detail::Values{static_cast<double>(v), 1.0}, key[v]);
      queued[v] = true;
    } else {
      q.set_consistent(v, 2.0);
      queued[v] = false;
    }
  }
  std::size_t left = static_cast<std::size_t>(std::count(queued.begin(), queued.end(), true));
  ASSERT_EQ(q.size(), left);
  detail::Key last{-1.0, -2.0};
  while (!q.empty()) {
    const detail::Vertex v = q.top();
    ASSERT_TRUE(queued[v]);
    const detail::Key k = q.top_key();
    ASSERT_EQ(std::bit_cast<std::uint64_t>(k.k1), std::bit_cast<std::uint64_t>(key[v].k1));
    ASSERT_EQ(std::bit_cast<std::uint64_t>(k.k2), std::bit_cast<std::uint64_t>(key[v].k2));
    ASSERT_FALSE(detail::SearchState::before(k, last)) << "popped out of order";
    for (std::uint32_t w = 0; w < 1000; ++w) {
      if (queued[w]) {
        ASSERT_FALSE(detail::SearchState::before(key[w], k));
      }
    }
    ASSERT_EQ(q.top_values().g, static_cast<double>(v));
    ASSERT_EQ(q.values(v).g, static_cast<double>(v));
    last = k;
    q.set_consistent(v, 3.0);
    queued[v] = false;
    ASSERT_EQ(q.size(), --left);
  }
}

}  // namespace
}  // namespace dsp

namespace dsp {
namespace {

TEST(DStarLiteRepair, AffectedVerticesAreTheSortedUniqueUnion) {
  // The merge of the shifted lists against a plain sort and unique of every changed vertex, its
  // neighbours and the seeds: unsorted input with repeats, empty lists, 2D and 3D.
  std::mt19937 rng(1812);
  for (const std::int32_t sz : {1, 9}) {
    GridGeometry g;
    g.size_x = 23;
    g.size_y = 17;
    g.size_z = sz;
    const OccupancyGrid grid(g, CellState::free);
    CostLayer layer;
    layer.build(grid, CostParams{});
    for (int round = 0; round < 40; ++round) {
      std::vector<detail::Vertex> changed, seeds;
      const int n = round % 5 == 0 ? 0 : static_cast<int>(rng() % 200);
      for (int i = 0; i < n; ++i) {
        const Cell c{static_cast<std::int32_t>(rng() % 23), static_cast<std::int32_t>(rng() % 17),
                     static_cast<std::int32_t>(rng() % static_cast<std::uint32_t>(sz))};
        changed.push_back(layer.vertex(c));
        if (rng() % 4 == 0)
          changed.push_back(layer.vertex(c));  // a repeat
      }
      if (round % 2 == 1)
        std::sort(changed.begin(), changed.end());
      for (int i = 0; i < static_cast<int>(rng() % 20); ++i)
        seeds.push_back(layer.vertex(Cell{static_cast<std::int32_t>(rng() % 23), 0, 0}));
      std::vector<detail::Vertex> want = seeds;
      for (const detail::Vertex v : changed) {
        want.push_back(v);
        for (const detail::Move& m : layer.moves())
          want.push_back(CostLayer::neighbour(v, m));
      }
      std::sort(want.begin(), want.end());
      want.erase(std::unique(want.begin(), want.end()), want.end());
      EXPECT_EQ(DStarLite::affected_vertices(layer, changed, seeds), want)
          << "sz " << sz << " round " << round;
    }
  }
}

}  // namespace
}  // namespace dsp
