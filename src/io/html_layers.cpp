// BlockLayer: the drawn blocks of one layer of the HTML page (rules in dsp/io/html.hpp).
#include "html_layers.hpp"

#include <algorithm>
#include <cmath>

namespace dsp::io::detail {
namespace {

constexpr std::uint8_t kHasOccupied = 1;
constexpr std::uint8_t kHasFree = 2;

std::int32_t ceil_div(std::int32_t a, std::int32_t b) {
  return (a + b - 1) / b;
}

bool is_free_block(std::uint8_t s) {
  return (s & kHasOccupied) == 0 && (s & kHasFree) != 0;
}

bool is_unknown_block(std::uint8_t s) {
  return (s & (kHasOccupied | kHasFree)) == 0;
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

BlockLayer::BlockLayer(LayerKind kind, const GridGeometry& geometry, std::int32_t block,
                       const CostParams& params)
    : kind_(kind),
      geometry_(geometry),
      block_(std::max(1, block)),
      params_(params),
      nx_(ceil_div(geometry.size_x, block_)),
      ny_(ceil_div(geometry.size_y, block_)),
      nz_(geometry.is_2d() ? 1 : ceil_div(geometry.size_z, block_)) {
  const std::size_t blocks =
      static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * static_cast<std::size_t>(nz_);
  if (kind_ != LayerKind::risk)
    state_.assign(blocks, 0);
  value_.assign(blocks, 0);
}

void BlockLayer::compute(const OccupancyGrid& grid, const std::vector<std::int32_t>* full_d2) {
  const GridGeometry& g = grid.geometry();
  update(grid, Cell{0, 0, 0}, Cell{g.size_x, g.size_y, g.size_z}, nullptr, full_d2);
}

std::vector<BlockChange> BlockLayer::entries() const {
  std::vector<BlockChange> out;
  out.reserve(count_);
  for (std::size_t i = 0; i < value_.size(); ++i) {
    if (value_[i] != 0)
      out.emplace_back(static_cast<std::uint32_t>(i), value_[i]);
  }
  return out;
}

void BlockLayer::set_value(std::size_t b, std::uint8_t v, std::vector<BlockChange>* changes) {
  const std::uint8_t old = value_[b];
  if (old == v)
    return;
  count_ = count_ - (old != 0 ? 1 : 0) + (v != 0 ? 1 : 0);
  value_[b] = v;
  if (changes != nullptr)
    changes->emplace_back(static_cast<std::uint32_t>(b), v);
}

void BlockLayer::update_states(const OccupancyGrid& grid, const Cell& blo, const Cell& bhi) {
  const GridGeometry& g = grid.geometry();
  const std::int32_t b = block_;
  const std::int32_t bz = g.is_2d() ? 1 : b;
  for (std::int32_t k = blo.z; k < bhi.z; ++k) {
    for (std::int32_t j = blo.y; j < bhi.y; ++j) {
      for (std::int32_t i = blo.x; i < bhi.x; ++i)
        state_[index(i, j, k)] = 0;
    }
  }
  const std::int32_t z1 = std::min(g.size_z, bhi.z * bz);
  const std::int32_t y1 = std::min(g.size_y, bhi.y * b);
  const std::int32_t x1 = std::min(g.size_x, bhi.x * b);
  for (std::int32_t z = blo.z * bz; z < z1; ++z) {
    for (std::int32_t y = blo.y * b; y < y1; ++y) {
      const std::size_t block_row = index(0, y / b, z / bz);
      for (std::int32_t x = blo.x * b; x < x1; ++x) {
        const CellState s = grid.at(Cell{x, y, z});
        state_[block_row + static_cast<std::size_t>(x / b)] |=
            s == CellState::occupied ? kHasOccupied
            : s == CellState::free   ? kHasFree
                                     : std::uint8_t{0};
      }
    }
  }
}

void BlockLayer::update(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
                        std::vector<BlockChange>* changes,
                        const std::vector<std::int32_t>* full_d2) {
  if (hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z)
    return;
  if (kind_ == LayerKind::risk) {
    update_risk(grid, lo, hi, changes, full_d2);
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
    return state_[index(i, j, k)];
  };
  static constexpr std::int32_t kFaces[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  for (std::int32_t k = alo.z; k < ahi.z; ++k) {
    for (std::int32_t j = alo.y; j < ahi.y; ++j) {
      for (std::int32_t i = alo.x; i < ahi.x; ++i) {
        const std::uint8_t s = state_[index(i, j, k)];
        bool drawn = false;
        if (kind_ == LayerKind::occupied || kind_ == LayerKind::blocked) {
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
          drawn = is_unknown_block(s);
          if (drawn && three_d) {
            drawn = false;
            for (const auto& f : kFaces) {
              const int n = state_at(i + f[0], j + f[1], k + f[2]);
              if (n >= 0 && is_free_block(static_cast<std::uint8_t>(n))) {
                drawn = true;
                break;
              }
            }
          }
        }
        set_value(index(i, j, k), drawn ? 1 : 0, changes);
      }
    }
  }
}

void BlockLayer::update_risk(const OccupancyGrid& grid, const Cell& lo, const Cell& hi,
                             std::vector<BlockChange>* changes,
                             const std::vector<std::int32_t>* full_d2) {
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
  // The cells of those blocks, and around them every cell that can give them risk.
  const Cell clo{blo.x * b, blo.y * b, blo.z * bz};
  const Cell chi{std::min(g.size_x, bhi.x * b), std::min(g.size_y, bhi.y * b),
                 std::min(g.size_z, bhi.z * bz)};
  const Cell olo{std::max(0, clo.x - r), std::max(0, clo.y - r), std::max(0, clo.z - rz)};
  const Cell ohi{std::min(g.size_x, chi.x + r), std::min(g.size_y, chi.y + r),
                 std::min(g.size_z, chi.z + rz)};
  const bool whole = olo == Cell{0, 0, 0} && ohi == Cell{g.size_x, g.size_y, g.size_z};

  std::vector<std::int32_t> own_d2;
  const std::vector<std::int32_t>* d2 = nullptr;
  GridGeometry cg = g;
  if (whole) {
    if (full_d2 == nullptr || full_d2->size() != grid.size()) {
      own_d2 = obstacle_distance_sq(grid, r);
      d2 = &own_d2;
    } else {
      d2 = full_d2;
    }
  } else {
    // A crop: the outside of the grid gives no risk, and the crop reaches r cells past the cells
    // read wherever the grid does, so their values are those of the whole grid.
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
    own_d2 = obstacle_distance_sq(OccupancyGrid(cg, cells), r);
    d2 = &own_d2;
  }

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
      const std::size_t drow = cg.index(Cell{0, y - olo.y, z - olo.z});
      for (std::int32_t x = clo.x; x < chi.x; ++x) {
        if (grid.at(Cell{x, y, z}) != CellState::free)
          continue;
        const std::uint8_t v =
            risk_byte((*d2)[drow + static_cast<std::size_t>(x - olo.x)], params_);
        std::uint8_t& m = best[local(x / b, y / b, z / bz)];
        m = std::max(m, v);
      }
    }
  }
  for (std::int32_t k = blo.z; k < bhi.z; ++k) {
    for (std::int32_t j = blo.y; j < bhi.y; ++j) {
      for (std::int32_t i = blo.x; i < bhi.x; ++i)
        set_value(index(i, j, k), best[local(i, j, k)], changes);
    }
  }
}

}  // namespace dsp::io::detail
