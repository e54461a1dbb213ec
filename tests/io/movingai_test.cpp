// Moving AI `.map` and Warframe `.3dmap` readers, against the shipped benchmark maps and against
// small broken files written to a temporary directory.
//
// Expected numbers were computed from the files themselves, independently of the reader:
//   occupied counts: `tail -n +5 X.map | grep -o '@' | wc -l` (and the same for 'T' and 'O');
//   single cells:    `sed -n <y+5>p X.map | cut -c<x+1>` (row y is file line y + 5);
//   3D counts:       `tail -n +2 X.3dmap | wc -l`, with `sort | uniq -d` empty (no duplicates).
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "dsp/io/map_reader.hpp"
#include "io/io_test_util.hpp"

namespace {

using namespace std::string_literals;
using dsp::Cell;
using dsp::CellState;
using dsp::OccupancyGrid;
using dsp::io::read_movingai_3dmap;
using dsp::io::read_movingai_map;
using dsp::io::ReadOptions;
using dsp::test::data;
using dsp::test::expect_failure;
using dsp::test::TempDir;

void expect_unit_2d_geometry(const OccupancyGrid& g, int width, int height) {
  EXPECT_EQ(g.geometry().size_x, width);
  EXPECT_EQ(g.geometry().size_y, height);
  EXPECT_EQ(g.geometry().size_z, 1);
  EXPECT_EQ(g.geometry().resolution_m, 1.0);
  EXPECT_EQ(g.geometry().origin_m, (dsp::Point{0.0, 0.0, 0.0}));
  EXPECT_EQ(g.size(), static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
}

// ---- shipped 2D maps
// -----------------------------------------------------------------------------

TEST(MovingAiMap, ArenaSizeCountsAndCells) {
  const auto r = read_movingai_map(data("movingai/2d/arena.map"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  expect_unit_2d_geometry(g, 49, 49);
  // 347 'T', no '@' or 'O'.
  EXPECT_EQ(g.count(CellState::occupied), 347u);
  EXPECT_EQ(g.count(CellState::free), 49u * 49u - 347u);
  EXPECT_EQ(g.count(CellState::unknown), 0u);
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::occupied);    // 'T', top-left corner
  EXPECT_EQ(g.at(Cell{48, 48, 0}), CellState::occupied);  // 'T', bottom-right corner
  // x is the column, y the row from the top: (19, 1) is '.', its transpose (1, 19) is 'T'.
  EXPECT_EQ(g.at(Cell{19, 1, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{1, 19, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{1, 11, 0}), CellState::free);  // start of the first arena.map.scen query
}

TEST(MovingAiMap, Den201dCountsBothObstacleCharacters) {
  const auto r = read_movingai_map(data("movingai/2d/den201d.map"));
  ASSERT_TRUE(r.ok()) << r.error();
  expect_unit_2d_geometry(r.value(), 37, 37);
  EXPECT_EQ(r.value().count(CellState::occupied), 413u + 418u);  // '@' + 'T'
  EXPECT_EQ(r.value().at(Cell{11, 2, 0}), CellState::free);      // '.'
  EXPECT_EQ(r.value().at(Cell{2, 11, 0}), CellState::occupied);  // 'T'
  EXPECT_EQ(r.value().at(Cell{13, 0, 0}), CellState::occupied);  // 'T' (row 0 "@@@@@@@@@@@@@TTT")
}

TEST(MovingAiMap, BerlinHasCrlfLineEndsAndNoFinalNewline) {
  // Berlin_0_256.map is the one shipped file with CRLF line ends; its last row has no terminator.
  const auto r = read_movingai_map(data("movingai/2d/Berlin_0_256.map"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  expect_unit_2d_geometry(g, 256, 256);
  EXPECT_EQ(g.count(CellState::occupied), 17389u);
  EXPECT_EQ(g.at(Cell{52, 0, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{0, 52, 0}), CellState::occupied);
  // Last row (the unterminated line): "..@@" at columns 23-26.
  EXPECT_EQ(g.at(Cell{24, 255, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{25, 255, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{255, 255, 0}), CellState::free);
}

TEST(MovingAiMap, LargerMapsHaveTheIndependentlyCountedObstacles) {
  struct Case {
    const char* name;
    int size;
    std::size_t occupied;
  };
  const Case cases[] = {
      {"movingai/2d/lak303d.map", 194, 14165u + 8687u},       // '@' + 'T'
      {"movingai/2d/maze512-1-0.map", 512, 131073u},          // '@'
      {"movingai/2d/random512-10-0.map", 512, 26214u + 30u},  // '@' + 'T'
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto r = read_movingai_map(data(c.name));
    ASSERT_TRUE(r.ok()) << r.error();
    expect_unit_2d_geometry(r.value(), c.size, c.size);
    EXPECT_EQ(r.value().count(CellState::occupied), c.occupied);
    EXPECT_EQ(r.value().count(CellState::unknown), 0u);
  }
}

// ---- small 2D files
// ------------------------------------------------------------------------------

TEST(MovingAiMap, EveryCharacterOfTheFormat) {
  TempDir dir("dsp_movingai_");
  const std::string path = dir.write("chars.map",
                                     "type octile\nheight 2\nwidth 4\nmap\n"
                                     ".GSW\n"
                                     "@OT?\n");
  const auto r = read_movingai_map(path);
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  expect_unit_2d_geometry(g, 4, 2);
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(g.at(Cell{x, 0, 0}), CellState::free) << x;
  }
  EXPECT_EQ(g.at(Cell{0, 1, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{1, 1, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{2, 1, 0}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{3, 1, 0}), CellState::unknown);  // '?': dsp's extension
}

TEST(MovingAiMap, CrlfAndLfReadAlike) {
  TempDir dir("dsp_movingai_");
  const std::string lf = dir.write("lf.map", "type octile\nheight 2\nwidth 3\nmap\n.@.\n@..\n");
  const std::string crlf =
      dir.write("crlf.map", "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.@.\r\n@..\r\n");
  const auto a = read_movingai_map(lf);
  const auto b = read_movingai_map(crlf);
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  EXPECT_EQ(a.value(), b.value());
  EXPECT_EQ(b.value().at(Cell{1, 0, 0}), CellState::occupied);
  EXPECT_EQ(b.value().at(Cell{0, 1, 0}), CellState::occupied);
  EXPECT_EQ(b.value().count(CellState::occupied), 2u);
}

TEST(MovingAiMap, HeaderKeysInAnyOrderAndTrailingBlankLines) {
  TempDir dir("dsp_movingai_");
  const auto r =
      read_movingai_map(dir.write("order.map", "width 2\ntype octile\nheight 1\nmap\n@.\n\n\n"));
  ASSERT_TRUE(r.ok()) << r.error();
  expect_unit_2d_geometry(r.value(), 2, 1);
}

TEST(MovingAiMap, BrokenFilesAreErrorsNamingFileAndLine) {
  TempDir dir("dsp_movingai_");
  const std::string header = "type octile\nheight 2\nwidth 3\nmap\n";
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;  // expected in the message
  };
  const Case cases[] = {
      {"empty.map", "", "map"},
      {"bad_char.map", header + ".x.\n...\n", "line 5"},
      {"space_char.map", header + "...\n. .\n", "line 6"},
      {"short_row.map", header + "...\n..\n", "line 6"},
      {"long_row.map", header + "....\n...\n", "line 5"},
      {"missing_rows.map", header + "...\n", "truncated"},
      {"extra_rows.map", header + "...\n...\n...\n", "line 7"},
      {"no_height.map", "type octile\nwidth 3\nmap\n...\n", "height"},
      {"no_width.map", "type octile\nheight 1\nmap\n...\n", "width"},
      {"no_type.map", "height 1\nwidth 3\nmap\n...\n", "type"},
      {"no_map_line.map", "type octile\nheight 1\nwidth 3\n", "map"},
      {"bad_type.map", "type hex\nheight 1\nwidth 3\nmap\n...\n", "line 1"},
      {"nonnumeric.map", "type octile\nheight two\nwidth 3\nmap\n...\n", "line 2"},
      {"zero.map", "type octile\nheight 0\nwidth 3\nmap\n", "line 2"},
      {"negative.map", "type octile\nheight 1\nwidth -3\nmap\n", "line 3"},
      {"trailing_junk.map", "type octile\nheight 1x\nwidth 3\nmap\n...\n", "line 2"},
      {"overflow.map", "type octile\nheight 99999999999999999999\nwidth 3\nmap\n", "line 2"},
      {"huge.map", "type octile\nheight 1000000\nwidth 1000000\nmap\n...\n", "more than the limit"},
      {"duplicate.map", "type octile\nheight 1\nheight 1\nwidth 3\nmap\n...\n", "line 3"},
      {"lone_cr.map", "type octile\rheight 1\rwidth 3\rmap\r...\r", "map"},
      {"nul.map", "type octile\nheight 1\nwidth 3\nmap\n.\0.\n"s, "line 5"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_movingai_map(path), path, c.fragment);
  }
}

TEST(MovingAiMap, MissingFileAndDirectoryAreErrors) {
  TempDir dir("dsp_movingai_");
  const std::string missing = dir.path("does_not_exist.map");
  expect_failure(read_movingai_map(missing), missing);
  const std::string a_directory = dir.path("");
  expect_failure(read_movingai_map(a_directory), a_directory);
}

// ---- 3D maps
// -------------------------------------------------------------------------------------

TEST(MovingAi3dMap, SimpleSizeAndVoxels) {
  const auto r = read_movingai_3dmap(data("movingai/3d/Simple.3dmap"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.geometry().size_x, 105);  // header "voxel 105 132 105"
  EXPECT_EQ(g.geometry().size_y, 132);
  EXPECT_EQ(g.geometry().size_z, 105);
  EXPECT_EQ(g.geometry().resolution_m, 1.0);
  EXPECT_EQ(g.geometry().origin_m, (dsp::Point{0.0, 0.0, 0.0}));
  EXPECT_EQ(g.count(CellState::occupied), 512u);  // 512 voxel lines, none repeated
  EXPECT_EQ(g.count(CellState::unknown), 0u);
  EXPECT_EQ(g.at(Cell{50, 50, 50}), CellState::occupied);  // line 2
  EXPECT_EQ(g.at(Cell{50, 50, 51}), CellState::occupied);  // line 3
  EXPECT_EQ(g.at(Cell{54, 81, 54}), CellState::occupied);  // last line
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::free);
  EXPECT_EQ(g.at(Cell{56, 76, 52}), CellState::free);  // start of the first Simple query
}

TEST(MovingAi3dMap, ComplexSizeAndVoxels) {
  const auto r = read_movingai_3dmap(data("movingai/3d/Complex.3dmap"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.geometry().size_x, 246);  // header "voxel 246 154 205"
  EXPECT_EQ(g.geometry().size_y, 154);
  EXPECT_EQ(g.geometry().size_z, 205);
  EXPECT_EQ(g.count(CellState::occupied), 46298u);           // 46298 voxel lines, none repeated
  EXPECT_EQ(g.at(Cell{72, 55, 58}), CellState::occupied);    // line 2
  EXPECT_EQ(g.at(Cell{169, 93, 136}), CellState::occupied);  // last line
  EXPECT_EQ(g.at(Cell{0, 0, 0}), CellState::free);
  // x, y, z are not permuted: (58, 55, 72) is not a voxel of the file.
  EXPECT_EQ(g.at(Cell{58, 55, 72}), CellState::free);
}

TEST(MovingAi3dMap, SmallFileWithCrlfAndRepeatedVoxel) {
  TempDir dir("dsp_movingai_");
  const auto r = read_movingai_3dmap(
      dir.write("small.3dmap", "voxel 3 4 5\r\n0 0 0\r\n2 3 4\r\n2 3 4\r\n1\t2  3\r\n"));
  ASSERT_TRUE(r.ok()) << r.error();
  const OccupancyGrid& g = r.value();
  EXPECT_EQ(g.size(), 60u);
  EXPECT_EQ(g.count(CellState::occupied), 3u);
  EXPECT_EQ(g.at(Cell{2, 3, 4}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{1, 2, 3}), CellState::occupied);
  EXPECT_EQ(g.at(Cell{2, 2, 1}), CellState::free);
}

TEST(MovingAi3dMap, BrokenFilesAreErrorsNamingFileAndLine) {
  TempDir dir("dsp_movingai_");
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"empty.3dmap", "", "voxel"},
      {"bad_header.3dmap", "voxels 3 3 3\n0 0 0\n", "line 1"},
      {"short_header.3dmap", "voxel 3 3\n", "line 1"},
      {"zero_size.3dmap", "voxel 3 0 3\n", "line 1"},
      {"text_size.3dmap", "voxel 3 three 3\n", "line 1"},
      {"huge.3dmap", "voxel 100000 100000 100000\n", "more than the limit"},
      {"out_of_range.3dmap", "voxel 3 3 3\n0 0 0\n1 3 1\n", "line 3"},
      {"negative.3dmap", "voxel 3 3 3\n0 -1 0\n", "line 2"},
      {"two_fields.3dmap", "voxel 3 3 3\n0 0 0\n1 1\n", "line 3"},
      {"four_fields.3dmap", "voxel 3 3 3\n1 1 1 1\n", "line 2"},
      {"not_integer.3dmap", "voxel 3 3 3\n\n1.5 1 1\n", "line 3"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_movingai_3dmap(path), path, c.fragment);
  }
  const std::string missing = dir.path("missing.3dmap");
  expect_failure(read_movingai_3dmap(missing), missing);
}

// ---- the grid size limit (ReadOptions::max_grid_bytes)
// -----------------------------------------------------------

TEST(MovingAiMap, HugeHeaderIsRefusedQuicklyWithCellsBytesAndLimit) {
  TempDir dir("dsp_movingai_");
  const std::string path =
      dir.write("big.map", "type octile\nheight 1000000000\nwidth 1000000000\nmap\n...\n");
  const auto start = std::chrono::steady_clock::now();
  const auto r = read_movingai_map(path);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  expect_failure(r, path);
  EXPECT_EQ(r.error(), path +
                           ": the header declares 1000000000 x 1000000000 cells (1e+18 bytes as a "
                           "grid), more than the limit of 2147483648 bytes");
  EXPECT_LT(elapsed, std::chrono::seconds(1));
}

TEST(MovingAiMap, SmallMapsPassTheDefaultLimitAndACustomLimitRefusesThem) {
  const std::string path = data("movingai/2d/arena.map");  // 49 x 49 = 2401 cells
  ASSERT_TRUE(read_movingai_map(path).ok());
  const auto exact = read_movingai_map(path, ReadOptions{2401});
  ASSERT_TRUE(exact.ok()) << exact.error();
  EXPECT_EQ(exact.value().size(), 2401u);
  const auto r = read_movingai_map(path, ReadOptions{2400});
  expect_failure(r, path,
                 "the header declares 49 x 49 cells (2401 bytes as a grid), more than the limit "
                 "of 2400 bytes");
}

TEST(MovingAiMap, SizesTheGridCannotIndexAreRefusedEvenUnderALargerLimit) {
  // A row of 2^23 - 1 cells is below the 2 GiB default, but with its border the planner's box
  // is 2^23 + 1 cells long, more than its vertex numbering allows along an axis.
  TempDir dir("dsp_movingai_");
  const std::string path = dir.write("wide.map", "type octile\nheight 2\nwidth 8388607\nmap\n");
  expect_failure(read_movingai_map(path), path, "more than a grid can index");
  // One cell shorter, the row fits: the refusal is then the missing rows.
  const std::string fits = dir.write("fits.map", "type octile\nheight 2\nwidth 8388606\nmap\n");
  const auto r = read_movingai_map(fits);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().find("more than a grid can index"), std::string::npos) << r.error();
  // 2^20 x 2^20 cells (2^40 with a border) is refused under any byte limit.
  const std::string square =
      dir.write("square.map", "type octile\nheight 1048576\nwidth 1048576\nmap\n");
  expect_failure(read_movingai_map(square, ReadOptions{std::uint64_t{1} << 42}), square,
                 "more than a grid can index");
}

TEST(MovingAi3dMap, HugeHeaderIsRefusedAndACustomLimitRefusesARealMap) {
  TempDir dir("dsp_movingai_");
  const std::string huge = dir.write("huge.3dmap", "voxel 100000 100000 100000\n0 0 0\n");
  expect_failure(read_movingai_3dmap(huge), huge,
                 "line 1: the header declares 100000 x 100000 x 100000 voxels "
                 "(1000000000000000 bytes as a grid), more than the limit of 2147483648 bytes");
  // Every factor at INT32_MAX: the product overflows 64 bits and must still be refused.
  const std::string max = dir.write("max.3dmap", "voxel 2147483647 2147483647 2147483647\n");
  expect_failure(read_movingai_3dmap(max), max, "more than the limit of 2147483648 bytes");

  const std::string simple = data("movingai/3d/Simple.3dmap");  // 105 x 132 x 105 = 1455300
  ASSERT_TRUE(read_movingai_3dmap(simple, ReadOptions{1455300}).ok());
  expect_failure(read_movingai_3dmap(simple, ReadOptions{1455299}), simple,
                 "105 x 132 x 105 voxels (1455300 bytes as a grid), more than the limit of "
                 "1455299 bytes");
}

}  // namespace
