// Shared pieces of the `dsp` program: the usage-error convention, argument parsers and the
// subcommand registry. Every subcommand lives in its own <name>_command.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/html.hpp"
#include "dsp/io/render.hpp"

namespace dsp::cli {

/// A bad argument or unreadable input: reported as one line "dsp: <message>" on stderr, exit
/// status 2.
struct UsageError {
  std::string message;
};

/// A registered subcommand: `run` is called when `app` was the parsed subcommand.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_plan_command(CLI::App& parent);
Command add_info_command(CLI::App& parent);
Command add_render_command(CLI::App& parent);    // render_command.cpp
Command add_simulate_command(CLI::App& parent);  // simulate_command.cpp

/// The cost-model flags shared by the subcommands that plan.
struct CostOptions {
  double free_cost = CostParams{}.free_cost;
  double unknown_cost = CostParams{}.unknown_cost;
  std::int32_t risk_radius = CostParams{}.risk_radius_cells;
  std::string risk_formula = "released";
  double robot_radius_m = 0.0;
};
/// Adds --free-cost, --unknown-cost, --risk-radius, --risk-formula and --robot-radius to `app`.
void add_cost_options(CLI::App& app, CostOptions& o);
/// The validated parameters; throws UsageError naming the bad flag.
[[nodiscard]] CostParams to_params(const CostOptions& o);
/// Throws UsageError unless --robot-radius is at most CostParams::kMaxRobotRadiusCells cells of
/// the map `path` of geometry `geo`.
void check_robot_radius(const CostParams& params, const GridGeometry& geo, const std::string& path);
/// For a status start_in_clearance or goal_in_clearance of a plan from `start` to `goal`: "the
/// start (x,y) lies 0.2 m from the nearest obstacle, within the robot radius 0.25 m"; else "".
[[nodiscard]] std::string clearance_note(Status st, const OccupancyGrid& grid, const Cell& start,
                                         const Cell& goal, const CostParams& params);

/// The picture flags shared by `dsp render` and `dsp simulate` (picture.cpp).
struct PictureOptions {
  std::int32_t scale = 0;  ///< pixels per cell; 0: automatic
  bool no_risk = false;
  std::string y_axis = "auto";
  std::string ply;
  bool ply_unknown = false;
  std::string html;  ///< the 3D page (dsp::io::write_html)
};
/// Adds --scale, --no-risk, --y-axis, --ply, --ply-unknown and --html.
void add_picture_options(CLI::App& app, PictureOptions& o);
/// Throws UsageError for a negative scale or an unknown --y-axis.
void check_picture_options(const PictureOptions& o);
/// Whether y = 0 is drawn at the bottom: --y-axis up/down, or by the map's format (auto).
[[nodiscard]] bool y_axis_up(const PictureOptions& o, const std::string& map_path);
/// Pixels per cell for a longer side of at most 1600 px (at least 1).
[[nodiscard]] std::int32_t default_scale(const GridGeometry& geo);
/// Writes `png` (when not empty) and the PLY of `o` (when set); returns the line saying what was
/// written ("wrote a.png (W x H pixels) and b.ply (N points)"). Throws UsageError.
[[nodiscard]] std::string write_pictures(const OccupancyGrid& grid,
                                         const std::vector<io::RenderPath>& paths,
                                         const std::string& png, const PictureOptions& o,
                                         const std::string& map_path, const CostParams& params);

/// Writes the HTML page of --html (dsp::io::write_html) with the map's name as its title, the
/// risk layer unless --no-risk, and y as --y-axis says; returns the line saying what was written
/// ("wrote a.html (N bytes: C occupied cubes, P paths, S stages)"). Throws UsageError.
[[nodiscard]] std::string write_page(const OccupancyGrid& map,
                                     const std::vector<io::HtmlStage>& stages,
                                     const std::vector<io::HtmlPath>& paths,
                                     const PictureOptions& o, const std::string& map_path,
                                     const CostParams& params,
                                     const std::vector<std::string>& notes);

/// A one-line progress indicator on stderr, only when stderr is a terminal: "dsp: 40 / 100
/// queries, 1.2 s, about 1.8 s left", redrawn at most 10 times a second and erased by done().
class Progress {
 public:
  /// `what` names the units ("queries", "steps").
  Progress(std::size_t total, std::string what);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  /// `done` units are finished; `total` (when not 0) replaces the expected total.
  void update(std::size_t done, std::size_t total = 0);
  /// Erases the line until the next update(), e.g. before printing to a terminal's stdout.
  void erase();
  /// Erases the line and stops showing it (also done by the destructor).
  void finish();
  [[nodiscard]] bool active() const { return active_; }

 private:
  bool active_ = false;
  bool shown_ = false;
  std::size_t total_;
  std::string what_;
  double start_s_ = 0.0;
  double last_s_ = -1.0;
};

/// --max-memory: the most memory a command may use for its maps and planner (MB; 0 or unset:
/// 80% of this machine's physical memory). Maps whose grid or planner would need more are
/// refused before anything large is allocated.
struct MemoryOptions {
  double max_memory_mb = 0.0;
};
void add_memory_option(CLI::App& app, MemoryOptions& o);
/// The limit in bytes (validated: a finite number >= 0; throws UsageError).
[[nodiscard]] std::uint64_t memory_limit(const MemoryOptions& o);

/// dsp::io::read_map() within the memory limit, or a UsageError with its message.
[[nodiscard]] OccupancyGrid load_map(const std::string& path, const MemoryOptions& memory = {});
/// Throws UsageError unless Planner::memory_estimate(geo) + other_bytes fits the limit; returns
/// that sum.
std::uint64_t require_memory(const std::string& path, const GridGeometry& geo,
                             std::uint64_t other_bytes, const MemoryOptions& memory);
/// planner.set_map(), refused up front when Planner::memory_estimate() plus `other_bytes` (other
/// grids the command keeps) exceeds the limit; a refused map or too little memory is a
/// UsageError naming the file. The rest of the limit becomes the planner's search memory limit.
void install_map(Planner& planner, OccupancyGrid map, const CostParams& params,
                 const std::string& path, const MemoryOptions& memory = {},
                 std::uint64_t other_bytes = 0);
/// Checks the pair --NAME / --NAME-world: not both; one of them when `required`.
void check_endpoint_flags(const std::string& cell, const std::string& world,
                          const std::string& name, bool required);
/// The cell given by --NAME (cell indices) or --NAME-world (metres), whichever is set, checked
/// to lie in the map; throws UsageError. Precondition: one of them is set.
[[nodiscard]] Cell endpoint(const std::string& cell, const std::string& world,
                            const std::string& name, const GridGeometry& geo);

/// "x,y" or "x,y,z" in metres (a 2D map's z is its layer's); throws UsageError.
[[nodiscard]] Point parse_point(const std::string& text, const std::string& flag,
                                const GridGeometry& geo);
/// "X,Y" or "X,Y,Z" as numbers (finite); throws UsageError.
[[nodiscard]] std::vector<double> parse_numbers(const std::string& text, const std::string& flag);
/// Integer cell indices; a 3D map needs all three.
[[nodiscard]] Cell parse_cell(const std::string& text, const std::string& flag, bool three_d);
/// A world point (metres) to its cell; a point outside the map is a UsageError naming the extent.
[[nodiscard]] Cell parse_world(const std::string& text, const std::string& flag,
                               const GridGeometry& geo);
/// Throws UsageError unless `cell` lies in the map; the message gives the map's size.
void require_inside(const Cell& cell, const std::string& flag, const GridGeometry& geo);

/// --smooth KIND / --smooth-spacing M as options of dsp::smooth, or nullopt without --smooth.
/// Throws UsageError for a kind other than polyline or curve, a spacing without --smooth curve, or
/// a spacing that is not a finite number >= 0.
std::optional<SmoothOptions> smooth_options(const std::string& kind, double spacing_m);
[[nodiscard]] RiskFormula parse_formula(const std::string& s);
/// "(x,y)" or "(x,y,z)".
[[nodiscard]] std::string cell_text(const Cell& c, bool three_d);

}  // namespace dsp::cli
