// Pictures shared by `dsp render` and `dsp simulate`: PNG and PLY output of a grid with paths.
#include <algorithm>
#include <cctype>
#include <sstream>

#include "cli.hpp"
#include "dsp/io/image.hpp"

namespace dsp::cli {
namespace {

/// The lower-cased extension of the last path component, with its dot, or "".
std::string extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = name.find_last_of('.');
  if (dot == std::string::npos || dot == 0)
    return {};
  std::string ext = name.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

void add_picture_options(CLI::App& app, PictureOptions& o) {
  app.add_option("--scale", o.scale,
                 "Pixels per cell; 0: automatic (longer side up to 1600 px, at least 1 px/cell)")
      ->capture_default_str();
  app.add_flag(
      "--no-risk", o.no_risk,
      "Do not colour cells by their risk cost (2D PNGs); no risk layer on the --html page");
  app.add_option("--y-axis", o.y_axis,
                 "auto (up for .yaml/.yml/.bt/.ot maps, down otherwise), up (y = 0 at the "
                 "bottom) or down (y = 0 at the top)")
      ->capture_default_str();
  app.add_option("--ply", o.ply,
                 "Also write an ASCII PLY point cloud: occupied voxels by height, path cells");
  app.add_flag("--ply-unknown", o.ply_unknown, "Include unknown voxels (grey) in --ply");
  app.add_option("--html", o.html,
                 "Also write one self-contained HTML page (three.js, opens from disk in any "
                 "browser, no network): the occupied voxels (their surface on 3D maps) coloured "
                 "by height, the risk layer and the unknown space next to free space (toggles), "
                 "every path with start and goal, a legend and scale bar; orbit, pan and zoom "
                 "with the mouse, top-down and side views, a z clipping slider, and a stage "
                 "slider for --updates and missions. Layers above 250,000 (occupied), 200,000 "
                 "(risk) or 150,000 (unknown) cubes are merged into 2x2x2, 4x4x4, ... blocks");
}

std::string write_page(const OccupancyGrid& map, const std::vector<io::HtmlStage>& stages,
                       const std::vector<io::HtmlPath>& paths, const PictureOptions& o,
                       const std::string& map_path, const CostParams& params,
                       const std::vector<std::string>& notes) {
  io::HtmlOptions ho;
  const auto slash = map_path.find_last_of('/');
  ho.title = slash == std::string::npos ? map_path : map_path.substr(slash + 1);
  ho.notes = notes;
  ho.params = params;
  ho.draw_risk = !o.no_risk;
  ho.flip_y = !y_axis_up(o, map_path);
  const io::Result<io::HtmlSummary> written = io::write_html(o.html, map, stages, paths, ho);
  if (!written)
    throw UsageError{written.error()};
  const io::HtmlSummary& s = written.value();
  std::ostringstream said;
  said << "wrote " << o.html << " (" << s.bytes << " bytes: " << s.occupied.cubes
       << " occupied cubes";
  if (s.occupied.block > 1)
    said << " of " << s.occupied.block << " cells a side";
  said << ", " << s.risk.cubes << " risk, " << s.unknown.cubes << " unknown, " << s.paths
       << " paths";
  if (s.stages > 1)
    said << ", " << s.stages << " stages, showing stage " << s.initial_stage;
  if (params.robot_radius_m > 0.0)
    said << ", " << s.blocked.cubes << " blocked by the robot radius";
  said << ")";
  return said.str();
}

void check_picture_options(const PictureOptions& o) {
  if (o.scale < 0) {
    throw UsageError{"--scale: must be at least 1 (or 0 for automatic), got " +
                     std::to_string(o.scale)};
  }
  if (o.y_axis != "auto" && o.y_axis != "up" && o.y_axis != "down")
    throw UsageError{"--y-axis: expected 'auto', 'up' or 'down', got '" + o.y_axis + "'"};
}

bool y_axis_up(const PictureOptions& o, const std::string& map_path) {
  if (o.y_axis == "up")
    return true;
  if (o.y_axis == "down")
    return false;
  // ROS map_server images have y = 0 at the bottom; OctoMaps live in a metric world frame
  // (x right, y up seen from above).
  const std::string ext = extension(map_path);
  return ext == ".yaml" || ext == ".yml" || ext == ".bt" || ext == ".ot";
}

std::int32_t default_scale(const GridGeometry& geo) {
  const std::int32_t longer = std::max(geo.size_x, geo.size_y);
  return std::max(1, 1600 / longer);
}

std::string write_pictures(const OccupancyGrid& grid, const std::vector<io::RenderPath>& paths,
                           const std::string& png, const PictureOptions& o,
                           const std::string& map_path, const CostParams& params) {
  std::ostringstream said;
  if (!png.empty()) {
    io::RenderOptions ro;
    ro.scale_px = o.scale > 0 ? o.scale : default_scale(grid.geometry());
    ro.draw_risk = !o.no_risk;
    ro.params = params;
    ro.flip_y = y_axis_up(o, map_path);
    io::Result<io::RgbImage> image = io::render_map(grid, paths, ro);
    if (!image)
      throw UsageError{map_path + ": " + image.error()};
    const io::Result<std::uintmax_t> written = io::write_png(png, image.value());
    if (!written)
      throw UsageError{written.error()};
    said << "wrote " << png << " (" << image.value().width << " x " << image.value().height
         << " pixels)";
  }
  if (!o.ply.empty()) {
    io::PlyOptions po;
    po.include_unknown = o.ply_unknown;
    const io::Result<std::size_t> points = io::write_ply(o.ply, grid, paths, po);
    if (!points)
      throw UsageError{points.error()};
    said << (png.empty() ? "wrote " : " and ") << o.ply << " (" << points.value() << " points)";
  }
  return said.str();
}

}  // namespace dsp::cli
