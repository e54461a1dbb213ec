// `dsp info`: a map's size, resolution and cell counts, and how long reading it took.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli.hpp"
#include "dsp/io/map_reader.hpp"

namespace dsp::cli {
namespace {

int run_info(const std::string& path, const MemoryOptions& memory, double robot_radius_m) {
  if (!std::isfinite(robot_radius_m) || robot_radius_m < 0.0)
    throw UsageError{"--robot-radius: expected a finite number of metres >= 0"};
  const auto start = std::chrono::steady_clock::now();
  const OccupancyGrid grid = load_map(path, memory);
  const std::chrono::duration<double> read_time = std::chrono::steady_clock::now() - start;
  const GridGeometry& g = grid.geometry();
  std::printf("%s: %s grid %d x %d x %d cells, resolution %g m, origin (%g, %g, %g) m\n",
              path.c_str(), g.is_2d() ? "2D" : "3D", g.size_x, g.size_y, g.size_z, g.resolution_m,
              g.origin_m.x, g.origin_m.y, g.origin_m.z);
  std::printf("cells: %zu free, %zu unknown, %zu occupied\n", grid.count(CellState::free),
              grid.count(CellState::unknown), grid.count(CellState::occupied));
  CostParams params;
  params.robot_radius_m = robot_radius_m;
  if (robot_radius_m > 0.0) {
    check_robot_radius(params, g, path);
    std::printf("robot radius %g m (%g cells): %zu cells blocked besides the occupied ones\n",
                robot_radius_m, robot_radius_m / g.resolution_m,
                count_clearance_cells(grid, robot_radius_m));
  }
  std::printf("read in %.1f ms (file to grid)\n", read_time.count() * 1e3);
  std::printf(
      "planning on it takes about %.1f MB (the grid and its cost layer), plus about 8 "
      "bytes for every cell a search touches\n",
      static_cast<double>(Planner::memory_estimate(grid, params)) / 1e6);
  return 0;
}

}  // namespace

Command add_info_command(CLI::App& parent) {
  struct InfoOptions {
    std::string map;
    MemoryOptions memory;
    double robot_radius_m = 0.0;
  };
  auto o = std::make_shared<InfoOptions>();
  CLI::App* info =
      parent.add_subcommand("info", "Print a map's size, resolution, cell counts and read time");
  info->add_option("--map", o->map, "Map file")->required();
  add_memory_option(*info, o->memory);
  info->add_option("--robot-radius", o->robot_radius_m,
                   "Robot radius in metres: also count the cells it blocks (see dsp plan)");
  return Command{info, [o] { return run_info(o->map, o->memory, o->robot_radius_m); }};
}

}  // namespace dsp::cli
