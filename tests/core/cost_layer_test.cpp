// The cost layer (src/detail/cost_layer.hpp): its codes are the codes of C(v) for the current
// grid (equal to dsp::cell_cost on brute-force obstacle distances), padding blocked, after
// building, after local updates and after a relayout; its edges are the oracle's move costs.
#include "detail/cost_layer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdlib>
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

/// Every edge out of every free or unknown cell of `w` (CostLayer::gather, then edge) is the
/// oracle's move cost.
void expect_edges_match(const SmallWorld& w) {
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

TEST(CostLayer, EdgesAreTheOraclesMoveCosts) {
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    const SmallWorld w = random_world(rng, seed % 2 == 0);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_edges_match(w);
  }
}

// Grids of several blocks along every axis (8^3 in 3D, 16^2 in 2D by default), so that the
// gather's paths are all taken inside the window: a neighbourhood in one block, across a block
// face along y or z only, and on either face along x; and near the window's sides.
TEST(CostLayer, EdgesAreTheOraclesMoveCostsAcrossBlockFaces) {
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    std::mt19937 rng(seed);
    const bool three_d = seed % 2 == 0;
    const GridGeometry g =
        three_d ? random_geometry(rng, uniform_int(rng, 17, 26), uniform_int(rng, 17, 26),
                                  uniform_int(rng, 17, 20))
                : random_geometry(rng, uniform_int(rng, 33, 50), uniform_int(rng, 33, 50), 1);
    const SmallWorld w{random_grid(rng, g, uniform(rng, 0.0, 0.3), uniform(rng, 0.0, 0.5)),
                       random_params(rng, 3)};
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + std::to_string(g.size_x) + " x " +
                 std::to_string(g.size_y) + " x " + std::to_string(g.size_z));
    expect_edges_match(w);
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

/// Recomputes `regions` (the grid already changed) and checks the result: every code exact,
/// `changed` exactly the vertices whose code changed, each once, and the weakened flag exactly
/// whether a cell lost its block or its weight (C >= C_u, not occupied). Returns the flag.
bool recompute_and_check(CostLayer& layer, const OccupancyGrid& grid, const CostParams& params,
                         const std::vector<detail::Region>& regions) {
  std::vector<std::uint16_t> before(layer.box_size());
  std::vector<double> cost_before(layer.box_size());
  for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
    before[v] = layer.code(v);
    cost_before[v] = layer.cost_at(v);
  }
  std::vector<detail::Vertex> changed;
  const bool weakened = layer.recompute_regions(grid, regions, changed);
  expect_layer_matches(layer, grid, params);
  std::vector<detail::Vertex> expected_changed;
  bool expected_weakened = false;
  for (detail::Vertex v = 0; v < layer.box_size(); ++v) {
    if (layer.code(v) == before[v])
      continue;
    expected_changed.push_back(v);
    const double cu = params.unknown_cost;
    const bool heavy_before = before[v] != 0 && cost_before[v] >= cu;
    const bool heavy_now = layer.code(v) != 0 && layer.cost_at(v) >= cu;
    if (before[v] == 0 || (heavy_before && !heavy_now))
      expected_weakened = true;
  }
  std::sort(changed.begin(), changed.end());
  EXPECT_EQ(changed, expected_changed);
  EXPECT_EQ(weakened, expected_weakened);
  return weakened;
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
      weakened_seen += recompute_and_check(layer, w.grid, w.params, regions) ? 1 : 0;
    }
  }
  EXPECT_GT(weakened_seen, 0);
}

/// Carves a tunnel along one axis into `grid`: a free core (3 cells across, 1 in 2D) in an
/// occupied shell, over cells still unknown; appends the regions of its changes.
void carve_tunnel(std::mt19937& rng, OccupancyGrid& grid, const CostLayer& layer,
                  std::vector<detail::Region>& regions) {
  const GridGeometry& g = grid.geometry();
  const Cell a = random_cell(rng, g);
  const int axis = uniform_int(rng, 0, g.is_2d() ? 1 : 2);
  const std::int32_t length = uniform_int(rng, 20, 90);
  const std::int32_t across = g.is_2d() ? 0 : 1;
  for (std::int32_t t = 0; t < length; ++t) {
    for (std::int32_t u = -2; u <= 2; ++u) {
      for (std::int32_t w = -2 * across; w <= 2 * across; ++w) {
        Cell c = a;
        std::int32_t* along[3] = {&c.x, &c.y, &c.z};
        *along[axis] += t;
        *along[(axis + 1) % (g.is_2d() ? 2 : 3)] += u;
        if (!g.is_2d())
          *along[(axis + 2) % 3] += w;
        if (!g.contains(c))
          continue;
        const bool core = std::abs(u) <= 1 && std::abs(w) <= across;
        const CellState old = grid.at(c);
        const CellState now = core ? CellState::free : CellState::occupied;
        if (old == now || (!core && old != CellState::unknown))
          continue;
        grid.set(c, now);
        regions.push_back(layer.region_of_change(c, old, now));
      }
    }
  }
}

// Maps the size of a small mine: clusters of changes (new tunnels: thousands of cells), changes
// scattered far apart, and one large region holding a few changes in a box of mostly unknown
// space (what a grown map recomputes), alone and together in one call, so that the split of
// the regions' bounds and the cut of large pieces around their inert parts are both taken.
TEST(CostLayer, ClusteredScatteredAndLargeRegionsAreRecomputedExactly) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    std::mt19937 rng(seed);
    const bool three_d = seed <= 2;
    const GridGeometry g = three_d ? GridGeometry{150, 120, 20} : GridGeometry{480, 360, 1};
    OccupancyGrid grid(g, CellState::unknown);
    const CostParams params = random_params(rng, 3);
    SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(params));
    CostLayer layer;
    {
      std::vector<detail::Region> unused;
      for (int k = 0; k < 12; ++k)
        carve_tunnel(rng, grid, layer, unused);
    }
    layer.build(grid, params);
    expect_layer_matches(layer, grid, params);
    for (int round = 0; round < 4; ++round) {
      std::vector<detail::Region> regions;
      if (round == 0 || round == 3) {
        for (int k = 0; k < 3; ++k)
          carve_tunnel(rng, grid, layer, regions);
      }
      if (round == 1 || round == 3) {
        for (int k = 0; k < 150; ++k) {
          const Cell c = random_cell(rng, g);
          const CellState old = grid.at(c);
          const CellState now = random_state(rng, 0.3, 0.3);
          if (old == now)
            continue;
          grid.set(c, now);
          regions.push_back(layer.region_of_change(c, old, now));
        }
      }
      if (round == 2 || round == 3) {
        const Cell lo{uniform_int(rng, 0, g.size_x / 2), uniform_int(rng, 0, g.size_y / 2), 0};
        const Cell hi{lo.x + g.size_x / 2 - 1, lo.y + g.size_y / 2 - 1, g.size_z - 1};
        for (int k = 0; k < 5; ++k) {
          const Cell c{uniform_int(rng, lo.x, hi.x), uniform_int(rng, lo.y, hi.y),
                       uniform_int(rng, lo.z, hi.z)};
          grid.set(c, random_state(rng, 0.5, 0.0));
        }
        regions.push_back(detail::Region{detail::CellBox{lo, hi}, params.risk_radius_cells});
      }
      SCOPED_TRACE("round " + std::to_string(round) + ", " + std::to_string(regions.size()) +
                   " regions");
      recompute_and_check(layer, grid, params, regions);
    }
  }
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
