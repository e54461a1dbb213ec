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

/// Walks a binary stream in liboctomap's order (a node's 8 two-bit child codes, then the nodes of
/// its inner children in index order) and calls on_leaf(x, y, z, depth, occupied) for every leaf,
/// (x, y, z) being the key of its minimum corner. Counts the nodes; returns why the stream is
/// bad, or nullopt.
template <class OnLeaf>
std::optional<std::string> walk_binary(std::string_view data, std::uint64_t& node_count,
                                       OnLeaf&& on_leaf) {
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
    const unsigned codes = bytes[pos] | (static_cast<unsigned>(bytes[pos + 1]) << 8);
    pos += 2;
    if (codes == 0) {
      on_leaf(x, y, z, depth, depth == 0);
      continue;
    }
    const unsigned child_depth = depth + 1;
    const std::uint32_t half = std::uint32_t{1} << (kTreeDepth - child_depth);
    unsigned inner = 0;
    for (unsigned child = 0; child < 8; ++child) {
      const unsigned code = (codes >> (2 * child)) & 3u;  // 1 free, 2 occupied, 3 inner
      if (code == 0) {
        continue;
      }
      ++node_count;
      if (code == 3) {
        inner |= 1u << child;
        continue;
      }
      on_leaf(x + (child & 1u) * half, y + ((child >> 1) & 1u) * half,
              z + ((child >> 2) & 1u) * half, child_depth, code == 2);
    }
    if (inner != 0) {
      if (child_depth >= kTreeDepth) {
        return too_deep();
      }
      stack[top++] = Frame{x, y, z, depth, inner};
    }
  } while (next_node(stack, top, x, y, z, depth));
  return std::nullopt;
}

/// walk_binary() for a full stream: each node is `payload_bytes` (its log-odds first, as a
/// float) and a byte flagging its children, whose nodes follow in index order.
template <class OnLeaf>
std::optional<std::string> walk_full(std::string_view data, std::size_t payload_bytes,
                                     std::uint64_t& node_count, OnLeaf&& on_leaf) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t size = data.size();
  const std::size_t node_bytes = payload_bytes + 1;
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
      float log_odds = 0.0f;
      std::memcpy(&log_odds, bytes + pos, sizeof log_odds);
      on_leaf(x, y, z, depth, log_odds >= 0.0f);
    } else {
      if (depth >= kTreeDepth) {
        return too_deep();
      }
      stack[top++] = Frame{x, y, z, depth, children};
    }
    pos += node_bytes;
  } while (next_node(stack, top, x, y, z, depth));
  return std::nullopt;
}

template <class OnLeaf>
std::optional<std::string> walk(std::string_view data, const StreamLayout& layout,
                                std::uint64_t& node_count, OnLeaf&& on_leaf) {
  if (layout.encoding == Encoding::binary) {
    return walk_binary(data, node_count, on_leaf);
  }
  return walk_full(data, layout.payload_bytes, node_count, on_leaf);
}

/// The grid of a node stream, whose nodes must number `expected_nodes` when given.
Result<OccupancyGrid> decode_stream(std::string_view data, const StreamLayout& layout,
                                    double resolution, std::optional<std::uint64_t> expected_nodes,
                                    const std::string& name, const ReadOptions& options) {
  const auto failure = [&](std::string_view what) {
    return Result<OccupancyGrid>::failure(file_error(name, what));
  };

  // Pass 1: check the stream, count its nodes, bound its leaves.
  std::array<std::uint32_t, 3> lo{};
  std::array<std::uint32_t, 3> hi{};
  lo.fill(std::numeric_limits<std::uint32_t>::max());
  std::uint64_t node_count = 0;
  const auto bound = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth,
                         bool /*occupied*/) {
    const std::uint32_t last = (std::uint32_t{1} << (kTreeDepth - depth)) - 1;
    lo[0] = std::min(lo[0], x);
    lo[1] = std::min(lo[1], y);
    lo[2] = std::min(lo[2], z);
    hi[0] = std::max(hi[0], x + last);
    hi[1] = std::max(hi[1], y + last);
    hi[2] = std::max(hi[2], z + last);
  };
  if (auto error = walk(data, layout, node_count, bound)) {
    return failure(*error);
  }
  if (expected_nodes && node_count != *expected_nodes) {
    return failure("corrupt file: the header announces " + std::to_string(*expected_nodes) +
                   " nodes, the data holds " + std::to_string(node_count));
  }
  // A walk that succeeds has met at least one leaf (a node without children is one).
  const std::array<std::int64_t, 3> size{std::int64_t{hi[0]} - lo[0] + 1,
                                         std::int64_t{hi[1]} - lo[1] + 1,
                                         std::int64_t{hi[2]} - lo[2] + 1};
  if (const auto problem = detail::grid_size_problem("the tree's bounding box is", "voxels",
                                                     size[0], size[1], size[2], true, options)) {
    return failure(*problem);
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
  std::vector<CellState> cells(geometry.cell_count(), CellState::unknown);
  CellState* const base = cells.data();
  const auto stride_y = static_cast<std::size_t>(geometry.size_x);
  const std::size_t stride_z = stride_y * static_cast<std::size_t>(geometry.size_y);
  const auto fill = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z, unsigned depth,
                        bool occupied) {
    const CellState state = occupied ? CellState::occupied : CellState::free;
    CellState* const first = base + (x - lo[0]) + stride_y * (y - lo[1]) + stride_z * (z - lo[2]);
    if (depth == kTreeDepth) {
      *first = state;
      return;
    }
    const std::size_t side = std::size_t{1} << (kTreeDepth - depth);
    for (std::size_t dz = 0; dz < side; ++dz) {
      for (std::size_t dy = 0; dy < side; ++dy) {
        std::fill_n(first + dz * stride_z + dy * stride_y, side, state);
      }
    }
  };
  std::uint64_t filled_nodes = 0;
  if (auto error = walk(data, layout, filled_nodes, fill)) {
    return failure(*error);  // unreachable: the same walk succeeded above
  }
  return OccupancyGrid(geometry, std::move(cells));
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
