// Grid geometry: size, resolution and origin, and the one place where cell indices and world
// coordinates are converted into each other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace dsp {

/// A cell index (column x, row y, layer z). 2D grids have a single layer, z = 0.
struct Cell {
  std::int32_t x = 0;
  std::int32_t y = 0;
  std::int32_t z = 0;

  friend bool operator==(const Cell&, const Cell&) = default;
};

/// A position in the world frame, in metres.
struct Point {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  friend bool operator==(const Point&, const Point&) = default;
};

/// Size, resolution and origin of a regular grid.
///
/// Cell (i, j, k) covers the axis-aligned box [origin + (i, j, k) * resolution,
/// origin + (i + 1, j + 1, k + 1) * resolution); its centre is its world position.
/// A 2D grid is a grid with size_z == 1.
struct GridGeometry {
  std::int32_t size_x = 0;
  std::int32_t size_y = 0;
  std::int32_t size_z = 1;
  double resolution_m = 1.0;  ///< edge length of a cell, metres, > 0
  Point origin_m{};           ///< world position of the minimum corner of cell (0, 0, 0)

  /// The planner pads a grid with a cell on every side (the padded box). Its cell count must be
  /// below kMaxPaddedCells (2^40, about 1.1e12) and each of its sides at most kMaxPaddedSide
  /// (2^23 cells): the bounds its vertex numbering is exact for. Memory is the nearer limit:
  /// a box costs about 1/64 byte per cell of tables before any cell is mapped (README).
  static constexpr std::uint64_t kMaxPaddedCells = std::uint64_t{1} << 40;
  static constexpr std::int64_t kMaxPaddedSide = std::int64_t{1} << 23;
  /// Whether a padded box of these sides is within kMaxPaddedCells and kMaxPaddedSide.
  [[nodiscard]] static bool padded_box_fits(std::int64_t px, std::int64_t py, std::int64_t pz) {
    return px > 0 && py > 0 && pz > 0 && px <= kMaxPaddedSide && py <= kMaxPaddedSide &&
           pz <= kMaxPaddedSide &&
           static_cast<std::uint64_t>(px * py) * static_cast<std::uint64_t>(pz) < kMaxPaddedCells;
  }

  /// True when every size is positive, the padded box (each size plus 2) fits padded_box_fits,
  /// and the resolution and the origin are finite, the resolution positive.
  [[nodiscard]] bool valid() const;
  [[nodiscard]] bool is_2d() const { return size_z == 1; }
  [[nodiscard]] std::size_t cell_count() const {
    return static_cast<std::size_t>(size_x) * static_cast<std::size_t>(size_y) *
           static_cast<std::size_t>(size_z);
  }
  [[nodiscard]] bool contains(const Cell& c) const {
    return c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < size_x && c.y < size_y && c.z < size_z;
  }
  /// Linear index x + size_x * (y + size_y * z). Precondition: contains(c).
  [[nodiscard]] std::size_t index(const Cell& c) const {
    return static_cast<std::size_t>(c.x) +
           static_cast<std::size_t>(size_x) *
               (static_cast<std::size_t>(c.y) +
                static_cast<std::size_t>(size_y) * static_cast<std::size_t>(c.z));
  }
  /// Inverse of index(). Precondition: i < cell_count().
  [[nodiscard]] Cell cell(std::size_t i) const;
  /// World position of the centre of cell c (c need not be inside the grid).
  [[nodiscard]] Point to_world(const Cell& c) const;
  /// The cell containing world point p, or nullopt when p lies outside the grid.
  [[nodiscard]] std::optional<Cell> to_cell(const Point& p) const;

  friend bool operator==(const GridGeometry&, const GridGeometry&) = default;
};

/// The shift, in whole cells, from `from`'s cells to `to`'s (to's cell c is from's cell
/// c + shift; z is 0 for 2D grids, whose z origin is free), or nullopt when the resolutions (within
/// 1e-9), the dimensionality or the cell alignment differ (origins must be whole cells apart,
/// within 1e-6 of a cell, and at most 1e9 cells). Planner::update_map's map_mismatch rule.
[[nodiscard]] std::optional<Cell> cell_offset(const GridGeometry& from, const GridGeometry& to);

/// "(x,y)", or "(x,y,z)" when `with_z`: how cells are written in messages.
[[nodiscard]] std::string to_string(const Cell& c, bool with_z);
/// "sx x sy" for a 2D geometry, "sx x sy x sz" for a 3D one.
[[nodiscard]] std::string size_string(const GridGeometry& g);

}  // namespace dsp
