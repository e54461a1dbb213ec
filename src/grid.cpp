#include "dsp/grid.hpp"

#include <algorithm>
#include <string>
#include <utility>

namespace dsp {

OccupancyGrid::OccupancyGrid(const GridGeometry& geometry, CellState fill) : geometry_(geometry) {
  if (!geometry.valid()) {
    throw std::invalid_argument(
        "dsp::OccupancyGrid: invalid geometry (sizes must be positive, "
        "resolution positive and finite, cell count below 2^32)");
  }
  cells_.assign(geometry.cell_count(), fill);
}

OccupancyGrid::OccupancyGrid(const GridGeometry& geometry, std::vector<CellState> cells)
    : geometry_(geometry), cells_(std::move(cells)) {
  if (!geometry.valid()) {
    throw std::invalid_argument(
        "dsp::OccupancyGrid: invalid geometry (sizes must be positive, "
        "resolution positive and finite, cell count below 2^32)");
  }
  if (cells_.size() != geometry.cell_count()) {
    throw std::invalid_argument("dsp::OccupancyGrid: " + std::to_string(cells_.size()) +
                                " cells given for a geometry of " +
                                std::to_string(geometry.cell_count()));
  }
}

std::size_t OccupancyGrid::count(CellState s) const {
  return static_cast<std::size_t>(std::count(cells_.begin(), cells_.end(), s));
}

}  // namespace dsp
