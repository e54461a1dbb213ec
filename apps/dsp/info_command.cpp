// `dsp info`: a map's size, resolution and cell counts.
#include <cstdio>
#include <memory>
#include <string>

#include "cli.hpp"
#include "dsp/io/map_reader.hpp"

namespace dsp::cli {
namespace {

int run_info(const std::string& path) {
  const OccupancyGrid grid = load_map(path);
  const GridGeometry& g = grid.geometry();
  std::printf("%s: %s grid %d x %d x %d cells, resolution %g m, origin (%g, %g, %g) m\n",
              path.c_str(), g.is_2d() ? "2D" : "3D", g.size_x, g.size_y, g.size_z, g.resolution_m,
              g.origin_m.x, g.origin_m.y, g.origin_m.z);
  std::printf("cells: %zu free, %zu unknown, %zu occupied\n", grid.count(CellState::free),
              grid.count(CellState::unknown), grid.count(CellState::occupied));
  return 0;
}

}  // namespace

Command add_info_command(CLI::App& parent) {
  auto map = std::make_shared<std::string>();
  CLI::App* info = parent.add_subcommand("info", "Print a map's size, resolution and cell counts");
  info->add_option("--map", *map, "Map file")->required();
  return Command{info, [map] { return run_info(*map); }};
}

}  // namespace dsp::cli
