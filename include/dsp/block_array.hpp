// A box of values held in fixed-size blocks, allocated only where the values are not uniform:
// the storage of the occupancy grid and of the planner's cost layer.
//
// The box is cut into blocks of 8 x 8 x 8 cells (3D) or 16 x 16 cells (2D, a box one cell high),
// aligned with the box's corner. A table holds one 32-bit slot number per block; a slot is a
// block of values in one pool. Uniform blocks share a slot: a fresh box refers every block to
// one shared slot holding the fill value everywhere, and a block gets a slot of its own (copy on
// write) only when a different value is written into it. So a mine that is 98% unknown rock holds
// its unknown blocks as one slot, and reads need no branch on whether a block is shared:
// value = pool[slot * block_cells + offset in the block].
//
// Why blocks of 8^3: a block must be small so that a thin tunnel does not allocate much rock
// around it (a drift 26 cells across covers 4 or 5 blocks a side), and large so that the table
// stays small (4 bytes per 512 cells, 59 MB for the 7.5 G cells of a 0.1 m mine) and most of a
// search's reads of a vertex's 3 x 3 x 3 neighbourhood fall in one block. 2D maps use 16 x 16 for
// the same reasons. docs/design/block-storage.md ("Block size") measures the choice against 4^3
// and 16^3.
//
// Slots are never freed while the array lives: a block that becomes uniform again keeps its own
// slot until the array is rebuilt (reset, assign).
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

// The block sides, as powers of two: 8 x 8 x 8 in 3D, 16 x 16 in 2D. Configurable at build time
// (CMake DSP_BLOCK_BITS_3D / DSP_BLOCK_BITS_2D, for measuring other sizes:
// docs/design/block-storage.md, "Block size"); everything that depends on the block shape reads
// these.
#ifndef DSP_BLOCK_BITS_3D
#define DSP_BLOCK_BITS_3D 3
#endif
#ifndef DSP_BLOCK_BITS_2D
#define DSP_BLOCK_BITS_2D 4
#endif

namespace dsp {

/// log2 of a block's side in a 3D box (blocks of side^3 cells).
inline constexpr int kBlockBits3d = DSP_BLOCK_BITS_3D;
/// log2 of a block's side in a 2D box (blocks of side^2 cells, one cell high).
inline constexpr int kBlockBits2d = DSP_BLOCK_BITS_2D;
static_assert(kBlockBits3d >= 1 && kBlockBits3d <= 5 && kBlockBits2d >= 1 && kBlockBits2d <= 7,
              "block sides from 2 to 32 cells (3D) or 128 (2D)");
/// A block's side in cells along x and y (and z in 3D).
[[nodiscard]] constexpr std::int32_t block_side(bool is_2d) {
  return std::int32_t{1} << (is_2d ? kBlockBits2d : kBlockBits3d);
}

namespace detail {
/// Asks the system to back [p, p + bytes) with transparent huge pages where it grants them on
/// request (Linux, THP mode "madvise"); nothing elsewhere. A pool that grows to tens of MB is
/// otherwise touched 4 KiB at a time, which on the project's virtual machine is most of a first
/// read's time (src/grid.cpp).
void advise_huge_pages(void* p, std::size_t bytes);
}  // namespace detail

template <class T>
class BlockArray {
 public:
  /// A box of sx x sy x sz cells, every value `fill`. 2D (blocks of 16 x 16 x 1) when sz == 1.
  void reset(std::int32_t sx, std::int32_t sy, std::int32_t sz, T fill) {
    shape(sx, sy, sz);
    pool_ = std::vector<T>(cells_, fill);
    shared_ = std::vector<std::uint8_t>(1, 1);
    shared_slot_.assign(1, 0);
    shared_value_.assign(1, fill);
    table_ = std::vector<std::uint32_t>(block_count(), 0);  // a smaller box releases the rest
  }
  /// A box of sx x sy x sz cells whose values are `dense` in linear order
  /// (x + sx * (y + sy * z)); uniform blocks share a slot. The cells of an edge block beyond
  /// the box hold the value of its first cell.
  void assign(const T* dense, std::int32_t sx, std::int32_t sy, std::int32_t sz) {
    shape(sx, sy, sz);
    pool_.clear();
    pool_.shrink_to_fit();
    shared_.clear();
    shared_slot_.clear();
    shared_value_.clear();
    table_ = std::vector<std::uint32_t>(block_count(), 0);
    std::vector<T> block(cells_);
    const std::int32_t wx = 1 << bx_, wy = 1 << by_, wz = 1 << bz_;
    for (std::int32_t kz = 0; kz < nbz_; ++kz) {
      for (std::int32_t ky = 0; ky < nby_; ++ky) {
        for (std::int32_t kx = 0; kx < nbx_; ++kx) {
          const std::int32_t x0 = kx * wx, y0 = ky * wy, z0 = kz * wz;
          const T first = dense[linear(x0, y0, z0)];
          bool uniform = true;
          std::fill(block.begin(), block.end(), first);
          for (std::int32_t z = z0; z < std::min(sz, z0 + wz); ++z) {
            for (std::int32_t y = y0; y < std::min(sy, y0 + wy); ++y) {
              const T* row = dense + linear(0, y, z);
              for (std::int32_t x = x0; x < std::min(sx, x0 + wx); ++x) {
                const T v = row[x];
                block[offset_of(x, y, z)] = v;
                uniform = uniform && v == first;
              }
            }
          }
          const std::size_t b = block_index(kx, ky, kz);
          if (uniform) {
            table_[b] = shared_slot(first);
          } else {
            table_[b] = new_slot(0, first);
            std::copy(block.begin(), block.end(),
                      pool_.begin() + static_cast<std::ptrdiff_t>(table_[b] * cells_));
          }
        }
      }
    }
  }

  // ---- the geometry of blocks ----
  [[nodiscard]] std::int32_t size_x() const { return sx_; }
  [[nodiscard]] std::int32_t size_y() const { return sy_; }
  [[nodiscard]] std::int32_t size_z() const { return sz_; }
  [[nodiscard]] int bits_x() const { return bx_; }
  [[nodiscard]] int bits_y() const { return by_; }
  [[nodiscard]] int bits_z() const { return bz_; }
  [[nodiscard]] std::int32_t blocks_x() const { return nbx_; }
  [[nodiscard]] std::int32_t blocks_y() const { return nby_; }
  [[nodiscard]] std::int32_t blocks_z() const { return nbz_; }
  [[nodiscard]] std::size_t block_cells() const { return cells_; }
  /// The bytes of the block table of a box of sx x sy x sz cells (4 per block), without making
  /// it: what a box costs before any of its blocks has storage of its own.
  [[nodiscard]] static std::uint64_t table_bytes(std::int64_t sx, std::int64_t sy,
                                                 std::int64_t sz) {
    const int b = sz == 1 ? kBlockBits2d : kBlockBits3d, bz = sz == 1 ? 0 : kBlockBits3d;
    const auto blocks = [](std::int64_t n, int bits) {
      return static_cast<std::uint64_t>((n + (std::int64_t{1} << bits) - 1) >> bits);
    };
    return blocks(sx, b) * blocks(sy, b) * blocks(sz, bz) * sizeof(std::uint32_t);
  }
  [[nodiscard]] std::size_t block_count() const {
    return static_cast<std::size_t>(nbx_) * static_cast<std::size_t>(nby_) *
           static_cast<std::size_t>(nbz_);
  }
  /// The block at block coordinates (kx, ky, kz).
  [[nodiscard]] std::size_t block_index(std::int32_t kx, std::int32_t ky, std::int32_t kz) const {
    return static_cast<std::size_t>(kx) +
           static_cast<std::size_t>(nbx_) *
               (static_cast<std::size_t>(ky) + static_cast<std::size_t>(nby_) * kz);
  }
  /// The block of cell (x, y, z).
  [[nodiscard]] std::size_t block_of(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return block_index(x >> bx_, y >> by_, z >> bz_);
  }
  /// The offset of cell (x, y, z) in its block.
  [[nodiscard]] std::size_t offset_of(std::int32_t x, std::int32_t y, std::int32_t z) const {
    const std::int32_t mx = (1 << bx_) - 1, my = (1 << by_) - 1, mz = (1 << bz_) - 1;
    return static_cast<std::size_t>((x & mx) | ((y & my) << bx_) | ((z & mz) << (bx_ + by_)));
  }
  /// The values of block b (block_cells() of them, by offset_of). Valid until the next write.
  [[nodiscard]] const T* block_data(std::size_t b) const {
    return pool_.data() + static_cast<std::size_t>(table_[b]) * cells_;
  }
  /// The table (a slot per block, block_index order) and the pool (slot s at s * block_cells()),
  /// for readers that compute many blocks at once. Valid until the next write.
  [[nodiscard]] const std::uint32_t* table() const { return table_.data(); }
  [[nodiscard]] const T* pool() const { return pool_.data(); }
  /// Whether block b shares its slot: every value of it is block_data(b)[0].
  [[nodiscard]] bool uniform(std::size_t b) const { return shared_[table_[b]] != 0; }

  // ---- values ----
  /// Precondition: 0 <= x < size_x(), 0 <= y < size_y(), 0 <= z < size_z().
  [[nodiscard]] T get(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return block_data(block_of(x, y, z))[offset_of(x, y, z)];
  }
  void set(std::int32_t x, std::int32_t y, std::int32_t z, T value) {
    const std::size_t b = block_of(x, y, z);
    std::uint32_t slot = table_[b];
    const std::size_t off = offset_of(x, y, z);
    if (shared_[slot] != 0) {
      if (pool_[static_cast<std::size_t>(slot) * cells_ + off] == value)
        return;
      slot = own_slot(b);
    }
    pool_[static_cast<std::size_t>(slot) * cells_ + off] = value;
  }
  /// Sets every cell of the box [x0, x1] x [y0, y1] x [z0, z1] (inclusive, inside the array):
  /// blocks it covers whole become uniform, the others are written cell by cell.
  void fill_box(std::int32_t x0, std::int32_t y0, std::int32_t z0, std::int32_t x1, std::int32_t y1,
                std::int32_t z1, T value) {
    const std::int32_t wx = 1 << bx_, wy = 1 << by_, wz = 1 << bz_;
    if ((x0 >> bx_) == (x1 >> bx_) && (y0 >> by_) == (y1 >> by_) && (z0 >> bz_) == (z1 >> bz_) &&
        (x1 - x0 + 1 < wx || y1 - y0 + 1 < wy || z1 - z0 + 1 < wz)) {
      // A small box inside one block (most leaves of an octree): no walk over blocks.
      fill_part(block_of(x0, y0, z0), x0, y0, z0, x1, y1, z1, value);
      return;
    }
    for (std::int32_t kz = z0 >> bz_; kz <= z1 >> bz_; ++kz) {
      for (std::int32_t ky = y0 >> by_; ky <= y1 >> by_; ++ky) {
        for (std::int32_t kx = x0 >> bx_; kx <= x1 >> bx_; ++kx) {
          const std::int32_t ax = std::max(x0, kx * wx), bx = std::min(x1, kx * wx + wx - 1);
          const std::int32_t ay = std::max(y0, ky * wy), by = std::min(y1, ky * wy + wy - 1);
          const std::int32_t az = std::max(z0, kz * wz), bz = std::min(z1, kz * wz + wz - 1);
          if (bx - ax + 1 == wx && by - ay + 1 == wy && bz - az + 1 == wz) {
            table_[block_index(kx, ky, kz)] = shared_slot(value);
            continue;
          }
          fill_part(block_index(kx, ky, kz), ax, ay, az, bx, by, bz, value);
        }
      }
    }
  }
  /// Makes every block of the block box [kx0, kx1] x [ky0, ky1] x [kz0, kz1] uniform with
  /// `value` (their own slots, if any, stay allocated but unused).
  void fill_blocks(std::int32_t kx0, std::int32_t ky0, std::int32_t kz0, std::int32_t kx1,
                   std::int32_t ky1, std::int32_t kz1, T value) {
    const std::uint32_t slot = shared_slot(value);
    for (std::int32_t z = kz0; z <= kz1; ++z) {
      for (std::int32_t y = ky0; y <= ky1; ++y) {
        for (std::int32_t x = kx0; x <= kx1; ++x)
          table_[block_index(x, y, z)] = slot;
      }
    }
  }
  /// Writes a brick of one block's shape, whose minimum corner (x0, y0, z0) need not be aligned
  /// with the blocks and may lie outside the box: `brick` holds block_cells() values, the value
  /// of cell (x0 + dx, y0 + dy, z0 + dz) at the offset offset_of(dx, dy, dz); its cells outside
  /// the box are not written. The same as set() of each of its cells inside the box (a shared
  /// block keeps its slot when the brick writes only the value it holds into it), at the cost of
  /// at most 8 block lookups: the OctoMap reader writes the leaves of a tree node of one block's
  /// size this way, whose corner is aligned with the tree's keys, not with the box's.
  void paste_brick(std::int32_t x0, std::int32_t y0, std::int32_t z0, const T* brick) {
    if constexpr (sizeof(T) == 1) {
      if (bx_ == 3 && by_ == 3 && bz_ == 3) {
        paste_brick_rows(x0, y0, z0, brick);
        return;
      }
    }
    for (std::int32_t dz = 0; dz < (1 << bz_); ++dz) {
      for (std::int32_t dy = 0; dy < (1 << by_); ++dy) {
        for (std::int32_t dx = 0; dx < (1 << bx_); ++dx) {
          const std::int32_t x = x0 + dx, y = y0 + dy, z = z0 + dz;
          if (x >= 0 && x < sx_ && y >= 0 && y < sy_ && z >= 0 && z < sz_)
            set(x, y, z, brick[offset_of(dx, dy, dz)]);
        }
      }
    }
  }
  /// This array placed in a larger box of sx x sy x sz cells (the same block shape: 2D stays
  /// 2D), its cell (x, y, z) becoming cell (x + kx0 * wx, y + ky0 * wy, z + kz0 * wz) of the new
  /// box for the block widths w, every other cell `fill`. Uniform blocks stay shared and a block
  /// of its own is copied whole, so the work follows the blocks, not the cells; the cells of an
  /// edge block beyond this box become `fill`. Precondition: block offsets >= 0 and the placed
  /// box inside the new one.
  [[nodiscard]] BlockArray embedded(std::int32_t sx, std::int32_t sy, std::int32_t sz,
                                    std::int32_t kx0, std::int32_t ky0, std::int32_t kz0,
                                    T fill) const {
    BlockArray out;
    out.reset(sx, sy, sz, fill);
    const std::int32_t wx = 1 << bx_, wy = 1 << by_, wz = 1 << bz_;
    const auto edge = [&](std::int32_t kx, std::int32_t ky, std::int32_t kz) {
      return (kx + 1) * wx > sx_ || (ky + 1) * wy > sy_ || (kz + 1) * wz > sz_;
    };
    std::size_t own = own_blocks();
    own += static_cast<std::size_t>(nby_) * nbz_ + static_cast<std::size_t>(nbx_) * nbz_ +
           static_cast<std::size_t>(nbx_) * nby_;  // at most this many edge blocks more
    out.reserve(own);
    for (std::int32_t kz = 0; kz < nbz_; ++kz) {
      for (std::int32_t ky = 0; ky < nby_; ++ky) {
        for (std::int32_t kx = 0; kx < nbx_; ++kx) {
          const std::size_t b = block_index(kx, ky, kz);
          const std::size_t ob = out.block_index(kx + kx0, ky + ky0, kz + kz0);
          const T* src = block_data(b);
          const bool at_edge = edge(kx, ky, kz);
          if (uniform(b) && (!at_edge || src[0] == fill)) {
            out.table_[ob] = out.shared_slot(src[0]);
            continue;
          }
          const std::uint32_t slot = out.new_slot(0, fill);
          T* dst = out.pool_.data() + static_cast<std::size_t>(slot) * cells_;
          if (!at_edge) {
            std::copy(src, src + cells_, dst);
          } else {
            for (std::int32_t z = kz * wz; z < std::min(sz_, (kz + 1) * wz); ++z) {
              for (std::int32_t y = ky * wy; y < std::min(sy_, (ky + 1) * wy); ++y) {
                for (std::int32_t x = kx * wx; x < std::min(sx_, (kx + 1) * wx); ++x)
                  dst[offset_of(x, y, z)] = src[offset_of(x, y, z)];
              }
            }
          }
          out.table_[ob] = slot;
        }
      }
    }
    return out;
  }
  /// Copies the n values of the row (x0 .. x0 + n - 1, y, z) to out. Precondition: inside.
  void read_row(std::int32_t x0, std::int32_t y, std::int32_t z, std::int32_t n, T* out) const {
    const std::int32_t wx = 1 << bx_;
    std::int32_t x = x0;
    const std::int32_t end = x0 + n;
    while (x < end) {
      const std::int32_t stop = std::min(end, ((x >> bx_) + 1) * wx);
      const T* data = block_data(block_of(x, y, z)) + offset_of(x, y, z);
      std::copy(data, data + (stop - x), out);
      out += stop - x;
      x = stop;
    }
  }
  /// Room for `blocks` more blocks of their own without reallocating the pool, and as many
  /// again: a bulk fill (a map read, a cost layer built) reserves what it will write, and the
  /// edits after it (a boulder in a drift gives its blocks slots of their own) then do not move a
  /// pool filled to that bound (the 0.2 m mine's 19.6 MB grid pool was copied into a new buffer
  /// for the first boulder of `dsp plan --updates`: 33 ms of page faults for 125 cells). The
  /// headroom is address space until written.
  void reserve(std::size_t blocks) {
    const std::size_t need = pool_.size() + blocks * cells_;
    if (need > pool_.capacity())
      grow_pool(need + blocks * cells_);
  }
  /// Whether pred holds for every stored value (including cells of edge blocks beyond the box).
  template <class Pred>
  [[nodiscard]] bool all_stored(Pred pred) const {
    return std::all_of(pool_.begin(), pool_.end(), pred);
  }

  // ---- accounting ----
  /// Blocks with a slot of their own.
  [[nodiscard]] std::size_t own_blocks() const {
    return pool_.size() / cells_ - shared_slot_.size();
  }
  [[nodiscard]] std::size_t memory_bytes() const {
    // The pool's used part: its capacity beyond is address space that no value was written to.
    return table_.capacity() * sizeof(std::uint32_t) + pool_.size() * sizeof(T) +
           shared_.capacity();
  }

 private:
  void shape(std::int32_t sx, std::int32_t sy, std::int32_t sz) {
    bx_ = sz == 1 ? kBlockBits2d : kBlockBits3d;
    by_ = bx_;
    bz_ = sz == 1 ? 0 : kBlockBits3d;
    sx_ = sx;
    sy_ = sy;
    sz_ = sz;
    nbx_ = (sx + (1 << bx_) - 1) >> bx_;
    nby_ = (sy + (1 << by_) - 1) >> by_;
    nbz_ = (sz + (1 << bz_) - 1) >> bz_;
    cells_ = std::size_t{1} << (bx_ + by_ + bz_);
  }
  [[nodiscard]] std::size_t linear(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(sx_) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(sy_) * z);
  }
  /// Sets the cells [x0, x1] x [y0, y1] x [z0, z1] of block b to value, through a slot of its own
  /// (none needed when the block is uniform with the value).
  void fill_part(std::size_t b, std::int32_t x0, std::int32_t y0, std::int32_t z0, std::int32_t x1,
                 std::int32_t y1, std::int32_t z1, T value) {
    std::uint32_t slot = table_[b];
    if (shared_[slot] != 0) {
      if (pool_[static_cast<std::size_t>(slot) * cells_] == value)
        return;
      slot = own_slot(b);
    }
    T* data = pool_.data() + static_cast<std::size_t>(slot) * cells_;
    if constexpr (sizeof(T) == 1) {
      if (bx_ == 3) {
        // A row of the block is one 64-bit word: a masked write instead of a fill of a few bytes.
        const int lo = x0 & 7, n = x1 - x0 + 1;
        const std::uint64_t m = (n == 8 ? ~0ull : (1ull << (8 * n)) - 1) << (8 * lo);
        const std::uint64_t v = (kOnes * static_cast<std::uint8_t>(value)) & m;
        T* layer = data + offset_of(0, y0, z0);
        for (std::int32_t z = z0; z <= z1; ++z, layer += 64) {
          T* row = layer;
          for (std::int32_t y = y0; y <= y1; ++y, row += 8) {
            std::uint64_t w = 0;
            std::memcpy(&w, row, 8);
            w = (w & ~m) | v;
            std::memcpy(row, &w, 8);
          }
        }
        return;
      }
    }
    for (std::int32_t z = z0; z <= z1; ++z) {
      for (std::int32_t y = y0; y <= y1; ++y) {
        T* row = data + offset_of(x0, y, z);
        std::fill(row, row + (x1 - x0 + 1), value);
      }
    }
  }
  /// paste_brick() for 1-byte values in blocks of 8 x 8 x 8: a block row is 8 values, one 64-bit
  /// word, and the brick's row r = dy + 8 dz falls into the rows of at most two blocks along x,
  /// shifted. Per block of the (up to) 2 x 2 x 2 the brick overlaps: whether a shared block must
  /// get a slot of its own, then a masked write of each of its rows the brick covers.
  void paste_brick_rows(std::int32_t x0, std::int32_t y0, std::int32_t z0, const T* brick) {
    std::uint64_t words[64];
    std::memcpy(words, brick, sizeof words);
    const std::int32_t kx0 = x0 >> 3, ky0 = y0 >> 3, kz0 = z0 >> 3;  // floor, also below 0
    const int shift = 8 * (x0 & 7);  // bits: brick byte dx is byte dx + (x0 & 7) of block kx0's
    for (int h = 0; h < (shift != 0 ? 2 : 1); ++h) {
      const std::int32_t kx = kx0 + h;
      if (kx < 0 || kx >= nbx_)
        continue;
      // A brick row w lands in block column kx as w << shift (h = 0) or w >> (64 - shift), into
      // the bytes of `mask` (those of the brick, inside the box).
      const int left = h == 0 ? shift : 0;
      const int right = h == 0 ? 0 : 64 - shift;
      const std::int32_t inside = std::min(8, sx_ - kx * 8);
      const std::uint64_t mask =
          (inside >= 8 ? ~0ull : (1ull << (8 * inside)) - 1) & (~0ull << left >> right);
      for (std::int32_t kz = std::max(kz0, 0); kz <= std::min(kz0 + 1, nbz_ - 1); ++kz) {
        // The brick's layers and rows in block (kx, ky, kz) and inside the box.
        const std::int32_t dz0 = std::max(kz * 8 - z0, 0);
        const std::int32_t dz1 = std::min({7, kz * 8 + 7 - z0, sz_ - 1 - z0});
        for (std::int32_t ky = std::max(ky0, 0); ky <= std::min(ky0 + 1, nby_ - 1); ++ky) {
          const std::int32_t dy0 = std::max(ky * 8 - y0, 0);
          const std::int32_t dy1 = std::min({7, ky * 8 + 7 - y0, sy_ - 1 - y0});
          if (dz0 > dz1 || dy0 > dy1)
            continue;
          const std::size_t b = block_index(kx, ky, kz);
          std::uint32_t slot = table_[b];
          if (shared_[slot] != 0) {
            // Only the value the shared block holds: it stays shared.
            const std::uint64_t value_word =
                kOnes * static_cast<std::uint8_t>(pool_[std::size_t{slot} * cells_]);
            std::uint64_t differ = 0;
            for (std::int32_t dz = dz0; dz <= dz1; ++dz) {
              for (std::int32_t dy = dy0; dy <= dy1; ++dy)
                differ |= ((words[8 * dz + dy] << left >> right) ^ value_word) & mask;
            }
            if (differ == 0)
              continue;
            slot = own_slot(b);
          }
          // Brick row r is row r + delta of the block.
          const std::ptrdiff_t delta = (y0 - ky * 8) + 8 * (z0 - kz * 8);
          auto* data = reinterpret_cast<unsigned char*>(pool_.data() + std::size_t{slot} * cells_);
          for (std::int32_t dz = dz0; dz <= dz1; ++dz) {
            for (std::int32_t dy = dy0; dy <= dy1; ++dy) {
              const int r = 8 * dz + dy;
              unsigned char* row = data + 8 * (r + delta);
              std::uint64_t old = 0;
              std::memcpy(&old, row, 8);
              old = (old & ~mask) | ((words[r] << left >> right) & mask);
              std::memcpy(row, &old, 8);
            }
          }
        }
      }
    }
  }
  static constexpr std::uint64_t kOnes = 0x0101010101010101ull;
  /// Moves the pool to a buffer of `capacity` values, huge pages asked for before the first
  /// value is written into it (a reserve() would copy the old values in first).
  void grow_pool(std::size_t capacity) {
    std::vector<T> bigger;
    bigger.reserve(capacity);
    detail::advise_huge_pages(bigger.data(), bigger.capacity() * sizeof(T));
    bigger.insert(bigger.end(), pool_.begin(), pool_.end());
    pool_.swap(bigger);
  }
  /// A slot at the pool's end, every value `fill` (written once: no zeroing first).
  std::uint32_t new_slot(std::uint8_t shared, T fill) {
    const auto slot = static_cast<std::uint32_t>(pool_.size() / cells_);
    if (pool_.size() + cells_ > pool_.capacity()) {
      // Doubling, as the vector would, with huge pages asked for the new buffer.
      // At least 4 MiB: address space only until written (and then in huge pages), where
      // growing from one block would touch the memory of every buffer on the way in 4 KiB pages.
      grow_pool(std::max(
          {2 * pool_.capacity(), pool_.size() + cells_, (std::size_t{4} << 20) / sizeof(T)}));
    }
    pool_.insert(pool_.end(), cells_, fill);
    shared_.push_back(shared);
    return slot;
  }
  /// Gives block b, whose slot is shared (uniform), a slot of its own holding the same values.
  std::uint32_t own_slot(std::size_t b) {
    const std::uint32_t slot = new_slot(0, pool_[static_cast<std::size_t>(table_[b]) * cells_]);
    table_[b] = slot;
    return slot;
  }
  std::uint32_t shared_slot(T value) {
    for (std::size_t i = 0; i < shared_value_.size(); ++i) {
      if (shared_value_[i] == value)
        return shared_slot_[i];
    }
    const std::uint32_t slot = new_slot(1, value);
    shared_slot_.push_back(slot);
    shared_value_.push_back(value);
    return slot;
  }

  int bx_ = 3, by_ = 3, bz_ = 3;  // log2 of the block's sizes
  std::int32_t sx_ = 0, sy_ = 0, sz_ = 0;
  std::int32_t nbx_ = 0, nby_ = 0, nbz_ = 0;
  std::size_t cells_ = 512;
  std::vector<std::uint32_t> table_;        // slot of every block
  std::vector<T> pool_;                     // slot s: values [s * cells_, (s + 1) * cells_)
  std::vector<std::uint8_t> shared_;        // by slot: 1 for a shared uniform slot (copy on write)
  std::vector<std::uint32_t> shared_slot_;  // the shared slots and their values
  std::vector<T> shared_value_;
};

}  // namespace dsp
