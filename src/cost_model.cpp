#include "dsp/cost_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "detail/obstacle_distance.hpp"

namespace dsp {

std::string_view to_string(RiskFormula f) {
  switch (f) {
    case RiskFormula::released:
      return "released";
    case RiskFormula::paper:
      return "paper";
  }
  return "unknown_formula";
}

Status CostParams::validate() const {
  const bool costs_ok = std::isfinite(free_cost) && std::isfinite(unknown_cost) &&
                        free_cost > 0.0 && unknown_cost >= free_cost;
  const bool radius_ok = risk_radius_cells >= 0 && risk_radius_cells <= kMaxRiskRadius;
  const bool formula_ok =
      risk_formula == RiskFormula::released || risk_formula == RiskFormula::paper;
  const bool robot_ok = std::isfinite(robot_radius_m) && robot_radius_m >= 0.0;
  return costs_ok && radius_ok && formula_ok && robot_ok ? Status::ok : Status::invalid_parameters;
}

Status CostParams::validate(const GridGeometry& geometry) const {
  if (validate() != Status::ok)
    return Status::invalid_parameters;
  if (!(std::isfinite(geometry.resolution_m) && geometry.resolution_m > 0.0))
    return Status::invalid_parameters;
  const double cells = robot_radius_m / geometry.resolution_m;
  return cells <= kMaxRobotRadiusCells * (1.0 + 1e-9) ? Status::ok : Status::invalid_parameters;
}

std::int32_t robot_radius_d2(double robot_radius_m, const GridGeometry& geometry) {
  if (!(robot_radius_m > 0.0) || !(geometry.resolution_m > 0.0))
    return 0;  // also NaN
  constexpr double kMax = CostParams::kMaxRobotRadiusCells;
  const double q = std::min(robot_radius_m / geometry.resolution_m, kMax);
  const double limit = q * q * (1.0 + 1e-9);
  // d2 <= limit, an integer: floor(limit), checked against the rounding of floor itself.
  auto d2 = static_cast<std::int32_t>(std::floor(limit));
  while (static_cast<double>(d2) > limit)
    --d2;
  while (static_cast<double>(d2 + 1) <= limit)
    ++d2;
  return std::clamp<std::int32_t>(
      d2, 0, CostParams::kMaxRobotRadiusCells * CostParams::kMaxRobotRadiusCells);
}

namespace detail {

Clearance clearance_of(double robot_radius_m, const GridGeometry& g) {
  Clearance c;
  c.d2 = robot_radius_d2(robot_radius_m, g);
  auto r = static_cast<std::int32_t>(std::sqrt(static_cast<double>(c.d2)));
  while (r * r > c.d2)
    --r;
  while ((r + 1) * (r + 1) <= c.d2)
    ++r;
  c.reach = r;
  return c;
}

namespace {

/// The lower envelope of the parabolas f(s) + (t - s)^2 of a line (f(s) = src[s * stride],
/// kNoObstacle for none): calls emit(t, g(t)) for t = t0 .. t1 (ascending) with g(t) the minimum
/// over s, or kNoObstacle when that exceeds `cap` or there is no parabola. Felzenszwalb and
/// Huttenlocher (2012), "Distance transforms of sampled functions", with the parabolas that
/// exceed the cap left out; `v` and `z` are scratch of at least n and n + 1 entries.
template <class Emit>
void envelope(const std::int32_t* src, std::size_t stride, std::int32_t n, std::int32_t t0,
              std::int32_t t1, std::int32_t cap, std::int32_t* v, double* z, Emit&& emit) {
  std::int32_t k = -1;  // the last parabola of the envelope
  const auto f = [&](std::int32_t s) {
    return static_cast<std::int64_t>(src[static_cast<std::size_t>(s) * stride]);
  };
  for (std::int32_t q = 0; q < n; ++q) {
    const std::int64_t fq = f(q);
    if (fq > cap)
      continue;  // kNoObstacle too
    const std::int64_t hq = fq + static_cast<std::int64_t>(q) * q;
    double s = 0.0;
    while (k >= 0) {
      const std::int32_t p = v[k];
      const std::int64_t hp = f(p) + static_cast<std::int64_t>(p) * p;
      s = static_cast<double>(hq - hp) / (2.0 * static_cast<double>(q - p));
      if (s > z[k])
        break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  std::int32_t j = 0;
  for (std::int32_t t = t0; t <= t1; ++t) {
    if (k < 0) {
      emit(t, kNoObstacle);
      continue;
    }
    while (z[j + 1] < static_cast<double>(t))
      ++j;
    const std::int64_t d = t - v[j];
    const std::int64_t g = d * d + f(v[j]);
    emit(t, g <= cap ? static_cast<std::int32_t>(g) : kNoObstacle);
  }
}

}  // namespace

void blocked_flags(const OccupancyGrid& grid, const Clearance& c, const CellBox& box,
                   std::vector<std::int32_t>& scratch, std::vector<std::uint8_t>& flags) {
  const GridGeometry& geo = grid.geometry();
  const CellBox out = grow_and_clip(box, 0, geo);
  flags.clear();
  if (out.lo.x > out.hi.x || out.lo.y > out.hi.y || out.lo.z > out.hi.z)
    return;
  const CellBox in = grow_and_clip(out, c.reach, geo);
  // Each pass computes only what the next one reads: x along the rows of `in` for the columns
  // of `out` (array a: nx * my * mz), then y for the rows of `out` (b: nx * ny * mz), then z.
  const std::int32_t nx = out.hi.x - out.lo.x + 1, ny = out.hi.y - out.lo.y + 1,
                     nz = out.hi.z - out.lo.z + 1;
  const std::int32_t mx = in.hi.x - in.lo.x + 1, my = in.hi.y - in.lo.y + 1,
                     mz = in.hi.z - in.lo.z + 1;
  const auto ux = static_cast<std::size_t>(nx), uy = static_cast<std::size_t>(ny);
  const auto umy = static_cast<std::size_t>(my);
  const std::size_t na = ux * umy * static_cast<std::size_t>(mz);
  const std::size_t nb = ux * uy * static_cast<std::size_t>(mz);
  const std::size_t line = static_cast<std::size_t>(std::max(my, mz));
  scratch.assign(na + nb + line, kNoObstacle);
  std::int32_t* a = scratch.data();
  std::int32_t* b = a + na;
  std::int32_t* v = b + nb;
  std::vector<double> z(line + 1);
  const std::int64_t reach = c.reach;
  std::vector<CellState> row(static_cast<std::size_t>(mx));
  const std::int32_t dx0 = out.lo.x - in.lo.x;  // out's first column in a row of `in`
  for (std::int32_t k = 0; k < mz; ++k) {
    for (std::int32_t j = 0; j < my; ++j) {
      grid.read_row(in.lo.x, in.lo.y + j, in.lo.z + k, mx, row.data());
      std::int32_t* dst =
          a + ux * (static_cast<std::size_t>(j) + umy * static_cast<std::size_t>(k));
      std::int64_t last = -reach - 2;  // the last occupied cell seen, far away
      for (std::int32_t x = 0; x < dx0 + nx; ++x) {
        if (row[static_cast<std::size_t>(x)] == CellState::occupied)
          last = x;
        if (x >= dx0 && x - last <= reach)
          dst[x - dx0] = static_cast<std::int32_t>((x - last) * (x - last));
      }
      last = static_cast<std::int64_t>(mx) + reach + 1;
      for (std::int32_t x = mx - 1; x >= dx0; --x) {
        if (row[static_cast<std::size_t>(x)] == CellState::occupied)
          last = x;
        const std::int64_t d = last - x;
        if (x < dx0 + nx && d <= reach) {
          std::int32_t& w = dst[x - dx0];
          w = std::min(w, static_cast<std::int32_t>(d * d));
        }
      }
    }
  }
  const std::int32_t dy0 = out.lo.y - in.lo.y, dz0 = out.lo.z - in.lo.z;
  for (std::int32_t k = 0; k < mz; ++k) {
    for (std::int32_t x = 0; x < nx; ++x) {
      const std::int32_t* src =
          a + static_cast<std::size_t>(x) + ux * umy * static_cast<std::size_t>(k);
      std::int32_t* dst = b + static_cast<std::size_t>(x) + ux * uy * static_cast<std::size_t>(k);
      envelope(
          src, ux, my, dy0, dy0 + ny - 1, c.d2, v, z.data(),
          [&](std::int32_t t, std::int32_t g) { dst[ux * static_cast<std::size_t>(t - dy0)] = g; });
    }
  }
  flags.assign(ux * uy * static_cast<std::size_t>(nz), 0);
  if (mz == 1) {
    for (std::size_t i = 0; i < flags.size(); ++i)
      flags[i] = b[i] <= c.d2 ? 1 : 0;  // kNoObstacle > any d2
    return;
  }
  for (std::int32_t y = 0; y < ny; ++y) {
    for (std::int32_t x = 0; x < nx; ++x) {
      const std::size_t col = static_cast<std::size_t>(x) + ux * static_cast<std::size_t>(y);
      envelope(b + col, ux * uy, mz, dz0, dz0 + nz - 1, c.d2, v, z.data(),
               [&](std::int32_t t, std::int32_t g) {
                 flags[col + ux * uy * static_cast<std::size_t>(t - dz0)] = g <= c.d2 ? 1 : 0;
               });
    }
  }
}

}  // namespace detail

OccupancyGrid blocked_grid(const OccupancyGrid& grid, double robot_radius_m) {
  const GridGeometry& geo = grid.geometry();
  const detail::Clearance c = detail::clearance_of(robot_radius_m, geo);
  if (c.d2 == 0 || grid.size() == 0)
    return grid;
  OccupancyGrid out = grid;
  // Slabs along z (3D) or y (2D) of about 2^20 cells each, so that the scratch stays small.
  const std::int64_t plane =
      geo.is_2d() ? geo.size_x : static_cast<std::int64_t>(geo.size_x) * geo.size_y;
  const auto step = static_cast<std::int32_t>(std::max<std::int64_t>(1, (1 << 20) / plane));
  std::vector<std::int32_t> scratch;
  std::vector<std::uint8_t> flags;
  const std::int32_t len = geo.is_2d() ? geo.size_y : geo.size_z;
  for (std::int32_t lo = 0; lo < len; lo += step) {
    const std::int32_t hi = std::min(len - 1, lo + step - 1);
    const detail::CellBox box =
        geo.is_2d() ? detail::CellBox{Cell{0, lo, 0}, Cell{geo.size_x - 1, hi, 0}}
                    : detail::CellBox{Cell{0, 0, lo}, Cell{geo.size_x - 1, geo.size_y - 1, hi}};
    detail::blocked_flags(grid, c, box, scratch, flags);
    std::size_t i = 0;
    for (std::int32_t z = box.lo.z; z <= box.hi.z; ++z) {
      for (std::int32_t y = box.lo.y; y <= box.hi.y; ++y) {
        for (std::int32_t x = box.lo.x; x <= box.hi.x; ++x, ++i) {
          if (flags[i] != 0)
            out.set(Cell{x, y, z}, CellState::occupied);
        }
      }
    }
  }
  return out;
}

double obstacle_distance_m(const OccupancyGrid& grid, const Cell& c, double within_m) {
  const GridGeometry& geo = grid.geometry();
  if (!(within_m >= 0.0) || !(geo.resolution_m > 0.0))
    return -1.0;
  const double cells = std::min(within_m / geo.resolution_m, 1e6);
  const auto r = static_cast<std::int32_t>(std::ceil(cells));
  const std::int32_t rz = geo.is_2d() ? 0 : r;
  std::int64_t best = -1;
  for (std::int32_t dz = -rz; dz <= rz; ++dz) {
    for (std::int32_t dy = -r; dy <= r; ++dy) {
      for (std::int32_t dx = -r; dx <= r; ++dx) {
        const Cell o{c.x + dx, c.y + dy, c.z + dz};
        if (!geo.contains(o) || grid.at(o) != CellState::occupied)
          continue;
        const std::int64_t d2 = static_cast<std::int64_t>(dx) * dx +
                                static_cast<std::int64_t>(dy) * dy +
                                static_cast<std::int64_t>(dz) * dz;
        if (best < 0 || d2 < best)
          best = d2;
      }
    }
  }
  if (best < 0)
    return -1.0;
  const double d = std::sqrt(static_cast<double>(best)) * geo.resolution_m;
  return d <= within_m * (1.0 + 1e-9) ? d : -1.0;
}

std::vector<std::int32_t> obstacle_distance_sq(const OccupancyGrid& grid, std::int32_t radius) {
  std::vector<std::int32_t> out(grid.size(), kNoObstacle);
  if (grid.size() == 0)
    return out;
  radius = std::max<std::int32_t>(radius, 0);
  const GridGeometry& geo = grid.geometry();
  const detail::CellBox all{Cell{0, 0, 0}, Cell{geo.size_x - 1, geo.size_y - 1, geo.size_z - 1}};
  std::vector<std::int32_t> scratch;
  detail::for_each_obstacle_distance_sq(
      grid, radius, all, scratch, [&](const Cell& c, std::int32_t d2) { out[geo.index(c)] = d2; });
  return out;
}

double risk_cost(std::int32_t d2, const CostParams& params) {
  if (d2 == kNoObstacle)
    return 0.0;
  const double u = params.unknown_cost;
  switch (params.risk_formula) {
    case RiskFormula::released:
      return u / (static_cast<double>(d2) + 2.0);
    case RiskFormula::paper: {
      const std::int64_t r = params.risk_radius_cells;
      if (static_cast<std::int64_t>(d2) >= r * r)
        return 0.0;  // d < r  <=>  d^2 < r^2
      return u / (std::sqrt(static_cast<double>(d2)) + 1.0);
    }
  }
  return 0.0;
}

double cell_cost(CellState s, std::int32_t d2, const CostParams& params) {
  switch (s) {
    case CellState::free:
      return params.free_cost + risk_cost(d2, params);
    case CellState::unknown:
      return params.unknown_cost + risk_cost(d2, params);
    case CellState::occupied:
      break;
  }
  return std::numeric_limits<double>::infinity();
}

std::vector<double> cell_costs(const OccupancyGrid& grid, const CostParams& params) {
  const OccupancyGrid blocked = blocked_grid(grid, params.robot_radius_m);
  const std::vector<std::int32_t> d2 = obstacle_distance_sq(blocked, params.risk_radius_cells);
  std::vector<double> out(grid.size());
  const std::vector<CellState> cells = blocked.dense();
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = cell_cost(cells[i], d2[i], params);
  return out;
}

}  // namespace dsp
