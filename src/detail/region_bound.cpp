// The region graph's construction and the region bound's Dijkstra (region_bound.hpp says what
// they are and why the bound is admissible and consistent).
//
// Construction works on runs: a tile's row (fixed y and z, 32 cells along x) is cut into maximal
// runs of cells of one class, each a 32-bit mask. Two runs of adjacent rows (|dy|, |dz| <= 1)
// touch when one overlaps the other widened by a cell on each side; runs of one row touch when
// they are next to each other. A union-find over a tile's runs gives its regions; touching runs
// of two regions give their door sides (the cells of each that touch the other).
#include "detail/region_bound.hpp"

#include <algorithm>
#include <bit>
#include <queue>
#include <unordered_map>
#include <utility>

#include "dsp/cost_model.hpp"

namespace dsp::detail {
namespace {

struct Run {
  std::uint32_t mask = 0;
  std::uint32_t region = 0;  // during labelling: the union-find parent (a run index in the tile)
  double cmin = 0.0;
  std::uint8_t cls = 0;
};

/// A tile's runs, row by row: row r (ly + 32 lz) holds runs[row[r], row[r + 1]).
struct TileRuns {
  std::int32_t tx = 0, ty = 0, tz = 0;
  std::vector<Run> runs;
  std::vector<std::uint32_t> row;
};

std::uint32_t widened(std::uint32_t m) {
  return m | (m << 1) | (m >> 1);
}

std::uint32_t find(std::vector<Run>& runs, std::uint32_t i) {
  while (runs[i].region != i) {
    runs[i].region = runs[runs[i].region].region;
    i = runs[i].region;
  }
  return i;
}

double box_gap(const RegionGraph::Box& a, const RegionGraph::Box& b) {
  std::int32_t d[3];
  for (int k = 0; k < 3; ++k)
    d[k] = std::max({0, b.lo[k] - a.hi[k], a.lo[k] - b.hi[k]});
  return octile_distance(d[0], d[1], d[2]);
}

double point_gap(const RegionGraph::Box& a, std::int32_t x, std::int32_t y, std::int32_t z) {
  return octile_distance(std::max({0, a.lo[0] - x, x - a.hi[0]}),
                         std::max({0, a.lo[1] - y, y - a.hi[1]}),
                         std::max({0, a.lo[2] - z, z - a.hi[2]}));
}

}  // namespace

/// Builds a RegionGraph (a friend: it fills the graph's private tables).
class RegionGraphBuilder {
 public:
  RegionGraphBuilder(RegionGraph& g, const CostLayer& layer) : g_(g), layer_(layer) {}

  void build() {
    const CodeBlocks& blocks = layer_.code_blocks();
    const bool is_2d = layer_.pad_z() == 0;
    g_.tile_bits_z_ = is_2d ? 0 : RegionGraph::kTileBits;
    g_.block_bits_ = blocks.bits_x();
    g_.block_bits_z_ = blocks.bits_z();
    g_.ntx_ = (layer_.px() + RegionGraph::kTile - 1) >> RegionGraph::kTileBits;
    g_.nty_ = (layer_.py() + RegionGraph::kTile - 1) >> RegionGraph::kTileBits;
    g_.ntz_ = is_2d ? 1 : (layer_.pz() + RegionGraph::kTile - 1) >> RegionGraph::kTileBits;
    rows_z_ = is_2d ? 1 : RegionGraph::kTile;
    const std::vector<double>& costs = layer_.code_costs();
    const double unknown = layer_.params().unknown_cost;
    g_.code_class_.assign(costs.size(), RegionGraph::kBlocked);
    for (std::size_t c = 1; c < costs.size(); ++c) {
      if (costs[c] < RegionGraph::kInf)
        g_.code_class_[c] = costs[c] < unknown ? RegionGraph::kLight : RegionGraph::kHeavy;
    }
    g_.tile_.assign(static_cast<std::size_t>(g_.ntx_) * static_cast<std::size_t>(g_.nty_) *
                        static_cast<std::size_t>(g_.ntz_),
                    RegionGraph::kNone);
    g_.regions_.assign(1, RegionGraph::Region{unknown, 0, 0, RegionGraph::kHeavy});
    mark_light_tiles();
    runs_.resize(g_.tiles_.size());
    for (std::size_t i = 0; i < g_.tiles_.size(); ++i)
      label_tile(i);
    for (std::size_t i = 0; i < g_.tiles_.size(); ++i)
      doors_of_tile(i);
    finish_sides();
    g_.built_ = true;
    ++g_.version_;
  }

 private:
  /// The code of padded cell (x, y, z), 0 outside the window.
  [[nodiscard]] std::uint16_t code(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return layer_.code_at(x, y, z);
  }

  /// tiles_: the tiles that hold a light cell, found block by block (a uniform block is one read).
  void mark_light_tiles() {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t bx = 1 << blocks.bits_x(), by = 1 << blocks.bits_y(),
                       bz = 1 << blocks.bits_z();
    const std::int32_t x0 = layer_.ox(), y0 = layer_.oy(), z0 = layer_.oz();
    const std::int32_t x1 = x0 + layer_.size_x() - 1, y1 = y0 + layer_.size_y() - 1,
                       z1 = z0 + layer_.size_z() - 1;
    for (std::int32_t kz = z0 / bz; kz <= z1 / bz; ++kz) {
      for (std::int32_t ky = y0 / by; ky <= y1 / by; ++ky) {
        for (std::int32_t kx = x0 / bx; kx <= x1 / bx; ++kx) {
          const std::size_t b = blocks.block_index(kx, ky, kz);
          const std::int32_t cx0 = std::max(x0, kx * bx), cx1 = std::min(x1, kx * bx + bx - 1);
          const std::int32_t cy0 = std::max(y0, ky * by), cy1 = std::min(y1, ky * by + by - 1);
          const std::int32_t cz0 = std::max(z0, kz * bz), cz1 = std::min(z1, kz * bz + bz - 1);
          bool light = false;
          if (blocks.uniform(b)) {
            light = g_.code_class_[blocks.block_data(b)[0]] == RegionGraph::kLight;
          } else {
            const std::uint16_t* d = blocks.block_data(b);
            for (std::int32_t z = cz0; z <= cz1 && !light; ++z) {
              for (std::int32_t y = cy0; y <= cy1 && !light; ++y) {
                for (std::int32_t x = cx0; x <= cx1; ++x) {
                  if (g_.code_class_[d[blocks.offset_of(x, y, z)]] == RegionGraph::kLight) {
                    light = true;
                    break;
                  }
                }
              }
            }
          }
          if (!light)
            continue;
          // Every tile the block overlaps (a block is never larger than a tile in 3D; a 2D block
          // may span several tiles along x and y).
          for (std::int32_t tz = cz0 >> g_.tile_bits_z_; tz <= cz1 >> g_.tile_bits_z_; ++tz) {
            for (std::int32_t ty = cy0 >> RegionGraph::kTileBits;
                 ty <= cy1 >> RegionGraph::kTileBits; ++ty) {
              for (std::int32_t tx = cx0 >> RegionGraph::kTileBits;
                   tx <= cx1 >> RegionGraph::kTileBits; ++tx) {
                std::uint32_t& t = g_.tile_[g_.tile_index(tx, ty, tz)];
                if (t == RegionGraph::kNone) {
                  t = static_cast<std::uint32_t>(g_.tiles_.size());
                  RegionGraph::TileInfo info;
                  info.tx = tx;
                  info.ty = ty;
                  info.tz = tz;
                  g_.tiles_.push_back(info);
                }
              }
            }
          }
        }
      }
    }
  }

  /// The runs of tile i, its regions (union-find over touching runs of one class) and the
  /// lookup of a cell's region.
  void label_tile(std::size_t i) {
    RegionGraph::TileInfo& info = g_.tiles_[i];
    TileRuns& tr = runs_[i];
    tr.tx = info.tx;
    tr.ty = info.ty;
    tr.tz = info.tz;
    const std::int32_t x0 = info.tx << RegionGraph::kTileBits;
    const std::int32_t y0 = info.ty << RegionGraph::kTileBits;
    const std::int32_t z0 = info.tz << g_.tile_bits_z_;
    const std::vector<double>& costs = layer_.code_costs();
    const std::int32_t nrows = RegionGraph::kTile * rows_z_;
    tr.row.assign(static_cast<std::size_t>(nrows) + 1, 0);
    for (std::int32_t lz = 0; lz < rows_z_; ++lz) {
      for (std::int32_t ly = 0; ly < RegionGraph::kTile; ++ly) {
        const std::int32_t r = ly + RegionGraph::kTile * lz;
        tr.row[static_cast<std::size_t>(r)] = static_cast<std::uint32_t>(tr.runs.size());
        Run cur;
        for (std::int32_t lx = 0; lx < RegionGraph::kTile; ++lx) {
          const std::uint16_t c = code(x0 + lx, y0 + ly, z0 + lz);
          const std::uint8_t cls = g_.code_class_[c];
          if (cur.mask != 0 && cls != cur.cls) {
            tr.runs.push_back(cur);
            cur = Run{};
          }
          if (cls == RegionGraph::kBlocked)
            continue;
          if (cur.mask == 0) {
            cur.cls = cls;
            cur.cmin = costs[c];
          }
          cur.mask |= 1u << lx;
          cur.cmin = std::min(cur.cmin, costs[c]);
        }
        if (cur.mask != 0)
          tr.runs.push_back(cur);
      }
    }
    tr.row[static_cast<std::size_t>(nrows)] = static_cast<std::uint32_t>(tr.runs.size());
    std::vector<Run>& runs = tr.runs;
    for (std::uint32_t k = 0; k < runs.size(); ++k)
      runs[k].region = k;
    // Union of touching runs of one class in the rows after each row (the other half of the
    // neighbourhood sees this row as one of its rows after).
    for_each_row_pair_in_tile(
        tr, [&](std::uint32_t a, std::int32_t, std::uint32_t b, std::int32_t) {
          if (runs[a].cls == runs[b].cls && (widened(runs[a].mask) & runs[b].mask) != 0) {
            const std::uint32_t ra = find(runs, a), rb = find(runs, b);
            if (ra != rb)
              runs[std::max(ra, rb)].region = std::min(ra, rb);
          }
        });
    // Roots become regions.
    const auto first = static_cast<std::uint32_t>(g_.regions_.size());
    std::uint32_t count[2] = {0, 0};
    std::vector<std::uint32_t> root_region(runs.size(), RegionGraph::kNone);
    for (std::uint32_t k = 0; k < runs.size(); ++k) {
      const std::uint32_t root = find(runs, k);
      if (root_region[root] == RegionGraph::kNone) {
        root_region[root] = static_cast<std::uint32_t>(g_.regions_.size());
        RegionGraph::Region reg;
        reg.cls = runs[root].cls;
        g_.regions_.push_back(reg);
        ++count[runs[root].cls - 1];
      }
    }
    std::vector<std::uint32_t> region_of_run(runs.size());
    for (std::uint32_t k = 0; k < runs.size(); ++k) {
      const std::uint32_t reg = root_region[find(runs, k)];
      g_.regions_[reg].cmin = std::min(g_.regions_[reg].cmin, runs[k].cmin);
      region_of_run[k] = reg;
    }
    for (std::uint32_t k = 0; k < runs.size(); ++k)
      runs[k].region = region_of_run[k];  // from here on: the run's region
    for (int c = 0; c < 2; ++c) {
      if (count[c] != 1)
        continue;
      for (std::uint32_t reg = first; reg < g_.regions_.size(); ++reg) {
        if (g_.regions_[reg].cls == c + 1)
          info.single[c] = reg;
      }
    }
    if (count[0] > 1 || count[1] > 1)
      block_lookup(info, tr);
  }

  /// Calls f(a, ra, b, rb) for the runs a, b (in rows ra, rb) of touching rows of one tile: b in
  /// a row after a's (dy = 1 and dz in {-1, 0, 1}, or dy = 0 and dz = 1) or next to it in the
  /// same row; each pair once.
  template <class F>
  void for_each_row_pair_in_tile(const TileRuns& tr, F&& f) const {
    const std::int32_t t = RegionGraph::kTile;
    for (std::int32_t lz = 0; lz < rows_z_; ++lz) {
      for (std::int32_t ly = 0; ly < t; ++ly) {
        const std::int32_t r = ly + t * lz;
        const std::uint32_t a0 = tr.row[static_cast<std::size_t>(r)],
                            a1 = tr.row[static_cast<std::size_t>(r) + 1];
        for (std::uint32_t a = a0; a + 1 < a1; ++a)
          f(a, r, a + 1, r);  // next to each other in the row (runs of a row are in x order)
        const std::int32_t next[4][2] = {{1, -1}, {1, 0}, {1, 1}, {0, 1}};
        for (const auto& d : next) {
          const std::int32_t ny = ly + d[0], nz = lz + d[1];
          if (ny < 0 || ny >= t || nz < 0 || nz >= rows_z_)
            continue;
          const std::int32_t q = ny + t * nz;
          const std::uint32_t b0 = tr.row[static_cast<std::size_t>(q)],
                              b1 = tr.row[static_cast<std::size_t>(q) + 1];
          for (std::uint32_t a = a0; a < a1; ++a) {
            for (std::uint32_t b = b0; b < b1; ++b)
              f(a, r, b, q);
          }
        }
      }
    }
  }

  /// The region of each (block, class) of a tile with several regions of a class, and a label
  /// per cell for the blocks where one class has cells of several regions.
  void block_lookup(RegionGraph::TileInfo& info, const TileRuns& tr) {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t bxs = 1 << blocks.bits_x(), bzs = 1 << blocks.bits_z();
    const std::int32_t side = std::max<std::int32_t>(1, RegionGraph::kTile / bxs);
    const std::int32_t side_z = rows_z_ == 1 ? 1 : std::max<std::int32_t>(1, rows_z_ / bzs);
    const std::int32_t ext = std::min(bxs, RegionGraph::kTile);
    const std::int32_t ext_z = std::min(bzs, rows_z_);
    info.blocks = static_cast<std::uint32_t>(g_.block_region_.size());
    const std::size_t nblocks = static_cast<std::size_t>(side) * side * side_z;
    g_.block_region_.resize(g_.block_region_.size() + 2 * nblocks, RegionGraph::kNone);
    const std::size_t cells_per_block = static_cast<std::size_t>(ext) * ext * ext_z;
    for (std::int32_t bz = 0; bz < side_z; ++bz) {
      for (std::int32_t by = 0; by < side; ++by) {
        for (std::int32_t bx = 0; bx < side; ++bx) {
          const std::size_t bi = static_cast<std::size_t>(bx + side * (by + side * bz));
          for (int c = 0; c < 2; ++c) {
            std::uint32_t seen = RegionGraph::kNone;
            bool mixed = false;
            for_runs_in_block(tr, bx * ext, by * ext, bz * ext_z, ext, ext_z,
                              [&](const Run& run, std::uint32_t) {
                                if (run.cls != c + 1)
                                  return;
                                if (seen == RegionGraph::kNone)
                                  seen = run.region;
                                else if (seen != run.region)
                                  mixed = true;
                              });
            std::uint32_t& entry = g_.block_region_[info.blocks + 2 * bi + c];
            if (!mixed) {
              entry = seen;
              continue;
            }
            entry = RegionGraph::kMixedBit | static_cast<std::uint32_t>(g_.labels_.size());
            const std::size_t base = g_.labels_.size();
            g_.labels_.resize(base + cells_per_block, RegionGraph::kNone);
            // Cell by cell: the run of each cell.
            for (std::int32_t lz = 0; lz < ext_z; ++lz) {
              for (std::int32_t ly = 0; ly < ext; ++ly) {
                const std::int32_t r = (by * ext + ly) + RegionGraph::kTile * (bz * ext_z + lz);
                for (std::uint32_t k = tr.row[static_cast<std::size_t>(r)];
                     k < tr.row[static_cast<std::size_t>(r) + 1]; ++k) {
                  const Run& run = tr.runs[k];
                  if (run.cls != c + 1)
                    continue;
                  for (std::int32_t lx = 0; lx < ext; ++lx) {
                    if ((run.mask >> (bx * ext + lx)) & 1u)
                      g_.labels_[base + static_cast<std::size_t>(lx + ext * (ly + ext * lz))] =
                          run.region;
                  }
                }
              }
            }
          }
        }
      }
    }
  }

  /// Calls f(run, bits in the block) for every run overlapping the block of the tile at local
  /// coordinates (x0, y0, z0), `ext` cells along x and y and `ext_z` along z.
  template <class F>
  void for_runs_in_block(const TileRuns& tr, std::int32_t x0, std::int32_t y0, std::int32_t z0,
                         std::int32_t ext, std::int32_t ext_z, F&& f) const {
    const std::uint32_t window = (ext >= 32 ? 0xFFFFFFFFu : ((1u << ext) - 1u))
                                 << static_cast<std::uint32_t>(x0);
    for (std::int32_t lz = z0; lz < z0 + ext_z; ++lz) {
      for (std::int32_t ly = y0; ly < y0 + ext; ++ly) {
        const std::int32_t r = ly + RegionGraph::kTile * lz;
        for (std::uint32_t k = tr.row[static_cast<std::size_t>(r)];
             k < tr.row[static_cast<std::size_t>(r) + 1]; ++k) {
          const std::uint32_t bits = tr.runs[k].mask & window;
          if (bits != 0)
            f(tr.runs[k], bits);
        }
      }
    }
  }

  /// The door sides of tile i: between its own regions, with the light tiles after it (each
  /// pair of tiles once) and with the rock in every direction.
  void doors_of_tile(std::size_t i) {
    const TileRuns& tr = runs_[i];
    const std::int32_t x0 = tr.tx << RegionGraph::kTileBits;
    const std::int32_t y0 = tr.ty << RegionGraph::kTileBits;
    const std::int32_t z0 = tr.tz << g_.tile_bits_z_;
    const std::int32_t t = RegionGraph::kTile;
    for_each_row_pair_in_tile(
        tr, [&](std::uint32_t a, std::int32_t qa, std::uint32_t b, std::int32_t qb) {
          const Run& ra = tr.runs[a];
          const Run& rb = tr.runs[b];
          if (ra.region == rb.region)
            return;
          const std::uint32_t ta = ra.mask & widened(rb.mask), tb = rb.mask & widened(ra.mask);
          if (ta == 0)
            return;
          add_side(ra.region, rb.region, ta, x0, y0 + qa % t, z0 + qa / t);
          add_side(rb.region, ra.region, tb, x0, y0 + qb % t, z0 + qb / t);
        });
    const int dzs = rows_z_ == 1 ? 0 : 1;
    for (int dz = -dzs; dz <= dzs; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0)
            continue;
          const std::int32_t nx = tr.tx + dx, ny = tr.ty + dy, nz = tr.tz + dz;
          if (nx < 0 || ny < 0 || nz < 0 || nx >= g_.ntx_ || ny >= g_.nty_ || nz >= g_.ntz_)
            continue;  // past the box: padding, blocked
          const std::uint32_t n = g_.tile_[g_.tile_index(nx, ny, nz)];
          const bool forward = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
          if (n == RegionGraph::kNone) {
            doors_with_rock(tr, dx, dy, dz);
          } else if (forward) {
            doors_between(tr, runs_[n], dx, dy, dz);
          }
        }
      }
    }
  }

  /// The local rows (ly, lz) of a tile that touch its neighbour in direction (dy, dz), and for
  /// each the neighbour's rows it touches, as calls f(ly, lz, ny, nz) (neighbour's local rows).
  template <class F>
  void for_each_touching_row(int dy, int dz, F&& f) const {
    const std::int32_t t = RegionGraph::kTile;
    const auto range = [](int d, std::int32_t n, std::int32_t& lo, std::int32_t& hi) {
      lo = d > 0 ? n - 1 : 0;
      hi = d < 0 ? 0 : n - 1;
    };
    std::int32_t ylo, yhi, zlo, zhi;
    range(dy, t, ylo, yhi);
    range(dz, rows_z_, zlo, zhi);
    for (std::int32_t lz = zlo; lz <= zhi; ++lz) {
      for (std::int32_t ly = ylo; ly <= yhi; ++ly) {
        for (int ey = -1; ey <= 1; ++ey) {
          for (int ez = -1; ez <= 1; ++ez) {
            if (rows_z_ == 1 && ez != 0)
              continue;
            // The touched row in global terms: (ly + ey, lz + ez) must fall in the neighbour.
            const std::int32_t gy = ly + ey, gz = lz + ez;
            const std::int32_t ty = gy < 0 ? -1 : gy >= t ? 1 : 0;
            const std::int32_t tz = gz < 0 ? -1 : gz >= rows_z_ ? 1 : 0;
            if (ty != dy || tz != dz)
              continue;
            f(ly, lz, gy - dy * t, gz - dz * rows_z_);
          }
        }
      }
    }
  }

  /// The bits of a run of tile a touching a run of the neighbour in direction dx along x:
  /// widened overlap when dx = 0, else the cell on the shared x face.
  static void touching_bits(std::uint32_t ma, std::uint32_t mb, int dx, std::uint32_t& ta,
                            std::uint32_t& tb) {
    if (dx == 0) {
      ta = ma & widened(mb);
      tb = mb & widened(ma);
    } else if (dx > 0) {
      const bool touch = ((ma >> 31) & 1u) != 0 && (mb & 1u) != 0;
      ta = touch ? 1u << 31 : 0;
      tb = touch ? 1u : 0;
    } else {
      const bool touch = (ma & 1u) != 0 && ((mb >> 31) & 1u) != 0;
      ta = touch ? 1u : 0;
      tb = touch ? 1u << 31 : 0;
    }
  }

  void doors_between(const TileRuns& a, const TileRuns& b, int dx, int dy, int dz) {
    const std::int32_t ax = a.tx << RegionGraph::kTileBits, ay = a.ty << RegionGraph::kTileBits,
                       az = a.tz << g_.tile_bits_z_;
    const std::int32_t bx = b.tx << RegionGraph::kTileBits, by = b.ty << RegionGraph::kTileBits,
                       bz = b.tz << g_.tile_bits_z_;
    for_each_touching_row(
        dy, dz, [&](std::int32_t ly, std::int32_t lz, std::int32_t ny, std::int32_t nz) {
          const std::size_t ra = static_cast<std::size_t>(ly + RegionGraph::kTile * lz);
          const std::size_t rb = static_cast<std::size_t>(ny + RegionGraph::kTile * nz);
          for (std::uint32_t i = a.row[ra]; i < a.row[ra + 1]; ++i) {
            for (std::uint32_t j = b.row[rb]; j < b.row[rb + 1]; ++j) {
              std::uint32_t ta, tb;
              touching_bits(a.runs[i].mask, b.runs[j].mask, dx, ta, tb);
              if (ta == 0)
                continue;
              add_side(a.runs[i].region, b.runs[j].region, ta, ax, ay + ly, az + lz);
              add_side(b.runs[j].region, a.runs[i].region, tb, bx, by + ny, bz + nz);
            }
          }
        });
  }

  /// Doors of tile a's regions with the rock of its neighbour in direction (dx, dy, dz), whose
  /// cells are all taken as passable.
  void doors_with_rock(const TileRuns& a, int dx, int dy, int dz) {
    const std::int32_t ax = a.tx << RegionGraph::kTileBits, ay = a.ty << RegionGraph::kTileBits,
                       az = a.tz << g_.tile_bits_z_;
    const std::uint32_t face = dx == 0 ? 0xFFFFFFFFu : dx > 0 ? 1u << 31 : 1u;
    for_each_touching_row(
        dy, dz, [&](std::int32_t ly, std::int32_t lz, std::int32_t, std::int32_t) {
          const std::size_t ra = static_cast<std::size_t>(ly + RegionGraph::kTile * lz);
          for (std::uint32_t i = a.row[ra]; i < a.row[ra + 1]; ++i) {
            const std::uint32_t ta = a.runs[i].mask & face;
            if (ta != 0)
              add_side(a.runs[i].region, RegionGraph::kRock, ta, ax, ay + ly, az + lz);
          }
        });
  }

  /// Adds the cells `bits` (x = x0 + bit) of row (y, z) to the side (from, to).
  void add_side(std::uint32_t from, std::uint32_t to, std::uint32_t bits, std::int32_t x0,
                std::int32_t y, std::int32_t z) {
    const std::uint64_t key = (static_cast<std::uint64_t>(from) << 32) | to;
    auto [it, fresh] = side_of_.try_emplace(key, static_cast<std::uint32_t>(g_.sides_.size()));
    if (fresh) {
      RegionGraph::Side s;
      s.region = from;
      s.other = to;
      g_.sides_.push_back(s);
    }
    const std::int32_t lo = std::countr_zero(bits), hi = 31 - std::countl_zero(bits);
    g_.sides_[it->second].box.add(x0 + lo, x0 + hi, y, z);
  }

  /// Sides grouped by region, partners linked, crossing costs set.
  void finish_sides() {
    std::vector<RegionGraph::Side>& sides = g_.sides_;
    std::sort(sides.begin(), sides.end(),
              [](const RegionGraph::Side& a, const RegionGraph::Side& b) {
                return a.region != b.region ? a.region < b.region : a.other < b.other;
              });
    side_of_.clear();
    for (std::uint32_t k = 0; k < sides.size(); ++k) {
      side_of_[(static_cast<std::uint64_t>(sides[k].region) << 32) | sides[k].other] = k;
      RegionGraph::Region& r = g_.regions_[sides[k].region];
      if (r.count == 0)
        r.first = k;
      ++r.count;
    }
    for (std::uint32_t k = 0; k < sides.size(); ++k) {
      RegionGraph::Side& s = sides[k];
      s.cross = 0.5 * (g_.regions_[s.region].cmin + g_.regions_[s.other].cmin);
      if (s.other == RegionGraph::kRock) {
        s.partner = RegionGraph::kNone;
        g_.rock_sides_.push_back(k);
      } else {
        s.partner = side_of_.at((static_cast<std::uint64_t>(s.other) << 32) | s.region);
      }
    }
    side_of_ = {};
  }

  RegionGraph& g_;
  const CostLayer& layer_;
  std::int32_t rows_z_ = RegionGraph::kTile;
  std::vector<TileRuns> runs_;
  std::unordered_map<std::uint64_t, std::uint32_t> side_of_;
};

void RegionGraph::build(const CostLayer& layer) {
  const std::uint64_t version = version_;
  *this = RegionGraph{};
  version_ = version;
  RegionGraphBuilder(*this, layer).build();
}

std::uint32_t RegionGraph::mixed_region(const TileInfo& info, std::int32_t x, std::int32_t y,
                                        std::int32_t z, std::uint8_t cls) const {
  const std::int32_t bxs = 1 << block_bits_, bzs = 1 << block_bits_z_;
  const std::int32_t ext = std::min(bxs, kTile);
  const std::int32_t rows_z = tile_bits_z_ == 0 ? 1 : kTile;
  const std::int32_t ext_z = std::min(bzs, rows_z);
  const std::int32_t side = std::max<std::int32_t>(1, kTile / bxs);
  const std::int32_t lx = x & (kTile - 1), ly = y & (kTile - 1),
                     lz = tile_bits_z_ == 0 ? 0 : z & (kTile - 1);
  const std::size_t bi =
      static_cast<std::size_t>(lx / ext + side * (ly / ext + side * (lz / ext_z)));
  const std::uint32_t entry = block_region_[info.blocks + 2 * bi + (cls - 1)];
  if ((entry & kMixedBit) == 0)
    return entry;
  const std::size_t cell =
      static_cast<std::size_t>(lx % ext + ext * (ly % ext + ext * (lz % ext_z)));
  return labels_[(entry & ~kMixedBit) + cell];
}

std::size_t RegionGraph::memory_bytes() const {
  return code_class_.capacity() + tile_.capacity() * sizeof(std::uint32_t) +
         tiles_.capacity() * sizeof(TileInfo) +
         (block_region_.capacity() + labels_.capacity() + rock_sides_.capacity()) *
             sizeof(std::uint32_t) +
         regions_.capacity() * sizeof(Region) + sides_.capacity() * sizeof(Side);
}

void RegionBound::solve(const RegionGraph& graph, const CostLayer& layer, std::int32_t x,
                        std::int32_t y, std::int32_t z) {
  graph_ = &graph;
  version_ = graph.version();
  active_ = false;
  sx_ = x;
  sy_ = y;
  sz_ = z;
  const std::uint16_t code = layer.code_at(x, y, z);
  source_region_ = graph.region_at(x, y, z, code);
  if (source_region_ == RegionGraph::kNone)
    return;  // a blocked source: no bound (h is the other terms)
  const std::vector<RegionGraph::Side>& sides = graph.sides();
  const std::vector<RegionGraph::Region>& regions = graph.regions();
  dist_.assign(sides.size(), kInf);
  hub_ = kInf;
  settled_ = 0;
  const auto hub = static_cast<std::uint32_t>(sides.size());
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> heap;
  const auto relax = [&](std::uint32_t n, double d) {
    double& cur = n == hub ? hub_ : dist_[n];
    if (d < cur) {
      cur = d;
      heap.emplace(d, n);
    }
  };
  if (source_region_ == RegionGraph::kRock) {
    relax(hub, 0.0);
  } else {
    const RegionGraph::Region& r0 = regions[source_region_];
    for (std::uint32_t k = r0.first; k < r0.first + r0.count; ++k)
      relax(k, r0.cmin * point_gap(sides[k].box, x, y, z));
  }
  std::vector<std::uint8_t> done(sides.size() + 1, 0);
  while (!heap.empty()) {
    const auto [d, n] = heap.top();
    heap.pop();
    if (done[n])
      continue;
    done[n] = 1;
    ++settled_;
    if (n == hub) {
      for (const std::uint32_t k : graph.rock_sides())
        relax(k, d + sides[k].cross);
      continue;
    }
    const RegionGraph::Side& s = sides[n];
    relax(s.partner == RegionGraph::kNone ? hub : s.partner, d + s.cross);
    const RegionGraph::Region& r = regions[s.region];
    for (std::uint32_t k = r.first; k < r.first + r.count; ++k) {
      if (!done[k])
        relax(k, d + r.cmin * box_gap(s.box, sides[k].box));
    }
  }
  // Each region's sides in order of D, and the largest finite value of h.
  order_.resize(sides.size());
  max_value_ = hub_ < kInf ? hub_ : 0.0;
  const double diameter = octile_distance(RegionGraph::kTile, RegionGraph::kTile,
                                          layer.pad_z() == 0 ? 0 : RegionGraph::kTile);
  for (std::uint32_t ri = 0; ri < regions.size(); ++ri) {
    const RegionGraph::Region& r = regions[ri];
    auto* first = order_.data() + r.first;
    for (std::uint32_t k = 0; k < r.count; ++k)
      first[k] = r.first + k;
    std::sort(first, first + r.count,
              [&](std::uint32_t a, std::uint32_t b) { return dist_[a] < dist_[b]; });
    if (r.count > 0 && ri != RegionGraph::kRock) {
      double top = 0.0;
      for (std::uint32_t k = 0; k < r.count; ++k) {
        if (dist_[first[k]] < kInf)
          top = std::max(top, dist_[first[k]]);
      }
      max_value_ = std::max(max_value_, top + r.cmin * diameter);
    }
  }
  if (source_region_ != RegionGraph::kRock)
    max_value_ = std::max(max_value_, regions[source_region_].cmin * diameter);
  active_ = true;
}

double RegionBound::at(const CostLayer& layer, std::int32_t x, std::int32_t y, std::int32_t z,
                       std::uint16_t code) const {
  (void)layer;
  const std::uint32_t ri = graph_->region_at(x, y, z, code);
  if (ri == RegionGraph::kNone)
    return 0.0;
  if (ri == RegionGraph::kRock)
    return hub_;
  const RegionGraph::Region& r = graph_->region(ri);
  double best = kInf;
  if (ri == source_region_)
    best = r.cmin * octile_distance(x - sx_, y - sy_, z - sz_);
  const std::vector<RegionGraph::Side>& sides = graph_->sides();
  for (std::uint32_t k = r.first; k < r.first + r.count; ++k) {
    const std::uint32_t g = order_[k];
    const double d = dist_[g];
    if (d >= best)
      break;
    best = std::min(best, d + r.cmin * point_gap(sides[g].box, x, y, z));
  }
  return best;
}

}  // namespace dsp::detail
