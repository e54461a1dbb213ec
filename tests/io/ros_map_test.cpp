// ROS map_server reader (.yaml + .pgm), against the shipped maps and small files written to a
// temporary directory.
//
// Expected numbers for the shipped maps come from a direct look at the raster with python
// (header: depot "P5 604 307 255" = 15 bytes; turtlebot3_world "P5 <comment> 384 384 255" = 52
// bytes; raster = the bytes after it, row-major from the image's top row):
//   depot.pgm:            5947 pixels 0, 8894 pixels 205, 170587 pixels 254
//   turtlebot3_world.pgm: 795 pixels 0, 138722 pixels 205, 7939 pixels 254
// Classification with p = (255 - v) / 255: 0 -> p = 1 (occupied); 254 -> p = 0.0039 (free);
// 205 -> p = 50/255 = 0.19608, free in depot (free_thresh 0.25) but unknown in turtlebot3_world
// (free_thresh 0.196 < 0.19608).
#include <gtest/gtest.h>

#include <string>

#include "dsp/io/map_reader.hpp"
#include "io/io_test_util.hpp"

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::OccupancyGrid;
using dsp::io::read_ros_map;
using dsp::io::ReadOptions;
using dsp::test::data;
using dsp::test::expect_failure;
using dsp::test::TempDir;

void expect_near(const dsp::Point& a, const dsp::Point& b) {
  EXPECT_NEAR(a.x, b.x, 1e-9);
  EXPECT_NEAR(a.y, b.y, 1e-9);
  EXPECT_NEAR(a.z, b.z, 1e-9);
}

/// A yaml with the turtlebot3 thresholds; `extra` is appended verbatim.
std::string yaml(const std::string& image, const std::string& extra = "",
                 const std::string& origin = "[1.0, -2.0, 0.0]", const std::string& negate = "0") {
  return "image: " + image +
         "\n"
         "resolution: 0.5\n"
         "origin: " +
         origin +
         "\n"
         "negate: " +
         negate +
         "\n"
         "occupied_thresh: 0.65\n"
         "free_thresh: 0.196\n" +
         extra;
}

// A 3 x 2 image (top row first):   0 254 205
//                                254   0 128
// p = (255 - v) / 255: 0 occupied, 254 free, 205 (p 0.196078) and 128 (p 0.498) unknown.
std::string p5_image() {
  std::string s = "P5\n# a comment\n3 2\n255\n";
  for (const int v : {0, 254, 205, 254, 0, 128}) {
    s.push_back(static_cast<char>(v));
  }
  return s;
}
const char* const kP2Image =
    "P2\n3 2 # width height\n# another comment\n255\n0 254 205\n254 0 128\n";

/// The grid of p5_image() / kP2Image: y = 0 is the image's bottom row.
void expect_small_grid(const OccupancyGrid& g) {
  ASSERT_EQ(g.geometry().size_x, 3);
  ASSERT_EQ(g.geometry().size_y, 2);
  EXPECT_EQ(g.geometry().size_z, 1);
  EXPECT_EQ(g.geometry().resolution_m, 0.5);
  EXPECT_EQ(g.geometry().origin_m, (dsp::Point{1.0, -2.0, 0.0}));
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::free);  // bottom row: 254 0 128
  EXPECT_EQ(g.at(Cell{1, 0, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{2, 0, 0}), CellState::unknown);
  EXPECT_EQ(g.at(Cell{0, 1, 0}), CellState::occupied);  // top row: 0 254 205
  EXPECT_EQ(g.at(Cell{1, 1, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{2, 1, 0}), CellState::unknown);
  // world = origin + (cell + 0.5) * resolution
  expect_near(g.geometry().to_world(Cell{2, 1, 0}), dsp::Point{2.25, -1.25, 0.25});
}

// ---- shipped maps
// --------------------------------------------------------------------------------

TEST(RosMap, Depot) {
  const auto r = read_ros_map(data("rosmap/depot.yaml"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.geometry().size_x, 604);
  EXPECT_EQ(g.geometry().size_y, 307);
  EXPECT_EQ(g.geometry().size_z, 1);
  EXPECT_EQ(g.geometry().resolution_m, 0.05);
  EXPECT_EQ(g.geometry().origin_m, (dsp::Point{0.0, 0.0, 0.0}));
  EXPECT_EQ(g.count(CellState::occupied), 5947u);
  EXPECT_EQ(g.count(CellState::free), 8894u + 170587u);
  EXPECT_EQ(g.count(CellState::unknown), 0u);
  // Image row 0, column 157 is 0 (occupied) and is grid row 306; image row 306 there is 205.
  EXPECT_EQ(g.at(Cell{157, 306, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{157, 0, 0}), CellState::free);
  // Image row 304, column 28 is the lowest 0 pixel in the image: grid row 2.
  EXPECT_EQ(g.at(Cell{28, 2, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{300, 156, 0}), CellState::free);  // image row 150, column 300: 254
  expect_near(g.geometry().to_world(Cell{157, 306, 0}), dsp::Point{7.875, 15.325, 0.025});
}

TEST(RosMap, Turtlebot3World) {
  const auto r = read_ros_map(data("rosmap/turtlebot3_world.yaml"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.geometry().size_x, 384);
  EXPECT_EQ(g.geometry().size_y, 384);
  EXPECT_EQ(g.geometry().resolution_m, 0.05);
  EXPECT_EQ(g.geometry().origin_m, (dsp::Point{-10.0, -10.0, 0.0}));
  EXPECT_EQ(g.count(CellState::occupied), 795u);
  EXPECT_EQ(g.count(CellState::free), 7939u);
  EXPECT_EQ(g.count(CellState::unknown), 138722u);
  // Image row 132 (the topmost with a 0 pixel): column 184 is 0, column 185 is 254. Grid row
  // 383 - 132 = 251. The mirrored image row 251 holds 205 at column 184.
  EXPECT_EQ(g.at(Cell{184, 251, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{185, 251, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{184, 132, 0}), CellState::unknown);
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::unknown);
  const dsp::Point w = g.geometry().to_world(Cell{184, 251, 0});
  expect_near(w, dsp::Point{-10.0 + 184.5 * 0.05, -10.0 + 251.5 * 0.05, 0.025});
  const auto back = g.geometry().to_cell(w);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(*back, (Cell{184, 251, 0}));
}

// ---- small files
// ---------------------------------------------------------------------------------

TEST(RosMap, P5BottomRowIsYZero) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const auto r = read_ros_map(dir.write("small.yaml", yaml("small.pgm")));
  ASSERT_TRUE(r.ok()) << r.error();
  expect_small_grid(r.value());
}

TEST(RosMap, P2ReadsLikeP5) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", kP2Image);
  const auto r = read_ros_map(dir.write("small.yaml", yaml("small.pgm", "mode: trinary\n")));
  ASSERT_TRUE(r.ok()) << r.error();
  expect_small_grid(r.value());
}

TEST(RosMap, Negate) {
  // p = v / 255: 0 -> 0 free, 254 -> 0.996 occupied, 205 -> 0.804 occupied, 128 -> 0.502 unknown.
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const auto r =
      read_ros_map(dir.write("small.yaml", yaml("small.pgm", "", "[1.0, -2.0, 0.0]", "1")));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::occupied);  // 254
  EXPECT_EQ(g.at(Cell{1, 0, 0}), CellState::free);      // 0
  EXPECT_EQ(g.at(Cell{2, 0, 0}), CellState::unknown);   // 128
  EXPECT_EQ(g.at(Cell{0, 1, 0}), CellState::free);      // 0
  EXPECT_EQ(g.at(Cell{1, 1, 0}), CellState::occupied);  // 254
  EXPECT_EQ(g.at(Cell{2, 1, 0}), CellState::occupied);  // 205
}

TEST(RosMap, MaxvalOtherThan255IsScaled) {
  // maxval 15, p = (15 - v) / 15: 0 -> 1 occupied, 15 -> 0 free, 3 -> 0.8 occupied,
  // 10 -> 0.333 unknown.
  TempDir dir("dsp_rosmap_");
  dir.write("m15.pgm", "P2\n4 1\n15\n0 15 3 10\n");
  const auto r = read_ros_map(dir.write("m15.yaml", yaml("m15.pgm")));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{1, 0, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{2, 0, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{3, 0, 0}), CellState::unknown);

  // 16-bit binary samples are big-endian: 0x0000, 0xffff, 0x8000.
  std::string p5 = "P5 3 1 65535\n";
  for (const int b : {0x00, 0x00, 0xff, 0xff, 0x80, 0x00}) {
    p5.push_back(static_cast<char>(b));
  }
  dir.write("m16.pgm", p5);
  const auto r16 = read_ros_map(dir.write("m16.yaml", yaml("m16.pgm")));
  ASSERT_TRUE(r16.ok()) << r16.error();
  EXPECT_EQ(r16.value().at(Cell{0, 0, 0}), CellState::occupied);
  EXPECT_EQ(r16.value().at(Cell{1, 0, 0}), CellState::free);
  EXPECT_EQ(r16.value().at(Cell{2, 0, 0}), CellState::unknown);
}

TEST(RosMap, ImagePathRelativeToYamlOrAbsolute) {
  TempDir dir("dsp_rosmap_");
  const std::string image = dir.write("images/small.pgm", p5_image());
  const auto relative = read_ros_map(dir.write("maps/rel.yaml", yaml("../images/small.pgm")));
  ASSERT_TRUE(relative.ok()) << relative.error();
  expect_small_grid(relative.value());
  const auto absolute = read_ros_map(dir.write("abs.yaml", yaml(image)));
  ASSERT_TRUE(absolute.ok()) << absolute.error();
  expect_small_grid(absolute.value());
}

TEST(RosMap, YamlVariants) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const std::string text =
      "# saved by hand\r\n"
      "image: \"small.pgm\"   # quoted\r\n"
      "resolution: 0.5\r\n"
      "origin:\r\n"
      "  - 1.0\r\n"
      "  - -2\r\n"
      "  - 0\r\n"
      "negate: false\r\n"
      "occupied_thresh: 0.65\r\n"
      "free_thresh: 0.196\r\n"
      "some_other_key: ignored\r\n";
  const auto r = read_ros_map(dir.write("variants.yaml", text));
  ASSERT_TRUE(r.ok()) << r.error();
  expect_small_grid(r.value());
}

TEST(RosMap, BrokenYamlIsAnErrorNamingTheYaml) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const std::string full = yaml("small.pgm");
  auto without = [&](const std::string& key) {
    std::string out;
    std::size_t pos = 0;
    while (pos < full.size()) {
      const std::size_t end = full.find('\n', pos);
      const std::string line = full.substr(pos, end - pos + 1);
      if (line.rfind(key + ":", 0) != 0) {
        out += line;
      }
      pos = end + 1;
    }
    return out;
  };
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"no_image.yaml", without("image"), "image"},
      {"no_resolution.yaml", without("resolution"), "resolution"},
      {"no_origin.yaml", without("origin"), "origin"},
      {"no_negate.yaml", without("negate"), "negate"},
      {"no_occ.yaml", without("occupied_thresh"), "occupied_thresh"},
      {"no_free.yaml", without("free_thresh"), "free_thresh"},
      {"yaw.yaml", yaml("small.pgm", "", "[1.0, -2.0, 0.5]"), "yaw"},
      {"short_origin.yaml", yaml("small.pgm", "", "[1.0, -2.0]"), "origin"},
      {"text_origin.yaml", yaml("small.pgm", "", "[1.0, x, 0]"), "origin"},
      {"negate2.yaml", yaml("small.pgm", "", "[1.0, -2.0, 0.0]", "2"), "negate"},
      {"mode_scale.yaml", yaml("small.pgm", "mode: scale\n"), "scale"},
      {"mode_raw.yaml", yaml("small.pgm", "mode: raw\n"), "raw"},
      {"mode_bogus.yaml", yaml("small.pgm", "mode: bogus\n"), "bogus"},
      {"zero_res.yaml", "resolution: 0\n" + without("resolution"), "resolution"},
      {"text_res.yaml", "resolution: fine\n" + without("resolution"), "line 1"},
      {"thresh_range.yaml", without("free_thresh") + "free_thresh: 1.5\n", "free_thresh"},
      {"thresh_order.yaml", without("free_thresh") + "free_thresh: 0.9\n", "free_thresh"},
      {"garbage.yaml", full + "this is not yaml\n", "line 7"},
      {"duplicate.yaml", full + "negate: 1\n", "line 7"},
      {"empty.yaml", "", "image"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_ros_map(path), path, c.fragment);
  }
  const std::string missing = dir.path("missing.yaml");
  expect_failure(read_ros_map(missing), missing);
}

TEST(RosMap, BrokenImageIsAnErrorNamingTheImage) {
  TempDir dir("dsp_rosmap_");
  std::string truncated_p5 = p5_image();
  truncated_p5.pop_back();
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"truncated_p5.pgm", truncated_p5, "truncated"},
      {"truncated_p2.pgm", "P2\n3 2\n255\n0 254 205\n254 0\n", "truncated"},
      {"header_only.pgm", "P5\n3 2\n255", "truncated"},
      {"bad_magic.pgm", "P6\n3 2\n255\n", "P5"},
      {"png.pgm", "\x89PNG\r\n\x1a\n", "PGM"},
      {"empty.pgm", "", "PGM"},
      {"bad_width.pgm", "P2\nthree 2\n255\n", "width"},
      {"zero_height.pgm", "P2\n3 0\n255\n", "height"},
      {"bad_maxval.pgm", "P2\n3 2\n70000\n", "maxval"},
      {"no_maxval.pgm", "P2\n3 2\n", "maxval"},
      {"above_maxval.pgm", "P2\n2 1\n15\n3 16\n", "maxval"},
      {"bad_sample.pgm", "P2\n2 1\n255\n3 x\n", "pixel"},
      {"huge.pgm", "P5\n1000000 1000000\n255\n",
       "the image is 1000000 x 1000000 pixels (1000000000000 bytes as a grid), more than the "
       "limit of 2147483648 bytes"},
      {"no_space_after_maxval.pgm", "P5\n2 1\n255#\x01\x02", "whitespace"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string image = dir.write(c.name, c.content);
    const std::string yaml_path = dir.write(std::string(c.name) + ".yaml", yaml(c.name));
    const auto r = read_ros_map(yaml_path);
    expect_failure(r, image, c.fragment);
  }
}

TEST(RosMap, MissingImageNamesImageAndYaml) {
  TempDir dir("dsp_rosmap_");
  const std::string yaml_path = dir.write("lost.yaml", yaml("nowhere.pgm"));
  const auto r = read_ros_map(yaml_path);
  expect_failure(r, dir.path("nowhere.pgm"));
  EXPECT_NE(r.error().find(yaml_path), std::string::npos) << r.error();
}

TEST(RosMap, GridLimitRefusesAnImageLargerThanIt) {
  const std::string yaml_path = data("rosmap/depot.yaml");  // depot.pgm is 604 x 307 = 185428
  const auto exact = read_ros_map(yaml_path, ReadOptions{185428});
  ASSERT_TRUE(exact.ok()) << exact.error();
  const auto r = read_ros_map(yaml_path, ReadOptions{185427});
  expect_failure(r, data("rosmap/depot.pgm"),
                 "the image is 604 x 307 pixels (185428 bytes as a grid), more than the limit of "
                 "185427 bytes");
}

TEST(RosMap, ControlCharactersInTheImageNameAreRefused) {
  TempDir dir("dsp_rosmap_");
  const std::string yaml_path = dir.write("cr.yaml", yaml("a\rb.pgm"));
  expect_failure(read_ros_map(yaml_path), yaml_path, "line 1: image name 'a\\x0db.pgm'");
}

TEST(RosMap, OriginYawIsQuotedInTheMessage) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const std::string yaml_path = dir.write("yaw.yaml", yaml("small.pgm", "", "[1.0, -2.0, 0.5]"));
  expect_failure(read_ros_map(yaml_path), yaml_path, "origin yaw '0.5' is not 0");
}

TEST(RosMap, MapWhoseFarEdgeOverflowsIsRefused) {
  TempDir dir("dsp_rosmap_");
  dir.write("small.pgm", p5_image());
  const std::string yaml_path =
      dir.write("far.yaml",
                "image: small.pgm\nresolution: 1e308\norigin: [1e308, 0, 0]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  expect_failure(read_ros_map(yaml_path), dir.path("small.pgm"),
                 "far edge (origin + 3 x 2 cells x the yaml's resolution) is beyond the range");
}

TEST(RosMap, ImageNameLongerThanAPathIsRefused) {
  TempDir dir("dsp_rosmap_");
  const std::string yaml_path = dir.write("long.yaml", yaml(std::string(5000, 'a') + ".pgm"));
  const auto r = read_ros_map(yaml_path);
  expect_failure(r, yaml_path, "line 1: image name 'aaaa");
  EXPECT_NE(r.error().find("is 5004 bytes long, more than a path can have (4096)"),
            std::string::npos)
      << r.error();
  EXPECT_LT(r.error().size(), yaml_path.size() + 200);
  // A long name that a path can hold is kept: the error is about the missing file.
  const std::string name = std::string(200, 'b') + ".pgm";
  const std::string ok_yaml = dir.write("ok.yaml", yaml(name));
  expect_failure(read_ros_map(ok_yaml), dir.path(name), "no such file");
}

}  // namespace
