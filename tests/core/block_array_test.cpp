// BlockArray::paste_brick against its definition (set() of each of the brick's cells inside the
// box) and against a plain dense array: random sequences of paste_brick(), fill_box() and set()
// on boxes whose sizes are not multiples of the block size, bricks at every alignment, partly
// outside the box on every side, in 3D (8 x 8 x 8 blocks of 1-byte values: the word-wise path)
// and in 2D or with 2-byte values (the cell-by-cell path). After every step each cell reads what
// the dense model holds, and every block of the array holds what the same steps written cell by
// cell give: the same values (also beyond the box), shared or not alike, the same own_blocks().
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dsp/block_array.hpp"

namespace dsp {
namespace {

struct Box {
  std::int32_t sx, sy, sz;
};

const Box kBoxes[] = {{9, 9, 9},  {8, 8, 8},  {23, 17, 11}, {23, 9, 17}, {5, 26, 9},  {5, 4, 2},
                      {1, 1, 19}, {17, 9, 3}, {40, 3, 24},  {17, 5, 1},  {50, 37, 1}, {16, 16, 1}};

std::int32_t uniform_int(std::mt19937& rng, std::int32_t lo, std::int32_t hi) {
  return std::uniform_int_distribution<std::int32_t>(lo, hi)(rng);
}

template <class T>
class Checker {
 public:
  Checker(const Box& box, T fill) : box_(box) {
    array_.reset(box.sx, box.sy, box.sz, fill);
    reference_.reset(box.sx, box.sy, box.sz, fill);
    dense_.assign(static_cast<std::size_t>(box.sx) * static_cast<std::size_t>(box.sy) *
                      static_cast<std::size_t>(box.sz),
                  fill);
  }

  [[nodiscard]] std::int32_t brick_x() const { return 1 << array_.bits_x(); }
  [[nodiscard]] std::int32_t brick_y() const { return 1 << array_.bits_y(); }
  [[nodiscard]] std::int32_t brick_z() const { return 1 << array_.bits_z(); }

  void paste(std::int32_t x0, std::int32_t y0, std::int32_t z0, const std::vector<T>& brick) {
    array_.paste_brick(x0, y0, z0, brick.data());
    for (std::int32_t dz = 0; dz < brick_z(); ++dz) {
      for (std::int32_t dy = 0; dy < brick_y(); ++dy) {
        for (std::int32_t dx = 0; dx < brick_x(); ++dx) {
          const std::int32_t x = x0 + dx, y = y0 + dy, z = z0 + dz;
          if (x < 0 || y < 0 || z < 0 || x >= box_.sx || y >= box_.sy || z >= box_.sz)
            continue;
          const T v = brick[reference_.offset_of(dx, dy, dz)];
          reference_.set(x, y, z, v);
          dense_[index(x, y, z)] = v;
        }
      }
    }
  }
  void fill_box(std::int32_t x0, std::int32_t y0, std::int32_t z0, std::int32_t x1, std::int32_t y1,
                std::int32_t z1, T v) {
    array_.fill_box(x0, y0, z0, x1, y1, z1, v);
    reference_.fill_box(x0, y0, z0, x1, y1, z1, v);
    for (std::int32_t z = z0; z <= z1; ++z) {
      for (std::int32_t y = y0; y <= y1; ++y) {
        for (std::int32_t x = x0; x <= x1; ++x)
          dense_[index(x, y, z)] = v;
      }
    }
  }
  void set(std::int32_t x, std::int32_t y, std::int32_t z, T v) {
    array_.set(x, y, z, v);
    reference_.set(x, y, z, v);
    dense_[index(x, y, z)] = v;
  }

  void expect_matches() const {
    for (std::int32_t z = 0; z < box_.sz; ++z) {
      for (std::int32_t y = 0; y < box_.sy; ++y) {
        for (std::int32_t x = 0; x < box_.sx; ++x)
          ASSERT_EQ(array_.get(x, y, z), dense_[index(x, y, z)])
              << "cell " << x << "," << y << "," << z;
      }
    }
    ASSERT_EQ(array_.own_blocks(), reference_.own_blocks());
    for (std::size_t b = 0; b < array_.block_count(); ++b) {
      ASSERT_EQ(array_.uniform(b), reference_.uniform(b)) << "block " << b;
      const T* got = array_.block_data(b);
      const T* want = reference_.block_data(b);
      for (std::size_t i = 0; i < array_.block_cells(); ++i)
        ASSERT_EQ(got[i], want[i]) << "block " << b << ", offset " << i;
    }
  }

 private:
  [[nodiscard]] std::size_t index(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(box_.sx) *
               (static_cast<std::size_t>(y) +
                static_cast<std::size_t>(box_.sy) * static_cast<std::size_t>(z));
  }

  Box box_;
  BlockArray<T> array_;
  BlockArray<T> reference_;  // the same steps, paste_brick() written as set() of every cell
  std::vector<T> dense_;
};

/// A brick of the array's block shape: all `fill` (a shared block must stay shared), or each
/// cell `fill` with probability p_fill, else one of the values 0..2.
template <class T>
std::vector<T> random_brick(std::mt19937& rng, std::size_t cells, T fill) {
  std::vector<T> brick(cells, fill);
  const int kind = uniform_int(rng, 0, 3);
  if (kind == 0)
    return brick;
  const double p_fill = kind == 1 ? 0.9 : kind == 2 ? 0.5 : 0.0;
  std::bernoulli_distribution keep(p_fill);
  for (T& v : brick) {
    if (!keep(rng))
      v = static_cast<T>(uniform_int(rng, 0, 2));
  }
  return brick;
}

template <class T>
void run(const Box& box, unsigned seed) {
  SCOPED_TRACE(std::to_string(box.sx) + "x" + std::to_string(box.sy) + "x" +
               std::to_string(box.sz) + ", seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const T fill = 1;
  Checker<T> check(box, fill);
  const std::int32_t wx = check.brick_x(), wy = check.brick_y(), wz = check.brick_z();
  const std::size_t cells =
      static_cast<std::size_t>(wx) * static_cast<std::size_t>(wy) * static_cast<std::size_t>(wz);
  for (int step = 0; step < 60; ++step) {
    const int op = uniform_int(rng, 0, 9);
    if (op < 7) {
      // Corners from a brick below the box to one reaching past it, at every alignment.
      const std::int32_t x0 = uniform_int(rng, -wx, box.sx);
      const std::int32_t y0 = uniform_int(rng, -wy, box.sy);
      const std::int32_t z0 = uniform_int(rng, -wz, box.sz);
      check.paste(x0, y0, z0, random_brick<T>(rng, cells, fill));
    } else if (op < 9) {
      const std::int32_t x0 = uniform_int(rng, 0, box.sx - 1),
                         x1 = uniform_int(rng, x0, box.sx - 1);
      const std::int32_t y0 = uniform_int(rng, 0, box.sy - 1),
                         y1 = uniform_int(rng, y0, box.sy - 1);
      const std::int32_t z0 = uniform_int(rng, 0, box.sz - 1),
                         z1 = uniform_int(rng, z0, box.sz - 1);
      check.fill_box(x0, y0, z0, x1, y1, z1, static_cast<T>(uniform_int(rng, 0, 2)));
    } else {
      check.set(uniform_int(rng, 0, box.sx - 1), uniform_int(rng, 0, box.sy - 1),
                uniform_int(rng, 0, box.sz - 1), static_cast<T>(uniform_int(rng, 0, 2)));
    }
    check.expect_matches();
    if (testing::Test::HasFatalFailure())
      return;
  }
}

TEST(BlockArray, PasteBrickIsSetOfEachCellInside1Byte) {
  for (const Box& box : kBoxes) {
    for (unsigned seed = 1; seed <= 8; ++seed)
      run<std::uint8_t>(box, seed);
  }
}

TEST(BlockArray, PasteBrickIsSetOfEachCellInside2Bytes) {
  for (const Box& box : kBoxes) {
    for (unsigned seed = 1; seed <= 4; ++seed)
      run<std::uint16_t>(box, seed);
  }
}

TEST(BlockArray, PasteBrickAtEveryAlignment) {
  // Every corner of a brick that overlaps a 19 x 13 x 11 box, one step each from a fresh box.
  const Box box{19, 13, 11};
  std::mt19937 rng(7);
  for (std::int32_t z0 = -7; z0 < box.sz; z0 += 3) {
    for (std::int32_t y0 = -7; y0 < box.sy; ++y0) {
      for (std::int32_t x0 = -7; x0 < box.sx; ++x0) {
        Checker<std::uint8_t> check(box, 1);
        check.paste(x0, y0, z0, random_brick<std::uint8_t>(rng, 512, 1));
        check.paste(x0 + 3, y0 + 1, z0 + 2, random_brick<std::uint8_t>(rng, 512, 1));
        check.expect_matches();
        if (HasFatalFailure())
          return;
      }
    }
  }
}

}  // namespace
}  // namespace dsp
