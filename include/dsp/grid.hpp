// The occupancy grid: a value type holding one state per cell, in blocks (dsp/block_array.hpp)
// allocated only where the states are not uniform, so that a map's memory follows its mapped
// volume rather than its bounding box.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include "dsp/block_array.hpp"
#include "dsp/geometry.hpp"

namespace dsp {

enum class CellState : std::uint8_t { free = 0, unknown = 1, occupied = 2 };

/// A copyable, movable grid of cell states.
///
/// Cells are held in blocks of 8 x 8 x 8 (3D) or 16 x 16 (2D) cells; a block whose cells all
/// hold one state costs no storage of its own (a grid of unknown space is a table of 4 bytes per
/// block). Access by Cell checks nothing beyond a debug assertion; callers test
/// geometry().contains() first.
class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  /// Throws std::invalid_argument when !geometry.valid() (a programmer error).
  explicit OccupancyGrid(const GridGeometry& geometry, CellState fill = CellState::free);
  /// The grid of `cells` (linear order, see GridGeometry::index). Throws std::invalid_argument
  /// when !geometry.valid() or cells.size() != geometry.cell_count().
  OccupancyGrid(const GridGeometry& geometry, const std::vector<CellState>& cells);

  [[nodiscard]] const GridGeometry& geometry() const { return geometry_; }
  /// The number of cells, geometry().cell_count().
  [[nodiscard]] std::size_t size() const { return geometry_.cell_count(); }

  [[nodiscard]] CellState at(const Cell& c) const { return cells_.get(c.x, c.y, c.z); }
  void set(const Cell& c, CellState s) { cells_.set(c.x, c.y, c.z, s); }
  /// The cell of linear index i (see GridGeometry::index); slower than at().
  [[nodiscard]] CellState operator[](std::size_t i) const { return at(geometry_.cell(i)); }
  /// Sets every cell of the box [lo, hi] (inclusive; inside the grid) to s: whole blocks become
  /// uniform without storage of their own.
  void fill(const Cell& lo, const Cell& hi, CellState s) {
    cells_.fill_box(lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, s);
  }
  /// Sets the cells of the 8 x 8 x 8 box from `corner` on (which may lie outside the grid, and
  /// need not be aligned with the blocks) to the states of `brick` (x fastest, then y, then z),
  /// except those outside the grid; at most 8 block lookups. Precondition: a 3D grid (blocks of
  /// 8 x 8 x 8). See BlockArray::paste_brick.
  void paste_brick(const Cell& corner, const CellState* brick) {
    cells_.paste_brick(corner.x, corner.y, corner.z, brick);
  }
  /// Room for `blocks` more blocks with storage of their own without moving the others (an
  /// optimisation for a reader that knows how many it will write; BlockArray::reserve keeps as
  /// many again for later edits).
  void reserve_blocks(std::size_t blocks) { cells_.reserve(blocks); }
  /// Copies the n states of the row of cells (x0, y, z) .. (x0 + n - 1, y, z) to out.
  void read_row(std::int32_t x0, std::int32_t y, std::int32_t z, std::int32_t n,
                CellState* out) const {
    cells_.read_row(x0, y, z, n, out);
  }
  /// This grid in the larger geometry `bigger` (from grown_geometry()): its cells keep their
  /// world positions and states, every other cell is unknown. Work and memory follow the blocks
  /// (uniform blocks stay shared), not the cells. Throws std::invalid_argument when `bigger` is
  /// invalid, of another resolution or dimensionality, or does not hold this grid at a shift of
  /// whole blocks (a programmer error: grown_geometry() gives such geometries).
  [[nodiscard]] OccupancyGrid grown(const GridGeometry& bigger) const;
  /// Every state, in linear order (a dense copy: geometry().cell_count() bytes).
  [[nodiscard]] std::vector<CellState> dense() const;
  /// The blocks the states are held in.
  [[nodiscard]] const BlockArray<CellState>& blocks() const { return cells_; }
  /// Whether every stored state is a CellState value (a grid made from bytes may hold others).
  [[nodiscard]] bool states_valid() const;
  /// Bytes held by the grid's blocks.
  [[nodiscard]] std::size_t memory_bytes() const { return cells_.memory_bytes(); }

  /// Number of cells in the given state.
  [[nodiscard]] std::size_t count(CellState s) const;

  friend bool operator==(const OccupancyGrid& a, const OccupancyGrid& b);

 private:
  GridGeometry geometry_{};
  BlockArray<CellState> cells_;
};

/// Unbounded maps: the geometry of the smallest grid that holds `g` and the cells of the world
/// `points` (2D grids ignore z), its origin moved from g's by whole blocks (8 cells, 16 in 2D)
/// so that OccupancyGrid::grown() can place g's blocks as they are. The same geometry when every
/// point is inside. nullopt when a point is not finite or the grown box would be more than a grid
/// can index (GridGeometry::kMaxPaddedCells, kMaxPaddedSide).
[[nodiscard]] std::optional<GridGeometry> grown_geometry(const GridGeometry& g,
                                                         std::span<const Point> points);

}  // namespace dsp
