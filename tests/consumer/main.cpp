// Plans on a 2D grid built in code and reads a map through dsp::io: exits 0 when both work.
#include <dsp/dsp.hpp>
#include <dsp/io/map_reader.hpp>

#include <cstdio>

int main() {
  dsp::GridGeometry geometry;
  geometry.size_x = 10;
  geometry.size_y = 5;
  dsp::OccupancyGrid grid(geometry);
  for (std::int32_t y = 0; y < 4; ++y)
    grid.set(dsp::Cell{5, y, 0}, dsp::CellState::occupied);
  dsp::Planner planner;
  if (planner.set_map(grid) != dsp::Status::ok)
    return 1;
  const dsp::PlanResult r = planner.plan(dsp::Cell{0, 0, 0}, dsp::Cell{9, 0, 0});
  if (!r.ok())
    return 2;
  const auto missing = dsp::io::read_map("/nonexistent.map");
  if (missing.ok())
    return 3;
  std::printf("consumer: %s, cost %.3f over %zu cells\n",
              std::string(dsp::to_string(r.status)).c_str(), r.cost, r.cells.size());
  return 0;
}
