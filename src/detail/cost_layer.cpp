// The cost layer's construction, its recomputation over regions of changed cells and the code
// array's part of a relayout (see cost_layer.hpp for what it owns and its invariant).
#include "detail/cost_layer.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace dsp::detail {

bool CostLayer::build(const OccupancyGrid& grid, const CostParams& params) {
  params_ = params;
  const GridGeometry& geo = grid.geometry();
  clearance_ = clearance_of(params.robot_radius_m, geo);
  pad_z_ = geo.is_2d() ? 0 : 1;
  px_ = geo.size_x + 2;
  py_ = geo.size_y + 2;
  pz_ = geo.size_z + 2 * pad_z_;
  place_window(1, 1, pad_z_, geo);
  make_moves();
  make_codes();
  // Every cell starts as unknown space out of reach of any risk; only the blocks that hold a
  // known cell, or lie within the risk radius of one, are computed (an unknown cell far from
  // every occupied cell costs C_u, whatever the rest of the map holds).
  const std::uint16_t rock = code_for(CellState::unknown, kNoObstacle);
  blocks_.reset(px_, py_, pz_, rock);
  const std::vector<std::uint8_t> active = active_blocks(grid);
  std::size_t count = 0;
  for (const std::uint8_t a : active)
    count += a;
  blocks_.reserve(count);
  std::vector<Vertex> unused;
  bool weakened = false;
  const std::int32_t nbx = blocks_.blocks_x(), nby = blocks_.blocks_y(), nbz = blocks_.blocks_z();
  const std::int32_t wx = 1 << blocks_.bits_x(), wy = 1 << blocks_.bits_y(),
                     wz = 1 << blocks_.bits_z();
  // Boxes of active blocks, so that the risk passes' margins (r cells on every side of a box)
  // cost little: slabs of two layers of blocks (16 cells; the layers' masks or-ed), and in each
  // slab bands of consecutive rows of blocks whose common extent along x is at least 2/3 active
  // (a map known everywhere is one box per slab); a row too sparse for a band gives a box per
  // run of active blocks. A box may include inactive blocks: they compute to unknown rock, the
  // value they hold, and are not written.
  const std::int32_t slab = nbz == 1 ? 1 : 2;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(nbx));
  const auto compute = [&](std::int32_t bx0, std::int32_t bx1, std::int32_t by0, std::int32_t by1,
                           std::int32_t bz0, std::int32_t bz1) {
    CellBox box{Cell{bx0 * wx - ox_, by0 * wy - oy_, bz0 * wz - oz_},
                Cell{(bx1 + 1) * wx - 1 - ox_, (by1 + 1) * wy - 1 - oy_, (bz1 + 1) * wz - 1 - oz_}};
    box = grow_and_clip(box, 0, geo);
    if (box.lo.x <= box.hi.x && box.lo.y <= box.hi.y && box.lo.z <= box.hi.z &&
        recompute_costs_in_slabs(grid, box, unused, /*record=*/false))
      weakened = true;
  };
  for (std::int32_t bz0 = 0; bz0 < nbz; bz0 += slab) {
    const std::int32_t bz1 = std::min(nbz - 1, bz0 + slab - 1);
    std::int32_t band_lo = 0, band_hi = -1, band_y0 = 0, band_rows = 0;
    std::size_t band_active = 0;
    const auto flush = [&](std::int32_t next_row) {
      if (band_rows > 0)
        compute(band_lo, band_hi, band_y0, band_y0 + band_rows - 1, bz0, bz1);
      band_rows = 0;
      band_active = 0;
      band_y0 = next_row;
    };
    for (std::int32_t by = 0; by < nby; ++by) {
      std::fill(mask.begin(), mask.end(), 0);
      std::int32_t lo = nbx, hi = -1;
      std::size_t row_active = 0;
      for (std::int32_t bz = bz0; bz <= bz1; ++bz) {
        const std::size_t row = static_cast<std::size_t>(nbx) *
                                (static_cast<std::size_t>(by) + static_cast<std::size_t>(nby) * bz);
        for (std::int32_t bx = 0; bx < nbx; ++bx)
          mask[static_cast<std::size_t>(bx)] |= active[row + static_cast<std::size_t>(bx)];
      }
      for (std::int32_t bx = 0; bx < nbx; ++bx) {
        if (mask[static_cast<std::size_t>(bx)] != 0) {
          lo = std::min(lo, bx);
          hi = bx;
          ++row_active;
        }
      }
      if (row_active == 0) {
        flush(by + 1);
        continue;
      }
      const auto dense_enough = [](std::size_t area, std::size_t active_blocks) {
        return 2 * area <= 3 * active_blocks;
      };
      const std::int32_t ulo = band_rows > 0 ? std::min(band_lo, lo) : lo;
      const std::int32_t uhi = band_rows > 0 ? std::max(band_hi, hi) : hi;
      if (band_rows > 0 && dense_enough(static_cast<std::size_t>(band_rows + 1) *
                                            static_cast<std::size_t>(uhi - ulo + 1),
                                        band_active + row_active)) {
        band_lo = ulo;
        band_hi = uhi;
        ++band_rows;
        band_active += row_active;
        continue;
      }
      flush(by);
      if (dense_enough(static_cast<std::size_t>(hi - lo + 1), row_active)) {
        band_lo = lo;
        band_hi = hi;
        band_rows = 1;
        band_active = row_active;
        continue;
      }
      // A sparse row: a box per run.
      for (std::int32_t bx = lo; bx <= hi;) {
        if (mask[static_cast<std::size_t>(bx)] == 0) {
          ++bx;
          continue;
        }
        std::int32_t end = bx;
        while (end <= hi && mask[static_cast<std::size_t>(end)] != 0)
          ++end;
        compute(bx, end - 1, by, by, bz0, bz1);
        bx = end;
      }
      band_y0 = by + 1;
    }
    flush(nby);
  }
  scratch_ = std::vector<std::int32_t>();
  body_ = BodyScratch{};
  lowered_ = false;  // a new layer: no search has seen the old one
  return weakened;
}

std::size_t CostLayer::block_bytes_estimate(const OccupancyGrid& grid, const CostParams& params) {
  CostLayer probe;  // the box and its blocks' table only
  probe.params_ = params;
  const GridGeometry& geo = grid.geometry();
  probe.clearance_ = clearance_of(params.robot_radius_m, geo);
  probe.pad_z_ = geo.is_2d() ? 0 : 1;
  probe.px_ = geo.size_x + 2;
  probe.py_ = geo.size_y + 2;
  probe.pz_ = geo.size_z + 2 * probe.pad_z_;
  probe.place_window(1, 1, probe.pad_z_, geo);
  probe.blocks_.reset(probe.px_, probe.py_, probe.pz_, 0);
  std::size_t count = 0;
  for (const std::uint8_t a : probe.active_blocks(grid))
    count += a;
  // The active blocks, a few shared ones, and the code tables (by d2 and by code).
  const auto r = static_cast<std::size_t>(params.risk_radius_cells);
  const std::size_t entries = 3 * r * r + 2;
  return (count + 4) * probe.blocks_.block_cells() * sizeof(std::uint16_t) +
         2 * entries * sizeof(std::uint16_t) + (2 * entries + 1) * (sizeof(double) + 1);
}

std::vector<std::uint8_t> CostLayer::active_blocks(const OccupancyGrid& grid) const {
  const GridGeometry& geo = grid.geometry();
  const std::int32_t nbx = blocks_.blocks_x(), nby = blocks_.blocks_y(), nbz = blocks_.blocks_z();
  std::vector<std::uint8_t> mark(blocks_.block_count(), 0);
  const auto at = [&](std::int32_t bx, std::int32_t by, std::int32_t bz) -> std::uint8_t& {
    return mark[static_cast<std::size_t>(bx) +
                static_cast<std::size_t>(nbx) *
                    (static_cast<std::size_t>(by) + static_cast<std::size_t>(nby) * bz)];
  };
  // Blocks holding a known cell: the grid's blocks that are not uniform unknown space, each
  // marking the layer's blocks it overlaps (the layer's are offset by the padding).
  const int sx = blocks_.bits_x(), sy = blocks_.bits_y(), sz = blocks_.bits_z();
  const BlockArray<CellState>& cells = grid.blocks();
  const std::int32_t gx = 1 << cells.bits_x(), gy = 1 << cells.bits_y(), gz = 1 << cells.bits_z();
  for (std::int32_t kz = 0; kz < cells.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < cells.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < cells.blocks_x(); ++kx) {
        const std::size_t b = cells.block_index(kx, ky, kz);
        if (cells.uniform(b) && cells.block_data(b)[0] == CellState::unknown)
          continue;
        const std::int32_t x0 = kx * gx + ox_, x1 = std::min(geo.size_x, (kx + 1) * gx) - 1 + ox_;
        const std::int32_t y0 = ky * gy + oy_, y1 = std::min(geo.size_y, (ky + 1) * gy) - 1 + oy_;
        const std::int32_t z0 = kz * gz + oz_, z1 = std::min(geo.size_z, (kz + 1) * gz) - 1 + oz_;
        for (std::int32_t bz = z0 >> sz; bz <= z1 >> sz; ++bz) {
          for (std::int32_t by = y0 >> sy; by <= y1 >> sy; ++by) {
            for (std::int32_t bx = x0 >> sx; bx <= x1 >> sx; ++bx)
              at(bx, by, bz) = 1;
          }
        }
      }
    }
  }
  // Grown by the reach (the risk radius and the robot's), in whole blocks: a separable maximum
  // along each axis.
  const std::int32_t r = reach();
  const std::int32_t reach[3] = {(r + (1 << sx) - 1) >> sx, (r + (1 << sy) - 1) >> sy,
                                 sz == 0 ? 0 : (r + (1 << sz) - 1) >> sz};
  const std::int32_t n[3] = {nbx, nby, nbz};
  std::vector<std::uint8_t> line;
  for (int axis = 0; axis < 3; ++axis) {
    if (reach[axis] == 0 || n[axis] == 1)
      continue;
    const std::int32_t len = n[axis];
    line.resize(static_cast<std::size_t>(len));
    const std::int32_t o1 = axis == 0 ? 1 : 0, o2 = axis == 2 ? 1 : 2;  // the other two axes
    for (std::int32_t a = 0; a < n[o1]; ++a) {
      for (std::int32_t b = 0; b < n[o2]; ++b) {
        std::int32_t c[3];
        c[o1] = a;
        c[o2] = b;
        for (std::int32_t t = 0; t < len; ++t) {
          c[axis] = t;
          line[static_cast<std::size_t>(t)] = at(c[0], c[1], c[2]);
        }
        // Distance to the last marked block seen, both ways.
        std::int32_t last = -reach[axis] - 1;
        for (std::int32_t t = 0; t < len; ++t) {
          if (line[static_cast<std::size_t>(t)])
            last = t;
          c[axis] = t;
          if (t - last <= reach[axis])
            at(c[0], c[1], c[2]) = 1;
        }
        last = len + reach[axis];
        for (std::int32_t t = len - 1; t >= 0; --t) {
          if (line[static_cast<std::size_t>(t)])
            last = t;
          c[axis] = t;
          if (last - t <= reach[axis])
            at(c[0], c[1], c[2]) = 1;
        }
      }
    }
  }
  return mark;
}

void CostLayer::make_codes() {
  const std::int32_t r = params_.risk_radius_cells;
  const std::size_t entries = static_cast<std::size_t>(3 * r * r) + 2;  // d2 in [0, 3 r^2], none
  static_assert(1 + 2 * (3 * CostParams::kMaxRiskRadius * CostParams::kMaxRiskRadius + 2) <=
                std::numeric_limits<std::uint16_t>::max());
  code_cost_.assign(1, kInf);
  std::map<double, std::uint16_t> by_cost;
  const auto code_of = [&](CellState s, std::int32_t d2) -> std::uint16_t {
    const double c = dsp::cell_cost(s, d2, params_);
    if (c == kInf)
      return 0;
    const auto [it, added] = by_cost.emplace(c, static_cast<std::uint16_t>(code_cost_.size()));
    if (added)
      code_cost_.push_back(c);
    return it->second;
  };
  free_code_.resize(entries);
  unknown_code_.resize(entries);
  for (std::size_t i = 0; i < entries; ++i) {
    const std::int32_t d2 = i + 1 == entries ? kNoObstacle : static_cast<std::int32_t>(i);
    free_code_[i] = code_of(CellState::free, d2);
    unknown_code_[i] = code_of(CellState::unknown, d2);
  }
  heavy_code_.assign(code_cost_.size(), 0);
  for (std::size_t c = 1; c < code_cost_.size(); ++c)
    heavy_code_[c] = code_cost_[c] >= params_.unknown_cost ? 1 : 0;
}

void CostLayer::make_moves() {
  auto off = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return static_cast<std::ptrdiff_t>(x) +
           static_cast<std::ptrdiff_t>(px_) *
               (static_cast<std::ptrdiff_t>(y) + static_cast<std::ptrdiff_t>(py_) * z);
  };
  auto hood_index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return (x + 1) + 3 * (y + 1) + 9 * (z + pad_z_);
  };
  // The box has at least one cell of padding on each side, so px, py >= 3.
  div_px_ = FastDivisor(static_cast<std::uint64_t>(px_));
  div_py_ = FastDivisor(static_cast<std::uint64_t>(py_));
  hood_offsets_.fill(0);
  for (std::int32_t dz = -pad_z_; dz <= pad_z_; ++dz) {
    for (std::int32_t dy = -1; dy <= 1; ++dy) {
      for (std::int32_t dx = -1; dx <= 1; ++dx)
        hood_offsets_[static_cast<std::size_t>(hood_index(dx, dy, dz))] = off(dx, dy, dz);
    }
  }
  hood_centre_ = hood_index(0, 0, 0);
  moves_.clear();
  for (std::int32_t dz = -pad_z_; dz <= pad_z_; ++dz) {
    for (std::int32_t dy = -1; dy <= 1; ++dy) {
      for (std::int32_t dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0 && dz == 0)
          continue;
        Move m;
        m.dx = dx;
        m.dy = dy;
        m.dz = dz;
        m.offset = off(dx, dy, dz);
        m.step = std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
        m.hood = hood_index(dx, dy, dz);
        // The box spanned by the move: every cell u + (ax, ay, az), a_i in {0, d_i}, but u.
        for (std::int32_t az : {0, dz}) {
          for (std::int32_t ay : {0, dy}) {
            for (std::int32_t ax : {0, dx})
              m.mask |= 1u << hood_index(ax, ay, az);
          }
        }
        m.mask &= ~(1u << hood_centre_);
        moves_.push_back(m);
      }
    }
  }
}

namespace {

bool empty(const CellBox& b) {
  return b.lo.x > b.hi.x || b.lo.y > b.hi.y || b.lo.z > b.hi.z;
}

}  // namespace

bool CostLayer::recompute_regions(const OccupancyGrid& grid, const std::vector<Region>& regions,
                                  std::vector<Vertex>& changed) {
  std::vector<CellBox> boxes;
  boxes.reserve(regions.size());
  for (const Region& r : regions) {
    const CellBox b = grow_and_clip(r.box, r.margin, grid.geometry());
    if (!empty(b))
      boxes.push_back(b);
  }
  return recompute_boxes(grid, std::move(boxes), changed);
}

bool CostLayer::recompute_boxes(const OccupancyGrid& grid, std::vector<CellBox> boxes,
                                std::vector<Vertex>& changed) {
  if (boxes.empty())
    return false;
  CellBox bounds = boxes.front();
  std::size_t separate_volume = 0;
  for (const CellBox& b : boxes) {
    separate_volume += volume(b);
    bounds.lo = Cell{std::min(bounds.lo.x, b.lo.x), std::min(bounds.lo.y, b.lo.y),
                     std::min(bounds.lo.z, b.lo.z)};
    bounds.hi = Cell{std::max(bounds.hi.x, b.hi.x), std::max(bounds.hi.y, b.hi.y),
                     std::max(bounds.hi.z, b.hi.z)};
  }
  // Dense enough (the boxes fill half their bounds, or there is one): the bounding box at once.
  // Recomputing a cell twice, or one that did not change, only finds its code already right, so any
  // cover of the boxes is exact.
  if (boxes.size() == 1 || volume(bounds) <= 2 * separate_volume)
    return recompute_costs_in_slabs(grid, bounds, changed, /*record=*/true, /*fine=*/true);
  // Else the bounds are cut in two across their longest side, a box across the cut in two
  // pieces, and each half handled the same way: clusters of changes (a newly mapped stretch of
  // tunnel: thousands of cells, each with its risk radius) are recomputed once each, as a few
  // boxes, instead of cell by cell with their overlaps, while changes far apart stay apart.
  std::int32_t Cell::*axis = &Cell::x;
  std::int32_t longest = bounds.hi.x - bounds.lo.x;
  for (std::int32_t Cell::*a : {&Cell::y, &Cell::z}) {
    if (bounds.hi.*a - bounds.lo.*a > longest) {
      longest = bounds.hi.*a - bounds.lo.*a;
      axis = a;
    }
  }
  // longest > 0: a single-cell bounds has volume 1 <= 2 * separate_volume.
  const std::int32_t cut = bounds.lo.*axis + longest / 2;  // the low half ends at cut
  std::vector<CellBox> low, high;
  for (const CellBox& b : boxes) {
    if (b.hi.*axis <= cut) {
      low.push_back(b);
    } else if (b.lo.*axis > cut) {
      high.push_back(b);
    } else {
      CellBox l = b, h = b;
      l.hi.*axis = cut;
      h.lo.*axis = cut + 1;
      low.push_back(l);
      high.push_back(h);
    }
  }
  boxes.clear();
  boxes.shrink_to_fit();
  const bool a = recompute_boxes(grid, std::move(low), changed);
  const bool b = recompute_boxes(grid, std::move(high), changed);
  return a || b;
}

bool CostLayer::inert(const OccupancyGrid& grid, const CellBox& region) const {
  const GridGeometry& geo = grid.geometry();
  const CellBox reach = grow_and_clip(region, this->reach(), geo);
  const CellBox own = grow_and_clip(region, 0, geo);
  if (empty(own))
    return true;
  const BlockArray<CellState>& cells = grid.blocks();
  const int gx = cells.bits_x(), gy = cells.bits_y(), gz = cells.bits_z();
  for (std::int32_t kz = reach.lo.z >> gz; kz <= reach.hi.z >> gz; ++kz) {
    for (std::int32_t ky = reach.lo.y >> gy; ky <= reach.hi.y >> gy; ++ky) {
      for (std::int32_t kx = reach.lo.x >> gx; kx <= reach.hi.x >> gx; ++kx) {
        const std::size_t b = cells.block_index(kx, ky, kz);
        if (!cells.uniform(b) || cells.block_data(b)[0] != CellState::unknown)
          return false;
      }
    }
  }
  return !any_layer_block(own, [&](std::size_t b) { return !rock_block(b); });
}

bool CostLayer::rock_block(std::size_t b) const {
  return blocks_.uniform(b) &&
         blocks_.block_data(b)[0] == code_for(CellState::unknown, kNoObstacle);
}

bool CostLayer::holds_rock_block(const CellBox& region) const {
  return any_layer_block(region, [&](std::size_t b) { return rock_block(b); });
}

bool CostLayer::recompute_costs_in_slabs(const OccupancyGrid& grid, const CellBox& region,
                                         std::vector<Vertex>& changed, bool record, bool fine) {
  // Unknown rock out of reach of any known cell costs what it holds: nothing to compute (its
  // check looks at blocks, and a region of mixed parts is split below and checked by parts).
  if (volume(region) > 4 * blocks_.block_cells() && inert(grid, region))
    return false;
  // Pieces of at most 2^20 cells (the risk passes hold two 32-bit values per cell of a piece
  // grown by the radius: 8 MB or so), cut across the longest side. With `fine`, a piece that is
  // not inert as a whole but holds blocks of unknown rock is cut further, down to 64 layer
  // blocks, so that the inert parts of a region that reaches a few known cells (a box grown
  // above a mine's upper level, a cluster of changes at a frontier) are skipped too.
  // With a robot radius the blocked zone's passes hold five bytes more per cell (two 16-bit
  // values and a flag, blocked_flags): half the cells, so that the peak stays near the one
  // without.
  constexpr std::size_t kPiece = std::size_t{1} << 20;
  const std::size_t piece = clearance_.d2 > 0 ? kPiece / 2 : kPiece;
  const std::size_t v = volume(region);
  if (v <= piece && (!fine || v <= 64 * blocks_.block_cells() || !holds_rock_block(region)))
    return recompute_costs(grid, region, changed, record);
  std::int32_t Cell::*axis = &Cell::x;
  std::int32_t longest = region.hi.x - region.lo.x;
  for (std::int32_t Cell::*a : {&Cell::y, &Cell::z}) {
    if (region.hi.*a - region.lo.*a > longest) {
      longest = region.hi.*a - region.lo.*a;
      axis = a;
    }
  }
  CellBox low = region, high = region;
  low.hi.*axis = region.lo.*axis + longest / 2;
  high.lo.*axis = low.hi.*axis + 1;
  const bool a = recompute_costs_in_slabs(grid, low, changed, record, fine);
  const bool b = recompute_costs_in_slabs(grid, high, changed, record, fine);
  return a || b;
}

bool CostLayer::recompute_costs(const OccupancyGrid& grid, const CellBox& region,
                                std::vector<Vertex>& changed, bool record) {
  bool weakened = false;
  // The sink sees the region row by row, x ascending: the states and the old codes of a row are
  // read at once when its first cell comes.
  const CellBox out = grow_and_clip(region, 0, grid.geometry());
  const std::int32_t run = out.hi.x - out.lo.x + 1;
  if (run <= 0)
    return false;
  std::vector<CellState> states(static_cast<std::size_t>(run));
  std::vector<std::uint16_t> old(static_cast<std::size_t>(run));
  std::int32_t row_y = -1, row_z = -1;
  for_each_cost_distance_sq(
      grid, clearance_, params_.risk_radius_cells, region, scratch_, body_,
      [&](const Cell& c, std::int32_t d2) {
        if (c.y != row_y || c.z != row_z) {
          row_y = c.y;
          row_z = c.z;
          grid.read_row(out.lo.x, c.y, c.z, run, states.data());
          blocks_.read_row(out.lo.x + ox_, c.y + oy_, c.z + oz_, run, old.data());
        }
        const auto i = static_cast<std::size_t>(c.x - out.lo.x);
        // d2 == 0: the cell is blocked (occupied, or within the robot's radius of an occupied
        // cell; without a robot radius only occupied cells have d2 == 0).
        const std::uint16_t nc = d2 == 0 ? std::uint16_t{0} : code_for(states[i], d2);
        const std::uint16_t oc = old[i];
        if (nc != oc) {
          // A block or a weight lost: the crossing bound may now overestimate.
          if ((oc == 0 && nc != 0) || (heavy_code_[oc] && !heavy_code_[nc]))
            weakened = true;
          if (code_cost_[nc] < code_cost_[oc])
            lowered_ = true;
          blocks_.set(c.x + ox_, c.y + oy_, c.z + oz_, nc);
          if (record)
            changed.push_back(vertex(c));
        }
      });
  return weakened;
}

void CostLayer::relayout(const Relayout& to, const CellBox& overlap, const Cell& shift) {
  CodeBlocks moved;
  const std::uint16_t rock = code_for(CellState::unknown, kNoObstacle);
  moved.reset(to.px, to.py, to.pz, rock);
  // The kept cells, in the old box's padded coordinates, block by block: a uniform block of
  // unknown rock needs no copy (the new box starts as that).
  const CellBox kept = padded_box(overlap, shift);
  const int sx = blocks_.bits_x(), sy = blocks_.bits_y(), sz = blocks_.bits_z();
  for (std::int32_t bz = kept.lo.z >> sz; bz <= kept.hi.z >> sz; ++bz) {
    for (std::int32_t by = kept.lo.y >> sy; by <= kept.hi.y >> sy; ++by) {
      for (std::int32_t bx = kept.lo.x >> sx; bx <= kept.hi.x >> sx; ++bx) {
        const std::size_t b = blocks_.block_of(bx << sx, by << sy, bz << sz);
        if (blocks_.uniform(b) && blocks_.block_data(b)[0] == rock)
          continue;
        const std::int32_t z0 = std::max(kept.lo.z, bz << sz),
                           z1 = std::min(kept.hi.z, ((bz + 1) << sz) - 1);
        const std::int32_t y0 = std::max(kept.lo.y, by << sy),
                           y1 = std::min(kept.hi.y, ((by + 1) << sy) - 1);
        const std::int32_t x0 = std::max(kept.lo.x, bx << sx),
                           x1 = std::min(kept.hi.x, ((bx + 1) << sx) - 1);
        for (std::int32_t z = z0; z <= z1; ++z) {
          for (std::int32_t y = y0; y <= y1; ++y) {
            for (std::int32_t x = x0; x <= x1; ++x)
              moved.set(x + to.t.x, y + to.t.y, z + to.t.z, blocks_.get(x, y, z));
          }
        }
      }
    }
  }
  blocks_ = std::move(moved);
  px_ = to.px;
  py_ = to.py;
  pz_ = to.pz;
  make_moves();
}

double CostLayer::nearest_light_cell(const Cell& lo, const Cell& hi,
                                     const std::vector<Vertex>& skip, std::uint64_t* room) const {
  // Per axis, the gap between [a0, a1] and [lo, hi]: 0 when they overlap.
  const auto gap = [](std::int32_t a0, std::int32_t a1, std::int32_t b0, std::int32_t b1) {
    return std::max({0, b0 - a1, a0 - b1});
  };
  const std::int32_t wx = 1 << blocks_.bits_x(), wy = 1 << blocks_.bits_y(),
                     wz = 1 << blocks_.bits_z();
  // The blocks that may hold a light cell, nearest first (a block's gap bounds its cells').
  struct Candidate {
    double bound;
    std::int32_t kx, ky, kz;
  };
  std::vector<Candidate> candidates;
  for (std::int32_t kz = 0; kz < blocks_.blocks_z(); ++kz) {
    for (std::int32_t ky = 0; ky < blocks_.blocks_y(); ++ky) {
      for (std::int32_t kx = 0; kx < blocks_.blocks_x(); ++kx) {
        const std::size_t b = blocks_.block_index(kx, ky, kz);
        if (blocks_.uniform(b) && !light_code(blocks_.block_data(b)[0]))
          continue;
        const double bound = octile_distance(gap(kx * wx, kx * wx + wx - 1, lo.x, hi.x),
                                             gap(ky * wy, ky * wy + wy - 1, lo.y, hi.y),
                                             gap(kz * wz, kz * wz + wz - 1, lo.z, hi.z));
        candidates.push_back(Candidate{bound, kx, ky, kz});
      }
    }
  }
  if (room != nullptr)
    *room = candidates.size() * blocks_.block_cells();
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.bound < b.bound; });
  double best = kInf;
  for (const Candidate& c : candidates) {
    if (c.bound >= best)
      break;
    for (std::int32_t z = c.kz * wz; z < std::min(pz_, c.kz * wz + wz); ++z) {
      for (std::int32_t y = c.ky * wy; y < std::min(py_, c.ky * wy + wy); ++y) {
        for (std::int32_t x = c.kx * wx; x < std::min(px_, c.kx * wx + wx); ++x) {
          // Outside the window a cell reads as code 0 (code_at), whatever the block holds.
          if (!light_code(code_at(x, y, z)))
            continue;
          const double d =
              octile_distance(gap(x, x, lo.x, hi.x), gap(y, y, lo.y, hi.y), gap(z, z, lo.z, hi.z));
          if (d >= best)
            continue;
          const auto v = static_cast<Vertex>(x + static_cast<std::int64_t>(px_) *
                                                     (y + static_cast<std::int64_t>(py_) * z));
          if (std::binary_search(skip.begin(), skip.end(), v))
            continue;
          best = d;
        }
      }
    }
  }
  return best;
}

}  // namespace dsp::detail
