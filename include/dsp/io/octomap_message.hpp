// OctoMap node streams held in memory, such as the body of an octomap_msgs/Octomap message (what
// octomap_server publishes): decoded straight into a grid, without files and without liboctomap.
#pragma once

#include <string>
#include <string_view>

#include "dsp/grid.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/result.hpp"

namespace dsp::io {

/// The body of an octomap_msgs/Octomap message (what the ROS node receives). Views only: the
/// caller keeps the bytes alive during decode_octomap_message().
struct OctomapMessage {
  std::string_view id;      ///< tree type: "OcTree", "ColorOcTree", "OcTreeStamped", ...
  double resolution = 0.0;  ///< metres
  bool binary = true;       ///< true: binary stream (2 bits per child); false: full stream
  std::string_view data;    ///< the node stream (the message's int8[] data as bytes)
};

/// Decodes a message body into a grid exactly as read_octomap() decodes the same tree from a file
/// (the file's node stream is the message's data; the header's id and resolution are the
/// message's): occupied leaves occupied, other leaves free, absent space unknown; the grid spans
/// the bounding box of the leaves at the message's resolution.
///
/// A binary stream holds occupancy only and is read whatever `id` says (as octomap_msgs and
/// liboctomap's readBinary() do). A full stream's node layout depends on the tree type: OcTree,
/// ColorOcTree and OcTreeStamped are known; any other id is an error naming it. Unlike a `.bt`
/// file, a message carries no node count, so none is checked; bytes after the tree are ignored.
///
/// `name` names the source in errors (e.g. the topic). Never throws; errors are one line starting
/// with `name`: empty or truncated streams, nodes below the tree's 16 levels, a resolution that is
/// not a positive finite number, a tree whose blocks would need more than options.max_grid_bytes
/// (refused before its cells are written; see ReadOptions). Costs the grid's blocks, two passes
/// over the stream and the first pass's list of the boxes it will write.
[[nodiscard]] Result<OccupancyGrid> decode_octomap_message(const OctomapMessage& message,
                                                           const std::string& name,
                                                           const ReadOptions& options = {});

}  // namespace dsp::io
