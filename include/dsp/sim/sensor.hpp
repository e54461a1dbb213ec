// A simulated range sensor: rays cast from the robot's cell centre against a ground-truth grid
// update the robot's own map (the map it plans on).
//
// Frame and units: everything is in cell coordinates of the (shared) grid geometry. A ray starts
// at the centre of the robot's cell; distances are Euclidean, in cells (not metres).
//
// Model (one call of sense()):
//  - Rays: ray_count(R, three_d) directions, evenly spread: a full circle in the grid's plane for
//    a 2D grid, a Fibonacci sphere for a 3D grid. The count is chosen so that in open space every
//    cell whose centre lies within R of the robot's centre is crossed by at least one ray.
//  - Each ray walks the cells it crosses in order (Amanatides-Woo voxel traversal) and stops
//      * at the first truth-occupied cell, which is observed as occupied;
//      * at the first truth-unknown cell, which is opaque and not observed (truth maps such as
//        ROS maps contain unknown space: the simulator has no ground truth there);
//      * when it leaves the grid, or when no further cell can have its centre within R.
//    Every truth-free cell crossed before that is observed as free, provided its centre lies
//    within R of the robot's centre (cells beyond R are seen through but not observed; a
//    non-free cell beyond R still stops the ray, unobserved).
//  - A ray that passes exactly through a cell edge or corner (two or three axes crossed at once)
//    continues into the diagonal cell unless the crossing is sealed: in 2D, both side cells are
//    opaque (truth occupied or unknown, or outside the grid); in 3D at an edge, both side cells;
//    at a corner, all three face-side cells or all three edge-side cells. A sealed crossing stops
//    the ray and the truth-occupied side cells within range are observed as occupied. An open
//    crossing observes no side cell (the ray only touches them at a point or along an edge).
//  - The robot's own cell is always observed (unless it is truth-unknown).
// Observed cells take their truth state, so one call changes each cell at most once.
#pragma once

#include <cstddef>
#include <vector>

#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/planner.hpp"

namespace dsp::sim {

/// The number of rays cast for range R (cells): max(8, ceil(4 pi R)) in 2D (two rays per cell of
/// arc at distance R), max(26, ceil(8 pi R^2)) in 3D (two per cell of sphere area at distance R).
/// Precondition: R > 0 and finite.
[[nodiscard]] std::size_t ray_count(double range_cells, bool three_d);

/// Observes the truth from `robot` and writes what was seen into `map`.
///
/// The changes are APPLIED to `map` and also appended to `changes` (which is not cleared): the
/// cells whose state in `map` changed, each once, with their new state, in the order they were
/// first seen. Forward them to Planner::update_cells() to keep a planner in sync with `map`.
/// Nothing is allocated per ray; `changes` grows only by the changed cells.
///
/// Throws std::invalid_argument (a programmer error) when the geometries of `truth` and `map`
/// differ, `robot` is outside the grid, or range_cells is not a positive finite number.
void sense(const OccupancyGrid& truth, OccupancyGrid& map, const Cell& robot, double range_cells,
           std::vector<CellUpdate>& changes);

/// As above, returning the changes (already applied to `map`).
[[nodiscard]] std::vector<CellUpdate> sense(const OccupancyGrid& truth, OccupancyGrid& map,
                                            const Cell& robot, double range_cells);

}  // namespace dsp::sim
