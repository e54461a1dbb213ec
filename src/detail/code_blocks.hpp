// The cost layer's storage: 16-bit codes of a box of cells, held in fixed-size blocks that are
// allocated only where the codes are not uniform (issue 19).
//
// The box is cut into blocks of 8 x 8 x 8 cells (3D) or 16 x 16 cells (2D), aligned with the
// box's corner. A table holds one 32-bit slot number per block; a slot is a block of codes in
// one pool. Uniform blocks share a slot: the first write of one code into an untouched box makes
// every block refer to one shared slot holding that code everywhere, and a block gets a slot of
// its own (copy on write) only when a code different from the shared one is written into it. So
// a mine that is 98% unknown rock holds its unknown blocks as one slot, and reads need no branch
// on whether a block is shared: code = pool[slot * block_cells + offset in the block].
//
// Why blocks of 8^3: a block must be small so that a thin tunnel does not allocate much rock
// around it (a drift 26 cells across covers 4 or 5 blocks a side), and large so that the table
// stays small (4 bytes per 512 cells, 59 MB for the 7.5 G cells of a 0.1 m mine) and most of a
// search's reads of a vertex's 3 x 3 x 3 neighbourhood fall in one block (6^3 / 8^3 = 42% of the
// cells of a block have the whole neighbourhood inside; BENCHMARKS.md, "Mine-scale maps",
// measures the choice). 2D maps use 16 x 16 for the same reasons (77% of the cells).
//
// Slots are never freed while the store lives: a block that becomes uniform again keeps its own
// slot until the next reset (a rebuild of the layer).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dsp::detail {

class CodeBlocks {
 public:
  /// A box of sx x sy x sz cells, every code `fill`. 2D when sz == 1 (blocks of 16 x 16 x 1).
  void reset(std::int32_t sx, std::int32_t sy, std::int32_t sz, std::uint16_t fill) {
    bx_ = sz == 1 ? 4 : 3;
    by_ = bx_;
    bz_ = sz == 1 ? 0 : 3;
    sx_ = sx;
    sy_ = sy;
    sz_ = sz;
    nbx_ = (sx + (1 << bx_) - 1) >> bx_;
    nby_ = (sy + (1 << by_) - 1) >> by_;
    nbz_ = (sz + (1 << bz_) - 1) >> bz_;
    cells_ = std::size_t{1} << (bx_ + by_ + bz_);
    pool_.clear();
    pool_.shrink_to_fit();
    shared_.clear();
    shared_.shrink_to_fit();
    shared_slot_.assign(1, 0);
    shared_code_.assign(1, fill);
    pool_.assign(cells_, fill);
    shared_.push_back(1);
    table_.assign(static_cast<std::size_t>(nbx_) * static_cast<std::size_t>(nby_) *
                      static_cast<std::size_t>(nbz_),
                  0);
  }

  // ---- the geometry of blocks ----
  [[nodiscard]] int bits_x() const { return bx_; }
  [[nodiscard]] int bits_y() const { return by_; }
  [[nodiscard]] int bits_z() const { return bz_; }
  [[nodiscard]] std::int32_t blocks_x() const { return nbx_; }
  [[nodiscard]] std::int32_t blocks_y() const { return nby_; }
  [[nodiscard]] std::int32_t blocks_z() const { return nbz_; }
  [[nodiscard]] std::size_t block_cells() const { return cells_; }
  [[nodiscard]] std::size_t block_count() const { return table_.size(); }
  [[nodiscard]] std::size_t block_of(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x >> bx_) +
           static_cast<std::size_t>(nbx_) *
               (static_cast<std::size_t>(y >> by_) +
                static_cast<std::size_t>(nby_) * static_cast<std::size_t>(z >> bz_));
  }
  /// The offset of cell (x, y, z) in its block.
  [[nodiscard]] std::size_t offset_of(std::int32_t x, std::int32_t y, std::int32_t z) const {
    const std::int32_t mx = (1 << bx_) - 1, my = (1 << by_) - 1, mz = (1 << bz_) - 1;
    return static_cast<std::size_t>((x & mx) | ((y & my) << bx_) | ((z & mz) << (bx_ + by_)));
  }
  /// The codes of block b (block_cells() of them, by offset_of). Valid until the next set().
  [[nodiscard]] const std::uint16_t* block_data(std::size_t b) const {
    return pool_.data() + static_cast<std::size_t>(table_[b]) * cells_;
  }
  /// Whether block b shares its slot (every code of it equal to uniform_code(b)).
  [[nodiscard]] bool uniform(std::size_t b) const { return shared_[table_[b]] != 0; }

  // ---- codes ----
  /// Precondition: 0 <= x < sx, 0 <= y < sy, 0 <= z < sz.
  [[nodiscard]] std::uint16_t get(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return block_data(block_of(x, y, z))[offset_of(x, y, z)];
  }
  void set(std::int32_t x, std::int32_t y, std::int32_t z, std::uint16_t code) {
    const std::size_t b = block_of(x, y, z);
    std::uint32_t slot = table_[b];
    const std::size_t off = offset_of(x, y, z);
    if (shared_[slot] != 0) {
      if (pool_[static_cast<std::size_t>(slot) * cells_ + off] == code)
        return;
      slot = own_slot(b);
    }
    pool_[static_cast<std::size_t>(slot) * cells_ + off] = code;
  }
  /// Makes every block of the block box [lo, hi] (block coordinates, inclusive) uniform with
  /// `code`, releasing nothing (their own slots, if any, stay allocated but unused).
  void fill_blocks(std::int32_t bx0, std::int32_t by0, std::int32_t bz0, std::int32_t bx1,
                   std::int32_t by1, std::int32_t bz1, std::uint16_t code) {
    const std::uint32_t slot = shared_slot(code);
    for (std::int32_t z = bz0; z <= bz1; ++z) {
      for (std::int32_t y = by0; y <= by1; ++y) {
        for (std::int32_t x = bx0; x <= bx1; ++x)
          table_[static_cast<std::size_t>(x) +
                 static_cast<std::size_t>(nbx_) *
                     (static_cast<std::size_t>(y) + static_cast<std::size_t>(nby_) * z)] = slot;
      }
    }
  }
  /// Room for `blocks` more blocks of their own without reallocating the pool.
  void reserve(std::size_t blocks) { pool_.reserve(pool_.size() + blocks * cells_); }

  // ---- accounting ----
  /// Blocks with a slot of their own.
  [[nodiscard]] std::size_t own_blocks() const {
    return pool_.size() / cells_ - shared_slot_.size();
  }
  [[nodiscard]] std::size_t memory_bytes() const {
    return table_.capacity() * sizeof(std::uint32_t) + pool_.capacity() * sizeof(std::uint16_t) +
           shared_.capacity();
  }

 private:
  std::uint32_t own_slot(std::size_t b) {
    const std::size_t from = static_cast<std::size_t>(table_[b]) * cells_;
    const auto slot = static_cast<std::uint32_t>(pool_.size() / cells_);
    pool_.resize(pool_.size() + cells_);
    std::copy_n(
        pool_.begin() + static_cast<std::ptrdiff_t>(from), cells_,
        pool_.begin() + static_cast<std::ptrdiff_t>(slot) * static_cast<std::ptrdiff_t>(cells_));
    shared_.push_back(0);
    table_[b] = slot;
    return slot;
  }
  std::uint32_t shared_slot(std::uint16_t code) {
    for (std::size_t i = 0; i < shared_code_.size(); ++i) {
      if (shared_code_[i] == code)
        return shared_slot_[i];
    }
    const auto slot = static_cast<std::uint32_t>(pool_.size() / cells_);
    pool_.resize(pool_.size() + cells_, code);
    shared_.push_back(1);
    shared_slot_.push_back(slot);
    shared_code_.push_back(code);
    return slot;
  }

  int bx_ = 3, by_ = 3, bz_ = 3;  // log2 of the block's sizes
  std::int32_t sx_ = 0, sy_ = 0, sz_ = 0;
  std::int32_t nbx_ = 0, nby_ = 0, nbz_ = 0;
  std::size_t cells_ = 512;
  std::vector<std::uint32_t> table_;        // slot of every block
  std::vector<std::uint16_t> pool_;         // slot s: codes [s * cells_, (s + 1) * cells_)
  std::vector<std::uint8_t> shared_;        // by slot: 1 for a shared uniform slot (copy on write)
  std::vector<std::uint32_t> shared_slot_;  // the shared slots and their codes
  std::vector<std::uint16_t> shared_code_;
};

}  // namespace dsp::detail
