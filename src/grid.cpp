#include "dsp/grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace dsp {

namespace detail {

void advise_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Only whole huge pages inside the buffer, and only for buffers of a few of them.
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  if (p == nullptr || bytes < 2 * kHugePage)
    return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePage - 1);
  if (last > first)
    (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);  // a hint only
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace detail

namespace {

void check_geometry(const GridGeometry& geometry) {
  if (!geometry.valid()) {
    throw std::invalid_argument(
        "dsp::OccupancyGrid: invalid geometry (sizes must be positive, "
        "resolution positive and finite, with a one-cell border fewer than 2^40 cells and at "
        "most 2^23 along each axis)");
  }
}

}  // namespace

OccupancyGrid::OccupancyGrid(const GridGeometry& geometry, CellState fill) : geometry_(geometry) {
  check_geometry(geometry);
  cells_.reset(geometry.size_x, geometry.size_y, geometry.size_z, fill);
}

OccupancyGrid::OccupancyGrid(const GridGeometry& geometry, const std::vector<CellState>& cells)
    : geometry_(geometry) {
  check_geometry(geometry);
  if (cells.size() != geometry.cell_count()) {
    throw std::invalid_argument("dsp::OccupancyGrid: " + std::to_string(cells.size()) +
                                " cells given for a geometry of " +
                                std::to_string(geometry.cell_count()));
  }
  cells_.assign(cells.data(), geometry.size_x, geometry.size_y, geometry.size_z);
}

std::vector<CellState> OccupancyGrid::dense() const {
  std::vector<CellState> out(size());
  for (std::int32_t z = 0; z < geometry_.size_z; ++z) {
    for (std::int32_t y = 0; y < geometry_.size_y; ++y)
      read_row(0, y, z, geometry_.size_x, out.data() + geometry_.index(Cell{0, y, z}));
  }
  return out;
}

bool OccupancyGrid::states_valid() const {
  return cells_.all_stored(
      [](CellState s) { return static_cast<std::uint8_t>(s) <= static_cast<std::uint8_t>(2); });
}

std::size_t OccupancyGrid::count(CellState s) const {
  // Block by block: a uniform block counts its cells inside the grid at once.
  std::size_t n = 0;
  const std::int32_t wx = 1 << cells_.bits_x(), wy = 1 << cells_.bits_y(),
                     wz = 1 << cells_.bits_z();
  for (std::int32_t kz = 0; kz < cells_.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < cells_.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < cells_.blocks_x(); ++kx) {
        const std::size_t b = cells_.block_index(kx, ky, kz);
        const std::int32_t x1 = std::min(geometry_.size_x, (kx + 1) * wx);
        const std::int32_t y1 = std::min(geometry_.size_y, (ky + 1) * wy);
        const std::int32_t z1 = std::min(geometry_.size_z, (kz + 1) * wz);
        if (cells_.uniform(b)) {
          if (cells_.block_data(b)[0] == s)
            n += static_cast<std::size_t>(x1 - kx * wx) * static_cast<std::size_t>(y1 - ky * wy) *
                 static_cast<std::size_t>(z1 - kz * wz);
          continue;
        }
        const CellState* data = cells_.block_data(b);
        if (x1 - kx * wx == wx && y1 - ky * wy == wy && z1 - kz * wz == wz) {
          n += static_cast<std::size_t>(
              std::count(data, data + cells_.block_cells(), s));  // the whole block is inside
          continue;
        }
        for (std::int32_t z = kz * wz; z < z1; ++z) {
          for (std::int32_t y = ky * wy; y < y1; ++y) {
            for (std::int32_t x = kx * wx; x < x1; ++x)
              n += data[cells_.offset_of(x, y, z)] == s ? 1 : 0;
          }
        }
      }
    }
  }
  return n;
}

OccupancyGrid OccupancyGrid::grown(const GridGeometry& bigger) const {
  check_geometry(bigger);
  const GridGeometry& g = geometry_;
  // `bigger`'s cell of this grid's cell (0, 0, 0): whole blocks on, the grid inside.
  const std::optional<Cell> at = cell_offset(bigger, g);
  const std::int32_t width[3] = {1 << cells_.bits_x(), 1 << cells_.bits_y(), 1 << cells_.bits_z()};
  bool fits = at.has_value();
  if (fits) {
    const std::int64_t shift[3] = {at->x, at->y, at->z};
    const std::int64_t size[3] = {g.size_x, g.size_y, g.size_z};
    const std::int64_t big[3] = {bigger.size_x, bigger.size_y, bigger.size_z};
    for (int a = 0; a < 3; ++a)
      fits = fits && shift[a] >= 0 && shift[a] % width[a] == 0 && shift[a] + size[a] <= big[a];
  }
  if (!fits) {
    throw std::invalid_argument(
        "dsp::OccupancyGrid::grown: the geometry " + size_string(bigger) +
        " does not hold the grid at a shift of whole blocks with the same resolution");
  }
  OccupancyGrid out;
  out.geometry_ = bigger;
  out.cells_ = cells_.embedded(bigger.size_x, bigger.size_y, bigger.size_z, at->x / width[0],
                               at->y / width[1], at->z / width[2], CellState::unknown);
  return out;
}

std::optional<GridGeometry> grown_geometry(const GridGeometry& g, std::span<const Point> points) {
  if (!g.valid())
    return std::nullopt;
  const int axes = g.is_2d() ? 2 : 3;
  const std::int64_t width = block_side(g.is_2d());
  std::int64_t lo[3] = {0, 0, 0};
  std::int64_t hi[3] = {std::int64_t{g.size_x} - 1, std::int64_t{g.size_y} - 1,
                        std::int64_t{g.size_z} - 1};
  const double origin[3] = {g.origin_m.x, g.origin_m.y, g.origin_m.z};
  for (const Point& p : points) {
    const double at[3] = {p.x, p.y, p.z};
    for (int a = 0; a < axes; ++a) {
      const double f = std::floor((at[a] - origin[a]) / g.resolution_m);
      if (!std::isfinite(f) || std::abs(f) > 1e12)
        return std::nullopt;  // not finite, or far past any box a grid can index
      lo[a] = std::min(lo[a], static_cast<std::int64_t>(f));
      hi[a] = std::max(hi[a], static_cast<std::int64_t>(f));
    }
  }
  GridGeometry out = g;
  std::int64_t size[3] = {g.size_x, g.size_y, g.size_z};
  double* out_origin[3] = {&out.origin_m.x, &out.origin_m.y, &out.origin_m.z};
  for (int a = 0; a < axes; ++a) {
    // Down to a whole block below the old origin (floor division of a negative index).
    const std::int64_t first = lo[a] >= 0 ? 0 : -((-lo[a] + width - 1) / width) * width;
    size[a] = hi[a] - first + 1;
    *out_origin[a] = origin[a] + static_cast<double>(first) * g.resolution_m;
  }
  if (!GridGeometry::padded_box_fits(size[0] + 2, size[1] + 2, g.is_2d() ? 3 : size[2] + 2))
    return std::nullopt;
  out.size_x = static_cast<std::int32_t>(size[0]);
  out.size_y = static_cast<std::int32_t>(size[1]);
  out.size_z = static_cast<std::int32_t>(size[2]);
  return out;
}

bool operator==(const OccupancyGrid& a, const OccupancyGrid& b) {
  if (!(a.geometry_ == b.geometry_))
    return false;
  const GridGeometry& g = a.geometry_;
  std::vector<CellState> ra(static_cast<std::size_t>(g.size_x)),
      rb(static_cast<std::size_t>(g.size_x));
  for (std::int32_t z = 0; z < g.size_z; ++z) {
    for (std::int32_t y = 0; y < g.size_y; ++y) {
      a.read_row(0, y, z, g.size_x, ra.data());
      b.read_row(0, y, z, g.size_x, rb.data());
      if (ra != rb)
        return false;
    }
  }
  return true;
}

}  // namespace dsp
