// `dsp render` end to end: runs the built binary, then reads the PNG's header (IHDR) and the PLY
// header from the files it wrote.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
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
const std::string kArena = kData + "/movingai/2d/arena.map";  // 49 x 49 cells

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct PngHeader {
  bool valid = false;
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, colour_type = 0;
};

/// The PNG signature and the IHDR chunk, which the format requires to come first.
PngHeader png_header(const std::string& path) {
  const std::string b = read_bytes(path);
  PngHeader h;
  if (b.size() < 33 || b.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || b.compare(12, 4, "IHDR") != 0)
    return h;
  const auto be32 = [&](std::size_t i) {
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k)
      v = (v << 8) | static_cast<unsigned char>(b[i + k]);
    return v;
  };
  h.valid = be32(8) == 13;  // IHDR length
  h.width = be32(16);
  h.height = be32(20);
  h.bit_depth = static_cast<unsigned char>(b[24]);
  h.colour_type = static_cast<unsigned char>(b[25]);
  return h;
}

void expect_png(const std::string& path, std::uint32_t width, std::uint32_t height) {
  const PngHeader h = png_header(path);
  ASSERT_TRUE(h.valid) << path << " is not a PNG";
  EXPECT_EQ(h.width, width);
  EXPECT_EQ(h.height, height);
  EXPECT_EQ(h.bit_depth, 8);
  EXPECT_EQ(h.colour_type, 2);  // RGB
}

/// Exit status 2, exactly one line on stderr starting "dsp: " (and containing `fragment`),
/// nothing on stdout.
void expect_usage_error(const Output& r, const std::string& fragment) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(RenderCli, PlannedPathAtTheDefaultScale) {
  Scratch dir;
  const std::string png = dir.path("arena.png");
  const Output r = run("render --map " + kArena + " --start 1,11 --goal 4,12 --out " + png);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // Default scale: floor(1600 / 49) = 32 px per cell.
  EXPECT_EQ(r.out, "wrote " + png + " (1568 x 1568 pixels)\n");
  expect_png(png, 1568, 1568);
}

TEST(RenderCli, ExplicitScaleAndNoRisk) {
  Scratch dir;
  const std::string risk = dir.path("risk.png"), plain = dir.path("plain.png");
  ASSERT_EQ(run("render --map " + kArena + " --scale 3 --out " + risk).exit_code, 0);
  const Output r = run("render --map " + kArena + " --scale 3 --no-risk --out " + plain);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(risk, 147, 147);
  expect_png(plain, 147, 147);
  EXPECT_NE(read_bytes(risk), read_bytes(plain));
}

TEST(RenderCli, PathsFromPlanJson) {
  Scratch dir;
  const Output plan =
      run("plan --map " + kArena + " --scen " + kArena + ".scen --every 40 --output json");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  ASSERT_EQ(count_lines(plan.out), 4);
  // A failed query and a line of another kind, as later files may hold: both skipped.
  const std::string json =
      dir.write("paths.json", plan.out + "{\"query\":9,\"status\":\"no_path\",\"cells\":[]}\n" +
                                  "{\"summary\":true,\"queries\":5}\n");
  const std::string with = dir.path("with.png"), without = dir.path("without.png");
  const Output r = run("render --map " + kArena + " --scale 2 --paths " + json + " --out " + with);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "wrote " + with + " (98 x 98 pixels)\n");
  expect_png(with, 98, 98);
  ASSERT_EQ(run("render --map " + kArena + " --scale 2 --out " + without).exit_code, 0);
  EXPECT_NE(read_bytes(with), read_bytes(without)) << "the paths were not drawn";
}

TEST(RenderCli, ThreeDMapWithPointCloud) {
  Scratch dir;
  const std::string png = dir.path("simple.png"), ply = dir.path("simple.ply");
  const Output r = run("render --map " + kData +
                       "/movingai/3d/Simple.3dmap --start 56,76,52 --goal 48,85,45 "
                       "--risk-radius 0 --scale 2 --out " +
                       png + " --ply " + ply);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(png, 210, 264);  // 105 x 132 cells
  std::ifstream in(ply);
  std::string line;
  std::size_t declared = 0, body = 0;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      if (line.rfind("element vertex ", 0) == 0)
        declared = std::stoul(line.substr(15));
      header = line != "end_header";
    } else {
      ++body;
    }
  }
  EXPECT_GT(declared, 0u);
  EXPECT_EQ(body, declared);
  EXPECT_NE(r.out.find(ply + " (" + std::to_string(declared) + " points)"), std::string::npos)
      << r.out;
  EXPECT_EQ(count_lines(r.out), 1);
}

TEST(RenderCli, FailedPlanIsReportedAndStillDrawn) {
  Scratch dir;
  const std::string png = dir.path("fail.png");
  // (0,0) is a wall of arena.map.
  const Output r =
      run("render --map " + kArena + " --start 0,0 --goal 4,12 --scale 1 --out " + png);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("start_occupied"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.out), 1);
  expect_png(png, 49, 49);
}

TEST(RenderCli, BadArgumentsAreUsageErrors) {
  Scratch dir;
  const std::string png = dir.path("out.png");
  expect_usage_error(run("render --map " + kArena), "--out");
  expect_usage_error(run("render --map " + dir.path("missing.map") + " --out " + png),
                     "missing.map");
  expect_usage_error(run("render --map " + kArena + " --out " + dir.path("no/dir/out.png")),
                     "no/dir/out.png");
  expect_usage_error(run("render --map " + kArena + " --scale -1 --out " + png), "--scale");
  expect_usage_error(run("render --map " + kArena + " --start 1,11 --out " + png), "--goal");
  expect_usage_error(run("render --map " + kArena + " --start 1,99 --goal 4,12 --out " + png),
                     "49 x 49");
  expect_usage_error(run("render --map " + kArena + " --y-axis sideways --out " + png), "--y-axis");

  const std::string outside =
      dir.write("outside.json", "{\"status\":\"ok\",\"cells\":[[1,11],[60,2]]}\n");
  expect_usage_error(run("render --map " + kArena + " --paths " + outside + " --out " + png),
                     "outside.json: line 1: cell (60,2) is outside the map");
  const std::string three_d =
      dir.write("3d.json", "\n{\"status\":\"ok\",\"cells\":[[1,11,0],[2,11,0]]}\n");
  expect_usage_error(run("render --map " + kArena + " --paths " + three_d + " --out " + png),
                     "3d.json: line 2: a 3D path on the 2D map");
  const std::string garbage =
      dir.write("garbage.json", "{\"status\":\"ok\",\"cells\":[]}\nhello\n");
  expect_usage_error(run("render --map " + kArena + " --paths " + garbage + " --out " + png),
                     "garbage.json: line 2");
  expect_usage_error(run("render --map " + kArena + " --bogus --out " + png), "bogus");
  EXPECT_FALSE(std::filesystem::exists(png));
}

// `dsp simulate --render`: the robot's final map with its paths, through the same writer.
TEST(RenderCli, SimulationWritesItsPicture) {
  Scratch dir;
  const std::string examples = DSP_EXAMPLES_DIR;
  const std::string dsp_png = dir.path("dsp.png"), baseline_png = dir.path("baseline.png");
  const std::string mission = "simulate --truth " + examples + "/tunnel/truth.map --prior " +
                              examples + "/tunnel/prior.map --start 10,4 --goal 50,4 --scale 4";
  const Output a = run(mission + " --render " + dsp_png + " --output json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  expect_png(dsp_png, 240, 160);  // 60 x 40 cells at 4 px
  const std::string last = a.out.substr(a.out.rfind('\n', a.out.size() - 2) + 1);
  EXPECT_NE(last.find("\"render\":\"" + dsp_png + "\""), std::string::npos) << last;
  const Output b = run(mission + " --baseline dstar-lite --render " + baseline_png);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.out.find("wrote " + baseline_png + " (240 x 160 pixels)"), std::string::npos)
      << b.out;
  // Different missions (paths, and no risk colours for the baseline): different pictures.
  EXPECT_NE(read_bytes(dsp_png), read_bytes(baseline_png));
  expect_usage_error(run(mission + " --render " + dir.path("no/such/dir/x.png")), "x.png");
  expect_usage_error(run(mission + " --render " + dsp_png + " --scale -1"), "--scale");
}

}  // namespace
