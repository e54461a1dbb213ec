// The D*+ cost model: cell costs from free/unknown/occupied states plus a proximity risk layer,
// and the cost of moving between neighbouring cells.
//
// Contract (issue #2):
//  - C(v) = C_f + C_r(v) for free cells, C_u + C_r(v) for unknown cells; occupied cells are
//    impassable (cost +infinity) and never part of a path.
//  - risk `released`: C_r(v) = max over occupied o with max(|dx|,|dy|,|dz|) <= r of
//    C_u / (dx^2 + dy^2 + dz^2 + 2), 0 when there is none.
//  - risk `paper`:    C_r(v) = C_u / (d + 1) with d the Euclidean distance in cells from v to the
//    nearest occupied cell, when d < r; 0 otherwise.
//  - Only occupied cells inside the grid produce risk (the outside of the grid does not).
//  - Moving from u to a neighbour v costs |step| * (C(u) + C(v)) / 2 with |step| in {1, sqrt 2,
//    sqrt 3} (cell units); the move is legal only when no cell of the box it spans is occupied
//    (cells outside the grid count as occupied).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

#include "dsp/grid.hpp"
#include "dsp/status.hpp"

namespace dsp {

enum class RiskFormula { released, paper };

/// "released" or "paper".
[[nodiscard]] std::string_view to_string(RiskFormula f);

struct CostParams {
  double free_cost = 1.0;              ///< C_f, > 0
  double unknown_cost = 10000.0;       ///< C_u, >= C_f
  std::int32_t risk_radius_cells = 2;  ///< r, in [0, kMaxRiskRadius]
  RiskFormula risk_formula = RiskFormula::released;

  static constexpr std::int32_t kMaxRiskRadius = 64;

  /// Status::ok, or Status::invalid_parameters when a cost is not finite, C_f <= 0, C_u < C_f,
  /// or r is outside [0, kMaxRiskRadius].
  [[nodiscard]] Status validate() const;
};

/// Marks "no occupied cell within the risk window" in a squared-distance layer.
inline constexpr std::int32_t kNoObstacle = std::numeric_limits<std::int32_t>::max();

/// For every cell, the minimum of dx^2 + dy^2 + dz^2 over occupied cells o of the grid with
/// max(|dx|,|dy|,|dz|) <= radius (0 for an occupied cell), or kNoObstacle. Linear-index order.
/// Runs in O(cells * dimensions * (2 radius + 1)).
[[nodiscard]] std::vector<std::int32_t> obstacle_distance_sq(const OccupancyGrid& grid,
                                                             std::int32_t radius);

/// C_r for a cell whose obstacle_distance_sq is d2. Precondition: params.validate() == ok.
[[nodiscard]] double risk_cost(std::int32_t d2, const CostParams& params);

/// C(v) for a cell in state s with obstacle_distance_sq d2; +infinity for occupied cells.
[[nodiscard]] double cell_cost(CellState s, std::int32_t d2, const CostParams& params);

/// C(v) of every cell, linear-index order. Precondition: params.validate() == ok.
[[nodiscard]] std::vector<double> cell_costs(const OccupancyGrid& grid, const CostParams& params);

/// Octile distance in cell units (2D when dz == 0): the length of the shortest 26-connected path
/// on an empty grid. Multiplied by C_f it is D*+'s (consistent) heuristic.
/// Inline: the planner's heuristic calls it for every key.
[[nodiscard]] inline double octile_distance(std::int32_t dx, std::int32_t dy, std::int32_t dz) {
  // hi >= mid >= lo: (hi - mid) straight moves, (mid - lo) face diagonals, lo body diagonals.
  // Sorted with min and max, not swaps (the order of the three is a coin toss per call, and the
  // swaps' branches mispredicted); the values are integers, so every sum here is exact.
  const double a = std::abs(static_cast<double>(dx));
  const double b = std::abs(static_cast<double>(dy));
  const double c = std::abs(static_cast<double>(dz));
  const double hi = std::max(a, std::max(b, c));
  const double lo = std::min(a, std::min(b, c));
  const double mid = (a + b + c) - hi - lo;
  constexpr double kSqrt2 = 1.4142135623730951;  // std::sqrt(2.0), correctly rounded
  constexpr double kSqrt3 = 1.7320508075688772;  // std::sqrt(3.0)
  return (hi - mid) + kSqrt2 * (mid - lo) + kSqrt3 * lo;
}

}  // namespace dsp
