// A self-contained HTML page of a map, its risk layer and paths in 3D (`dsp render --html`,
// `dsp simulate --html`): one file with three.js, the viewer and the data inlined, which opens
// from disk in a browser without a server or a network. Library code: nothing is printed.
//
// What the page draws (cell (x, y, z) spans [x, x+1) x [y, y+1) x [z, z+1) in the page's cell
// units; the scale bar converts with the map's resolution):
//  - occupied: 3D maps, the occupied cells with at least one of their 6 face neighbours not
//    occupied (or outside the grid), the only ones that can be seen from outside; 2D maps, every
//    occupied cell. Cubes coloured by height on the PNG's and PLY's ramp (height_colour), which
//    the page spans over the heights of the occupied cubes.
//  - risk: the free cells whose risk cost C_r is positive, translucent, coloured by
//    t = C_r / (C_u / 2) on the PNG's risk ramp (cell_colour); hidden by default on 3D maps.
//  - unknown: 3D maps, the unknown cells with a free face neighbour (the frontier the robot can
//    see into); 2D maps, every unknown cell. Translucent grey.
//  - free cells: not drawn.
//  - paths: tubes through their points, start (sphere) and goal (cube) markers for grid paths
//    (a failed plan: the markers only).
// A layer with more cubes than its cap (HtmlOptions::max_*_cubes) is merged: blocks of b x b x b
// cells (b = 2, 4, ... the smallest that fits, the same at every stage) are drawn as one cube,
// occupied when any of its cells is occupied (then the surface rule applies to the blocks), a
// risk block coloured by its highest cell, an unknown block when it has no free and no occupied
// cell. The page says what was merged.
//
// Stages (`--updates`, a mission): stage k's map is the map with the changes of stages 0..k
// applied. The page has a slider over the stages; each shows its map, the cells its stage changed
// and the paths of that stage (HtmlPath::stage) and of every stage (-1).
//
// The data is JSON with binary arrays base64-encoded: each layer's cube indices (block linear
// index x + nx * (y + ny * z)) sorted and written as LEB128 varints of their differences, with one
// byte per cube (the risk colour), and path points as little-endian float32 x, y, z.
//
// The test contract: after its first frame the page sets on <body> data-dsp-ready="1",
// data-dsp-voxels (occupied cubes drawn), data-dsp-risk, data-dsp-unknown, data-dsp-changed
// (cubes of each layer drawn; 0 for a hidden layer), data-dsp-paths (paths drawn: each grid path,
// smoothed path and track is one) and data-dsp-stage; it updates them after every change of view.
// Without WebGL it sets data-dsp-error instead.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/io/image.hpp"
#include "dsp/io/result.hpp"
#include "dsp/planner.hpp"
#include "dsp/smooth.hpp"

namespace dsp::io {

/// What a path is, for its legend entry and how it is drawn.
enum class HtmlPathKind {
  plan,      ///< a grid path: a tube through its cells' centres, start and goal markers
  smoothed,  ///< dsp::smooth's vertices: a thinner tube, no markers
  track,     ///< a robot's travelled cells: a tube, a sphere at the last point drawn
};

/// "plan", "smoothed", "track".
[[nodiscard]] const char* to_string(HtmlPathKind k);

struct HtmlPath {
  std::vector<Cell> cells;  ///< grid paths and tracks: start first; must lie in the grid
  /// Smoothed paths: points in continuous cell units (a centre is x + 0.5), each within
  /// [0, size] on every axis; used instead of `cells` when not empty.
  std::vector<GridPoint> line;
  Rgb colour{0, 114, 255};
  std::string label;
  HtmlPathKind kind = HtmlPathKind::plan;
  std::int32_t stage = -1;  ///< shown at this stage only; -1: at every stage
  /// When not empty (one entry per stage): at stage k only the first points_at_stage[k] points
  /// are drawn (a track growing with a mission).
  std::vector<std::uint32_t> points_at_stage;
  /// "ok", "no_path", ...: shown in the legend when not empty; a plan whose status is neither
  /// empty nor "ok" is drawn as its start and goal markers only.
  std::string status;
  double cost = std::numeric_limits<double>::quiet_NaN();      ///< shown when finite
  double length_m = std::numeric_limits<double>::quiet_NaN();  ///< shown when finite
};

/// One stage: the changes that turn the previous stage's map into this one's.
struct HtmlStage {
  std::string label;                ///< e.g. "map", "batch 2", "step 40"
  std::vector<CellUpdate> changes;  ///< must lie in the grid; usually none for stage 0
};

struct HtmlOptions {
  std::string title;               ///< the map's name
  std::vector<std::string> notes;  ///< lines shown under the title
  /// C_u, risk radius and formula of the risk layer; with a robot radius the blocked zone is a
  /// layer of its own (toggle and legend) and the risk is measured from the blocked cells.
  CostParams params;
  bool draw_risk = true;  ///< false: no risk layer at all
  bool flip_y = false;    ///< y = 0 at the top of a top-down view (Moving AI maps)
  std::size_t max_occupied_cubes = 250'000;
  std::size_t max_risk_cubes = 200'000;
  std::size_t max_unknown_cubes = 150'000;
  std::size_t max_blocked_cubes = 200'000;  ///< the robot radius's blocked zone
  /// Changed cells drawn per stage; above it every k-th is drawn (the page says so).
  std::size_t max_changed_cells = 20'000;
  std::int32_t initial_stage = -1;  ///< the stage shown first; -1: the last
};

/// A layer of the page at the stage shown first.
struct HtmlLayerSummary {
  std::int32_t block = 1;  ///< cells per cube edge (1: one cube per cell)
  std::size_t cubes = 0;   ///< cubes at the stage shown first
};

struct HtmlSummary {
  std::uintmax_t bytes = 0;  ///< size of the page
  std::size_t stages = 1;
  std::int32_t initial_stage = 0;
  HtmlLayerSummary occupied, risk, unknown, blocked;
  std::size_t paths = 0;  ///< paths drawn at the stage shown first
};

/// Writes the page. `stages` empty means one stage, the map itself. Fails with a one-line
/// "path: ..." message when the grid has no cells, a path point or a changed cell lies outside the
/// grid, a path's points_at_stage does not have one entry per stage, draw_risk is set with
/// invalid params, memory runs out, or the file cannot be written (a partly written file is
/// removed). Work and memory follow the grid's blocks (dsp/block_array.hpp) as the planner's do:
/// a uniform block of the grid (unknown rock, open free space) costs a few table entries, not a
/// pass over its cells, so a page of a mostly unmapped box costs what its mapped part does.
[[nodiscard]] Result<HtmlSummary> write_html(const std::string& path, const OccupancyGrid& map,
                                             const std::vector<HtmlStage>& stages,
                                             const std::vector<HtmlPath>& paths,
                                             const HtmlOptions& options);

}  // namespace dsp::io
