// Windowed squared distance to the nearest occupied (or blocked) cell, over a sub-box of the
// grid, and the cells blocked by the robot's body (its clearance radius). Shared by the full risk
// layer (cost_model.cpp) and the planner's local updates (detail/cost_layer.cpp).
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/grid.hpp"

namespace dsp::detail {

/// Inclusive box of cells.
struct CellBox {
  Cell lo;
  Cell hi;
};

/// `box` grown by `margin` cells on every side and clipped to the grid.
inline CellBox grow_and_clip(const CellBox& box, std::int32_t margin, const GridGeometry& g) {
  return CellBox{
      Cell{std::max(box.lo.x - margin, 0), std::max(box.lo.y - margin, 0),
           std::max(box.lo.z - margin, 0)},
      Cell{std::min(box.hi.x + margin, g.size_x - 1), std::min(box.hi.y + margin, g.size_y - 1),
           std::min(box.hi.z + margin, g.size_z - 1)}};
}

inline std::size_t volume(const CellBox& b) {
  return static_cast<std::size_t>(b.hi.x - b.lo.x + 1) *
         static_cast<std::size_t>(b.hi.y - b.lo.y + 1) *
         static_cast<std::size_t>(b.hi.z - b.lo.z + 1);
}

/// The occupied cells of a grid as the sources of a distance pass (for_each_distance_sq).
struct OccupiedRows {
  const OccupancyGrid& grid;
  using Value = CellState;
  void read(std::int32_t x0, std::int32_t y, std::int32_t z, std::int32_t n, Value* out) const {
    grid.read_row(x0, y, z, n, out);
  }
  static bool source(Value v) { return v == CellState::occupied; }
};

/// Flagged cells (1) of a box of flags (x fastest, then y, then z) as the sources of a distance
/// pass. Precondition: every row read lies in `box`.
struct FlagRows {
  const std::uint8_t* flags;
  CellBox box;
  using Value = std::uint8_t;
  void read(std::int32_t x0, std::int32_t y, std::int32_t z, std::int32_t n, Value* out) const {
    const auto sx = static_cast<std::size_t>(box.hi.x - box.lo.x + 1);
    const auto sy = static_cast<std::size_t>(box.hi.y - box.lo.y + 1);
    const std::uint8_t* row =
        flags + static_cast<std::size_t>(x0 - box.lo.x) +
        sx * (static_cast<std::size_t>(y - box.lo.y) + sy * static_cast<std::size_t>(z - box.lo.z));
    std::copy(row, row + n, out);
  }
  static bool source(Value v) { return v != 0; }
};

/// For every cell c of `region` (clipped to the grid of geometry `geo`), calls sink(c, d2) with
/// the minimum of dx^2 + dy^2 + dz^2 over the source cells of `rows` (OccupiedRows, FlagRows)
/// within Chebyshev distance `radius` of c, or kNoObstacle. The minimum over a box of a sum of
/// per-axis terms separates into one pass per axis: the nearest source along x (two sweeps),
/// then windowed minima along y and z. Reads the sources in region grown by `radius` (clipped);
/// O(volume * (2 radius + 1)). `scratch` is reused.
template <class Rows, class Sink>
void for_each_distance_sq(const GridGeometry& geo, const Rows& rows, std::int32_t radius,
                          const CellBox& region, std::vector<std::int32_t>& scratch, Sink&& sink) {
  const CellBox out = grow_and_clip(region, 0, geo);
  const CellBox in = grow_and_clip(out, radius, geo);
  const std::int32_t bx = in.hi.x - in.lo.x + 1;
  const std::int32_t by = in.hi.y - in.lo.y + 1;
  const std::int32_t bz = in.hi.z - in.lo.z + 1;
  const std::size_t n = volume(in);
  scratch.assign(2 * n, kNoObstacle);
  std::int32_t* a = scratch.data();      // pass results, ping-pong
  std::int32_t* b = scratch.data() + n;  //
  auto at = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(bx) *
               (static_cast<std::size_t>(y) +
                static_cast<std::size_t>(by) * static_cast<std::size_t>(z));
  };
  const std::int64_t r = radius;
  std::vector<typename Rows::Value> states(static_cast<std::size_t>(bx));
  // Pass x: distance along the row to the nearest source, if within radius.
  for (std::int32_t z = 0; z < bz; ++z) {
    for (std::int32_t y = 0; y < by; ++y) {
      rows.read(in.lo.x, in.lo.y + y, in.lo.z + z, bx, states.data());
      const typename Rows::Value* row = states.data();
      std::int64_t last = -(r + 1) - 1;  // position of the last source seen, far away
      for (std::int32_t x = 0; x < bx; ++x) {
        if (Rows::source(row[x]))
          last = x;
        if (x - last <= r)
          a[at(x, y, z)] = static_cast<std::int32_t>((x - last) * (x - last));
      }
      last = static_cast<std::int64_t>(bx) + r + 1;
      for (std::int32_t x = bx - 1; x >= 0; --x) {
        if (Rows::source(row[x]))
          last = x;
        const std::int64_t d = last - x;
        if (d <= r) {
          std::int32_t& v = a[at(x, y, z)];
          v = std::min(v, static_cast<std::int32_t>(d * d));
        }
      }
    }
  }
  // Windowed minimum of (previous pass + offset^2) along one axis; stride in the box.
  auto pass = [&](const std::int32_t* src, std::int32_t* dst, std::int32_t len, std::size_t stride,
                  std::size_t lines_outer, std::size_t lines_inner, std::size_t outer_stride,
                  std::size_t inner_stride) {
    for (std::size_t o = 0; o < lines_outer; ++o) {
      for (std::size_t i = 0; i < lines_inner; ++i) {
        const std::size_t base = o * outer_stride + i * inner_stride;
        for (std::int32_t t = 0; t < len; ++t) {
          std::int32_t best = kNoObstacle;
          const std::int32_t t0 = std::max<std::int32_t>(0, t - radius);
          const std::int32_t t1 = std::min<std::int32_t>(len - 1, t + radius);
          for (std::int32_t s = t0; s <= t1; ++s) {
            const std::int32_t v = src[base + static_cast<std::size_t>(s) * stride];
            if (v == kNoObstacle)
              continue;
            best = std::min(best, v + (s - t) * (s - t));
          }
          dst[base + static_cast<std::size_t>(t) * stride] = best;
        }
      }
    }
  };
  const auto ux = static_cast<std::size_t>(bx);
  const auto uy = static_cast<std::size_t>(by);
  const auto uz = static_cast<std::size_t>(bz);
  // Pass y: lines along y for every (x, z).
  pass(a, b, by, ux, uz, ux, ux * uy, 1);
  // Pass z: lines along z for every (x, y).
  if (bz > 1) {
    pass(b, a, bz, ux * uy, uy, ux, ux, 1);
    std::swap(a, b);
  }
  for (std::int32_t z = out.lo.z; z <= out.hi.z; ++z) {
    for (std::int32_t y = out.lo.y; y <= out.hi.y; ++y) {
      for (std::int32_t x = out.lo.x; x <= out.hi.x; ++x) {
        sink(Cell{x, y, z}, b[at(x - in.lo.x, y - in.lo.y, z - in.lo.z)]);
      }
    }
  }
}

/// for_each_distance_sq with the occupied cells of `grid` as the sources.
template <class Sink>
void for_each_obstacle_distance_sq(const OccupancyGrid& grid, std::int32_t radius,
                                   const CellBox& region, std::vector<std::int32_t>& scratch,
                                   Sink&& sink) {
  for_each_distance_sq(grid.geometry(), OccupiedRows{grid}, radius, region, scratch,
                       std::forward<Sink>(sink));
}

/// The robot's body in cells of a grid (dsp::robot_radius_d2): a cell is blocked when the
/// centre of an occupied cell lies within squared distance d2 (cells^2) of its own; reach =
/// floor(sqrt(d2)) bounds the offset along each axis. d2 == 0: the occupied cells alone block.
struct Clearance {
  std::int32_t d2 = 0;
  std::int32_t reach = 0;
};

/// The clearance of a robot of radius `robot_radius_m` (>= 0, finite) on a grid of geometry g,
/// its reach capped at CostParams::kMaxRobotRadiusCells.
[[nodiscard]] Clearance clearance_of(double robot_radius_m, const GridGeometry& g);

/// The scratch space of blocked_flags and its result.
struct BodyScratch {
  std::vector<std::int16_t> values;
  std::vector<std::uint8_t> any;
  std::vector<std::uint8_t> flags;  ///< the result
  [[nodiscard]] std::size_t capacity_bytes() const {
    return values.capacity() * sizeof(std::int16_t) + any.capacity() + flags.capacity();
  }
};

/// The blocked cells of `box` (clipped to the grid): scratch.flags[i] = 1 for an occupied cell or
/// one within the clearance of one, 0 else, x fastest, then y, then z. Reads occupancy in the box
/// grown by c.reach; O(cells read * (2 reach + 1)) in vector instructions, rows without an
/// obstacle within reach skipped. Precondition: 0 < c.d2 <= kMaxRobotRadiusCells^2.
void blocked_flags(const OccupancyGrid& grid, const Clearance& c, const CellBox& box,
                   BodyScratch& scratch);

/// The cost model's distance pass: for every cell c of `region` (clipped to the grid), calls
/// sink(c, d2) with 0 when c is blocked (occupied or within the clearance `c` of an occupied
/// cell), else the minimum of dx^2 + dy^2 + dz^2 over blocked cells within Chebyshev distance
/// `radius` of c, or kNoObstacle. With c.d2 == 0 it is for_each_obstacle_distance_sq. Reads
/// occupancy in region grown by radius + c.reach.
template <class Sink>
void for_each_cost_distance_sq(const OccupancyGrid& grid, const Clearance& c, std::int32_t radius,
                               const CellBox& region, std::vector<std::int32_t>& scratch,
                               BodyScratch& body, Sink&& sink) {
  const GridGeometry& geo = grid.geometry();
  if (c.d2 == 0) {
    for_each_distance_sq(geo, OccupiedRows{grid}, radius, region, scratch,
                         std::forward<Sink>(sink));
    return;
  }
  const CellBox out = grow_and_clip(region, 0, geo);
  if (out.lo.x > out.hi.x || out.lo.y > out.hi.y || out.lo.z > out.hi.z)
    return;
  const CellBox in = grow_and_clip(out, radius, geo);  // the box the risk passes read
  blocked_flags(grid, c, in, body);
  for_each_distance_sq(geo, FlagRows{body.flags.data(), in}, radius, out, scratch,
                       std::forward<Sink>(sink));
}

}  // namespace dsp::detail
