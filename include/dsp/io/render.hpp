// Pictures of maps and paths: a raster image (see image.hpp for the PNG writer) and an ASCII
// PLY point cloud. Library code: nothing is printed and nothing is global.
//
// What render_map() draws
// -----------------------
// Every grid cell becomes a scale_px x scale_px block of pixels. Cell column x is image column
// block x. Cell row y is image row block y (row 0 at the top, as Moving AI .map files look), or,
// with flip_y, image row block size_y - 1 - y (y = 0 at the bottom, as ROS map_server images
// look).
//
// 2D grids (size_z == 1):
//  - free cells kFreeRgb (white), unknown cells kUnknownRgb (grey), occupied cells kOccupiedRgb
//    (black);
//  - with draw_risk, a free or unknown cell whose risk cost C_r (dsp::risk_cost) is positive is
//    coloured by t = C_r / (C_u / 2), clamped to [0, 1], on the ramp kRiskLowRgb (pale yellow,
//    t = 0) -> kRiskMidRgb (orange, t = 0.5) -> kRiskHighRgb (red, t = 1), linearly. C_u / 2 is
//    the largest risk either formula can give. Unknown cells are always drawn as their free
//    colour scaled by kUnknownShade (so plain unknown is kUnknownRgb and unknown with risk is a
//    darkened risk colour): unknown stays distinguishable from free.
//  - with a robot radius (params.robot_radius_m, dsp::blocked_grid), the cells it blocks that are
//    not occupied (the blocked zone) are kBlockedRgb (steel blue; unknown ones shaded likewise),
//    and the risk is measured from the blocked cells, as the planner measures it.
// 3D grids: a top-down projection along -z. Each (x, y) column is coloured
//  - by its highest occupied voxel z, on the ramp kHeightLowRgb (dark brown, z = 0) ->
//    kHeightHighRgb (light sand, z = size_z - 1), linearly in z / (size_z - 1);
//  - kFreeRgb when it has no occupied voxel and at least one free one;
//  - kUnknownRgb when all its voxels are unknown.
//  The risk layer and the blocked zone are not drawn for 3D grids (draw_risk is ignored).
// Paths (2D and 3D alike, by their cells' (x, y)):
//  - a line of the path's colour joins the centre pixels of consecutive cells, line_width_px()
//    pixels wide;
//  - the first cell (the start) is marked by a disc, the last (the goal) by a square, both of the
//    path's colour with a black outline, marker_radius_px() pixels from the centre to the edge of
//    the colour. Markers are drawn after all lines, so they stay visible; they may cover
//    neighbouring cells.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/io/image.hpp"
#include "dsp/io/result.hpp"
#include "dsp/smooth.hpp"

namespace dsp::io {

inline constexpr Rgb kFreeRgb{255, 255, 255};
inline constexpr Rgb kUnknownRgb{160, 160, 160};
inline constexpr Rgb kOccupiedRgb{0, 0, 0};
inline constexpr Rgb kBlockedRgb{135, 165, 210};
inline constexpr Rgb kRiskLowRgb{255, 244, 180};
inline constexpr Rgb kRiskMidRgb{255, 150, 30};
inline constexpr Rgb kRiskHighRgb{210, 0, 0};
inline constexpr Rgb kHeightLowRgb{60, 40, 25};
inline constexpr Rgb kHeightHighRgb{240, 220, 165};
inline constexpr Rgb kMarkerOutlineRgb{0, 0, 0};
/// Unknown cells are their free colour times this factor (160 / 255).
inline constexpr double kUnknownShade = 160.0 / 255.0;

/// A path to draw: consecutive cells are joined by straight lines (they need not be
/// neighbours). The cells must lie inside the grid; on a 2D grid their z must be 0.
struct RenderPath {
  std::vector<Cell> cells;  ///< start first, goal last
  Rgb colour{0, 114, 255};
  std::string label;      ///< optional; written as a comment by write_ply, not drawn
  bool draw_line = true;  ///< false: only the start and goal markers (e.g. a failed plan)
  /// A smoothed path (dsp::smooth): when not empty, the line joins these points (continuous
  /// cell units, each within [0, size] on every axis) instead of the cells' centres, and a PLY
  /// gets one point per vertex. `cells` may then be empty (no markers).
  std::vector<GridPoint> line;
};

struct RenderOptions {
  std::int32_t scale_px = 8;  ///< pixels per cell edge, >= 1
  bool draw_risk = true;      ///< 2D only: colour free and unknown cells by their risk cost
  CostParams params;          ///< C_u, risk radius and formula of the risk layer; robot radius
  bool flip_y = false;        ///< y = 0 at the bottom of the image
  bool mark_ends = true;      ///< draw the start and goal markers of each path
  /// Refuse images with more pixels than this (and never more than kMaxImagePixels).
  std::int64_t max_pixels = kMaxImagePixels;
};

/// The colour of a 2D cell in state s with risk cost `risk` (0 for none), as described above.
/// Occupied cells are kOccupiedRgb whatever their risk. `params` supplies C_u.
[[nodiscard]] Rgb cell_colour(CellState s, double risk, const CostParams& params);
/// The height ramp at t in [0, 1] (clamped).
[[nodiscard]] Rgb height_colour(double t);
/// A distinct colour for the i-th path: a cycle of 8 saturated colours that avoid the map's
/// white, grey, black and the yellow-to-red risk ramp.
[[nodiscard]] Rgb path_colour(std::size_t i);

/// Width in pixels of path lines at a given scale (odd, >= 1).
[[nodiscard]] std::int32_t line_width_px(std::int32_t scale_px);
/// Radius in pixels of the start and goal markers at a given scale (>= 3), outline excluded.
[[nodiscard]] std::int32_t marker_radius_px(std::int32_t scale_px);

/// The picture of `grid` with `paths` on top, size_x * scale_px by size_y * scale_px pixels.
/// Fails with a one-line message (starting "render: ") when the grid has no cells, scale_px < 1,
/// the image would exceed max_pixels / kMaxImagePixels / kMaxImageSide, draw_risk is set for a
/// 2D grid and params.validate() fails, or a path cell lies outside the grid.
[[nodiscard]] Result<RgbImage> render_map(const OccupancyGrid& grid,
                                          const std::vector<RenderPath>& paths,
                                          const RenderOptions& options);

/// Largest point count write_ply() writes (about 4 GB of text).
inline constexpr std::size_t kMaxPlyVertices = 100'000'000;

struct PlyOptions {
  bool include_unknown = false;  ///< also write every unknown voxel, in kUnknownRgb
};

/// Writes an ASCII PLY point cloud (`element vertex N` with float x, y, z and uchar red, green,
/// blue) and returns N. Points are voxel centres in world metres (grid.geometry().to_world):
/// every occupied voxel coloured by height_colour(z / (size_z - 1)) (height_colour(0) on a 2D
/// grid), optionally every unknown voxel, then every cell of every path in the path's colour
/// (paths are written whole, cells on occupied voxels included, so N = occupied [+ unknown] +
/// the sum of the paths' cell counts). Path labels and the grid's size go in header comments.
/// Fails with a one-line "path: ..." message when a path cell lies outside the grid, N exceeds
/// kMaxPlyVertices, or the file cannot be written (a partly written file is removed).
[[nodiscard]] Result<std::size_t> write_ply(const std::string& path, const OccupancyGrid& grid,
                                            const std::vector<RenderPath>& paths,
                                            const PlyOptions& options = {});

}  // namespace dsp::io
