// `dsp plan --smooth`, `dsp render` of smoothed paths and `dsp simulate --smooth`, end to end on
// the shipped maps: the JSON "smoothed" object, its world/cell frames, the text
// summary, the pictures and the flags' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "integration/cli_test_util.hpp"

namespace {

using dsp::test::count_lines;
using dsp::test::Output;
using dsp::test::run;
using dsp::test::Scratch;

const std::string kData = DSP_TEST_DATA_DIR;
const std::string kLak = kData + "/movingai/2d/lak303d.map";
const std::string kTurtle = kData + "/rosmap/turtlebot3_world.yaml";  // 0.05 m, origin -10,-10
const std::string kSimple = kData + "/movingai/3d/Simple.3dmap";

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<nlohmann::json> json_lines(const Output& r) {
  std::vector<nlohmann::json> out;
  for (const std::string& line : r.out_lines())
    out.push_back(nlohmann::json::parse(line));
  return out;
}

/// Checks one line's "smoothed" object: exactly the keys, points = origin + resolution
/// x cells_xyz, start and goal centres kept, cost and length not above the grid path's.
void check_smoothed(const nlohmann::json& j, const std::string& kind, double res, double ox,
                    double oy, double oz, std::size_t arity) {
  ASSERT_EQ(j["status"], "ok");
  ASSERT_TRUE(j.contains("smoothed"));
  const nlohmann::json& s = j["smoothed"];
  ASSERT_TRUE(s.is_object());
  std::vector<std::string> keys;
  for (const auto& [k, v] : s.items())
    keys.push_back(k);
  // nlohmann::json keeps keys sorted.
  EXPECT_EQ(keys, (std::vector<std::string>{"cells_xyz", "cost", "kind", "length_m", "points"}));
  EXPECT_EQ(s["kind"], kind);
  const auto& pts = s["points"];
  const auto& cells = s["cells_xyz"];
  ASSERT_EQ(pts.size(), cells.size());
  ASSERT_GE(cells.size(), 2u);
  const double origin[3] = {ox, oy, oz};
  for (std::size_t i = 0; i < cells.size(); ++i) {
    ASSERT_EQ(cells[i].size(), arity);
    ASSERT_EQ(pts[i].size(), arity);
    for (std::size_t k = 0; k < arity; ++k) {
      EXPECT_NEAR(pts[i][k].get<double>(), origin[k] + res * cells[i][k].get<double>(), 1e-9);
    }
  }
  for (std::size_t k = 0; k < arity; ++k) {
    EXPECT_EQ(cells.front()[k].get<double>(), j["start"][k].get<double>() + 0.5);
    EXPECT_EQ(cells.back()[k].get<double>(), j["goal"][k].get<double>() + 0.5);
  }
  const double cost = j["cost"].get<double>();
  EXPECT_LE(s["cost"].get<double>(), cost * (1.0 + 1e-9));
  // The polyline's length, from its vertices, matches length_m.
  double length = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    double d2 = 0.0;
    for (std::size_t k = 0; k < arity; ++k) {
      const double d = pts[i][k].get<double>() - pts[i - 1][k].get<double>();
      d2 += d * d;
    }
    length += std::sqrt(d2);
  }
  EXPECT_NEAR(length, s["length_m"].get<double>(), 1e-6);
  if (kind == "polyline") {
    EXPECT_LE(cells.size(), j["cells"].size());
  }
}

TEST(SmoothCli, PlanJsonCarriesThePolylineOnAMovingAiMap) {
  const Output r = run("plan --map " + kLak + " --scen " + kLak +
                       ".scen --every 100 --risk-radius 0 --smooth polyline --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = json_lines(r);
  ASSERT_GE(lines.size(), 10u);
  double grid = 0.0, smoothed = 0.0;
  for (const auto& j : lines) {
    check_smoothed(j, "polyline", 1.0, 0.0, 0.0, 0.0, 2);
    // r = 0, no unknown cells: cost is length, never longer.
    EXPECT_LE(j["smoothed"]["length_m"].get<double>(), j["length_m"].get<double>() * (1 + 1e-9));
    grid += j["length_m"].get<double>();
    smoothed += j["smoothed"]["length_m"].get<double>();
  }
  EXPECT_LT(smoothed, grid);
}

TEST(SmoothCli, PlanJsonCarriesTheCurveInWorldMetresOnARosMap) {
  const Output r = run("plan --map " + kTurtle +
                       " --start-world -1.8,-0.5 --goal-world 1.8,0.5 --smooth curve "
                       "--smooth-spacing 0.02 --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = json_lines(r);
  ASSERT_EQ(lines.size(), 1u);
  check_smoothed(lines[0], "curve", 0.05, -10.0, -10.0, 0.0, 2);
  // Sampled at about 2 cm: many more vertices than a polyline would have.
  EXPECT_GT(lines[0]["smoothed"]["points"].size(), 20u);
}

TEST(SmoothCli, ThreeDPathsGetThreeCoordinates) {
  const Output r = run("plan --map " + kSimple + " --scen " + kSimple +
                       ".3dscen --every 2000 --smooth polyline --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& j : json_lines(r))
    check_smoothed(j, "polyline", 1.0, 0.0, 0.0, 0.0, 3);
}

TEST(SmoothCli, TextSummaryGivesBothLengthsAndCosts) {
  const Output r = run("plan --map " + kTurtle +
                       " --start-world -1.8,-0.5 --goal-world 1.8,0.5 --smooth polyline");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("; smoothed polyline: cost "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" vertices (grid: cost "), std::string::npos) << r.out;
  // Without --smooth: no smoothed object, no smoothed text.
  const Output plain =
      run("plan --map " + kTurtle + " --start-world -1.8,-0.5 --goal-world 1.8,0.5 --output json");
  ASSERT_EQ(plain.exit_code, 0);
  EXPECT_FALSE(json_lines(plain)[0].contains("smoothed"));
}

TEST(SmoothCli, BadFlagsAreUsageErrors) {
  const std::string q = "plan --map " + kTurtle + " --start-world -1.8,-0.5 --goal-world 1.8,0.5";
  for (const std::string& args :
       {q + " --smooth spline", q + " --smooth polyline --smooth-spacing 0.1",
        q + " --smooth-spacing 0.1", q + " --smooth curve --smooth-spacing -1",
        "render --map " + kTurtle + " --out /tmp/x.png --smooth polyline"}) {
    const Output r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
  }
}

TEST(SmoothCli, RenderDrawsTheSmoothedPathFromJsonAndFromAPlan) {
  Scratch dir;
  const std::string q = " --start-world -1.8,-0.5 --goal-world 1.8,0.5";
  const Output with = run("plan --map " + kTurtle + q + " --smooth curve --output json");
  const Output without = run("plan --map " + kTurtle + q + " --output json");
  ASSERT_EQ(with.exit_code, 0);
  ASSERT_EQ(without.exit_code, 0);
  const std::string a = dir.write("with.json", with.out);
  const std::string b = dir.write("without.json", without.out);
  const std::string pa = dir.path("a.png"), pb = dir.path("b.png");
  ASSERT_EQ(run("render --map " + kTurtle + " --scale 2 --paths " + a + " --out " + pa).exit_code,
            0);
  ASSERT_EQ(run("render --map " + kTurtle + " --scale 2 --paths " + b + " --out " + pb).exit_code,
            0);
  EXPECT_NE(read_bytes(pa), read_bytes(pb)) << "the smoothed path was not drawn";
  // A smoothed object that is broken is refused with the line number.
  const std::string bad =
      dir.write("bad.json",
                "{\"status\":\"ok\",\"cells\":[[1,1],[2,2]],\"smoothed\":{\"kind\":"
                "\"polyline\",\"cells_xyz\":[[1.5,\"x\"]]}}\n");
  const Output r = run("render --map " + kTurtle + " --paths " + bad + " --out " + pa);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 1"), std::string::npos) << r.err;
  // dsp render --start/--goal --smooth draws it over the planned path.
  const std::string pc = dir.path("c.png"), pd = dir.path("d.png");
  ASSERT_EQ(
      run("render --map " + kTurtle + q + " --scale 2 --smooth polyline --out " + pc).exit_code, 0);
  ASSERT_EQ(run("render --map " + kTurtle + q + " --scale 2 --out " + pd).exit_code, 0);
  EXPECT_NE(read_bytes(pc), read_bytes(pd));
}

TEST(SmoothCli, SimulateReportsTheSmoothedLengthTravelled) {
  const std::string args = "simulate --truth " + kData +
                           "/movingai/2d/arena.map --start 10,4 --goal 40,40 --risk-radius 0";
  const Output text = run(args + " --smooth polyline");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("smoothed (polyline) travelled "), std::string::npos) << text.out;
  const Output json = run(args + " --smooth curve --output json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json summary = json_lines(json).back();
  ASSERT_TRUE(summary.contains("smoothed_travelled"));
  EXPECT_EQ(summary["smoothed_status"], "ok");
  EXPECT_EQ(summary["smoothed_kind"], "curve");
  EXPECT_GT(summary["smoothed_travelled"].get<double>(), 0.0);
  EXPECT_LE(summary["smoothed_travelled"].get<double>(),
            summary["travelled"].get<double>() * (1 + 1e-9));
}

}  // namespace
