// Moving AI benchmark maps: the 2D `.map` grids and the Warframe `.3dmap` voxel lists
// (https://movingai.com/benchmarks/formats.html).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {

namespace {

using detail::file_error;
using detail::line_error;
using detail::quote;

constexpr std::int64_t kInt32Max = std::numeric_limits<std::int32_t>::max();

/// The state of one `.map` character, or nullopt when the character is not part of the format.
std::optional<CellState> movingai_cell(char c) {
  switch (c) {
    case '.':
    case 'G':
    case 'S':  // swamp: passable
    case 'W':  // water: passable in the benchmark's octile rules
      return CellState::free;
    case '@':
    case 'O':
    case 'T':
      return CellState::occupied;
    case '?':  // dsp's extension: unknown space (the benchmark maps never use it)
      return CellState::unknown;
    default:
      return std::nullopt;
  }
}

/// The header of a `.map` file: `type octile`, `height H`, `width W` in any order, then `map`.
struct MapHeader {
  std::int64_t height = 0;
  std::int64_t width = 0;
};

Result<MapHeader> read_map_header(const std::string& path, detail::LineCursor& lines) {
  bool has_type = false;
  std::optional<std::int64_t> height;
  std::optional<std::int64_t> width;
  std::string_view line;
  while (true) {
    if (!lines.next(line)) {
      return Result<MapHeader>::failure(
          file_error(path,
                     "truncated header: no 'map' line (expected 'type octile', "
                     "'height H', 'width W', 'map')"));
    }
    const std::vector<std::string_view> fields = detail::split_fields(line);
    const std::size_t n = lines.line_number();
    if (fields.empty()) {
      return Result<MapHeader>::failure(line_error(path, n, "empty line in the header"));
    }
    const std::string_view key = fields[0];
    if (key == "map" && fields.size() == 1) {
      break;
    }
    if (fields.size() != 2) {
      return Result<MapHeader>::failure(
          line_error(path, n,
                     "unexpected header line " + quote(line) +
                         " (expected 'type octile', 'height H', 'width W' or 'map')"));
    }
    if (key == "type") {
      if (has_type) {
        return Result<MapHeader>::failure(line_error(path, n, "duplicate 'type' line"));
      }
      if (fields[1] != "octile") {
        return Result<MapHeader>::failure(
            line_error(path, n, "unsupported map type " + quote(fields[1]) + " (only 'octile')"));
      }
      has_type = true;
    } else if (key == "height" || key == "width") {
      std::optional<std::int64_t>& target = key == "height" ? height : width;
      if (target) {
        return Result<MapHeader>::failure(line_error(path, n, "duplicate " + quote(key) + " line"));
      }
      target = detail::parse_int_in(fields[1], 1, kInt32Max);
      if (!target) {
        return Result<MapHeader>::failure(line_error(
            path, n, std::string(key) + " must be a positive integer, got " + quote(fields[1])));
      }
    } else {
      return Result<MapHeader>::failure(
          line_error(path, n,
                     "unexpected header line " + quote(line) +
                         " (expected 'type octile', 'height H', 'width W' or 'map')"));
    }
  }
  if (!has_type) {
    return Result<MapHeader>::failure(file_error(path, "missing 'type octile' header line"));
  }
  if (!height) {
    return Result<MapHeader>::failure(file_error(path, "missing 'height' header line"));
  }
  if (!width) {
    return Result<MapHeader>::failure(file_error(path, "missing 'width' header line"));
  }
  return MapHeader{*height, *width};
}

Result<OccupancyGrid> parse_map_unguarded(const std::string& path, std::string_view text,
                                          const ReadOptions& options) {
  detail::LineCursor lines(text);
  Result<MapHeader> header = read_map_header(path, lines);
  if (!header) {
    return Result<OccupancyGrid>::failure(header.error());
  }
  const auto [height, width] = header.value();
  if (const auto problem = detail::grid_size_problem("the header declares", "cells", width, height,
                                                     1, false, options)) {
    return Result<OccupancyGrid>::failure(file_error(path, *problem));
  }

  // Check every row before allocating, so a header claiming far more rows than the file holds
  // costs nothing.
  const auto rows_expected = static_cast<std::size_t>(height);
  const auto row_length = static_cast<std::size_t>(width);
  std::vector<std::string_view> rows;
  std::string_view line;
  while (rows.size() < rows_expected) {
    if (!lines.next(line)) {
      return Result<OccupancyGrid>::failure(
          file_error(path, "truncated: found " + std::to_string(rows.size()) + " of " +
                               std::to_string(rows_expected) + " map rows"));
    }
    const std::size_t n = lines.line_number();
    if (line.size() != row_length) {
      return Result<OccupancyGrid>::failure(
          line_error(path, n,
                     "row " + std::to_string(rows.size()) + " has " + std::to_string(line.size()) +
                         " characters, expected " + std::to_string(row_length)));
    }
    for (std::size_t x = 0; x < line.size(); ++x) {
      if (!movingai_cell(line[x])) {
        return Result<OccupancyGrid>::failure(
            line_error(path, n,
                       "column " + std::to_string(x + 1) + ": unexpected character " +
                           quote(line.substr(x, 1)) + " (expected one of . G S W @ O T)"));
      }
    }
    rows.push_back(line);
  }
  // Only blank lines may follow the last row.
  while (lines.next(line)) {
    if (!detail::trim(line).empty()) {
      return Result<OccupancyGrid>::failure(
          line_error(path, lines.line_number(),
                     "extra data after the " + std::to_string(rows_expected) + " map rows"));
    }
  }

  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(width);
  geometry.size_y = static_cast<std::int32_t>(height);
  geometry.size_z = 1;
  geometry.resolution_m = 1.0;
  geometry.origin_m = Point{0.0, 0.0, 0.0};
  if (!geometry.valid()) {
    return Result<OccupancyGrid>::failure(file_error(path, "invalid grid size"));
  }
  std::vector<CellState> cells(geometry.cell_count());
  for (std::size_t y = 0; y < rows.size(); ++y) {
    const std::size_t row_start = y * row_length;
    for (std::size_t x = 0; x < row_length; ++x) {
      cells[row_start + x] = *movingai_cell(rows[y][x]);
    }
  }
  return OccupancyGrid(geometry, cells);
}

Result<OccupancyGrid> parse_3dmap_unguarded(const std::string& path, std::string_view text,
                                            const ReadOptions& options) {
  detail::LineCursor lines(text);
  std::string_view line;
  if (!lines.next(line)) {
    return Result<OccupancyGrid>::failure(
        file_error(path, "empty file (expected a first line 'voxel X Y Z')"));
  }
  const std::vector<std::string_view> header = detail::split_fields(line);
  if (header.size() != 4 || header[0] != "voxel") {
    return Result<OccupancyGrid>::failure(
        line_error(path, 1, "bad header " + quote(line) + " (expected 'voxel X Y Z')"));
  }
  std::int64_t size[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const std::optional<std::int64_t> v = detail::parse_int_in(header[1 + i], 1, kInt32Max);
    if (!v) {
      return Result<OccupancyGrid>::failure(line_error(
          path, 1, "voxel sizes must be positive integers, got " + quote(header[1 + i])));
    }
    size[i] = *v;
  }
  if (const auto problem = detail::grid_size_problem("the header declares", "voxels", size[0],
                                                     size[1], size[2], true, options)) {
    return Result<OccupancyGrid>::failure(line_error(path, 1, *problem));
  }

  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(size[0]);
  geometry.size_y = static_cast<std::int32_t>(size[1]);
  geometry.size_z = static_cast<std::int32_t>(size[2]);
  geometry.resolution_m = 1.0;
  geometry.origin_m = Point{0.0, 0.0, 0.0};
  if (!geometry.valid()) {
    return Result<OccupancyGrid>::failure(file_error(path, "invalid grid size"));
  }
  OccupancyGrid grid(geometry, CellState::free);

  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  while (lines.next(line)) {
    const std::size_t n = lines.line_number();
    const std::vector<std::string_view> fields = detail::split_fields(line);
    if (fields.empty()) {
      continue;  // blank lines (typically at the end) carry nothing
    }
    if (fields.size() != 3) {
      return Result<OccupancyGrid>::failure(line_error(
          path, n, "expected 'x y z', got " + std::to_string(fields.size()) + " fields"));
    }
    std::int32_t c[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      const std::optional<std::int64_t> v = detail::parse_int(fields[i]);
      if (!v) {
        return Result<OccupancyGrid>::failure(
            line_error(path, n, std::string(kAxis[i]) + " is not an integer: " + quote(fields[i])));
      }
      if (*v < 0 || *v >= size[i]) {
        return Result<OccupancyGrid>::failure(
            line_error(path, n,
                       "voxel " + std::string(kAxis[i]) + " = " + std::to_string(*v) +
                           " is out of range [0, " + std::to_string(size[i]) + ")"));
      }
      c[i] = static_cast<std::int32_t>(*v);
    }
    grid.set(Cell{c[0], c[1], c[2]}, CellState::occupied);
  }
  return grid;
}

}  // namespace

namespace detail {

Result<OccupancyGrid> parse_movingai_map(std::string_view text, const std::string& name,
                                         const ReadOptions& options) {
  return guarded<OccupancyGrid>(name, [&] { return parse_map_unguarded(name, text, options); });
}

Result<OccupancyGrid> parse_movingai_3dmap(std::string_view text, const std::string& name,
                                           const ReadOptions& options) {
  return guarded<OccupancyGrid>(name, [&] { return parse_3dmap_unguarded(name, text, options); });
}

}  // namespace detail

Result<OccupancyGrid> read_movingai_map(const std::string& path, const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(path, [&]() -> Result<OccupancyGrid> {
    Result<std::string> text = detail::read_file(path);
    if (!text) {
      return Result<OccupancyGrid>::failure(text.error());
    }
    return detail::parse_movingai_map(text.value(), path, options);
  });
}

Result<OccupancyGrid> read_movingai_3dmap(const std::string& path, const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(path, [&]() -> Result<OccupancyGrid> {
    Result<std::string> text = detail::read_file(path);
    if (!text) {
      return Result<OccupancyGrid>::failure(text.error());
    }
    return detail::parse_movingai_3dmap(text.value(), path, options);
  });
}

}  // namespace dsp::io
