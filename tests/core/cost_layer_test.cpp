// The cost layer (src/detail/cost_layer.hpp): its codes are the codes of C(v) for the current
// grid (equal to dsp::cell_cost on brute-force obstacle distances), padding blocked, after
// building, after local updates and after a relayout; its edges are the oracle's move costs.
#include "detail/cost_layer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <random>
#include <string>
#include <vector>

#include "core/planner_parts.hpp"

namespace dsp {
namespace {

using namespace dsp::test;
using detail::CostLayer;

/// Every window cell's cost equals the expected one; every other vertex of the box is blocked.
void expect_layer_matches(const CostLayer& layer, const OccupancyGrid& grid,
                          const CostParams& params) {
  const std::vector<double> costs = expected_costs(grid, params);
  const GridGeometry& g = grid.geometry();
  std::size_t window = 0;
  for (const Cell& c : all_cells(g)) {
    const detail::Vertex v = layer.vertex(c);
    ASSERT_TRUE(layer.interior(v)) << describe(c);
    ASSERT_EQ(layer.cell_of(v), c);
    ASSERT_EQ(layer.cost_at(v), costs[linear_index(g, c)]) << describe(c);
    ASSERT_EQ(layer.code(v) == 0, costs[linear_index(g, c)] == kInf);
    ++window;
  }
  std::size_t padding = 0;
  for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
    if (!layer.interior(v)) {
      ASSERT_EQ(layer.code(v), 0u) << "padding vertex " << v;
      ++padding;
    }
  }
  EXPECT_EQ(window + padding, layer.box_size());
}

TEST(CostLayer, BuildGivesTheCostOfEveryCellAndBlocksThePadding) {
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    const SmallWorld w = random_world(rng, seed % 2 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(w.params));
    CostLayer layer;
    layer.build(w.grid, w.params);
    expect_layer_matches(layer, w.grid, w.params);
  }
}

TEST(CostLayer, EdgesAreTheOraclesMoveCosts) {
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const SmallWorld w = random_world(rng, seed % 2 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed));
    CostLayer layer;
    layer.build(w.grid, w.params);
    const std::vector<double> costs = expected_costs(w.grid, w.params);
    const GridGeometry& g = w.grid.geometry();
    ASSERT_EQ(layer.moves().size(), g.is_2d() ? 8u : 26u);
    for (const Cell& u : all_cells(g)) {
      if (w.grid.at(u) == CellState::occupied)
        continue;
      detail::Hood h;
      layer.gather(layer.vertex(u), h);
      for (const detail::Move& m : layer.moves()) {
        const Cell v{u.x + m.dx, u.y + m.dy, u.z + m.dz};
        ASSERT_EQ(CostLayer::neighbour(layer.vertex(u), m), layer.vertex(v));
        const double expected = move_is_legal(w.grid, u, v) ? move_cost(costs, g, u, v) : kInf;
        ASSERT_EQ(layer.edge(h, m), expected) << describe(u) << " -> " << describe(v);
      }
    }
  }
}

/// The compile-time stencil of dimension D has the moves of `layer` in the same order.
template <int D>
void expect_stencil_matches(const CostLayer& layer) {
  using S = detail::Stencil<D>;
  std::size_t j = 0;
  for (int k = 0; k < S::kCells; ++k) {
    if (k == S::kCentre)
      continue;
    ASSERT_LT(j, layer.moves().size());
    const detail::Move& m = layer.moves()[j++];
    EXPECT_EQ(m.hood, k);
    EXPECT_EQ(m.dx, S::dx(k));
    EXPECT_EQ(m.dy, S::dy(k));
    EXPECT_EQ(m.dz, S::dz(k));
    EXPECT_EQ(m.mask, S::kMask[k]) << "cell " << k;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(m.step), std::bit_cast<std::uint64_t>(S::kStep[k]));
    EXPECT_EQ(m.offset, layer.hood_offset(k));
  }
  EXPECT_EQ(j, layer.moves().size());
}

TEST(CostLayer, TheStencilHasTheMovesOfTheLayer) {
  for (const bool is_2d : {true, false}) {
    GridGeometry g;
    g.size_x = 5;
    g.size_y = 4;
    g.size_z = is_2d ? 1 : 3;
    CostLayer layer;
    layer.build(OccupancyGrid(g), CostParams{});
    if (is_2d) {
      expect_stencil_matches<2>(layer);
    } else {
      expect_stencil_matches<3>(layer);
    }
  }
}

TEST(CostLayer, DecodeInvertsTheVertexIndex) {
  GridGeometry g;
  g.size_x = 37;
  g.size_y = 5;
  g.size_z = 11;
  CostLayer layer;
  layer.build(OccupancyGrid(g), CostParams{});
  for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
    std::int32_t x, y, z;
    layer.decode(v, x, y, z);
    ASSERT_EQ(x + static_cast<std::int64_t>(layer.px()) * (y + layer.py() * z), v);
    ASSERT_TRUE(x >= 0 && x < layer.px() && y >= 0 && y < layer.py() && z >= 0 && z < layer.pz());
  }
}

TEST(CostLayer, FastDivisorIsExact) {
  std::mt19937 rng(7);
  for (const std::uint32_t d : {3u, 7u, 64u, 100u, 1000u, 65537u, 4'000'000'000u}) {
    const detail::FastDivisor div(d);
    for (const std::uint32_t n : {0u, 1u, d - 1, d, d + 1, 2 * d - 1, 0xFFFFFFFFu, 0xFFFFFFFEu})
      ASSERT_EQ(div(n), n / d) << n << " / " << d;
    for (int i = 0; i < 100000; ++i) {
      const auto n = static_cast<std::uint32_t>(rng());
      ASSERT_EQ(div(n), n / d) << n << " / " << d;
    }
  }
}

TEST(CostLayer, LocalUpdatesKeepEveryCodeExactAndReportTheChanges) {
  int weakened_seen = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    std::mt19937 rng(seed);
    SmallWorld w = random_world(rng, seed % 2 == 1);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(w.params));
    CostLayer layer;
    layer.build(w.grid, w.params);
    for (int round = 0; round < 4; ++round) {
      std::vector<std::uint16_t> before(layer.box_size());
      std::vector<double> cost_before(layer.box_size());
      for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
        before[v] = layer.code(v);
        cost_before[v] = layer.cost_at(v);
      }
      std::vector<detail::Region> regions;
      for (int k = uniform_int(rng, 1, 5); k > 0; --k) {
        const Cell c = random_cell(rng, w.grid.geometry());
        const CellState old = w.grid.at(c);
        const CellState now = random_state(rng, 0.3, 0.3);
        if (old == now)
          continue;
        w.grid.set(c, now);
        regions.push_back(layer.region_of_change(c, old, now));
      }
      std::vector<detail::Vertex> changed;
      const bool weakened = layer.recompute_regions(w.grid, regions, changed);
      expect_layer_matches(layer, w.grid, w.params);
      // `changed` lists exactly the vertices whose code changed, each once.
      std::vector<detail::Vertex> expected_changed;
      bool expected_weakened = false;
      for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
        if (layer.code(v) == before[v])
          continue;
        expected_changed.push_back(v);
        // A block lost, or a weight (C >= C_u, not occupied) lost.
        const double cu = w.params.unknown_cost;
        const bool heavy_before = before[v] != 0 && cost_before[v] >= cu;
        const bool heavy_now = layer.code(v) != 0 && layer.cost_at(v) >= cu;
        if (before[v] == 0 || (heavy_before && !heavy_now))
          expected_weakened = true;
      }
      std::sort(changed.begin(), changed.end());
      EXPECT_EQ(changed, expected_changed);
      EXPECT_EQ(weakened, expected_weakened);
      weakened_seen += weakened ? 1 : 0;
    }
  }
  EXPECT_GT(weakened_seen, 0);
}

TEST(CostLayer, RelayoutKeepsTheCodesOfTheKeptCells) {
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const SmallWorld w = random_world(rng, seed % 2 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed));
    CostLayer layer;
    layer.build(w.grid, w.params);
    const GridGeometry& g = w.grid.geometry();
    // The same window in a larger box, shifted by t (no cell added or dropped).
    const Cell t{uniform_int(rng, 0, 4), uniform_int(rng, 0, 4),
                 g.is_2d() ? 0 : uniform_int(rng, 0, 4)};
    const detail::Relayout to{layer.px() + t.x + uniform_int(rng, 0, 3),
                              layer.py() + t.y + uniform_int(rng, 0, 3),
                              layer.pz() + t.z + (g.is_2d() ? 0 : uniform_int(rng, 0, 3)), t};
    const detail::CellBox all{Cell{}, Cell{g.size_x - 1, g.size_y - 1, g.size_z - 1}};
    const std::int32_t ox = layer.ox() + t.x, oy = layer.oy() + t.y, oz = layer.oz() + t.z;
    layer.relayout(to, all, Cell{});
    layer.place_window(ox, oy, oz, g);
    ASSERT_EQ(layer.box_size(), to.size());
    expect_layer_matches(layer, w.grid, w.params);
    // The moves follow the new box: every neighbour is found by its offset.
    const Cell c{g.size_x / 2, g.size_y / 2, g.size_z / 2};
    for (const detail::Move& m : layer.moves()) {
      EXPECT_EQ(CostLayer::neighbour(layer.vertex(c), m),
                layer.vertex(Cell{c.x + m.dx, c.y + m.dy, c.z + m.dz}));
    }
  }
}

}  // namespace
}  // namespace dsp
