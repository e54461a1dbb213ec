// octomap_msgs/Octomap messages to dsp grids, without ROS types.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "dsp/grid.hpp"
#include "dsp/io/result.hpp"

namespace dsp::node {

/// The fields of an octomap_msgs/Octomap that the conversion reads (views into the message).
struct OctomapFields {
  std::string_view id;      ///< the tree class: OcTree, ColorOcTree, ...
  double resolution = 0.0;  ///< metres
  bool binary = true;       ///< binary (.bt) or full (.ot) node stream
  std::string_view data;    ///< the node stream, without a file header
};

/// The grid of the tree's bounding box (as dsp::io::read_octomap builds it from a file, through
/// dsp::io::decode_octomap_message), or a one-line reason naming `name`. A grid of more than
/// `max_grid_bytes` (0: the reader's default bound) is refused before it is allocated.
[[nodiscard]] io::Result<OccupancyGrid> grid_from_octomap(const OctomapFields& msg,
                                                          const std::string& name,
                                                          std::uint64_t max_grid_bytes = 0);

}  // namespace dsp::node
