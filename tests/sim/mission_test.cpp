// Simulated missions: reaching the goal, incremental plans against fresh searches, the cave
// tunnel (D*+ stays in the tunnel, unknown-as-free D* Lite plans through the rock), 3D, the
// end conditions and the clearance transform.
#include "dsp/sim/mission.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/sim/sensor.hpp"
#include "property/oracle.hpp"

namespace dsp::sim {
namespace {

using test::all_cells;
using test::describe;

const std::string kExamples = DSP_EXAMPLES_DIR;

GridGeometry geometry(std::int32_t sx, std::int32_t sy, std::int32_t sz = 1) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  return g;
}

double octile(const Cell& a, const Cell& b) {
  return octile_distance(b.x - a.x, b.y - a.y, b.z - a.z);
}

void fill_box(OccupancyGrid& grid, Cell lo, Cell hi, CellState s) {
  for (std::int32_t z = lo.z; z <= hi.z; ++z)
    for (std::int32_t y = lo.y; y <= hi.y; ++y)
      for (std::int32_t x = lo.x; x <= hi.x; ++x)
        grid.set(Cell{x, y, z}, s);
}

/// The trajectory is a chain of neighbours from start to its last cell, never in a non-free
/// truth cell, and travelled/steps agree with it.
void check_trajectory(const MissionResult& r, const OccupancyGrid& truth, const Cell& start) {
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_EQ(r.trajectory.front(), start);
  EXPECT_EQ(static_cast<std::int64_t>(r.trajectory.size()) - 1, r.steps);
  double length = 0.0;
  for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
    const Cell& c = r.trajectory[i];
    ASSERT_TRUE(truth.geometry().contains(c));
    EXPECT_EQ(truth.at(c), CellState::free) << "robot in a non-free cell " << describe(c);
    if (i > 0) {
      ASSERT_EQ(test::chebyshev(r.trajectory[i - 1], c), 1) << "jump at " << i;
      EXPECT_TRUE(test::move_is_legal(truth, r.trajectory[i - 1], c)) << "move " << i;
      length += test::step_length(r.trajectory[i - 1], c);
    }
  }
  EXPECT_NEAR(r.travelled, length, 1e-9);
  EXPECT_EQ(r.replan_times_s.size(), r.replans);
}

/// Brute-force clearance of one cell: the nearest occupied cell's centre distance.
double brute_clearance(const OccupancyGrid& truth, const Cell& c) {
  double best = test::kInf;
  for (const Cell& o : all_cells(truth.geometry())) {
    if (truth.at(o) == CellState::occupied) {
      const double dx = o.x - c.x, dy = o.y - c.y, dz = o.z - c.z;
      best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
    }
  }
  return best;
}

// ---- a cave tunnel built here ------------------------------------------------------------------

/// A U-shaped tunnel 7 cells wide in a 48 x 32 block of rock: legs x in [4, 10] and [37, 43]
/// from y = 1 down to the bottom gallery y in [20, 26]. Start (7, 3) and goal (40, 3) at the
/// ends: the straight line between them crosses 26 cells of rock.
struct Cave {
  OccupancyGrid truth;
  OccupancyGrid prior;
  Cell start{7, 3, 0};
  Cell goal{40, 3, 0};
};

Cave make_cave() {
  Cave cave;
  const GridGeometry g = geometry(48, 32);
  cave.truth = OccupancyGrid(g, CellState::occupied);
  fill_box(cave.truth, Cell{4, 1, 0}, Cell{10, 26, 0}, CellState::free);
  fill_box(cave.truth, Cell{37, 1, 0}, Cell{43, 26, 0}, CellState::free);
  fill_box(cave.truth, Cell{4, 20, 0}, Cell{43, 26, 0}, CellState::free);
  // The prior: tunnel free, walls occupied except holes, the rock behind unknown.
  cave.prior = OccupancyGrid(g, CellState::unknown);
  for (const Cell& c : all_cells(g)) {
    if (cave.truth.at(c) == CellState::free) {
      cave.prior.set(c, CellState::free);
      continue;
    }
    bool wall = false;
    for (std::int32_t dy = -1; dy <= 1; ++dy)
      for (std::int32_t dx = -1; dx <= 1; ++dx) {
        const Cell n{c.x + dx, c.y + dy, 0};
        wall = wall || (g.contains(n) && cave.truth.at(n) == CellState::free);
      }
    if (wall)
      cave.prior.set(c, CellState::occupied);
  }
  // Holes facing each other across the rock between the legs (beyond 8 cells from the ends), and
  // one in the outer wall.
  fill_box(cave.prior, Cell{11, 11, 0}, Cell{11, 13, 0}, CellState::unknown);
  fill_box(cave.prior, Cell{36, 11, 0}, Cell{36, 13, 0}, CellState::unknown);
  fill_box(cave.prior, Cell{3, 12, 0}, Cell{3, 14, 0}, CellState::unknown);
  return cave;
}

/// Every cell of the path is free in `map`.
bool all_free(const std::vector<Cell>& path, const OccupancyGrid& map) {
  return std::all_of(path.begin(), path.end(),
                     [&](const Cell& c) { return map.at(c) == CellState::free; });
}

/// The cave's checks for D*+ and the unknown-as-free baseline.
void check_cave(const OccupancyGrid& truth, const OccupancyGrid& prior, const Cell& start,
                const Cell& goal) {
  // On the prior, D*+'s optimum runs through known free space only, and costs less than C_u:
  // every path through an unknown cell pays at least (C_f + C_u) / 2 to enter it and as much to
  // leave it, so no shortcut through a hole can be cheaper.
  const CostParams params;
  Planner planner;
  ASSERT_EQ(planner.set_map(prior, params), Status::ok);
  const PlanResult tunnel = planner.plan(start, goal);
  ASSERT_TRUE(tunnel.ok());
  EXPECT_TRUE(all_free(tunnel.cells, prior));
  EXPECT_LT(tunnel.cost, params.unknown_cost + params.free_cost);
  EXPECT_TRUE(test::rel_near(test::dijkstra_cost(prior, params, start, goal), tunnel.cost, 1e-9));
  // Unknown as free, the optimum on the prior goes through the holes into the rock.
  Planner baseline;
  ASSERT_EQ(baseline.set_map(prior, apply_baseline(params, Baseline::dstar_lite)), Status::ok);
  const PlanResult shortcut = baseline.plan(start, goal);
  ASSERT_TRUE(shortcut.ok());
  EXPECT_FALSE(all_free(shortcut.cells, prior));
  EXPECT_LT(shortcut.length_cells, tunnel.length_cells);

  MissionOptions o;
  o.start = start;
  o.goal = goal;
  o.sensor_range_cells = 8.0;
  const MissionResult dsp = run_mission(truth, prior, o);
  EXPECT_EQ(dsp.status, MissionStatus::reached) << dsp.message;
  EXPECT_EQ(dsp.collisions, 0);
  EXPECT_EQ(dsp.plans_through_obstacles, 0u);
  EXPECT_GE(dsp.min_clearance, 1.0);
  EXPECT_EQ(dsp.trajectory.back(), goal);
  check_trajectory(dsp, truth, start);
  // Known free space all the way: the robot follows the tunnel the prior showed.
  EXPECT_TRUE(all_free(dsp.trajectory, prior));

  o.baseline = Baseline::dstar_lite;
  const MissionResult lite = run_mission(truth, prior, o);
  EXPECT_EQ(lite.status, MissionStatus::reached) << lite.message;
  EXPECT_GT(lite.plans_through_obstacles, 0u);
  EXPECT_GT(lite.max_obstacle_cells_on_plan, 10u);  // the first plan cuts through the rock
  EXPECT_EQ(lite.params.unknown_cost, lite.params.free_cost);
  EXPECT_EQ(lite.params.risk_radius_cells, 0);
  check_trajectory(lite, truth, start);
  // The risk term keeps D*+ further from the walls than the baseline, which hugs them.
  EXPECT_GT(dsp.min_clearance, lite.min_clearance);
}

TEST(Mission, CaveTunnelBuiltHere) {
  const Cave cave = make_cave();
  check_cave(cave.truth, cave.prior, cave.start, cave.goal);
}

TEST(Mission, ShippedTunnelExample) {
  auto truth = io::read_map(kExamples + "/tunnel/truth.map");
  auto prior = io::read_map(kExamples + "/tunnel/prior.map");
  ASSERT_TRUE(truth.ok()) << truth.error();
  ASSERT_TRUE(prior.ok()) << prior.error();
  ASSERT_EQ(truth.value().geometry(), prior.value().geometry());
  EXPECT_EQ(truth.value().count(CellState::unknown), 0u);
  // The prior agrees with the truth wherever it knows something.
  for (std::size_t i = 0; i < truth.value().size(); ++i) {
    if (prior.value()[i] != CellState::unknown) {
      ASSERT_EQ(prior.value()[i], truth.value()[i]) << describe(truth.value().geometry().cell(i));
    }
  }
  check_cave(truth.value(), prior.value(), Cell{10, 4, 0}, Cell{50, 4, 0});
}

// ---- open maps -----------------------------------------------------------------------------

TEST(Mission, OpenMapReachesTheGoal) {
  OccupancyGrid truth(geometry(40, 25), CellState::free);
  fill_box(truth, Cell{20, 5, 0}, Cell{21, 20, 0}, CellState::occupied);
  for (const bool with_prior : {false, true}) {
    MissionOptions o;
    o.start = Cell{2, 12, 0};
    o.goal = Cell{37, 14, 0};
    o.sensor_range_cells = 6.0;
    const std::optional<OccupancyGrid> prior =
        with_prior ? std::optional<OccupancyGrid>(truth) : std::nullopt;
    const MissionResult r = run_mission(truth, prior, o);
    ASSERT_EQ(r.status, MissionStatus::reached) << r.message;
    EXPECT_EQ(r.collisions, 0);
    EXPECT_EQ(r.trajectory.back(), o.goal);
    EXPECT_GE(r.travelled, octile(o.start, o.goal) - 1e-9);
    check_trajectory(r, truth, o.start);
    EXPECT_EQ(r.replans, static_cast<std::size_t>(r.steps));  // one replan per move
    EXPECT_GT(r.expansions, 0u);
    EXPECT_GE(r.replan_time_max_s, r.replan_time_median_s);
    EXPECT_GT(r.replan_time_max_s, 0.0);
    // Without a prior the first plans cross the unknown wall; with the truth as prior none does.
    if (with_prior) {
      EXPECT_EQ(r.plans_through_obstacles, 0u);
    } else {
      EXPECT_GT(r.plans_through_obstacles, 0u);
    }
    EXPECT_GE(r.min_clearance, 1.0);
    EXPECT_FALSE(r.first_path.empty());
    ASSERT_FALSE(r.last_path.empty());
    EXPECT_EQ(r.last_path.back(), o.goal);
    double clearance = test::kInf;
    for (const Cell& c : r.trajectory)
      clearance = std::min(clearance, brute_clearance(truth, c));
    EXPECT_DOUBLE_EQ(r.min_clearance, clearance);
  }
}

TEST(Mission, NoObstacleMeansInfiniteClearance) {
  const OccupancyGrid truth(geometry(12, 8), CellState::free);
  MissionOptions o;
  o.start = Cell{1, 1, 0};
  o.goal = Cell{10, 6, 0};
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::reached);
  EXPECT_TRUE(std::isinf(r.min_clearance));
  EXPECT_NEAR(r.travelled, 4.0 + 5.0 * std::sqrt(2.0), 1e-9);  // the octile distance
}

// At every replan the incremental plan costs what a fresh search on the same robot map costs
// (a fresh dsp::Planner and the oracle's Dijkstra), and after the mission the last plan equals a
// fresh search on the final robot map.
TEST(Mission, IncrementalPlansEqualFreshSearches) {
  std::mt19937 rng(3);
  int missions = 0;
  for (int trial = 0; trial < 12 && missions < 4; ++trial) {
    const GridGeometry g = geometry(28, 22);
    OccupancyGrid truth = test::random_grid(rng, g, 0.22, 0.0);
    MissionOptions o;
    o.start = Cell{1, 1, 0};
    o.goal = Cell{26, 20, 0};
    truth.set(o.start, CellState::free);
    truth.set(o.goal, CellState::free);
    if (!std::isfinite(test::dijkstra_cost(truth, CostParams{}, o.start, o.goal)))
      continue;
    ++missions;
    o.sensor_range_cells = test::uniform(rng, 2.0, 7.0);
    o.baseline = trial % 2 == 0 ? Baseline::dsp : Baseline::no_unknown;
    const CostParams params = apply_baseline(o.cost, o.baseline);
    std::size_t checked = 0;
    const MissionResult r = run_mission(truth, std::nullopt, o, [&](const StepRecord& s) {
      ASSERT_NE(s.map, nullptr);
      ASSERT_EQ(s.plan_status, Status::ok);
      ASSERT_FALSE(s.path.empty());
      EXPECT_EQ(s.path.front(), s.position);
      Planner fresh;
      ASSERT_EQ(fresh.set_map(*s.map, params), Status::ok);
      const PlanResult f = fresh.plan(s.position, o.goal);
      ASSERT_TRUE(f.ok());
      EXPECT_TRUE(test::rel_near(f.cost, s.path_cost, 1e-9)) << "step " << s.step;
      EXPECT_TRUE(test::rel_near(test::dijkstra_cost(*s.map, params, s.position, o.goal),
                                 s.path_cost, 1e-9))
          << "step " << s.step;
      ++checked;
    });
    ASSERT_EQ(r.status, MissionStatus::reached) << "trial " << trial;
    EXPECT_EQ(checked, r.replans);
    EXPECT_EQ(r.collisions, 0);
    check_trajectory(r, truth, o.start);
    Planner fresh;
    ASSERT_EQ(fresh.set_map(r.final_map, params), Status::ok);
    const PlanResult f = fresh.plan(r.last_path.front(), o.goal);
    ASSERT_TRUE(f.ok());
    EXPECT_TRUE(test::rel_near(f.cost, r.last_path_cost, 1e-9));
    // What the robot knows is the truth (no prior, no bumps).
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (r.final_map[i] != CellState::unknown) {
        ASSERT_EQ(r.final_map[i], truth[i]);
      }
    }
  }
  EXPECT_EQ(missions, 4);
}

TEST(Mission, ThreeDimensionalWallWithAGap) {
  OccupancyGrid truth(geometry(20, 20, 6), CellState::free);
  fill_box(truth, Cell{0, 10, 0}, Cell{19, 10, 5}, CellState::occupied);
  fill_box(truth, Cell{15, 10, 2}, Cell{16, 10, 3}, CellState::free);  // the gap
  MissionOptions o;
  o.start = Cell{3, 3, 1};
  o.goal = Cell{3, 17, 4};
  o.sensor_range_cells = 5.0;
  const MissionResult r = run_mission(truth, std::nullopt, o);
  ASSERT_EQ(r.status, MissionStatus::reached) << r.message;
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.plans_through_obstacles, 0u);  // the first plan crosses the then-unknown wall
  check_trajectory(r, truth, o.start);
  const bool through_gap = std::any_of(r.trajectory.begin(), r.trajectory.end(), [](const Cell& c) {
    return c.y == 10 && c.x >= 15 && c.x <= 16 && c.z >= 2 && c.z <= 3;
  });
  EXPECT_TRUE(through_gap);
  EXPECT_GE(r.travelled, octile(o.start, o.goal) + 10.0);
}

// ---- end conditions ------------------------------------------------------------------------

TEST(Mission, AGoalEnclosedByRockEndsWithNoPath) {
  OccupancyGrid truth(geometry(30, 20), CellState::free);
  fill_box(truth, Cell{20, 6, 0}, Cell{26, 12, 0}, CellState::occupied);
  fill_box(truth, Cell{21, 7, 0}, Cell{25, 11, 0}, CellState::free);
  MissionOptions o;
  o.start = Cell{2, 9, 0};
  o.goal = Cell{23, 9, 0};
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::no_path);
  EXPECT_EQ(r.last_plan_status, Status::no_path);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.steps, 0);
  EXPECT_FALSE(r.last_path.empty());  // the last successful plan, through then-unknown rock
  // The robot learnt the ring: every ring cell on its side is occupied in its map.
  EXPECT_EQ(r.final_map.at(Cell{20, 9, 0}), CellState::occupied);
}

TEST(Mission, AnOccupiedGoalEndsWithNoPath) {
  OccupancyGrid truth(geometry(20, 10), CellState::free);
  truth.set(Cell{15, 5, 0}, CellState::occupied);
  MissionOptions o;
  o.start = Cell{1, 5, 0};
  o.goal = Cell{15, 5, 0};
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::no_path);
  EXPECT_EQ(r.last_plan_status, Status::goal_occupied);
}

TEST(Mission, FewStepsEndWithStepLimit) {
  const OccupancyGrid truth(geometry(40, 10), CellState::free);
  MissionOptions o;
  o.start = Cell{1, 5, 0};
  o.goal = Cell{38, 5, 0};
  o.max_steps = 5;
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::step_limit);
  EXPECT_EQ(r.steps, 5);
  EXPECT_EQ(r.replans, 5u);
  EXPECT_EQ(r.trajectory.back(), (Cell{6, 5, 0}));
}

TEST(Mission, StartAtTheGoalIsReachedAtOnce) {
  const OccupancyGrid truth(geometry(5, 5), CellState::free);
  MissionOptions o;
  o.start = o.goal = Cell{2, 2, 0};
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::reached);
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(r.replans, 0u);
}

// A blind robot (range 0.5: only its own cell) learns obstacles by bumping into them.
TEST(Mission, CollisionsMarkTheBumpedCells) {
  OccupancyGrid truth(geometry(20, 12), CellState::free);
  fill_box(truth, Cell{10, 0, 0}, Cell{10, 9, 0}, CellState::occupied);
  MissionOptions o;
  o.start = Cell{3, 5, 0};
  o.goal = Cell{16, 5, 0};
  o.sensor_range_cells = 0.5;
  o.baseline = Baseline::no_unknown;
  const MissionResult r = run_mission(truth, std::nullopt, o);
  ASSERT_EQ(r.status, MissionStatus::reached) << r.message;
  EXPECT_GT(r.collisions, 0);
  EXPECT_GT(r.plans_through_obstacles, 0u);
  check_trajectory(r, truth, o.start);
  std::size_t occupied = r.final_map.count(CellState::occupied);
  EXPECT_GE(occupied, static_cast<std::size_t>(r.collisions));
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (r.final_map[i] == CellState::occupied) {
      EXPECT_EQ(truth[i], CellState::occupied);
    }
  }
  // More steps than attempts are never made; collisions count as attempts.
  EXPECT_EQ(r.replans, static_cast<std::size_t>(r.steps + r.collisions));
}

// With a robot radius a move is a collision when an occupied truth cell lies within the radius of
// the cell moved to: a robot with no sensor (range below a cell) bumps into the wall from further
// away, and never ends a move that near an obstacle; min_clearance keeps its meaning (the nearest
// obstacle to the trajectory's cells), at least the radius here.
TEST(Mission, TheRobotRadiusCountsBodyContactsAsCollisions) {
  OccupancyGrid truth(geometry(24, 14), CellState::free);
  fill_box(truth, Cell{12, 0, 0}, Cell{12, 9, 0}, CellState::occupied);  // a gap at y >= 10
  MissionOptions o;
  o.start = Cell{3, 5, 0};
  o.goal = Cell{20, 5, 0};
  o.sensor_range_cells = 0.5;
  o.baseline = Baseline::no_unknown;
  o.cost.robot_radius_m = 2.0;  // 2 cells (resolution 1 m)
  const MissionResult r = run_mission(truth, std::nullopt, o);
  ASSERT_EQ(r.status, MissionStatus::reached) << r.message;
  EXPECT_GT(r.collisions, 0);
  EXPECT_EQ(r.params.robot_radius_m, 2.0);
  check_trajectory(r, truth, o.start);
  for (const Cell& c : r.trajectory) {
    if (c == o.start)
      continue;
    for (std::int32_t y = 0; y <= 9; ++y) {
      const std::int32_t dx = c.x - 12, dy = c.y - y;
      EXPECT_GT(dx * dx + dy * dy, 4)
          << "the robot ended a move within its radius at " << describe(c);
    }
  }
  EXPECT_GT(r.min_clearance, 2.0);
  // The bumper marked only truth-occupied cells.
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (r.final_map[i] == CellState::occupied) {
      EXPECT_EQ(truth[i], CellState::occupied);
    }
  }
  EXPECT_EQ(r.replans, static_cast<std::size_t>(r.steps + r.collisions));
  // Without a radius the same robot touches the wall's end at a distance of one cell.
  o.cost.robot_radius_m = 0.0;
  const MissionResult point = run_mission(truth, std::nullopt, o);
  ASSERT_EQ(point.status, MissionStatus::reached);
  EXPECT_LE(point.min_clearance, 2.0);
}

// Truth-unknown space is off limits: the robot cannot see it and bumps into it.
TEST(Mission, UnknownTruthIsNotEntered) {
  OccupancyGrid truth(geometry(20, 5), CellState::free);
  fill_box(truth, Cell{10, 0, 0}, Cell{10, 4, 0}, CellState::unknown);
  MissionOptions o;
  o.start = Cell{2, 2, 0};
  o.goal = Cell{17, 2, 0};
  const MissionResult r = run_mission(truth, std::nullopt, o);
  EXPECT_EQ(r.status, MissionStatus::no_path);
  EXPECT_GE(r.collisions, 1);
  for (const Cell& c : r.trajectory)
    EXPECT_EQ(truth.at(c), CellState::free);
}

TEST(Mission, InvalidInputsAreRefused) {
  const OccupancyGrid truth(geometry(10, 8), CellState::free);
  MissionOptions o;
  o.start = Cell{1, 1, 0};
  o.goal = Cell{8, 6, 0};
  const MissionResult bad_prior =
      run_mission(truth, OccupancyGrid(geometry(10, 9), CellState::unknown), o);
  EXPECT_EQ(bad_prior.status, MissionStatus::invalid_input);
  EXPECT_NE(bad_prior.message.find("10 x 9"), std::string::npos) << bad_prior.message;
  EXPECT_NE(bad_prior.message.find("10 x 8"), std::string::npos) << bad_prior.message;

  MissionOptions outside = o;
  outside.goal = Cell{10, 1, 0};
  EXPECT_EQ(run_mission(truth, std::nullopt, outside).status, MissionStatus::invalid_input);
  outside = o;
  outside.start = Cell{1, 1, 1};  // 3D cell on a 2D grid
  EXPECT_EQ(run_mission(truth, std::nullopt, outside).status, MissionStatus::invalid_input);

  OccupancyGrid rock = truth;
  rock.set(o.start, CellState::occupied);
  const MissionResult occupied = run_mission(rock, std::nullopt, o);
  EXPECT_EQ(occupied.status, MissionStatus::invalid_input);
  EXPECT_NE(occupied.message.find("occupied"), std::string::npos);

  MissionOptions range = o;
  range.sensor_range_cells = 0.0;
  EXPECT_EQ(run_mission(truth, std::nullopt, range).status, MissionStatus::invalid_input);
  MissionOptions cost = o;
  cost.cost.unknown_cost = 0.5;  // < C_f
  EXPECT_EQ(run_mission(truth, std::nullopt, cost).status, MissionStatus::invalid_input);
}

// ---- baselines and the clearance transform ---------------------------------------------------

TEST(Mission, BaselinesOverrideTheirFields) {
  CostParams p;
  p.free_cost = 2.0;
  p.unknown_cost = 50.0;
  p.risk_radius_cells = 3;
  const CostParams lite = apply_baseline(p, Baseline::dstar_lite);
  EXPECT_EQ(lite.unknown_cost, 2.0);
  EXPECT_EQ(lite.risk_radius_cells, 0);
  const CostParams no_risk = apply_baseline(p, Baseline::no_risk);
  EXPECT_EQ(no_risk.unknown_cost, 50.0);
  EXPECT_EQ(no_risk.risk_radius_cells, 0);
  const CostParams no_unknown = apply_baseline(p, Baseline::no_unknown);
  EXPECT_EQ(no_unknown.unknown_cost, 2.0);
  EXPECT_EQ(no_unknown.risk_radius_cells, 3);
  const CostParams same = apply_baseline(p, Baseline::dsp);
  EXPECT_EQ(same.unknown_cost, 50.0);
  EXPECT_EQ(same.risk_radius_cells, 3);
  for (const Baseline b :
       {Baseline::dsp, Baseline::dstar_lite, Baseline::no_risk, Baseline::no_unknown}) {
    EXPECT_EQ(parse_baseline(to_string(b)), b);
  }
  EXPECT_EQ(parse_baseline("dstar_lite"), Baseline::dstar_lite);
  EXPECT_EQ(parse_baseline("astar"), std::nullopt);
}

TEST(Clearance, MatchesBruteForce) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 12; ++trial) {
    const GridGeometry g = trial % 3 == 2 ? geometry(9, 7, 6) : geometry(23, 17);
    const double p = trial < 2 ? 0.003 : 0.08;
    const OccupancyGrid grid = test::random_grid(rng, g, p, 0.1);
    const std::vector<float> d2 = clearance_sq(grid);
    ASSERT_EQ(d2.size(), grid.size());
    for (const Cell& c : all_cells(g)) {
      const double expected = brute_clearance(grid, c);
      const double got = std::sqrt(static_cast<double>(d2[g.index(c)]));
      if (std::isinf(expected)) {
        EXPECT_TRUE(std::isinf(got)) << describe(c);
      } else {
        EXPECT_NEAR(got, expected, 1e-6) << describe(c) << " trial " << trial;
      }
    }
  }
}

}  // namespace
}  // namespace dsp::sim
