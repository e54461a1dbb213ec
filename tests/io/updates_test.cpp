// The update file reader: batches, 2D and 3D lines, and one-line errors with line numbers.
#include "dsp/io/updates.hpp"

#include <gtest/gtest.h>

#include <string>

#include "io/io_test_util.hpp"

namespace dsp::io {
namespace {

GridGeometry geometry(std::int32_t sx, std::int32_t sy, std::int32_t sz) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  return g;
}

TEST(Updates, BatchesSeparatedByDashes) {
  const auto r = parse_updates(
      "# comment\n1 2 occupied\n3 4 free\n---\n\n0 0 unknown\r\n---\n---\n5 5 free\n---\n", "u",
      geometry(10, 10, 1));
  ASSERT_TRUE(r.ok()) << r.error();
  const auto& b = r.value();
  ASSERT_EQ(b.size(), 4u);  // the final separator does not open a fifth batch
  ASSERT_EQ(b[0].size(), 2u);
  EXPECT_EQ(b[0][0].cell, (Cell{1, 2, 0}));
  EXPECT_EQ(b[0][0].state, CellState::occupied);
  EXPECT_EQ(b[0][1].cell, (Cell{3, 4, 0}));
  EXPECT_EQ(b[0][1].state, CellState::free);
  ASSERT_EQ(b[1].size(), 1u);
  EXPECT_EQ(b[1][0].state, CellState::unknown);
  EXPECT_TRUE(b[2].empty());
  ASSERT_EQ(b[3].size(), 1u);
  EXPECT_EQ(b[3][0].cell, (Cell{5, 5, 0}));
}

TEST(Updates, EmptyFileHasNoBatchesAndALastBatchNeedsNoSeparator) {
  const auto empty = parse_updates("", "u", geometry(4, 4, 1));
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty.value().empty());
  const auto one = parse_updates("1 1 free", "u", geometry(4, 4, 1));
  ASSERT_TRUE(one.ok()) << one.error();
  ASSERT_EQ(one.value().size(), 1u);
  EXPECT_EQ(one.value()[0].size(), 1u);
}

TEST(Updates, ThreeDimensionalLines) {
  const auto r = parse_updates("1 2 3 occupied\n---\n0 0 0 free\n", "u", geometry(4, 4, 4));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r.value().size(), 2u);
  EXPECT_EQ(r.value()[0][0].cell, (Cell{1, 2, 3}));
}

/// The error names the file and the line, and holds `what`.
void expect_error(const std::string& text, const GridGeometry& g, const std::string& line,
                  const std::string& what) {
  const auto r = parse_updates(text, "upd.txt", g);
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_NE(r.error().find("upd.txt: line " + line + ":"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find(what), std::string::npos) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos) << "one line: " << r.error();
}

TEST(Updates, BadLinesAreOneLineErrors) {
  const GridGeometry g2 = geometry(10, 8, 1);
  expect_error("1 2 occupied\n10 2 free\n", g2, "2", "x = 10 is outside the map (0 <= x < 10)");
  expect_error("1 -1 free\n", g2, "1", "y = -1 is outside the map");
  expect_error("1 2 3 free\n", g2, "1", "expected 'x y state' on this 2D map");
  expect_error("1 2 4 free\n", geometry(4, 4, 4), "1", "z = 4 is outside the map");
  expect_error("1 2 free\n", geometry(4, 4, 4), "1", "expected 'x y z state' on this 3D map");
  expect_error("1 2 blocked\n", g2, "1", "state 'blocked' is not one of");
  expect_error("1.5 2 free\n", g2, "1", "x '1.5' is not an integer cell index");
  expect_error("99999999999999999999 2 free\n", g2, "1", "is not an integer cell index");
  expect_error("--\n", g2, "1", "got 1 fields");
}

TEST(Updates, MissingFileNamesThePath) {
  const auto r = read_updates("/nonexistent/dir/upd.txt", geometry(4, 4, 1));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("/nonexistent/dir/upd.txt"), std::string::npos) << r.error();
}

TEST(Updates, ReadsAFile) {
  test::TempDir dir("dsp_updates_");
  const std::string path = dir.write("u.txt", "0 0 occupied\n---\n0 0 free\n");
  const auto r = read_updates(path, geometry(2, 2, 1));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value().size(), 2u);
}

}  // namespace
}  // namespace dsp::io
