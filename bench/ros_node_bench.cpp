// The ROS node's map-to-path latency (its target): an OctoMap message with a few changed
// voxels arrives; how long until the new path? Ours: the node's logic (decode the message body,
// Replanner::on_map = Planner::update_map, replan). The released node's approach: decode, build a
// new planner (set_map: graph and risk layer) and search from scratch. Same messages, same
// machine, one run; the costs of the two paths are checked equal.
//
//   dsp_ros_node_bench [--map octomap/freiburg1_360.bt] [--rounds 5] [--changed 5]
//
// The changed messages are made with liboctomap: the tree of the file, a few voxels on the
// current path (a third of the way along) set occupied, written back as a binary node stream.
#include <octomap/OcTree.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/planner.hpp"
#include "dsp_node/octomap_convert.hpp"
#include "dsp_node/replanner.hpp"
#include "quantile.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The node stream of a tree as a message carries it (no file header).
std::string message_body(octomap::OcTree& tree) {
  std::ostringstream out;
  tree.writeBinaryData(out);
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string map = "octomap/freiburg1_360.bt";
  int rounds = 5;
  int changed = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--map")) {
      map = argv[i + 1];
    } else if (!std::strcmp(argv[i], "--rounds")) {
      rounds = std::atoi(argv[i + 1]);
    } else if (!std::strcmp(argv[i], "--changed")) {
      changed = std::atoi(argv[i + 1]);
    }
  }
  const std::string path = std::string(DSP_TEST_DATA_DIR) + "/" + map;
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(path)) {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    return 1;
  }
  const double res = tree.getResolution();
  std::string body = message_body(tree);
  auto decode = [&](const std::string& b) {
    auto r = dsp::node::grid_from_octomap({"OcTree", res, true, b}, map);
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.error().c_str());
      std::exit(1);
    }
    return r.value();
  };
  const dsp::OccupancyGrid first = decode(body);
  const dsp::GridGeometry geo = first.geometry();
  std::printf("map %s: %s cells (%zu), message body %zu bytes\n", map.c_str(),
              dsp::size_string(geo).c_str(), first.size(), body.size());

  // A far-apart free pair with a path (deterministic).
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < first.size(); ++i) {
    if (first[i] == dsp::CellState::free) {
      free.push_back(i);
    }
  }
  std::mt19937 rng(14);
  std::uniform_int_distribution<std::size_t> pick(0, free.size() - 1);
  dsp::Cell start{}, goal{};
  double best = -1.0;
  {
    dsp::Planner probe;
    if (probe.set_map(first) != dsp::Status::ok) {
      return 1;
    }
    for (int k = 0; k < 12; ++k) {
      const dsp::Cell s = geo.cell(free[pick(rng)]);
      const dsp::Cell g = geo.cell(free[pick(rng)]);
      const double d = dsp::octile_distance(s.x - g.x, s.y - g.y, s.z - g.z);
      const auto t0 = Clock::now();  // probes longer than 20 s are skipped
      if (d > best && probe.plan(s, g, [&] { return seconds_since(t0) > 20.0; }).ok()) {
        best = d;
        start = s;
        goal = g;
      }
    }
  }
  if (best < 0) {
    std::fprintf(stderr, "no pair with a path\n");
    return 1;
  }
  std::printf("query %s -> %s (octile %.0f cells)\n", dsp::to_string(start, true).c_str(),
              dsp::to_string(goal, true).c_str(), best);

  // Ours: the node's logic, warm (it has planned on the first message).
  dsp::node::Replanner node{dsp::node::NodeParams{}};
  if (!node.on_map(first).accepted || !node.on_start(geo.to_world(start)).accepted ||
      !node.on_goal(geo.to_world(goal)).accepted) {
    return 1;
  }
  dsp::node::Replan current = node.replan();
  if (!current.result.ok()) {
    std::fprintf(stderr, "first plan: %s\n", current.status.c_str());
    return 1;
  }

  std::vector<double> ours, ours_decode, ours_update, ours_plan, theirs, theirs_build, theirs_plan;
  int mismatches = 0;
  for (int round = 0; round < rounds; ++round) {
    // A few voxels on the path, a third of the way along, become occupied in the tree.
    const auto& cells = current.result.cells;
    const std::size_t at = cells.size() / 3 + static_cast<std::size_t>(round) * 3;
    int n = 0;
    for (std::size_t i = at; i < cells.size() - 1 && n < changed; ++i, ++n) {
      const dsp::Point w = geo.to_world(cells[i]);
      octomap::OcTreeNode* leaf =
          tree.updateNode(octomap::point3d(static_cast<float>(w.x), static_cast<float>(w.y),
                                           static_cast<float>(w.z)),
                          true);
      leaf->setLogOdds(tree.getClampingThresMaxLog());
    }
    tree.updateInnerOccupancy();
    body = message_body(tree);

    auto t0 = Clock::now();
    dsp::OccupancyGrid grid = decode(body);
    const double d = seconds_since(t0);
    // (Not timed: how many cells the message changed.)
    std::size_t differ = 0;
    if (grid.geometry() == node.planner().grid().geometry()) {
      for (std::size_t i = 0; i < grid.size(); ++i) {
        differ += grid[i] != node.planner().grid()[i] ? 1 : 0;
      }
    }
    auto t1 = Clock::now();
    const dsp::node::Outcome o = node.on_map(std::move(grid));
    const double u = seconds_since(t1);
    auto t2 = Clock::now();
    current = node.replan();
    const double p = seconds_since(t2);
    ours.push_back(d + u + p);
    ours_decode.push_back(d);
    ours_update.push_back(u);
    ours_plan.push_back(p);
    if (!o.accepted || !current.result.ok()) {
      std::fprintf(stderr, "round %d: %s %s\n", round, o.message.c_str(), current.status.c_str());
      return 1;
    }

    // The released node's approach: decode, rebuild, plan from scratch.
    auto r0 = Clock::now();
    dsp::OccupancyGrid grid2 = decode(body);
    auto r1 = Clock::now();
    dsp::Planner fresh;
    if (fresh.set_map(std::move(grid2), dsp::node::cost_params(dsp::node::NodeParams{})) !=
        dsp::Status::ok) {
      return 1;
    }
    const double b = seconds_since(r1);
    auto r2 = Clock::now();
    const dsp::PlanResult f = fresh.plan(start, goal);
    theirs_plan.push_back(seconds_since(r2));
    theirs_build.push_back(b);
    theirs.push_back(seconds_since(r0));
    if (!f.ok() || std::abs(f.cost - current.result.cost) > 1e-9 * f.cost) {
      ++mismatches;
    }
    std::printf(
        "round %d: %d voxels changed (%zu cells differ); ours %.1f ms (decode %.1f, update_map "
        "%.1f, replan %.1f, "
        "%llu expansions); rebuild %.1f ms (decode %.1f, set_map %.1f, plan %.1f, %llu "
        "expansions); cost %.6f vs %.6f\n",
        round + 1, n, differ, 1e3 * ours.back(), 1e3 * d, 1e3 * u, 1e3 * p,
        static_cast<unsigned long long>(current.result.stats.expansions), 1e3 * theirs.back(),
        1e3 * (theirs.back() - b - theirs_plan.back()), 1e3 * b, 1e3 * theirs_plan.back(),
        static_cast<unsigned long long>(f.stats.expansions), current.result.cost, f.cost);
  }
  using dsp::bench::quantile;
  const double mo = quantile(ours, 0.5);
  const double mt = quantile(theirs, 0.5);
  std::printf(
      "median over %d rounds: ours %.1f ms (decode %.1f, update_map %.1f, replan %.1f); "
      "rebuild %.1f ms (set_map %.1f, plan %.1f); ratio %.3f (target <= 0.1); cost "
      "mismatches %d\n",
      rounds, 1e3 * mo, 1e3 * quantile(ours_decode, 0.5), 1e3 * quantile(ours_update, 0.5),
      1e3 * quantile(ours_plan, 0.5), 1e3 * mt, 1e3 * quantile(theirs_build, 0.5),
      1e3 * quantile(theirs_plan, 0.5), mo / mt, mismatches);
  return mismatches == 0 ? 0 : 1;
}
