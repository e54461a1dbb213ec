// The ROS node's logic without ROS (ros/dsp/include/dsp_node): parameters, map conversion from
// message fields, the Replanner's incremental contract and the worker thread. Oracles: a fresh
// dsp::Planner on the same map, and the OccupancyGrid thresholds written out independently.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <future>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/planner.hpp"
#include "dsp_node/map_convert.hpp"
#include "dsp_node/node.hpp"
#include "dsp_node/octomap_convert.hpp"
#include "dsp_node/params.hpp"
#include "dsp_node/replanner.hpp"
#include "dsp_node/worker.hpp"

namespace dsp::node {
namespace {

const std::string kDepot = std::string(DSP_TEST_DATA_DIR) + "/rosmap/depot.yaml";

OccupancyGrid depot() {
  auto r = io::read_ros_map(kDepot);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.value();
}

/// The map as nav_msgs/OccupancyGrid values: occupied 100, free 0, unknown -1.
std::vector<std::int8_t> message_values(const OccupancyGrid& g) {
  std::vector<std::int8_t> v(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    v[i] = g[i] == CellState::occupied ? 100 : g[i] == CellState::free ? 0 : -1;
  }
  return v;
}

OccupancyGridFields fields_of(const OccupancyGrid& g, const std::vector<std::int8_t>& values) {
  OccupancyGridFields f;
  f.width = static_cast<std::uint32_t>(g.geometry().size_x);
  f.height = static_cast<std::uint32_t>(g.geometry().size_y);
  f.resolution = g.geometry().resolution_m;
  f.origin_x = g.geometry().origin_m.x;
  f.origin_y = g.geometry().origin_m.y;
  f.origin_z = g.geometry().origin_m.z;
  f.data = values;
  return f;
}

Point centre(const OccupancyGrid& g, const Cell& c) {
  return g.geometry().to_world(c);
}

/// The free cell nearest to `want` (by scanning outwards), whose whole risk window is free.
Cell free_cell_near(const OccupancyGrid& g, Cell want) {
  const GridGeometry& geo = g.geometry();
  for (int d = 0; d < geo.size_x + geo.size_y; ++d) {
    for (int dy = -d; dy <= d; ++dy) {
      for (int dx = -d; dx <= d; ++dx) {
        const Cell c{want.x + dx, want.y + dy, 0};
        if (!geo.contains(c)) {
          continue;
        }
        bool clear = true;
        for (int ey = -3; ey <= 3 && clear; ++ey) {
          for (int ex = -3; ex <= 3 && clear; ++ex) {
            const Cell e{c.x + ex, c.y + ey, 0};
            clear = geo.contains(e) && g.at(e) == CellState::free;
          }
        }
        if (clear) {
          return c;
        }
      }
    }
  }
  ADD_FAILURE() << "no free cell";
  return want;
}

PlanResult fresh_plan(const OccupancyGrid& g, const Cell& s, const Cell& t,
                      const CostParams& params = {}) {
  Planner p;
  EXPECT_EQ(p.set_map(g, params), Status::ok);
  return p.plan(s, t);
}

/// Sum of the move costs along `cells` under a fresh planner's cost model on `g` (independent of
/// the path's own cost field); +infinity when a cell is occupied or a step is not a neighbour.
double path_cost_on(const OccupancyGrid& g, const std::vector<Cell>& cells) {
  Planner p;
  EXPECT_EQ(p.set_map(g), Status::ok);
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < cells.size(); ++i) {
    const Cell a = cells[i];
    const Cell b = cells[i + 1];
    const int dx = std::abs(a.x - b.x);
    const int dy = std::abs(a.y - b.y);
    if (dx > 1 || dy > 1 || dx + dy == 0 || g.at(a) == CellState::occupied ||
        g.at(b) == CellState::occupied) {
      return INFINITY;
    }
    if (dx + dy == 2 && (g.at({a.x, b.y, 0}) == CellState::occupied ||
                         g.at({b.x, a.y, 0}) == CellState::occupied)) {
      return INFINITY;
    }
    sum += std::sqrt(static_cast<double>(dx + dy)) * (p.cell_cost(a) + p.cell_cost(b)) / 2.0;
  }
  return sum;
}

void expect_same_cost(double a, double b) {
  EXPECT_NEAR(a, b, 1e-9 * std::max(1.0, b));
}

// ---- parameters --------------------------------------------------------------------------------

TEST(NodeParams, DefaultsAreTheReleasedNodes) {
  const NodeParams p;
  EXPECT_EQ(p.map_topic, "octomap_full");
  EXPECT_TRUE(p.use_3d);
  EXPECT_EQ(p.risk, 2);
  EXPECT_EQ(p.unknown_value, 10000.0);
  EXPECT_EQ(p.lower_thresh, 59);
  EXPECT_EQ(p.upper_thresh, 60);
  EXPECT_EQ(p.update_rate_s, 1.0);
  EXPECT_FALSE(p.use_gazebo_odom);
  EXPECT_EQ(p.odom_frame_id, "odom");
  EXPECT_EQ(p.base_link_frame, "base_link");
  EXPECT_FALSE(p.validate().has_value());
  const CostParams c = cost_params(p);
  EXPECT_EQ(c.unknown_cost, 10000.0);
  EXPECT_EQ(c.risk_radius_cells, 2);
  EXPECT_EQ(c.free_cost, 1.0);
  EXPECT_EQ(c.validate(), Status::ok);
}

TEST(NodeParams, ValidateNamesTheBadParameter) {
  struct Case {
    void (*change)(NodeParams&);
    const char* name;
  };
  const Case cases[] = {
      {[](NodeParams& p) { p.risk = -1; }, "risk"},
      {[](NodeParams& p) { p.risk = 65; }, "risk"},
      {[](NodeParams& p) { p.unknown_value = 0.5; }, "unknown_value"},
      {[](NodeParams& p) { p.free_cost = 0.0; }, "free_cost"},
      {[](NodeParams& p) { p.free_cost = NAN; }, "free_cost"},
      {[](NodeParams& p) { p.lower_thresh = 80; }, "lower_thresh"},
      {[](NodeParams& p) { p.upper_thresh = 101; }, "upper_thresh"},
      {[](NodeParams& p) { p.update_rate_s = -1.0; }, "update_rate"},
      {[](NodeParams& p) { p.risk_formula = "other"; }, "risk_formula"},
      {[](NodeParams& p) { p.max_memory_mb = -2.0; }, "max_memory_mb"},
      {[](NodeParams& p) { p.map_topic.clear(); }, "map_topic"},
      {[](NodeParams& p) { p.robot_radius = -0.1; }, "robot_radius"},
      {[](NodeParams& p) { p.robot_radius = NAN; }, "robot_radius"},
  };
  for (const Case& c : cases) {
    NodeParams p;
    c.change(p);
    const auto error = p.validate();
    ASSERT_TRUE(error.has_value()) << c.name;
    EXPECT_NE(error->find(c.name), std::string::npos) << *error;
    // A valid parameter set makes a valid cost model (what the Replanner relies on).
  }
  NodeParams paper;
  paper.risk_formula = "paper";
  EXPECT_FALSE(paper.validate().has_value());
  EXPECT_EQ(cost_params(paper).risk_formula, RiskFormula::paper);
}

// ---- map conversion ----------------------------------------------------------------------------

TEST(MapConvert, ClassifiesEveryValueAsTheIssueDefines) {
  for (const Thresholds t : {Thresholds{59, 60}, Thresholds{25, 65}, Thresholds{0, 100}}) {
    for (int v = -128; v <= 127; ++v) {
      const CellState want = v > t.upper               ? CellState::occupied
                             : (0 <= v && v < t.lower) ? CellState::free
                                                       : CellState::unknown;
      EXPECT_EQ(classify(static_cast<std::int8_t>(v), t), want) << v;
    }
  }
  EXPECT_EQ(classify(-1, {}), CellState::unknown);
  EXPECT_EQ(classify(59, {}), CellState::unknown);
  EXPECT_EQ(classify(60, {}), CellState::unknown);
  EXPECT_EQ(classify(61, {}), CellState::occupied);
  EXPECT_EQ(classify(58, {}), CellState::free);
}

TEST(MapConvert, ShippedMapRoundTripsThroughMessageValues) {
  for (const char* name : {"/rosmap/depot.yaml", "/rosmap/turtlebot3_world.yaml"}) {
    auto read = io::read_ros_map(std::string(DSP_TEST_DATA_DIR) + name);
    ASSERT_TRUE(read.ok()) << read.error();
    const OccupancyGrid& g = read.value();
    const std::vector<std::int8_t> values = message_values(g);
    auto converted = grid_from_occupancy(fields_of(g, values), {}, "test");
    ASSERT_TRUE(converted.ok()) << converted.error();
    EXPECT_EQ(converted.value(), g) << name;
  }
}

TEST(MapConvert, BadMessagesFailWithAReason) {
  const std::vector<std::int8_t> values(12, 0);
  OccupancyGridFields f;
  f.width = 4;
  f.height = 3;
  f.resolution = 0.1;
  f.data = values;
  ASSERT_TRUE(grid_from_occupancy(f, {}, "m").ok());

  auto expect_error = [](const OccupancyGridFields& bad, const std::string& words) {
    auto r = grid_from_occupancy(bad, {}, "grid seq 7");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("grid seq 7"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(words), std::string::npos) << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos);
  };
  OccupancyGridFields b = f;
  b.height = 4;
  expect_error(b, "12 values");
  b = f;
  b.width = 0;
  expect_error(b, "empty");
  b = f;
  b.resolution = 0.0;
  expect_error(b, "resolution");
  b = f;
  b.resolution = NAN;
  expect_error(b, "resolution");
  b = f;
  b.qz = std::sin(0.25);
  b.qw = std::cos(0.25);
  expect_error(b, "rotation");
  b = f;
  b.origin_x = INFINITY;
  expect_error(b, "origin");
  auto limited = grid_from_occupancy(f, {}, "m", 11);
  EXPECT_FALSE(limited.ok());
}

/// A .bt file split as octomap_server would send it: id, resolution and the node stream after
/// the header's `data` line.
struct BtMessage {
  std::string bytes;
  std::string id;
  double resolution = 0.0;
  std::string_view data;
};

BtMessage bt_message(const std::string& path) {
  BtMessage m;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  m.bytes = ss.str();
  std::istringstream header(m.bytes);
  std::string line;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "id") {
      words >> m.id;
    } else if (key == "res") {
      words >> m.resolution;
    } else if (key == "data") {
      m.data = std::string_view(m.bytes).substr(static_cast<std::size_t>(header.tellg()));
      break;
    }
  }
  return m;
}

TEST(MapConvert, OctomapMessageGivesTheFilesGrid) {
  const std::string path = std::string(DSP_TEST_DATA_DIR) + "/octomap/geb079.bt";
  const BtMessage m = bt_message(path);
  ASSERT_FALSE(m.data.empty());
  auto from_file = io::read_octomap(path);
  ASSERT_TRUE(from_file.ok()) << from_file.error();
  auto from_message = grid_from_octomap({m.id, m.resolution, true, m.data}, "octomap_full");
  ASSERT_TRUE(from_message.ok()) << from_message.error();
  EXPECT_EQ(from_message.value(), from_file.value());

  auto truncated =
      grid_from_octomap({m.id, m.resolution, true, m.data.substr(0, m.data.size() / 2)}, "seq 4");
  ASSERT_FALSE(truncated.ok());
  EXPECT_EQ(truncated.error().rfind("seq 4", 0), 0u) << truncated.error();
  auto too_big = grid_from_octomap({m.id, m.resolution, true, m.data}, "seq 5", 1000);
  EXPECT_FALSE(too_big.ok());
}

// ---- the replanner -----------------------------------------------------------------------------

struct DepotQuery {
  OccupancyGrid grid = depot();
  Cell start = free_cell_near(grid, {20, 20, 0});
  Cell goal = free_cell_near(grid, {580, 280, 0});
};

TEST(Replanner, PlansLikeAFreshPlannerAndRepairsAfterAnObstacle) {
  DepotQuery q;
  Replanner r{NodeParams{}};
  EXPECT_EQ(r.replan().result.status, Status::no_map);

  // A goal before the first map is kept and applied to it.
  const Outcome early = r.on_goal(centre(q.grid, q.goal));
  EXPECT_TRUE(early.accepted);
  EXPECT_NE(early.message.find("kept"), std::string::npos);
  ASSERT_TRUE(r.on_map(q.grid).accepted);
  EXPECT_EQ(r.replan().result.status, Status::no_start);
  ASSERT_TRUE(r.on_start(centre(q.grid, q.start)).accepted);

  const Replan first = r.replan();
  ASSERT_EQ(first.result.status, Status::ok) << first.status;
  EXPECT_TRUE(first.changed);
  const PlanResult oracle = fresh_plan(q.grid, q.start, q.goal);
  ASSERT_TRUE(oracle.ok());
  expect_same_cost(first.result.cost, oracle.cost);
  expect_same_cost(path_cost_on(q.grid, first.result.cells), oracle.cost);
  EXPECT_EQ(first.result.cells.front(), q.start);
  EXPECT_EQ(first.result.cells.back(), q.goal);
  EXPECT_NE(first.status.find("ok"), std::string::npos);

  // Nothing changed: nothing to publish.
  const Replan again = r.replan();
  EXPECT_FALSE(again.changed);
  EXPECT_EQ(again.result.cells, first.result.cells);

  // A wall of 7 x 7 occupied cells around the middle of the path.
  OccupancyGrid changed = q.grid;
  const Cell mid = first.result.cells[first.result.cells.size() / 2];
  for (int dy = -3; dy <= 3; ++dy) {
    for (int dx = -3; dx <= 3; ++dx) {
      changed.set({mid.x + dx, mid.y + dy, 0}, CellState::occupied);
    }
  }
  ASSERT_TRUE(r.on_map(changed).accepted);
  const Replan after = r.replan();
  ASSERT_EQ(after.result.status, Status::ok);
  EXPECT_TRUE(after.changed);
  for (const Cell& c : after.result.cells) {
    EXPECT_NE(changed.at(c), CellState::occupied);
  }
  const PlanResult oracle2 = fresh_plan(changed, q.start, q.goal);
  ASSERT_TRUE(oracle2.ok());
  expect_same_cost(after.result.cost, oracle2.cost);
  expect_same_cost(path_cost_on(changed, after.result.cells), oracle2.cost);
  EXPECT_NE(after.result.cells, first.result.cells);  // (an equal-cost detour may exist)
  EXPECT_EQ(r.maps_applied(), 2u);
  EXPECT_EQ(r.rebuilds(), 0u);
  // The update was a repair, not a search from scratch.
  EXPECT_LT(after.result.stats.expansions, first.result.stats.expansions);
}

/// A wall across a 21 x 21 room (0.1 m cells) at x = 10 with a door of 5 cells from y = 10.
OccupancyGrid room_with_door() {
  GridGeometry g;
  g.size_x = 21;
  g.size_y = 21;
  g.resolution_m = 0.1;
  OccupancyGrid grid(g, CellState::free);
  for (std::int32_t y = 0; y < 21; ++y) {
    if (y < 10 || y >= 15)
      grid.set({10, y, 0}, CellState::occupied);
  }
  return grid;
}

TEST(Replanner, TheRobotRadiusBlocksTheDoorOrNotAndAnEndInItIsReported) {
  const OccupancyGrid grid = room_with_door();
  NodeParams params;
  params.risk = 0;
  params.robot_radius = 0.2;
  EXPECT_EQ(cost_params(params).robot_radius_m, 0.2);
  {
    Replanner r{params};
    ASSERT_TRUE(r.on_map(grid).accepted);
    ASSERT_TRUE(r.on_start(centre(grid, {2, 12, 0})).accepted);
    ASSERT_TRUE(r.on_goal(centre(grid, {18, 12, 0})).accepted);
    const Replan through = r.replan();
    ASSERT_EQ(through.result.status, Status::ok) << through.status;  // the door's middle cell
  }
  params.robot_radius = 0.3;  // closes the door
  {
    Replanner r{params};
    ASSERT_TRUE(r.on_map(grid).accepted);
    ASSERT_TRUE(r.on_start(centre(grid, {2, 12, 0})).accepted);
    ASSERT_TRUE(r.on_goal(centre(grid, {18, 12, 0})).accepted);
    EXPECT_EQ(r.replan().result.status, Status::no_path);
    // A start 0.2 m from the wall: its own status, no path, and how far the wall is.
    ASSERT_TRUE(r.on_start(centre(grid, {8, 3, 0})).accepted);
    const Replan near = r.replan();
    EXPECT_EQ(near.result.status, Status::start_in_clearance);
    EXPECT_TRUE(near.result.cells.empty());
    EXPECT_NE(near.status.find("start_in_clearance"), std::string::npos) << near.status;
    EXPECT_NE(near.status.find("0.2 m from the nearest obstacle"), std::string::npos)
        << near.status;
  }
  params.robot_radius = 6.5;  // 65 cells of this map: refused, saying why
  Replanner r{params};
  const Outcome refused = r.on_map(grid);
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.message.find("robot_radius"), std::string::npos) << refused.message;
}

TEST(Replanner, BadInputIsRejectedAndChangesNothing) {
  DepotQuery q;
  Replanner r{NodeParams{}};
  ASSERT_TRUE(r.on_map(q.grid).accepted);
  ASSERT_TRUE(r.on_start(centre(q.grid, q.start)).accepted);
  ASSERT_TRUE(r.on_goal(centre(q.grid, q.goal)).accepted);
  const Replan before = r.replan();
  ASSERT_TRUE(before.result.ok());

  const Outcome outside = r.on_goal({-1e7, 3.0, 0.0});  // too far to grow the map to
  EXPECT_FALSE(outside.accepted);
  EXPECT_NE(outside.message.find("outside"), std::string::npos) << outside.message;
  Cell wall{};
  for (std::size_t i = 0; i < q.grid.size(); ++i) {
    if (q.grid[i] == CellState::occupied) {
      wall = q.grid.geometry().cell(i);
      break;
    }
  }
  const Outcome occupied = r.on_goal(centre(q.grid, wall));
  EXPECT_FALSE(occupied.accepted);
  EXPECT_NE(occupied.message.find("occupied"), std::string::npos) << occupied.message;
  const Outcome start_outside = r.on_start({1e6, 0.0, 0.0});
  EXPECT_FALSE(start_outside.accepted);
  EXPECT_NE(start_outside.message.find("outside"), std::string::npos);
  EXPECT_FALSE(r.on_goal({NAN, 0.0, 0.0}).accepted);

  const Replan after = r.replan();
  ASSERT_TRUE(after.result.ok());
  EXPECT_FALSE(after.changed);
  EXPECT_EQ(after.result.cells, before.result.cells);
}

TEST(Replanner, AGoalPastTheMapGrowsItAndLaterMapsKeepIt) {
  DepotQuery q;
  Replanner r{NodeParams{}};
  const CostParams params = cost_params(NodeParams{});
  ASSERT_TRUE(r.on_map(q.grid).accepted);
  ASSERT_TRUE(r.on_start(centre(q.grid, q.start)).accepted);
  const GridGeometry& g = q.grid.geometry();
  // 4 m past the map's west edge and 3 m past its north edge.
  const Point past{g.origin_m.x - 4.0, g.origin_m.y + g.size_y * g.resolution_m + 3.0, 0.0};
  const Outcome o = r.on_goal(past);
  ASSERT_TRUE(o.accepted) << o.message;
  EXPECT_NE(o.message.find("grown with unknown cells"), std::string::npos) << o.message;
  const OccupancyGrid grown = r.planner().grid();
  ASSERT_TRUE(grown.geometry().to_cell(past).has_value());
  EXPECT_EQ(grown.count(CellState::free), q.grid.count(CellState::free));
  EXPECT_EQ(grown.count(CellState::occupied), q.grid.count(CellState::occupied));
  const Replan first = r.replan();
  const Cell start = *grown.geometry().to_cell(centre(q.grid, q.start));
  const Cell goal = *grown.geometry().to_cell(past);
  const PlanResult oracle = fresh_plan(grown, start, goal, params);
  ASSERT_EQ(first.result.status, oracle.status) << first.status;
  if (oracle.ok()) {
    expect_same_cost(first.result.cost, oracle.cost);
    EXPECT_EQ(first.result.cells.back(), goal);
  }
  // The next map is the original box again: it is grown to hold the goal, which stays.
  const Outcome again = r.on_map(q.grid);
  ASSERT_TRUE(again.accepted) << again.message;
  EXPECT_EQ(r.planner().grid().geometry(), grown.geometry());
  EXPECT_EQ(r.planner().goal(), std::optional<Cell>(goal));
  const Replan second = r.replan();
  ASSERT_EQ(second.result.status, oracle.status) << second.status;
  if (oracle.ok()) {
    expect_same_cost(second.result.cost, oracle.cost);
  }
  // path_between() grows the map for its points too.
  const Point east{g.origin_m.x + g.size_x * g.resolution_m + 2.0, g.origin_m.y + 1.0, 0.0};
  const PlanResult between = r.path_between(centre(q.grid, q.start), east);
  const GridGeometry& now = r.planner().grid().geometry();
  ASSERT_TRUE(now.to_cell(east).has_value());
  const PlanResult oracle2 = fresh_plan(r.planner().grid(), *now.to_cell(centre(q.grid, q.start)),
                                        *now.to_cell(east), params);
  ASSERT_EQ(between.status, oracle2.status);
  if (oracle2.ok()) {
    expect_same_cost(between.cost, oracle2.cost);
  }
}

TEST(Replanner, TheCrossingBoundParameterReachesThePlannerAndKeepsCosts) {
  DepotQuery q;
  NodeParams with;
  with.crossing_bound = true;
  Replanner a{with};
  Replanner b{NodeParams{}};
  for (Replanner* r : {&a, &b}) {
    ASSERT_TRUE(r->on_map(q.grid).accepted);
    ASSERT_TRUE(r->on_start(centre(q.grid, q.start)).accepted);
    ASSERT_TRUE(r->on_goal(centre(q.grid, q.goal)).accepted);
  }
  EXPECT_TRUE(a.planner().crossing_bound());
  EXPECT_FALSE(b.planner().crossing_bound());
  const Replan pa = a.replan(), pb = b.replan();
  ASSERT_TRUE(pa.result.ok() && pb.result.ok());
  expect_same_cost(pa.result.cost, pb.result.cost);
}

TEST(Replanner, AnotherResolutionRebuildsAndSaysSo) {
  DepotQuery q;
  Replanner r{NodeParams{}};
  ASSERT_TRUE(r.on_map(q.grid).accepted);
  const Point s = centre(q.grid, q.start);
  const Point t = centre(q.grid, q.goal);
  ASSERT_TRUE(r.on_start(s).accepted);
  ASSERT_TRUE(r.on_goal(t).accepted);
  ASSERT_TRUE(r.replan().result.ok());

  // Half the resolution: every 2 x 2 block becomes one cell, occupied if any of its cells is.
  const GridGeometry& g = q.grid.geometry();
  GridGeometry coarse = g;
  coarse.size_x = g.size_x / 2;
  coarse.size_y = g.size_y / 2;
  coarse.resolution_m = 2 * g.resolution_m;
  OccupancyGrid c(coarse, CellState::free);
  for (int y = 0; y < coarse.size_y; ++y) {
    for (int x = 0; x < coarse.size_x; ++x) {
      for (int k = 0; k < 4; ++k) {
        if (q.grid.at({2 * x + k % 2, 2 * y + k / 2, 0}) == CellState::occupied) {
          c.set({x, y, 0}, CellState::occupied);
        }
      }
    }
  }
  const Outcome o = r.on_map(c);
  EXPECT_TRUE(o.accepted);
  EXPECT_NE(o.message.find("rebuilt"), std::string::npos) << o.message;
  EXPECT_EQ(r.rebuilds(), 1u);
  const Replan after = r.replan();
  ASSERT_TRUE(after.result.ok()) << after.status;
  const PlanResult oracle = fresh_plan(c, *coarse.to_cell(s), *coarse.to_cell(t));
  expect_same_cost(after.result.cost, oracle.cost);
}

TEST(Replanner, RefusesAMapAboveMaxMemory) {
  DepotQuery q;
  NodeParams p;
  p.max_memory_mb = 0.1;
  Replanner r{p};
  const Outcome o = r.on_map(q.grid);
  EXPECT_FALSE(o.accepted);
  EXPECT_NE(o.message.find("max_memory_mb"), std::string::npos) << o.message;
  EXPECT_FALSE(r.planner().has_map());
}

TEST(Replanner, PathBetweenIsAFreshPlanAndKeepsTheNodesQuery) {
  DepotQuery q;
  Replanner r{NodeParams{}};
  ASSERT_TRUE(r.on_map(q.grid).accepted);
  EXPECT_EQ(r.path_between(centre(q.grid, q.start), {-1e7, 0.0, 0.0}).status,  // too far
            Status::goal_out_of_map);
  // Before the node has a goal: the query must not become the node's goal.
  const Cell other = free_cell_near(q.grid, {300, 40, 0});
  const PlanResult between = r.path_between(centre(q.grid, q.start), centre(q.grid, other));
  ASSERT_TRUE(between.ok());
  expect_same_cost(between.cost, fresh_plan(q.grid, q.start, other).cost);
  EXPECT_EQ(r.replan().result.status, Status::no_goal);

  ASSERT_TRUE(r.on_start(centre(q.grid, q.start)).accepted);
  ASSERT_TRUE(r.on_goal(centre(q.grid, q.goal)).accepted);
  const Replan own = r.replan();
  ASSERT_TRUE(own.result.ok());
  const PlanResult again = r.path_between(centre(q.grid, other), centre(q.grid, q.start));
  ASSERT_TRUE(again.ok());
  expect_same_cost(again.cost, fresh_plan(q.grid, other, q.start).cost);
  const Replan after = r.replan();
  ASSERT_TRUE(after.result.ok());
  expect_same_cost(after.result.cost, own.result.cost);
  EXPECT_EQ(after.result.cells.front(), q.start);
  EXPECT_EQ(after.result.cells.back(), q.goal);
}

// ---- the worker thread -------------------------------------------------------------------------

struct Recorder {
  std::mutex mutex;
  std::vector<PlanResult> paths;
  std::vector<std::string> statuses;
  std::vector<std::string> logs;
  std::thread::id thread;

  WorkerCallbacks callbacks() {
    WorkerCallbacks cb;
    cb.on_path = [this](const PlanResult& r) {
      std::lock_guard lock(mutex);
      paths.push_back(r);
      thread = std::this_thread::get_id();
    };
    cb.on_status = [this](const std::string& s) {
      std::lock_guard lock(mutex);
      statuses.push_back(s);
    };
    cb.log = [this](LogLevel, const std::string& s) {
      std::lock_guard lock(mutex);
      logs.push_back(s);
    };
    return cb;
  }
};

TEST(ReplanWorker, ANewerMapSupersedesOneWaitingAndPlansOffTheCallerThread) {
  DepotQuery q;
  OccupancyGrid blocked = q.grid;  // the last map: a wall across the straight line
  const PlanResult plain = fresh_plan(q.grid, q.start, q.goal);
  ASSERT_TRUE(plain.ok());
  const Cell mid = plain.cells[plain.cells.size() / 2];
  for (int dy = -4; dy <= 4; ++dy) {
    for (int dx = -4; dx <= 4; ++dx) {
      blocked.set({mid.x + dx, mid.y + dy, 0}, CellState::occupied);
    }
  }

  Recorder rec;
  std::atomic<int> decoded{0};
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  {
    ReplanWorker w(NodeParams{}, rec.callbacks());
    w.post_start(centre(q.grid, q.start));
    w.post_goal(centre(q.grid, q.goal));
    // The first map's decoder holds the worker until the others are posted.
    std::promise<void> first_started;
    w.post_map([&, grid = q.grid]() -> io::Result<OccupancyGrid> {
      first_started.set_value();
      released.wait();
      ++decoded;
      return grid;
    });
    first_started.get_future().wait();
    for (int i = 0; i < 3; ++i) {
      w.post_map([&, grid = q.grid]() -> io::Result<OccupancyGrid> {
        ++decoded;
        ADD_FAILURE() << "a superseded map was decoded";
        return grid;
      });
    }
    w.post_map([&, grid = blocked]() -> io::Result<OccupancyGrid> {
      ++decoded;
      return grid;
    });
    release.set_value();
    ASSERT_TRUE(w.wait_idle(60.0));
    const WorkerStats st = w.stats();
    EXPECT_EQ(st.maps_posted, 5u);
    EXPECT_EQ(st.maps_superseded, 3u);
    EXPECT_EQ(st.maps_applied, 2u);
    EXPECT_EQ(decoded.load(), 2);
  }
  std::lock_guard lock(rec.mutex);
  ASSERT_FALSE(rec.paths.empty());
  EXPECT_NE(rec.thread, std::this_thread::get_id());
  const PlanResult oracle = fresh_plan(blocked, q.start, q.goal);
  ASSERT_TRUE(oracle.ok());
  expect_same_cost(rec.paths.back().cost, oracle.cost);
  ASSERT_FALSE(rec.statuses.empty());
  EXPECT_EQ(rec.statuses.back().rfind("ok", 0), 0u) << rec.statuses.back();
}

TEST(ReplanWorker, SmoothsEachChangedPathOnItsMap) {
  DepotQuery q;
  for (const char* kind : {"polyline", "curve", "none"}) {
    NodeParams p;
    p.smooth = kind;
    std::mutex mutex;
    std::vector<SmoothResult> smoothed;
    Recorder rec;
    WorkerCallbacks cb = rec.callbacks();
    cb.on_smoothed = [&](const SmoothResult& r) {
      std::lock_guard lock(mutex);
      smoothed.push_back(r);
    };
    ReplanWorker w(p, cb);
    w.post_map([grid = q.grid]() -> io::Result<OccupancyGrid> { return grid; });
    w.post_start(centre(q.grid, q.start));
    w.post_goal(centre(q.grid, q.goal));
    ASSERT_TRUE(w.wait_idle(60.0));
    std::lock_guard lock(mutex);
    if (std::string(kind) == "none") {
      EXPECT_TRUE(smoothed.empty());
      continue;
    }
    // One per published path: the map and start may be handled before the goal arrives, and
    // the first replan (no goal yet) publishes "no path" too, smoothed to nothing.
    std::lock_guard rec_lock(rec.mutex);
    ASSERT_EQ(smoothed.size(), rec.paths.size()) << kind;
    ASSERT_TRUE(rec.paths.back().ok());
    const SmoothResult& r = smoothed.back();
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    EXPECT_EQ(r.kind, std::string(kind) == "curve" ? SmoothKind::curve : SmoothKind::polyline);
    EXPECT_LE(r.cost, r.input_cost * (1 + 1e-12));
    expect_same_cost(r.input_cost, rec.paths.back().cost);
    EXPECT_LT(r.length_cells, r.input_length_cells);
  }
  NodeParams bad;
  bad.smooth = "spline";
  ASSERT_TRUE(bad.validate().has_value());
  EXPECT_NE(bad.validate()->find("smooth"), std::string::npos);
}

TEST(ReplanWorker, BadMapsAreLoggedAndChangeNothing) {
  DepotQuery q;
  Recorder rec;
  ReplanWorker w(NodeParams{}, rec.callbacks());
  w.post_map([grid = q.grid]() -> io::Result<OccupancyGrid> { return grid; });
  w.post_start(centre(q.grid, q.start));
  w.post_goal(centre(q.grid, q.goal));
  ASSERT_TRUE(w.wait_idle(60.0));
  std::size_t published = 0;
  {
    std::lock_guard lock(rec.mutex);
    ASSERT_FALSE(rec.paths.empty());
    published = rec.paths.size();
  }
  w.post_map([]() -> io::Result<OccupancyGrid> {
    return io::Result<OccupancyGrid>::failure("grid seq 9: data holds 3 values");
  });
  ASSERT_TRUE(w.wait_idle(60.0));  // (else the next map supersedes this one)
  w.post_map([]() -> io::Result<OccupancyGrid> { throw std::runtime_error("boom"); });
  ASSERT_TRUE(w.wait_idle(60.0));
  w.post_goal({1e9, 0.0, 0.0});
  w.post_tick();
  ASSERT_TRUE(w.wait_idle(60.0));
  const PlanResult between = w.post_query(centre(q.grid, q.start), centre(q.grid, q.goal)).get();
  ASSERT_TRUE(w.wait_idle(60.0));
  EXPECT_EQ(w.stats().maps_rejected, 2u);
  std::lock_guard lock(rec.mutex);
  EXPECT_EQ(rec.paths.size(), published);  // nothing changed, nothing published
  ASSERT_GE(rec.logs.size(), 3u);
  bool seq9 = false, threw = false, outside = false;
  for (const std::string& l : rec.logs) {
    seq9 = seq9 || l.find("seq 9") != std::string::npos;
    threw = threw || l.find("boom") != std::string::npos;
    outside = outside || l.find("outside") != std::string::npos;
  }
  EXPECT_TRUE(seq9 && threw && outside);
  ASSERT_TRUE(between.ok());
  expect_same_cost(between.cost, rec.paths.back().cost);
}

TEST(ReplanWorker, ANewGoalInterruptsALongPlanWhichThenReachesIt) {
  // A 1500 x 1500 open grid: a plan across it takes long enough to be interrupted now and then
  // (whether it is depends on timing; the result must not).
  const GridGeometry g{1500, 1500, 1, 1.0, {}};
  OccupancyGrid open(g, CellState::free);
  for (int y = 100; y < 1400; ++y) {
    open.set({750, y, 0}, CellState::occupied);
  }
  Recorder rec;
  ReplanWorker w(NodeParams{}, rec.callbacks());
  w.post_map([open]() -> io::Result<OccupancyGrid> { return open; });
  w.post_start({2.5, 750.5, 0.0});
  w.post_goal({1497.5, 760.5, 0.0});
  w.post_goal({1490.5, 700.5, 0.0});
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  w.post_goal({1495.5, 740.5, 0.0});
  ASSERT_TRUE(w.wait_idle(120.0));
  std::lock_guard lock(rec.mutex);
  ASSERT_FALSE(rec.paths.empty());
  const PlanResult& last = rec.paths.back();
  ASSERT_TRUE(last.ok());
  EXPECT_EQ(last.cells.back(), (Cell{1495, 740, 0}));
  expect_same_cost(last.cost, fresh_plan(open, {2, 750, 0}, {1495, 740, 0}).cost);
}

// ---- the facade the ROS layer uses -------------------------------------------------------------

TEST(Node, GridMessagesInPathsOut) {
  DepotQuery q;
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<PathOut> paths;
  std::vector<std::string> logs;
  NodeCallbacks cb;
  cb.on_path = [&](const PathOut& p) {
    std::lock_guard lock(mutex);
    paths.push_back(p);
    cv.notify_all();
  };
  cb.log = [&](LogLevel, const std::string& s) {
    std::lock_guard lock(mutex);
    logs.push_back(s);
  };
  std::vector<std::vector<Vec3>> smoothed;
  cb.on_smoothed = [&](const std::vector<Vec3>& points) {
    std::lock_guard lock(mutex);
    smoothed.push_back(points);
  };
  std::atomic<int> cells_calls{0};
  cb.wants_map_cells = [] { return true; };
  MapCells last_cells;
  cb.on_map_cells = [&](const MapCells& m) {
    std::lock_guard lock(mutex);
    last_cells = m;
    ++cells_calls;
  };
  Node node(NodeParams{}, cb);
  auto values = std::make_shared<std::vector<std::int8_t>>(message_values(q.grid));
  GridMessage m;
  m.width = static_cast<std::uint32_t>(q.grid.geometry().size_x);
  m.height = static_cast<std::uint32_t>(q.grid.geometry().size_y);
  m.resolution = q.grid.geometry().resolution_m;
  m.data = values->data();
  m.data_size = values->size();
  node.post_grid(values, m, "grid");
  const Point s = centre(q.grid, q.start);
  const Point t = centre(q.grid, q.goal);
  node.post_start({s.x, s.y, 0.0});
  node.post_goal({t.x, t.y, 0.0});
  GridMessage bad = m;
  bad.data_size -= 1;
  const PathOut between = node.path_between({s.x, s.y, 0.0}, {t.x, t.y, 0.0});
  node.post_grid(values, bad, "grid seq 2");
  const PathOut after = node.path_between({s.x, s.y, 0.0}, {t.x, t.y, 0.0});
  std::unique_lock lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(60), [&] { return !paths.empty(); }));
  const PlanResult oracle = fresh_plan(q.grid, q.start, q.goal);
  ASSERT_TRUE(paths.back().ok);
  expect_same_cost(paths.back().cost, oracle.cost);
  ASSERT_EQ(paths.back().points.size(), oracle.points.size());
  EXPECT_DOUBLE_EQ(paths.back().points.front().x, s.x);
  EXPECT_DOUBLE_EQ(paths.back().points.back().y, t.y);
  ASSERT_TRUE(between.ok);
  expect_same_cost(between.cost, oracle.cost);
  ASSERT_TRUE(after.ok);
  expect_same_cost(after.cost, oracle.cost);
  bool bad_logged = false;
  for (const std::string& l : logs) {
    bad_logged = bad_logged || l.find("grid seq 2") != std::string::npos;
  }
  EXPECT_TRUE(bad_logged);
  // dsp/splinepath: the default smoothing (a curve) from start to goal, never through an
  // obstacle (sampled at its points; dsp/smooth.hpp's own tests check it exactly).
  ASSERT_EQ(smoothed.size(), paths.size());
  ASSERT_FALSE(smoothed.back().empty());
  EXPECT_NEAR(smoothed.back().front().x, s.x, 1e-9);
  EXPECT_NEAR(smoothed.back().front().y, s.y, 1e-9);
  EXPECT_NEAR(smoothed.back().back().x, t.x, 1e-9);
  EXPECT_NEAR(smoothed.back().back().y, t.y, 1e-9);
  for (const Vec3& v : smoothed.back()) {
    const auto c = q.grid.geometry().to_cell({v.x, v.y, q.grid.geometry().origin_m.z + 0.01});
    ASSERT_TRUE(c.has_value());
    EXPECT_NE(q.grid.at(*c), CellState::occupied);
  }
  EXPECT_EQ(cells_calls.load(), 1);
  EXPECT_EQ(last_cells.occupied.size(), q.grid.count(CellState::occupied));
  EXPECT_EQ(last_cells.occupied_total, q.grid.count(CellState::occupied));
  EXPECT_EQ(last_cells.risk.size(), last_cells.risk_total);
  EXPECT_GT(last_cells.risk.size(), 0u);
  EXPECT_DOUBLE_EQ(last_cells.resolution, 0.05);
}

}  // namespace
}  // namespace dsp::node

namespace dsp::node {
namespace {

TEST(Node, MarkersAreThinnedAboveTheirCap) {
  // 1200 x 1000 cells, all occupied but for one free row: 1,198,800 occupied cells.
  const std::uint32_t w = 1200, h = 1000;
  auto values = std::make_shared<std::vector<std::int8_t>>(std::size_t{w} * h, 100);
  for (std::uint32_t x = 0; x < w; ++x) {
    (*values)[x + w * 500] = 0;
  }
  std::mutex mutex;
  std::condition_variable cv;
  std::optional<MapCells> cells;
  NodeCallbacks cb;
  cb.wants_map_cells = [] { return true; };
  cb.on_map_cells = [&](const MapCells& m) {
    std::lock_guard lock(mutex);
    cells = m;
    cv.notify_all();
  };
  Node node(NodeParams{}, cb);
  GridMessage m;
  m.width = w;
  m.height = h;
  m.resolution = 0.1;
  m.data = values->data();
  m.data_size = values->size();
  node.post_grid(values, m, "big");
  std::unique_lock lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(60), [&] { return cells.has_value(); }));
  EXPECT_EQ(cells->occupied_total, std::size_t{w} * (h - 1));
  EXPECT_LE(cells->occupied.size(), kMaxMarkerCells);
  EXPECT_EQ(cells->occupied.size(), (cells->occupied_total + 1) / 2);  // every 2nd cell
  EXPECT_EQ(cells->risk_total, std::size_t{w});  // the free row, next to obstacles
  EXPECT_EQ(cells->risk.size(), std::size_t{w});
}

}  // namespace
}  // namespace dsp::node
