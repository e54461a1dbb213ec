#include "dsp_node/octomap_convert.hpp"

#include "dsp/io/octomap_message.hpp"

namespace dsp::node {

io::Result<OccupancyGrid> grid_from_octomap(const OctomapFields& msg, const std::string& name,
                                            std::uint64_t max_grid_bytes) {
  io::OctomapMessage m;
  m.id = msg.id;
  m.resolution = msg.resolution;
  m.binary = msg.binary;
  m.data = msg.data;
  io::ReadOptions options;
  if (max_grid_bytes > 0) {
    options.max_grid_bytes = max_grid_bytes;
  }
  return io::decode_octomap_message(m, name, options);
}

}  // namespace dsp::node
