// `dsp simulate` end to end: runs the built binary on the shipped tunnel example and reads what
// it prints.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "integration/cli_test_util.hpp"

namespace {

using dsp::test::count_lines;
using dsp::test::Output;
using dsp::test::run;
using dsp::test::Scratch;

const std::string kData = DSP_TEST_DATA_DIR;
const std::string kExamples = DSP_EXAMPLES_DIR;
const std::string kTunnel = "simulate --truth " + kExamples + "/tunnel/truth.map --prior " +
                            kExamples + "/tunnel/prior.map";

/// Runs a JSON simulation and returns its lines parsed; the last one is the summary.
std::vector<nlohmann::json> run_json(const std::string& args) {
  const Output r = run(args + " --output json");
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  std::vector<nlohmann::json> lines;
  for (const std::string& line : r.out_lines())
    lines.push_back(nlohmann::json::parse(line));  // throws (fails the test) if not JSON
  return lines;
}

TEST(SimulateCli, TunnelExampleJson) {
  const std::vector<nlohmann::json> lines = run_json(kTunnel + " --start 10,4 --goal 50,4");
  ASSERT_GE(lines.size(), 2u);
  const nlohmann::json& s = lines.back();
  EXPECT_EQ(s.at("summary"), true);
  EXPECT_EQ(s.at("status"), "reached");
  EXPECT_EQ(s.at("collisions"), 0);
  EXPECT_EQ(s.at("plans_through_obstacles"), 0);
  EXPECT_EQ(s.at("baseline"), "dsp");
  EXPECT_GE(s.at("min_clearance").get<double>(), 1.0);
  EXPECT_GE(s.at("travelled").get<double>(), 40.0);  // at least the straight line
  EXPECT_GE(s.at("replan_time_max_s").get<double>(), s.at("replan_time_median_s").get<double>());
  EXPECT_GT(s.at("expansions").get<int>(), 0);
  EXPECT_EQ(s.at("position"), nlohmann::json::parse("[50,4]"));
  for (const char* key : {"steps", "replans", "travelled", "min_clearance", "replan_time_median_s",
                          "replan_time_max_s"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  // One line per replan, in order, starting at the start; the robot moves one cell per line.
  ASSERT_EQ(lines.size() - 1, s.at("replans").get<std::size_t>());
  EXPECT_EQ(lines.size() - 1, s.at("steps").get<std::size_t>());  // no collisions
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    const nlohmann::json& step = lines[i];
    EXPECT_FALSE(step.contains("summary"));
    EXPECT_EQ(step.at("step"), i);
    EXPECT_EQ(step.at("position").size(), 2u);
    EXPECT_GE(step.at("changed").get<int>(), 0);
    EXPECT_GE(step.at("replan_time_s").get<double>(), 0.0);
    EXPECT_GE(step.at("path_cells").get<int>(), 2);
    if (i > 0) {
      const auto& a = lines[i - 1].at("position");
      const auto& b = step.at("position");
      EXPECT_LE(std::abs(a[0].get<int>() - b[0].get<int>()), 1);
      EXPECT_LE(std::abs(a[1].get<int>() - b[1].get<int>()), 1);
      EXPECT_NE(a, b);
    }
  }
  EXPECT_EQ(lines.front().at("position"), nlohmann::json::parse("[10,4]"));
}

TEST(SimulateCli, UnknownAsFreePlansThroughTheRock) {
  const std::vector<nlohmann::json> lines =
      run_json(kTunnel + " --start 10,4 --goal 50,4 --baseline dstar-lite");
  ASSERT_FALSE(lines.empty());
  const nlohmann::json& s = lines.back();
  EXPECT_EQ(s.at("status"), "reached");
  EXPECT_EQ(s.at("baseline"), "dstar-lite");
  EXPECT_EQ(s.at("unknown_cost"), s.at("free_cost"));
  EXPECT_EQ(s.at("risk_radius"), 0);
  EXPECT_GT(s.at("plans_through_obstacles").get<int>(), 0);
  int through = 0;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i)
    through += lines[i].at("obstacle_cells_on_path").get<int>() > 0;
  EXPECT_EQ(through, s.at("plans_through_obstacles").get<int>());
}

TEST(SimulateCli, WorldCoordinatesAndTextSummary) {
  const Output cells = run(kTunnel + " --start 10,4 --goal 50,4");
  const Output world = run(kTunnel + " --start-world 10.5,4.5 --goal-world 50.2,4.9");
  ASSERT_EQ(cells.exit_code, 0) << cells.err;
  ASSERT_EQ(world.exit_code, 0) << world.err;
  EXPECT_EQ(cells.out.substr(0, cells.out.find(" after")),
            world.out.substr(0, world.out.find(" after")));
  EXPECT_NE(cells.out.find("reached"), std::string::npos) << cells.out;
  EXPECT_NE(cells.out.find("0 collisions"), std::string::npos) << cells.out;
  const int n = count_lines(cells.out);
  EXPECT_GE(n, 3);
  EXPECT_LE(n, 8);
}

TEST(SimulateCli, MissionOutcomesAreResultsNotErrors) {
  // A goal in a hole of the prior's wall: the robot comes close, sees rock there and stops.
  const std::vector<nlohmann::json> hole = run_json(kTunnel + " --start 10,4 --goal 14,13");
  ASSERT_FALSE(hole.empty());
  EXPECT_EQ(hole.back().at("status"), "no_path");
  EXPECT_EQ(hole.back().at("last_plan"), "goal_occupied");
  // A goal deep in the rock, out of sight: every way in turns out to be rock.
  const std::vector<nlohmann::json> rock = run_json(kTunnel + " --start 10,4 --goal 30,10");
  ASSERT_FALSE(rock.empty());
  EXPECT_EQ(rock.back().at("status"), "no_path");
  EXPECT_EQ(rock.back().at("last_plan"), "no_path");
  EXPECT_EQ(rock.back().at("collisions"), 0);
  const std::vector<nlohmann::json> few =
      run_json(kTunnel + " --start 10,4 --goal 50,4 --max-steps 3");
  ASSERT_EQ(few.size(), 4u);
  EXPECT_EQ(few.back().at("status"), "step_limit");
  EXPECT_EQ(few.back().at("steps"), 3);
}

TEST(SimulateCli, ThreeDimensionalMapWithoutPrior) {
  const std::vector<nlohmann::json> lines =
      run_json("simulate --truth " + kData +
               "/movingai/3d/Simple.3dmap --start 56,76,52 --goal 48,85,45 --sensor-range 5");
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back().at("status"), "reached");
  EXPECT_EQ(lines.back().at("position"), nlohmann::json::parse("[48,85,45]"));
  EXPECT_EQ(lines.front().at("position").size(), 3u);
}

TEST(SimulateCli, BadArgumentsGiveOneLineOnStderr) {
  const std::string truth = kExamples + "/tunnel/truth.map";
  const std::string arena = kData + "/movingai/2d/arena.map";
  const std::vector<std::string> bad = {
      "simulate --truth " + truth + " --prior " + arena + " --start 10,4 --goal 50,4",
      "simulate --truth /nonexistent/truth.map --start 10,4 --goal 50,4",
      "simulate --truth " + truth + " --prior /nonexistent/prior.map --start 10,4 --goal 50,4",
      "simulate --truth " + truth + " --start 60,4 --goal 50,4",
      "simulate --truth " + truth + " --start 10,4 --goal 50,40",
      "simulate --truth " + truth + " --start 10,4,1 --goal 50,4",
      "simulate --truth " + truth + " --start 0,0 --goal 50,4",
      "simulate --truth " + truth + " --start-world 100,4 --goal 50,4",
      "simulate --truth " + truth + " --start 10,4 --start-world 10,4 --goal 50,4",
      "simulate --truth " + truth + " --goal 50,4",
      "simulate --truth " + truth + " --start 10,4",
      "simulate --start 10,4 --goal 50,4",
      "simulate --truth " + truth + " --start 10,4 --goal 50,4 --baseline astar",
      "simulate --truth " + truth + " --start 10,4 --goal 50,4 --output xml",
      "simulate --truth " + truth + " --start 10,4 --goal 50,4 --sensor-range 0",
      "simulate --truth " + truth + " --start 10,4 --goal 50,4 --max-steps -1",
      "simulate --truth " + truth + " --start 10,4 --goal 50,4 --unknown-cost 0.5",
  };
  for (const std::string& args : bad) {
    const Output r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(count_lines(r.err), 1) << args << "\nstderr: " << r.err;
    EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << args << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << args << "\nstdout: " << r.out;
  }
  const Output sizes = run(bad[0]);
  EXPECT_NE(sizes.err.find("49 x 49"), std::string::npos) << sizes.err;
  EXPECT_NE(sizes.err.find("60 x 40"), std::string::npos) << sizes.err;
}

}  // namespace
