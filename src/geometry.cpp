#include "dsp/geometry.hpp"

#include <cmath>

namespace dsp {

bool GridGeometry::valid() const {
  if (size_x <= 0 || size_y <= 0 || size_z <= 0)
    return false;
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0))
    return false;
  if (!std::isfinite(origin_m.x) || !std::isfinite(origin_m.y) || !std::isfinite(origin_m.z)) {
    return false;
  }
  // The planner pads the grid by one cell on each side (its vertex numbering's bounds).
  return padded_box_fits(std::int64_t{size_x} + 2, std::int64_t{size_y} + 2,
                         std::int64_t{size_z} + 2);
}

Cell GridGeometry::cell(std::size_t i) const {
  const auto sx = static_cast<std::size_t>(size_x);
  const auto sy = static_cast<std::size_t>(size_y);
  return Cell{static_cast<std::int32_t>(i % sx), static_cast<std::int32_t>((i / sx) % sy),
              static_cast<std::int32_t>(i / (sx * sy))};
}

Point GridGeometry::to_world(const Cell& c) const {
  return Point{origin_m.x + (static_cast<double>(c.x) + 0.5) * resolution_m,
               origin_m.y + (static_cast<double>(c.y) + 0.5) * resolution_m,
               origin_m.z + (static_cast<double>(c.z) + 0.5) * resolution_m};
}

std::optional<Cell> GridGeometry::to_cell(const Point& p) const {
  const double fx = std::floor((p.x - origin_m.x) / resolution_m);
  const double fy = std::floor((p.y - origin_m.y) / resolution_m);
  // A 2D grid accepts any z: its single layer stands for the plane.
  const double fz = is_2d() ? 0.0 : std::floor((p.z - origin_m.z) / resolution_m);
  if (!(fx >= 0.0 && fy >= 0.0 && fz >= 0.0))
    return std::nullopt;  // also rejects NaN
  if (fx >= size_x || fy >= size_y || fz >= size_z)
    return std::nullopt;
  return Cell{static_cast<std::int32_t>(fx), static_cast<std::int32_t>(fy),
              static_cast<std::int32_t>(fz)};
}

std::optional<Cell> cell_offset(const GridGeometry& from, const GridGeometry& to) {
  if (from.is_2d() != to.is_2d())
    return std::nullopt;
  const double res = from.resolution_m;
  if (std::abs(to.resolution_m - res) > 1e-9 * res)
    return std::nullopt;
  std::int32_t d[3] = {0, 0, 0};
  const double delta[3] = {to.origin_m.x - from.origin_m.x, to.origin_m.y - from.origin_m.y,
                           to.origin_m.z - from.origin_m.z};
  for (int axis = 0; axis < (from.is_2d() ? 2 : 3); ++axis) {
    const double t = delta[axis] / res;
    const double r = std::round(t);
    if (!(std::abs(t - r) <= 1e-6) || std::abs(r) > 1e9)
      return std::nullopt;
    d[axis] = static_cast<std::int32_t>(r);
  }
  return Cell{d[0], d[1], d[2]};
}

std::string to_string(const Cell& c, bool with_z) {
  std::string s = "(";
  s.append(std::to_string(c.x)).append(",").append(std::to_string(c.y));
  if (with_z)
    s.append(",").append(std::to_string(c.z));
  return s.append(")");
}

std::string size_string(const GridGeometry& g) {
  std::string s = std::to_string(g.size_x);
  s.append(" x ").append(std::to_string(g.size_y));
  if (!g.is_2d())
    s.append(" x ").append(std::to_string(g.size_z));
  return s;
}

}  // namespace dsp
