// `dsp plan --updates`: staged replanning end to end, incremental against --from-scratch.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

std::vector<nlohmann::json> json_lines(const std::string& out) {
  std::vector<nlohmann::json> lines;
  std::istringstream is(out);
  for (std::string line; std::getline(is, line);)
    lines.push_back(nlohmann::json::parse(line));
  return lines;
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("dsp_updates_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

class UpdatesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = kData + "/movingai/2d/arena.map";
    queries_ = write_file("queries.txt", "3 3 40 40\n40 3 3 40\n");
    // Plan once, then block a 5x5 block of cells across the first path a few cells ahead of
    // its start, where a robot's sensor sees changes (batch 1), and free it again (batch 2).
    const Output first = run("plan --map " + map_ + " --queries " + queries_ + " --output json");
    ASSERT_EQ(first.exit_code, 0) << first.err;
    const auto lines = json_lines(first.out);
    ASSERT_EQ(lines.size(), 2u);
    const auto& cells = lines[0]["cells"];
    ASSERT_GT(cells.size(), 10u);
    cx_ = cells[8][0];
    cy_ = cells[8][1];
    std::ostringstream block, unblock;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        block << cx_ + dx << ' ' << cy_ + dy << " occupied\n";
        unblock << cx_ + dx << ' ' << cy_ + dy << " free\n";
      }
    }
    updates_ = write_file("updates.txt", block.str() + "---\n" + unblock.str());
  }
  void TearDown() override {
    std::filesystem::remove(queries_);
    std::filesystem::remove(updates_);
  }
  std::string map_, queries_, updates_;
  int cx_ = 0, cy_ = 0;  // centre of the blocked 5x5 cells, on the first path, 8 cells along
};

TEST_F(UpdatesCli, StageByStageIncrementalEqualsFromScratch) {
  const std::string args =
      "plan --map " + map_ + " --queries " + queries_ + " --updates " + updates_ + " --output json";
  const Output inc = run(args);
  const Output scratch = run(args + " --from-scratch");
  ASSERT_EQ(inc.exit_code, 0) << inc.err;
  ASSERT_EQ(scratch.exit_code, 0) << scratch.err;
  const auto a = json_lines(inc.out);
  const auto b = json_lines(scratch.out);
  ASSERT_EQ(a.size(), 6u);  // 2 queries x 3 stages
  ASSERT_EQ(b.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("line " + std::to_string(i));
    EXPECT_EQ(a[i]["stage"], i / 2);  // stage by stage ...
    EXPECT_EQ(a[i]["query"], i % 2);  // ... each query in input order
    EXPECT_EQ(b[i]["stage"], i / 2);
    EXPECT_EQ(b[i]["query"], i % 2);
    EXPECT_TRUE(a[i]["time_s"].is_number());
    EXPECT_EQ(a[i].contains("update_time_s"), i >= 2);
    ASSERT_EQ(a[i]["status"], "ok");
    ASSERT_EQ(b[i]["status"], "ok");
    const double ca = a[i]["cost"], cb = b[i]["cost"];
    EXPECT_NEAR(ca, cb, 1e-9 * cb) << "incremental vs from scratch";
  }
  const double c0 = a[0]["cost"], c1 = a[2]["cost"], c2 = a[4]["cost"];
  EXPECT_GE(c1, c0 - 1e-9 * c0) << "blocking cells cannot make the path cheaper";
  for (const auto& c : a[2]["cells"]) {
    const int x = c[0], y = c[1];
    EXPECT_FALSE(std::abs(x - cx_) <= 2 && std::abs(y - cy_) <= 2)
        << "stage 1 path runs through the blocked cell " << x << "," << y;
  }
  EXPECT_NEAR(c2, c0, 1e-9 * c0) << "freeing them restores the first cost";
  // The replans repair the search: fewer expansions in the stage than the fresh searches.
  const std::uint64_t ea =
      a[2]["expansions"].get<std::uint64_t>() + a[3]["expansions"].get<std::uint64_t>();
  const std::uint64_t eb =
      b[2]["expansions"].get<std::uint64_t>() + b[3]["expansions"].get<std::uint64_t>();
  EXPECT_LT(ea, eb);
}

TEST_F(UpdatesCli, TextOutputSummarisesEveryStage) {
  const Output r = run("plan --map " + map_ + " --start 3,3 --goal 40,40 --updates " + updates_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("stage 0: (3,3) -> (40,40): ok"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stage 2: 1 queries: 1 with a path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("map update"), std::string::npos) << r.out;
}

TEST_F(UpdatesCli, BadUpdateFilesAndFlagsAreOneLineErrors) {
  const std::string bad = write_file("bad.txt", "1 1 free\n---\n1 1 lava\n");
  for (const std::string& args :
       {"plan --map " + map_ + " --start 3,3 --goal 40,40 --updates " + bad,
        "plan --map " + map_ + " --start 3,3 --goal 40,40 --updates /nonexistent/u.txt",
        "plan --map " + map_ + " --start 3,3 --goal 40,40 --from-scratch"}) {
    SCOPED_TRACE(args);
    const Output r = run(args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const Output r = run("plan --map " + map_ + " --start 3,3 --goal 40,40 --updates " + bad);
  EXPECT_NE(r.err.find("line 3"), std::string::npos) << r.err;
  std::filesystem::remove(bad);
}

}  // namespace
