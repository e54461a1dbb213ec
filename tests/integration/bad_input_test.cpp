// One test per row of the bad-input table in docs/bad_input.md: each bad input gives its exit
// status and a one-line message (or, for batch queries, a status result), and nothing crashes.
// The row ids (B01, ...) are the table's.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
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
const std::string kExamples = DSP_EXAMPLES_DIR;
const std::string kArena = kData + "/movingai/2d/arena.map";  // 49 x 49, (0,0) is a wall
const std::string kSimple3d = kData + "/movingai/3d/Simple.3dmap";
const std::string kTunnel = kExamples + "/tunnel/truth.map";

/// Files with broken contents, written once per test into a scratch directory.
struct BadFiles {
  Scratch dir;
  std::string path(const std::string& name, const std::string& content) {
    return dir.write(name, content);
  }
};

struct Row {
  const char* id;
  std::string args;      ///< `dsp` arguments
  std::string fragment;  ///< part of the one-line message
};

/// Exit status 2, one line on stderr "dsp: ..." holding the fragment, nothing on stdout.
void expect_bad_argument(const Row& row) {
  SCOPED_TRACE(std::string(row.id) + ": dsp " + row.args);
  const Output r = run(row.args);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("dsp: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(row.fragment), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(BadInput, Maps) {
  BadFiles f;
  const std::string q = " --start 0,0 --goal 1,1";
  const std::string qw = " --start-world 0,0,0 --goal-world 1,1,1";
  const std::vector<Row> rows = {
      {"B01", "plan --map /nonexistent/m.map" + q, "/nonexistent/m.map: cannot open"},
      {"B02", "plan --map " + f.path("m.xyz", "x") + q, "unsupported map format '.xyz'"},
      {"B03",
       "plan --map " +
           f.path("short.map", "type octile\nheight 3\nwidth 4\nmap\n....\n..\n....\n") + q,
       "line 6: row 1 has 2 characters, expected 4"},
      {"B03", "plan --map " + f.path("char.map", "type octile\nheight 1\nwidth 2\nmap\n.x\n") + q,
       "line 5"},
      {"B04", "plan --map " + f.path("v.3dmap", "voxel 4 4 4\n1 1 9\n") + qw,
       "line 2: voxel z = 9 is out of range [0, 4)"},
      {"B05",
       "plan --map " +
           f.path("missing.yaml",
                  "image: nothere.pgm\nresolution: 0.05\norigin: [0,0,0]\nnegate: 0\n"
                  "occupied_thresh: 0.65\nfree_thresh: 0.196\n") +
           q,
       "nothere.pgm: cannot open"},
      {"B05",
       "plan --map " +
           f.path("negres.yaml",
                  "image: x.pgm\nresolution: -1\norigin: [0,0,0]\nnegate: 0\n"
                  "occupied_thresh: 0.65\nfree_thresh: 0.196\n") +
           q,
       "line 2: resolution must be a positive number of metres, got '-1'"},
      {"B06", "plan --map " + f.path("junk.bt", "hello") + qw, "not an OctoMap file"},
      {"B07",
       "plan --map " +
           f.path("huge.map", "type octile\nheight 1000000000\nwidth 1000000000\nmap\n....\n") + q,
       "1000000000 x 1000000000 cells"},
      {"B07", "plan --map " + kSimple3d + " --start 56,76,52 --goal 48,85,45 --max-memory 1",
       "(1455300 bytes as a grid), more than the limit of 1000000 bytes"},
      {"B08", "plan --map " + kSimple3d + " --start 56,76,52 --goal 48,85,45 --max-memory 3",
       "needs about 4.03 MB, more than the memory limit of 3.00 MB (--max-memory)"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, TruncatedOctoMap) {
  // B06: the first 300 bytes of a real OctoMap.
  std::string bytes;
  {
    std::ifstream in(kData + "/octomap/geb079.bt", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 300u);
  BadFiles f;
  expect_bad_argument({"B06",
                       "plan --map " + f.path("trunc.bt", bytes.substr(0, 300)) +
                           " --start-world 0,0,0 --goal-world 1,1,1",
                       "trunc.bt: "});
}

TEST(BadInput, QueriesAndScenarios) {
  BadFiles f;
  const std::vector<Row> rows = {
      {"B09", "plan --map " + kArena + " --queries " + f.path("q.txt", "1 2 3\n"),
       "line 1: expected 'sx sy gx gy' or 'sx sy sz gx gy gz', got 3 fields"},
      {"B09", "plan --map " + kArena + " --queries " + f.path("q2.txt", "1 2 x 4\n"), "line 1"},
      {"B10", "plan --map " + kSimple3d + " --scen " + kArena + ".scen",
       "2D queries on the 3D map"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, BatchQueriesOutsideTheMapOrInObstaclesAreResults) {
  // B11
  BadFiles f;
  const Output r = run("plan --map " + kArena + " --output json --queries " +
                       f.path("q.txt", "0 0 4 12\n1 11 400 12\n1 11 4 12\n"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = r.out_lines();
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(nlohmann::json::parse(lines[0])["status"], "start_occupied");
  EXPECT_EQ(nlohmann::json::parse(lines[1])["status"], "goal_out_of_map");
  EXPECT_EQ(nlohmann::json::parse(lines[2])["status"], "ok");
}

TEST(BadInput, CommandLineValues) {
  const std::string p = "plan --map " + kArena;
  const std::string ok = " --start 1,11 --goal 4,12";
  const std::vector<Row> rows = {
      {"B12", p + " --start nan,1 --goal 4,12", "--start: 'nan' is not a number"},
      {"B12", p + " --start inf,1 --goal 4,12", "--start: 'inf' is not a number"},
      {"B12", p + " --start 1.5,11 --goal 4,12", "must be integers"},
      {"B12", p + " --start 1 --goal 4,12", "expected X,Y or X,Y,Z"},
      {"B12", "plan --map " + kSimple3d + " --start 1,1 --goal 2,2,2", "the map is 3D"},
      {"B13", p + " --start 100,1 --goal 4,12", "is outside the map, which has 49 x 49 cells"},
      {"B13", p + " --start 1,11 --goal 4,12,3", "--goal: cell (4,12,3) is outside the map"},
      {"B14", p + " --start 0,0 --goal 4,12", "--start: cell (0,0) is occupied"},
      {"B15", p + " --start-world 1e9,1 --goal 4,12", "lies too far outside the map"},
      {"B15", p + " --start-world nan,1 --goal 4,12", "is not a number"},
      {"B16", p + ok + " --free-cost 0", "invalid cost parameters"},
      {"B16", p + ok + " --free-cost nan", "invalid cost parameters"},
      {"B16", p + ok + " --free-cost inf", "invalid cost parameters"},
      {"B16", p + ok + " --unknown-cost 0.5", "invalid cost parameters"},
      {"B16", p + ok + " --unknown-cost 1e400", "--unknown-cost"},
      {"B17", p + ok + " --risk-radius -1", "invalid cost parameters"},
      {"B17", p + ok + " --risk-radius 65", "radius 65"},
      {"B17", p + ok + " --risk-radius 99999999999", "--risk-radius"},
      {"B18", p + ok + " --risk-formula magic", "expected 'released' or 'paper'"},
      {"B19", p + ok + " --max-time nan", "--max-time"},
      {"B19", p + ok + " --max-time -1", "--max-time"},
      {"B20", p + " --scen " + kArena + ".scen --every 0", "--every: must be at least 1"},
      {"B21", p + ok + " --output xml", "expected 'text' or 'json'"},
      {"B22", p + ok + " --max-memory -3", "--max-memory"},
      {"B22", p + ok + " --max-memory nan", "--max-memory"},
      {"B22", p + ok + " --no-such-flag", "no-such-flag"},
      {"B31", p + ok + " --robot-radius -0.5", "--robot-radius: expected a finite number"},
      {"B31", p + ok + " --robot-radius nan", "--robot-radius: expected a finite number"},
      {"B31", p + ok + " --robot-radius inf", "--robot-radius"},
      {"B31", p + ok + " --robot-radius 65", "65 m is more than 64 cells"},
      {"B31", "info --map " + kArena + " --robot-radius -1", "--robot-radius"},
      {"B31", "render --map " + kArena + " --out /dev/null --robot-radius 100", "--robot-radius"},
      {"B31", "simulate --truth " + kTunnel + " --start 10,4 --goal 50,4 --robot-radius 100",
       "--robot-radius"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, UpdateFiles) {
  BadFiles f;
  const std::string p = "plan --map " + kArena + " --start 1,11 --goal 4,12";
  const std::vector<Row> rows = {
      {"B23", p + " --updates " + f.path("u1.txt", "1 1 free\n---\n1 1 lava\n"),
       "line 3: state 'lava'"},
      {"B23", p + " --updates " + f.path("u2.txt", "49 1 free\n"), "line 1: x = 49 is outside"},
      {"B23", p + " --updates " + f.path("u3.txt", "1 1 1 free\n"), "expected 'x y state'"},
      {"B23", p + " --updates /nonexistent/u.txt", "/nonexistent/u.txt"},
      {"B24", p + " --from-scratch", "--from-scratch compares against --updates"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, Simulation) {
  const std::string s = "simulate --truth " + kTunnel;
  const std::string ok = " --start 10,4 --goal 50,4";
  const std::vector<Row> rows = {
      {"B25", s + " --prior " + kArena + ok, "49 x 49"},
      {"B26", s + " --start 0,0 --goal 50,4", "--start: cell (0,0) is occupied in the truth"},
      {"B27", s + ok + " --sensor-range 0", "--sensor-range"},
      {"B27", s + ok + " --sensor-range inf", "--sensor-range"},
      {"B27", s + ok + " --baseline astar", "--baseline"},
      {"B27", s + ok + " --max-steps -1", "--max-steps"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, Pictures) {
  Scratch dir;
  const std::string r = "render --map " + kArena + " --start 1,11 --goal 4,12";
  const std::vector<Row> rows = {
      {"B28", r + " --out " + dir.path("a.png") + " --scale -1", "--scale"},
      {"B28", r + " --out " + dir.path("a.png") + " --scale 100000", "is too large"},
      {"B28", r + " --out " + dir.path("no/such/dir/a.png"), "a.png"},
      {"B28", r, "--out is missing"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
}

TEST(BadInput, HtmlPages) {
  Scratch dir;
  const std::string r = "render --map " + kArena + " --start 1,11 --goal 4,12";
  const std::string updates = dir.write("u.txt", "20 18 occupied\n---\n20 18 free\n");
  const std::string staged = dir.write(
      "p.jsonl", "{\"query\":0,\"stage\":5,\"status\":\"ok\",\"cells\":[[1,11],[2,11]]}\n");
  const std::string bad_stage =
      dir.write("q.jsonl", "{\"stage\":-1,\"status\":\"ok\",\"cells\":[[1,11],[2,11]]}\n");
  const std::vector<Row> rows = {
      {"B29", r + " --html " + dir.path("no/such/dir/a.html"), "a.html: cannot open for writing"},
      {"B29",
       "simulate --truth " + kTunnel + " --start 10,4 --goal 50,4 --html " +
           dir.path("no/such/dir/t.html"),
       "t.html: cannot open for writing"},
      {"B30", r + " --out " + dir.path("a.png") + " --updates " + updates, "give --html"},
      {"B30", r + " --html " + dir.path("b.html") + " --updates " + updates + " --paths " + staged,
       "a path of stage 5"},
      {"B30", "render --map " + kArena + " --html " + dir.path("c.html") + " --paths " + bad_stage,
       "\"stage\" is not an integer"},
      {"B30", r + " --html " + dir.path("d.html") + " --updates " + dir.path("missing.txt"),
       "missing.txt"},
  };
  for (const Row& row : rows)
    expect_bad_argument(row);
  for (const char* f : {"no/such/dir/a.html", "b.html", "c.html", "d.html"})
    EXPECT_FALSE(std::filesystem::exists(dir.path(f))) << f;
}

}  // namespace
