// OctoMap `.bt` (binary) and `.ot` (full) files decoded by liboctomap: the reader dsp had
// before its own decoder (octomap_reader.cpp), kept as the decoder's oracle in the tests, the
// fuzz target and the benchmarks. Not used by read_octomap().
//
// liboctomap trusts its input: a truncated or corrupt node stream makes it read uninitialised
// bytes and recurse without bound, and some of its messages go straight to stderr through
// fprintf. So the bytes are checked here first (header parsed the way liboctomap parses it, node
// stream walked without building anything), and liboctomap only ever sees a file it reads
// cleanly. What it still prints to std::cerr (debug chatter, warnings) is captured and, when the
// read fails, quoted in the error.
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "octomap_format.hpp"
#include "octomap_oracle.hpp"
#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {

namespace {

using detail::file_error;
using detail::quote;
using detail::octomap_format::Encoding;
using detail::octomap_format::Header;
using detail::octomap_format::kBinaryFirstLine;
using detail::octomap_format::kFullFirstLine;
using detail::octomap_format::kTreeDepth;

/// Serialises the calls: std::cerr is global, and two overlapping captures restored in the wrong
/// order would leave std::cerr pointing at a destroyed buffer.
std::mutex g_cerr_mutex;

/// Sends std::cerr into a local buffer for its lifetime (liboctomap reports there).
class CerrCapture {
 public:
  CerrCapture() : previous_(std::cerr.rdbuf(buffer_.rdbuf())) {}
  ~CerrCapture() { std::cerr.rdbuf(previous_); }
  CerrCapture(const CerrCapture&) = delete;
  CerrCapture& operator=(const CerrCapture&) = delete;

  /// The captured text on one line: lines trimmed and joined by "; ", at most ~300 characters.
  [[nodiscard]] std::string one_line() const {
    std::string out;
    detail::LineCursor lines(buffer_.view());
    std::string_view line;
    while (lines.next(line)) {
      line = detail::trim(line);
      if (line.empty()) {
        continue;
      }
      if (!out.empty()) {
        out += "; ";
      }
      out += line;
    }
    constexpr std::size_t kMaxLength = 300;
    if (out.size() > kMaxLength) {
      out = out.substr(0, kMaxLength) + "...";
    }
    return detail::single_line(out);
  }

 private:
  std::ostringstream buffer_;  // declared first: constructed before previous_ is initialised
  std::streambuf* previous_;
};

/// Walks a node stream the way liboctomap reads it (depth first, children in index order)
/// without building a tree, and counts its nodes. Fails when the stream ends early or describes
/// nodes below the tree's 16 levels.
std::optional<std::string> check_nodes(std::string_view data, Encoding encoding,
                                       std::size_t payload_bytes, std::uint64_t& node_count) {
  struct Pending {
    unsigned depth;  ///< depth of the nodes still to read
    unsigned count;  ///< how many nodes at that depth the parent announced
  };
  std::vector<Pending> stack{{0, 1}};  // the root
  std::size_t pos = 0;
  node_count = 1;
  const std::size_t node_bytes = encoding == Encoding::binary ? 2 : payload_bytes + 1;
  while (!stack.empty()) {
    if (stack.back().count == 0) {
      stack.pop_back();
      continue;
    }
    --stack.back().count;
    const unsigned depth = stack.back().depth;
    if (data.size() - pos < node_bytes) {
      return "the node data ends early at byte " + std::to_string(pos) + " of " +
             std::to_string(data.size()) + " (truncated file?)";
    }
    unsigned children = 0;  // children that exist
    unsigned inner = 0;     // children whose own nodes follow in the stream
    if (encoding == Encoding::binary) {
      const unsigned codes =
          static_cast<unsigned char>(data[pos]) |
          (static_cast<unsigned>(static_cast<unsigned char>(data[pos + 1])) << 8);
      for (unsigned child = 0; child < 8; ++child) {
        const unsigned code = (codes >> (2 * child)) & 3u;  // 1 free, 2 occupied, 3 inner
        if (code != 0) {
          ++children;
        }
        if (code == 3) {
          ++inner;
        }
      }
      if (inner > 0 && depth + 1 >= kTreeDepth) {
        return "corrupt node data: nodes below the tree's " + std::to_string(kTreeDepth) +
               " levels";
      }
    } else {
      const auto mask = static_cast<unsigned char>(data[pos + payload_bytes]);
      children = static_cast<unsigned>(std::popcount(mask));
      inner = children;
      if (inner > 0 && depth >= kTreeDepth) {
        return "corrupt node data: nodes below the tree's " + std::to_string(kTreeDepth) +
               " levels";
      }
    }
    pos += node_bytes;
    node_count += children;
    if (inner > 0) {
      stack.push_back({depth + 1, inner});
    }
  }
  return std::nullopt;
}

/// A copy of the file with its header rewritten to name the tree "OcTree": liboctomap accepts
/// the deprecated id "1" but warns about it through fprintf(stderr), which cannot be captured.
std::string with_canonical_header(const Header& header, std::string_view data) {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  out << (header.encoding == Encoding::binary ? kBinaryFirstLine : kFullFirstLine)
      << "\nid OcTree\nsize " << header.size << "\nres " << header.resolution << "\ndata\n"
      << data;
  return std::move(out).str();
}

/// The grid of a tree's leaves: bounding box of the leaves' voxels, unknown elsewhere.
template <class Node>
Result<OccupancyGrid> tree_to_grid(const octomap::OccupancyOcTreeBase<Node>& tree,
                                   const std::string& path, const ReadOptions& options) {
  if (tree.getTreeDepth() != kTreeDepth) {
    return Result<OccupancyGrid>::failure(
        file_error(path, "unsupported tree depth " + std::to_string(tree.getTreeDepth())));
  }
  std::array<std::uint32_t, 3> lo{};
  std::array<std::uint32_t, 3> hi{};
  lo.fill(std::numeric_limits<std::uint32_t>::max());
  std::size_t leaves = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey key = it.getIndexKey();  // minimum corner of the leaf's voxels
    const std::uint32_t side = std::uint32_t{1} << (kTreeDepth - it.getDepth());
    for (unsigned a = 0; a < 3; ++a) {
      lo[a] = std::min<std::uint32_t>(lo[a], key[a]);
      hi[a] = std::max<std::uint32_t>(hi[a], key[a] + side - 1);
    }
    ++leaves;
  }
  if (leaves == 0) {
    return Result<OccupancyGrid>::failure(file_error(path, "the tree is empty (no leaves)"));
  }
  const std::array<std::int64_t, 3> size{std::int64_t{hi[0]} - lo[0] + 1,
                                         std::int64_t{hi[1]} - lo[1] + 1,
                                         std::int64_t{hi[2]} - lo[2] + 1};
  if (const auto problem = detail::grid_size_problem("the tree's bounding box is", "voxels",
                                                     size[0], size[1], size[2], true, options)) {
    return Result<OccupancyGrid>::failure(file_error(path, *problem));
  }
  const std::string size_text =
      std::to_string(size[0]) + " x " + std::to_string(size[1]) + " x " + std::to_string(size[2]);
  const double res = tree.getResolution();
  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(size[0]);
  geometry.size_y = static_cast<std::int32_t>(size[1]);
  geometry.size_z = static_cast<std::int32_t>(size[2]);
  geometry.resolution_m = res;
  // keyToCoord gives a voxel's centre; the grid's origin is the minimum corner of voxel `lo`.
  geometry.origin_m = Point{tree.keyToCoord(static_cast<octomap::key_type>(lo[0])) - 0.5 * res,
                            tree.keyToCoord(static_cast<octomap::key_type>(lo[1])) - 0.5 * res,
                            tree.keyToCoord(static_cast<octomap::key_type>(lo[2])) - 0.5 * res};
  if (!geometry.valid()) {
    return Result<OccupancyGrid>::failure(file_error(path, "cannot make a grid of " + size_text +
                                                               " cells at resolution " +
                                                               std::to_string(res) + " m"));
  }

  OccupancyGrid grid(geometry, CellState::unknown);
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const CellState state = tree.isNodeOccupied(*it) ? CellState::occupied : CellState::free;
    const octomap::OcTreeKey key = it.getIndexKey();
    const auto side = static_cast<std::int32_t>(std::uint32_t{1} << (kTreeDepth - it.getDepth()));
    const Cell corner{static_cast<std::int32_t>(key[0] - lo[0]),
                      static_cast<std::int32_t>(key[1] - lo[1]),
                      static_cast<std::int32_t>(key[2] - lo[2])};
    grid.fill(corner, Cell{corner.x + side - 1, corner.y + side - 1, corner.z + side - 1}, state);
  }
  return grid;
}

Result<OccupancyGrid> parse_unguarded(std::string_view bytes, const std::string& path,
                                      const ReadOptions& options, const CerrCapture& capture) {
  const auto failure = [&](std::string_view what) {
    std::string message = file_error(path, what);
    const std::string captured = capture.one_line();
    if (!captured.empty()) {
      message += " (liboctomap: " + captured + ")";
    }
    return Result<OccupancyGrid>::failure(std::move(message));
  };

  Header header;
  if (auto error = detail::octomap_format::parse_header(bytes, header)) {
    return failure(*error);
  }
  const std::string_view data = bytes.substr(header.data_offset);

  std::size_t payload_bytes = 0;
  if (header.encoding == Encoding::full) {
    const std::optional<std::size_t> payload =
        detail::octomap_format::full_payload_bytes(header.id);
    if (!payload) {
      return failure("unsupported OctoMap tree type " + quote(header.id) +
                     " (supported: OcTree, ColorOcTree, OcTreeStamped)");
    }
    payload_bytes = *payload;
  }
  // liboctomap's readBinary() reads nothing when the header announces no nodes; a `.ot` file of
  // an empty tree has no node data at all.
  if ((header.encoding == Encoding::binary && header.size == 0) ||
      (header.encoding == Encoding::full && header.size == 0 && data.empty())) {
    return failure("the tree is empty (no nodes)");
  }
  std::uint64_t node_count = 0;
  if (auto error = check_nodes(data, header.encoding, payload_bytes, node_count)) {
    return failure(*error);
  }
  // liboctomap rejects a `.bt` whose node count differs from the header (printing through
  // fprintf); it ignores the count of a `.ot`.
  if (header.encoding == Encoding::binary && node_count != header.size) {
    return failure("corrupt file: the header announces " + std::to_string(header.size) +
                   " nodes, the data holds " + std::to_string(node_count));
  }
  const auto stream = std::make_unique<std::istringstream>(
      header.id == "1" ? with_canonical_header(header, data) : std::string(bytes));

  if (header.encoding == Encoding::binary) {
    // The binary layout stores occupancy only, whatever tree type the header names.
    octomap::OcTree tree(header.resolution);
    if (!tree.readBinary(*stream)) {
      return failure("liboctomap could not read the binary tree");
    }
    return tree_to_grid(tree, path, options);
  }
  const std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(*stream));
  if (!tree) {
    return failure("liboctomap could not read the tree");
  }
  if (tree->size() != node_count) {
    return failure("liboctomap read " + std::to_string(tree->size()) + " nodes, expected " +
                   std::to_string(node_count));
  }
  if (const auto* t = dynamic_cast<const octomap::OcTree*>(tree.get())) {
    return tree_to_grid(*t, path, options);
  }
  if (const auto* t = dynamic_cast<const octomap::ColorOcTree*>(tree.get())) {
    return tree_to_grid(*t, path, options);
  }
  if (const auto* t = dynamic_cast<const octomap::OcTreeStamped*>(tree.get())) {
    return tree_to_grid(*t, path, options);
  }
  return failure("unsupported OctoMap tree type " + quote(tree->getTreeType()));
}

}  // namespace

namespace detail {

Result<OccupancyGrid> parse_octomap_with_liboctomap(std::string_view bytes, const std::string& name,
                                                    const ReadOptions& options) {
  return guarded<OccupancyGrid>(name, [&]() -> Result<OccupancyGrid> {
    const std::lock_guard<std::mutex> lock(g_cerr_mutex);
    const CerrCapture capture;
    return parse_unguarded(bytes, name, options, capture);
  });
}

}  // namespace detail

}  // namespace dsp::io
