// Query-list, `.scen` and `.3dscen` readers, against the shipped scenario files and small files
// written to a temporary directory.
//
// Counts: `tail -n +2 X.scen | grep -c .` (2D) and `tail -n +3 X.3dscen | grep -c .` (3D);
// first and last queries copied from `sed -n 2p` / `tail -n 1` (2D) and `sed -n 3p` (3D).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"
#include "io/io_test_util.hpp"

namespace {

using dsp::Cell;
using dsp::CellState;
using dsp::io::Query;
using dsp::io::read_movingai_3dscen;
using dsp::io::read_movingai_scen;
using dsp::io::read_queries;
using dsp::io::read_scenario;
using dsp::test::data;
using dsp::test::expect_failure;
using dsp::test::TempDir;
using Queries = std::vector<Query>;

void expect_query(const Query& q, Cell start, Cell goal, double optimal) {
  EXPECT_EQ(q.start, start);
  EXPECT_EQ(q.goal, goal);
  ASSERT_TRUE(q.optimal_length.has_value());
  EXPECT_DOUBLE_EQ(*q.optimal_length, optimal);
}

// ---- shipped scenarios
// ---------------------------------------------------------------------------

TEST(MovingAiScen, ArenaFirstAndLast) {
  const auto r = read_movingai_scen(data("movingai/2d/arena.map.scen"));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r.value().size(), 160u);
  // "0	maps/dao/arena.map	49	49	1	11	1	12	1"
  expect_query(r.value().front(), Cell{1, 11, 0}, Cell{1, 12, 0}, 1.0);
  // "15	maps/dao/arena.map	49	49	1	7	47	46	62.1543"
  expect_query(r.value().back(), Cell{1, 7, 0}, Cell{47, 46, 0}, 62.1543);
  EXPECT_FALSE(r.value().front().three_d);
}

TEST(MovingAiScen, BerlinFirstAndLast) {
  const auto r = read_movingai_scen(data("movingai/2d/Berlin_0_256.map.scen"));
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r.value().size(), 930u);
  expect_query(r.value().front(), Cell{248, 165, 0}, Cell{249, 164, 0}, 2.0);
  expect_query(r.value().back(), Cell{9, 25, 0}, Cell{245, 251, 0}, 369.44574280);
}

TEST(MovingAiScen, EveryShippedScenarioStartsAndEndsOnFreeCells) {
  // An oracle independent of hard-coded numbers: the benchmark's queries are all solvable, so
  // their endpoints lie inside the map and on traversable cells.
  const char* const maps[] = {"arena",        "den201d",     "lak303d",
                              "Berlin_0_256", "maze512-1-0", "random512-10-0"};
  const std::size_t counts[] = {160, 110, 1060, 930, 11960, 1670};
  for (std::size_t i = 0; i < std::size(maps); ++i) {
    SCOPED_TRACE(maps[i]);
    const std::string base = data(std::string("movingai/2d/") + maps[i] + ".map");
    const auto grid = dsp::io::read_movingai_map(base);
    const auto queries = read_scenario(base + ".scen");
    ASSERT_TRUE(grid.ok()) << grid.error();
    ASSERT_TRUE(queries.ok()) << queries.error();
    EXPECT_EQ(queries.value().size(), counts[i]);
    for (const Query& q : queries.value()) {
      ASSERT_TRUE(grid.value().geometry().contains(q.start));
      ASSERT_TRUE(grid.value().geometry().contains(q.goal));
      EXPECT_EQ(grid.value().at(q.start), CellState::free);
      EXPECT_EQ(grid.value().at(q.goal), CellState::free);
    }
  }
}

TEST(MovingAi3dScen, SimpleAndComplex) {
  const auto simple = read_movingai_3dscen(data("movingai/3d/Simple.3dmap.3dscen"));
  ASSERT_TRUE(simple.ok()) << simple.error();
  ASSERT_EQ(simple.value().size(), 10000u);
  // "56 76 52 48 85 45 15.31710829 1.054" and, last, "47 65 59 57 55 52 17.04915910 1.042"
  expect_query(simple.value().front(), Cell{56, 76, 52}, Cell{48, 85, 45}, 15.31710829);
  expect_query(simple.value().back(), Cell{47, 65, 59}, Cell{57, 55, 52}, 17.04915910);
  EXPECT_TRUE(simple.value().front().three_d);

  const auto complex = read_scenario(data("movingai/3d/Complex.3dmap.3dscen"));
  ASSERT_TRUE(complex.ok()) << complex.error();
  ASSERT_EQ(complex.value().size(), 10000u);
  expect_query(complex.value().front(), Cell{94, 89, 126}, Cell{160, 59, 94}, 94.58554144);
  expect_query(complex.value().back(), Cell{160, 84, 144}, Cell{154, 84, 93}, 55.58505748);

  // Same oracle as in 2D: endpoints are free voxels of the map.
  const auto grid = dsp::io::read_movingai_3dmap(data("movingai/3d/Simple.3dmap"));
  ASSERT_TRUE(grid.ok()) << grid.error();
  for (const Query& q : simple.value()) {
    ASSERT_TRUE(grid.value().geometry().contains(q.start));
    ASSERT_TRUE(grid.value().geometry().contains(q.goal));
    EXPECT_EQ(grid.value().at(q.start), CellState::free);
    EXPECT_EQ(grid.value().at(q.goal), CellState::free);
  }
}

// ---- small files
// ---------------------------------------------------------------------------------

TEST(MovingAiScen, CrlfSpacesAndVersionOneDotZero) {
  TempDir dir("dsp_scenario_");
  const std::string path = dir.write("small.scen",
                                     "version 1.0\r\n"
                                     "0 my map.map 10 8 1 2 9 7 10.5\r\n"
                                     "3\tx.map\t10\t8\t0\t0\t0\t0\t0\r\n"
                                     "\r\n");
  const auto r = read_movingai_scen(path);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r.value().size(), 2u);
  expect_query(r.value()[0], Cell{1, 2, 0}, Cell{9, 7, 0}, 10.5);
  expect_query(r.value()[1], Cell{0, 0, 0}, Cell{0, 0, 0}, 0.0);
}

TEST(MovingAiScen, BrokenFilesAreErrors) {
  TempDir dir("dsp_scenario_");
  const std::string ok_line = "0\tm.map\t10\t8\t1\t2\t9\t7\t10.5\n";
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"empty.scen", "", "no queries"},
      {"no_version.scen", ok_line, "line 1"},
      {"version2.scen", "version 2\n" + ok_line, "line 1"},
      {"only_version.scen", "version 1\n", "no queries"},
      {"short_line.scen", "version 1\n" + ok_line + "0\tm.map\t10\t8\t1\t2\t9\t7\n", "line 3"},
      {"text_coord.scen", "version 1\n0\tm.map\t10\t8\t1\ttwo\t9\t7\t10.5\n", "line 2"},
      {"x_outside.scen", "version 1\n0\tm.map\t10\t8\t10\t2\t9\t7\t10.5\n", "line 2"},
      {"y_outside.scen", "version 1\n0\tm.map\t10\t8\t1\t2\t9\t8\t10.5\n", "line 2"},
      {"negative.scen", "version 1\n0\tm.map\t10\t8\t-1\t2\t9\t7\t10.5\n", "line 2"},
      {"bad_length.scen", "version 1\n0\tm.map\t10\t8\t1\t2\t9\t7\tfar\n", "line 2"},
      {"nan_length.scen", "version 1\n0\tm.map\t10\t8\t1\t2\t9\t7\tnan\n", "line 2"},
      {"zero_width.scen", "version 1\n0\tm.map\t0\t8\t1\t2\t9\t7\t1\n", "line 2"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_movingai_scen(path), path, c.fragment);
  }
  const std::string missing = dir.path("missing.scen");
  expect_failure(read_movingai_scen(missing), missing);
}

TEST(MovingAi3dScen, BrokenFilesAreErrors) {
  TempDir dir("dsp_scenario_");
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"empty.3dscen", "", "no queries"},
      {"no_name.3dscen", "version 1\n", "map name"},
      {"only_header.3dscen", "version 1\nm.3dmap\n", "no queries"},
      {"seven.3dscen", "version 1\nm.3dmap\n1 2 3 4 5 6 7\n", "line 3"},
      {"nine.3dscen", "version 1\nm.3dmap\n1 2 3 4 5 6 7 1 9\n", "line 3"},
      {"text.3dscen", "version 1\nm.3dmap\n1 2 3 4 5 6 7 1\n1 2 z 4 5 6 7 1\n", "line 4"},
      {"bad_ratio.3dscen", "version 1\nm.3dmap\n1 2 3 4 5 6 7 r\n", "line 3"},
      {"negative.3dscen", "version 1\nm.3dmap\n1 2 3 -4 5 6 7 1\n", "line 3"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_movingai_3dscen(path), path, c.fragment);
  }
}

TEST(Queries, TwoAndThreeDimensionalLists) {
  TempDir dir("dsp_scenario_");
  const auto q2 =
      read_queries(dir.write("q2.txt", "# start goal\n\n1 2 3 4\r\n  5\t6 7 8  \n# end\n"));
  ASSERT_TRUE(q2.ok()) << q2.error();
  ASSERT_EQ(q2.value().size(), 2u);
  EXPECT_EQ(q2.value()[0].start, (Cell{1, 2, 0}));
  EXPECT_EQ(q2.value()[0].goal, (Cell{3, 4, 0}));
  EXPECT_EQ(q2.value()[1].start, (Cell{5, 6, 0}));
  EXPECT_EQ(q2.value()[1].goal, (Cell{7, 8, 0}));
  EXPECT_FALSE(q2.value()[0].optimal_length.has_value());
  EXPECT_FALSE(q2.value()[0].three_d);

  const auto q3 = read_queries(dir.write("q3.txt", "1 2 3 4 5 6\n"));
  ASSERT_TRUE(q3.ok()) << q3.error();
  ASSERT_EQ(q3.value().size(), 1u);
  EXPECT_EQ(q3.value()[0].start, (Cell{1, 2, 3}));
  EXPECT_EQ(q3.value()[0].goal, (Cell{4, 5, 6}));
  EXPECT_TRUE(q3.value()[0].three_d);
}

TEST(Queries, BrokenFilesAreErrors) {
  TempDir dir("dsp_scenario_");
  struct Case {
    const char* name;
    std::string content;
    const char* fragment;
  };
  const Case cases[] = {
      {"empty.txt", "", "no queries"},
      {"comments_only.txt", "# nothing\n\n", "no queries"},
      {"mixed.txt", "1 2 3 4\n1 2 3 4 5 6\n", "line 2"},
      {"five.txt", "# c\n1 2 3 4 5\n", "line 2"},
      {"text.txt", "1 2 3 four\n", "line 1"},
      {"float.txt", "1 2 3 4.0\n", "line 1"},
      {"overflow.txt", "1 2 3 9999999999\n", "line 1"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.write(c.name, c.content);
    expect_failure(read_queries(path), path, c.fragment);
  }
  const std::string missing = dir.path("missing.txt");
  expect_failure(read_queries(missing), missing);
}

TEST(ReadScenario, DispatchesByExtension) {
  TempDir dir("dsp_scenario_");
  const auto upper = read_scenario(dir.write("A.SCEN", "version 1\n0 m 4 4 0 0 3 3 4.24\n"));
  ASSERT_TRUE(upper.ok()) << upper.error();
  EXPECT_EQ(upper.value().size(), 1u);
  const std::string wrong = dir.write("queries.txt", "1 2 3 4\n");
  expect_failure(read_scenario(wrong), wrong, ".scen");
  const std::string none = dir.write("noext", "version 1\n");
  expect_failure(read_scenario(none), none, ".3dscen");
}

}  // namespace
