// The PNG writer, the map renderer, the PLY writer and the JSON path-line reader. PNGs are
// written to a temporary directory and decoded again with libpng, independently of the writer.
#include <gtest/gtest.h>
#include <png.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/io/image.hpp"
#include "dsp/io/path_reader.hpp"
#include "dsp/io/render.hpp"
#include "io/io_test_util.hpp"

// Found by argument-dependent lookup, for gtest's messages; internal to this test.
namespace dsp::io {
[[maybe_unused]] static std::ostream& operator<<(std::ostream& os, const Rgb& c) {
  return os << "rgb(" << int{c.r} << "," << int{c.g} << "," << int{c.b} << ")";
}
}  // namespace dsp::io

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::GridGeometry;
using dsp::OccupancyGrid;
using dsp::io::RenderOptions;
using dsp::io::RenderPath;
using dsp::io::Rgb;
using dsp::io::RgbImage;
using dsp::test::expect_failure;
using dsp::test::TempDir;

/// Decodes an 8-bit RGB PNG with libpng's simplified API; fails the test on any other file.
RgbImage decode_png(const std::string& path) {
  png_image info{};
  info.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&info, path.c_str()) == 0) {
    ADD_FAILURE() << path << ": " << info.message;
    return {};
  }
  EXPECT_EQ(info.format, static_cast<png_uint_32>(PNG_FORMAT_RGB)) << "not an RGB PNG";
  info.format = PNG_FORMAT_RGB;
  RgbImage img(static_cast<std::int32_t>(info.width), static_cast<std::int32_t>(info.height));
  if (png_image_finish_read(&info, nullptr, img.rgb.data(), 0, nullptr) == 0) {
    ADD_FAILURE() << path << ": " << info.message;
    png_image_free(&info);
    return {};
  }
  return img;
}

// The test map, 8 x 7 cells (row y = 0 at the top of the unflipped picture):
//   y=0  ? . . . . . . .      (0,0) unknown next to the obstacle: unknown with risk
//   y=1  . @ . . . . . .      (1,1) occupied
//   y=2  . . . . ? ? . .      (4,2), (5,2), (4,3), (5,3) unknown, out of the obstacle's reach
//   y=3  . . . . ? ? . .
//   y=4  . . . . . . . .
//   y=5  . . . . . . . .      the path runs along this row, (0,5) -> (7,5)
//   y=6  . . . . . . . .
OccupancyGrid test_grid() {
  OccupancyGrid g(GridGeometry{8, 7, 1, 1.0, {}});
  g.set({0, 0, 0}, CellState::unknown);
  g.set({1, 1, 0}, CellState::occupied);
  for (const Cell c : {Cell{4, 2, 0}, Cell{5, 2, 0}, Cell{4, 3, 0}, Cell{5, 3, 0}})
    g.set(c, CellState::unknown);
  return g;
}

RenderPath row5_path() {
  RenderPath p;
  for (std::int32_t x = 0; x < 8; ++x)
    p.cells.push_back({x, 5, 0});
  p.colour = Rgb{0, 114, 255};
  return p;
}

constexpr std::int32_t kScale = 3;

/// The colour of the centre pixel of cell (x, y) in an unflipped picture at kScale.
Rgb centre(const RgbImage& img, std::int32_t x, std::int32_t y) {
  return img.at(x * kScale + kScale / 2, y * kScale + kScale / 2);
}

/// Every pixel of the block of cell (x, y) has colour c.
bool block_is(const RgbImage& img, std::int32_t x, std::int32_t y, Rgb c) {
  for (std::int32_t dy = 0; dy < kScale; ++dy) {
    for (std::int32_t dx = 0; dx < kScale; ++dx) {
      if (!(img.at(x * kScale + dx, y * kScale + dy) == c))
        return false;
    }
  }
  return true;
}

RgbImage render_ok(const OccupancyGrid& g, const std::vector<RenderPath>& paths,
                   const RenderOptions& o) {
  auto r = dsp::io::render_map(g, paths, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? r.value() : RgbImage{};
}

// ---- PNG writer --------------------------------------------------------------------------

TEST(PngWriter, RoundTripsEveryPixel) {
  TempDir dir("dsp_render_");
  RgbImage img(17, 5);
  for (std::int32_t y = 0; y < img.height; ++y) {
    for (std::int32_t x = 0; x < img.width; ++x) {
      img.set(x, y,
              Rgb{static_cast<std::uint8_t>(15 * x), static_cast<std::uint8_t>(50 * y),
                  static_cast<std::uint8_t>((x * y) % 256)});
    }
  }
  const std::string path = dir.path("gradient.png");
  const auto written = dsp::io::write_png(path, img);
  ASSERT_TRUE(written.ok()) << written.error();
  EXPECT_EQ(written.value(), std::filesystem::file_size(path));
  const RgbImage back = decode_png(path);
  EXPECT_EQ(back.width, 17);
  EXPECT_EQ(back.height, 5);
  EXPECT_TRUE(back == img);
}

TEST(PngWriter, MissingDirectoryIsAnErrorNamingThePath) {
  TempDir dir("dsp_render_");
  const std::string path = dir.path("no/such/dir/out.png");
  const auto r = dsp::io::write_png(path, RgbImage(4, 4));
  expect_failure(r, path, "cannot open");
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(PngWriter, ADirectoryIsNotWritable) {
  TempDir dir("dsp_render_");
  const std::string path = dir.path("");
  expect_failure(dsp::io::write_png(path, RgbImage(4, 4)), path, "cannot open");
}

TEST(PngWriter, InvalidImagesAreRefusedBeforeTheFileIsCreated) {
  TempDir dir("dsp_render_");
  const std::string path = dir.path("bad.png");
  expect_failure(dsp::io::write_png(path, RgbImage{}), path, "empty image");
  RgbImage short_data(4, 4);
  short_data.rgb.pop_back();
  expect_failure(dsp::io::write_png(path, short_data), path, "expected 3 x 4 x 4");
  RgbImage absurd;  // no pixel data: the size check must come before any use of it
  absurd.width = dsp::io::kMaxImageSide + 1;
  absurd.height = 1;
  expect_failure(dsp::io::write_png(path, absurd), path, "too large");
  absurd.width = 100'000;
  absurd.height = 100'000;  // each side allowed, 10^10 pixels in all
  expect_failure(dsp::io::write_png(path, absurd), path, "megapixels");
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---- 2D rendering ------------------------------------------------------------------------

TEST(Render, SizeAndCellColoursWithoutRisk) {
  TempDir dir("dsp_render_");
  RenderOptions o;
  o.scale_px = kScale;
  o.draw_risk = false;
  const RgbImage img = render_ok(test_grid(), {}, o);
  const std::string path = dir.path("map.png");
  ASSERT_TRUE(dsp::io::write_png(path, img).ok());
  const RgbImage png = decode_png(path);
  ASSERT_EQ(png.width, 8 * kScale);
  ASSERT_EQ(png.height, 7 * kScale);
  EXPECT_TRUE(block_is(png, 7, 0, Rgb{255, 255, 255}));  // free
  EXPECT_TRUE(block_is(png, 4, 2, Rgb{160, 160, 160}));  // unknown
  EXPECT_TRUE(block_is(png, 1, 1, Rgb{0, 0, 0}));        // occupied
  EXPECT_TRUE(block_is(png, 2, 1, Rgb{255, 255, 255}));  // next to the obstacle, risk not drawn
  EXPECT_TRUE(block_is(png, 0, 0, Rgb{160, 160, 160}));  // unknown next to it
}

TEST(Render, RiskColoursCellsNearObstaclesOnly) {
  RenderOptions o;
  o.scale_px = kScale;
  o.draw_risk = true;  // default CostParams: released, r = 2, C_u = 10000
  const RgbImage img = render_ok(test_grid(), {}, o);
  EXPECT_TRUE(block_is(img, 1, 1, dsp::io::kOccupiedRgb));
  // Free cells out of the risk window stay white, unknown ones grey.
  EXPECT_EQ(centre(img, 7, 0), dsp::io::kFreeRgb);
  EXPECT_EQ(centre(img, 7, 6), dsp::io::kFreeRgb);
  EXPECT_EQ(centre(img, 4, 2), dsp::io::kUnknownRgb);
  // A free cell next to the obstacle is coloured, uniformly over its block.
  const Rgb near = centre(img, 2, 1);
  EXPECT_NE(near, dsp::io::kFreeRgb);
  EXPECT_TRUE(block_is(img, 2, 1, near));
  // Higher risk is further along the ramp: a face neighbour (d^2 = 1) has less green than a
  // cell two steps away (d^2 = 4).
  const Rgb far = centre(img, 3, 1);
  EXPECT_NE(far, dsp::io::kFreeRgb);
  EXPECT_LT(near.g, far.g) << near << " vs " << far;
  // Unknown with risk: neither plain unknown nor the free colour of the same risk.
  const Rgb unknown_near = centre(img, 0, 0);
  EXPECT_NE(unknown_near, dsp::io::kUnknownRgb);
  EXPECT_NE(unknown_near, centre(img, 2, 2));  // (2,2): free, same d^2 = 2 as (0,0)
  EXPECT_NE(centre(img, 2, 2), dsp::io::kFreeRgb);
  // The colour is the documented function of the risk cost.
  const dsp::CostParams p;
  EXPECT_EQ(near, dsp::io::cell_colour(CellState::free, dsp::risk_cost(1, p), p));
  EXPECT_EQ(unknown_near, dsp::io::cell_colour(CellState::unknown, dsp::risk_cost(2, p), p));
}

TEST(Render, RobotRadiusDrawsTheBlockedZoneAndRiskOutsideIt) {
  // One obstacle in a free 11 x 11 grid (1 m cells), a robot of 2 m, risk radius 1.
  dsp::GridGeometry g;
  g.size_x = 11;
  g.size_y = 11;
  OccupancyGrid grid(g, CellState::free);
  grid.set(Cell{5, 5, 0}, CellState::occupied);
  grid.set(Cell{5, 7, 0}, CellState::unknown);
  RenderOptions o;
  o.scale_px = kScale;
  o.params.risk_radius_cells = 1;
  o.params.robot_radius_m = 2.0;
  const RgbImage img = render_ok(grid, {}, o);
  EXPECT_TRUE(block_is(img, 5, 5, dsp::io::kOccupiedRgb));
  EXPECT_TRUE(block_is(img, 7, 5, dsp::io::kBlockedRgb));  // d = 2: blocked
  EXPECT_TRUE(block_is(img, 6, 6, dsp::io::kBlockedRgb));  // d = sqrt 2
  EXPECT_NE(centre(img, 7, 7), dsp::io::kBlockedRgb);      // d = sqrt 8 > 2
  EXPECT_NE(centre(img, 5, 7), dsp::io::kUnknownRgb);      // unknown, blocked: shaded violet
  EXPECT_NE(centre(img, 5, 7), dsp::io::kBlockedRgb);
  // The risk starts outside the blocked zone: (8, 5) is one cell from the blocked (7, 5).
  const dsp::CostParams& p = o.params;
  EXPECT_EQ(centre(img, 8, 5), dsp::io::cell_colour(CellState::free, dsp::risk_cost(1, p), p));
  EXPECT_EQ(centre(img, 10, 5), dsp::io::kFreeRgb);
  // Without the radius the same cells are the risk ring and free space.
  o.params.robot_radius_m = 0.0;
  const RgbImage point = render_ok(grid, {}, o);
  EXPECT_NE(centre(point, 6, 6), dsp::io::kBlockedRgb);
  EXPECT_EQ(centre(point, 8, 5), dsp::io::kFreeRgb);
}

TEST(Render, CellColourRamp) {
  const dsp::CostParams p;  // C_u = 10000: t = risk / 5000
  using dsp::io::cell_colour;
  EXPECT_EQ(cell_colour(CellState::free, 0.0, p), dsp::io::kFreeRgb);
  EXPECT_EQ(cell_colour(CellState::unknown, 0.0, p), dsp::io::kUnknownRgb);
  EXPECT_EQ(cell_colour(CellState::occupied, 4000.0, p), dsp::io::kOccupiedRgb);
  EXPECT_EQ(cell_colour(CellState::free, 1e-9, p), dsp::io::kRiskLowRgb);
  EXPECT_EQ(cell_colour(CellState::free, 2500.0, p), dsp::io::kRiskMidRgb);
  EXPECT_EQ(cell_colour(CellState::free, 5000.0, p), dsp::io::kRiskHighRgb);
  EXPECT_EQ(cell_colour(CellState::free, 1e9, p), dsp::io::kRiskHighRgb);  // clamped
}

TEST(Render, PathLineAndDistinctStartAndGoalMarkers) {
  RenderOptions o;
  o.scale_px = kScale;
  o.draw_risk = false;
  const RenderPath path = row5_path();
  const RgbImage img = render_ok(test_grid(), {path}, o);
  const Rgb white = dsp::io::kFreeRgb;
  // Middle cells of the path carry its colour on the line through the centres...
  for (std::int32_t x = 2; x <= 5; ++x)
    EXPECT_EQ(centre(img, x, 5), path.colour) << "cell " << x;
  // ...and the line is 1 px wide at this scale: the rows above and below stay white.
  ASSERT_EQ(dsp::io::line_width_px(kScale), 1);
  EXPECT_EQ(img.at(3 * kScale + 1, 5 * kScale), white);
  EXPECT_EQ(img.at(3 * kScale + 1, 5 * kScale + 2), white);
  EXPECT_EQ(centre(img, 3, 4), white);
  EXPECT_EQ(centre(img, 3, 6), white);
  // Start and goal centres are the path colour; a diagonal offset of 3 px is inside the goal's
  // square but outside the start's disc (where the black outline is).
  const std::int32_t sx = 0 * kScale + 1, gx = 7 * kScale + 1, y = 5 * kScale + 1;
  ASSERT_EQ(dsp::io::marker_radius_px(kScale), 3);
  EXPECT_EQ(img.at(sx, y), path.colour);
  EXPECT_EQ(img.at(gx, y), path.colour);
  EXPECT_EQ(img.at(gx - 3, y + 3), path.colour);
  EXPECT_EQ(img.at(sx + 3, y + 3), dsp::io::kMarkerOutlineRgb);
  EXPECT_EQ(img.at(sx + 3, y), path.colour);  // on the disc's axis: inside it
}

TEST(Render, PathWithoutLineShowsOnlyTheMarkers) {
  RenderOptions o;
  o.scale_px = kScale;
  o.draw_risk = false;
  RenderPath p;
  p.cells = {{0, 5, 0}, {7, 5, 0}};
  p.draw_line = false;
  const RgbImage img = render_ok(test_grid(), {p}, o);
  EXPECT_EQ(centre(img, 0, 5), p.colour);
  EXPECT_EQ(centre(img, 7, 5), p.colour);
  EXPECT_EQ(centre(img, 3, 5), dsp::io::kFreeRgb);
}

TEST(Render, FlipYMirrorsTheRows) {
  RenderOptions o;
  o.scale_px = kScale;
  const RgbImage down = render_ok(test_grid(), {}, o);
  o.flip_y = true;
  const RgbImage up = render_ok(test_grid(), {}, o);
  ASSERT_EQ(up.width, down.width);
  ASSERT_EQ(up.height, down.height);
  EXPECT_FALSE(up == down);  // the layout is not symmetric
  for (std::int32_t y = 0; y < down.height; ++y) {
    for (std::int32_t x = 0; x < down.width; ++x)
      ASSERT_EQ(up.at(x, up.height - 1 - y), down.at(x, y)) << x << "," << y;
  }
  // The occupied cell (1,1) is the second block row from the bottom.
  EXPECT_EQ(up.at(1 * kScale + 1, (7 - 1 - 1) * kScale + 1), dsp::io::kOccupiedRgb);
  // Paths follow: a path on row 5 is drawn on block row 1.
  o.draw_risk = false;
  const RgbImage with_path = render_ok(test_grid(), {row5_path()}, o);
  EXPECT_EQ(with_path.at(3 * kScale + 1, 1 * kScale + 1), row5_path().colour);
  EXPECT_EQ(with_path.at(3 * kScale + 1, 5 * kScale + 1), dsp::io::kFreeRgb);
}

TEST(Render, ThickerLinesAtLargerScales) {
  RenderOptions o;
  o.scale_px = 24;
  o.draw_risk = false;
  const RenderPath path = row5_path();
  const RgbImage img = render_ok(test_grid(), {path}, o);
  const std::int32_t w = dsp::io::line_width_px(24);
  ASSERT_GT(w, 1);
  const std::int32_t cx = 3 * 24 + 12, cy = 5 * 24 + 12;
  EXPECT_EQ(img.at(cx, cy - w / 2), path.colour);
  EXPECT_EQ(img.at(cx, cy + w / 2), path.colour);
  EXPECT_EQ(img.at(cx, cy - w / 2 - 1), dsp::io::kFreeRgb);
  EXPECT_EQ(img.at(cx, cy + w / 2 + 1), dsp::io::kFreeRgb);
}

TEST(Render, RefusesBadScalesHugeImagesAndCellsOutsideTheGrid) {
  RenderOptions o;
  o.scale_px = 0;
  auto r = dsp::io::render_map(test_grid(), {}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("scale"), std::string::npos) << r.error();
  o.scale_px = 200'000;  // 1.6M x 1.4M pixels: refused before allocating
  r = dsp::io::render_map(test_grid(), {}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("too large"), std::string::npos) << r.error();
  o.scale_px = 10;  // 80 x 70 = 5600 pixels
  o.max_pixels = 5599;
  EXPECT_FALSE(dsp::io::render_map(test_grid(), {}, o).ok());
  o.max_pixels = 5600;
  EXPECT_TRUE(dsp::io::render_map(test_grid(), {}, o).ok());

  RenderPath outside;
  outside.cells = {{0, 0, 0}, {8, 0, 0}};
  outside.label = "the label";
  r = dsp::io::render_map(test_grid(), {row5_path(), outside}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("path 1 (the label): cell (8,0)"), std::string::npos) << r.error();
  RenderPath three_d;
  three_d.cells = {{0, 0, 1}};
  r = dsp::io::render_map(test_grid(), {three_d}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("(0,0,1)"), std::string::npos) << r.error();
  EXPECT_FALSE(dsp::io::render_map(OccupancyGrid{}, {}, o).ok());
}

// ---- 3D projection -------------------------------------------------------------------------

TEST(Render, ThreeDTopDownProjection) {
  // 4 x 3 x 3 voxels, all unknown except:
  OccupancyGrid g(GridGeometry{4, 3, 3, 1.0, {}}, CellState::unknown);
  g.set({0, 0, 0}, CellState::occupied);  // column (0,0): occupied at z = 0 and z = 2
  g.set({0, 0, 2}, CellState::occupied);
  g.set({1, 0, 0}, CellState::occupied);  // column (1,0): occupied at z = 0, free above
  g.set({1, 0, 1}, CellState::free);
  g.set({2, 0, 1}, CellState::free);      // column (2,0): free and unknown
  g.set({1, 1, 1}, CellState::occupied);  // column (1,1): occupied at z = 1
  // column (3,0) and the rest of rows 1 and 2: all unknown.
  for (std::int32_t x = 0; x < 4; ++x) {
    for (std::int32_t z = 0; z < 3; ++z)
      g.set({x, 2, z}, CellState::free);  // row 2: all free, for the path
  }
  RenderOptions o;
  o.scale_px = 10;
  RenderPath path;
  for (std::int32_t x = 0; x < 4; ++x)
    path.cells.push_back({x, 2, x % 3});
  path.colour = dsp::io::path_colour(2);
  const RgbImage img = render_ok(g, {path}, o);
  ASSERT_EQ(img.width, 40);
  ASSERT_EQ(img.height, 30);
  const auto at = [&](std::int32_t x, std::int32_t y) { return img.at(x * 10 + 5, y * 10 + 5); };
  EXPECT_EQ(at(0, 0), dsp::io::kHeightHighRgb);
  EXPECT_EQ(at(1, 0), dsp::io::kHeightLowRgb);
  EXPECT_EQ(at(1, 1), dsp::io::height_colour(0.5));
  EXPECT_EQ(at(2, 0), dsp::io::kFreeRgb);
  EXPECT_EQ(at(3, 0), dsp::io::kUnknownRgb);
  EXPECT_EQ(at(0, 1), dsp::io::kUnknownRgb);
  EXPECT_EQ(at(1, 2), path.colour);
  EXPECT_EQ(at(2, 2), path.colour);
  EXPECT_EQ(img.at(15, 21), dsp::io::kFreeRgb);  // row 2 beside the line: free column
  // Dark low, light high.
  const auto luma = [](Rgb c) { return 299 * c.r + 587 * c.g + 114 * c.b; };
  EXPECT_LT(luma(dsp::io::kHeightLowRgb), luma(dsp::io::height_colour(0.5)));
  EXPECT_LT(luma(dsp::io::height_colour(0.5)), luma(dsp::io::kHeightHighRgb));
}

// ---- PLY ------------------------------------------------------------------------------------

struct Ply {
  std::vector<std::string> header;
  std::size_t declared = 0;
  std::vector<std::string> vertices;
};

Ply read_ply(const std::string& path) {
  Ply p;
  std::ifstream in(path);
  std::string line;
  bool body = false;
  while (std::getline(in, line)) {
    if (body) {
      p.vertices.push_back(line);
      continue;
    }
    p.header.push_back(line);
    if (line.rfind("element vertex ", 0) == 0)
      p.declared = std::stoul(line.substr(15));
    if (line == "end_header")
      body = true;
  }
  return p;
}

TEST(Ply, HeaderCountsOccupiedVoxelsAndPathCells) {
  TempDir dir("dsp_render_");
  // Resolution 0.5 m, origin (1, 2, 3): voxel (i, j, k) has centre (1.25 + i/2, 2.25 + j/2, ...).
  OccupancyGrid g(GridGeometry{3, 2, 2, 0.5, {1.0, 2.0, 3.0}});
  g.set({0, 0, 0}, CellState::occupied);
  g.set({2, 1, 1}, CellState::occupied);
  g.set({1, 1, 0}, CellState::unknown);
  RenderPath p;
  p.cells = {{0, 1, 0}, {1, 0, 1}, {2, 0, 1}};
  p.colour = Rgb{1, 2, 3};
  p.label = "my path";

  const std::string path = dir.path("cloud.ply");
  const auto r = dsp::io::write_ply(path, g, {p});
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value(), 2u + 3u);
  const Ply ply = read_ply(path);
  ASSERT_GE(ply.header.size(), 3u);
  EXPECT_EQ(ply.header[0], "ply");
  EXPECT_EQ(ply.header[1], "format ascii 1.0");
  EXPECT_EQ(ply.declared, 5u);
  ASSERT_EQ(ply.vertices.size(), 5u);
  bool labelled = false;
  for (const std::string& h : ply.header)
    labelled = labelled || (h.rfind("comment", 0) == 0 && h.find("my path") != std::string::npos);
  EXPECT_TRUE(labelled);

  // Occupied voxels in linear order, coloured by height; then the path.
  const auto fields = [](const std::string& s) {
    std::istringstream is(s);
    std::vector<double> v;
    for (double x; is >> x;)
      v.push_back(x);
    return v;
  };
  const Rgb low = dsp::io::kHeightLowRgb, high = dsp::io::kHeightHighRgb;
  EXPECT_EQ(fields(ply.vertices[0]),
            (std::vector<double>{1.25, 2.25, 3.25, double(low.r), double(low.g), double(low.b)}));
  EXPECT_EQ(fields(ply.vertices[1]), (std::vector<double>{2.25, 2.75, 3.75, double(high.r),
                                                          double(high.g), double(high.b)}));
  EXPECT_EQ(fields(ply.vertices[4]), (std::vector<double>{2.25, 2.25, 3.75, 1, 2, 3}));

  {
    dsp::io::PlyOptions o;
    o.include_unknown = true;
    const auto with_unknown = dsp::io::write_ply(path, g, {p}, o);
    ASSERT_TRUE(with_unknown.ok()) << with_unknown.error();
    EXPECT_EQ(with_unknown.value(), 6u);
    EXPECT_EQ(read_ply(path).vertices.size(), 6u);
  }
}

TEST(Ply, ErrorsNameTheFile) {
  TempDir dir("dsp_render_");
  const OccupancyGrid g(GridGeometry{3, 2, 1, 1.0, {}});
  const std::string missing = dir.path("none/cloud.ply");
  expect_failure(dsp::io::write_ply(missing, g, {}), missing, "cannot open");
  RenderPath p;
  p.cells = {{3, 0, 0}};
  const std::string path = dir.path("cloud.ply");
  expect_failure(dsp::io::write_ply(path, g, {p}), path, "outside the grid");
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---- JSON path lines -----------------------------------------------------------------------

TEST(PathReader, KeepsOkPathsSkipsOthers) {
  TempDir dir("dsp_render_");
  const std::string path =
      dir.write("paths.json",
                "{\"query\":0,\"status\":\"ok\",\"cells\":[[1,2],[2,3]],\"points\":[]}\n"
                "\n"
                "{\"query\":1,\"status\":\"no_path\",\"cells\":[]}\r\n"
                "{\"summary\":true,\"paths\":3}\n"
                "{\"step\":4,\"path\":[[0,0]]}\n"
                "  {\"status\":\"ok\",\"cells\":[[1,2,3],[4,5,6],[7,8,9]]}  \n"
                "{\"status\":\"ok\",\"cells\":[]}");
  const auto r = dsp::io::read_path_lines(path);
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& v = r.value();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].line, 1u);
  EXPECT_FALSE(v[0].three_d);
  EXPECT_EQ(v[0].cells, (std::vector<Cell>{{1, 2, 0}, {2, 3, 0}}));
  EXPECT_EQ(v[1].line, 6u);
  EXPECT_TRUE(v[1].three_d);
  EXPECT_EQ(v[1].cells.back(), (Cell{7, 8, 9}));
  EXPECT_EQ(v[2].line, 7u);
  EXPECT_TRUE(v[2].cells.empty());
}

TEST(PathReader, BadLinesAreErrorsWithTheirLineNumber) {
  TempDir dir("dsp_render_");
  const auto fails = [&](const std::string& second_line, const std::string& fragment) {
    const std::string path =
        dir.write("bad.json", "{\"status\":\"ok\",\"cells\":[[0,0]]}\n" + second_line + "\n");
    expect_failure(dsp::io::read_path_lines(path), path, "line 2: " + fragment);
  };
  fails("not json", "not a JSON object");
  fails("[1,2]", "not a JSON object");
  fails("{\"cells\":[[0,0]]}", "\"cells\" without a string \"status\"");
  fails("{\"status\":\"ok\",\"cells\":5}", "\"cells\" is not an array");
  fails("{\"status\":\"ok\",\"cells\":[[0]]}", "cell 0");
  fails("{\"status\":\"ok\",\"cells\":[[0,0],[1.5,2]]}", "cell 1");
  fails("{\"status\":\"ok\",\"cells\":[[0,0],[3000000000,2]]}", "cell 1");
  fails("{\"status\":\"ok\",\"cells\":[[0,0],[1,1,1]]}", "cells mix");
  const std::string missing = dir.path("missing.json");
  expect_failure(dsp::io::read_path_lines(missing), missing);
}

}  // namespace
