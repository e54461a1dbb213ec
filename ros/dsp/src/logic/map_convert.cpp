#include "dsp_node/map_convert.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace dsp::node {

CellState classify(std::int8_t value, const Thresholds& t) {
  const int v = value;
  if (v > t.upper) {
    return CellState::occupied;
  }
  if (v >= 0 && v < t.lower) {
    return CellState::free;
  }
  return CellState::unknown;
}

io::Result<OccupancyGrid> grid_from_occupancy(const OccupancyGridFields& msg,
                                              const Thresholds& thresholds, const std::string& name,
                                              std::uint64_t max_cells) {
  auto fail = [&](const std::string& why) {
    return io::Result<OccupancyGrid>::failure(name + ": " + why);
  };
  if (msg.width == 0 || msg.height == 0) {
    return fail("empty grid (info.width " + std::to_string(msg.width) + ", info.height " +
                std::to_string(msg.height) + ")");
  }
  if (!(std::isfinite(msg.resolution) && msg.resolution > 0.0)) {
    return fail("info.resolution must be a positive number");
  }
  if (!(std::isfinite(msg.origin_x) && std::isfinite(msg.origin_y) &&
        std::isfinite(msg.origin_z))) {
    return fail("info.origin.position is not finite");
  }
  constexpr double kTolerance = 1e-6;
  if (std::abs(msg.qx) > kTolerance || std::abs(msg.qy) > kTolerance ||
      std::abs(msg.qz) > kTolerance || std::abs(std::abs(msg.qw) - 1.0) > kTolerance) {
    return fail("info.origin.orientation is a rotation; only axis-aligned grids are supported");
  }
  const std::uint64_t cells = std::uint64_t{msg.width} * msg.height;
  if (msg.data.size() != cells) {
    return fail("data holds " + std::to_string(msg.data.size()) + " values, info says " +
                std::to_string(msg.width) + " x " + std::to_string(msg.height) + " = " +
                std::to_string(cells));
  }
  if (cells > max_cells || msg.width > 0x7fffffffu || msg.height > 0x7fffffffu) {
    return fail(std::to_string(cells) + " cells exceed the limit of " + std::to_string(max_cells));
  }
  GridGeometry g;
  g.size_x = static_cast<std::int32_t>(msg.width);
  g.size_y = static_cast<std::int32_t>(msg.height);
  g.size_z = 1;
  g.resolution_m = msg.resolution;
  g.origin_m = {msg.origin_x, msg.origin_y, msg.origin_z};
  if (!g.valid()) {
    return fail("invalid grid geometry");
  }
  std::vector<CellState> states(cells);
  for (std::size_t i = 0; i < cells; ++i) {
    states[i] = classify(msg.data[i], thresholds);
  }
  return OccupancyGrid(g, std::move(states));
}

}  // namespace dsp::node
