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
  const Expectation e = expected_plan(map, costs, start, goal);
  {
    SCOPED_TRACE("incremental plan");
    check_plan(r, map, costs, start, goal, e);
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

void run_map_update_case(std::uint32_t seed, bool three_d, int steps, int& failing_cases) {
  std::mt19937 rng(seed);
  const GridGeometry wg =
      three_d ? random_geometry(rng, uniform_int(rng, 8, 16), uniform_int(rng, 8, 16),
                                uniform_int(rng, 4, 8))
              : random_geometry(rng, uniform_int(rng, 16, 48), uniform_int(rng, 16, 48), 1);
  OccupancyGrid world = random_grid(rng, wg, 0.2, 0.15);
  CostParams params = random_params(rng, 3);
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

}  // namespace
}  // namespace dsp::test
