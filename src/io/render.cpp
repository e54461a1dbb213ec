// render_map and write_ply; the picture's contract is in dsp/io/render.hpp.
#include "dsp/io/render.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "text_util.hpp"

namespace dsp::io {
namespace {

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

Rgb lerp(const Rgb& a, const Rgb& b, double u) {
  return Rgb{to_byte(a.r + (b.r - a.r) * u), to_byte(a.g + (b.g - a.g) * u),
             to_byte(a.b + (b.b - a.b) * u)};
}

Rgb shade(const Rgb& c, double f) {
  return Rgb{to_byte(c.r * f), to_byte(c.g * f), to_byte(c.b * f)};
}

std::string cell_text(const Cell& c, bool three_d) {
  std::string s(1, '(');
  s += std::to_string(c.x);
  s += ',';
  s += std::to_string(c.y);
  if (three_d) {
    s += ',';
    s += std::to_string(c.z);
  }
  s += ')';
  return s;
}

std::string size_text(const GridGeometry& g) {
  std::string s = std::to_string(g.size_x) + " x " + std::to_string(g.size_y);
  if (!g.is_2d())
    s += " x " + std::to_string(g.size_z);
  return s + " cells";
}

/// Empty when every path cell lies inside the grid, else a message naming the first that does not.
std::string check_paths(const GridGeometry& g, const std::vector<RenderPath>& paths) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    for (const Cell& c : paths[i].cells) {
      if (g.contains(c))
        continue;
      std::string who = "path " + std::to_string(i);
      if (!paths[i].label.empty())
        who += " (" + detail::single_line(paths[i].label) + ")";
      return who + ": cell " + cell_text(c, !g.is_2d() || c.z != 0) + " is outside the grid of " +
             size_text(g);
    }
    for (const GridPoint& v : paths[i].line) {
      if (v.x >= 0.0 && v.y >= 0.0 && v.z >= 0.0 && v.x <= g.size_x && v.y <= g.size_y &&
          v.z <= g.size_z)
        continue;
      std::string who = "path " + std::to_string(i);
      if (!paths[i].label.empty())
        who += " (" + detail::single_line(paths[i].label) + ")";
      return who + ": a smoothed vertex lies outside the grid of " + size_text(g);
    }
  }
  return {};
}

// ---- raster drawing -----------------------------------------------------------------------

void fill_disc(RgbImage& img, std::int32_t cx, std::int32_t cy, std::int32_t r, Rgb c) {
  // dx^2 + dy^2 <= r^2 + r: a rounder disc than <= r^2 at small radii.
  const std::int64_t limit = std::int64_t{r} * r + r;
  for (std::int32_t dy = -r; dy <= r; ++dy) {
    for (std::int32_t dx = -r; dx <= r; ++dx) {
      if (std::int64_t{dx} * dx + std::int64_t{dy} * dy <= limit)
        img.set_clipped(cx + dx, cy + dy, c);
    }
  }
}

void fill_square(RgbImage& img, std::int32_t cx, std::int32_t cy, std::int32_t r, Rgb c) {
  for (std::int32_t dy = -r; dy <= r; ++dy) {
    for (std::int32_t dx = -r; dx <= r; ++dx)
      img.set_clipped(cx + dx, cy + dy, c);
  }
}

/// A Bresenham line from (x0, y0) to (x1, y1), both ends included, each pixel widened to a disc
/// of radius r.
void draw_line(RgbImage& img, std::int32_t x0, std::int32_t y0, std::int32_t x1, std::int32_t y1,
               std::int32_t r, Rgb c) {
  const std::int64_t dx = std::abs(std::int64_t{x1} - x0);
  const std::int64_t dy = -std::abs(std::int64_t{y1} - y0);
  const std::int32_t sx = x0 < x1 ? 1 : -1;
  const std::int32_t sy = y0 < y1 ? 1 : -1;
  std::int64_t err = dx + dy;
  for (;;) {
    if (r == 0)
      img.set_clipped(x0, y0, c);
    else
      fill_disc(img, x0, y0, r, c);
    if (x0 == x1 && y0 == y1)
      break;
    const std::int64_t e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

/// The colour of each (x, y) column, index x + size_x * y, before scaling.
std::vector<Rgb> cell_colours_2d(const OccupancyGrid& grid, const RenderOptions& o) {
  std::vector<Rgb> colours(grid.size());
  // With a robot radius: the grid with its blocked zone occupied, which the risk is measured from.
  std::optional<OccupancyGrid> body;
  if (robot_radius_d2(o.params.robot_radius_m, grid.geometry()) > 0)
    body = blocked_grid(grid, o.params.robot_radius_m);
  std::vector<std::int32_t> d2;
  if (o.draw_risk)
    d2 = obstacle_distance_sq(body ? *body : grid, o.params.risk_radius_cells);
  const std::vector<CellState> cells = grid.dense();
  const std::vector<CellState> blocked = body ? body->dense() : std::vector<CellState>{};
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (body && cells[i] != CellState::occupied && blocked[i] == CellState::occupied) {
      colours[i] = cells[i] == CellState::unknown ? shade(kBlockedRgb, kUnknownShade) : kBlockedRgb;
      continue;
    }
    const double risk = o.draw_risk ? risk_cost(d2[i], o.params) : 0.0;
    colours[i] = cell_colour(cells[i], risk, o.params);
  }
  return colours;
}

std::vector<Rgb> column_colours_3d(const OccupancyGrid& grid) {
  const GridGeometry& g = grid.geometry();
  const std::size_t columns =
      static_cast<std::size_t>(g.size_x) * static_cast<std::size_t>(g.size_y);
  std::vector<std::int32_t> top(columns, -1);
  std::vector<std::uint8_t> has_free(columns, 0);
  // Block by block, as the grid is stored: a uniform block marks its columns at once (unknown
  // rock marks nothing), the others are read cell by cell.
  const BlockArray<CellState>& cells = grid.blocks();
  const std::int32_t wx = 1 << cells.bits_x(), wy = 1 << cells.bits_y(), wz = 1 << cells.bits_z();
  for (std::int32_t kz = 0; kz < cells.blocks_z(); ++kz) {
    const std::int32_t z0 = kz * wz, z1 = std::min(g.size_z, z0 + wz);
    for (std::int32_t ky = 0; ky < cells.blocks_y(); ++ky) {
      const std::int32_t y0 = ky * wy, y1 = std::min(g.size_y, y0 + wy);
      for (std::int32_t kx = 0; kx < cells.blocks_x(); ++kx) {
        const std::int32_t x0 = kx * wx, x1 = std::min(g.size_x, x0 + wx);
        const std::size_t b = cells.block_index(kx, ky, kz);
        const CellState* data = cells.block_data(b);
        const auto column = [&](std::int32_t x, std::int32_t y) {
          return static_cast<std::size_t>(x) +
                 static_cast<std::size_t>(g.size_x) * static_cast<std::size_t>(y);
        };
        if (cells.uniform(b)) {
          if (data[0] == CellState::unknown)
            continue;
          for (std::int32_t y = y0; y < y1; ++y) {
            for (std::int32_t x = x0; x < x1; ++x) {
              if (data[0] == CellState::occupied)
                top[column(x, y)] = std::max(top[column(x, y)], z1 - 1);
              else
                has_free[column(x, y)] = 1;
            }
          }
          continue;
        }
        for (std::int32_t z = z0; z < z1; ++z) {
          for (std::int32_t y = y0; y < y1; ++y) {
            for (std::int32_t x = x0; x < x1; ++x) {
              const CellState s = data[cells.offset_of(x, y, z)];
              if (s == CellState::occupied)
                top[column(x, y)] = std::max(top[column(x, y)], z);
              else if (s == CellState::free)
                has_free[column(x, y)] = 1;
            }
          }
        }
      }
    }
  }
  std::vector<Rgb> colours(columns);
  const double z_span = g.size_z > 1 ? static_cast<double>(g.size_z - 1) : 1.0;
  for (std::size_t c = 0; c < columns; ++c) {
    if (top[c] >= 0)
      colours[c] = height_colour(static_cast<double>(top[c]) / z_span);
    else
      colours[c] = has_free[c] != 0 ? kFreeRgb : kUnknownRgb;
  }
  return colours;
}

// ---- PLY ----------------------------------------------------------------------------------

/// Appends "x y z r g b\n", coordinates as the shortest text that reads back as the same float.
void append_vertex(std::string& out, const Point& p, const Rgb& c) {
  std::array<char, 32> buf{};
  for (const double v : {p.x, p.y, p.z}) {
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), static_cast<float>(v));
    out.append(buf.data(), res.ptr);
    out += ' ';
  }
  out += std::to_string(c.r);
  out += ' ';
  out += std::to_string(c.g);
  out += ' ';
  out += std::to_string(c.b);
  out += '\n';
}

}  // namespace

Rgb cell_colour(CellState s, double risk, const CostParams& params) {
  if (s == CellState::occupied)
    return kOccupiedRgb;
  Rgb c = kFreeRgb;
  if (risk > 0.0) {
    const double t = std::clamp(risk / (params.unknown_cost / 2.0), 0.0, 1.0);
    c = t < 0.5 ? lerp(kRiskLowRgb, kRiskMidRgb, t / 0.5)
                : lerp(kRiskMidRgb, kRiskHighRgb, (t - 0.5) / 0.5);
  }
  return s == CellState::unknown ? shade(c, kUnknownShade) : c;
}

Rgb height_colour(double t) {
  return lerp(kHeightLowRgb, kHeightHighRgb, std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0);
}

Rgb path_colour(std::size_t i) {
  static constexpr std::array<Rgb, 8> kPalette = {{
      {0, 114, 255},   // blue
      {0, 160, 0},     // green
      {200, 0, 200},   // magenta
      {0, 190, 190},   // cyan
      {110, 50, 200},  // violet
      {0, 0, 170},     // navy
      {255, 0, 130},   // pink
      {90, 130, 0},    // olive
  }};
  return kPalette[i % kPalette.size()];
}

std::int32_t line_width_px(std::int32_t scale_px) {
  return 2 * std::clamp(scale_px / 6, 0, 6) + 1;
}

std::int32_t marker_radius_px(std::int32_t scale_px) {
  return std::max(3, (3 * scale_px) / 5);
}

Result<RgbImage> render_map(const OccupancyGrid& grid, const std::vector<RenderPath>& paths,
                            const RenderOptions& o) {
  using R = Result<RgbImage>;
  try {
    const GridGeometry& g = grid.geometry();
    if (grid.size() == 0 || !g.valid())
      return R::failure("render: the grid has no cells");
    if (o.scale_px < 1) {
      return R::failure("render: the scale must be at least 1 pixel per cell, got " +
                        std::to_string(o.scale_px));
    }
    const std::int64_t w = std::int64_t{g.size_x} * o.scale_px;
    const std::int64_t h = std::int64_t{g.size_y} * o.scale_px;
    const std::int64_t limit = std::min(o.max_pixels, kMaxImagePixels);
    if (w > kMaxImageSide || h > kMaxImageSide || w * h > limit) {
      return R::failure("render: " + std::to_string(w) + " x " + std::to_string(h) + " pixels (" +
                        size_text(g) + " at " + std::to_string(o.scale_px) +
                        " px per cell) is too large: at most " + std::to_string(kMaxImageSide) +
                        " pixels on a side and " + std::to_string(limit) +
                        " pixels in all; use a smaller scale");
    }
    if (g.is_2d() && o.draw_risk && o.params.validate() != Status::ok)
      return R::failure("render: invalid cost parameters for the risk layer");
    if (std::string why = check_paths(g, paths); !why.empty())
      return R::failure("render: " + why);

    const std::vector<Rgb> colours = g.is_2d() ? cell_colours_2d(grid, o) : column_colours_3d(grid);

    const auto s = o.scale_px;
    RgbImage img(static_cast<std::int32_t>(w), static_cast<std::int32_t>(h));
    const std::size_t stride = 3 * static_cast<std::size_t>(w);
    std::vector<std::uint8_t> row(stride);
    for (std::int32_t y = 0; y < g.size_y; ++y) {
      for (std::int32_t x = 0; x < g.size_x; ++x) {
        const Rgb c = colours[static_cast<std::size_t>(x) +
                              static_cast<std::size_t>(g.size_x) * static_cast<std::size_t>(y)];
        std::uint8_t* p =
            row.data() + 3 * static_cast<std::size_t>(x) * static_cast<std::size_t>(s);
        for (std::int32_t k = 0; k < s; ++k, p += 3) {
          p[0] = c.r;
          p[1] = c.g;
          p[2] = c.b;
        }
      }
      const std::int32_t block = o.flip_y ? g.size_y - 1 - y : y;
      for (std::int32_t k = 0; k < s; ++k) {
        const std::size_t image_row =
            static_cast<std::size_t>(block) * static_cast<std::size_t>(s) +
            static_cast<std::size_t>(k);
        std::copy(row.begin(), row.end(),
                  img.rgb.begin() + static_cast<std::ptrdiff_t>(stride * image_row));
      }
    }

    // Centre pixel of a cell's block (the block's middle pixel, or the one right/below of the
    // middle for even scales).
    const auto centre_x = [&](const Cell& c) { return c.x * s + s / 2; };
    const auto centre_y = [&](const Cell& c) {
      return (o.flip_y ? g.size_y - 1 - c.y : c.y) * s + s / 2;
    };
    const std::int32_t half_width = line_width_px(s) / 2;
    // Pixel of a continuous point (cell units): a cell centre maps to centre_x / centre_y.
    const auto clamp_px = [](double v, std::int32_t n) {
      return static_cast<std::int32_t>(std::clamp(std::floor(v), 0.0, static_cast<double>(n - 1)));
    };
    const auto point_x = [&](const GridPoint& v) { return clamp_px(v.x * s, g.size_x * s); };
    const auto point_y = [&](const GridPoint& v) {
      return clamp_px((o.flip_y ? g.size_y - v.y : v.y) * s, g.size_y * s);
    };
    for (const RenderPath& path : paths) {
      if (!path.draw_line)
        continue;
      for (std::size_t i = 0; i + 1 < path.line.size(); ++i) {
        draw_line(img, point_x(path.line[i]), point_y(path.line[i]), point_x(path.line[i + 1]),
                  point_y(path.line[i + 1]), half_width, path.colour);
      }
      if (!path.line.empty())
        continue;
      for (std::size_t i = 0; i < path.cells.size(); ++i) {
        const Cell& a = path.cells[i];
        const Cell& b = path.cells[i + 1 < path.cells.size() ? i + 1 : i];
        draw_line(img, centre_x(a), centre_y(a), centre_x(b), centre_y(b), half_width, path.colour);
      }
    }
    if (o.mark_ends) {
      const std::int32_t radius = marker_radius_px(s);
      const std::int32_t outline = std::max(1, s / 12);
      for (const RenderPath& path : paths) {
        if (path.cells.empty())
          continue;
        const Cell& start = path.cells.front();
        const Cell& goal = path.cells.back();
        fill_square(img, centre_x(goal), centre_y(goal), radius + outline, kMarkerOutlineRgb);
        fill_square(img, centre_x(goal), centre_y(goal), radius, path.colour);
        fill_disc(img, centre_x(start), centre_y(start), radius + outline, kMarkerOutlineRgb);
        fill_disc(img, centre_x(start), centre_y(start), radius, path.colour);
      }
    }
    return img;
  } catch (const std::bad_alloc&) {
    return R::failure("render: out of memory");
  }
}

Result<std::size_t> write_ply(const std::string& path, const OccupancyGrid& grid,
                              const std::vector<RenderPath>& paths, const PlyOptions& options) {
  using R = Result<std::size_t>;
  const GridGeometry& g = grid.geometry();
  if (grid.size() == 0 || !g.valid())
    return R::failure(detail::file_error(path, "the grid has no cells"));
  if (std::string why = check_paths(g, paths); !why.empty())
    return R::failure(detail::file_error(path, why));

  std::size_t count = grid.count(CellState::occupied);
  if (options.include_unknown)
    count += grid.count(CellState::unknown);
  for (const RenderPath& p : paths)
    count += p.cells.size() + p.line.size();
  if (count > kMaxPlyVertices) {
    return R::failure(detail::file_error(path, std::to_string(count) +
                                                   " points are too many (at most " +
                                                   std::to_string(kMaxPlyVertices) + ")"));
  }

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    const int err = errno;
    return R::failure(
        detail::file_error(path, std::string("cannot open for writing: ") + std::strerror(err)));
  }
  bool ok = true;
  int err = 0;
  std::string buf;
  const auto flush = [&] {
    if (ok && !buf.empty() && std::fwrite(buf.data(), 1, buf.size(), file) != buf.size()) {
      err = errno;
      ok = false;
    }
    buf.clear();
  };
  try {
    buf += "ply\nformat ascii 1.0\ncomment written by dsp render\n";
    std::array<char, 64> res{};
    std::snprintf(res.data(), res.size(), "%.9g", g.resolution_m);
    buf += "comment grid " + size_text(g) + ", resolution " + res.data() +
           " m; points are cell centres in metres\n";
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const Rgb& c = paths[i].colour;
      buf += "comment path " + std::to_string(i) + ": " + std::to_string(paths[i].cells.size()) +
             " cells" +
             (paths[i].line.empty()
                  ? std::string()
                  : " and " + std::to_string(paths[i].line.size()) + " smoothed vertices") +
             ", colour " + std::to_string(c.r) + " " + std::to_string(c.g) + " " +
             std::to_string(c.b);
      if (!paths[i].label.empty())
        buf += ", " + detail::single_line(paths[i].label);
      buf += '\n';
    }
    buf += "element vertex " + std::to_string(count) +
           "\nproperty float x\nproperty float y\nproperty float z\n"
           "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";

    constexpr std::size_t kChunk = std::size_t{1} << 20;
    const double z_span = g.size_z > 1 ? static_cast<double>(g.size_z - 1) : 1.0;
    // In linear order (z, then y, then x), as the grid is indexed, but read by blocks: a
    // uniform block that writes no point (free, or unknown without include_unknown) is skipped
    // a row segment at a time, and a row of blocks with nothing to write is skipped whole.
    const BlockArray<CellState>& cells = grid.blocks();
    const auto writes_nothing = [&](std::size_t b) {
      if (!cells.uniform(b))
        return false;
      const CellState s = cells.block_data(b)[0];
      return s == CellState::free || (s == CellState::unknown && !options.include_unknown);
    };
    const std::int32_t wx = 1 << cells.bits_x(), wy = 1 << cells.bits_y(), wz = 1 << cells.bits_z();
    std::vector<std::uint8_t> row_has(static_cast<std::size_t>(cells.blocks_y()));
    for (std::int32_t kz = 0; kz < cells.blocks_z() && ok; ++kz) {
      for (std::int32_t ky = 0; ky < cells.blocks_y(); ++ky) {
        std::uint8_t any = 0;
        for (std::int32_t kx = 0; kx < cells.blocks_x() && any == 0; ++kx)
          any = writes_nothing(cells.block_index(kx, ky, kz)) ? 0 : 1;
        row_has[static_cast<std::size_t>(ky)] = any;
      }
      for (std::int32_t z = kz * wz; z < std::min(g.size_z, (kz + 1) * wz) && ok; ++z) {
        for (std::int32_t ky = 0; ky < cells.blocks_y(); ++ky) {
          if (row_has[static_cast<std::size_t>(ky)] == 0)
            continue;
          for (std::int32_t y = ky * wy; y < std::min(g.size_y, (ky + 1) * wy); ++y) {
            for (std::int32_t kx = 0; kx < cells.blocks_x(); ++kx) {
              const std::size_t b = cells.block_index(kx, ky, kz);
              if (writes_nothing(b))
                continue;
              const CellState* data = cells.block_data(b);
              for (std::int32_t x = kx * wx; x < std::min(g.size_x, (kx + 1) * wx); ++x) {
                const CellState s = data[cells.offset_of(x, y, z)];
                if (s == CellState::free || (s == CellState::unknown && !options.include_unknown))
                  continue;
                const Cell c{x, y, z};
                const Rgb colour =
                    s == CellState::occupied
                        ? height_colour(g.size_z > 1 ? static_cast<double>(c.z) / z_span : 0.0)
                        : kUnknownRgb;
                append_vertex(buf, g.to_world(c), colour);
                if (buf.size() >= kChunk)
                  flush();
              }
            }
          }
        }
      }
    }
    for (const RenderPath& p : paths) {
      for (const Cell& c : p.cells) {
        append_vertex(buf, g.to_world(c), p.colour);
        if (buf.size() >= kChunk)
          flush();
      }
      for (const GridPoint& v : p.line) {
        const Point w{g.origin_m.x + v.x * g.resolution_m, g.origin_m.y + v.y * g.resolution_m,
                      g.origin_m.z + v.z * g.resolution_m};
        append_vertex(buf, w, p.colour);
        if (buf.size() >= kChunk)
          flush();
      }
    }
    flush();
  } catch (const std::bad_alloc&) {
    ok = false;
  }
  if (ok && std::fflush(file) != 0) {
    err = errno;
    ok = false;
  }
  if (std::ferror(file) != 0 && ok) {
    err = errno;
    ok = false;
  }
  if (std::fclose(file) != 0 && ok) {
    err = errno;
    ok = false;
  }
  if (!ok) {
    std::remove(path.c_str());
    return R::failure(detail::file_error(
        path, std::string("cannot write the PLY file: ") +
                  (err != 0 ? std::strerror(err) : "write error or out of memory")));
  }
  return count;
}

}  // namespace dsp::io
