// Map messages to dsp grids, without ROS types: the ROS layer passes the message's fields.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "dsp/grid.hpp"
#include "dsp/io/result.hpp"

namespace dsp::node {

/// The fields of a nav_msgs/OccupancyGrid that the conversion reads.
struct OccupancyGridFields {
  std::uint32_t width = 0;   ///< info.width, cells along x
  std::uint32_t height = 0;  ///< info.height, cells along y
  double resolution = 0.0;   ///< info.resolution, metres per cell
  double origin_x = 0.0;     ///< info.origin.position, metres (the corner of cell (0, 0))
  double origin_y = 0.0;
  double origin_z = 0.0;
  /// info.origin.orientation as a quaternion (x, y, z, w); only the identity (no rotation) is
  /// accepted, up to 1e-6.
  double qx = 0.0, qy = 0.0, qz = 0.0, qw = 1.0;
  std::span<const std::int8_t> data;  ///< row-major, row 0 at origin_y, values -1 or 0..100
};

/// Thresholds of the trinary interpretation (the node's lower_thresh and upper_thresh).
struct Thresholds {
  int lower = 59;  ///< 0 <= value < lower: free
  int upper = 60;  ///< value > upper: occupied; -1 and everything else: unknown
};

/// The cell state of one OccupancyGrid value.
[[nodiscard]] CellState classify(std::int8_t value, const Thresholds& t);

/// A 2D grid (size_z 1) with cell (x, y) = data[x + width * y]. Fails, with a one-line reason
/// naming `name`, on a zero size, a non-positive or non-finite resolution, a rotated origin, a
/// data size other than width * height, or a grid larger than `max_cells`.
[[nodiscard]] io::Result<OccupancyGrid> grid_from_occupancy(const OccupancyGridFields& msg,
                                                            const Thresholds& thresholds,
                                                            const std::string& name,
                                                            std::uint64_t max_cells = 1u << 31);

}  // namespace dsp::node
