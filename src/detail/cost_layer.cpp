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
  pad_z_ = geo.is_2d() ? 0 : 1;
  px_ = geo.size_x + 2;
  py_ = geo.size_y + 2;
  pz_ = geo.size_z + 2 * pad_z_;
  place_window(1, 1, pad_z_, geo);
  const std::size_t n = box_size();
  make_moves();
  make_codes();
  code_.assign(n, 0);
  // The cost layer in slabs of layers (rows in 2D), so that the scratch space of the risk
  // passes stays a small fraction of the grid.
  std::vector<std::uint32_t> unused;
  const bool weakened = recompute_costs_in_slabs(
      grid, {Cell{0, 0, 0}, Cell{geo.size_x - 1, geo.size_y - 1, geo.size_z - 1}}, unused,
      /*record=*/false);
  scratch_ = std::vector<std::int32_t>();
  lowered_ = false;  // a new layer: no search has seen the old one
  return weakened;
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
  div_px_ = FastDivisor(static_cast<std::uint32_t>(px_));
  div_py_ = FastDivisor(static_cast<std::uint32_t>(py_));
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

bool CostLayer::recompute_regions(const OccupancyGrid& grid, const std::vector<Region>& regions,
                                  std::vector<std::uint32_t>& changed) {
  if (regions.empty())
    return false;
  const GridGeometry& geo = grid.geometry();
  CellBox bounds = grow_and_clip(regions.front().box, regions.front().margin, geo);
  std::size_t separate_volume = 0;
  for (const Region& r : regions) {
    const CellBox b = grow_and_clip(r.box, r.margin, geo);
    separate_volume += volume(b);
    bounds.lo = Cell{std::min(bounds.lo.x, b.lo.x), std::min(bounds.lo.y, b.lo.y),
                     std::min(bounds.lo.z, b.lo.z)};
    bounds.hi = Cell{std::max(bounds.hi.x, b.hi.x), std::max(bounds.hi.y, b.hi.y),
                     std::max(bounds.hi.z, b.hi.z)};
  }
  bool weakened = false;
  if (volume(bounds) <= 4 * separate_volume) {
    weakened = recompute_costs_in_slabs(grid, bounds, changed);
  } else {
    for (const Region& r : regions) {
      if (recompute_costs_in_slabs(grid, grow_and_clip(r.box, r.margin, geo), changed))
        weakened = true;
    }
  }
  return weakened;
}

bool CostLayer::recompute_costs_in_slabs(const OccupancyGrid& grid, const CellBox& region,
                                         std::vector<std::uint32_t>& changed, bool record) {
  const std::int32_t slab = 16;
  bool weakened = false;
  std::int32_t Cell::*const axis = region.lo.z == region.hi.z ? &Cell::y : &Cell::z;
  for (std::int32_t a0 = region.lo.*axis; a0 <= region.hi.*axis; a0 += slab) {
    CellBox b = region;
    b.lo.*axis = a0;
    b.hi.*axis = std::min(a0 + slab - 1, region.hi.*axis);
    if (recompute_costs(grid, b, changed, record))
      weakened = true;
  }
  return weakened;
}

bool CostLayer::recompute_costs(const OccupancyGrid& grid, const CellBox& region,
                                std::vector<std::uint32_t>& changed, bool record) {
  bool weakened = false;
  for_each_obstacle_distance_sq(
      grid, params_.risk_radius_cells, region, scratch_, [&](const Cell& c, std::int32_t d2) {
        const std::uint32_t v = vertex(c);
        const std::uint16_t nc = code_for(grid.at(c), d2);
        if (nc != code_[v]) {
          // A block or a weight lost: the crossing bound may now overestimate.
          if ((code_[v] == 0 && nc != 0) || (heavy_code_[code_[v]] && !heavy_code_[nc]))
            weakened = true;
          if (code_cost_[nc] < code_cost_[code_[v]])
            lowered_ = true;
          code_[v] = nc;
          if (record)
            changed.push_back(v);
        }
      });
  return weakened;
}

void CostLayer::relayout(const Relayout& to, const CellBox& overlap, const Cell& shift) {
  const std::int32_t opx = px_, opy = py_;
  const auto old_index = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(opx) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(opy) * z);
  };
  std::vector<std::uint16_t> new_code(to.size(), 0);
  // The kept cells, row by row, in the old box's padded coordinates.
  const std::int32_t run = overlap.hi.x - overlap.lo.x + 1;
  for (std::int32_t z = overlap.lo.z; z <= overlap.hi.z; ++z) {
    for (std::int32_t y = overlap.lo.y; y <= overlap.hi.y; ++y) {
      const std::int32_t x0 = overlap.lo.x + shift.x + ox_;
      const std::int32_t y0 = y + shift.y + oy_;
      const std::int32_t z0 = z + shift.z + oz_;
      const std::size_t from = old_index(x0, y0, z0);
      const std::size_t dest = to.index(x0, y0, z0);
      std::copy_n(code_.begin() + static_cast<std::ptrdiff_t>(from), run,
                  new_code.begin() + static_cast<std::ptrdiff_t>(dest));
    }
  }
  code_ = std::move(new_code);
  px_ = to.px;
  py_ = to.py;
  pz_ = to.pz;
  make_moves();
}

}  // namespace dsp::detail
