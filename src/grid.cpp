#include "dsp/grid.hpp"

#include <algorithm>

namespace dsp {

OccupancyGrid::OccupancyGrid(const GridGeometry& geometry, CellState fill) : geometry_(geometry) {
  if (!geometry.valid()) {
    throw std::invalid_argument(
        "dsp::OccupancyGrid: invalid geometry (sizes must be positive, "
        "resolution positive and finite, cell count below 2^32)");
  }
  cells_.assign(geometry.cell_count(), fill);
}

std::size_t OccupancyGrid::count(CellState s) const {
  return static_cast<std::size_t>(std::count(cells_.begin(), cells_.end(), s));
}

}  // namespace dsp
