// The ROS node on a growing mine stream at 1 Hz (the target: "follows every message; node
// memory within 20% of `dsp plan` on the same map"). ROS-free: the node's logic (dsp_node_logic),
// as bench/ros_node_bench.cpp uses it.
//
//   dsp_ros_stream_bench [--mine build/mines/stream_0.2] [--resolution 0.2] [--messages 10]
//                        [--gen build/bench/dsp_mine_gen] [--dsp build/dsp] [--dir /tmp]
//                        [--check 1] [--crossing-bound 0] [--cli-every 0]
//
// The stream: the mine of bench/mine_gen.cpp (PREFIX.bt and PREFIX.json; generated with --gen at
// --resolution when PREFIX.bt is missing) as the robot explores it. Message s of K keeps the
// known voxels of the mine whose centre lies within R_s = R * s / K (xy distance) of the robot's
// start (query 0 of PREFIX.json), R reaching every voxel: each message holds the last one's
// voxels and more, the last is the whole mine. The node used to refuse a goal outside the map's
// bounds (it now grows its map to hold one), so the goal (query 0's, the lower level's far corner,
// a known free cell of the mine) is in every message as that known free voxel (a surveyed
// waypoint): the bounding box spans start to goal from the first message and grows from there to
// the mine's box. Unknown elsewhere. The messages (OctoMap binary node streams, liboctomap's
// writeBinaryData) and the last one as a .bt are written to --dir in a forked child, untimed,
// before the stream, so liboctomap's trees are not in this process's peak RSS.
//
// Per message, one per simulated second: decode (dsp::node::grid_from_octomap, the node's
// conversion) + Replanner::on_map + replan(), timed together; "follows" when below 1 s. The start
// and goal are fixed (given to the node before the first map, as the node keeps them). With
// --check 1 a forked child decodes the same body into a fresh Planner and plans start to goal;
// the costs must agree to 1e-9 relative (else exit status 1). After the stream: this process's
// peak RSS (VmHWM), then `dsp plan` on the last message's .bt with the same start and goal, under
// /usr/bin/time -v, its peak RSS and cost. With --cli-every 1, every message is also written as a
// .bt and `dsp plan` runs on each after the node's replan (untimed): its peak RSS per message
// and the largest, against which the node's peak is compared too (the node's peak comes from the
// message whose search was largest, which need not be the last; the costs must agree to 1e-6).
#include <octomap/OcTree.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "dsp/planner.hpp"
#include "dsp_node/octomap_convert.hpp"
#include "dsp_node/replanner.hpp"
#include "quantile.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "dsp_ros_stream_bench: %s\n", what.c_str());
  std::exit(2);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    fail("cannot read " + path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A field of /proc/self/status in MB (VmHWM: peak RSS, VmRSS: current).
double proc_status_mb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line))
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':')
      return std::atof(line.c_str() + n + 1) / 1024.0;
  return -1.0;
}

std::string body_path(const std::string& dir, int s) {
  return dir + "/ros_stream_msg_" + std::to_string(s) + ".body";
}

std::string bt_path(const std::string& dir, int s) {
  return dir + "/ros_stream_msg_" + std::to_string(s) + ".bt";
}

struct KeyState {
  octomap::OcTreeKey key;
  bool occupied;
};

/// In a forked child: the K messages of the stream as body files, and the last as a .bt (with
/// `every_bt`, every message as a .bt too).
/// Returns the child's peak RSS in MB.
long write_stream(const std::string& bt, const std::array<double, 3>& start_m,
                  const std::array<double, 3>& goal_m, int messages, const std::string& dir,
                  const std::string& last_bt, bool every_bt) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0)
    fail("fork failed");
  if (pid == 0) {
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))
      _exit(6);
    octomap::OcTree full(0.1);
    if (!full.readBinary(bt))
      _exit(3);
    const double res = full.getResolution();
    const auto dist = [&](double x, double y) {
      return std::hypot(x - start_m[0], y - start_m[1]);
    };
    // R: the farthest voxel centre (a leaf's farthest corner bounds its voxels).
    double reach = 0.0;
    for (auto it = full.begin_leafs(); it != full.end_leafs(); ++it) {
      const octomap::point3d c = it.getCoordinate();
      const double h = 0.5 * it.getSize();
      reach = std::max(
          reach, std::hypot(std::abs(c.x() - start_m[0]) + h, std::abs(c.y() - start_m[1]) + h));
    }
    std::vector<std::vector<KeyState>> bucket(static_cast<std::size_t>(messages));
    for (auto it = full.begin_leafs(); it != full.end_leafs(); ++it) {
      const bool occ = full.isNodeOccupied(*it);
      const octomap::point3d c = it.getCoordinate();
      const double size = it.getSize();
      const int n = std::max(1, static_cast<int>(std::lround(size / res)));
      const double lo[3] = {c.x() - 0.5 * size, c.y() - 0.5 * size, c.z() - 0.5 * size};
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) {
            const double x = lo[0] + (i + 0.5) * res, y = lo[1] + (j + 0.5) * res,
                         z = lo[2] + (k + 0.5) * res;
            const double f = dist(x, y) / reach;
            const int s = std::clamp(static_cast<int>(std::ceil(f * messages)), 1, messages);
            bucket[static_cast<std::size_t>(s - 1)].push_back(
                {full.coordToKey(octomap::point3d(static_cast<float>(x), static_cast<float>(y),
                                                  static_cast<float>(z))),
                 occ});
          }
    }
    octomap::OcTree tree(res);
    const octomap::OcTreeKey goal_key = full.coordToKey(
        octomap::point3d(static_cast<float>(goal_m[0]), static_cast<float>(goal_m[1]),
                         static_cast<float>(goal_m[2])));
    const octomap::OcTreeNode* g = full.search(goal_key);
    if (!g || full.isNodeOccupied(g))
      _exit(4);  // the goal marker must be a known free voxel of the mine
    tree.setNodeValue(goal_key, tree.getClampingThresMinLog(), true);
    for (int s = 1; s <= messages; ++s) {
      for (const KeyState& c : bucket[static_cast<std::size_t>(s - 1)])
        tree.setNodeValue(
            c.key, c.occupied ? tree.getClampingThresMaxLog() : tree.getClampingThresMinLog(),
            true);
      std::vector<KeyState>().swap(bucket[static_cast<std::size_t>(s - 1)]);
      tree.updateInnerOccupancy();
      tree.prune();
      std::ofstream out(body_path(dir, s), std::ios::binary);
      if (!tree.writeBinaryData(out) || !out)
        _exit(5);
      if (every_bt && !tree.writeBinary(bt_path(dir, s)))
        _exit(5);
    }
    if (!tree.writeBinary(last_bt))
      _exit(5);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    fail("writing the stream failed (child status " + std::to_string(status) + ")");
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_maxrss / 1024;
}

struct Fresh {
  double cost = -1.0;
  unsigned long long expansions = 0;
  double seconds = 0.0;
  int ok = 0;
};

/// In a forked child: a fresh planner on the decoded body, planned from start to goal.
Fresh fresh_plan(const std::string& body, double res, const dsp::Cell& start,
                 const dsp::Cell& goal) {
  int fd[2];
  if (pipe(fd) != 0)
    fail("pipe failed");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0)
    fail("fork failed");
  if (pid == 0) {
    close(fd[0]);
    Fresh f;
    auto r = dsp::node::grid_from_octomap({"OcTree", res, true, body}, "message");
    if (r.ok()) {
      const auto t0 = Clock::now();
      dsp::Planner p;
      if (p.set_map(std::move(r.value()), dsp::node::cost_params(dsp::node::NodeParams{})) ==
          dsp::Status::ok) {
        const dsp::PlanResult pr = p.plan(start, goal);
        f.seconds = seconds_since(t0);
        f.ok = pr.ok() ? 1 : 0;
        f.cost = pr.cost;
        f.expansions = static_cast<unsigned long long>(pr.stats.expansions);
      }
    }
    const ssize_t w = write(fd[1], &f, sizeof f);
    _exit(w == static_cast<ssize_t>(sizeof f) ? 0 : 1);
  }
  close(fd[1]);
  Fresh f;
  const ssize_t n = read(fd[0], &f, sizeof f);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (n != static_cast<ssize_t>(sizeof f))
    fail("the fresh-plan child failed");
  return f;
}

struct Cli {
  double peak_mb = -1.0, cost = -1.0, wall = -1.0;
  int rc = -1;
};

/// `dsp plan` on `bt` from start to goal, under /usr/bin/time -v: its peak RSS, wall time and cost.
Cli run_cli(const std::string& dsp_cli, const std::string& bt, const std::string& dir,
            const dsp::Cell& start_cell, const dsp::Cell& goal_cell) {
  const std::string qfile = dir + "/ros_stream_cli.queries";
  {
    std::ofstream qf(qfile);
    qf << start_cell.x << ' ' << start_cell.y << ' ' << start_cell.z << ' ' << goal_cell.x << ' '
       << goal_cell.y << ' ' << goal_cell.z << '\n';
  }
  const std::string cmd = "/usr/bin/time -v " + dsp_cli + " plan --map " + bt + " --queries " +
                          qfile + " --output json 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe)
    fail("cannot run " + cmd);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe))
    out += buf;
  Cli c;
  c.rc = pclose(pipe);
  if (const auto at = out.find("Maximum resident set size (kbytes):"); at != std::string::npos)
    c.peak_mb = std::atof(out.c_str() + at + 35) / 1024.0;
  if (const auto at = out.find("\"cost\":"); at != std::string::npos)
    c.cost = std::atof(out.c_str() + at + 7);
  if (const auto at = out.find("Elapsed (wall clock) time (h:mm:ss or m:ss):");
      at != std::string::npos) {
    const std::string t = out.substr(at + 45, out.find('\n', at) - at - 45);
    const auto colon = t.rfind(':');
    c.wall = std::atof(t.substr(0, colon).c_str()) * 60.0 + std::atof(t.c_str() + colon + 1);
  }
  if (c.rc != 0 || c.peak_mb < 0)
    std::printf("dsp plan failed (status %d):\n%s\n", c.rc, out.c_str());
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mine, gen = "build/bench/dsp_mine_gen", dsp_cli = "build/dsp", dir = "/tmp";
  double resolution = 0.2;
  int messages = 10;
  int check = 1;
  bool crossing = false;
  bool cli_every = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--mine")
      mine = argv[i + 1];
    else if (a == "--resolution")
      resolution = std::atof(argv[i + 1]);
    else if (a == "--messages")
      messages = std::atoi(argv[i + 1]);
    else if (a == "--gen")
      gen = argv[i + 1];
    else if (a == "--dsp")
      dsp_cli = argv[i + 1];
    else if (a == "--dir")
      dir = argv[i + 1];
    else if (a == "--check")
      check = std::atoi(argv[i + 1]);
    else if (a == "--cli-every")
      cli_every = std::atoi(argv[i + 1]) != 0;
    else if (a == "--crossing-bound")
      crossing = std::atoi(argv[i + 1]) != 0;
    else
      fail("unknown option " + a);
  }
  if (messages < 1)
    fail("--messages must be at least 1");
  if (mine.empty()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", resolution);
    mine = "build/mines/stream_" + std::string(buf);
  }
  if (!std::filesystem::exists(mine + ".bt")) {
    std::filesystem::create_directories(std::filesystem::path(mine).parent_path());
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", resolution);
    const std::string cmd = gen + " --resolution " + buf + " --out " + mine + " > /dev/null";
    std::printf("generating: %s\n", cmd.c_str());
    if (std::system(cmd.c_str()) != 0)
      fail("the generator failed");
  }
  const nlohmann::json j = nlohmann::json::parse(slurp(mine + ".json"));
  const auto& q = j.at("queries").at(0);
  const std::array<double, 3> start_m = q.at("start_m").get<std::array<double, 3>>();
  const std::array<double, 3> goal_m = q.at("goal_m").get<std::array<double, 3>>();
  const std::string last_bt = dir + "/ros_stream_last.bt";

  auto t_gen = Clock::now();
  const long gen_rss =
      write_stream(mine + ".bt", start_m, goal_m, messages, dir, last_bt, cli_every);
  std::printf(
      "mine %s.bt: %d messages written in %.1f s (untimed, child peak RSS %ld MB); start (%.2f, "
      "%.2f, %.2f) m, goal (%.2f, %.2f, %.2f) m\n",
      mine.c_str(), messages, seconds_since(t_gen), gen_rss, start_m[0], start_m[1], start_m[2],
      goal_m[0], goal_m[1], goal_m[2]);
  std::printf("before the stream: VmHWM %.1f MB, VmRSS %.1f MB\n", proc_status_mb("VmHWM"),
              proc_status_mb("VmRSS"));

  dsp::node::NodeParams node_params;
  node_params.crossing_bound = crossing;  // the node's crossing_bound parameter
  dsp::node::Replanner node{node_params};
  if (!node.on_start({start_m[0], start_m[1], start_m[2]}).accepted ||
      !node.on_goal({goal_m[0], goal_m[1], goal_m[2]}).accepted)
    fail("start or goal refused before the first map");

  std::printf("%3s %9s %22s %9s %9s %9s %9s %7s %11s %14s %11s %9s %8s %8s\n", "msg", "body_KB",
              "box (cells)", "lat_ms", "decode", "on_map", "replan", "follows", "expansions",
              "cost", "fresh_exp", "fresh_ms", "node_MB", "cli_MB");
  std::printf(
      "(fresh_exp, fresh_ms: a fresh planner on the same message, 0 with --check 0; node_MB: "
      "this process's peak RSS so far; cli_MB: `dsp plan`'s peak RSS on this message, with "
      "--cli-every 1)\n");
  double cli_max_mb = -1.0;
  int cli_max_at = 0;
  std::vector<double> latency;
  int followed = 0, mismatches = 0;
  double res = resolution;
  dsp::Cell start_cell{}, goal_cell{};
  for (int s = 1; s <= messages; ++s) {
    const std::string body = slurp(body_path(dir, s));  // the message arrives (untimed)
    const auto t0 = Clock::now();
    auto r = dsp::node::grid_from_octomap({"OcTree", res, true, body}, "message");
    if (!r.ok())
      fail(r.error());
    const double d = seconds_since(t0);
    const dsp::GridGeometry geo = r.value().geometry();
    const auto t1 = Clock::now();
    const dsp::node::Outcome o = node.on_map(std::move(r.value()));
    const double u = seconds_since(t1);
    const auto t2 = Clock::now();
    const dsp::node::Replan plan = node.replan();
    const double p = seconds_since(t2);
    const double total = seconds_since(t0);
    latency.push_back(total);
    const bool follows = o.accepted && plan.result.ok() && total < 1.0;
    followed += follows ? 1 : 0;
    if (!o.accepted || !plan.result.ok())
      std::printf("message %d: %s / %s\n", s, o.message.c_str(), plan.status.c_str());
    if (!o.message.empty())
      std::printf("message %d: node says: %s\n", s, o.message.c_str());
    start_cell = node.planner().start().value_or(dsp::Cell{});
    goal_cell = node.planner().goal().value_or(dsp::Cell{});
    Fresh f;
    if (check && plan.result.ok()) {
      f = fresh_plan(body, res, start_cell, goal_cell);
      if (!f.ok || std::abs(f.cost - plan.result.cost) > 1e-9 * f.cost) {
        ++mismatches;
        std::printf("message %d: COST MISMATCH node %.9f fresh %.9f\n", s, plan.result.cost,
                    f.cost);
      }
    }
    const double node_mb = proc_status_mb("VmHWM");
    double cli_mb_here = 0.0;
    if (cli_every && plan.result.ok()) {
      const Cli c = run_cli(dsp_cli, bt_path(dir, s), dir, start_cell, goal_cell);
      cli_mb_here = c.peak_mb;
      if (c.rc != 0 || std::abs(c.cost - plan.result.cost) > 1e-6 * c.cost) {
        ++mismatches;
        std::printf("message %d: dsp plan status %d, cost %.9f against the node's %.9f\n", s, c.rc,
                    c.cost, plan.result.cost);
      }
      if (c.peak_mb > cli_max_mb) {
        cli_max_mb = c.peak_mb;
        cli_max_at = s;
      }
    }
    std::printf(
        "%3d %9.1f %22s %9.1f %9.1f %9.1f %9.1f %7s %11llu %14.6f %11llu %9.1f %8.1f %8.1f\n", s,
        static_cast<double>(body.size()) / 1024.0, dsp::size_string(geo).c_str(), 1e3 * total,
        1e3 * d, 1e3 * u, 1e3 * p, follows ? "yes" : "NO",
        static_cast<unsigned long long>(plan.result.stats.expansions), plan.result.cost,
        f.expansions, 1e3 * f.seconds, node_mb, cli_mb_here);
    std::fflush(stdout);
  }
  const double node_hwm = proc_status_mb("VmHWM");
  const double node_rss = proc_status_mb("VmRSS");
  using dsp::bench::quantile;
  std::printf(
      "stream: %d/%d messages followed (< 1 s); latency median %.1f ms, max %.1f ms; cost "
      "mismatches %d%s\n",
      followed, messages, 1e3 * quantile(latency, 0.5),
      1e3 * *std::max_element(latency.begin(), latency.end()), mismatches,
      check || cli_every ? "" : " (not checked)");
  std::printf("node logic process after the stream: peak RSS (VmHWM) %.1f MB, VmRSS %.1f MB\n",
              node_hwm, node_rss);

  // `dsp plan` on the last message, the same start and goal.
  const Cli cli = run_cli(dsp_cli, last_bt, dir, start_cell, goal_cell);
  const double cli_mb = cli.peak_mb, cli_cost = cli.cost, cli_wall = cli.wall;
  const int rc = cli.rc;
  std::printf("dsp plan on the last message (%s): peak RSS %.1f MB, wall %.2f s, cost %.6f\n",
              last_bt.c_str(), cli_mb, cli_wall, cli_cost);
  std::printf("ratio node / dsp plan peak RSS: %.3f (target within 20%%: <= 1.2)\n",
              node_hwm / cli_mb);
  if (cli_every && cli_max_mb > 0.0)
    std::printf(
        "dsp plan's largest peak RSS over the messages: %.1f MB (message %d); ratio node / that: "
        "%.3f\n",
        cli_max_mb, cli_max_at, node_hwm / cli_max_mb);
  return mismatches == 0 && rc == 0 ? 0 : 1;
}
