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
//  - Robot radius M (robot_radius_m, metres): every cell whose centre lies within M of the centre
//    of an occupied cell (Euclidean, in cells of the grid's resolution; in the plane on 2D maps)
//    is blocked like an occupied cell; the grid's edge and unknown cells block nothing. The model
//    above then runs on the grid with the blocked cells occupied (blocked_grid): the risk is
//    measured from the blocked cells, a soft margin outside the hard one. M = 0 (or any radius
//    below one cell) blocks the occupied cells alone.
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
  /// M, metres, >= 0: the robot's radius (the hard clearance under the risk layer); at most
  /// kMaxRobotRadiusCells cells of the grid it is used with.
  double robot_radius_m = 0.0;

  static constexpr std::int32_t kMaxRiskRadius = 64;
  static constexpr std::int32_t kMaxRobotRadiusCells = 64;

  /// Status::ok, or Status::invalid_parameters when a cost is not finite, C_f <= 0, C_u < C_f,
  /// r is outside [0, kMaxRiskRadius], or M is not a finite number >= 0.
  [[nodiscard]] Status validate() const;
  /// validate(), and invalid_parameters also when M is more than kMaxRobotRadiusCells cells of
  /// `geometry` (M / resolution_m).
  [[nodiscard]] Status validate(const GridGeometry& geometry) const;
};

/// The robot radius of a grid in squared cells: the largest d2 = dx^2 + dy^2 + dz^2 (integers)
/// with sqrt(d2) * resolution_m <= robot_radius_m. A decimal radius that is a whole number of
/// cells in metres (0.15 m at 0.05 m) counts as that many cells: the comparison allows a relative
/// rounding of 1e-9. 0 when the radius is below one cell (only occupied cells block). A radius
/// above CostParams::kMaxRobotRadiusCells cells counts as that many.
[[nodiscard]] std::int32_t robot_radius_d2(double robot_radius_m, const GridGeometry& geometry);

/// The grid the cost model plans on for a robot of radius robot_radius_m: `grid` with every cell
/// blocked by the robot's body (see robot_radius_d2) set occupied. `grid` itself when the radius
/// is below one cell. Work follows the grid's blocks that hold an occupied cell (each grown by the
/// radius), whatever the radius.
[[nodiscard]] OccupancyGrid blocked_grid(const OccupancyGrid& grid, double robot_radius_m);

/// The blocked zone alone: a grid of the same geometry, free but for the cells that the robot's
/// radius blocks and that are not occupied, which are occupied (all free below one cell).
[[nodiscard]] OccupancyGrid clearance_zone(const OccupancyGrid& grid, double robot_radius_m);
/// The cells of the blocked zone: clearance_zone(grid, robot_radius_m).count(occupied).
[[nodiscard]] std::size_t count_clearance_cells(const OccupancyGrid& grid, double robot_radius_m);

/// The distance in metres from the centre of cell c to the nearest centre of an occupied cell
/// within `within_m` of it (0 when c is occupied), or a negative number when there is none.
/// Precondition: grid.geometry().contains(c). O(cells of the ball).
[[nodiscard]] double obstacle_distance_m(const OccupancyGrid& grid, const Cell& c, double within_m);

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

/// C(v) of every cell, linear-index order, +infinity for occupied cells and those the robot's
/// radius blocks. Precondition: params.validate(grid.geometry()) == ok.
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
