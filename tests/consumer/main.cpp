// Plans on a 2D grid built in code, reads a map through dsp::io and decodes an OctoMap message
// body (without liboctomap): exits 0 when all work.
#include <dsp/dsp.hpp>
#include <dsp/io/map_reader.hpp>
#include <dsp/io/octomap_message.hpp>

#include <cstdio>
#include <string>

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
  // A binary stream: child 0 inner down to depth 15, whose child 0 is an occupied voxel.
  std::string stream;
  for (int depth = 0; depth < 15; ++depth)
    stream += std::string("\x03\x00", 2);
  stream += std::string("\x02\x00", 2);
  const auto voxel =
      dsp::io::decode_octomap_message({"OcTree", 0.1, true, stream}, "/octomap_binary");
  if (!voxel.ok() || voxel.value().size() != 1 || voxel.value()[0] != dsp::CellState::occupied)
    return 4;
  std::printf("consumer: %s, cost %.3f over %zu cells\n",
              std::string(dsp::to_string(r.status)).c_str(), r.cost, r.cells.size());
  return 0;
}
