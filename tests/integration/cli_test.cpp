// The `dsp` program end to end: runs the built binary and reads what it prints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/planner.hpp"
#include "integration/cli_test_util.hpp"

namespace {

using dsp::test::count_lines;
using dsp::test::Output;
using dsp::test::run;
using dsp::test::Scratch;

const std::string kData = DSP_TEST_DATA_DIR;

TEST(Cli, SingleQueryJson) {
  const Output r =
      run("plan --map " + kData + "/movingai/2d/arena.map --start 1,11 --goal 4,12 --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = r.out_lines();
  ASSERT_EQ(lines.size(), 1u);
  const nlohmann::json j = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(j.at("status"), "ok");
  const auto& cells = j.at("cells");
  ASSERT_GE(cells.size(), 4u);
  EXPECT_EQ(cells.front(), nlohmann::json::parse("[1,11]"));
  EXPECT_EQ(cells.back(), nlohmann::json::parse("[4,12]"));
  EXPECT_EQ(j.at("points").size(), cells.size());
  EXPECT_DOUBLE_EQ(j.at("points")[0][0].get<double>(), 1.5);
  EXPECT_GE(j.at("cost").get<double>(), j.at("length").get<double>());
  EXPECT_GT(j.at("expansions").get<int>(), 0);
}

TEST(Cli, RobotRadiusPlansInfoAndTheClearanceStatus) {
  const std::string geb = kData + "/octomap/geb079.bt";  // 0.08 m cells
  // A start 0.16 m from a wall: its own status, the distance in the text, exit status 0.
  const Output near =
      run("plan --map " + geb + " --start 355,34,11 --goal 60,100,8 --robot-radius 0.16");
  ASSERT_EQ(near.exit_code, 0) << near.err;
  EXPECT_NE(near.out.find("start_in_clearance (the start (355,34,11) lies 0.16 m from the nearest "
                          "obstacle, within the robot radius 0.16 m)"),
            std::string::npos)
      << near.out;
  const Output json = run("plan --map " + geb +
                          " --start 355,34,11 --goal 60,100,8 --robot-radius 0.16 --output json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_EQ(nlohmann::json::parse(json.out_lines().at(0)).at("status"), "start_in_clearance");
  // The same query with a radius below one cell plans as without one.
  const Output point =
      run("plan --map " + geb + " --start 355,34,11 --goal 60,100,8 --output json");
  const Output tiny = run("plan --map " + geb +
                          " --start 355,34,11 --goal 60,100,8 --robot-radius 0.07 --output json");
  ASSERT_EQ(point.exit_code, 0);
  const nlohmann::json a = nlohmann::json::parse(point.out_lines().at(0));
  const nlohmann::json b = nlohmann::json::parse(tiny.out_lines().at(0));
  EXPECT_EQ(a.at("status"), "ok");
  EXPECT_EQ(a.at("cost"), b.at("cost"));
  EXPECT_EQ(a.at("cells"), b.at("cells"));
  // dsp info counts the blocked zone.
  const Output info = run("info --map " + geb + " --robot-radius 0.16");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("robot radius 0.16 m (2 cells): "), std::string::npos) << info.out;
  EXPECT_NE(info.out.find(" cells blocked besides the occupied ones"), std::string::npos);
}

TEST(Cli, ScenarioBatchMatchesPublishedOptimaInInputOrder) {
  const std::string map = kData + "/movingai/2d/arena.map";
  const Output r = run("plan --map " + map + " --scen " + map +
                       ".scen --every 10 --risk-radius 0 --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = r.out_lines();
  ASSERT_EQ(lines.size(), 16u);  // 160 scenarios, every 10th, the first included
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const nlohmann::json j = nlohmann::json::parse(lines[i]);
    EXPECT_EQ(j.at("query").get<std::size_t>(), i);
    ASSERT_EQ(j.at("status"), "ok");
    const double optimal = j.at("optimal").get<double>();
    EXPECT_NEAR(j.at("length").get<double>(), optimal, 1e-3 * std::max(1.0, optimal));
    EXPECT_NEAR(j.at("cost").get<double>(), j.at("length").get<double>(), 1e-9 * optimal);
  }
  // The first scenario of arena.map.scen is (1,11) -> (1,12).
  EXPECT_EQ(nlohmann::json::parse(lines[0]).at("start"), nlohmann::json::parse("[1,11]"));
}

TEST(Cli, QueriesFileAnd3dMap) {
  const auto path = std::filesystem::temp_directory_path() / "dsp_cli_test_queries.txt";
  {
    std::ofstream f(path);
    f << "# sx sy sz gx gy gz\n56 76 52 48 85 45\n\n57 47 47 45 67 56\n";
  }
  const Output r = run("plan --map " + kData + "/movingai/3d/Simple.3dmap --queries " +
                       path.string() + " --risk-radius 0 --output json");
  std::filesystem::remove(path);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = r.out_lines();
  ASSERT_EQ(lines.size(), 2u);
  const nlohmann::json a = nlohmann::json::parse(lines[0]);
  const nlohmann::json b = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(a.at("start"), nlohmann::json::parse("[56,76,52]"));
  EXPECT_EQ(b.at("goal"), nlohmann::json::parse("[45,67,56]"));
  EXPECT_EQ(a.at("cells")[0].size(), 3u);
  // Published optima of the first two problems of Simple.3dmap.3dscen.
  EXPECT_NEAR(a.at("length").get<double>(), 15.31710829, 1e-6);
  EXPECT_NEAR(b.at("length").get<double>(), 28.12022691, 1e-6);
}

TEST(Cli, WorldCoordinatesOnARosMap) {
  const Output r = run("plan --map " + kData +
                       "/rosmap/turtlebot3_world.yaml --start-world -1.99,-0.49 "
                       "--goal-world 2.01,0.51 --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out_lines().at(0));
  // origin (-10, -10), resolution 0.05: x = -1.99 is in cell 160, y = -0.49 in cell 190.
  EXPECT_EQ(j.at("start"), nlohmann::json::parse("[160,190]"));
  EXPECT_EQ(j.at("goal"), nlohmann::json::parse("[240,210]"));
  if (j.at("status") == "ok") {
    EXPECT_NEAR(j.at("points")[0][0].get<double>(), -10.0 + 160.5 * 0.05, 1e-9);
  }
}

/// Unbounded maps: a world point past the map's edge grows the map with unknown cells (said on
/// stderr) and plans on it as a planner does on the grown grid; an update file keeps the cells of
/// the map as read, and its changes land at their world positions.
TEST(Cli, AWorldPointPastTheEdgeGrowsTheMap) {
  const std::string map = kData + "/rosmap/depot.yaml";
  const std::string args =
      "plan --map " + map + " --start-world 1,1 --goal-world -5,-3 --output json";
  const Output r = run(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("--goal-world (-5,-3) lies outside the map: it is grown with unknown cells"),
            std::string::npos)
      << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out_lines().at(0));
  ASSERT_EQ(j.at("status"), "ok");
  // The oracle: a planner on the grown grid, made here from the library's pieces.
  auto read = dsp::io::read_map(map);
  ASSERT_TRUE(read);
  const dsp::Point points[2] = {{1.0, 1.0, 0.0}, {-5.0, -3.0, 0.0}};
  const std::optional<dsp::GridGeometry> bigger =
      dsp::grown_geometry(read.value().geometry(), points);
  ASSERT_TRUE(bigger);
  dsp::Planner planner;
  ASSERT_EQ(planner.set_map(read.value().grown(*bigger)), dsp::Status::ok);
  const dsp::Cell s = *bigger->to_cell(points[0]), g = *bigger->to_cell(points[1]);
  EXPECT_EQ(j.at("start"), nlohmann::json::array({s.x, s.y}));
  EXPECT_EQ(j.at("goal"), nlohmann::json::array({g.x, g.y}));
  const dsp::PlanResult oracle = planner.plan(s, g);
  ASSERT_TRUE(oracle.ok());
  EXPECT_NEAR(j.at("cost").get<double>(), oracle.cost, 1e-9 * oracle.cost);
  // Block a cell of the path, named in the read map's cells (the grown map's minus the shift).
  const int shift_x = static_cast<int>(std::lround(
      (read.value().geometry().origin_m.x - bigger->origin_m.x) / bigger->resolution_m));
  const int shift_y = static_cast<int>(std::lround(
      (read.value().geometry().origin_m.y - bigger->origin_m.y) / bigger->resolution_m));
  ASSERT_GT(shift_x, 0);
  ASSERT_GT(shift_y, 0);
  dsp::Cell on_path{};
  bool found = false;
  for (const auto& c : j.at("cells")) {
    const dsp::Cell cell{c[0].get<int>(), c[1].get<int>(), 0};
    if (cell.x >= shift_x + 5 && cell.y >= shift_y + 5 && cell.x < shift_x + 40 && !(cell == s)) {
      on_path = cell;  // a cell of the map as read, away from its edge
      found = true;
      break;
    }
  }
  ASSERT_TRUE(found);
  Scratch scratch;
  const std::string updates =
      scratch.write("block.txt", std::to_string(on_path.x - shift_x) + " " +
                                     std::to_string(on_path.y - shift_y) + " occupied\n");
  const Output u = run(args + " --updates " + updates);
  ASSERT_EQ(u.exit_code, 0) << u.err;
  const auto lines = u.out_lines();
  ASSERT_EQ(lines.size(), 2u);
  const nlohmann::json after = nlohmann::json::parse(lines[1]);
  ASSERT_EQ(after.at("status"), "ok");
  for (const auto& c : after.at("cells"))
    EXPECT_FALSE(c[0].get<int>() == on_path.x && c[1].get<int>() == on_path.y);
  ASSERT_EQ(planner.update_cells(std::vector<dsp::CellUpdate>{{on_path, dsp::CellState::occupied}}),
            dsp::Status::ok);
  const dsp::PlanResult oracle2 = planner.plan();
  ASSERT_TRUE(oracle2.ok());
  EXPECT_NEAR(after.at("cost").get<double>(), oracle2.cost, 1e-9 * oracle2.cost);
}

TEST(Cli, HumanSummary) {
  const std::string map = kData + "/movingai/2d/den201d.map";
  const Output r = run("plan --map " + map + " --scen " + map + ".scen --every 50 --risk-radius 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 queries: 3 with a path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 differ from the published optimum"), std::string::npos) << r.out;
}

TEST(Cli, QueryWithoutPathIsAResultNotAnError) {
  // (0,0) is inside the border wall of arena.map: in a batch, a result like any other.
  Scratch dir;
  const std::string queries = dir.write("q.txt", "0 0 4 12\n1 11 4 12\n");
  const Output r =
      run("plan --map " + kData + "/movingai/2d/arena.map --queries " + queries + " --output json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.out_lines().size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(r.out_lines().at(0)).at("status"), "start_occupied");
  EXPECT_EQ(nlohmann::json::parse(r.out_lines().at(1)).at("status"), "ok");
}

TEST(Cli, ASingleQueryFromAnObstacleIsABadArgument) {
  const std::string arena = kData + "/movingai/2d/arena.map";
  for (const auto& [args, flag] :
       {std::pair{"--start 0,0 --goal 4,12", "--start: cell (0,0) is occupied"},
        std::pair{"--start 4,12 --goal 0,0", "--goal: cell (0,0) is occupied"}}) {
    const Output r = run("plan --map " + arena + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(Cli, BadArgumentsGiveOneLineOnStderr) {
  const std::string arena = kData + "/movingai/2d/arena.map";
  const std::vector<std::string> bad = {
      "plan --map /nonexistent/map.map --start 1,1 --goal 2,2",
      "plan --map " + kData + "/rosmap/depot.pgm --start 1,1 --goal 2,2",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --risk-formula magic",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --free-cost -1",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --unknown-cost 0.5",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --risk-radius -1",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --max-time nan",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --max-time -1",
      "plan --map " + arena + " --start 1,11",
      "plan --map " + arena + " --start 1,x --goal 4,12",
      "plan --map " + arena + " --start 1.5,11 --goal 4,12",
      "plan --map " + arena + " --scen " + arena + ".scen --every 0",
      "plan --map " + arena + " --start 1,11 --goal 4,12 --output xml",
      "plan --map " + arena + " --start-world 1e9,1000 --goal 4,12",
      "plan --map " + arena + " --start 1,11 --goal 49,12",
      "plan --map " + arena + " --start 1,11,1 --goal 4,12",
      "plan --map " + kData + "/movingai/3d/Simple.3dmap --start 1,2 --goal 3,4",
      "plan --map " + arena + " --scen " + kData + "/movingai/3d/Simple.3dmap.3dscen",
      "plan --map " + kData + "/movingai/3d/Simple.3dmap --scen " + arena + ".scen",
      "plan --map " + arena + " --queries /nonexistent/queries.txt",
      "plan --start 1,1 --goal 2,2",
      "frobnicate",
  };
  for (const std::string& args : bad) {
    const Output r = run(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(count_lines(r.err), 1) << args << "\nstderr: " << r.err;
    EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << args << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << args << "\nstdout: " << r.out;
  }
}

TEST(Cli, HelpAndVersion) {
  const Output help = run("plan --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--risk-formula"), std::string::npos);
  EXPECT_NE(help.out.find("--scen"), std::string::npos);
  const Output version = run("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("dsp "), std::string::npos);
}

TEST(Cli, InfoDescribesTheMap) {
  const Output r = run("info --map " + kData + "/movingai/2d/arena.map");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2D grid 49 x 49 x 1 cells"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("read in "), std::string::npos) << r.out;
}

TEST(Cli, InfoReadsAnOctomapAndSaysHowLongItTook) {
  const Output r = run("info --map " + kData + "/octomap/geb079.bt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3D grid"), std::string::npos) << r.out;
  // "read in <milliseconds> ms (file to grid)": a number, whatever it is.
  const std::size_t at = r.out.find("read in ");
  ASSERT_NE(at, std::string::npos) << r.out;
  double ms = -1.0;
  EXPECT_EQ(std::sscanf(r.out.c_str() + at, "read in %lf ms", &ms), 1) << r.out;
  EXPECT_GE(ms, 0.0);
}

// --max-memory bounds the search too: the grid fits, but a query that floods the map (a wall
// cuts it in two, and the planner's backward and forward searches each flood a half before
// either proves that there is no path) would need more, and ends with status out_of_memory while
// the others run.
TEST(Cli, MaxMemoryBoundsTheSearch) {
  const Scratch dir;
  std::string map = "type octile\nheight 600\nwidth 600\nmap\n";
  for (int y = 0; y < 600; ++y) {
    std::string row(600, '.');
    row[300] = '@';
    map += row + "\n";
  }
  const std::string path = dir.write("walled.map", map);
  const std::string queries = dir.write("q.txt", "500 500 10 10\n20 20 10 10\n");
  const std::string args =
      "plan --map " + path + " --queries " + queries + " --risk-radius 0 --output json";
  // With the region bound the wall's two sides are regions with no door between them: the
  // first query is proved to have no path without a flood, within the bound.
  const Output proved = run(args + " --max-memory 3 --region-bound");
  ASSERT_EQ(proved.exit_code, 0) << proved.err;
  EXPECT_EQ(nlohmann::json::parse(proved.out_lines().at(0)).at("status"), "no_path");
  // Without it the search floods its side of the wall, which the bound stops.
  const Output bounded = run(args + " --max-memory 3");
  ASSERT_EQ(bounded.exit_code, 0) << bounded.err;
  const auto lines = bounded.out_lines();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(lines[0]).at("status"), "out_of_memory");
  EXPECT_EQ(nlohmann::json::parse(lines[1]).at("status"), "ok");
  const Output free = run(args);
  ASSERT_EQ(free.exit_code, 0) << free.err;
  EXPECT_EQ(nlohmann::json::parse(free.out_lines().at(0)).at("status"), "no_path");
}

}  // namespace
