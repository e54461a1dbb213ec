// In-memory parsers behind the file readers of dsp::io: each reader loads its file and hands the
// bytes to one of these, and the fuzz targets (tests/fuzz) and their regression test call them
// directly. Private to dsp (namespace detail, not installed).
//
// Shared contract: `name` stands for the file in messages; every function returns its value or
// a one-line error that starts with `name` (or, for a ROS map's image, the image's path), never
// throws (std::bad_alloc and any other exception become errors), never prints and never touches
// the file system. Map parsers refuse, before allocating, a grid larger than
// options.max_grid_bytes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "dsp/grid.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/path_reader.hpp"
#include "dsp/io/result.hpp"
#include "dsp/io/scenario.hpp"

namespace dsp::io::detail {

/// A Moving AI `.map` (see read_movingai_map()).
[[nodiscard]] Result<OccupancyGrid> parse_movingai_map(std::string_view text,
                                                       const std::string& name,
                                                       const ReadOptions& options = {});

/// A Moving AI `.3dmap` (see read_movingai_3dmap()).
[[nodiscard]] Result<OccupancyGrid> parse_movingai_3dmap(std::string_view text,
                                                         const std::string& name,
                                                         const ReadOptions& options = {});

/// What read_ros_map() takes from a map_server yaml.
struct RosMapDescription {
  std::string image_path;  ///< the `image` key, joined to the yaml's directory unless absolute
  double resolution_m = 0.0;
  double origin_x = 0.0;
  double origin_y = 0.0;
  bool negate = false;
  double occupied_thresh = 0.0;
  double free_thresh = 0.0;
};

/// The yaml of a ROS map (see read_ros_map() and src/io/ros_map.cpp for the subset understood).
/// `yaml_path` names it in messages and anchors a relative image path; nothing is opened.
[[nodiscard]] Result<RosMapDescription> parse_ros_yaml(std::string_view text,
                                                       const std::string& yaml_path);

/// A PGM image (P5 or P2) read as the map described by `description` (whose image_path is not
/// used); `image_name` names the image in messages.
[[nodiscard]] Result<OccupancyGrid> parse_pgm(std::string_view data, const std::string& image_name,
                                              const RosMapDescription& description,
                                              const ReadOptions& options = {});

/// An OctoMap `.bt` or `.ot` file held in `bytes` (see read_octomap()), decoded by dsp's own
/// decoder (src/io/octomap_reader.cpp).
[[nodiscard]] Result<OccupancyGrid> parse_octomap(std::string_view bytes, const std::string& name,
                                                  const ReadOptions& options = {});

/// A plain query list (see read_queries()).
[[nodiscard]] Result<std::vector<Query>> parse_queries(std::string_view text,
                                                       const std::string& name);

/// A Moving AI `.scen` (see read_movingai_scen()).
[[nodiscard]] Result<std::vector<Query>> parse_movingai_scen(std::string_view text,
                                                             const std::string& name);

/// A Warframe `.3dscen` (see read_movingai_3dscen()).
[[nodiscard]] Result<std::vector<Query>> parse_movingai_3dscen(std::string_view text,
                                                               const std::string& name);

/// The JSON lines of `dsp plan --output json` (see read_path_lines()).
[[nodiscard]] Result<std::vector<PathLine>> parse_path_lines(std::string_view text,
                                                             const std::string& name);

}  // namespace dsp::io::detail
