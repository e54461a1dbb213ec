// Shared helpers of the unit tests of the planner's parts (src/detail/cost_layer.hpp,
// heuristic.hpp, dstar_lite.hpp): the expected cost of every cell, evaluated by the library's
// dsp::cell_cost on brute-force obstacle distances, and exact costs from a start to every cell
// by a plain Dijkstra over the oracle's legal moves (tests/property/oracle.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <queue>
#include <random>
#include <utility>
#include <vector>

#include "detail/cost_layer.hpp"
#include "dsp/cost_model.hpp"
#include "dsp/grid.hpp"
#include "property/oracle.hpp"

namespace dsp::test {

/// C(v) of every cell (linear-index order): dsp::cell_cost of its state and its brute-force
/// squared obstacle distance.
inline std::vector<double> expected_costs(const OccupancyGrid& grid, const CostParams& p) {
  const std::vector<std::int32_t> d2 = brute_obstacle_distance_sq(grid, p.risk_radius_cells);
  std::vector<double> out(d2.size());
  for (std::size_t i = 0; i < d2.size(); ++i)
    out[i] = dsp::cell_cost(grid[i], d2[i], p);
  return out;
}

/// The exact cost from `start` to every cell (+infinity where unreachable), by Dijkstra over
/// the oracle's legal moves and move costs.
inline std::vector<double> distances_from(const OccupancyGrid& grid,
                                          const std::vector<double>& costs, const Cell& start) {
  const GridGeometry& g = grid.geometry();
  const std::vector<Cell> offsets = neighbour_offsets(g);
  const std::vector<Cell> cells = all_cells(g);
  std::vector<double> dist(g.cell_count(), kInf);
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  dist[linear_index(g, start)] = 0.0;
  open.push({0.0, linear_index(g, start)});
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[i])
      continue;
    for (const Cell& off : offsets) {
      const Cell v = add(cells[i], off);
      if (!move_is_legal(grid, cells[i], v))
        continue;
      const std::size_t j = linear_index(g, v);
      const double nd = d + move_cost(costs, g, cells[i], v);
      if (nd < dist[j]) {
        dist[j] = nd;
        open.push({nd, j});
      }
    }
  }
  return dist;
}

/// A random small 2D or 3D map, with parameters that give risk and expensive unknown space.
/// `big` maps have more cells than the start region's Dijkstra settles (kEscapePops), so that
/// the region is used.
struct SmallWorld {
  OccupancyGrid grid;
  CostParams params;
};
inline SmallWorld random_world(std::mt19937& rng, bool three_d, bool big = false) {
  const std::int32_t lo = big ? (three_d ? 18 : 36) : 3;
  const std::int32_t hi = big ? (three_d ? 22 : 44) : (three_d ? 8 : 16);
  const GridGeometry g = random_geometry(rng, uniform_int(rng, lo, hi), uniform_int(rng, lo, hi),
                                         three_d ? uniform_int(rng, big ? 4 : 2, 5) : 1);
  SmallWorld w{random_grid(rng, g, uniform(rng, 0.0, 0.3), uniform(rng, 0.0, 0.5)),
               random_params(rng, 3)};
  return w;
}

/// The padded coordinates of cell c in `layer`.
struct Padded {
  std::int32_t x, y, z;
};
inline Padded padded(const detail::CostLayer& layer, const Cell& c) {
  Padded p{};
  layer.decode(layer.vertex(c), p.x, p.y, p.z);
  return p;
}

/// |a - b| within rounding of sums of a few hundred terms.
inline double slack(double a) {
  return 1e-9 * std::max(1.0, std::abs(a));
}

}  // namespace dsp::test
