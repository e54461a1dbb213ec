#include "dsp_node/octomap_convert.hpp"

namespace dsp::node {

// TEMPORARY until dsp::io::decode_octomap_message (issue 11) is merged: refuses every message.
io::Result<OccupancyGrid> grid_from_octomap(const OctomapFields&, const std::string& name) {
  return io::Result<OccupancyGrid>::failure(
      name + ": octomap messages are not supported by this build yet");
}

}  // namespace dsp::node
