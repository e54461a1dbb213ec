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

/// "No occupied cell within reach" in the passes of blocked_flags: above every squared distance
/// they keep (at most kMaxRobotRadiusCells^2), and a sum of it and a squared offset (at most as
/// much again) stays far from the int16 limit.
constexpr std::int16_t kFar = 16384;
static_assert(CostParams::kMaxRobotRadiusCells * CostParams::kMaxRobotRadiusCells < kFar &&
              kFar + CostParams::kMaxRobotRadiusCells * CostParams::kMaxRobotRadiusCells <
                  std::numeric_limits<std::int16_t>::max());

/// dst[i] = min(dst[i], src[i] + add, kFar) for i < n: the compiler vectorises it (signed 16-bit
/// minima are SSE2's pminsw).
void min_add(std::int16_t* __restrict dst, const std::int16_t* __restrict src, std::int32_t n,
             std::int16_t add) {
  for (std::int32_t i = 0; i < n; ++i) {
    const auto v = static_cast<std::int16_t>(src[i] + add);
    dst[i] = std::min(dst[i], v);
  }
}

}  // namespace

void blocked_flags(const OccupancyGrid& grid, const Clearance& c, const CellBox& box,
                   BodyScratch& scratch) {
  const GridGeometry& geo = grid.geometry();
  const CellBox out = grow_and_clip(box, 0, geo);
  std::vector<std::uint8_t>& flags = scratch.flags;
  flags.clear();
  if (out.lo.x > out.hi.x || out.lo.y > out.hi.y || out.lo.z > out.hi.z)
    return;
  const CellBox in = grow_and_clip(out, c.reach, geo);
  // The squared distance to the nearest occupied cell within the box of side 2 reach + 1 (every
  // cell of the ball lies in it) separates into one pass per axis, each a minimum over the
  // 2 reach + 1 offsets s of the last pass's values at s plus s^2, done a row (x) at a time with
  // the rows' values side by side so that the minima are vector instructions. Each pass computes
  // only what the next reads: x for the columns of `out` on the rows of `in` (array a: nx * my *
  // mz), y for the rows of `out` (b: nx * ny * mz), then z. A row without an obstacle within
  // reach is marked empty and skipped by the next pass.
  const std::int32_t nx = out.hi.x - out.lo.x + 1, ny = out.hi.y - out.lo.y + 1,
                     nz = out.hi.z - out.lo.z + 1;
  const std::int32_t mx = in.hi.x - in.lo.x + 1, my = in.hi.y - in.lo.y + 1,
                     mz = in.hi.z - in.lo.z + 1;
  const std::int32_t reach = c.reach;
  const auto ux = static_cast<std::size_t>(nx);
  const std::size_t rows_a = static_cast<std::size_t>(my) * static_cast<std::size_t>(mz);
  const std::size_t rows_b = static_cast<std::size_t>(ny) * static_cast<std::size_t>(mz);
  const std::size_t padded = static_cast<std::size_t>(mx) + 2 * static_cast<std::size_t>(reach);
  scratch.values.resize(ux * (rows_a + rows_b) + padded + ux);
  scratch.any.assign(rows_a + rows_b, 0);
  std::int16_t* a = scratch.values.data();
  std::int16_t* b = a + ux * rows_a;
  std::int16_t* line = b + ux * rows_b;  // a row of `in`, kFar-padded by reach on each side
  std::int16_t* acc = line + padded;     // the z pass's minima of one row
  std::uint8_t* any_a = scratch.any.data();
  std::uint8_t* any_b = any_a + rows_a;
  std::vector<CellState> row(static_cast<std::size_t>(mx));
  const std::int32_t dx0 = out.lo.x - in.lo.x, dy0 = out.lo.y - in.lo.y, dz0 = out.lo.z - in.lo.z;
  std::fill(line, line + padded, kFar);
  // Pass x.
  for (std::int32_t k = 0; k < mz; ++k) {
    for (std::int32_t j = 0; j < my; ++j) {
      grid.read_row(in.lo.x, in.lo.y + j, in.lo.z + k, mx, row.data());
      if (std::find(row.begin(), row.end(), CellState::occupied) == row.end())
        continue;  // most rows: nothing within reach along x
      const std::size_t r = static_cast<std::size_t>(j) + static_cast<std::size_t>(my) * k;
      any_a[r] = 1;
      for (std::int32_t x = 0; x < mx; ++x)
        line[reach + x] = row[static_cast<std::size_t>(x)] == CellState::occupied ? 0 : kFar;
      std::int16_t* dst = a + ux * r;
      std::fill(dst, dst + nx, kFar);
      for (std::int32_t s = -reach; s <= reach; ++s)
        min_add(dst, line + reach + dx0 + s, nx, static_cast<std::int16_t>(s * s));
    }
  }
  // Pass y (rows of `out` along y, every z of `in`).
  for (std::int32_t k = 0; k < mz; ++k) {
    for (std::int32_t y = 0; y < ny; ++y) {
      const std::size_t r = static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * k;
      std::int16_t* dst = b + ux * r;
      bool filled = false;
      for (std::int32_t s = -reach; s <= reach; ++s) {
        const std::int32_t j = y + dy0 + s;
        if (j < 0 || j >= my)
          continue;
        const std::size_t ra = static_cast<std::size_t>(j) + static_cast<std::size_t>(my) * k;
        if (any_a[ra] == 0)
          continue;
        if (!filled) {
          std::fill(dst, dst + nx, kFar);
          filled = true;
        }
        min_add(dst, a + ux * ra, nx, static_cast<std::int16_t>(s * s));
      }
      any_b[r] = filled ? 1 : 0;
    }
  }
  // Pass z, then the threshold (2D: the y pass's values).
  flags.assign(ux * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz), 0);
  const auto d2 = static_cast<std::int16_t>(c.d2);
  for (std::int32_t z = 0; z < nz; ++z) {
    for (std::int32_t y = 0; y < ny; ++y) {
      bool filled = false;
      for (std::int32_t s = -reach; s <= reach; ++s) {
        const std::int32_t k = z + dz0 + s;
        if (k < 0 || k >= mz)
          continue;
        const std::size_t rb = static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * k;
        if (any_b[rb] == 0)
          continue;
        if (!filled) {
          std::fill(acc, acc + nx, kFar);
          filled = true;
        }
        min_add(acc, b + ux * rb, nx, static_cast<std::int16_t>(s * s));
      }
      if (!filled)
        continue;
      std::uint8_t* f =
          flags.data() + ux * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * z);
      for (std::int32_t x = 0; x < nx; ++x)
        f[x] = acc[x] <= d2 ? 1 : 0;
    }
  }
}

}  // namespace detail

namespace {

/// Calls f(c) for every cell c that the robot's radius blocks and that is not occupied, at least
/// once (cells near two runs may come twice). Work follows the grid's blocks: only the runs
/// along x of storage blocks that hold an occupied cell are computed, each grown by the reach.
template <class F>
void for_each_clearance_cell(const OccupancyGrid& grid, const detail::Clearance& c, F&& f) {
  const GridGeometry& geo = grid.geometry();
  const BlockArray<CellState>& cells = grid.blocks();
  const std::int32_t wx = 1 << cells.bits_x(), wy = 1 << cells.bits_y(), wz = 1 << cells.bits_z();
  const auto holds_occupied = [&](std::size_t b) {
    if (cells.uniform(b))
      return cells.block_data(b)[0] == CellState::occupied;
    const CellState* d = cells.block_data(b);
    return std::find(d, d + cells.block_cells(), CellState::occupied) != d + cells.block_cells();
  };
  detail::BodyScratch scratch;
  std::vector<CellState> row;
  for (std::int32_t kz = 0; kz < cells.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < cells.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < cells.blocks_x();) {
        if (!holds_occupied(cells.block_index(kx, ky, kz))) {
          ++kx;
          continue;
        }
        std::int32_t end = kx + 1;
        while (end < cells.blocks_x() && holds_occupied(cells.block_index(end, ky, kz)))
          ++end;
        const std::int32_t rz = geo.is_2d() ? 0 : c.reach;
        const detail::CellBox box = detail::grow_and_clip(
            detail::CellBox{
                Cell{kx * wx - c.reach, ky * wy - c.reach, kz * wz - rz},
                Cell{end * wx - 1 + c.reach, (ky + 1) * wy - 1 + c.reach, (kz + 1) * wz - 1 + rz}},
            0, geo);
        kx = end;
        detail::blocked_flags(grid, c, box, scratch);
        const std::int32_t n = box.hi.x - box.lo.x + 1;
        row.resize(static_cast<std::size_t>(n));
        const std::uint8_t* flag = scratch.flags.data();
        for (std::int32_t z = box.lo.z; z <= box.hi.z; ++z) {
          for (std::int32_t y = box.lo.y; y <= box.hi.y; ++y, flag += n) {
            if (std::find(flag, flag + n, std::uint8_t{1}) == flag + n)
              continue;
            grid.read_row(box.lo.x, y, z, n, row.data());
            for (std::int32_t x = 0; x < n; ++x) {
              if (flag[x] != 0 && row[static_cast<std::size_t>(x)] != CellState::occupied)
                f(Cell{box.lo.x + x, y, z});
            }
          }
        }
      }
    }
  }
}

}  // namespace

OccupancyGrid blocked_grid(const OccupancyGrid& grid, double robot_radius_m) {
  const detail::Clearance c = detail::clearance_of(robot_radius_m, grid.geometry());
  if (c.d2 == 0 || grid.size() == 0)
    return grid;
  OccupancyGrid out = grid;
  for_each_clearance_cell(grid, c, [&](const Cell& v) { out.set(v, CellState::occupied); });
  return out;
}

std::size_t count_clearance_cells(const OccupancyGrid& grid, double robot_radius_m) {
  return clearance_zone(grid, robot_radius_m).count(CellState::occupied);
}

OccupancyGrid clearance_zone(const OccupancyGrid& grid, double robot_radius_m) {
  OccupancyGrid zone(grid.geometry(), CellState::free);
  const detail::Clearance c = detail::clearance_of(robot_radius_m, grid.geometry());
  if (c.d2 == 0 || grid.size() == 0)
    return zone;
  for_each_clearance_cell(grid, c, [&](const Cell& v) { zone.set(v, CellState::occupied); });
  return zone;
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
