// The occupancy grid: a value type holding one state per cell in contiguous storage.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <vector>

#include "dsp/geometry.hpp"

namespace dsp {

enum class CellState : std::uint8_t { free = 0, unknown = 1, occupied = 2 };

/// A copyable, movable grid of cell states.
///
/// Access by Cell checks nothing beyond a debug assertion; callers test geometry().contains()
/// first. Access by linear index (see GridGeometry::index) is the fast path.
class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  /// Throws std::invalid_argument when !geometry.valid() (a programmer error).
  explicit OccupancyGrid(const GridGeometry& geometry, CellState fill = CellState::free);
  /// Takes `cells` (linear order, see GridGeometry::index) without copying. Throws
  /// std::invalid_argument when !geometry.valid() or cells.size() != geometry.cell_count().
  OccupancyGrid(const GridGeometry& geometry, std::vector<CellState> cells);

  [[nodiscard]] const GridGeometry& geometry() const { return geometry_; }
  [[nodiscard]] std::size_t size() const { return cells_.size(); }

  [[nodiscard]] CellState at(const Cell& c) const { return cells_[geometry_.index(c)]; }
  void set(const Cell& c, CellState s) { cells_[geometry_.index(c)] = s; }
  [[nodiscard]] CellState operator[](std::size_t i) const { return cells_[i]; }
  CellState& operator[](std::size_t i) { return cells_[i]; }

  [[nodiscard]] const std::vector<CellState>& cells() const { return cells_; }

  /// Number of cells in the given state.
  [[nodiscard]] std::size_t count(CellState s) const;

  friend bool operator==(const OccupancyGrid&, const OccupancyGrid&) = default;

 private:
  GridGeometry geometry_{};
  std::vector<CellState> cells_;
};

}  // namespace dsp
