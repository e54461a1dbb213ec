// Path smoothing with a guarantee: any-angle shortcuts and a checked curve that never touch an
// obstacle and never cost more than the grid path they replace.
//
// Frames: a smoothed path's vertices are given in continuous cell units (cell (x, y, z) spans
// [x, x+1) x [y, y+1) x [z, z+1), so a cell centre is x + 0.5; a 2D grid has z = 0.5 throughout)
// and in world metres (origin + resolution * vertex, the frame of GridGeometry::to_world).
//
// Checks, exact (integer arithmetic on a lattice of 1/1024 cell, no sampling):
//  - free: the supercover of every segment (every cell whose closed box the segment meets,
//    corner and edge touches included) holds no occupied cell and stays inside the grid;
//  - cost: the line integral of C(v) along the smoothed path (each piece of a segment inside a
//    cell costs its length in cell units x that cell's C; a piece running along a face or an edge
//    shared by several cells costs the highest C among them) is not above the input path's line
//    integral between the same two input vertices, for every segment of a polyline and every
//    piece of a curve. For a chain of neighbour steps the input's line integral is the plan's
//    cost (a move u->v costs |step| (C(u) + C(v)) / 2). "Not above" allows a relative 1e-12 of
//    rounding (a straight corridor costs exactly the same, summed in another order).
// The core reads no file and no clock; nothing here throws on bad input.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "dsp/geometry.hpp"

namespace dsp {

class Planner;

enum class SmoothKind {
  polyline,  ///< shortest shortcut polyline through a subset of the input's cell centres
  curve,     ///< centripetal Catmull-Rom spline through the polyline, checked, sampled
};

/// "polyline" or "curve".
[[nodiscard]] std::string_view to_string(SmoothKind k);

enum class SmoothStatus {
  ok,               ///< smoothed (see SmoothResult::improved for whether anything changed)
  no_map,           ///< the planner holds no map
  invalid_options,  ///< SmoothOptions::validate() failed
  invalid_costs,    ///< CostView: geometry invalid or costs.size() != cell_count()
  grid_too_large,   ///< a side of the grid exceeds kMaxSmoothSide cells (exact arithmetic bound)
  empty_path,       ///< the input path holds no cell
  cell_out_of_map,  ///< an input cell lies outside the grid
  occupied_cell,    ///< an input cell is occupied
  repeated_cell,    ///< two consecutive input cells are the same
  blocked_segment,  ///< the segment between two consecutive input cells meets an occupied cell
                    ///< or leaves the grid (for neighbour steps: a move that cuts a corner)
};

/// A stable lower-case name for each status ("ok", "empty_path", ...).
[[nodiscard]] std::string_view to_string(SmoothStatus s);

/// Largest grid side (cells) the exact traversal handles: coordinates are integers in units of
/// 1/1024 cell and their products must fit in 64 bits.
inline constexpr int kMaxSmoothSide = 1 << 20;

/// What to make of a path. Plain values; validate() before use (smooth() does it).
struct SmoothOptions {
  SmoothKind kind = SmoothKind::polyline;
  /// Curve only: distance between consecutive samples along each curve piece, metres; 0 means
  /// one cell (the grid's resolution). Must be finite and >= 0.
  double spacing_m = 0.0;
  /// false: greedy farthest-visible shortcuts only, without the vertex sliding and the fixed
  /// point that follow (the benchmark measures what they gain; re-smoothing such a polyline may
  /// shorten it further).
  bool refine = true;

  /// true when spacing_m is finite and >= 0.
  [[nodiscard]] bool valid() const;
};

/// A point in continuous cell units (see the frames above).
struct GridPoint {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  friend bool operator==(const GridPoint&, const GridPoint&) = default;
};

struct SmoothResult {
  SmoothStatus status = SmoothStatus::no_map;
  SmoothKind kind = SmoothKind::polyline;
  /// Start first, goal last, in cell units; empty unless status == ok. A polyline's vertices are
  /// cell centres of the input; a curve's are its samples (the polyline's vertices among them).
  std::vector<GridPoint> vertices;
  std::vector<Point> points;  ///< the same vertices in world metres
  /// Polyline: for each vertex, its index in the input path (so path[i] is its cell).
  /// Curve: the indices of the polyline vertices the curve passes through.
  std::vector<std::size_t> path_index;
  double cost = 0.0;  ///< line integral of C(v) along `vertices` (units of PlanResult::cost)
  double length_cells = 0.0;        ///< Euclidean length along `vertices`, cell units
  double length_m = 0.0;            ///< length_cells * resolution
  double input_cost = 0.0;          ///< line integral along the input path (the budget)
  double input_length_cells = 0.0;  ///< length of the input path, cell units
  /// false when the result is the input itself: no vertex could be dropped (and, for a curve,
  /// no piece could be curved). The result is still valid and safe to follow.
  bool improved = false;
  /// Curve only: polyline segments where the curve failed a check and the straight segment was
  /// kept instead.
  std::size_t curve_fallbacks = 0;

  [[nodiscard]] bool ok() const { return status == SmoothStatus::ok; }
};

/// An explicit cost view: C(v) of every cell in linear-index order (GridGeometry::index),
/// +infinity for occupied cells (as dsp::cell_costs returns). Not owning: `costs` must outlive
/// the call.
struct CostView {
  GridGeometry geometry;
  std::span<const double> costs;
};

/// Smooths `path`: cell centres joined by straight segments, start first. A plan's path
/// (PlanResult::cells, a chain of 8/26-neighbour steps) is the usual input; the vertex cells of
/// an earlier polyline are accepted too (re-smoothing a polyline returns it unchanged). Uses the
/// planner's current map and costs (Planner::cell_cost); call it after plan(), before the next
/// map update. Bad input gives a status, never an exception; start and goal are always kept.
[[nodiscard]] SmoothResult smooth(const Planner& planner, std::span<const Cell> path,
                                  const SmoothOptions& options = {});

/// The same on an explicit cost view. Every cost is checked first (O(cells): invalid_costs for a
/// NaN or negative one); the Planner overload reads only the cells it visits.
[[nodiscard]] SmoothResult smooth(const CostView& view, std::span<const Cell> path,
                                  const SmoothOptions& options = {});

}  // namespace dsp
