// `dsp render`: a PNG picture (and optionally a PLY point cloud) of a map with paths on it.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsp/io/image.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/path_reader.hpp"
#include "dsp/io/render.hpp"

namespace dsp::cli {
namespace {

struct RenderCliOptions {
  std::string map;
  std::string out;
  std::string paths;
  std::string start, goal, start_world, goal_world;
  PictureOptions picture;
  CostOptions cost;
  MemoryOptions memory;
  std::string smooth;  ///< "", "polyline" or "curve": also draw the planned path smoothed
  double smooth_spacing_m = 0.0;
};

/// The colour of smoothed paths: drawn over their grid path, in a colour no grid path gets
/// first.
constexpr dsp::io::Rgb kSmoothedRgb{20, 170, 60};

/// The successful paths of a `dsp plan --output json` file, checked against the map.
std::vector<dsp::io::RenderPath> read_paths(const std::string& file, const std::string& map,
                                            const GridGeometry& geo, std::size_t first_colour) {
  dsp::io::Result<std::vector<dsp::io::PathLine>> read = dsp::io::read_path_lines(file);
  if (!read)
    throw UsageError{read.error()};
  const bool three_d = !geo.is_2d();
  std::vector<dsp::io::RenderPath> paths;
  for (const dsp::io::PathLine& line : read.value()) {
    if (line.cells.empty())
      continue;
    const std::string where = file + ": line " + std::to_string(line.line);
    if (line.three_d != three_d) {
      throw UsageError{where + ": a " + (line.three_d ? "3D" : "2D") + " path on the " +
                       (three_d ? "3D" : "2D") + " map " + map};
    }
    for (const Cell& c : line.cells)
      require_inside(c, where, geo);
    dsp::io::RenderPath p;
    p.cells = line.cells;
    p.colour = dsp::io::path_colour(first_colour + paths.size());
    p.label = where;
    paths.push_back(std::move(p));
    if (!line.smoothed.empty()) {
      dsp::io::RenderPath q;
      q.line = line.smoothed;
      if (!three_d) {
        for (GridPoint& v : q.line)
          v.z = 0.5;  // [x, y] vertices of a 2D grid
      }
      q.colour = kSmoothedRgb;
      q.label = where + " smoothed " + line.smoothed_kind;
      paths.push_back(std::move(q));
    }
  }
  return paths;
}

int run_render(const RenderCliOptions& o) {
  if (o.out.empty() && o.picture.ply.empty())
    throw UsageError{"--out is missing: give --out FILE.png (and/or --ply FILE.ply)"};
  const bool has_start = !o.start.empty() || !o.start_world.empty();
  const bool has_goal = !o.goal.empty() || !o.goal_world.empty();
  check_endpoint_flags(o.start, o.start_world, "start", false);
  check_endpoint_flags(o.goal, o.goal_world, "goal", false);
  if (has_start != has_goal)
    throw UsageError{has_start ? "--goal is missing (--start needs it)"
                               : "--start is missing (--goal needs it)"};
  check_picture_options(o.picture);
  const CostParams params = to_params(o.cost);
  if (!o.smooth.empty() && !has_start)
    throw UsageError{
        "--smooth smooths the path planned from --start to --goal: give them "
        "(paths read with --paths are drawn with their own \"smoothed\" object)"};
  const std::optional<SmoothOptions> smoothing = smooth_options(o.smooth, o.smooth_spacing_m);

  OccupancyGrid map = load_map(o.map, o.memory);
  const GridGeometry geo = map.geometry();
  const bool three_d = !geo.is_2d();

  std::vector<dsp::io::RenderPath> paths;
  Cell start, goal;
  if (has_start) {
    start = endpoint(o.start, o.start_world, "start", geo);
    goal = endpoint(o.goal, o.goal_world, "goal", geo);
  }
  if (!o.paths.empty()) {
    paths = read_paths(o.paths, o.map, geo, has_start ? 1 : 0);
  }

  // The planner keeps the grid; render from its copy rather than holding two.
  Planner planner;
  const OccupancyGrid* grid = &map;
  if (has_start) {
    install_map(planner, std::move(map), params, o.map, o.memory);
    grid = &planner.grid();
    const PlanResult r = planner.plan(start, goal);
    dsp::io::RenderPath p;
    p.colour = dsp::io::path_colour(0);
    p.label = "plan " + cell_text(start, three_d) + " -> " + cell_text(goal, three_d);
    if (r.ok()) {
      p.cells = r.cells;
    } else {
      // Only the two markers, so the picture shows where the failed query was.
      p.cells = {start, goal};
      p.draw_line = false;
      std::cerr << "dsp: " << p.label << ": " << to_string(r.status)
                << " (start and goal marked, no path drawn)\n";
    }
    paths.insert(paths.begin(), std::move(p));
    if (smoothing && r.ok()) {
      const SmoothResult sm = smooth(planner, r.cells, *smoothing);
      if (!sm.ok())
        throw UsageError{"smoothing the planned path failed: " + std::string(to_string(sm.status))};
      dsp::io::RenderPath q;
      q.line = sm.vertices;
      q.colour = kSmoothedRgb;
      q.label = "smoothed " + std::string(to_string(sm.kind));
      paths.insert(paths.begin() + 1, std::move(q));
    }
  }

  const std::string said = write_pictures(*grid, paths, o.out, o.picture, o.map, params);
  std::cout << said << '\n';
  return 0;
}

}  // namespace

Command add_render_command(CLI::App& parent) {
  auto o = std::make_shared<RenderCliOptions>();
  CLI::App* app = parent.add_subcommand(
      "render",
      "Draw a map (2D, or a top-down view of a 3D map) and paths into a PNG image; smoothed paths "
      "(dsp plan --smooth) are drawn in green over their grid path");
  app->add_option("--map", o->map,
                  "Map file: .map, .3dmap (Moving AI), .yaml (ROS map_server), .bt/.ot (OctoMap)")
      ->required();
  app->add_option("--out", o->out, "PNG file to write");
  app->add_option("--paths", o->paths,
                  "JSON lines from 'dsp plan --output json'; lines with status 'ok' are drawn");
  app->add_option("--start", o->start, "Plan and draw a path from this cell X,Y or X,Y,Z");
  app->add_option("--goal", o->goal, "... to this cell X,Y or X,Y,Z");
  app->add_option("--start-world", o->start_world, "Start position x,y[,z] in metres");
  app->add_option("--goal-world", o->goal_world, "Goal position x,y[,z] in metres");
  app->add_option("--smooth", o->smooth,
                  "With --start/--goal: also draw the path smoothed, polyline or curve (green)");
  app->add_option("--smooth-spacing", o->smooth_spacing_m,
                  "With --smooth curve: distance between curve samples, metres (0: one cell)")
      ->capture_default_str();
  add_picture_options(*app, o->picture);
  add_cost_options(*app, o->cost);
  add_memory_option(*app, o->memory);
  return Command{app, [o] { return run_render(*o); }};
}

}  // namespace dsp::cli
