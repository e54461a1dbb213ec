// A map on which every search floods: a free square cut in two by a wall. A plan from one half
// to the other has no path, and both of the planner's searches, the backward one from the goal
// and the forward one from the start (detail/race.cpp), touch every cell of their half before
// either can report no_path.
#pragma once

#include <cstdint>

#include "dsp/grid.hpp"

namespace dsp::test {

/// A free side x side 2D grid with the column x = wall_x occupied.
inline OccupancyGrid flood_map(std::int32_t side, std::int32_t wall_x) {
  GridGeometry g;
  g.size_x = g.size_y = side;
  OccupancyGrid grid(g);
  for (std::int32_t y = 0; y < side; ++y)
    grid.set(Cell{wall_x, y, 0}, CellState::occupied);
  return grid;
}

}  // namespace dsp::test
