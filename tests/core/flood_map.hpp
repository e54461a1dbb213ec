// A map on which a search floods everything: a free square with one cell walled in by its eight
// neighbours. D* Lite searches from the goal, so a plan from the walled-in cell to anywhere else
// touches every reachable cell before it reports no_path.
#pragma once

#include <cstdint>

#include "dsp/grid.hpp"

namespace dsp::test {

/// A free side x side 2D grid with the cell `walled` (not on the border) walled in.
inline OccupancyGrid flood_map(std::int32_t side, const Cell& walled) {
  GridGeometry g;
  g.size_x = g.size_y = side;
  OccupancyGrid grid(g);
  for (std::int32_t dx = -1; dx <= 1; ++dx) {
    for (std::int32_t dy = -1; dy <= 1; ++dy) {
      if (dx != 0 || dy != 0)
        grid.set(Cell{walled.x + dx, walled.y + dy, 0}, CellState::occupied);
    }
  }
  return grid;
}

}  // namespace dsp::test
