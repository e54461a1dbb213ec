// `dsp render --html` and `dsp simulate --html` end to end: the page is written, says what it
// holds, and its data agrees with the command's own summary line. (tests/browser opens the pages
// in a real browser.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "integration/cli_test_util.hpp"

namespace {

using dsp::test::Output;
using dsp::test::run;
using dsp::test::Scratch;

const std::string kData = DSP_TEST_DATA_DIR;
const std::string kExamples = DSP_EXAMPLES_DIR;

nlohmann::json page_data(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string page{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string open = "<script type=\"application/json\" id=\"dsp-data\">";
  const auto a = page.find(open);
  const auto b = page.find("</script>", a);
  if (a == std::string::npos || b == std::string::npos)
    return nullptr;
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

/// The numbers of "wrote F (N bytes: C occupied cubes..., R risk, U unknown, P paths[, S stages")
struct Said {
  bool ok = false;
  long bytes = 0, cubes = 0, risk = 0, unknown = 0, paths = 0, stages = 1;
};
Said said(const std::string& out) {
  static const std::regex re(
      R"(wrote \S+\.html \((\d+) bytes: (\d+) occupied cubes(?: of \d+ cells a side)?, (\d+) risk, (\d+) unknown, (\d+) paths(?:, (\d+) stages)?)");
  std::smatch m;
  Said s;
  if (!std::regex_search(out, m, re))
    return s;
  s.ok = true;
  s.bytes = std::stol(m[1]);
  s.cubes = std::stol(m[2]);
  s.risk = std::stol(m[3]);
  s.unknown = std::stol(m[4]);
  s.paths = std::stol(m[5]);
  if (m[6].matched)
    s.stages = std::stol(m[6]);
  return s;
}

TEST(HtmlCli, RenderWritesOnePage) {
  Scratch dir;
  const std::string page = dir.path("den.html");
  const Output r = run("render --map " + kData +
                       "/movingai/2d/den201d.map --start 4,8 --goal 33,24 --smooth polyline "
                       "--html " +
                       page);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Said s = said(r.out);
  ASSERT_TRUE(s.ok) << r.out;
  EXPECT_EQ(s.bytes, static_cast<long>(std::filesystem::file_size(page)));
  EXPECT_EQ(s.paths, 2);
  EXPECT_GT(s.risk, 0);
  const nlohmann::json d = page_data(page);
  ASSERT_TRUE(d.is_object());
  EXPECT_EQ(d["title"], "den201d.map");
  EXPECT_EQ(d["size"], nlohmann::json::array({37, 37, 1}));
  EXPECT_EQ(d["flip_y"], true) << "Moving AI maps have y = 0 at the top";
  EXPECT_EQ(d["stages"][0]["occupied"]["n"], s.cubes);
  ASSERT_EQ(d["paths"].size(), 2u);
  EXPECT_EQ(d["paths"][0]["status"], "ok");
  EXPECT_GT(d["paths"][0]["cost"].get<double>(), 0.0);
  EXPECT_EQ(d["paths"][1]["kind"], "smoothed");
}

TEST(HtmlCli, PngPlyAndHtmlTogether) {
  Scratch dir;
  const Output r =
      run("render --map " + kData + "/movingai/3d/Simple.3dmap --out " + dir.path("a.png") +
          " --ply " + dir.path("a.ply") + " --html " + dir.path("a.html"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"a.png", "a.ply", "a.html"})
    EXPECT_TRUE(std::filesystem::exists(dir.path(f))) << f;
  EXPECT_NE(r.out.find("a.png"), std::string::npos);
  EXPECT_TRUE(said(r.out).ok) << r.out;
}

TEST(HtmlCli, UpdatesGiveStagesWithTheirPaths) {
  Scratch dir;
  const std::string map = kData + "/movingai/2d/arena.map";
  const std::string updates =
      dir.write("u.txt", "20 18 occupied\n21 18 occupied\n---\n20 18 free\n21 18 free\n");
  const std::string page = dir.path("u.html");
  const Output r = run("render --map " + map + " --start 3,3 --goal 40,40 --updates " + updates +
                       " --html " + page);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Said s = said(r.out);
  ASSERT_TRUE(s.ok) << r.out;
  EXPECT_EQ(s.stages, 3);
  const nlohmann::json d = page_data(page);
  ASSERT_EQ(d["stages"].size(), 3u);
  EXPECT_EQ(d["stages"][1]["changed"]["total"], 2);
  EXPECT_EQ(d["initial_stage"], 2);
  ASSERT_EQ(d["paths"].size(), 3u);  // one plan per stage
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(d["paths"][k]["stage"], k);

  // The same stages from dsp plan --updates --output json lines.
  const Output plan = run("plan --map " + map + " --start 3,3 --goal 40,40 --updates " + updates +
                          " --output json");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const std::string lines = dir.write("p.jsonl", plan.out);
  const std::string page2 = dir.path("p.html");
  const Output r2 = run("render --map " + map + " --paths " + lines + " --updates " + updates +
                        " --html " + page2);
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const nlohmann::json d2 = page_data(page2);
  ASSERT_EQ(d2["paths"].size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(d2["paths"][k]["stage"], k);
    EXPECT_EQ(d2["paths"][k]["points"], d["paths"][k]["points"]) << "stage " << k;
  }
  // Without --updates, the lines' stages still give a slider (with no map changes).
  const Output r3 = run("render --map " + map + " --paths " + lines + " --html " + page2);
  ASSERT_EQ(r3.exit_code, 0) << r3.err;
  EXPECT_EQ(page_data(page2)["stages"].size(), 3u);
}

TEST(HtmlCli, SimulateWritesTheMission) {
  Scratch dir;
  const std::string tunnel = kExamples + "/tunnel/";
  const std::string page = dir.path("t.html");
  const Output r = run("simulate --truth " + tunnel + "truth.map --prior " + tunnel +
                       "prior.map --start 10,4 --goal 50,4 --html " + page + " --output json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(r.out.substr(r.out.rfind('{')));
  EXPECT_EQ(summary["html"], page);
  const nlohmann::json d = page_data(page);
  ASSERT_TRUE(d.is_object());
  const std::size_t replans = summary["replans"];
  EXPECT_EQ(d["stages"].size(), replans) << "a stage per replan (at most 200)";
  const nlohmann::json& track = d["paths"].back();
  EXPECT_EQ(track["kind"], "track");
  EXPECT_EQ(track["n"], summary["steps"].get<int>() + 1);
  EXPECT_EQ(track["at_stage"].size(), replans);
  EXPECT_EQ(track["at_stage"].back(), track["n"]);
}

}  // namespace
