// Property test: whole-map updates and map growth (Planner::update_map). A robot's map is a
// moving window of a random world whose cells keep changing; the window grows, shifts and
// shrinks, whole new maps and cell lists arrive, and the robot moves. After every step the
// incremental plan must cost what the Dijkstra oracle and a fresh Planner find, and the cost
// layer (risk included) must equal, cell by cell, the one a fresh Planner computes from the
// final map (bit for bit) and the brute-force formula (to rounding).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

/// Inclusive bounds of the robot's map in world cells.
struct Window {
  Cell lo;
  Cell hi;
};

bool in_window(const Window& w, const Cell& c) {
  return c.x >= w.lo.x && c.y >= w.lo.y && c.z >= w.lo.z && c.x <= w.hi.x && c.y <= w.hi.y &&
         c.z <= w.hi.z;
}

Cell to_map(const Window& w, const Cell& world_cell) {
  return Cell{world_cell.x - w.lo.x, world_cell.y - w.lo.y, world_cell.z - w.lo.z};
}

/// The part of `world` inside `w`, as a grid whose origin is the window's corner.
OccupancyGrid crop(const OccupancyGrid& world, const Window& w) {
  const GridGeometry& wg = world.geometry();
  GridGeometry g = wg;
  g.size_x = w.hi.x - w.lo.x + 1;
  g.size_y = w.hi.y - w.lo.y + 1;
  g.size_z = w.hi.z - w.lo.z + 1;
  g.origin_m =
      Point{wg.origin_m.x + w.lo.x * wg.resolution_m, wg.origin_m.y + w.lo.y * wg.resolution_m,
            wg.origin_m.z + w.lo.z * wg.resolution_m};
  OccupancyGrid out(g);
  for (const Cell& c : all_cells(g)) {
    out.set(c, state_at(world, add(c, w.lo)));
  }
  return out;
}

/// A new window: grown on random sides (most often), shifted, or shrunk, within the world.
Window next_window(std::mt19937& rng, const Window& w, const GridGeometry& world) {
  Window n = w;
  const bool three_d = world.size_z > 1;
  const int kind = uniform_int(rng, 0, 9);
  const auto axis_ref = [](Cell& c, int a) -> std::int32_t& {
    return a == 0 ? c.x : (a == 1 ? c.y : c.z);
  };
  const std::int32_t sizes[3] = {world.size_x, world.size_y, world.size_z};
  for (int a = 0; a < (three_d ? 3 : 2); ++a) {
    std::int32_t& lo = axis_ref(n.lo, a);
    std::int32_t& hi = axis_ref(n.hi, a);
    if (kind < 6) {  // growth
      if (chance(rng, 0.5))
        lo -= uniform_int(rng, 0, 6);
      if (chance(rng, 0.5))
        hi += uniform_int(rng, 0, 6);
    } else if (kind < 8) {  // shift
      const std::int32_t d = uniform_int(rng, -4, 4);
      lo += d;
      hi += d;
    } else {  // shrink
      if (chance(rng, 0.5))
        lo += uniform_int(rng, 0, 3);
      if (chance(rng, 0.5))
        hi -= uniform_int(rng, 0, 3);
    }
    lo = std::clamp(lo, 0, sizes[a] - 1);
    hi = std::clamp(hi, 0, sizes[a] - 1);
    if (hi - lo < 1) {  // keep at least two cells along each axis
      hi = std::min(lo + 1, sizes[a] - 1);
      lo = hi - 1;
    }
  }
  return n;
}

/// A few random cells of the world change state (the mapper corrects itself).
void mutate(std::mt19937& rng, OccupancyGrid& world, const Window& w) {
  const GridGeometry& g = world.geometry();
  const int n = uniform_int(rng, 0, 12);
  for (int i = 0; i < n; ++i) {
    Cell c;
    if (chance(rng, 0.7)) {  // mostly where the robot's map is
      c = Cell{uniform_int(rng, w.lo.x, w.hi.x), uniform_int(rng, w.lo.y, w.hi.y),
               uniform_int(rng, w.lo.z, w.hi.z)};
    } else {
      c = random_cell(rng, g);
    }
    world.set(c, random_state(rng, 0.4, 0.3));
  }
}

/// The planner's cost layer equals a fresh planner's bit for bit, and the brute-force formula's
/// to rounding.
void check_cost_layer(const Planner& planner, const CostParams& params) {
  const OccupancyGrid& map = planner.grid();
  Planner fresh;
  ASSERT_EQ(fresh.set_map(map, params), Status::ok);
  const std::vector<double> brute = brute_cell_costs(map, params);
  int reported = 0;
  for (const Cell& c : all_cells(map.geometry())) {
    const double incremental = planner.cell_cost(c);
    const double scratch = fresh.cell_cost(c);
    const double formula = brute[linear_index(map.geometry(), c)];
    if (incremental != scratch ||
        !(incremental == formula || rel_near(formula, incremental, 1e-12))) {
      ADD_FAILURE() << "cost of " << describe(c) << ": after updates " << incremental
                    << ", from scratch " << scratch << ", formula " << formula;
      if (++reported == 5)
        return;
    }
  }
}

/// Plans incrementally and compares with the oracle and a fresh planner.
void plan_and_check(Planner& planner, const CostParams& params, const Cell& start, const Cell& goal,
                    std::vector<Cell>& path) {
  const OccupancyGrid& map = planner.grid();
  const PlanResult r = planner.plan();
  const std::vector<double> costs = brute_cell_costs(map, params);
  const OccupancyGrid body = brute_blocked_grid(map, params.robot_radius_m);
  const Expectation e = expected_plan(map, body, costs, start, goal);
  {
    SCOPED_TRACE("incremental plan");
    check_plan(r, body, costs, start, goal, e);
  }
  Planner fresh;
  ASSERT_EQ(fresh.set_map(map, params), Status::ok);
  const PlanResult f = fresh.plan(start, goal);
  EXPECT_EQ(std::string(to_string(r.status)), std::string(to_string(f.status)));
  if (r.ok() && f.ok()) {
    EXPECT_TRUE(rel_near(f.cost, r.cost, 1e-9)) << "incremental vs fresh cost";
  }
  path = r.ok() ? r.cells : std::vector<Cell>{};
}

/// With `robot_radius_cells` > 0 the world is sparser (a ball around each obstacle) and the
/// robot has that radius.
void run_map_update_case(std::uint32_t seed, bool three_d, int steps, int& failing_cases,
                         double robot_radius_cells = 0.0) {
  std::mt19937 rng(seed);
  const GridGeometry wg =
      three_d ? random_geometry(rng, uniform_int(rng, 8, 16), uniform_int(rng, 8, 16),
                                uniform_int(rng, 4, 8))
              : random_geometry(rng, uniform_int(rng, 16, 48), uniform_int(rng, 16, 48), 1);
  OccupancyGrid world = random_grid(rng, wg, robot_radius_cells > 0.0 ? 0.05 : 0.2, 0.15);
  CostParams params = random_params(rng, 3);
  params.robot_radius_m = robot_radius_cells * wg.resolution_m;
  // A starting window somewhere in the middle of the world.
  Window w;
  w.lo = Cell{uniform_int(rng, 0, wg.size_x / 2), uniform_int(rng, 0, wg.size_y / 2),
              three_d ? uniform_int(rng, 0, wg.size_z / 2) : 0};
  w.hi = Cell{std::min(wg.size_x - 1, w.lo.x + uniform_int(rng, 2, 8)),
              std::min(wg.size_y - 1, w.lo.y + uniform_int(rng, 2, 8)),
              three_d ? std::min(wg.size_z - 1, w.lo.z + uniform_int(rng, 1, 3)) : 0};
  SCOPED_TRACE("seed " + std::to_string(seed) + " world " + describe(wg) + " " + describe(params));
  const bool had_failure = ::testing::Test::HasFailure();

  Planner planner;
  ASSERT_EQ(planner.set_map(crop(world, w), params), Status::ok);
  // Start and goal in world cells; the planner holds them in map cells.
  const auto random_in_window = [&] {
    return Cell{uniform_int(rng, w.lo.x, w.hi.x), uniform_int(rng, w.lo.y, w.hi.y),
                uniform_int(rng, w.lo.z, w.hi.z)};
  };
  Cell start = random_in_window();
  Cell goal = random_in_window();
  ASSERT_EQ(planner.set_goal(to_map(w, goal)), Status::ok);
  ASSERT_EQ(planner.set_start(to_map(w, start)), Status::ok);
  std::vector<Cell> path;
  plan_and_check(planner, params, to_map(w, start), to_map(w, goal), path);

  std::string history;
  for (int step = 0; step < steps && !::testing::Test::HasFailure(); ++step) {
    const int action = uniform_int(rng, 0, 9);
    if (action < 6) {  // new bounds, and the world changed a little
      mutate(rng, world, w);
      w = next_window(rng, w, wg);
      history += " bounds " + describe(w.lo) + ".." + describe(w.hi);
      ASSERT_EQ(planner.update_map(crop(world, w)), Status::ok);
    } else if (action < 8) {  // a whole new map with the same bounds
      mutate(rng, world, w);
      history += " same-bounds map";
      ASSERT_EQ(planner.update_map(crop(world, w)), Status::ok);
    } else {  // a list of changed cells
      std::vector<CellUpdate> updates;
      for (int i = uniform_int(rng, 1, 10); i > 0; --i) {
        const Cell c = random_in_window();
        const CellState s = random_state(rng, 0.4, 0.3);
        world.set(c, s);
        updates.push_back(CellUpdate{to_map(w, c), s});
      }
      history.append(" ").append(std::to_string(updates.size())).append(" cell updates");
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
    }
    SCOPED_TRACE("step " + std::to_string(step) + ":" + history);
    ASSERT_TRUE(planner.grid() == crop(world, w)) << "Planner::grid() is not the new map";
    // Start and goal kept their world cells, or were cleared when they left the map.
    const std::optional<Cell> pg = planner.goal();
    const std::optional<Cell> ps = planner.start();
    if (in_window(w, goal)) {
      ASSERT_TRUE(pg.has_value());
      EXPECT_EQ(*pg, to_map(w, goal));
    } else {
      EXPECT_FALSE(pg.has_value());
      EXPECT_EQ(planner.plan().status, Status::no_goal);
      goal = random_in_window();
      ASSERT_EQ(planner.set_goal(to_map(w, goal)), Status::ok);
    }
    if (in_window(w, start)) {
      ASSERT_TRUE(ps.has_value());
      EXPECT_EQ(*ps, to_map(w, start));
    } else {
      EXPECT_FALSE(ps.has_value());
      start = random_in_window();
    }
    // The robot moves along its path, sometimes.
    if (path.size() > 1 && chance(rng, 0.5)) {
      const Cell next = add(path[1], w.lo);
      if (in_window(w, next))
        start = next;
    }
    ASSERT_EQ(planner.set_start(to_map(w, start)), Status::ok);
    check_cost_layer(planner, params);
    plan_and_check(planner, params, to_map(w, start), to_map(w, goal), path);
  }
  if (!had_failure && ::testing::Test::HasFailure()) {
    ADD_FAILURE() << "robot's map after the last step:\n" << render(planner.grid());
    ++failing_cases;
  }
}

TEST(MapUpdate, GrowShiftShrinkAndChange2d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 150 && failing_cases < 3; ++k)
    run_map_update_case(80000u + k, false, 12, failing_cases);
}

TEST(MapUpdate, GrowShiftShrinkAndChange3d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 60 && failing_cases < 3; ++k)
    run_map_update_case(90000u + k, true, 8, failing_cases);
}

TEST(MapUpdate, GrowShiftShrinkAndChangeWithRobotRadius2d) {
  int failing_cases = 0;
  static constexpr double kCells[] = {1.0, 1.5, 2.0, 3.0, 4.0};
  for (std::uint32_t k = 0; k < 60 && failing_cases < 3; ++k)
    run_map_update_case(82000u + k, false, 10, failing_cases, kCells[k % 5]);
}

TEST(MapUpdate, GrowShiftShrinkAndChangeWithRobotRadius3d) {
  int failing_cases = 0;
  static constexpr double kCells[] = {1.0, 1.5, 2.0, 3.0};
  for (std::uint32_t k = 0; k < 30 && failing_cases < 3; ++k)
    run_map_update_case(92000u + k, true, 6, failing_cases, kCells[k % 4]);
}

/// A map that grows by one column at a time, hundreds of times: the planner's box is
/// reallocated only now and then (slack), and the search stays optimal throughout.
TEST(MapUpdate, LongGrowthKeepsTheSearchOptimal) {
  std::mt19937 rng(4242);
  const GridGeometry wg = random_geometry(rng, 220, 12, 1);
  const OccupancyGrid world = random_grid(rng, wg, 0.15, 0.1);
  CostParams params;
  params.unknown_cost = 50.0;
  Window w{Cell{100, 0, 0}, Cell{104, 11, 0}};
  Planner planner;
  ASSERT_EQ(planner.set_map(crop(world, w), params), Status::ok);
  Cell start{102, 5, 0};
  Cell goal{103, 6, 0};
  ASSERT_EQ(planner.set_goal(to_map(w, goal)), Status::ok);
  ASSERT_EQ(planner.set_start(to_map(w, start)), Status::ok);
  std::vector<Cell> path;
  plan_and_check(planner, params, to_map(w, start), to_map(w, goal), path);
  for (int step = 0; step < 100 && !HasFailure(); ++step) {
    if (step % 2 == 0 && w.lo.x > 0)
      --w.lo.x;  // grows on the low side: the origin moves, cell indices shift
    if (w.hi.x < wg.size_x - 1)
      ++w.hi.x;
    ASSERT_EQ(planner.update_map(crop(world, w)), Status::ok);
    SCOPED_TRACE("step " + std::to_string(step));
    ASSERT_EQ(planner.goal(), std::optional<Cell>(to_map(w, goal)));
    if (step % 10 == 0) {
      check_cost_layer(planner, params);
      plan_and_check(planner, params, to_map(w, start), to_map(w, goal), path);
    }
  }
}

// ---- unbounded maps: grown_geometry, OccupancyGrid::grown, Planner::grow_to_include ----------

/// The world point at the centre of cell c of g (c may lie outside g).
Point centre(const GridGeometry& g, const Cell& c) {
  return Point{g.origin_m.x + (c.x + 0.5) * g.resolution_m,
               g.origin_m.y + (c.y + 0.5) * g.resolution_m,
               g.origin_m.z + (c.z + 0.5) * g.resolution_m};
}

/// A cell of g's cell coordinates up to `reach` cells outside g on some sides.
Cell random_cell_around(std::mt19937& rng, const GridGeometry& g, std::int32_t reach) {
  return Cell{uniform_int(rng, -reach, g.size_x - 1 + reach),
              uniform_int(rng, -reach, g.size_y - 1 + reach),
              g.size_z == 1 ? 0 : uniform_int(rng, -reach, g.size_z - 1 + reach)};
}

/// The grown geometry against its definition (written here): the smallest box holding g and
/// the points' cells whose origin is g's moved by whole blocks, every cell of the grown grid the
/// old grid's state at the same world position or unknown.
void check_growth(const OccupancyGrid& grid, const std::vector<Cell>& cells_outside) {
  const GridGeometry& g = grid.geometry();
  std::vector<Point> points;
  for (const Cell& c : cells_outside)
    points.push_back(centre(g, c));
  const std::optional<GridGeometry> big = grown_geometry(g, points);
  ASSERT_TRUE(big.has_value());
  const std::int32_t width = dsp::block_side(g.size_z == 1);
  const int axes = g.size_z == 1 ? 2 : 3;
  std::int32_t lo[3] = {0, 0, 0};
  std::int32_t hi[3] = {g.size_x - 1, g.size_y - 1, g.size_z - 1};
  for (const Cell& c : cells_outside) {
    const std::int32_t v[3] = {c.x, c.y, c.z};
    for (int a = 0; a < axes; ++a) {
      lo[a] = std::min(lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a]);
    }
  }
  std::int32_t shift[3] = {0, 0, 0};  // the old cell 0's index in the grown grid
  for (int a = 0; a < axes; ++a) {
    while (shift[a] < -lo[a] || shift[a] % width != 0)
      ++shift[a];
  }
  EXPECT_EQ(big->size_x, hi[0] + shift[0] + 1);
  EXPECT_EQ(big->size_y, hi[1] + shift[1] + 1);
  EXPECT_EQ(big->size_z, hi[2] + shift[2] + 1);
  EXPECT_NEAR(big->origin_m.x, g.origin_m.x - shift[0] * g.resolution_m, 1e-9);
  EXPECT_NEAR(big->origin_m.y, g.origin_m.y - shift[1] * g.resolution_m, 1e-9);
  EXPECT_NEAR(big->origin_m.z, g.origin_m.z - shift[2] * g.resolution_m, 1e-9);
  for (const Point& p : points)
    EXPECT_TRUE(big->to_cell(p).has_value());
  const OccupancyGrid grown = grid.grown(*big);
  ASSERT_EQ(grown.geometry(), *big);
  for (const Cell& c : all_cells(*big)) {
    const Cell old{c.x - shift[0], c.y - shift[1], c.z - shift[2]};
    const CellState expected = inside(g, old) ? state_at(grid, old) : CellState::unknown;
    if (grown.at(c) != expected) {
      ADD_FAILURE() << "grown cell " << describe(c) << " (old " << describe(old) << ")";
      return;
    }
  }
  EXPECT_EQ(grown.count(CellState::free), grid.count(CellState::free));
  EXPECT_EQ(grown.count(CellState::occupied), grid.count(CellState::occupied));
}

TEST(UnboundedMap, GrownGridHoldsTheMapAndUnknownAround) {
  std::mt19937 rng(777);
  for (int k = 0; k < 60 && !HasFailure(); ++k) {
    const bool three_d = k % 2 == 1;
    const GridGeometry g =
        three_d ? random_geometry(rng, uniform_int(rng, 1, 20), uniform_int(rng, 1, 20),
                                  uniform_int(rng, 2, 19))
                : random_geometry(rng, uniform_int(rng, 1, 40), uniform_int(rng, 1, 40), 1);
    // Sparse or dense: some blocks uniform, some own, edge blocks cut by the box.
    const OccupancyGrid grid =
        chance(rng, 0.5) ? random_grid(rng, g, 0.2, 0.3) : OccupancyGrid(g, CellState::free);
    SCOPED_TRACE("case " + std::to_string(k) + " " + describe(g));
    std::vector<Cell> cells;
    for (int i = uniform_int(rng, 0, 3); i > 0; --i)
      cells.push_back(random_cell_around(rng, g, 40));
    check_growth(grid, cells);
  }
}

TEST(UnboundedMap, RefusesPointsPastWhatAGridCanIndex) {
  GridGeometry g;
  g.size_x = 10;
  g.size_y = 10;
  g.size_z = 10;
  const std::vector<Point> nan{Point{std::nan(""), 0.0, 0.0}};
  EXPECT_FALSE(grown_geometry(g, nan).has_value());
  // 2^23 cells along x (the padded side's limit) is too far; a box of 2^40 cells too.
  const std::vector<Point> far_x{Point{8388608.0, 0.0, 0.0}};
  EXPECT_FALSE(grown_geometry(g, far_x).has_value());
  const std::vector<Point> big_box{Point{-120000.0, -120000.0, -120000.0}};
  EXPECT_FALSE(grown_geometry(g, big_box).has_value());
  const std::vector<Point> fits{Point{-100000.0, 5.0, 5.0}};
  const std::optional<GridGeometry> ok = grown_geometry(g, fits);
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->size_x, 100010);  // from -100000 (a whole number of blocks) to 9
  Planner planner;
  EXPECT_EQ(planner.grow_to_include(fits), Status::no_map);
  ASSERT_EQ(planner.set_map(OccupancyGrid(g)), Status::ok);
  ASSERT_EQ(planner.set_goal(Cell{3, 3, 3}), Status::ok);
  EXPECT_EQ(planner.grow_to_include(far_x), Status::invalid_parameters);
  EXPECT_EQ(planner.grow_to_include(nan), Status::invalid_parameters);
  EXPECT_EQ(planner.grid().geometry(), g);  // nothing changed
  EXPECT_EQ(planner.goal(), std::optional<Cell>(Cell{3, 3, 3}));
  // A 2D grid ignores z.
  GridGeometry flat = g;
  flat.size_z = 1;
  const std::vector<Point> high{Point{5.0, 5.0, 1e30}};
  EXPECT_EQ(grown_geometry(flat, high), std::optional<GridGeometry>(flat));
}

/// A robot's map with goals past its edge and a robot that drives out of it: after every growth
/// the incremental plan costs what the oracle and a fresh planner find on the grown map, the
/// cost layer equals a fresh one's, and start and goal keep their world positions.
void run_unbounded_case(std::uint32_t seed, bool three_d, int steps, int& failing_cases,
                        double robot_radius_cells = 0.0) {
  std::mt19937 rng(seed);
  const GridGeometry g =
      three_d ? random_geometry(rng, uniform_int(rng, 4, 12), uniform_int(rng, 4, 12),
                                uniform_int(rng, 2, 6))
              : random_geometry(rng, uniform_int(rng, 6, 24), uniform_int(rng, 6, 24), 1);
  CostParams params = random_params(rng, 3);
  params.robot_radius_m = robot_radius_cells * g.resolution_m;
  params.unknown_cost = std::min(params.unknown_cost, 40.0);  // paths into unknown space
  SCOPED_TRACE("seed " + std::to_string(seed) + " map " + describe(g) + " " + describe(params));
  const bool had_failure = ::testing::Test::HasFailure();
  Planner planner;
  ASSERT_EQ(
      planner.set_map(random_grid(rng, g, robot_radius_cells > 0.0 ? 0.04 : 0.15, 0.2), params),
      Status::ok);
  // Start and goal as world points.
  const auto free_point = [&](const GridGeometry& at) {
    for (;;) {
      const Cell c = random_cell(rng, at);
      if (planner.grid().at(c) != CellState::occupied)
        return centre(at, c);
    }
  };
  Point start = free_point(g);
  Point goal = free_point(g);
  std::vector<Cell> path;
  for (int step = 0; step < steps && !::testing::Test::HasFailure(); ++step) {
    const GridGeometry before = planner.grid().geometry();
    const OccupancyGrid old_grid = planner.grid();
    const auto world_of = [&](const std::optional<Cell>& c) {
      return c ? std::optional<Point>(before.to_world(*c)) : std::nullopt;
    };
    const std::optional<Point> goal_was = world_of(planner.goal());
    const std::optional<Point> start_was = world_of(planner.start());
    const int action = uniform_int(rng, 0, 2);
    if (step > 0 && action == 0)
      goal = centre(before, random_cell_around(rng, before, 20));  // a goal past the edge
    else if (step > 0 && action == 1)
      start = centre(before, random_cell_around(rng, before, 12));  // the robot left the map
    const std::vector<Point> points{start, goal};
    ASSERT_EQ(planner.grow_to_include(points), Status::ok);
    const GridGeometry& now = planner.grid().geometry();
    SCOPED_TRACE("step " + std::to_string(step) + ": " + describe(before) + " -> " + describe(now));
    // The grown map is the old one where it was, unknown elsewhere.
    ASSERT_EQ(std::optional<GridGeometry>(now), grown_geometry(before, points));
    ASSERT_TRUE(planner.grid() == old_grid.grown(now));
    const std::optional<Cell> s = now.to_cell(start);
    const std::optional<Cell> t = now.to_cell(goal);
    ASSERT_TRUE(s && t);
    // The planner's goal and start kept their world positions.
    for (const auto& [was, is] :
         {std::pair{goal_was, planner.goal()}, std::pair{start_was, planner.start()}}) {
      ASSERT_EQ(was.has_value(), is.has_value());
      if (was) {
        const Point a = now.to_world(*is);
        EXPECT_NEAR(a.x, was->x, 1e-6 * now.resolution_m);
        EXPECT_NEAR(a.y, was->y, 1e-6 * now.resolution_m);
        EXPECT_NEAR(a.z, was->z, 1e-6 * now.resolution_m);
      }
    }
    if (planner.goal() != t) {
      ASSERT_EQ(planner.set_goal(*t), Status::ok);
    }
    ASSERT_EQ(planner.set_start(*s), Status::ok);
    check_cost_layer(planner, params);
    plan_and_check(planner, params, *s, *t, path);
    if (path.size() > 1 && chance(rng, 0.5))
      start = now.to_world(path[1]);
    // Sometimes the world changes inside the map.
    if (chance(rng, 0.3)) {
      std::vector<CellUpdate> updates;
      for (int i = uniform_int(rng, 1, 6); i > 0; --i)
        updates.push_back(CellUpdate{random_cell(rng, now), random_state(rng, 0.3, 0.3)});
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
    }
  }
  if (!had_failure && ::testing::Test::HasFailure())
    ++failing_cases;
}

TEST(MapUpdate, RefusesMapsThatDoNotAlign) {
  GridGeometry g;
  g.size_x = 6;
  g.size_y = 5;
  g.resolution_m = 0.5;
  g.origin_m = Point{1.0, 2.0, 0.0};
  Planner planner;
  EXPECT_EQ(planner.update_map(OccupancyGrid(g)), Status::no_map);
  ASSERT_EQ(planner.set_map(OccupancyGrid(g)), Status::ok);
  ASSERT_EQ(planner.set_goal(Cell{5, 4, 0}), Status::ok);

  GridGeometry other_resolution = g;
  other_resolution.resolution_m = 0.25;
  EXPECT_EQ(planner.update_map(OccupancyGrid(other_resolution)), Status::map_mismatch);
  GridGeometry half_cell = g;
  half_cell.origin_m.x += 0.25;
  EXPECT_EQ(planner.update_map(OccupancyGrid(half_cell)), Status::map_mismatch);
  GridGeometry three_d = g;
  three_d.size_z = 3;
  EXPECT_EQ(planner.update_map(OccupancyGrid(three_d)), Status::map_mismatch);
  // Nothing changed: the map and the goal are the original ones.
  EXPECT_EQ(planner.grid().geometry().size_x, 6);
  EXPECT_EQ(planner.goal(), std::optional<Cell>(Cell{5, 4, 0}));

  // Whole cells apart (and a 2D map's z origin does not matter): accepted.
  GridGeometry moved = g;
  moved.origin_m = Point{0.0, 2.5, 7.0};
  moved.size_x = 8;
  ASSERT_EQ(planner.update_map(OccupancyGrid(moved)), Status::ok);
  EXPECT_EQ(planner.goal(), std::optional<Cell>(Cell{7, 3, 0}));  // same world position
  EXPECT_EQ(planner.grid().geometry().origin_m, moved.origin_m);
}

TEST(UnboundedMap, GoalsAndRobotPastTheEdgeStayOptimal2d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 80 && failing_cases < 3; ++k)
    run_unbounded_case(60000u + k, false, 8, failing_cases);
}

TEST(UnboundedMap, GoalsAndRobotPastTheEdgeStayOptimal3d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 30 && failing_cases < 3; ++k)
    run_unbounded_case(61000u + k, true, 6, failing_cases);
}

TEST(UnboundedMap, GoalsAndRobotPastTheEdgeWithRobotRadius) {
  int failing_cases = 0;
  static constexpr double kCells[] = {1.0, 2.0, 2.5, 3.0};
  for (std::uint32_t k = 0; k < 40 && failing_cases < 3; ++k)
    run_unbounded_case(62000u + k, k % 3 == 2, 6, failing_cases, kCells[k % 4]);
}

}  // namespace
}  // namespace dsp::test
