// LayerPyramid and BlockLayer: the drawn blocks of the HTML page's layers (rules in
// dsp/io/html.hpp), computed from the grid's block storage.
#include "html_layers.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace dsp::io::detail {
namespace {

using Bytes = BlockArray<std::uint8_t>;

std::int32_t ceil_div(std::int32_t a, std::int32_t b) {
  return (a + b - 1) / b;
}

std::uint8_t state_flag(CellState s) {
  return s == CellState::occupied ? kHasOccupied
         : s == CellState::free   ? kHasFree
                                  : std::uint8_t{0};
}

/// A block's cells inside the box: [x0, x1) x [y0, y1) x [z0, z1).
struct BlockRange {
  std::int32_t x0, x1, y0, y1, z0, z1;
};

template <class T>
BlockRange range_of(const BlockArray<T>& a, std::int32_t kx, std::int32_t ky, std::int32_t kz) {
  const std::int32_t wx = 1 << a.bits_x(), wy = 1 << a.bits_y(), wz = 1 << a.bits_z();
  return BlockRange{kx * wx, std::min(a.size_x(), (kx + 1) * wx),
                    ky * wy, std::min(a.size_y(), (ky + 1) * wy),
                    kz * wz, std::min(a.size_z(), (kz + 1) * wz)};
}

/// Calls f(kx, ky, kz, block) for every block of a, in block-index order.
template <class T, class F>
void for_each_block(const BlockArray<T>& a, F&& f) {
  for (std::int32_t kz = 0; kz < a.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < a.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < a.blocks_x(); ++kx)
        f(kx, ky, kz, a.block_index(kx, ky, kz));
    }
  }
}

/// The level above `src`: each entry the OR (or, with take_max, the maximum) of the 2 x 2 x 2
/// entries below it (2 x 2 on a 2D level). A destination block over source blocks of one value
/// becomes uniform without a pass over cells; otherwise the source blocks are folded into it one
/// by one (a uniform one as a box of its value, the others cell by cell).
Bytes next_level(const Bytes& src, bool two_d, bool take_max) {
  const std::int32_t zf = two_d ? 1 : 2;
  Bytes dst;
  dst.reset(ceil_div(src.size_x(), 2), ceil_div(src.size_y(), 2),
            two_d ? 1 : ceil_div(src.size_z(), 2), 0);
  const auto fold = [take_max](std::uint8_t a, std::uint8_t b) {
    return take_max ? std::max(a, b) : static_cast<std::uint8_t>(a | b);
  };
  std::vector<std::uint8_t> acc(dst.block_cells());
  for_each_block(dst, [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, std::size_t) {
    const BlockRange d = range_of(dst, kx, ky, kz);
    // The source cells under this block, and the source blocks holding them.
    const std::int32_t sx1 = std::min(src.size_x(), 2 * d.x1);
    const std::int32_t sy1 = std::min(src.size_y(), 2 * d.y1);
    const std::int32_t sz1 = std::min(src.size_z(), zf * d.z1);
    const std::int32_t bx0 = (2 * d.x0) >> src.bits_x(), bx1 = (sx1 - 1) >> src.bits_x();
    const std::int32_t by0 = (2 * d.y0) >> src.bits_y(), by1 = (sy1 - 1) >> src.bits_y();
    const std::int32_t bz0 = (zf * d.z0) >> src.bits_z(), bz1 = (sz1 - 1) >> src.bits_z();
    bool uniform = true;
    const std::uint8_t first = src.block_data(src.block_index(bx0, by0, bz0))[0];
    for (std::int32_t z = bz0; z <= bz1 && uniform; ++z) {
      for (std::int32_t y = by0; y <= by1 && uniform; ++y) {
        for (std::int32_t x = bx0; x <= bx1 && uniform; ++x) {
          const std::size_t sb = src.block_index(x, y, z);
          uniform = src.uniform(sb) && src.block_data(sb)[0] == first;
        }
      }
    }
    if (uniform) {
      if (first != 0)
        dst.fill_blocks(kx, ky, kz, kx, ky, kz, first);
      return;
    }
    std::fill(acc.begin(), acc.end(), std::uint8_t{0});
    for (std::int32_t bz = bz0; bz <= bz1; ++bz) {
      for (std::int32_t by = by0; by <= by1; ++by) {
        for (std::int32_t bx = bx0; bx <= bx1; ++bx) {
          const std::size_t sb = src.block_index(bx, by, bz);
          const BlockRange s = range_of(src, bx, by, bz);
          // Clip to the cells under this destination block.
          const std::int32_t x0 = std::max(s.x0, 2 * d.x0), x1 = std::min(s.x1, sx1);
          const std::int32_t y0 = std::max(s.y0, 2 * d.y0), y1 = std::min(s.y1, sy1);
          const std::int32_t z0 = std::max(s.z0, zf * d.z0), z1 = std::min(s.z1, sz1);
          const std::uint8_t* data = src.block_data(sb);
          if (src.uniform(sb)) {
            const std::uint8_t v = data[0];
            if (v == 0)
              continue;
            for (std::int32_t z = z0 / zf; z <= (z1 - 1) / zf; ++z) {
              for (std::int32_t y = y0 / 2; y <= (y1 - 1) / 2; ++y) {
                for (std::int32_t x = x0 / 2; x <= (x1 - 1) / 2; ++x) {
                  std::uint8_t& a = acc[dst.offset_of(x, y, z)];
                  a = fold(a, v);
                }
              }
            }
            continue;
          }
          for (std::int32_t z = z0; z < z1; ++z) {
            for (std::int32_t y = y0; y < y1; ++y) {
              for (std::int32_t x = x0; x < x1; ++x) {
                const std::uint8_t v = data[src.offset_of(x, y, z)];
                std::uint8_t& a = acc[dst.offset_of(x / 2, y / 2, z / zf)];
                a = fold(a, v);
              }
            }
          }
        }
      }
    }
    for (std::int32_t z = d.z0; z < d.z1; ++z) {
      for (std::int32_t y = d.y0; y < d.y1; ++y) {
        for (std::int32_t x = d.x0; x < d.x1; ++x) {
          const std::uint8_t v = acc[dst.offset_of(x, y, z)];
          if (v != 0)
            dst.set(x, y, z, v);
        }
      }
    }
  });
  return dst;
}

constexpr std::array<std::array<std::int32_t, 3>, 6> kFaces = {
    {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};

/// Calls emit(x, y, z, value) for every entry of the level `a` that a layer of `kind` draws,
/// block by block (not in index order). The rules of html.hpp, on blocks of flags (occupied,
/// unknown) or of risk bytes (risk). A uniform block is decided from its value and, in 3D, its
/// face neighbours' blocks: only cells on its faces can differ from their neighbours, and only
/// when a neighbour block can hold a cell that makes them drawn.
template <class Emit>
void for_each_drawn(LayerKind kind, const Bytes& a, bool three_d, Emit&& emit) {
  const std::int32_t sx = a.size_x(), sy = a.size_y(), sz = a.size_z();
  // The value at (x, y, z), or -1 outside the level's box.
  const auto get = [&](std::int32_t x, std::int32_t y, std::int32_t z) -> int {
    if (x < 0 || y < 0 || z < 0 || x >= sx || y >= sy || z >= sz)
      return -1;
    return a.get(x, y, z);
  };
  const auto drawn_at = [&](std::int32_t x, std::int32_t y, std::int32_t z,
                            std::uint8_t s) -> std::uint8_t {
    switch (kind) {
      case LayerKind::risk:
        return s;
      case LayerKind::occupied:
        if ((s & kHasOccupied) == 0)
          return 0;
        if (!three_d)
          return 1;
        for (const auto& f : kFaces) {
          const int n = get(x + f[0], y + f[1], z + f[2]);
          if (n < 0 || (n & kHasOccupied) == 0)
            return 1;
        }
        return 0;
      case LayerKind::unknown:
        if ((s & (kHasOccupied | kHasFree)) != 0)
          return 0;
        if (!three_d)
          return 1;
        for (const auto& f : kFaces) {
          if (get(x + f[0], y + f[1], z + f[2]) == kHasFree)  // free: has free, no occupied
            return 1;
        }
        return 0;
    }
    return 0;
  };
  for_each_block(a, [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, std::size_t b) {
    const BlockRange r = range_of(a, kx, ky, kz);
    const std::uint8_t* data = a.block_data(b);
    if (!a.uniform(b)) {
      for (std::int32_t z = r.z0; z < r.z1; ++z) {
        for (std::int32_t y = r.y0; y < r.y1; ++y) {
          for (std::int32_t x = r.x0; x < r.x1; ++x) {
            const std::uint8_t v = drawn_at(x, y, z, data[a.offset_of(x, y, z)]);
            if (v != 0)
              emit(x, y, z, v);
          }
        }
      }
      return;
    }
    const std::uint8_t s = data[0];
    const bool candidate = kind == LayerKind::risk       ? s != 0
                           : kind == LayerKind::occupied ? (s & kHasOccupied) != 0
                                                         : (s & (kHasOccupied | kHasFree)) == 0;
    if (!candidate)
      return;
    if (kind == LayerKind::risk || !three_d) {
      for (std::int32_t z = r.z0; z < r.z1; ++z) {
        for (std::int32_t y = r.y0; y < r.y1; ++y) {
          for (std::int32_t x = r.x0; x < r.x1; ++x)
            emit(x, y, z, kind == LayerKind::risk ? s : std::uint8_t{1});
        }
      }
      return;
    }
    // 3D surface rules: the block's interior cells have neighbours of the same value (never
    // drawn). Its faces can be drawn only across from a block that may hold a cell of the right
    // kind: for an occupied block, one without an occupied cell everywhere, or the box's edge;
    // for an unknown block, one that may hold a free block.
    bool any_face = false;
    for (const auto& f : kFaces) {
      const std::int32_t nx = kx + f[0], ny = ky + f[1], nz = kz + f[2];
      const bool outside = nx < 0 || ny < 0 || nz < 0 || nx >= a.blocks_x() || ny >= a.blocks_y() ||
                           nz >= a.blocks_z();
      if (outside) {
        any_face = any_face || kind == LayerKind::occupied;
        continue;
      }
      const std::size_t nb = a.block_index(nx, ny, nz);
      const std::uint8_t nv = a.block_data(nb)[0];
      const bool settled = a.uniform(nb) && (kind == LayerKind::occupied ? (nv & kHasOccupied) != 0
                                                                         : nv != kHasFree);
      any_face = any_face || !settled;
    }
    if (!any_face)
      return;
    for (std::int32_t z = r.z0; z < r.z1; ++z) {
      for (std::int32_t y = r.y0; y < r.y1; ++y) {
        const bool whole_row = z == r.z0 || z == r.z1 - 1 || y == r.y0 || y == r.y1 - 1;
        const std::int32_t step = whole_row ? 1 : std::max(1, r.x1 - 1 - r.x0);
        for (std::int32_t x = r.x0; x < r.x1; x += step) {
          const std::uint8_t v = drawn_at(x, y, z, s);
          if (v != 0)
            emit(x, y, z, v);
        }
      }
    }
  });
}

/// The shape of the level for block size b of a grid.
void level_dims(const GridGeometry& g, std::int32_t b, std::int32_t& nx, std::int32_t& ny,
                std::int32_t& nz) {
  nx = ceil_div(g.size_x, b);
  ny = ceil_div(g.size_y, b);
  nz = g.is_2d() ? 1 : ceil_div(g.size_z, b);
}

}  // namespace

std::uint8_t risk_byte(std::int32_t d2, const CostParams& params) {
  if (d2 == kNoObstacle || params.risk_radius_cells <= 0)
    return 0;
  const double risk = risk_cost(d2, params);
  if (!(risk > 0.0))
    return 0;
  const double t = std::min(1.0, risk / (params.unknown_cost / 2.0));
  return static_cast<std::uint8_t>(std::clamp(std::ceil(255.0 * t), 1.0, 255.0));
}

// ---- LayerPyramid -----------------------------------------------------------------------------

LayerPyramid::LayerPyramid(const OccupancyGrid& grid, const CostParams& params, bool risk)
    : grid_(&grid), params_(params), risk_on_(risk && params.risk_radius_cells > 0) {}

const Bytes& LayerPyramid::flags(int level) {
  if (flags_.empty()) {
    const GridGeometry& g = grid_->geometry();
    const BlockArray<CellState>& cells = grid_->blocks();
    Bytes f;
    f.reset(g.size_x, g.size_y, g.size_z, 0);
    f.reserve(cells.own_blocks());
    for_each_block(cells, [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, std::size_t b) {
      const CellState* data = cells.block_data(b);
      if (cells.uniform(b)) {
        if (const std::uint8_t v = state_flag(data[0]); v != 0)
          f.fill_blocks(kx, ky, kz, kx, ky, kz, v);
        return;
      }
      const BlockRange r = range_of(cells, kx, ky, kz);
      for (std::int32_t z = r.z0; z < r.z1; ++z) {
        for (std::int32_t y = r.y0; y < r.y1; ++y) {
          for (std::int32_t x = r.x0; x < r.x1; ++x) {
            if (const std::uint8_t v = state_flag(data[cells.offset_of(x, y, z)]); v != 0)
              f.set(x, y, z, v);
          }
        }
      }
    });
    flags_.push_back(std::move(f));
  }
  while (static_cast<int>(flags_.size()) <= level)
    flags_.push_back(next_level(flags_.back(), grid_->geometry().is_2d(), false));
  return flags_[static_cast<std::size_t>(level)];
}

void LayerPyramid::build_risk_level0() {
  const GridGeometry& g = grid_->geometry();
  const bool three_d = !g.is_2d();
  Bytes risk;
  risk.reset(g.size_x, g.size_y, g.size_z, 0);
  if (!risk_on_) {
    risk_.push_back(std::move(risk));
    return;
  }
  const Bytes& f = flags(0);
  const std::int32_t r = params_.risk_radius_cells;
  // Per block of the grid: the OR of its cells' flags.
  const std::int32_t nbx = f.blocks_x(), nby = f.blocks_y(), nbz = f.blocks_z();
  std::vector<std::uint8_t> block_flags(f.block_count(), 0);
  for_each_block(f, [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, std::size_t b) {
    const std::uint8_t* data = f.block_data(b);
    if (f.uniform(b)) {
      block_flags[b] = data[0];
      return;
    }
    const BlockRange br = range_of(f, kx, ky, kz);
    std::uint8_t acc = 0;
    for (std::int32_t z = br.z0; z < br.z1; ++z) {
      for (std::int32_t y = br.y0; y < br.y1; ++y) {
        for (std::int32_t x = br.x0; x < br.x1; ++x)
          acc |= data[f.offset_of(x, y, z)];
      }
    }
    block_flags[b] = acc;
  });
  // Blocks within r cells of a block holding an occupied cell: a separable dilation of the
  // blocks by ceil(r / side) along each axis.
  std::vector<std::uint8_t> near(f.block_count(), 0);
  for (std::size_t b = 0; b < near.size(); ++b)
    near[b] = (block_flags[b] & kHasOccupied) != 0 ? 1 : 0;
  const std::array<std::int32_t, 3> counts = {nbx, nby, nbz};
  const std::array<std::int32_t, 3> reach = {ceil_div(r, 1 << f.bits_x()),
                                             ceil_div(r, 1 << f.bits_y()),
                                             three_d ? ceil_div(r, 1 << f.bits_z()) : 0};
  std::vector<std::uint8_t> line;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const std::int32_t n = counts[axis];
    if (reach[axis] == 0 || n == 1)
      continue;
    const std::size_t stride = axis == 0 ? 1
                               : axis == 1
                                   ? static_cast<std::size_t>(nbx)
                                   : static_cast<std::size_t>(nbx) * static_cast<std::size_t>(nby);
    const std::size_t lines = near.size() / static_cast<std::size_t>(n);
    line.resize(static_cast<std::size_t>(n));
    for (std::size_t l = 0; l < lines; ++l) {
      // The first block of line l: the other two axes' coordinates from l.
      std::size_t base;
      if (axis == 0)
        base = l * static_cast<std::size_t>(nbx);
      else if (axis == 1)
        base = (l % static_cast<std::size_t>(nbx)) + (l / static_cast<std::size_t>(nbx)) *
                                                         static_cast<std::size_t>(nbx) *
                                                         static_cast<std::size_t>(nby);
      else
        base = l;
      std::int32_t last = -(reach[axis] + 1);
      for (std::int32_t i = 0; i < n; ++i)
        line[static_cast<std::size_t>(i)] = near[base + static_cast<std::size_t>(i) * stride];
      // Forward and backward sweeps: the distance to the nearest marked block along the line.
      std::vector<std::uint8_t> out(static_cast<std::size_t>(n), 0);
      for (std::int32_t i = 0; i < n; ++i) {
        if (line[static_cast<std::size_t>(i)] != 0)
          last = i;
        if (i - last <= reach[axis])
          out[static_cast<std::size_t>(i)] = 1;
      }
      last = n + reach[axis] + 1;
      for (std::int32_t i = n - 1; i >= 0; --i) {
        if (line[static_cast<std::size_t>(i)] != 0)
          last = i;
        if (last - i <= reach[axis])
          out[static_cast<std::size_t>(i)] = 1;
      }
      for (std::int32_t i = 0; i < n; ++i)
        near[base + static_cast<std::size_t>(i) * stride] = out[static_cast<std::size_t>(i)];
    }
  }
  // The risk of the free cells of those blocks, a run of consecutive blocks along x at a time:
  // their cells and r around them cropped into a small grid, its windowed distance, the bytes.
  const std::int32_t rz = three_d ? r : 0;
  std::vector<CellState> crop;
  for (std::int32_t kz = 0; kz < nbz; ++kz) {
    for (std::int32_t ky = 0; ky < nby; ++ky) {
      for (std::int32_t kx = 0; kx < nbx;) {
        const auto wanted = [&](std::int32_t x) {
          const std::size_t b = f.block_index(x, ky, kz);
          return near[b] != 0 && (block_flags[b] & kHasFree) != 0;
        };
        if (!wanted(kx)) {
          ++kx;
          continue;
        }
        std::int32_t kx1 = kx;
        while (kx1 + 1 < nbx && wanted(kx1 + 1))
          ++kx1;
        const BlockRange first = range_of(f, kx, ky, kz);
        const BlockRange lastb = range_of(f, kx1, ky, kz);
        const Cell lo{first.x0, first.y0, first.z0};
        const Cell hi{lastb.x1, first.y1, first.z1};  // exclusive
        const Cell olo{std::max(0, lo.x - r), std::max(0, lo.y - r), std::max(0, lo.z - rz)};
        const Cell ohi{std::min(g.size_x, hi.x + r), std::min(g.size_y, hi.y + r),
                       std::min(g.size_z, hi.z + rz)};
        GridGeometry cg = g;
        cg.size_x = ohi.x - olo.x;
        cg.size_y = ohi.y - olo.y;
        cg.size_z = ohi.z - olo.z;
        crop.resize(cg.cell_count());
        for (std::int32_t z = olo.z; z < ohi.z; ++z) {
          for (std::int32_t y = olo.y; y < ohi.y; ++y)
            grid_->read_row(olo.x, y, z, cg.size_x,
                            crop.data() + cg.index(Cell{0, y - olo.y, z - olo.z}));
        }
        const std::vector<std::int32_t> d2 = obstacle_distance_sq(OccupancyGrid(cg, crop), r);
        for (std::int32_t z = lo.z; z < hi.z; ++z) {
          for (std::int32_t y = lo.y; y < hi.y; ++y) {
            const std::size_t row = cg.index(Cell{0, y - olo.y, z - olo.z});
            for (std::int32_t x = lo.x; x < hi.x; ++x) {
              const std::size_t i = row + static_cast<std::size_t>(x - olo.x);
              if (crop[i] != CellState::free)
                continue;
              if (const std::uint8_t v = risk_byte(d2[i], params_); v != 0)
                risk.set(x, y, z, v);
            }
          }
        }
        kx = kx1 + 1;
      }
    }
  }
  risk_.push_back(std::move(risk));
}

const Bytes& LayerPyramid::risk(int level) {
  if (risk_.empty())
    build_risk_level0();
  while (static_cast<int>(risk_.size()) <= level)
    risk_.push_back(next_level(risk_.back(), grid_->geometry().is_2d(), true));
  return risk_[static_cast<std::size_t>(level)];
}

std::size_t drawn_count(LayerKind kind, LayerPyramid& pyramid, int level) {
  const bool three_d = !pyramid.geometry().is_2d();
  const Bytes& a = kind == LayerKind::risk ? pyramid.risk(level) : pyramid.flags(level);
  std::size_t n = 0;
  for_each_drawn(kind, a, three_d,
                 [&](std::int32_t, std::int32_t, std::int32_t, std::uint8_t) { ++n; });
  return n;
}

// ---- BlockLayer -------------------------------------------------------------------------------

BlockLayer::BlockLayer(LayerKind kind, LayerPyramid& pyramid, int level, const CostParams& params)
    : kind_(kind),
      geometry_(pyramid.geometry()),
      block_(std::int32_t{1} << level),
      params_(params) {
  level_dims(geometry_, block_, nx_, ny_, nz_);
  value_.reset(nx_, ny_, nz_, 0);
  const bool three_d = !geometry_.is_2d();
  if (kind_ == LayerKind::risk) {
    state_.reset(1, 1, 1, 0);
    for_each_drawn(kind_, pyramid.risk(level), three_d,
                   [&](std::int32_t x, std::int32_t y, std::int32_t z, std::uint8_t v) {
                     value_.set(x, y, z, v);
                     ++count_;
                   });
    return;
  }
  state_ = pyramid.flags(level);
  for_each_drawn(kind_, state_, three_d,
                 [&](std::int32_t x, std::int32_t y, std::int32_t z, std::uint8_t v) {
                   value_.set(x, y, z, v);
                   ++count_;
                 });
}

std::vector<BlockChange> BlockLayer::entries() const {
  std::vector<BlockChange> out;
  out.reserve(count_);
  for_each_block(value_, [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, std::size_t b) {
    const std::uint8_t* data = value_.block_data(b);
    if (value_.uniform(b) && data[0] == 0)
      return;
    const BlockRange r = range_of(value_, kx, ky, kz);
    for (std::int32_t z = r.z0; z < r.z1; ++z) {
      for (std::int32_t y = r.y0; y < r.y1; ++y) {
        for (std::int32_t x = r.x0; x < r.x1; ++x) {
          if (const std::uint8_t v = data[value_.offset_of(x, y, z)]; v != 0)
            out.emplace_back(index(x, y, z), v);
        }
      }
    }
  });
  std::sort(out.begin(), out.end());
  return out;
}

void BlockLayer::set_value(std::int32_t i, std::int32_t j, std::int32_t k, std::uint8_t v,
                           std::vector<BlockChange>* changes) {
  const std::uint8_t old = value_.get(i, j, k);
  if (old == v)
    return;
  count_ = count_ - (old != 0 ? 1 : 0) + (v != 0 ? 1 : 0);
  value_.set(i, j, k, v);
  if (changes != nullptr)
    changes->emplace_back(index(i, j, k), v);
}

void BlockLayer::update_states(const OccupancyGrid& grid, const Cell& blo, const Cell& bhi) {
  const GridGeometry& g = grid.geometry();
  const std::int32_t b = block_;
  const std::int32_t bz = g.is_2d() ? 1 : b;
  std::vector<CellState> row;
  for (std::int32_t k = blo.z; k < bhi.z; ++k) {
    for (std::int32_t j = blo.y; j < bhi.y; ++j) {
      const std::int32_t x0 = blo.x * b, x1 = std::min(g.size_x, bhi.x * b);
      std::vector<std::uint8_t> acc(static_cast<std::size_t>(bhi.x - blo.x), 0);
      row.resize(static_cast<std::size_t>(x1 - x0));
      for (std::int32_t z = k * bz; z < std::min(g.size_z, (k + 1) * bz); ++z) {
        for (std::int32_t y = j * b; y < std::min(g.size_y, (j + 1) * b); ++y) {
          grid.read_row(x0, y, z, x1 - x0, row.data());
          for (std::int32_t x = x0; x < x1; ++x)
            acc[static_cast<std::size_t>(x / b - blo.x)] |=
                state_flag(row[static_cast<std::size_t>(x - x0)]);
        }
      }
      for (std::int32_t i = blo.x; i < bhi.x; ++i)
        state_.set(i, j, k, acc[static_cast<std::size_t>(i - blo.x)]);
    }
  }
}

void BlockLayer::update(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
                        std::vector<BlockChange>* changes) {
  if (hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z)
    return;
  if (kind_ == LayerKind::risk) {
    update_risk(grid, lo, hi, changes);
    return;
  }
  const GridGeometry& g = grid.geometry();
  const bool three_d = !g.is_2d();
  const std::int32_t b = block_;
  const std::int32_t bz = three_d ? b : 1;
  const Cell blo{lo.x / b, lo.y / b, lo.z / bz};
  const Cell bhi{(hi.x - 1) / b + 1, (hi.y - 1) / b + 1, (hi.z - 1) / bz + 1};
  update_states(grid, blo, bhi);
  // A block's value depends on its own state and (3D) its face neighbours' states.
  const std::int32_t d = three_d ? 1 : 0;
  const Cell alo{std::max(0, blo.x - d), std::max(0, blo.y - d), std::max(0, blo.z - d)};
  const Cell ahi{std::min(nx_, bhi.x + d), std::min(ny_, bhi.y + d), std::min(nz_, bhi.z + d)};
  const auto state_at = [&](std::int32_t i, std::int32_t j, std::int32_t k) -> int {
    if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_)
      return -1;  // outside the grid
    return state_.get(i, j, k);
  };
  for (std::int32_t k = alo.z; k < ahi.z; ++k) {
    for (std::int32_t j = alo.y; j < ahi.y; ++j) {
      for (std::int32_t i = alo.x; i < ahi.x; ++i) {
        const std::uint8_t s = state_.get(i, j, k);
        bool drawn = false;
        if (kind_ == LayerKind::occupied) {
          drawn = (s & kHasOccupied) != 0;
          if (drawn && three_d) {
            drawn = false;
            for (const auto& f : kFaces) {
              const int n = state_at(i + f[0], j + f[1], k + f[2]);
              if (n < 0 || (n & kHasOccupied) == 0) {
                drawn = true;
                break;
              }
            }
          }
        } else {
          drawn = (s & (kHasOccupied | kHasFree)) == 0;
          if (drawn && three_d) {
            drawn = false;
            for (const auto& f : kFaces) {
              if (state_at(i + f[0], j + f[1], k + f[2]) == kHasFree) {
                drawn = true;
                break;
              }
            }
          }
        }
        set_value(i, j, k, drawn ? 1 : 0, changes);
      }
    }
  }
}

void BlockLayer::update_risk(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
                             std::vector<BlockChange>* changes) {
  const std::int32_t r = params_.risk_radius_cells;
  if (r <= 0)
    return;
  const GridGeometry& g = grid.geometry();
  const bool three_d = !g.is_2d();
  const std::int32_t b = block_;
  const std::int32_t bz = three_d ? b : 1;
  const std::int32_t rz = three_d ? r : 0;
  // Cells whose risk may have changed, and the blocks holding them.
  const Cell flo{std::max(0, lo.x - r), std::max(0, lo.y - r), std::max(0, lo.z - rz)};
  const Cell fhi{std::min(g.size_x, hi.x + r), std::min(g.size_y, hi.y + r),
                 std::min(g.size_z, hi.z + rz)};
  const Cell blo{flo.x / b, flo.y / b, flo.z / bz};
  const Cell bhi{(fhi.x - 1) / b + 1, (fhi.y - 1) / b + 1, (fhi.z - 1) / bz + 1};
  // The cells of those blocks, and around them every cell that can give them risk: a crop whose
  // values are those of the whole grid (the outside of the grid gives no risk, and the crop
  // reaches r cells past the cells read wherever the grid does).
  const Cell clo{blo.x * b, blo.y * b, blo.z * bz};
  const Cell chi{std::min(g.size_x, bhi.x * b), std::min(g.size_y, bhi.y * b),
                 std::min(g.size_z, bhi.z * bz)};
  const Cell olo{std::max(0, clo.x - r), std::max(0, clo.y - r), std::max(0, clo.z - rz)};
  const Cell ohi{std::min(g.size_x, chi.x + r), std::min(g.size_y, chi.y + r),
                 std::min(g.size_z, chi.z + rz)};
  GridGeometry cg = g;
  cg.size_x = ohi.x - olo.x;
  cg.size_y = ohi.y - olo.y;
  cg.size_z = ohi.z - olo.z;
  std::vector<CellState> cells(cg.cell_count());
  for (std::int32_t z = olo.z; z < ohi.z; ++z) {
    for (std::int32_t y = olo.y; y < ohi.y; ++y) {
      const std::size_t to = cg.index(Cell{0, y - olo.y, z - olo.z});
      grid.read_row(olo.x, y, z, cg.size_x, cells.data() + to);
    }
  }
  const std::vector<std::int32_t> d2 = obstacle_distance_sq(OccupancyGrid(cg, cells), r);

  std::vector<std::uint8_t> best(static_cast<std::size_t>(bhi.x - blo.x) *
                                     static_cast<std::size_t>(bhi.y - blo.y) *
                                     static_cast<std::size_t>(bhi.z - blo.z),
                                 0);
  const auto local = [&](std::int32_t i, std::int32_t j, std::int32_t k) {
    return static_cast<std::size_t>(i - blo.x) +
           static_cast<std::size_t>(bhi.x - blo.x) *
               (static_cast<std::size_t>(j - blo.y) +
                static_cast<std::size_t>(bhi.y - blo.y) * static_cast<std::size_t>(k - blo.z));
  };
  for (std::int32_t z = clo.z; z < chi.z; ++z) {
    for (std::int32_t y = clo.y; y < chi.y; ++y) {
      const std::size_t crow = cg.index(Cell{0, y - olo.y, z - olo.z});
      for (std::int32_t x = clo.x; x < chi.x; ++x) {
        const std::size_t i = crow + static_cast<std::size_t>(x - olo.x);
        if (cells[i] != CellState::free)
          continue;
        const std::uint8_t v = risk_byte(d2[i], params_);
        std::uint8_t& m = best[local(x / b, y / b, z / bz)];
        m = std::max(m, v);
      }
    }
  }
  for (std::int32_t k = blo.z; k < bhi.z; ++k) {
    for (std::int32_t j = blo.y; j < bhi.y; ++j) {
      for (std::int32_t i = blo.x; i < bhi.x; ++i)
        set_value(i, j, k, best[local(i, j, k)], changes);
    }
  }
}

}  // namespace dsp::io::detail
