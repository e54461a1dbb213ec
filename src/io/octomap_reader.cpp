// OctoMap node streams decoded straight into the grid: `.bt` (binary) and `.ot` (full) files and
// the bodies of octomap_msgs/Octomap messages. No pointer tree and no per-node allocation: one
// walk of the stream finds the leaves' bounding box (and checks the stream), the grid is
// allocated, and a second walk fills each leaf's box of cells.
//
// The result is the grid liboctomap 1.9 gives for the same bytes (src/io/octomap_oracle.cpp keeps
// that path, and the tests and the fuzz target compare the two), including its handling of odd
// streams: a node without children is a leaf (the root of a binary stream then is occupied, as
// readBinaryNode() leaves it; an inner node of a binary stream is free, its children's maximum
// log-odds being -FLT_MAX); a full stream's leaf is occupied when its log-odds are >= 0 (the
// default threshold 0.5; NaN is free).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/octomap_message.hpp"
#include "octomap_format.hpp"
#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {

namespace {

namespace format = detail::octomap_format;
using detail::file_error;
using detail::quote;
using format::Encoding;
using format::kTreeDepth;

/// How to read one node stream.
struct StreamLayout {
  Encoding encoding = Encoding::binary;
  std::size_t payload_bytes = 0;  ///< full streams: bytes before each node's child mask
};

/// A node whose children are still to be read, in a walk's stack.
struct Frame {
  std::uint32_t x = 0;  ///< key of the node's minimum corner
  std::uint32_t y = 0;
  std::uint32_t z = 0;
  unsigned depth = 0;
  unsigned pending = 0;  ///< bit i: child i's node follows in the stream, not yet read
};

/// At most one frame per depth 0..15 is pending at any time.
using Stack = std::array<Frame, kTreeDepth + 1>;

std::string truncated(std::size_t pos, std::size_t size) {
  return "the node data ends early at byte " + std::to_string(pos) + " of " + std::to_string(size) +
         " (truncated?)";
}

std::string too_deep() {
  return "corrupt node data: nodes below the tree's " + std::to_string(kTreeDepth) + " levels";
}

/// Moves (x, y, z, depth) to the next node the stream holds: the first pending child of the
/// deepest frame that has one. False when the tree is complete.
inline bool next_node(Stack& stack, std::size_t& top, std::uint32_t& x, std::uint32_t& y,
                      std::uint32_t& z, unsigned& depth) {
  while (top > 0 && stack[top - 1].pending == 0) {
    --top;
  }
  if (top == 0) {
    return false;
  }
  Frame& parent = stack[top - 1];
  const auto child = static_cast<unsigned>(std::countr_zero(parent.pending));
  parent.pending &= parent.pending - 1;
  depth = parent.depth + 1;
  const std::uint32_t half = std::uint32_t{1} << (kTreeDepth - depth);
  x = parent.x + (child & 1u) * half;
  y = parent.y + ((child >> 1) & 1u) * half;
  z = parent.z + ((child >> 2) & 1u) * half;
  return true;
}

/// Per byte of a binary node (the 2-bit codes of 4 children: 0 absent, 1 free leaf, 2 occupied
/// leaf, 3 inner node), 4-bit masks of the children that exist, are inner, are occupied leaves.
struct CodeMasks {
  std::array<std::uint8_t, 256> exist{};
  std::array<std::uint8_t, 256> inner{};
  std::array<std::uint8_t, 256> occupied{};
};

constexpr CodeMasks make_code_masks() {
  CodeMasks m;
  for (unsigned byte = 0; byte < 256; ++byte) {
    for (unsigned child = 0; child < 4; ++child) {
      const unsigned code = (byte >> (2 * child)) & 3u;
      m.exist[byte] |= static_cast<std::uint8_t>((code != 0 ? 1u : 0u) << child);
      m.inner[byte] |= static_cast<std::uint8_t>((code == 3 ? 1u : 0u) << child);
      m.occupied[byte] |= static_cast<std::uint8_t>((code == 2 ? 1u : 0u) << child);
    }
  }
  return m;
}

constexpr CodeMasks kCodeMasks = make_code_masks();

/// Set bits of each byte (std::popcount may be a library call on the baseline x86-64).
constexpr std::array<std::uint8_t, 256> kBitCount = [] {
  std::array<std::uint8_t, 256> count{};
  for (unsigned byte = 0; byte < 256; ++byte) {
    count[byte] = static_cast<std::uint8_t>(std::popcount(byte));
  }
  return count;
}();

/// Walks a binary stream in liboctomap's order (a node's 8 two-bit child codes, then the nodes of
/// its inner children in index order). Tells `visitor`, with (x, y, z) the key of a node's
/// minimum corner:
///   leaf_node(x, y, z, depth, occupied)  a node without children (a leaf itself)
///   leaf_children(x, y, z, depth, leaves, occupied)  the children of a node that are leaves
///       (bit i of `leaves`: child i, at depth + 1; of `occupied`: that leaf is occupied)
/// Counts the nodes; returns why the stream is bad, or nullopt.
template <class Visitor>
std::optional<std::string> walk_binary(std::string_view data, std::uint64_t& node_count,
                                       Visitor& visitor) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t size = data.size();
  Stack stack;
  std::size_t top = 0;
  std::size_t pos = 0;
  node_count = 1;
  std::uint32_t x = 0;
  std::uint32_t y = 0;
  std::uint32_t z = 0;
  unsigned depth = 0;
  do {
    if (size - pos < 2) {
      return truncated(pos, size);
    }
    const unsigned low = bytes[pos];
    const unsigned high = bytes[pos + 1];
    pos += 2;
    const unsigned exist = kCodeMasks.exist[low] | (unsigned{kCodeMasks.exist[high]} << 4);
    if (exist == 0) {
      // liboctomap leaves the root occupied; an inner node gets its children's maximum log-odds,
      // -FLT_MAX without children: free.
      visitor.leaf_node(x, y, z, depth, depth == 0);
      continue;
    }
    node_count += kBitCount[exist];
    const unsigned inner = kCodeMasks.inner[low] | (unsigned{kCodeMasks.inner[high]} << 4);
    if (const unsigned leaves = exist & ~inner; leaves != 0) {
      const unsigned occupied =
          kCodeMasks.occupied[low] | (unsigned{kCodeMasks.occupied[high]} << 4);
      visitor.leaf_children(x, y, z, depth, leaves, occupied);
    }
    if (inner != 0) {
      if (depth + 1 >= kTreeDepth) {
        return too_deep();
      }
      stack[top++] = Frame{x, y, z, depth, inner};
    }
  } while (next_node(stack, top, x, y, z, depth));
  return std::nullopt;
}

/// walk_binary() for a full stream: each node is `payload_bytes` (its log-odds first, as a
/// float; occupied when >= 0, liboctomap's default threshold) and a byte flagging its children,
/// whose nodes follow in index order. The children of a node at depth 15 are voxels, all leaves:
/// they are read with their parent and passed to leaf_children().
template <class Visitor>
std::optional<std::string> walk_full(std::string_view data, std::size_t payload_bytes,
                                     std::uint64_t& node_count, Visitor& visitor) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t size = data.size();
  const std::size_t node_bytes = payload_bytes + 1;
  const auto occupied_at = [&](std::size_t at) {
    float log_odds = 0.0f;
    std::memcpy(&log_odds, bytes + at, sizeof log_odds);
    return log_odds >= 0.0f;  // NaN: free
  };
  Stack stack;
  std::size_t top = 0;
  std::size_t pos = 0;
  node_count = 0;
  std::uint32_t x = 0;
  std::uint32_t y = 0;
  std::uint32_t z = 0;
  unsigned depth = 0;
  do {
    if (size - pos < node_bytes) {
      return truncated(pos, size);
    }
    const unsigned children = bytes[pos + payload_bytes];
    ++node_count;
    if (children == 0) {
      visitor.leaf_node(x, y, z, depth, occupied_at(pos));
      pos += node_bytes;
      continue;
    }
    pos += node_bytes;
    if (depth + 1 < kTreeDepth) {
      stack[top++] = Frame{x, y, z, depth, children};
      continue;
    }
    // Depth 15 (a deeper node with children was refused below): the voxels follow.
    const unsigned count = kBitCount[children];
    if ((size - pos) / node_bytes < count) {
      return truncated(size - (size - pos) % node_bytes, size);
    }
    unsigned occupied = 0;
    for (unsigned rest = children; rest != 0; rest &= rest - 1) {
      if (bytes[pos + payload_bytes] != 0) {
        return too_deep();
      }
      occupied |= (occupied_at(pos) ? 1u : 0u) << std::countr_zero(rest);
      pos += node_bytes;
    }
    node_count += count;
    visitor.leaf_children(x, y, z, depth, children, occupied);
  } while (next_node(stack, top, x, y, z, depth));
  return std::nullopt;
}

template <class Visitor>
std::optional<std::string> walk(std::string_view data, const StreamLayout& layout,
                                std::uint64_t& node_count, Visitor& visitor) {
  if (layout.encoding == Encoding::binary) {
    return walk_binary(data, node_count, visitor);
  }
  return walk_full(data, layout.payload_bytes, node_count, visitor);
}

/// Per 8-bit set of children, per axis a (bit a of each entry): no child of the set lies on the
/// low side of the axis (`high_only`), or one lies on its high side (`reaches_high`).
struct ChildExtents {
  std::array<std::uint8_t, 256> high_only{};
  std::array<std::uint8_t, 256> reaches_high{};
};

constexpr ChildExtents make_child_extents() {
  ChildExtents e;
  for (unsigned set = 1; set < 256; ++set) {
    for (unsigned axis = 0; axis < 3; ++axis) {
      bool low = false;
      bool high = false;
      for (unsigned child = 0; child < 8; ++child) {
        if ((set >> child) & 1u) {
          ((child >> axis) & 1u ? high : low) = true;
        }
      }
      e.high_only[set] |= static_cast<std::uint8_t>((low ? 0u : 1u) << axis);
      e.reaches_high[set] |= static_cast<std::uint8_t>((high ? 1u : 0u) << axis);
    }
  }
  return e;
}

constexpr ChildExtents kChildExtents = make_child_extents();

/// A node of 8^3 voxels (depth 13): its leaves are written into the grid together (FillVisitor).
constexpr unsigned kBrickDepth = kTreeDepth - 3;

/// A box of the tree that pass 2 writes: a leaf of 8^3 voxels or more, or a depth-13 node holding
/// smaller leaves (a brick). Key of the minimum corner, side in voxels.
struct WrittenBox {
  std::uint32_t x = 0;
  std::uint32_t y = 0;
  std::uint32_t z = 0;
  std::uint32_t side = 0;
  bool brick = false;
};

/// Pass 1: the keys of the bounding box of the leaves' voxels, and the boxes pass 2 will write
/// (so that the grid's pool is sized once, not doubled and copied as it fills).
struct BoundsVisitor {
  std::array<std::uint32_t, 3> lo{std::numeric_limits<std::uint32_t>::max(),
                                  std::numeric_limits<std::uint32_t>::max(),
                                  std::numeric_limits<std::uint32_t>::max()};
  std::array<std::uint32_t, 3> hi{};
  std::vector<WrittenBox> boxes;

  void leaf_node(std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth, bool) {
    const std::uint32_t last = (std::uint32_t{1} << (kTreeDepth - depth)) - 1;
    include(x, y, z, x + last, y + last, z + last);
    if (depth > kBrickDepth) {
      brick(x, y, z);
    } else {
      boxes.push_back(WrittenBox{x, y, z, last + 1, false});
    }
  }
  void leaf_children(std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth,
                     unsigned leaves, unsigned) {
    if (depth >= kBrickDepth) {
      if (brick(x, y, z)) {
        return;  // inside the bounds already
      }
    } else {
      const std::uint32_t side = std::uint32_t{1} << (kTreeDepth - depth - 1);
      for (unsigned rest = leaves; rest != 0; rest &= rest - 1) {
        const auto child = static_cast<unsigned>(std::countr_zero(rest));
        boxes.push_back(WrittenBox{x + (child & 1u) * side, y + ((child >> 1) & 1u) * side,
                                   z + ((child >> 2) & 1u) * side, side, false});
      }
    }
    const std::uint32_t half = std::uint32_t{1} << (kTreeDepth - depth - 1);
    const unsigned high_only = kChildExtents.high_only[leaves];
    const unsigned reaches = kChildExtents.reaches_high[leaves];
    const auto lo_of = [&](std::uint32_t key, unsigned axis) {
      return key + ((high_only >> axis) & 1u) * half;
    };
    const auto hi_of = [&](std::uint32_t key, unsigned axis) {
      return key + half + ((reaches >> axis) & 1u) * half - 1;
    };
    include(lo_of(x, 0), lo_of(y, 1), lo_of(z, 2), hi_of(x, 0), hi_of(y, 1), hi_of(z, 2));
  }

 private:
  /// Records the brick of key (x, y, z) once (its nodes are contiguous in the stream). Whether
  /// it lay inside the bounds when recorded: then its leaves cannot widen them.
  bool brick(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    if (((x ^ last_brick[0]) | (y ^ last_brick[1]) | (z ^ last_brick[2])) >= 8) {
      last_brick = {x & ~7u, y & ~7u, z & ~7u};
      boxes.push_back(WrittenBox{last_brick[0], last_brick[1], last_brick[2], 8, true});
      brick_inside = true;
      for (unsigned axis = 0; axis < 3; ++axis) {
        brick_inside = brick_inside && lo[axis] <= last_brick[axis] &&
                       last_brick[axis] + 7 <= hi[axis] && lo[axis] <= hi[axis];
      }
    }
    return brick_inside;
  }
  /// The key of the last brick recorded (at first none: keys are below 2^16).
  std::array<std::uint32_t, 3> last_brick{std::numeric_limits<std::uint32_t>::max(), 0, 0};
  bool brick_inside = false;
  void include(std::uint32_t x0, std::uint32_t y0, std::uint32_t z0, std::uint32_t x1,
               std::uint32_t y1, std::uint32_t z1) {
    lo[0] = std::min(lo[0], x0);
    lo[1] = std::min(lo[1], y0);
    lo[2] = std::min(lo[2], z0);
    hi[0] = std::max(hi[0], x1);
    hi[1] = std::max(hi[1], y1);
    hi[2] = std::max(hi[2], z1);
  }
};

static_assert(static_cast<unsigned>(CellState::free) == 0 &&
              static_cast<unsigned>(CellState::occupied) == 2);

/// Per 4 children of a node that share a z half and a y half (2 bits each: child x = 0, 1) and
/// which of them are occupied leaves, the states of a row of their cells for children of side s
/// (absent children unknown): `s` bytes per child, in a word of 2 s bytes (little-endian).
template <unsigned kSide>
constexpr std::array<std::uint64_t, 16> make_child_rows() {
  std::array<std::uint64_t, 16> rows{};
  for (unsigned code = 0; code < 16; ++code) {
    for (unsigned child = 0; child < 2; ++child) {
      const bool leaf = (code >> child) & 1u;
      const bool occupied = (code >> (2 + child)) & 1u;
      const CellState state = !leaf      ? CellState::unknown
                              : occupied ? CellState::occupied
                                         : CellState::free;
      for (unsigned i = 0; i < kSide; ++i) {
        rows[code] |= std::uint64_t{static_cast<std::uint8_t>(state)} << (8 * (child * kSide + i));
      }
    }
  }
  return rows;
}

/// Pass 2: writes every leaf's box of cells into a grid of the bounds' size, whose cells are
/// unknown to start with. The grid is held in blocks of 8^3 cells (dsp/block_array.hpp) aligned
/// with the box's corner, which is a leaf's corner, not a multiple of 8 keys: a tree node of 8^3
/// voxels (depth 13) overlaps up to 8 blocks. So the leaves of 4^3 voxels and less are written
/// into a brick of their depth-13 node's cells (unknown where no leaf is) on the stack, and the
/// brick goes into the grid when the walk leaves the node (a node's nodes are contiguous in the
/// stream): BlockArray::paste_brick, at most 8 block lookups instead of one or more per leaf.
/// Writing a brick's unknown cells changes nothing (no other leaf holds them), and a block that
/// only unknown cells of a brick fall into keeps its shared slot, as with leaf-by-leaf writes.
/// Larger leaves fill their boxes: a box that covers whole blocks makes them uniform without
/// storage, and unknown space, which the tree does not hold, costs nothing. A grid of another
/// block shape (a box one voxel high: 16 x 16 x 1) is filled leaf by leaf.
struct FillVisitor {
  static constexpr std::uint32_t kNoBrick = std::numeric_limits<std::uint32_t>::max();

  OccupancyGrid* grid;
  std::array<std::uint32_t, 3> lo;
  bool bricks =
      grid->blocks().bits_x() == 3 && grid->blocks().bits_y() == 3 && grid->blocks().bits_z() == 3;
  /// The key of the open brick's minimum corner (kNoBrick: none open) and its cells, x fastest.
  std::array<std::uint32_t, 3> brick_key{kNoBrick, kNoBrick, kNoBrick};
  alignas(8) std::array<CellState, 512> brick{};

  /// The grid cell of key (x, y, z). A node's corner may lie outside the grid (only its leaves
  /// are inside): the subtraction wraps, and is only used for cells that are inside.
  [[nodiscard]] Cell cell(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    return Cell{static_cast<std::int32_t>(x - lo[0]), static_cast<std::int32_t>(y - lo[1]),
                static_cast<std::int32_t>(z - lo[2])};
  }
  void fill_box(const Cell& c, std::int32_t side, CellState state) const {
    if (side == 1) {
      grid->set(c, state);
      return;
    }
    grid->fill(c, Cell{c.x + side - 1, c.y + side - 1, c.z + side - 1}, state);
  }
  /// Writes the open brick into the grid.
  void flush() {
    if (brick_key[0] == kNoBrick) {
      return;
    }
    // The brick's corner may lie below the box (by less than 8 cells): a negative cell.
    grid->paste_brick(cell(brick_key[0], brick_key[1], brick_key[2]), brick.data());
    brick_key[0] = kNoBrick;
  }
  /// The cells of key (x, y, z) on in the brick of its depth-13 node, which is opened (flushing
  /// the one before) if it is not the open one.
  CellState* in_brick(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    if (((x ^ brick_key[0]) | (y ^ brick_key[1]) | (z ^ brick_key[2])) >= 8) {
      open_brick(x & ~7u, y & ~7u, z & ~7u);
    }
    return brick.data() + ((x & 7u) | ((y & 7u) << 3) | ((z & 7u) << 6));
  }
  void open_brick(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    flush();
    brick.fill(CellState::unknown);
    brick_key = {x, y, z};
  }
  /// A box of kSide^3 cells from `at` in a brick.
  template <unsigned kSide>
  static void put(CellState* at, CellState state) {
    for (unsigned dz = 0; dz < kSide; ++dz) {
      for (unsigned dy = 0; dy < kSide; ++dy) {
        std::fill_n(at + 8 * dy + 64 * dz, kSide, state);
      }
    }
  }
  /// The children of a node of side 2 kSide from `at` in a brick: leaves as they are, absent
  /// children unknown (no other leaf holds their cells); row by row, 2 kSide cells at a time.
  template <unsigned kSide>
  static void put_children(CellState* at, unsigned leaves, unsigned occupied) {
    static constexpr std::array<std::uint64_t, 16> kRows = make_child_rows<kSide>();
    for (unsigned half = 0; half < 4; ++half) {  // child bits 2 half, 2 half + 1: y, z halves
      const std::uint64_t row =
          kRows[((leaves >> (2 * half)) & 3u) | (((occupied >> (2 * half)) & 3u) << 2)];
      CellState* first = at + 8 * kSide * (half & 1u) + 64 * kSide * (half >> 1);
      for (unsigned dz = 0; dz < kSide; ++dz) {
        for (unsigned dy = 0; dy < kSide; ++dy) {
          std::memcpy(first + 8 * dy + 64 * dz, &row, 2 * kSide);
        }
      }
    }
  }
  void leaf_node(std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth, bool occupied) {
    const CellState state = occupied ? CellState::occupied : CellState::free;
    if (bricks && depth > kBrickDepth) {
      // Only odd streams have childless nodes below depth 13 that are not voxels.
      switch (kTreeDepth - depth) {
        case 0:
          put<1>(in_brick(x, y, z), state);
          return;
        case 1:
          put<2>(in_brick(x, y, z), state);
          return;
        default:
          put<4>(in_brick(x, y, z), state);
          return;
      }
    }
    fill_box(cell(x, y, z), std::int32_t{1} << (kTreeDepth - depth), state);
  }
  void leaf_children(std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth,
                     unsigned leaves, unsigned occupied) {
    if (bricks && depth >= kBrickDepth) {
      CellState* at = in_brick(x, y, z);
      switch (kTreeDepth - 1 - depth) {
        case 0:
          put_children<1>(at, leaves, occupied);
          return;
        case 1:
          put_children<2>(at, leaves, occupied);
          return;
        default:
          put_children<4>(at, leaves, occupied);
          return;
      }
    }
    const std::uint32_t side = std::uint32_t{1} << (kTreeDepth - depth - 1);
    for (unsigned rest = leaves; rest != 0; rest &= rest - 1) {
      const auto child = static_cast<unsigned>(std::countr_zero(rest));
      const Cell c = cell(x + (child & 1u) * side, y + ((child >> 1) & 1u) * side,
                          z + ((child >> 2) & 1u) * side);
      fill_box(c, static_cast<std::int32_t>(side),
               (occupied >> child) & 1u ? CellState::occupied : CellState::free);
    }
  }
};

/// An upper bound of the blocks of `grid` that writing `boxes` gives slots of their own: those
/// a brick overlaps, and those a leaf overlaps without covering them (one bit per block).
std::size_t own_blocks_bound(const OccupancyGrid& grid, const std::vector<WrittenBox>& boxes,
                             const std::array<std::uint32_t, 3>& lo) {
  const BlockArray<CellState>& blocks = grid.blocks();
  const GridGeometry& g = grid.geometry();
  const std::array<int, 3> bits{blocks.bits_x(), blocks.bits_y(), blocks.bits_z()};
  const std::array<std::int64_t, 3> size{g.size_x, g.size_y, g.size_z};
  std::vector<bool> marked(blocks.block_count(), false);
  std::size_t count = 0;
  for (const WrittenBox& box : boxes) {
    // The box in cells, clipped to the grid (a brick's corner may lie outside it), in blocks.
    const std::array<std::uint32_t, 3> key{box.x, box.y, box.z};
    std::array<std::int64_t, 3> a{};
    std::array<std::int64_t, 3> b{};
    for (int i = 0; i < 3; ++i) {
      a[i] = std::max<std::int64_t>(0, std::int64_t{key[i]} - lo[i]);
      b[i] = std::min<std::int64_t>(size[i] - 1, std::int64_t{key[i]} - lo[i] + box.side - 1);
    }
    if (a[0] > b[0] || a[1] > b[1] || a[2] > b[2]) {
      continue;
    }
    for (std::int64_t kz = a[2] >> bits[2]; kz <= b[2] >> bits[2]; ++kz) {
      for (std::int64_t ky = a[1] >> bits[1]; ky <= b[1] >> bits[1]; ++ky) {
        for (std::int64_t kx = a[0] >> bits[0]; kx <= b[0] >> bits[0]; ++kx) {
          const std::array<std::int64_t, 3> k{kx, ky, kz};
          bool covered = !box.brick;
          for (int i = 0; i < 3 && covered; ++i) {
            covered = a[i] <= (k[i] << bits[i]) && ((k[i] + 1) << bits[i]) - 1 <= b[i];
          }
          const std::size_t index =
              blocks.block_index(static_cast<std::int32_t>(kx), static_cast<std::int32_t>(ky),
                                 static_cast<std::int32_t>(kz));
          if (!covered && !marked[index]) {
            marked[index] = true;
            ++count;
          }
        }
      }
    }
  }
  return count;
}

/// The grid of a node stream, whose nodes must number `expected_nodes` when given.
Result<OccupancyGrid> decode_stream(std::string_view data, const StreamLayout& layout,
                                    double resolution, std::optional<std::uint64_t> expected_nodes,
                                    const std::string& name, const ReadOptions& options) {
  const auto failure = [&](std::string_view what) {
    return Result<OccupancyGrid>::failure(file_error(name, what));
  };

  // Pass 1: check the stream, count its nodes, bound its leaves.
  BoundsVisitor bounds;
  std::uint64_t node_count = 0;
  if (auto error = walk(data, layout, node_count, bounds)) {
    return failure(*error);
  }
  if (expected_nodes && node_count != *expected_nodes) {
    return failure("corrupt file: the header announces " + std::to_string(*expected_nodes) +
                   " nodes, the data holds " + std::to_string(node_count));
  }
  // A walk that succeeds has met at least one leaf (a node without children is one).
  const std::array<std::uint32_t, 3>& lo = bounds.lo;
  const std::array<std::uint32_t, 3>& hi = bounds.hi;
  const std::array<std::int64_t, 3> size{std::int64_t{hi[0]} - lo[0] + 1,
                                         std::int64_t{hi[1]} - lo[1] + 1,
                                         std::int64_t{hi[2]} - lo[2] + 1};
  // The box must be one a grid can index; options.max_grid_bytes bounds what its blocks need
  // (below), not the box: a mine's box is mostly unknown rock, which costs only table entries.
  ReadOptions index_only;
  index_only.max_grid_bytes = std::numeric_limits<std::uint64_t>::max();
  if (const auto problem = detail::grid_size_problem("the tree's bounding box is", "voxels",
                                                     size[0], size[1], size[2], true, index_only)) {
    return failure(*problem);
  }
  const std::string box_text = "the tree's bounding box is " + std::to_string(size[0]) + " x " +
                               std::to_string(size[1]) + " x " + std::to_string(size[2]) +
                               " voxels";
  const std::uint64_t limit = options.max_grid_bytes;
  const std::uint64_t table = BlockArray<CellState>::table_bytes(size[0], size[1], size[2]);
  if (table > limit) {
    return failure(box_text + " (" + std::to_string(table) +
                   " bytes of block table before any cell is known), more than the limit of " +
                   std::to_string(limit) + " bytes");
  }
  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(size[0]);
  geometry.size_y = static_cast<std::int32_t>(size[1]);
  geometry.size_z = static_cast<std::int32_t>(size[2]);
  geometry.resolution_m = resolution;
  // liboctomap's keyToCoord(key) = (key - 32768 + 0.5) * resolution is a voxel's centre; the
  // origin is the minimum corner of voxel `lo`, computed as the liboctomap path computed it.
  const auto corner = [&](std::uint32_t key) {
    return (static_cast<double>(static_cast<int>(key) - format::kKeyOffset) + 0.5) * resolution -
           0.5 * resolution;
  };
  geometry.origin_m = Point{corner(lo[0]), corner(lo[1]), corner(lo[2])};
  if (!geometry.valid()) {
    return failure("cannot make a grid of " + size_string(geometry) + " cells at resolution " +
                   std::to_string(resolution) + " m");
  }

  // Pass 2: fill each leaf's box.
  OccupancyGrid grid(geometry, CellState::unknown);
  // Room for every block of its own and the shared slots of free and occupied, so the pool is
  // not moved as it fills; at least the 4 MiB the pool's first buffer has anyway (BlockArray), so
  // that small maps get huge pages too (asked for on buffers of 4 MiB or more).
  const std::size_t block_bytes = grid.blocks().block_cells() * sizeof(CellState);
  const std::size_t own = own_blocks_bound(grid, bounds.boxes, lo);
  // What the grid can take at most: the table, and per slot (the blocks of their own and the
  // shared ones of unknown, free and occupied) its cells and at most 8 bytes of bookkeeping.
  const std::uint64_t need = table + (std::uint64_t{own} + 3) * (block_bytes + 8);
  if (need > limit) {
    return failure(box_text + ", whose known cells need up to " + std::to_string(need) +
                   " bytes (blocks of their own and the block table), more than the limit of " +
                   std::to_string(limit) + " bytes");
  }
  grid.reserve_blocks(std::max(own + 2, ((std::size_t{4} << 20) + block_bytes - 1) / block_bytes));
  FillVisitor fill{&grid, lo};
  std::uint64_t filled_nodes = 0;
  if (auto error = walk(data, layout, filled_nodes, fill)) {
    return failure(*error);  // unreachable: the same walk succeeded above
  }
  fill.flush();
  return grid;
}

std::string unsupported_type(std::string_view id) {
  return "unsupported OctoMap tree type " + quote(id) +
         " in a full stream (supported: " + std::string(format::kFullTreeTypes) + ")";
}

Result<OccupancyGrid> parse_unguarded(std::string_view bytes, const std::string& name,
                                      const ReadOptions& options) {
  const auto failure = [&](std::string_view what) {
    return Result<OccupancyGrid>::failure(file_error(name, what));
  };
  format::Header header;
  if (auto error = format::parse_header(bytes, header)) {
    return failure(*error);
  }
  StreamLayout layout;
  layout.encoding = header.encoding;
  if (header.encoding == Encoding::full) {
    const std::optional<std::size_t> payload = format::full_payload_bytes(header.id);
    if (!payload) {
      return failure(unsupported_type(header.id));
    }
    layout.payload_bytes = *payload;
  }
  // liboctomap reads no node when the header announces none.
  if (header.size == 0) {
    return failure("the tree is empty (no nodes)");
  }
  // liboctomap rejects a `.bt` whose node count differs from the header; it ignores the count
  // of a `.ot`.
  std::optional<std::uint64_t> expected_nodes;
  if (header.encoding == Encoding::binary) {
    expected_nodes = header.size;
  }
  return decode_stream(bytes.substr(header.data_offset), layout, header.resolution, expected_nodes,
                       name, options);
}

}  // namespace

namespace detail {

Result<OccupancyGrid> parse_octomap(std::string_view bytes, const std::string& name,
                                    const ReadOptions& options) {
  return guarded<OccupancyGrid>(name, [&] { return parse_unguarded(bytes, name, options); });
}

}  // namespace detail

Result<OccupancyGrid> read_octomap(const std::string& path, const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(path, [&]() -> Result<OccupancyGrid> {
    const Result<std::string> bytes = detail::read_file(path);
    if (!bytes) {
      return Result<OccupancyGrid>::failure(bytes.error());
    }
    return detail::parse_octomap(bytes.value(), path, options);
  });
}

Result<OccupancyGrid> decode_octomap_message(const OctomapMessage& message, const std::string& name,
                                             const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(name, [&]() -> Result<OccupancyGrid> {
    const auto failure = [&](std::string_view what) {
      return Result<OccupancyGrid>::failure(file_error(name, what));
    };
    if (!(std::isfinite(message.resolution) && message.resolution > 0.0)) {
      return failure("invalid resolution " + std::to_string(message.resolution) +
                     " (must be a positive number)");
    }
    StreamLayout layout;
    if (!message.binary) {
      const std::optional<std::size_t> payload = format::full_payload_bytes(message.id);
      if (!payload) {
        return failure(unsupported_type(message.id));
      }
      layout.encoding = Encoding::full;
      layout.payload_bytes = *payload;
    }
    if (message.data.empty()) {
      return failure("the tree is empty (no nodes)");
    }
    return decode_stream(message.data, layout, message.resolution, std::nullopt, name, options);
  });
}

}  // namespace dsp::io
