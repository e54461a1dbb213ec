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
#include "dsp/io/updates.hpp"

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
  std::string updates;  ///< --html: the stages of the map (and of the planned path)
};

/// The colour of smoothed paths: drawn over their grid path, in a colour no grid path gets
/// first.
constexpr dsp::io::Rgb kSmoothedRgb{20, 170, 60};

/// The paths of a `dsp plan --output json` file, checked against the map: for the PNG and PLY
/// (`png`) and for the page (`html`, with each line's stage, cost and length).
void read_paths(const std::string& file, const std::string& map, const GridGeometry& geo,
                std::size_t first_colour, std::vector<dsp::io::RenderPath>& png,
                std::vector<dsp::io::HtmlPath>& html) {
  dsp::io::Result<std::vector<dsp::io::PathLine>> read = dsp::io::read_path_lines(file);
  if (!read)
    throw UsageError{read.error()};
  const bool three_d = !geo.is_2d();
  std::size_t drawn = 0;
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
    // One colour per query, so that its path keeps its colour from stage to stage.
    const std::size_t colour =
        first_colour + (line.query >= 0 ? static_cast<std::size_t>(line.query) : drawn);
    ++drawn;
    dsp::io::RenderPath p;
    p.cells = line.cells;
    p.colour = dsp::io::path_colour(colour);
    p.label = where;
    std::string name = "line " + std::to_string(line.line);
    if (line.query >= 0)
      name += ", query " + std::to_string(line.query);
    dsp::io::HtmlPath h;
    h.cells = line.cells;
    h.colour = p.colour;
    h.label = name;
    h.stage = static_cast<std::int32_t>(line.stage);
    h.status = "ok";
    h.cost = line.cost;
    h.length_m = line.length_m;
    png.push_back(std::move(p));
    html.push_back(std::move(h));
    if (!line.smoothed.empty()) {
      dsp::io::RenderPath q;
      q.line = line.smoothed;
      if (!three_d) {
        for (GridPoint& v : q.line)
          v.z = 0.5;  // [x, y] vertices of a 2D grid
      }
      q.colour = kSmoothedRgb;
      q.label = where + " smoothed " + line.smoothed_kind;
      dsp::io::HtmlPath hs;
      hs.line = q.line;
      hs.colour = kSmoothedRgb;
      hs.kind = dsp::io::HtmlPathKind::smoothed;
      hs.label = name + ", smoothed " + line.smoothed_kind;
      hs.stage = static_cast<std::int32_t>(line.stage);
      hs.cost = line.smoothed_cost;
      hs.length_m = line.smoothed_length_m;
      png.push_back(std::move(q));
      html.push_back(std::move(hs));
    }
  }
}

/// "C_f 1, C_u 10000, risk radius 2 (released)[, robot radius 0.3 m]".
std::string cost_note(const CostParams& p) {
  std::ostringstream os;
  os << "C_f " << p.free_cost << ", C_u " << p.unknown_cost << ", risk radius "
     << p.risk_radius_cells << " (" << to_string(p.risk_formula) << ")";
  if (p.robot_radius_m > 0.0)
    os << ", robot radius " << p.robot_radius_m << " m";
  return os.str();
}

int run_render(const RenderCliOptions& o) {
  if (o.out.empty() && o.picture.ply.empty() && o.picture.html.empty())
    throw UsageError{
        "--out is missing: give --out FILE.png (and/or --ply FILE.ply, --html FILE.html)"};
  if (!o.updates.empty() && o.picture.html.empty())
    throw UsageError{"--updates shows the stages of the map on the page of --html: give --html"};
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
  check_robot_radius(params, map.geometry(), o.map);
  const GridGeometry geo = map.geometry();
  const bool three_d = !geo.is_2d();

  std::vector<dsp::io::RenderPath> paths;
  std::vector<dsp::io::HtmlPath> page_paths;
  Cell start, goal;
  if (has_start) {
    start = endpoint(o.start, o.start_world, "start", geo);
    goal = endpoint(o.goal, o.goal_world, "goal", geo);
  }
  if (!o.paths.empty())
    read_paths(o.paths, o.map, geo, has_start ? 1 : 0, paths, page_paths);

  // The page's stages: the map, then each batch of --updates (or, without --updates, as many
  // as the stages of the --paths lines, with no map changes).
  std::vector<dsp::io::HtmlStage> stages;
  if (!o.updates.empty()) {
    auto read = dsp::io::read_updates(o.updates, geo);
    if (!read)
      throw UsageError{read.error()};
    stages.push_back({"the map", {}});
    for (std::size_t k = 0; k < read.value().size(); ++k)
      stages.push_back({"batch " + std::to_string(k + 1) + " of " +
                            o.updates.substr(o.updates.find_last_of('/') + 1),
                        std::move(read.value()[k])});
  }
  std::int32_t path_stages = 0;
  for (const dsp::io::HtmlPath& p : page_paths)
    path_stages = std::max(path_stages, p.stage + 1);
  if (!stages.empty() && path_stages > static_cast<std::int32_t>(stages.size())) {
    throw UsageError{o.paths + ": a path of stage " + std::to_string(path_stages - 1) + ", but " +
                     o.updates + " gives stages 0 to " + std::to_string(stages.size() - 1)};
  }
  if (stages.empty() && path_stages > 1) {
    for (std::int32_t k = 0; k < path_stages; ++k)
      stages.push_back({"stage " + std::to_string(k) + " (map changes not given: --updates)", {}});
  }
  const bool staged = stages.size() > 1;

  // The planner keeps the grid; render from its copy rather than holding two (the page of a
  // staged plan needs the first map, which the planner's copy leaves behind).
  Planner planner;
  std::optional<OccupancyGrid> first_map;
  const OccupancyGrid* grid = &map;
  if (has_start) {
    if (staged && !o.picture.html.empty())
      first_map = map;
    install_map(planner, std::move(map), params, o.map, o.memory, first_map ? geo.cell_count() : 0);
    grid = &planner.grid();
    const std::string label =
        "plan " + cell_text(start, three_d) + " -> " + cell_text(goal, three_d);
    std::vector<dsp::io::RenderPath> planned;  // the last stage's, for the PNG and PLY
    for (std::size_t k = 0; k < std::max<std::size_t>(1, stages.size()); ++k) {
      if (k > 0 && planner.update_cells(stages[k].changes) != Status::ok)
        throw UsageError{o.updates + ": batch " + std::to_string(k) + " was refused"};
      const PlanResult r = k == 0 ? planner.plan(start, goal) : planner.plan();
      planned.clear();
      dsp::io::RenderPath p;
      p.colour = dsp::io::path_colour(0);
      p.label = label;
      dsp::io::HtmlPath h;
      h.colour = p.colour;
      h.label = label;
      h.stage = staged ? static_cast<std::int32_t>(k) : -1;
      h.status = std::string(to_string(r.status));
      if (r.ok()) {
        p.cells = r.cells;
        h.cost = r.cost;
        h.length_m = r.length_m;
      } else {
        // Only the two markers, so the picture shows where the failed query was.
        p.cells = {start, goal};
        p.draw_line = false;
        std::cerr << "dsp: " << p.label << (staged ? ", stage " + std::to_string(k) : "") << ": "
                  << to_string(r.status) << " (start and goal marked, no path drawn)\n";
      }
      h.cells = p.cells;
      planned.push_back(std::move(p));
      page_paths.push_back(std::move(h));
      if (smoothing && r.ok()) {
        const SmoothResult sm = smooth(planner, r.cells, *smoothing);
        if (!sm.ok())
          throw UsageError{"smoothing the planned path failed: " +
                           std::string(to_string(sm.status))};
        dsp::io::RenderPath q;
        q.line = sm.vertices;
        q.colour = kSmoothedRgb;
        q.label = "smoothed " + std::string(to_string(sm.kind));
        dsp::io::HtmlPath hs;
        hs.line = sm.vertices;
        hs.colour = kSmoothedRgb;
        hs.kind = dsp::io::HtmlPathKind::smoothed;
        hs.label = q.label;
        hs.stage = staged ? static_cast<std::int32_t>(k) : -1;
        hs.status = "ok";
        hs.cost = sm.cost;
        hs.length_m = sm.length_m;
        planned.push_back(std::move(q));
        page_paths.push_back(std::move(hs));
      }
    }
    paths.insert(paths.begin(), planned.begin(), planned.end());
  }

  std::string said;
  if (!o.out.empty() || !o.picture.ply.empty())
    said = write_pictures(*grid, paths, o.out, o.picture, o.map, params);
  if (!o.picture.html.empty()) {
    const OccupancyGrid& first = first_map ? *first_map : *grid;
    const std::string page =
        write_page(first, stages, page_paths, o.picture, o.map, params, {cost_note(params)});
    said += (said.empty() ? "" : "; ") + page;
  }
  std::cout << said << '\n';
  return 0;
}

}  // namespace

Command add_render_command(CLI::App& parent) {
  auto o = std::make_shared<RenderCliOptions>();
  CLI::App* app = parent.add_subcommand(
      "render",
      "Draw a map and paths: a PNG image (2D, or a top-down view of a 3D map), a PLY point cloud "
      "and/or a self-contained 3D HTML page; smoothed paths (dsp plan --smooth) are drawn in "
      "green over their grid path");
  app->add_option("--map", o->map,
                  "Map file: .map, .3dmap (Moving AI), .yaml (ROS map_server), .bt/.ot (OctoMap)")
      ->required();
  app->add_option("--out", o->out, "PNG file to write (at least one of --out, --ply, --html)");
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
  app->add_option("--updates", o->updates,
                  "With --html: map changes in batches, as for dsp plan --updates; the page gets "
                  "a stage slider (the map, then each batch: the changed cells and the path "
                  "replanned from --start to --goal). Lines of --paths with a \"stage\" (dsp plan "
                  "--updates --output json) are shown at their stage");
  add_picture_options(*app, o->picture);
  add_cost_options(*app, o->cost);
  add_memory_option(*app, o->memory);
  return Command{app, [o] { return run_render(*o); }};
}

}  // namespace dsp::cli
