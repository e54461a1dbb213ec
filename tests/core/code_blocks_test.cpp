// The cost layer's block store (src/detail/code_blocks.hpp) against a plain dense array: random
// sequences of set() and fill_blocks() on boxes whose sizes are not multiples of the block size,
// in 2D (sz == 1, blocks of 16 x 16) and 3D (8 x 8 x 8); after every step each cell reads what
// the dense model holds, uniform() is true exactly for the blocks the model says share a slot
// (untouched since the reset or filled since, and not written with a different code since), and
// own_blocks() counts the copies on write. Also the geometry of the blocks, copy on write in
// detail, and the memory accounting.
#include "detail/code_blocks.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace dsp {
namespace {

using detail::CodeBlocks;

struct Box {
  std::int32_t sx, sy, sz;
};

std::string describe(const Box& b) {
  return std::to_string(b.sx) + "x" + std::to_string(b.sy) + "x" + std::to_string(b.sz);
}

// 2D boxes (sz == 1) and 3D ones, most with sizes that are not multiples of the block's, some
// with different numbers of blocks along each axis (so that a mixed-up stride shows).
const Box kBoxes[] = {{1, 1, 1},   {17, 5, 1},  {16, 16, 1}, {33, 1, 1}, {1, 40, 1},
                      {50, 37, 1}, {70, 20, 1}, {9, 9, 9},   {8, 8, 8},  {23, 17, 11},
                      {23, 9, 17}, {5, 26, 9},  {5, 4, 2},   {1, 1, 19}, {17, 9, 3}};

/// The block sizes the header documents: 16 x 16 x 1 in 2D, 8 x 8 x 8 in 3D (the defaults of
/// kBlockBits2d and kBlockBits3d, which a build may set to others).
Box block_size(const Box& b) {
  const std::int32_t side = dsp::block_side(b.sz == 1);
  return b.sz == 1 ? Box{side, side, 1} : Box{side, side, side};
}

std::int32_t ceil_div(std::int32_t a, std::int32_t b) {
  return (a + b - 1) / b;
}

/// The store's expected contents: one code per cell, and by block whether it shares a slot.
class Model {
 public:
  void reset(CodeBlocks& store, const Box& box, std::uint16_t fill) {
    store.reset(box.sx, box.sy, box.sz, fill);
    box_ = box;
    bs_ = block_size(box);
    nbx_ = ceil_div(box.sx, bs_.sx);
    nby_ = ceil_div(box.sy, bs_.sy);
    nbz_ = ceil_div(box.sz, bs_.sz);
    codes_.assign(static_cast<std::size_t>(box.sx) * static_cast<std::size_t>(box.sy) *
                      static_cast<std::size_t>(box.sz),
                  fill);
    shared_.assign(static_cast<std::size_t>(nbx_) * static_cast<std::size_t>(nby_) *
                       static_cast<std::size_t>(nbz_),
                   true);
    own_slots_ = 0;
    shared_codes_ = {fill};
  }

  void set(CodeBlocks& store, std::int32_t x, std::int32_t y, std::int32_t z, std::uint16_t code) {
    store.set(x, y, z, code);
    std::uint16_t& c = codes_[index(x, y, z)];
    const std::size_t b = block(x / bs_.sx, y / bs_.sy, z / bs_.sz);
    // A shared block holds one code everywhere: a different code gives it a slot of its own.
    if (shared_[b] && c != code) {
      shared_[b] = false;
      ++own_slots_;
    }
    c = code;
  }

  void fill_blocks(CodeBlocks& store, std::int32_t bx0, std::int32_t by0, std::int32_t bz0,
                   std::int32_t bx1, std::int32_t by1, std::int32_t bz1, std::uint16_t code) {
    store.fill_blocks(bx0, by0, bz0, bx1, by1, bz1, code);
    for (std::int32_t bz = bz0; bz <= bz1; ++bz) {
      for (std::int32_t by = by0; by <= by1; ++by) {
        for (std::int32_t bx = bx0; bx <= bx1; ++bx) {
          shared_[block(bx, by, bz)] = true;
          for_each_cell_of_block(bx, by, bz, [&](std::int32_t x, std::int32_t y, std::int32_t z) {
            codes_[index(x, y, z)] = code;
          });
        }
      }
    }
    shared_codes_.insert(code);
  }

  /// Compares every cell and every block of the store with the model.
  void expect_matches(const CodeBlocks& store) const {
    ASSERT_EQ(store.block_count(), shared_.size());
    for (std::int32_t z = 0; z < box_.sz; ++z) {
      for (std::int32_t y = 0; y < box_.sy; ++y) {
        for (std::int32_t x = 0; x < box_.sx; ++x) {
          const std::uint16_t want = codes_[index(x, y, z)];
          ASSERT_EQ(store.get(x, y, z), want) << "cell " << x << "," << y << "," << z;
          ASSERT_EQ(store.block_data(store.block_of(x, y, z))[store.offset_of(x, y, z)], want)
              << "block_data of cell " << x << "," << y << "," << z;
        }
      }
    }
    for (std::int32_t bz = 0; bz < nbz_; ++bz) {
      for (std::int32_t by = 0; by < nby_; ++by) {
        for (std::int32_t bx = 0; bx < nbx_; ++bx) {
          const std::size_t b = store.block_of(bx * bs_.sx, by * bs_.sy, bz * bs_.sz);
          const bool want = shared_[block(bx, by, bz)];
          ASSERT_EQ(store.uniform(b), want) << "block " << bx << "," << by << "," << bz;
          if (want) {
            // A shared slot holds one code in every cell, also those beyond the box.
            const std::uint16_t* d = store.block_data(b);
            const std::uint16_t code = codes_[index(bx * bs_.sx, by * bs_.sy, bz * bs_.sz)];
            ASSERT_TRUE(
                std::all_of(d, d + store.block_cells(), [&](std::uint16_t c) { return c == code; }))
                << "uniform block " << bx << "," << by << "," << bz << " of code " << code;
          }
        }
      }
    }
    // Slots are never freed while the store lives (fill_blocks releases nothing): every copy
    // on write since the reset holds a slot.
    EXPECT_EQ(store.own_blocks(), own_slots_);
    // The table and every slot (the shared ones and the own ones) are held.
    EXPECT_GE(store.memory_bytes(), store.block_count() * sizeof(std::uint32_t) +
                                        (own_slots_ + shared_codes_.size()) * store.block_cells() *
                                            sizeof(std::uint16_t));
  }

  [[nodiscard]] std::size_t non_uniform_blocks() const {
    return static_cast<std::size_t>(std::count(shared_.begin(), shared_.end(), false));
  }
  [[nodiscard]] std::int32_t blocks_x() const { return nbx_; }
  [[nodiscard]] std::int32_t blocks_y() const { return nby_; }
  [[nodiscard]] std::int32_t blocks_z() const { return nbz_; }

 private:
  [[nodiscard]] std::size_t index(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(box_.sx) *
               (static_cast<std::size_t>(y) +
                static_cast<std::size_t>(box_.sy) * static_cast<std::size_t>(z));
  }
  [[nodiscard]] std::size_t block(std::int32_t bx, std::int32_t by, std::int32_t bz) const {
    return static_cast<std::size_t>(bx) +
           static_cast<std::size_t>(nbx_) *
               (static_cast<std::size_t>(by) +
                static_cast<std::size_t>(nby_) * static_cast<std::size_t>(bz));
  }
  template <class F>
  void for_each_cell_of_block(std::int32_t bx, std::int32_t by, std::int32_t bz, F&& f) const {
    for (std::int32_t z = bz * bs_.sz; z < std::min(box_.sz, (bz + 1) * bs_.sz); ++z) {
      for (std::int32_t y = by * bs_.sy; y < std::min(box_.sy, (by + 1) * bs_.sy); ++y) {
        for (std::int32_t x = bx * bs_.sx; x < std::min(box_.sx, (bx + 1) * bs_.sx); ++x)
          f(x, y, z);
      }
    }
  }

  Box box_{};
  Box bs_{};
  std::int32_t nbx_ = 0, nby_ = 0, nbz_ = 0;
  std::vector<std::uint16_t> codes_;
  std::vector<bool> shared_;
  std::size_t own_slots_ = 0;
  std::set<std::uint16_t> shared_codes_;
};

std::int32_t uniform_int(std::mt19937& rng, std::int32_t lo, std::int32_t hi) {
  return std::uniform_int_distribution<std::int32_t>(lo, hi)(rng);
}

TEST(CodeBlocks, BlocksTileTheBoxFromItsCorner) {
  for (const Box& box : kBoxes) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    store.reset(box.sx, box.sy, box.sz, 7);
    const Box bs = block_size(box);
    EXPECT_EQ(1 << store.bits_x(), bs.sx);
    EXPECT_EQ(1 << store.bits_y(), bs.sy);
    EXPECT_EQ(1 << store.bits_z(), bs.sz);
    EXPECT_EQ(store.blocks_x(), ceil_div(box.sx, bs.sx));
    EXPECT_EQ(store.blocks_y(), ceil_div(box.sy, bs.sy));
    EXPECT_EQ(store.blocks_z(), ceil_div(box.sz, bs.sz));
    EXPECT_EQ(store.block_count(), static_cast<std::size_t>(store.blocks_x()) *
                                       static_cast<std::size_t>(store.blocks_y()) *
                                       static_cast<std::size_t>(store.blocks_z()));
    EXPECT_EQ(store.block_cells(), static_cast<std::size_t>(bs.sx * bs.sy * bs.sz));
    // Every cell of the whole blocks (the box rounded up to blocks): cells of one block (by the
    // documented tiling) share block_of and have distinct offsets in [0, block_cells), cells of
    // different blocks have different block_of, and every index in [0, block_count) is used.
    std::vector<std::vector<std::size_t>> offsets(store.block_count());
    std::vector<std::int64_t> block_key(store.block_count(), -1);
    for (std::int32_t z = 0; z < store.blocks_z() * bs.sz; ++z) {
      for (std::int32_t y = 0; y < store.blocks_y() * bs.sy; ++y) {
        for (std::int32_t x = 0; x < store.blocks_x() * bs.sx; ++x) {
          const std::size_t b = store.block_of(x, y, z);
          ASSERT_LT(b, store.block_count());
          const std::int64_t key = (x / bs.sx) + 1000 * ((y / bs.sy) + 1000 * (z / bs.sz));
          if (block_key[b] == -1)
            block_key[b] = key;
          ASSERT_EQ(block_key[b], key) << "cell " << x << "," << y << "," << z;
          const std::size_t off = store.offset_of(x, y, z);
          ASSERT_LT(off, store.block_cells());
          offsets[b].push_back(off);
        }
      }
    }
    for (std::size_t b = 0; b < store.block_count(); ++b) {
      std::vector<std::size_t>& o = offsets[b];
      std::sort(o.begin(), o.end());
      ASSERT_EQ(o.size(), store.block_cells()) << "block " << b;
      for (std::size_t i = 0; i < o.size(); ++i)
        ASSERT_EQ(o[i], i) << "block " << b;
    }
  }
}

TEST(CodeBlocks, AnUntouchedBoxIsOneSharedSlot) {
  for (const Box& box : kBoxes) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    Model model;
    model.reset(store, box, 4321);
    model.expect_matches(store);
    EXPECT_EQ(store.own_blocks(), 0u);
    // Every block refers to the same slot.
    const std::uint16_t* first = store.block_data(0);
    for (std::size_t b = 0; b < store.block_count(); ++b)
      EXPECT_EQ(store.block_data(b), first) << "block " << b;
  }
}

TEST(CodeBlocks, RandomSetsAndFillsMatchADenseArray) {
  std::uint32_t seed = 1;
  for (const Box& box : kBoxes) {
    for (int round = 0; round < 4; ++round, ++seed) {
      std::mt19937 rng(seed);
      SCOPED_TRACE(describe(box) + " seed " + std::to_string(seed));
      // A small palette, so that writes often repeat a cell's code (the shared one included).
      std::vector<std::uint16_t> palette;
      for (int i = uniform_int(rng, 2, 4); i > 0; --i)
        palette.push_back(static_cast<std::uint16_t>(uniform_int(rng, 0, 65535)));
      const auto code = [&] {
        return palette[static_cast<std::size_t>(
            uniform_int(rng, 0, static_cast<std::int32_t>(palette.size()) - 1))];
      };
      CodeBlocks store;
      Model model;
      model.reset(store, box, code());
      std::size_t memory = store.memory_bytes();
      const int steps = 400;
      for (int step = 0; step < steps && !HasFailure(); ++step) {
        const int kind = uniform_int(rng, 0, 19);
        std::string what;
        if (kind < 17) {
          const std::int32_t x = uniform_int(rng, 0, box.sx - 1);
          const std::int32_t y = uniform_int(rng, 0, box.sy - 1);
          const std::int32_t z = uniform_int(rng, 0, box.sz - 1);
          const std::uint16_t c = code();
          what = "set " + std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z) +
                 " = " + std::to_string(c);
          model.set(store, x, y, z, c);
        } else if (kind < 19) {
          std::int32_t b0[3], b1[3];
          const std::int32_t n[3] = {model.blocks_x(), model.blocks_y(), model.blocks_z()};
          for (int a = 0; a < 3; ++a) {
            b0[a] = uniform_int(rng, 0, n[a] - 1);
            b1[a] = uniform_int(rng, b0[a], n[a] - 1);
          }
          // Sometimes a code that no block holds yet (a new shared slot).
          const std::uint16_t c = uniform_int(rng, 0, 3) == 0
                                      ? static_cast<std::uint16_t>(uniform_int(rng, 0, 65535))
                                      : code();
          what = "fill blocks " + std::to_string(b0[0]) + "," + std::to_string(b0[1]) + "," +
                 std::to_string(b0[2]) + ".." + std::to_string(b1[0]) + "," +
                 std::to_string(b1[1]) + "," + std::to_string(b1[2]) + " = " + std::to_string(c);
          model.fill_blocks(store, b0[0], b0[1], b0[2], b1[0], b1[1], b1[2], c);
        } else {
          const std::uint16_t c = code();
          what = "reset " + std::to_string(c);
          model.reset(store, box, c);
          memory = store.memory_bytes();
        }
        SCOPED_TRACE("step " + std::to_string(step) + ": " + what);
        model.expect_matches(store);
        // Within one reset's life the store only grows.
        EXPECT_GE(store.memory_bytes(), memory);
        memory = store.memory_bytes();
      }
    }
  }
}

TEST(CodeBlocks, WithoutFillsOwnBlocksAreTheNonUniformOnes) {
  std::uint32_t seed = 100;
  for (const Box& box : kBoxes) {
    for (int round = 0; round < 3; ++round, ++seed) {
      std::mt19937 rng(seed);
      SCOPED_TRACE(describe(box) + " seed " + std::to_string(seed));
      CodeBlocks store;
      Model model;
      model.reset(store, box, 9);
      for (int step = 0; step < 200 && !HasFailure(); ++step) {
        // Mostly the shared code: only a differing write may allocate.
        const auto c = static_cast<std::uint16_t>(uniform_int(rng, 0, 3) == 0 ? 10 : 9);
        model.set(store, uniform_int(rng, 0, box.sx - 1), uniform_int(rng, 0, box.sy - 1),
                  uniform_int(rng, 0, box.sz - 1), c);
        EXPECT_EQ(store.own_blocks(), model.non_uniform_blocks()) << "step " << step;
      }
      model.expect_matches(store);
    }
  }
}

TEST(CodeBlocks, WritingTheSharedCodeAllocatesNothing) {
  for (const Box& box : kBoxes) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    Model model;
    model.reset(store, box, 500);
    const std::size_t memory = store.memory_bytes();
    const std::uint16_t* shared = store.block_data(0);
    // Every cell of the box written with the code it already has.
    for (std::int32_t z = 0; z < box.sz; ++z) {
      for (std::int32_t y = 0; y < box.sy; ++y) {
        for (std::int32_t x = 0; x < box.sx; ++x)
          model.set(store, x, y, z, 500);
      }
    }
    model.expect_matches(store);
    EXPECT_EQ(store.own_blocks(), 0u);
    EXPECT_EQ(store.memory_bytes(), memory);
    for (std::size_t b = 0; b < store.block_count(); ++b) {
      EXPECT_TRUE(store.uniform(b));
      EXPECT_EQ(store.block_data(b), shared) << "block " << b;
    }
    // Likewise for blocks filled with another code: writing that code into them allocates
    // nothing (the fill's slot is shared by every block of that code).
    const std::int32_t last_x = store.blocks_x() - 1, last_y = store.blocks_y() - 1,
                       last_z = store.blocks_z() - 1;
    model.fill_blocks(store, 0, 0, 0, last_x, last_y, last_z, 77);
    const std::size_t filled_memory = store.memory_bytes();
    for (std::int32_t z = 0; z < box.sz; ++z) {
      for (std::int32_t y = 0; y < box.sy; ++y) {
        for (std::int32_t x = 0; x < box.sx; ++x)
          model.set(store, x, y, z, 77);
      }
    }
    model.expect_matches(store);
    EXPECT_EQ(store.own_blocks(), 0u);
    EXPECT_EQ(store.memory_bytes(), filled_memory);
    for (std::size_t b = 1; b < store.block_count(); ++b)
      EXPECT_EQ(store.block_data(b), store.block_data(0)) << "block " << b;
  }
}

TEST(CodeBlocks, ADifferingWriteCopiesOnlyItsBlock) {
  for (const Box& box : kBoxes) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    Model model;
    model.reset(store, box, 3);
    // The box's last cell, in the last (partial) block, then its first cell.
    const std::int32_t x = box.sx - 1, y = box.sy - 1, z = box.sz - 1;
    const std::size_t b = store.block_of(x, y, z);
    const std::size_t memory = store.memory_bytes();
    model.set(store, x, y, z, 4);
    EXPECT_FALSE(store.uniform(b));
    EXPECT_EQ(store.own_blocks(), 1u);
    EXPECT_GE(store.memory_bytes(), memory + store.block_cells() * sizeof(std::uint16_t));
    for (std::size_t o = 0; o < store.block_count(); ++o) {
      if (o != b) {
        EXPECT_TRUE(store.uniform(o)) << "block " << o;
      }
    }
    model.expect_matches(store);  // the rest of the block kept the shared code
    // More writes into the same block: no further slot.
    model.set(store, 0 + (x & ~(block_size(box).sx - 1)), y, z, 5);
    EXPECT_EQ(store.own_blocks(), 1u);
    // Writing the shared code back: the block keeps its own slot (documented).
    model.set(store, x, y, z, 3);
    EXPECT_FALSE(store.uniform(b));
    EXPECT_EQ(store.own_blocks(), 1u);
    model.expect_matches(store);
    // A differing write into another block allocates another slot.
    if (store.block_of(0, 0, 0) != b) {
      model.set(store, 0, 0, 0, 6);
      EXPECT_EQ(store.own_blocks(), 2u);
      EXPECT_FALSE(store.uniform(store.block_of(0, 0, 0)));
    }
    // A fill makes the blocks uniform again (their slots stay allocated).
    const std::size_t own = store.own_blocks();
    model.fill_blocks(store, 0, 0, 0, store.blocks_x() - 1, store.blocks_y() - 1,
                      store.blocks_z() - 1, 3);
    EXPECT_EQ(store.own_blocks(), own);
    for (std::size_t o = 0; o < store.block_count(); ++o)
      EXPECT_TRUE(store.uniform(o)) << "block " << o;
    model.expect_matches(store);
    // A differing write into a filled block copies the fill's code into its new slot.
    model.set(store, x, y, z, 8);
    EXPECT_EQ(store.own_blocks(), own + 1);
    model.expect_matches(store);
  }
}

TEST(CodeBlocks, OwnBlocksAndMemoryGrowWithTheWrittenBlocks) {
  // One differing write per block, block after block: one more slot each time.
  for (const Box& box : {Box{50, 37, 1}, Box{23, 17, 11}, Box{70, 45, 33}}) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    store.reset(box.sx, box.sy, box.sz, 1);
    const std::size_t table = store.block_count() * sizeof(std::uint32_t);
    const std::size_t slot = store.block_cells() * sizeof(std::uint16_t);
    EXPECT_GE(store.memory_bytes(), table + slot);
    const Box bs = block_size(box);
    std::size_t written = 0;
    std::size_t memory = store.memory_bytes();
    for (std::int32_t bz = 0; bz < store.blocks_z(); ++bz) {
      for (std::int32_t by = 0; by < store.blocks_y(); ++by) {
        for (std::int32_t bx = 0; bx < store.blocks_x(); ++bx) {
          const std::int32_t x = std::min(box.sx - 1, bx * bs.sx + 1);
          const std::int32_t y = std::min(box.sy - 1, by * bs.sy + 2);
          const std::int32_t z = std::min(box.sz - 1, bz * bs.sz + 3);
          store.set(x, y, z, 2);
          ++written;
          ASSERT_EQ(store.own_blocks(), written);
          ASSERT_GE(store.memory_bytes(), table + (written + 1) * slot);
          ASSERT_GE(store.memory_bytes(), memory);
          memory = store.memory_bytes();
          ASSERT_EQ(store.get(x, y, z), 2);
        }
      }
    }
    EXPECT_EQ(store.own_blocks(), store.block_count());
  }
}

TEST(CodeBlocks, AnUntouchedLargeBoxCostsItsTableNotItsCells) {
  // 4.2 million cells: dense, 8.4 MB of codes; as one shared slot, a table of 4 bytes a block.
  CodeBlocks store;
  store.reset(260, 250, 65, 11);
  const std::size_t cells = std::size_t{260} * 250 * 65;
  EXPECT_GE(store.memory_bytes(),
            store.block_count() * sizeof(std::uint32_t) + store.block_cells() * 2);
  EXPECT_LT(store.memory_bytes(), cells * sizeof(std::uint16_t) / 100);
  // A 2D box likewise.
  store.reset(3000, 2000, 1, 11);
  EXPECT_LT(store.memory_bytes(), std::size_t{3000} * 2000 * sizeof(std::uint16_t) / 100);
}

TEST(CodeBlocks, ReserveKeepsThePoolInPlaceForThatManyBlocks) {
  for (const Box& box : {Box{50, 37, 1}, Box{23, 17, 11}}) {
    SCOPED_TRACE(describe(box));
    CodeBlocks store;
    store.reset(box.sx, box.sy, box.sz, 1);
    const std::size_t n = store.block_count() - 1;  // every block but the last stays shared
    store.reserve(n);
    const std::size_t last = store.block_count() - 1;
    const std::uint16_t* shared = store.block_data(last);
    const Box bs = block_size(box);
    std::size_t done = 0;
    for (std::int32_t bz = 0; bz < store.blocks_z() && done < n; ++bz) {
      for (std::int32_t by = 0; by < store.blocks_y() && done < n; ++by) {
        for (std::int32_t bx = 0; bx < store.blocks_x() && done < n; ++bx) {
          const std::size_t b = store.block_of(bx * bs.sx, by * bs.sy, bz * bs.sz);
          if (b == last)
            continue;
          store.set(bx * bs.sx, by * bs.sy, bz * bs.sz, 2);
          ++done;
          ASSERT_EQ(store.block_data(last), shared) << "the pool moved after " << done;
        }
      }
    }
    EXPECT_EQ(store.own_blocks(), n);
  }
}

TEST(CodeBlocks, ACopyIsIndependent) {
  for (const Box& box : {Box{17, 5, 1}, Box{9, 9, 9}}) {
    SCOPED_TRACE(describe(box));
    CodeBlocks a;
    Model ma;
    ma.reset(a, box, 1);
    ma.set(a, 0, 0, 0, 2);  // an own block
    CodeBlocks b = a;
    Model mb = ma;
    mb.set(b, 0, 0, 0, 3);                             // the own block, in the copy
    mb.set(b, box.sx - 1, box.sy - 1, box.sz - 1, 4);  // a shared one, in the copy
    ma.expect_matches(a);
    mb.expect_matches(b);
  }
}

TEST(CodeBlocks, ResetToASmallerBoxReleasesTheLargerOnesMemory) {
  // reset() gives up the previous box's pool; its table too: a store reused for a small box
  // (CostLayer::build on a new map) holds what a new store of that box holds.
  CodeBlocks reused;
  reused.reset(260, 250, 65, 1);
  for (std::int32_t z = 0; z < 65; z += 8)
    reused.set(5, 5, z, 2);
  reused.reset(20, 10, 3, 1);
  CodeBlocks fresh;
  fresh.reset(20, 10, 3, 1);
  EXPECT_EQ(reused.memory_bytes(), fresh.memory_bytes());
}

}  // namespace
}  // namespace dsp
