// The simulated range sensor (see sensor.hpp): rays from the robot's cell centre, walked cell by
// cell with the Amanatides-Woo traversal ("A Fast Voxel Traversal Algorithm for Ray Tracing",
// 1987), in cell coordinates relative to the robot's cell.
#include "dsp/sim/sensor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace dsp::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// What one sense() call needs while walking rays; no allocation.
class RayCaster {
 public:
  RayCaster(const OccupancyGrid& truth, OccupancyGrid& map, const Cell& robot, double range,
            std::vector<CellUpdate>& changes)
      : truth_(truth),
        map_(map),
        geo_(truth.geometry()),
        robot_(robot),
        range_sq_(range * range),
        changes_(changes) {}

  /// The cell's state in the truth: opaque cells are non-free ones and cells outside the grid.
  [[nodiscard]] bool opaque(const Cell& c) const {
    return !geo_.contains(c) || truth_.at(c) != CellState::free;
  }

  [[nodiscard]] bool in_range(const Cell& c) const {
    const auto dx = static_cast<double>(c.x - robot_.x);
    const auto dy = static_cast<double>(c.y - robot_.y);
    const auto dz = static_cast<double>(c.z - robot_.z);
    return dx * dx + dy * dy + dz * dz <= range_sq_;
  }

  /// Records that `c` (inside the grid) was seen in state `s`.
  void observe(const Cell& c, CellState s) {
    if (map_.at(c) != s) {
      map_.set(c, s);
      changes_.push_back(CellUpdate{c, s});
    }
  }

  void observe_robot_cell() {
    const CellState s = truth_.at(robot_);
    if (s != CellState::unknown)
      observe(robot_, s);
  }

  /// Walks one ray with unit direction d (d[2] == 0 on a 2D grid) while the entry parameter of
  /// the next cell is at most t_limit (cell units from the robot's centre).
  void cast(const double (&d)[3], double t_limit) {
    std::int32_t cell[3] = {robot_.x, robot_.y, robot_.z};
    std::int32_t step[3];
    double t_max[3];    // ray parameter at which the next boundary along the axis is crossed
    double t_delta[3];  // parameter between two boundaries along the axis
    for (int a = 0; a < 3; ++a) {
      if (d[a] > 0.0) {
        step[a] = 1;
        t_delta[a] = 1.0 / d[a];
      } else if (d[a] < 0.0) {
        step[a] = -1;
        t_delta[a] = -1.0 / d[a];
      } else {
        step[a] = 0;
        t_delta[a] = kInf;
      }
      t_max[a] = 0.5 * t_delta[a];  // the ray starts at the centre of the cell
    }
    while (true) {
      const double t = std::min({t_max[0], t_max[1], t_max[2]});
      if (t > t_limit)
        return;
      // Axes crossed at (numerically) the same parameter: the ray passes an edge or a corner.
      const double tolerance = 1e-9 * (1.0 + t);
      int tied[3];
      int k = 0;
      for (int a = 0; a < 3; ++a) {
        if (t_max[a] <= t + tolerance)
          tied[k++] = a;
      }
      if (k >= 2 && sealed(cell, step, tied, k))
        return;
      for (int i = 0; i < k; ++i) {
        cell[tied[i]] += step[tied[i]];
        t_max[tied[i]] += t_delta[tied[i]];
      }
      const Cell c{cell[0], cell[1], cell[2]};
      if (!geo_.contains(c))
        return;
      const CellState s = truth_.at(c);
      if (s == CellState::unknown)
        return;  // opaque and unobserved
      const bool seen = in_range(c);
      if (s == CellState::occupied) {
        if (seen)
          observe(c, CellState::occupied);
        return;
      }
      if (seen)
        observe(c, CellState::free);
    }
  }

 private:
  /// Whether the crossing of the `k` tied axes out of `cell` is closed by opaque side cells (see
  /// sensor.hpp); when it is, observes the truth-occupied side cells within range.
  bool sealed(const std::int32_t (&cell)[3], const std::int32_t (&step)[3], const int (&tied)[3],
              int k) {
    // Side cells: the cell stepped along a non-empty proper subset of the tied axes, grouped by
    // the subset's size (level 1: faces, level 2: edges, only when k == 3).
    Cell sides[2][3];
    int counts[2] = {0, 0};
    for (int mask = 1; mask < (1 << k) - 1; ++mask) {
      std::int32_t p[3] = {cell[0], cell[1], cell[2]};
      int level = 0;
      for (int i = 0; i < k; ++i) {
        if ((mask & (1 << i)) != 0) {
          p[tied[i]] += step[tied[i]];
          ++level;
        }
      }
      sides[level - 1][counts[level - 1]++] = Cell{p[0], p[1], p[2]};
    }
    bool closed = false;
    for (int level = 0; level < k - 1; ++level) {
      bool all_opaque = true;
      for (int i = 0; i < counts[level]; ++i)
        all_opaque = all_opaque && opaque(sides[level][i]);
      closed = closed || all_opaque;
    }
    if (!closed)
      return false;
    for (int level = 0; level < k - 1; ++level) {
      for (int i = 0; i < counts[level]; ++i) {
        const Cell& c = sides[level][i];
        if (geo_.contains(c) && truth_.at(c) == CellState::occupied && in_range(c))
          observe(c, CellState::occupied);
      }
    }
    return true;
  }

  const OccupancyGrid& truth_;
  OccupancyGrid& map_;
  const GridGeometry& geo_;
  Cell robot_;
  double range_sq_;
  std::vector<CellUpdate>& changes_;
};

}  // namespace

std::size_t ray_count(double range_cells, bool three_d) {
  if (three_d) {
    const double n = std::ceil(8.0 * std::numbers::pi * range_cells * range_cells);
    return std::max<std::size_t>(26, static_cast<std::size_t>(n));
  }
  const double n = std::ceil(4.0 * std::numbers::pi * range_cells);
  return std::max<std::size_t>(8, static_cast<std::size_t>(n));
}

void sense(const OccupancyGrid& truth, OccupancyGrid& map, const Cell& robot, double range_cells,
           std::vector<CellUpdate>& changes) {
  const GridGeometry& geo = truth.geometry();
  if (!(map.geometry() == geo) || map.size() != truth.size())
    throw std::invalid_argument("dsp::sim::sense: the truth and the map differ in geometry");
  if (!geo.contains(robot))
    throw std::invalid_argument("dsp::sim::sense: the robot is outside the grid");
  if (!(range_cells > 0.0) || !std::isfinite(range_cells))
    throw std::invalid_argument("dsp::sim::sense: the range must be positive and finite");

  RayCaster caster(truth, map, robot, range_cells, changes);
  caster.observe_robot_cell();
  const bool three_d = !geo.is_2d();
  const std::size_t n = ray_count(range_cells, three_d);
  // A cell with its centre within R is entered at a parameter of at most R + half its diagonal.
  const double t_limit = range_cells + 0.5 * std::sqrt(three_d ? 3.0 : 2.0);
  const double count = static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double fi = static_cast<double>(i);
    double d[3];
    if (three_d) {
      // Fibonacci sphere: equal-area bands in z, golden-angle (pi (3 - sqrt 5)) turns in azimuth.
      constexpr double kGoldenAngle = 2.0 * std::numbers::pi * (2.0 - std::numbers::phi);
      const double z = 1.0 - (2.0 * fi + 1.0) / count;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = kGoldenAngle * fi;
      d[0] = r * std::cos(phi);
      d[1] = r * std::sin(phi);
      d[2] = z;
    } else {
      const double phi = 2.0 * std::numbers::pi * fi / count;
      d[0] = std::cos(phi);
      d[1] = std::sin(phi);
      d[2] = 0.0;
    }
    caster.cast(d, t_limit);
  }
}

std::vector<CellUpdate> sense(const OccupancyGrid& truth, OccupancyGrid& map, const Cell& robot,
                              double range_cells) {
  std::vector<CellUpdate> changes;
  sense(truth, map, robot, range_cells, changes);
  return changes;
}

}  // namespace dsp::sim
