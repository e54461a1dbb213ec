// The OctoMap file layout shared by the OctoMap decoder (octomap_reader.cpp) and the
// liboctomap-based reader kept as its oracle (octomap_oracle.cpp): the header of a `.bt` / `.ot`
// file, parsed exactly as liboctomap 1.9 parses it, and the node payload of each tree type.
// Private to dsp::io (not installed).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace dsp::io::detail::octomap_format {

/// Depth of every liboctomap 1.9 tree: 16 levels below the root, 2^16 voxels per axis.
inline constexpr unsigned kTreeDepth = 16;
/// The key of the voxel whose minimum corner is the world origin (liboctomap's tree_max_val).
inline constexpr int kKeyOffset = 1 << (kTreeDepth - 1);

inline constexpr std::string_view kBinaryFirstLine = "# Octomap OcTree binary file";
inline constexpr std::string_view kFullFirstLine = "# Octomap OcTree file";

/// How the node stream after the header is encoded.
enum class Encoding {
  binary,  ///< `.bt`: 2 bits per child (free leaf, occupied leaf, inner node), max-likelihood
  full,    ///< `.ot`: each node's payload, then one byte flagging which children exist
};

struct Header {
  Encoding encoding = Encoding::binary;
  std::string id;     ///< tree type named by the header (empty for a pre-1.0 binary file)
  unsigned size = 0;  ///< number of nodes announced
  double resolution = 0.0;
  std::size_t data_offset = 0;  ///< first byte of the node stream
};

/// Reads the header of the file held in `bytes` (not copied) the way liboctomap's readBinary()
/// and AbstractOcTree::read() do, including the binary layout of OctoMap < 1.0 (int32 3, the
/// resolution as a double, the node count as uint32). Returns why it is not an OctoMap header
/// (one line, without the file's name), or nullopt with `header` filled; the resolution is then
/// a positive finite number.
[[nodiscard]] std::optional<std::string> parse_header(std::string_view bytes, Header& header);

/// Bytes of one node's payload in a full (`.ot`) stream, by tree type ("1" is liboctomap's
/// deprecated name of OcTree); nullopt for the types that cannot become a grid. liboctomap 1.9
/// writes an OcTreeStamped node's log-odds only, not its time stamp.
[[nodiscard]] std::optional<std::size_t> full_payload_bytes(std::string_view id);

/// The tree types full_payload_bytes() knows, for error messages.
inline constexpr std::string_view kFullTreeTypes = "OcTree, ColorOcTree, OcTreeStamped";

}  // namespace dsp::io::detail::octomap_format
