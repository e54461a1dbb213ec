// The region graph's construction and the region bound's Dijkstra (region_bound.hpp says what
// they are and why the bound is admissible and consistent).
//
// Construction, in the blocks of the cost layer (8^3 cells in 3D, 16^2 in 2D) of the tiles that
// hold a light cell:
//  1. pieces: the light cells and the heavy cells of each block, each with its least cost and the
//     bounding box of its cells;
//  2. levels: a breadth-first search over the pieces of one class, two pieces adjacent when their
//     blocks are (26- or 8-adjacency) and their boxes come within a cell of each other; a band is
//     kBandBlocks levels;
//  3. regions: the pieces of one class and one band that are adjacent, joined (union-find);
//  4. door sides: for adjacent pieces P, Q of two regions, the cells of P's box within a cell of
//     Q's box (a superset of P's cells that touch Q's).
// Why bands: a region's doors must not run along a tunnel. Regions cut by a fixed grid of tiles
// meet along seams parallel to the tunnels, and the door graph follows such a seam for a few cost
// units where the tunnel takes hundreds (each side's box reaches from one end of the seam to the
// other). The levels of a breadth-first search run across a tunnel, so bands cut it into lengths
// of about kBandBlocks blocks whose doors are its cross-sections, around bends and down ramps.

#include "detail/region_bound.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <queue>
#include <unordered_map>
#include <utility>

#include "dsp/cost_model.hpp"

namespace dsp::detail {
static_assert(kBlockBits3d <= RegionGraph::kTileBits && kBlockBits2d <= RegionGraph::kTileBits,
              "a tile holds whole blocks");
static_assert(kBlockBits2d <= 4 && kBlockBits3d <= 3,
              "a block's rows fit the builder's 16-bit masks (64 rows in 3D, 16 in 2D)");
namespace {

/// The cells of one class in one block (construction only).
struct Piece {
  RegionGraph::Box box;
  double cmin = RegionGraph::kInf;
  std::int32_t kx = 0, ky = 0, kz = 0;  // its block
  std::uint32_t parent = 0;             // union-find, then the region
  std::uint32_t level = 0xFFFFFFFFu;    // breadth-first level
  std::uint32_t masks = 0xFFFFFFFFu;    // its cells (RegionGraphBuilder::masks_), or the block
  std::uint8_t cls = 0;
};

/// A block's cells of one class, row by row: bit x of row[y + side * z] (block coordinates).
struct Masks {
  std::uint16_t row[64];
};

/// Reserves room for n elements in v, backed by huge pages where the system grants them: the
/// builder's tables are tens of MB on a mine, made anew by every build, and touching them 4 KiB
/// at a time (and copying them as they double) was a fifth of a build's time.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

/// Whether a's box comes within a cell of b's.
bool near(const RegionGraph::Box& a, const RegionGraph::Box& b) {
  for (int k = 0; k < 3; ++k) {
    if (a.lo[k] > b.hi[k] + 1 || b.lo[k] > a.hi[k] + 1)
      return false;
  }
  return true;
}

/// a's box cut to the cells within one cell of b's (empty when none is).
RegionGraph::Box near_part(const RegionGraph::Box& a, const RegionGraph::Box& b) {
  RegionGraph::Box out;
  for (int k = 0; k < 3; ++k) {
    out.lo[k] = std::max(a.lo[k], b.lo[k] - 1);
    out.hi[k] = std::min(a.hi[k], b.hi[k] + 1);
    if (out.lo[k] > out.hi[k])
      return RegionGraph::Box{};
  }
  return out;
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
  /// Blocks per band: a region is at most about this many blocks long along a tunnel.
  static constexpr std::int32_t kPatch = 16;
  /// The entry of a block of unknown rock inside a light tile (it has no piece: the rock region
  /// holds it). Pieces' entries never reach it.
  static constexpr std::uint32_t kRockEntry = 0xFFFFFFFEu;
  static constexpr std::uint32_t kBandBlocks = 8;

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
    RegionGraph::Region rock;
    rock.cmin = unknown;
    g_.regions_.assign(1, rock);
    mark_light_tiles();

    // Room for about two pieces a block of the light tiles, and for the adjacency lists.
    const std::size_t light_blocks = g_.tiles_.size() * static_cast<std::size_t>(tile_blocks()) *
                                     tile_blocks() * tile_blocks_z();
    reserve_huge(pieces_, 2 * light_blocks + 64);
    reserve_huge(masks_, 2 * light_blocks + 64);
    make_pieces();
    reserve_huge(adj_, 16 * pieces_.size() + 64);
    reserve_huge(adj_box_, 16 * pieces_.size() + 64);
    reserve_huge(rock_, 8 * pieces_.size() + 64);
    adjacency();
    levels();
    regions();
    sides();
    std::uint64_t edges = 0;
    for (const RegionGraph::Region& r : g_.regions_)
      edges += static_cast<std::uint64_t>(r.count) * r.count;
    g_.solve_work_ = (edges + 64 * g_.sides_.size()) / 128;
    g_.built_ = true;
    ++g_.version_;
  }

 private:
  /// The blocks of a tile along x and y (and z in 3D).
  [[nodiscard]] std::int32_t tile_blocks() const {
    return std::max<std::int32_t>(1, RegionGraph::kTile >> g_.block_bits_);
  }
  [[nodiscard]] std::int32_t tile_blocks_z() const {
    return g_.tile_bits_z_ == 0 ? 1
                                : std::max<std::int32_t>(1, RegionGraph::kTile >> g_.block_bits_z_);
  }

  /// tiles_: the tiles that hold a light cell, found block by block (a uniform block is one
  /// read); each gets its entries in block_region_ (kNone).
  void mark_light_tiles() {
    const CodeBlocks& blocks = layer_.code_blocks();
    for_each_window_block(
        [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, const RegionGraph::Box& cells) {
          const std::size_t b = blocks.block_index(kx, ky, kz);
          bool light = false;
          if (blocks.uniform(b)) {
            light = g_.code_class_[blocks.block_data(b)[0]] == RegionGraph::kLight;
          } else {
            const std::uint16_t* d = blocks.block_data(b);
            const std::uint8_t* cls = g_.code_class_.data();
            for (std::int32_t z = cells.lo[2]; z <= cells.hi[2] && !light; ++z) {
              for (std::int32_t y = cells.lo[1]; y <= cells.hi[1] && !light; ++y) {
                const std::uint16_t* row = d + blocks.offset_of(cells.lo[0], y, z);
                for (std::int32_t i = 0; i <= cells.hi[0] - cells.lo[0]; ++i) {
                  if (cls[row[i]] == RegionGraph::kLight) {
                    light = true;
                    break;
                  }
                }
              }
            }
          }
          if (!light)
            return;
          std::uint32_t& t =
              g_.tile_[g_.tile_index(kx * (1 << g_.block_bits_) >> RegionGraph::kTileBits,
                                     ky * (1 << g_.block_bits_) >> RegionGraph::kTileBits,
                                     kz * (1 << g_.block_bits_z_) >> g_.tile_bits_z_)];
          if (t != RegionGraph::kNone)
            return;
          t = static_cast<std::uint32_t>(g_.tiles_.size());
          RegionGraph::TileInfo info;
          info.tx = (kx << g_.block_bits_) >> RegionGraph::kTileBits;
          info.ty = (ky << g_.block_bits_) >> RegionGraph::kTileBits;
          info.tz = (kz << g_.block_bits_z_) >> g_.tile_bits_z_;
          info.blocks = static_cast<std::uint32_t>(g_.block_region_.size());
          g_.block_region_.resize(
              g_.block_region_.size() +
                  2 * static_cast<std::size_t>(tile_blocks()) * tile_blocks() * tile_blocks_z(),
              RegionGraph::kNone);
          g_.tiles_.push_back(info);
        });
  }

  /// Calls f(kx, ky, kz, cells) for every block of the code store overlapping the window, with
  /// the box of its cells in the window (padded coordinates).
  template <class F>
  void for_each_window_block(F&& f) const {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t bx = 1 << blocks.bits_x(), by = 1 << blocks.bits_y(),
                       bz = 1 << blocks.bits_z();
    const std::int32_t x0 = layer_.ox(), y0 = layer_.oy(), z0 = layer_.oz();
    const std::int32_t x1 = x0 + layer_.size_x() - 1, y1 = y0 + layer_.size_y() - 1,
                       z1 = z0 + layer_.size_z() - 1;
    for (std::int32_t kz = z0 / bz; kz <= z1 / bz; ++kz) {
      for (std::int32_t ky = y0 / by; ky <= y1 / by; ++ky) {
        for (std::int32_t kx = x0 / bx; kx <= x1 / bx; ++kx) {
          RegionGraph::Box cells;
          cells.lo[0] = std::max(x0, kx * bx);
          cells.hi[0] = std::min(x1, kx * bx + bx - 1);
          cells.lo[1] = std::max(y0, ky * by);
          cells.hi[1] = std::min(y1, ky * by + by - 1);
          cells.lo[2] = std::max(z0, kz * bz);
          cells.hi[2] = std::min(z1, kz * bz + bz - 1);
          f(kx, ky, kz, cells);
        }
      }
    }
  }
  template <class F>
  static void for_each_cell(const RegionGraph::Box& b, F&& f) {
    for (std::int32_t z = b.lo[2]; z <= b.hi[2]; ++z) {
      for (std::int32_t y = b.lo[1]; y <= b.hi[1]; ++y) {
        for (std::int32_t x = b.lo[0]; x <= b.hi[0]; ++x)
          f(x, y, z);
      }
    }
  }

  /// The entry of block (kx, ky, kz) and class cls in block_region_, or nullptr when the block
  /// is in a rock tile; `outside` is set when the block is past the box.
  [[nodiscard]] std::uint32_t* entry(std::int32_t kx, std::int32_t ky, std::int32_t kz,
                                     std::uint8_t cls, bool& outside) const {
    const CodeBlocks& blocks = layer_.code_blocks();
    outside = kx < 0 || ky < 0 || kz < 0 || kx >= blocks.blocks_x() || ky >= blocks.blocks_y() ||
              kz >= blocks.blocks_z();
    if (outside)
      return nullptr;
    const std::int32_t tx = (kx << g_.block_bits_) >> RegionGraph::kTileBits;
    const std::int32_t ty = (ky << g_.block_bits_) >> RegionGraph::kTileBits;
    const std::int32_t tz = (kz << g_.block_bits_z_) >> g_.tile_bits_z_;
    const std::uint32_t t = g_.tile_[g_.tile_index(tx, ty, tz)];
    if (t == RegionGraph::kNone)
      return nullptr;
    const std::int32_t n = tile_blocks(), nz = tile_blocks_z();  // powers of two
    const std::int32_t lx = kx & (n - 1), ly = ky & (n - 1), lz = kz & (nz - 1);
    const std::size_t bi = static_cast<std::size_t>(lx + n * (ly + n * lz));
    return &g_.block_region_[g_.tiles_[t].blocks + 2 * bi + (cls - 1)];
  }

  /// The pieces of every block of the light tiles: the connected parts of its light cells and
  /// of its heavy cells. A block holding several pieces of a class gets an entry in mixed_.
  void make_pieces() {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::vector<double>& costs = layer_.code_costs();
    const std::int32_t sx = 1 << blocks.bits_x(), sz = 1 << blocks.bits_z();
    Masks light_rows, heavy_rows, left, comp;
    for_each_window_block(
        [&](std::int32_t kx, std::int32_t ky, std::int32_t kz, const RegionGraph::Box& cells) {
          bool outside = false;
          if (entry(kx, ky, kz, RegionGraph::kLight, outside) == nullptr)
            return;  // a rock tile
          const std::size_t b = blocks.block_index(kx, ky, kz);
          const std::uint16_t* d = blocks.block_data(b);
          const bool whole = cells.lo[0] == kx * sx && cells.hi[0] == kx * sx + sx - 1 &&
                             cells.lo[1] == ky * sx && cells.hi[1] == ky * sx + sx - 1 &&
                             cells.lo[2] == kz * sz && cells.hi[2] == kz * sz + sz - 1;
          if (whole && blocks.uniform(b)) {
            const std::uint8_t cls = g_.code_class_[d[0]];
            if (cls == RegionGraph::kBlocked)
              return;
            if (cls == RegionGraph::kHeavy) {
              *entry(kx, ky, kz, cls, outside) = kRockEntry;  // unknown rock: part of the rock
              return;
            }
            Piece q;
            q.box = cells;
            q.cmin = costs[d[0]];
            add_piece(q, kx, ky, kz, cls);
            return;
          }
          class_masks(kx, ky, kz, light_rows, heavy_rows);
          for (std::uint8_t cls = RegionGraph::kLight; cls <= RegionGraph::kHeavy; ++cls) {
            left = cls == RegionGraph::kLight ? light_rows : heavy_rows;
            const auto first = static_cast<std::uint32_t>(pieces_.size());
            std::uint32_t count = 0;
            while (true) {
              std::int32_t r0 = 0;
              while (r0 < sx * sz && left.row[r0] == 0)
                ++r0;
              if (r0 == sx * sz)
                break;
              flood(left, r0, comp);
              Piece q;
              const int bits_x = blocks.bits_x();
              for (std::int32_t r = 0; r < sx * sz; ++r) {
                const std::uint32_t row = comp.row[r];
                if (row == 0)
                  continue;
                left.row[r] = static_cast<std::uint16_t>(left.row[r] & ~row);
                // Row r holds the cells (x, y, z) = (bit, r % sx, r / sx) of the block, at
                // offsets r * sx + bit (offset_of).
                q.box.add(kx * sx + std::countr_zero(row), kx * sx + 31 - std::countl_zero(row),
                          ky * sx + (r & (sx - 1)), kz * sz + (r >> bits_x));
                const std::uint16_t* codes = d + (static_cast<std::size_t>(r) << bits_x);
                for (std::uint32_t bits = row; bits != 0; bits &= bits - 1)
                  q.cmin = std::min(q.cmin, costs[codes[std::countr_zero(bits)]]);
              }
              q.masks = static_cast<std::uint32_t>(masks_.size());
              masks_.push_back(comp);
              add_piece(q, kx, ky, kz, cls);
              ++count;
            }
            if (count > 1) {
              *entry(kx, ky, kz, cls, outside) =
                  RegionGraph::kMixedBit | static_cast<std::uint32_t>(mixed_.size());
              mixed_.push_back({first, count});
            }
          }
        });
  }
  void add_piece(Piece q, std::int32_t kx, std::int32_t ky, std::int32_t kz, std::uint8_t cls) {
    bool outside = false;
    q.kx = kx;
    q.ky = ky;
    q.kz = kz;
    q.cls = cls;
    q.parent = static_cast<std::uint32_t>(pieces_.size());
    *entry(kx, ky, kz, cls, outside) = q.parent;
    pieces_.push_back(q);
  }
  /// comp: the cells of `set` connected to the lowest cell of row r0 (26- or 8-adjacency), by
  /// growing it a cell in every direction until it stops changing.
  void flood(const Masks& set, std::int32_t r0, Masks& comp) const {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t sx = 1 << blocks.bits_x(), sz = 1 << blocks.bits_z();
    const std::int32_t rz = sz == 1 ? 0 : 1;
    std::fill(std::begin(comp.row), std::end(comp.row), std::uint16_t{0});
    comp.row[r0] = static_cast<std::uint16_t>(set.row[r0] & (~set.row[r0] + 1u));
    if (sx == 8 && sz == 8) {
      flood_8(set, comp);
      return;
    }
    const int bits_x = blocks.bits_x();
    const std::int32_t rows = sx * sz;
    // Grows row r from its neighbours' rows (and along itself); whether it changed.
    const auto grow = [&](std::int32_t r) {
      const std::uint32_t s = set.row[r];
      if (s == 0)
        return false;
      const std::int32_t ly = r & (sx - 1), lz = r >> bits_x;
      std::uint32_t grown = comp.row[r];
      for (std::int32_t ez = -rz; ez <= rz; ++ez) {
        for (std::int32_t ey = -1; ey <= 1; ++ey) {
          const std::int32_t y = ly + ey, z = lz + ez;
          if (y < 0 || y >= sx || z < 0 || z >= sz)
            continue;
          const std::uint32_t m = comp.row[y + sx * z];
          grown |= m | (m << 1) | (m >> 1);
        }
      }
      grown &= s;
      for (std::uint32_t wider = (grown | (grown << 1) | (grown >> 1)) & s; wider != grown;
           wider = (grown | (grown << 1) | (grown >> 1)) & s)
        grown = wider;
      if (grown == comp.row[r])
        return false;
      comp.row[r] = static_cast<std::uint16_t>(grown);
      return true;
    };
    // Sweeps up and down the rows, each row grown from the rows grown before it in the sweep,
    // until nothing changes: the fixpoint is the connected part of the seed whatever the order.
    for (bool changed = true; changed;) {
      changed = false;
      for (std::int32_t r = 0; r < rows; ++r)
        changed = grow(r) || changed;
      for (std::int32_t r = rows - 1; r >= 0; --r)
        changed = grow(r) || changed;
    }
  }
  /// flood() for blocks of 8^3 cells, from the seed in comp: each layer z of 8 rows as one 64-bit
  /// word (bit x + 8 y), grown a cell in x and y by shifts and from the layers next to it.
  static void flood_8(const Masks& set, Masks& comp) {
    std::uint64_t s[8], c[8];
    for (int z = 0; z < 8; ++z) {
      s[z] = c[z] = 0;
      for (int y = 0; y < 8; ++y) {
        s[z] |= static_cast<std::uint64_t>(set.row[y + 8 * z]) << (8 * y);
        c[z] |= static_cast<std::uint64_t>(comp.row[y + 8 * z]) << (8 * y);
      }
    }
    constexpr std::uint64_t kCol0 = 0x0101010101010101ull, kCol7 = kCol0 << 7;
    const auto spread = [](std::uint64_t w) {  // w and the cells next to it in its layer
      w |= ((w << 1) & ~kCol0) | ((w >> 1) & ~kCol7);
      return w | (w << 8) | (w >> 8);
    };
    // Layer z grown from its neighbours' and then along itself; whether it changed.
    const auto grow = [&](int z) {
      if (s[z] == 0)
        return false;
      std::uint64_t from = c[z];
      if (z > 0)
        from |= c[z - 1];
      if (z < 7)
        from |= c[z + 1];
      std::uint64_t w = spread(from) & s[z];
      for (std::uint64_t wider = spread(w) & s[z]; wider != w; wider = spread(w) & s[z])
        w = wider;
      if (w == c[z])
        return false;
      c[z] = w;
      return true;
    };
    for (bool changed = true; changed;) {
      changed = false;
      for (int z = 0; z < 8; ++z)
        changed = grow(z) || changed;
      for (int z = 7; z >= 0; --z)
        changed = grow(z) || changed;
    }
    for (int z = 0; z < 8; ++z) {
      for (int y = 0; y < 8; ++y)
        comp.row[y + 8 * z] = static_cast<std::uint16_t>((c[z] >> (8 * y)) & 0xFFu);
    }
  }
  /// The cells of piece p, row by row.
  void piece_masks(const Piece& p, Masks& m) const {
    if (p.masks != 0xFFFFFFFFu) {
      m = masks_[p.masks];
      return;
    }
    masks_of(p.kx, p.ky, p.kz, p.cls, m);
  }

  /// Calls f(q, box) for every piece q touching piece p (a cell of each next to one of the
  /// other's), with the box of p's cells that touch q's, and f_rock(box) for every rock block
  /// whose heavy cells p's cells touch.
  template <class F, class G>
  void for_each_adjacent(const Piece& p, F&& f, G&& f_rock) const {
    const std::int32_t rz = g_.tile_bits_z_ == 0 ? 0 : 1;
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t bx = 1 << blocks.bits_x(), bz = 1 << blocks.bits_z();
    Masks own, other;
    const Masks* own_rows = p.masks != 0xFFFFFFFFu ? &masks_[p.masks] : nullptr;
    const auto own_masks = [&]() -> const Masks& {
      if (own_rows == nullptr) {
        piece_masks(p, own);
        own_rows = &own;
      }
      return *own_rows;
    };
    for (std::int32_t dz = -rz; dz <= rz; ++dz) {
      for (std::int32_t dy = -1; dy <= 1; ++dy) {
        for (std::int32_t dx = -1; dx <= 1; ++dx) {
          bool outside = false;
          for (std::uint8_t cls = RegionGraph::kLight; cls <= RegionGraph::kHeavy; ++cls) {
            const std::uint32_t* e = entry(p.kx + dx, p.ky + dy, p.kz + dz, cls, outside);
            if (e == nullptr || *e == kRockEntry) {
              if (outside || (e == nullptr && cls != RegionGraph::kLight))
                continue;
              RegionGraph::Box rock;
              rock.lo[0] = (p.kx + dx) * bx;
              rock.hi[0] = rock.lo[0] + bx - 1;
              rock.lo[1] = (p.ky + dy) * bx;
              rock.hi[1] = rock.lo[1] + bx - 1;
              rock.lo[2] = (p.kz + dz) * bz;
              rock.hi[2] = rock.lo[2] + bz - 1;
              if (!near(p.box, rock))
                continue;
              masks_of(p.kx + dx, p.ky + dy, p.kz + dz, RegionGraph::kHeavy, other);
              const RegionGraph::Box t = touching(own_masks(), p, other, dx, dy, dz);
              if (!t.empty())
                f_rock(t);
              continue;
            }
            if (*e == RegionGraph::kNone)
              continue;
            std::uint32_t first = *e, count = 1;
            if ((*e & RegionGraph::kMixedBit) != 0) {
              first = mixed_[*e & ~RegionGraph::kMixedBit].first;
              count = mixed_[*e & ~RegionGraph::kMixedBit].count;
            }
            for (std::uint32_t q = first; q < first + count; ++q) {
              const Piece& o = pieces_[q];
              if (&o == &p || !near(p.box, o.box))
                continue;
              if (p.masks == 0xFFFFFFFFu && o.masks == 0xFFFFFFFFu) {
                f(q, near_part(p.box, o.box));  // two whole blocks: they touch along the seam
                continue;
              }
              const Masks* rows = &other;
              if (o.masks != 0xFFFFFFFFu)
                rows = &masks_[o.masks];
              else
                piece_masks(o, other);
              const RegionGraph::Box t = touching(own_masks(), p, *rows, dx, dy, dz);
              if (!t.empty())
                f(q, t);
            }
          }
        }
      }
    }
  }

  /// The pieces each piece touches (adj_, by adj_first_) with the box of its cells touching
  /// each (adj_box_), and the boxes of its cells touching rock (rock_), found once for the
  /// passes that follow.
  void adjacency() {
    adj_first_.assign(pieces_.size() + 1, 0);
    for (std::uint32_t pi = 0; pi < pieces_.size(); ++pi) {
      adj_first_[pi] = static_cast<std::uint32_t>(adj_.size());
      for_each_adjacent(
          pieces_[pi],
          [&](std::uint32_t q, const RegionGraph::Box& box) {
            adj_.push_back(q);
            adj_box_.push_back(box);
          },
          [&](const RegionGraph::Box& box) { rock_.emplace_back(pi, box); });
    }
    adj_first_[pieces_.size()] = static_cast<std::uint32_t>(adj_.size());
  }

  /// Breadth-first levels over the pieces of one class, a search from each piece not reached.
  void levels() {
    std::vector<std::uint32_t> queue;
    for (std::uint32_t s = 0; s < pieces_.size(); ++s) {
      if (pieces_[s].level != 0xFFFFFFFFu)
        continue;
      pieces_[s].level = 0;
      queue.assign(1, s);
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const Piece& p = pieces_[queue[head]];
        for (std::uint32_t k = adj_first_[queue[head]]; k < adj_first_[queue[head] + 1]; ++k) {
          const std::uint32_t q = adj_[k];
          if (pieces_[q].cls == p.cls && pieces_[q].level == 0xFFFFFFFFu) {
            pieces_[q].level = p.level + 1;
            queue.push_back(q);
          }
        }
      }
    }
  }

  [[nodiscard]] std::uint32_t find(std::uint32_t i) {
    while (pieces_[i].parent != i) {
      pieces_[i].parent = pieces_[pieces_[i].parent].parent;
      i = pieces_[i].parent;
    }
    return i;
  }

  /// Regions: adjacent pieces of one class and one band joined; their least cost.
  void regions() {
    for (std::uint32_t i = 0; i < pieces_.size(); ++i) {
      const Piece& p = pieces_[i];
      for (std::uint32_t k = adj_first_[i]; k < adj_first_[i + 1]; ++k) {
        const std::uint32_t q = adj_[k];
        if (pieces_[q].cls != p.cls || pieces_[q].level / kBandBlocks != p.level / kBandBlocks)
          continue;
        const std::uint32_t a = find(i), b = find(q);
        if (a != b)
          pieces_[std::max(a, b)].parent = std::min(a, b);
      }
    }
    std::vector<std::uint32_t> region_of(pieces_.size(), RegionGraph::kNone);
    for (std::uint32_t i = 0; i < pieces_.size(); ++i) {
      const std::uint32_t root = find(i);
      if (region_of[root] == RegionGraph::kNone) {
        region_of[root] = static_cast<std::uint32_t>(g_.regions_.size());
        RegionGraph::Region r;
        r.cls = pieces_[root].cls;
        g_.regions_.push_back(r);
      }
      region_of[i] = region_of[root];
    }
    for (std::uint32_t i = 0; i < pieces_.size(); ++i) {
      Piece& p = pieces_[i];
      p.parent = region_of[i];  // from here on: the piece's region
      RegionGraph::Region& r = g_.regions_[p.parent];
      r.cmin = std::min(r.cmin, p.cmin);
      for (int k = 0; k < 3; ++k) {
        r.box.lo[k] = std::min(r.box.lo[k], p.box.lo[k]);
        r.box.hi[k] = std::max(r.box.hi[k], p.box.hi[k]);
      }
    }
  }

  /// The door sides of every region, grouped by region, with their partners and costs.
  void sides() {
    // Contacts: for each pair of touching pieces of two regions, the box of each one's cells
    // that touch the other's (the rock: `b` is kRock, `bb` empty).
    struct Contact {
      std::uint32_t a, b;
      RegionGraph::Box ba, bb;
      std::int32_t kx, ky, kz;  // a's piece's block
    };
    // The contacts in the order the doors are made: by pair of regions (a < b, the rock last),
    // each as a key naming where its boxes are (an entry of adj_, or of rock_ with kRockKey),
    // sorted by std::sort as 68-byte contacts were (the same comparisons, so the same order of
    // equal keys); each group's contacts are then made from their keys.
    struct Key {
      std::uint32_t a, b, src, piece;
    };
    constexpr std::uint32_t kRockKey = 0x80000000u;
    std::vector<Key> keys;
    std::size_t n_contacts = rock_.size();
    for (std::uint32_t pi = 0; pi < pieces_.size(); ++pi) {
      for (std::uint32_t k = adj_first_[pi]; k < adj_first_[pi + 1]; ++k)
        n_contacts += adj_[k] > pi && pieces_[adj_[k]].parent != pieces_[pi].parent;
    }
    reserve_huge(keys, n_contacts);
    for (std::uint32_t pi = 0; pi < pieces_.size(); ++pi) {
      const Piece& p = pieces_[pi];
      for (std::uint32_t k = adj_first_[pi]; k < adj_first_[pi + 1]; ++k) {
        const Piece& o = pieces_[adj_[k]];
        if (o.parent == p.parent || adj_[k] < pi)
          continue;  // one region, or the pair seen from o
        keys.push_back(Key{std::min(p.parent, o.parent), std::max(p.parent, o.parent), k, pi});
      }
    }
    for (std::uint32_t r = 0; r < rock_.size(); ++r) {
      const std::uint32_t pi = rock_[r].first;
      keys.push_back(Key{pieces_[pi].parent, RegionGraph::kRock, kRockKey | r, pi});
    }
    std::sort(keys.begin(), keys.end(),
              [](const Key& x, const Key& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    // A contact: the box of each one's cells that touch the other's (a's in ba; with the rock,
    // bb is empty).
    const auto contact_of = [&](const Key& key) {
      const Piece& p = pieces_[key.piece];
      if ((key.src & kRockKey) != 0)
        return Contact{key.a, key.b, rock_[key.src & ~kRockKey].second, RegionGraph::Box{}, p.kx,
                       p.ky,  p.kz};
      // The boxes of p's cells touching o's (found by adjacency()) and of o's touching p's
      // (o's entry for p: touching is symmetric, so it has one).
      const std::uint32_t q = adj_[key.src];
      std::uint32_t kb = adj_first_[q];
      while (adj_[kb] != key.piece)
        ++kb;
      if (p.parent == key.a)
        return Contact{key.a, key.b, adj_box_[key.src], adj_box_[kb], p.kx, p.ky, p.kz};
      return Contact{key.a, key.b, adj_box_[kb], adj_box_[key.src], p.kx, p.ky, p.kz};
    };
    // A door: the contacts of one pair of regions whose boxes come within a cell of each other
    // (transitively), so that a hole far from a plug is a door of its own and the box of one
    // door does not reach from one to the other. Each group's contacts, parents and boxes are
    // indexed from 0.
    std::vector<Contact> contacts;
    std::vector<std::uint32_t> parent;
    const auto find_c = [&](std::uint32_t i) {
      while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
      }
      return i;
    };
    const auto joined = [&](const Contact& x, const Contact& y) {
      return near(x.ba, y.ba) || (!x.bb.empty() && !y.bb.empty() && near(x.bb, y.bb));
    };
    // A door of a light region is cut into patches of at most kPatch cells along each axis: the
    // faces of a slanted plug of unknown cells, or of a band's cross-section, are then boxes
    // whose gaps see the plug's thickness and the tunnel's slant. (Between heavy regions, where
    // every cell costs C_u or more, doors stay whole.)
    std::vector<RegionGraph::Box> root_a, root_b;
    const auto fits = [](const RegionGraph::Box& x, const RegionGraph::Box& y) {
      for (int k = 0; k < 3; ++k) {
        if (std::max(x.hi[k], y.hi[k]) - std::min(x.lo[k], y.lo[k]) >= kPatch)
          return false;
      }
      return true;
    };
    const auto grow = [](RegionGraph::Box& to, const RegionGraph::Box& from) {
      for (int k = 0; k < 3; ++k) {
        to.lo[k] = std::min(to.lo[k], from.lo[k]);
        to.hi[k] = std::max(to.hi[k], from.hi[k]);
      }
    };
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> bucket;
    std::vector<std::uint32_t> start, fill, members;
    std::vector<std::uint32_t> side_of_root;
    for (std::size_t t0 = 0; t0 < keys.size();) {
      std::size_t t1 = t0;
      while (t1 < keys.size() && keys[t1].a == keys[t0].a && keys[t1].b == keys[t0].b)
        ++t1;
      contacts.clear();
      for (std::size_t t = t0; t < t1; ++t)
        contacts.push_back(contact_of(keys[t]));
      const std::size_t g0 = 0, g1 = contacts.size();
      parent.resize(g1);
      root_a.resize(g1);
      root_b.resize(g1);
      side_of_root.assign(g1, RegionGraph::kNone);
      const bool light = g_.regions_[contacts[g0].a].cls == RegionGraph::kLight ||
                         (contacts[g0].b != RegionGraph::kRock &&
                          g_.regions_[contacts[g0].b].cls == RegionGraph::kLight);
      for (std::size_t i = g0; i < g1; ++i) {
        parent[i] = static_cast<std::uint32_t>(i);
        root_a[i] = contacts[i].ba;
        root_b[i] = contacts[i].bb;
      }
      const auto unite = [&](std::size_t i, std::size_t j) {
        const std::uint32_t x = find_c(static_cast<std::uint32_t>(i)),
                            y = find_c(static_cast<std::uint32_t>(j));
        if (x == y)
          return;
        if (light &&
            !(fits(root_a[x], root_a[y]) && (root_b[x].empty() || fits(root_b[x], root_b[y]))))
          return;
        const std::uint32_t lo = std::min(x, y), hi = std::max(x, y);
        parent[hi] = lo;
        grow(root_a[lo], root_a[hi]);
        if (!root_b[hi].empty())
          grow(root_b[lo], root_b[hi]);
      };
      if (g1 - g0 <= 64) {
        for (std::size_t i = g0; i < g1; ++i) {
          for (std::size_t j = i + 1; j < g1; ++j) {
            if (joined(contacts[i], contacts[j]))
              unite(i, j);
          }
        }
      } else {
        // By block: two contacts can be joined only when their pieces' blocks are within two
        // blocks of each other.
        const auto key = [](std::int32_t x, std::int32_t y, std::int32_t z) {
          return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x) & 0x1FFFFFu) << 42) |
                 (static_cast<std::uint64_t>(static_cast<std::uint32_t>(y) & 0x1FFFFFu) << 21) |
                 (static_cast<std::uint64_t>(static_cast<std::uint32_t>(z) & 0x1FFFFFu));
        };
        const std::int32_t rz = g_.tile_bits_z_ == 0 ? 0 : 2;
        // The blocks of the group's contacts, in a table over their bounding box (two blocks
        // of margin) when it is not much larger than the group: each block's contacts in a
        // list, in increasing order, as the hash table below holds them.
        std::int32_t lo[3] = {contacts[g0].kx, contacts[g0].ky, contacts[g0].kz};
        std::int32_t hi[3] = {lo[0], lo[1], lo[2]};
        for (std::size_t i = g0; i < g1; ++i) {
          const std::int32_t k[3] = {contacts[i].kx, contacts[i].ky, contacts[i].kz};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], k[a]);
            hi[a] = std::max(hi[a], k[a]);
          }
        }
        const std::int64_t nx = hi[0] - lo[0] + 5, ny = hi[1] - lo[1] + 5,
                           nz = hi[2] - lo[2] + 1 + 2 * rz;
        const std::int64_t volume = nx * ny * nz;
        if (volume <= std::max<std::int64_t>(std::int64_t{1} << 16,
                                             64 * static_cast<std::int64_t>(g1 - g0))) {
          const auto cell = [&](std::int32_t x, std::int32_t y, std::int32_t z) {
            return static_cast<std::size_t>((x - lo[0] + 2) +
                                            nx * ((y - lo[1] + 2) + ny * (z - lo[2] + rz)));
          };
          // start[c], start[c + 1]: the contacts of cell c in `members`, in increasing order.
          start.assign(static_cast<std::size_t>(volume) + 1, 0);
          for (std::size_t i = g0; i < g1; ++i)
            ++start[cell(contacts[i].kx, contacts[i].ky, contacts[i].kz) + 1];
          for (std::size_t c = 1; c < start.size(); ++c)
            start[c] += start[c - 1];
          members.resize(g1 - g0);
          fill.assign(start.begin(), start.end() - 1);
          for (std::size_t i = g0; i < g1; ++i)
            members[fill[cell(contacts[i].kx, contacts[i].ky, contacts[i].kz)]++] =
                static_cast<std::uint32_t>(i);
          // Towards the rock a contact's box ba lies in its piece's block (bb is empty, and no
          // contact was swapped), so only the blocks next to it whose cells come within a cell
          // of ba can hold a contact joined to it: the others are skipped, which leaves the
          // order of the joined pairs (and so the patches) as it was.
          const bool rock = contacts[g0].b == RegionGraph::kRock;
          const CodeBlocks& blocks = layer_.code_blocks();
          const std::int32_t bsx = 1 << blocks.bits_x(), bsz = 1 << blocks.bits_z();
          for (std::size_t i = g0; i < g1; ++i) {
            const Contact& c = contacts[i];
            std::int32_t from[3] = {-2, -2, -rz}, to[3] = {2, 2, rz};
            if (rock) {
              const std::int32_t k[3] = {c.kx, c.ky, c.kz}, side[3] = {bsx, bsx, bsz};
              for (int a = 0; a < (rz == 0 ? 2 : 3); ++a) {
                const std::int32_t b0 = k[a] * side[a];
                from[a] = c.ba.lo[a] - 1 < b0 ? -1 : 0;
                to[a] = c.ba.hi[a] + 1 > b0 + side[a] - 1 ? 1 : 0;
              }
            }
            for (std::int32_t dz = from[2]; dz <= to[2]; ++dz) {
              for (std::int32_t dy = from[1]; dy <= to[1]; ++dy) {
                const std::size_t row = cell(c.kx, c.ky + dy, c.kz + dz);
                for (std::int32_t dx = from[0]; dx <= to[0]; ++dx) {
                  const std::uint32_t* const m1 = members.data() + start[row + dx + 1];
                  const std::uint32_t* m = std::upper_bound(
                      static_cast<const std::uint32_t*>(members.data()) + start[row + dx], m1,
                      static_cast<std::uint32_t>(i));
                  for (; m != m1; ++m) {
                    if (joined(c, contacts[*m]))
                      unite(i, *m);
                  }
                }
              }
            }
          }
        } else {
          bucket.clear();
          for (std::size_t i = g0; i < g1; ++i)
            bucket[key(contacts[i].kx, contacts[i].ky, contacts[i].kz)].push_back(
                static_cast<std::uint32_t>(i));
          for (std::size_t i = g0; i < g1; ++i) {
            const Contact& c = contacts[i];
            for (std::int32_t dz = -rz; dz <= rz; ++dz) {
              for (std::int32_t dy = -2; dy <= 2; ++dy) {
                for (std::int32_t dx = -2; dx <= 2; ++dx) {
                  const auto it = bucket.find(key(c.kx + dx, c.ky + dy, c.kz + dz));
                  if (it == bucket.end())
                    continue;
                  for (const std::uint32_t j : it->second) {
                    if (j > i && joined(c, contacts[j]))
                      unite(i, j);
                  }
                }
              }
            }
          }
        }
      }
      // One side pair per door.
      for (std::size_t i = g0; i < g1; ++i) {
        const Contact& c = contacts[i];
        const std::uint32_t root = find_c(static_cast<std::uint32_t>(i));
        std::uint32_t& side = side_of_root[root];
        if (side == RegionGraph::kNone) {
          side = static_cast<std::uint32_t>(g_.sides_.size());
          RegionGraph::Side sa;
          sa.region = c.a;
          sa.other = c.b;
          g_.sides_.push_back(sa);
          if (c.b != RegionGraph::kRock) {
            RegionGraph::Side sb;
            sb.region = c.b;
            sb.other = c.a;
            g_.sides_.push_back(sb);
          }
        }
        grow(g_.sides_[side].box, c.ba);
        if (c.b != RegionGraph::kRock)
          grow(g_.sides_[side + 1].box, c.bb);
      }
      t0 = t1;
    }
    adj_ = {};
    adj_box_ = {};
    adj_first_ = {};
    rock_ = {};
    // The blocks' entries: from pieces to their regions; a block whose pieces of a class lie in
    // several regions gets a region per cell (labels_).
    for (const Piece& p : pieces_) {
      bool outside = false;
      std::uint32_t& e = *entry(p.kx, p.ky, p.kz, p.cls, outside);
      if ((e & RegionGraph::kMixedBit) == 0)
        e = p.parent;
    }
    for (const Mixed& m : mixed_) {
      const Piece& p = pieces_[m.first];
      bool outside = false;
      std::uint32_t& e = *entry(p.kx, p.ky, p.kz, p.cls, outside);
      bool one = true;
      for (std::uint32_t q = m.first; q < m.first + m.count; ++q)
        one = one && pieces_[q].parent == p.parent;
      if (one) {
        e = p.parent;
        continue;
      }
      const CodeBlocks& blocks = layer_.code_blocks();
      const std::int32_t sx = 1 << blocks.bits_x(), sz = 1 << blocks.bits_z();
      e = RegionGraph::kMixedBit | static_cast<std::uint32_t>(g_.labels_.size());
      const std::size_t base = g_.labels_.size();
      g_.labels_.resize(base + static_cast<std::size_t>(sx) * sx * sz, RegionGraph::kNone);
      for (std::uint32_t q = m.first; q < m.first + m.count; ++q) {
        const Masks& mk = masks_[pieces_[q].masks];
        for (std::int32_t r = 0; r < sx * sz; ++r) {
          for (std::uint32_t bits = mk.row[r]; bits != 0; bits &= bits - 1)
            g_.labels_[base + static_cast<std::size_t>(r) * sx + std::countr_zero(bits)] =
                pieces_[q].parent;
        }
      }
    }

    for (std::uint32_t& e : g_.block_region_) {
      if (e == kRockEntry)
        e = RegionGraph::kRock;
    }
    pieces_ = {};
    masks_ = {};
    mixed_ = {};
    // Sides grouped by region; a side's partner is the one made with it.
    std::vector<RegionGraph::Side>& sides = g_.sides_;
    for (std::uint32_t k = 0; k < sides.size(); ++k) {
      if (sides[k].other != RegionGraph::kRock) {
        sides[k].partner = k + 1;
        sides[k + 1].partner = k;
        ++k;
      }
    }
    std::vector<std::uint32_t> order(sides.size());
    for (std::uint32_t k = 0; k < order.size(); ++k)
      order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return sides[a].region < sides[b].region;
    });
    std::vector<std::uint32_t> place(sides.size());
    for (std::uint32_t k = 0; k < order.size(); ++k)
      place[order[k]] = k;
    std::vector<RegionGraph::Side> sorted(sides.size());
    for (std::uint32_t k = 0; k < order.size(); ++k) {
      sorted[k] = sides[order[k]];
      if (sorted[k].partner != RegionGraph::kNone)
        sorted[k].partner = place[sorted[k].partner];
    }
    sides = std::move(sorted);
    for (std::uint32_t k = 0; k < sides.size(); ++k) {
      RegionGraph::Region& r = g_.regions_[sides[k].region];
      if (r.count == 0)
        r.first = k;
      ++r.count;
      RegionGraph::Side& sd = sides[k];
      sd.cross = 0.5 * (g_.regions_[sd.region].cmin + g_.regions_[sd.other].cmin);
      if (sd.other == RegionGraph::kRock)
        g_.rock_sides_.push_back(k);
    }
  }

  /// The rows of block (kx, ky, kz) for class cls (cells outside the window are blocked).
  void masks_of(std::int32_t kx, std::int32_t ky, std::int32_t kz, std::uint8_t cls,
                Masks& m) const {
    Masks unused;
    if (cls == RegionGraph::kLight)
      class_masks(kx, ky, kz, m, unused);
    else
      class_masks(kx, ky, kz, unused, m);
  }
  /// The rows of block (kx, ky, kz) for its light and its heavy cells, in one pass over its
  /// codes (cells outside the window are blocked).
  void class_masks(std::int32_t kx, std::int32_t ky, std::int32_t kz, Masks& light,
                   Masks& heavy) const {
    const CodeBlocks& blocks = layer_.code_blocks();
    const int bits_x = blocks.bits_x();
    const std::int32_t sx = 1 << bits_x, sz = 1 << blocks.bits_z();
    const std::int32_t rows = sx * sz;
    const std::size_t b = blocks.block_index(kx, ky, kz);
    const std::uint16_t* d = blocks.block_data(b);
    const std::uint8_t* cls = g_.code_class_.data();
    const std::int32_t x0 = kx * sx, y0 = ky * sx, z0 = kz * sz;
    const std::int32_t wx0 = layer_.ox(), wy0 = layer_.oy(), wz0 = layer_.oz();
    const std::int32_t wx1 = wx0 + layer_.size_x(), wy1 = wy0 + layer_.size_y(),
                       wz1 = wz0 + layer_.size_z();
    const bool inside =
        x0 >= wx0 && y0 >= wy0 && z0 >= wz0 && x0 + sx <= wx1 && y0 + sx <= wy1 && z0 + sz <= wz1;
    if (inside && blocks.uniform(b)) {
      const std::uint8_t c = cls[d[0]];
      const auto full = static_cast<std::uint16_t>((1u << sx) - 1u);
      std::fill(light.row, light.row + rows, c == RegionGraph::kLight ? full : std::uint16_t{0});
      std::fill(heavy.row, heavy.row + rows, c == RegionGraph::kHeavy ? full : std::uint16_t{0});
      return;
    }
    // Row r = ly + sx lz holds the cells at offsets r sx + lx (offset_of).
    for (std::int32_t r = 0; r < rows; ++r) {
      const std::int32_t y = y0 + (r & (sx - 1)), z = z0 + (r >> bits_x);
      std::uint32_t lb = 0, hb = 0;
      if (y >= wy0 && y < wy1 && z >= wz0 && z < wz1) {
        const std::uint16_t* codes = d + (static_cast<std::size_t>(r) << bits_x);
        const std::int32_t lx0 = std::max(0, wx0 - x0), lx1 = std::min(sx, wx1 - x0);
        for (std::int32_t lx = lx0; lx < lx1; ++lx) {
          const std::uint8_t c = cls[codes[lx]];
          lb |= static_cast<std::uint32_t>(c == RegionGraph::kLight) << lx;
          hb |= static_cast<std::uint32_t>(c == RegionGraph::kHeavy) << lx;
        }
      }
      light.row[r] = static_cast<std::uint16_t>(lb);
      heavy.row[r] = static_cast<std::uint16_t>(hb);
    }
    std::fill(light.row + rows, std::end(light.row), std::uint16_t{0});
    std::fill(heavy.row + rows, std::end(heavy.row), std::uint16_t{0});
  }
  /// The box of the cells of `a` (piece p's block) with a neighbour among the cells of `b`, the
  /// block at offset (dx, dy, dz) from it (26- or 8-adjacency).
  [[nodiscard]] RegionGraph::Box touching(const Masks& a, const Piece& p, const Masks& b,
                                          std::int32_t dx, std::int32_t dy, std::int32_t dz) const {
    const CodeBlocks& blocks = layer_.code_blocks();
    const std::int32_t sx = 1 << blocks.bits_x(), sz = 1 << blocks.bits_z();
    const std::uint32_t full = (1u << sx) - 1u;
    const std::int32_t x0 = p.kx * sx, y0 = p.ky * sx, z0 = p.kz * sz;
    const std::int32_t rz = sz == 1 ? 0 : 1;
    RegionGraph::Box out;
    if (dx != 0 && dy == 0 && dz == 0) {
      // Across a face along x only a's column facing b (x = sx - 1, or 0) and b's facing it
      // count: as planes of one bit per row r = ly + sx lz, b's dilated by a row in y and z.
      const std::int32_t rows = sx * sz;
      const int xa = dx > 0 ? sx - 1 : 0, xb = dx > 0 ? 0 : sx - 1;
      std::uint64_t pa = 0, pb = 0;
      for (std::int32_t r = 0; r < rows; ++r) {
        pa |= static_cast<std::uint64_t>((a.row[r] >> xa) & 1u) << r;
        pb |= static_cast<std::uint64_t>((b.row[r] >> xb) & 1u) << r;
      }
      if (pa == 0 || pb == 0)
        return out;
      std::uint64_t first_y = 0;  // the rows with ly = 0
      for (std::int32_t lz = 0; lz < sz; ++lz)
        first_y |= std::uint64_t{1} << (sx * lz);
      const std::uint64_t last_y = first_y << (sx - 1);
      std::uint64_t near_b = pb | ((pb << 1) & ~first_y) | ((pb >> 1) & ~last_y);
      if (rz != 0)
        near_b |= (near_b << sx) | (near_b >> sx);
      const int bits_x = blocks.bits_x();
      for (std::uint64_t t = pa & near_b; t != 0; t &= t - 1) {
        const int r = std::countr_zero(t);
        out.add(x0 + xa, x0 + xa, y0 + (r & (sx - 1)), z0 + (r >> bits_x));
      }
      return out;
    }
    // Only the rows on the side facing the other block can touch it.
    const std::int32_t y0r = dy > 0 ? sx - 1 : 0, y1r = dy < 0 ? 0 : sx - 1;
    const std::int32_t z0r = dz > 0 ? sz - 1 : 0, z1r = dz < 0 ? 0 : sz - 1;
    for (std::int32_t lz = z0r; lz <= z1r; ++lz) {
      for (std::int32_t ly = y0r; ly <= y1r; ++ly) {
        const std::uint32_t ma = a.row[ly + sx * lz];
        if (ma == 0)
          continue;
        std::uint32_t t = 0;
        for (std::int32_t ez = -rz; ez <= rz; ++ez) {
          for (std::int32_t ey = -1; ey <= 1; ++ey) {
            const std::int32_t by = ly + ey - dy * sx, bz = lz + ez - dz * sz;
            if (by < 0 || by >= sx || bz < 0 || bz >= sz)
              continue;
            const std::uint32_t mb = b.row[by + sx * bz];
            if (dx == 0)
              t |= ma & (mb | (mb << 1) | (mb >> 1)) & full;
            else if (dx > 0)
              t |= (mb & 1u) != 0 ? ma & (1u << (sx - 1)) : 0u;
            else
              t |= (mb >> (sx - 1)) & 1u ? ma & 1u : 0u;
          }
        }
        if (t != 0)
          out.add(x0 + std::countr_zero(t), x0 + 31 - std::countl_zero(t), y0 + ly, z0 + lz);
      }
    }
    return out;
  }

  RegionGraph& g_;
  const CostLayer& layer_;
  std::vector<Piece> pieces_;
  std::vector<Masks> masks_;  // the cells of the pieces of blocks that are not one piece
  std::vector<std::uint32_t> adj_, adj_first_;                    // see adjacency()
  std::vector<RegionGraph::Box> adj_box_;                         // see adjacency()
  std::vector<std::pair<std::uint32_t, RegionGraph::Box>> rock_;  // see adjacency()
  struct Mixed {
    std::uint32_t first, count;  // the pieces of one class of one block
  };
  std::vector<Mixed> mixed_;
};

void RegionGraph::build(const CostLayer& layer) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t version = version_, builds = builds_;
  *this = RegionGraph{};
  version_ = version;
  builds_ = builds + 1;
  RegionGraphBuilder(*this, layer).build();
  build_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::uint64_t RegionGraph::build_work(const CostLayer& layer) {
  const CodeBlocks& blocks = layer.code_blocks();
  const std::uint64_t per_block = layer.pad_z() == 0 ? 64 : 32;
  return per_block * blocks.own_blocks() + blocks.block_count() / 64;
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
  settled_ = 0;
  const std::uint16_t code = layer.code_at(x, y, z);
  source_region_ = graph.region_at(x, y, z, code);
  if (source_region_ == RegionGraph::kNone)
    return;  // a blocked source: no bound (h is the other terms)
  const std::vector<RegionGraph::Side>& sides = graph.sides();
  const std::vector<RegionGraph::Region>& regions = graph.regions();
  // Nodes: arrive(k) = k (D of side k, reached by a move from its partner), depart(k) = n + k
  // (a lower bound on reaching side k's cells to leave by it), the hub = 2 n.
  const auto n = static_cast<std::uint32_t>(sides.size());
  const std::uint32_t hub = 2 * n;
  dist_.assign(n, kInf);
  std::vector<double> depart(n, kInf);
  hub_ = kInf;
  settled_ = 0;
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> heap;
  const auto relax = [&](std::uint32_t node, double d) {
    double& cur = node == hub ? hub_ : node < n ? dist_[node] : depart[node - n];
    if (d < cur) {
      cur = d;
      heap.emplace(d, node);
    }
  };
  if (source_region_ == RegionGraph::kRock) {
    relax(hub, 0.0);
  } else {
    const RegionGraph::Region& r0 = regions[source_region_];
    for (std::uint32_t k = r0.first; k < r0.first + r0.count; ++k)
      relax(n + k, r0.cmin * point_gap(sides[k].box, x, y, z));
  }
  std::vector<std::uint8_t> done(2 * static_cast<std::size_t>(n) + 1, 0);
  while (!heap.empty()) {
    const auto [d, node] = heap.top();
    heap.pop();
    if (done[node])
      continue;
    done[node] = 1;
    ++settled_;
    if (node == hub) {
      for (const std::uint32_t k : graph.rock_sides())
        relax(k, d + sides[k].cross);
    } else if (node < n) {
      // Arrived in the region by side `node`: to every side of it (itself too, a U-turn).
      const RegionGraph::Side& s = sides[node];
      const RegionGraph::Region& r = regions[s.region];
      for (std::uint32_t k = r.first; k < r.first + r.count; ++k) {
        if (!done[n + k])
          relax(n + k, d + r.cmin * box_gap(s.box, sides[k].box));
      }
    } else {
      const RegionGraph::Side& s = sides[node - n];
      relax(s.partner == RegionGraph::kNone ? hub : s.partner, d + s.cross);
    }
  }
  // Each region's sides in order of D, and the largest finite value of h: in region R at most
  // the least D of its sides plus cmin(R) times the diameter of R's box.
  order_.resize(sides.size());
  max_value_ = hub_ < kInf ? hub_ : 0.0;
  for (std::uint32_t ri = 1; ri < regions.size(); ++ri) {
    const RegionGraph::Region& r = regions[ri];
    auto* first = order_.data() + r.first;
    for (std::uint32_t k = 0; k < r.count; ++k)
      first[k] = r.first + k;
    std::sort(first, first + r.count,
              [&](std::uint32_t a, std::uint32_t b) { return dist_[a] < dist_[b]; });
    const double least = ri == source_region_ ? 0.0 : r.count > 0 ? dist_[first[0]] : kInf;
    if (least < kInf) {
      const double diameter = octile_distance(r.box.hi[0] - r.box.lo[0], r.box.hi[1] - r.box.lo[1],
                                              r.box.hi[2] - r.box.lo[2]);
      max_value_ = std::max(max_value_, least + r.cmin * diameter);
    }
  }
  active_ = true;
}

double RegionBound::at(const CostLayer& layer, std::int32_t x, std::int32_t y, std::int32_t z,
                       std::uint16_t code) const {
  return std::min(uncapped(layer, x, y, z, code), max_value_);
}

double RegionBound::uncapped(const CostLayer& layer, std::int32_t x, std::int32_t y, std::int32_t z,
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
