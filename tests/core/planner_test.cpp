// Hand-made cases of the planner's behaviour: what D*+ is for (margins, unknown space, updates)
// and its statuses. Random oracle and incremental property tests are in tests/property/.
#include "dsp/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/flood_map.hpp"

namespace dsp {
namespace {

/// Builds a 2D grid from rows of text, row 0 first ('.' free, '#' occupied, '?' unknown).
OccupancyGrid from_rows(const std::vector<std::string>& rows) {
  GridGeometry g;
  g.size_x = static_cast<std::int32_t>(rows.front().size());
  g.size_y = static_cast<std::int32_t>(rows.size());
  OccupancyGrid grid(g);
  for (std::int32_t y = 0; y < g.size_y; ++y) {
    for (std::int32_t x = 0; x < g.size_x; ++x) {
      const char c = rows[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      grid.set(Cell{x, y, 0}, c == '#'   ? CellState::occupied
                              : c == '?' ? CellState::unknown
                                         : CellState::free);
    }
  }
  return grid;
}

CostParams no_risk() {
  CostParams p;
  p.risk_radius_cells = 0;
  return p;
}

TEST(Planner, StraightAndDiagonalCosts) {
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({"....", "....", "...."}), no_risk()), Status::ok);
  PlanResult r = planner.plan(Cell{0, 0, 0}, Cell{3, 0, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, 3.0);
  EXPECT_EQ(r.cells.size(), 4u);
  r = planner.plan(Cell{0, 0, 0}, Cell{2, 2, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, 2.0 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(r.length_cells, 2.0 * std::sqrt(2.0));
  EXPECT_EQ(r.points.size(), r.cells.size());
  EXPECT_DOUBLE_EQ(r.points.back().x, 2.5);
}

TEST(Planner, NoCornerCutting) {
  Planner planner;
  // The diagonal (0,0) -> (1,1) spans the box with the two occupied cells: illegal.
  ASSERT_EQ(planner.set_map(from_rows({".#", "#."}), no_risk()), Status::ok);
  EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{1, 1, 0}).status, Status::no_path);
  ASSERT_EQ(planner.set_map(from_rows({"..", "#."}), no_risk()), Status::ok);
  const PlanResult r = planner.plan(Cell{0, 0, 0}, Cell{1, 1, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, 2.0);  // around the corner, not diagonally past it
}

TEST(Planner, RiskKeepsTheMiddleOfACorridor) {
  // A corridor 5 cells wide between two walls; with risk the path runs along its middle row.
  const std::vector<std::string> rows = {"############", "............", "............",
                                         "............", "............", "............",
                                         "############"};
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows(rows)), Status::ok);
  const PlanResult r = planner.plan(Cell{0, 2, 0}, Cell{11, 4, 0});
  ASSERT_TRUE(r.ok());
  int on_middle = 0;
  for (const Cell& c : r.cells)
    on_middle += c.y == 3;
  EXPECT_GE(on_middle, 8) << "the path should run down the middle row, y = 3";
}

TEST(Planner, UnknownSpaceIsAvoidedWhenKnownSpaceAllowsIt) {
  // A hole of unknown cells in a wall offers a shortcut; the known detour is cheaper.
  const std::vector<std::string> rows = {
      "..........", "..........", "####??####", "..........", "..........",
  };
  OccupancyGrid grid = from_rows(rows);
  // Open the wall at its far end so that a known path exists.
  grid.set(Cell{9, 2, 0}, CellState::free);
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  const PlanResult r = planner.plan(Cell{4, 0, 0}, Cell{4, 4, 0});
  ASSERT_TRUE(r.ok());
  for (const Cell& c : r.cells)
    EXPECT_NE(grid.at(c), CellState::unknown);
  // Without the opening, crossing unknown space is the only way: it is allowed at its cost.
  grid.set(Cell{9, 2, 0}, CellState::occupied);
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  const PlanResult through = planner.plan(Cell{4, 0, 0}, Cell{4, 4, 0});
  ASSERT_TRUE(through.ok());
  EXPECT_GT(through.cost, 10000.0);
}

TEST(Planner, Statuses) {
  Planner planner;
  EXPECT_EQ(planner.plan().status, Status::no_map);
  EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{1, 0, 0}).status, Status::no_map);
  ASSERT_EQ(planner.set_map(from_rows({"..#", "..#", "###"})), Status::ok);
  EXPECT_EQ(planner.plan().status, Status::no_goal);
  EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{2, 0, 0}).status, Status::goal_occupied);
  EXPECT_EQ(planner.plan(Cell{2, 2, 0}, Cell{0, 0, 0}).status, Status::start_occupied);
  EXPECT_EQ(planner.plan(Cell{-1, 0, 0}, Cell{0, 0, 0}).status, Status::start_out_of_map);
  EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{0, 3, 0}).status, Status::goal_out_of_map);
  EXPECT_EQ(planner.plan(Cell{0, 0, 0}, Cell{0, 0, 1}).status, Status::goal_out_of_map);
  const PlanResult same = planner.plan(Cell{1, 1, 0}, Cell{1, 1, 0});
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same.cells.size(), 1u);
  EXPECT_EQ(same.cost, 0.0);
  CostParams bad;
  bad.unknown_cost = 0.1;
  EXPECT_EQ(planner.set_map(from_rows({".."}), bad), Status::invalid_parameters);
  EXPECT_EQ(planner.grid().geometry().size_y, 3);  // the previous map is kept
}

TEST(Planner, UpdatesRepairThePathAndRemoveStaleRisk) {
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({".......", ".......", "......."})), Status::ok);
  PlanResult r = planner.plan(Cell{0, 1, 0}, Cell{6, 1, 0});
  ASSERT_TRUE(r.ok());
  const double free_cost = r.cost;

  const std::vector<CellUpdate> block = {{Cell{3, 0, 0}, CellState::occupied},
                                         {Cell{3, 1, 0}, CellState::occupied}};
  ASSERT_EQ(planner.update_cells(block), Status::ok);
  EXPECT_DOUBLE_EQ(planner.cell_cost(Cell{2, 1, 0}), 1.0 + 10000.0 / 3.0);
  r = planner.plan();
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.cost, free_cost);
  for (const Cell& c : r.cells)
    EXPECT_FALSE(c.x == 3 && c.y < 2);

  const std::vector<CellUpdate> unblock = {{Cell{3, 0, 0}, CellState::free},
                                           {Cell{3, 1, 0}, CellState::free}};
  ASSERT_EQ(planner.update_cells(unblock), Status::ok);
  EXPECT_DOUBLE_EQ(planner.cell_cost(Cell{2, 1, 0}), 1.0);  // no stale risk
  r = planner.plan();
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, free_cost);

  const std::vector<CellUpdate> outside = {{Cell{9, 0, 0}, CellState::free}};
  EXPECT_EQ(planner.update_cells(outside), Status::cell_out_of_map);
}

TEST(Planner, MovingTheStartKeepsTheGoal) {
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({"........", "........"}), no_risk()), Status::ok);
  ASSERT_EQ(planner.set_goal(Cell{7, 0, 0}), Status::ok);
  ASSERT_EQ(planner.set_start(Cell{0, 0, 0}), Status::ok);
  ASSERT_TRUE(planner.plan().ok());
  ASSERT_EQ(planner.set_start(Cell{3, 1, 0}), Status::ok);
  const PlanResult r = planner.plan();
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.cells.front(), (Cell{3, 1, 0}));
  EXPECT_DOUBLE_EQ(r.cost, 3.0 + std::sqrt(2.0));
  EXPECT_EQ(planner.set_start(Cell{8, 0, 0}), Status::start_out_of_map);
}

TEST(Planner, ThreeDimensionalBodyDiagonal) {
  GridGeometry g;
  g.size_x = g.size_y = g.size_z = 3;
  OccupancyGrid grid(g);
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  PlanResult r = planner.plan(Cell{0, 0, 0}, Cell{2, 2, 2});
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, 2.0 * std::sqrt(3.0));
  // Blocking one cell of the first move's 2x2x2 box forbids that move.
  grid.set(Cell{1, 0, 0}, CellState::occupied);
  ASSERT_EQ(planner.set_map(grid, no_risk()), Status::ok);
  r = planner.plan(Cell{0, 0, 0}, Cell{1, 1, 1});
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.cost, std::sqrt(3.0));
}

TEST(Planner, CopiesAreIndependent) {
  Planner a;
  ASSERT_EQ(a.set_map(from_rows({"....", "...."}), no_risk()), Status::ok);
  ASSERT_TRUE(a.plan(Cell{0, 0, 0}, Cell{3, 0, 0}).ok());
  Planner b = a;
  const std::vector<CellUpdate> wall = {{Cell{1, 0, 0}, CellState::occupied},
                                        {Cell{1, 1, 0}, CellState::occupied}};
  ASSERT_EQ(b.update_cells(wall), Status::ok);
  EXPECT_EQ(b.plan().status, Status::no_path);
  EXPECT_TRUE(a.plan().ok());
}

TEST(Planner, InterruptedSearchResumes) {
  GridGeometry g;
  g.size_x = g.size_y = 200;
  Planner planner;
  ASSERT_EQ(planner.set_map(OccupancyGrid(g), no_risk()), Status::ok);
  const PlanResult stopped = planner.plan(Cell{0, 0, 0}, Cell{199, 150, 0}, [] { return true; });
  EXPECT_EQ(stopped.status, Status::interrupted);
  const PlanResult r = planner.plan();
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.cost, 49.0 + 150.0 * std::sqrt(2.0), 1e-9);
}

TEST(Planner, MemoryIsAFewBytesPerCell) {
  GridGeometry g;
  g.size_x = g.size_y = 100;
  g.size_z = 10;
  Planner planner;
  ASSERT_EQ(planner.set_map(OccupancyGrid(g)), Status::ok);
  ASSERT_TRUE(planner.plan(Cell{0, 0, 0}, Cell{99, 99, 9}).ok());
  const double per_cell = static_cast<double>(planner.memory_bytes()) / 1e5;
  EXPECT_LT(per_cell, 8.0) << "the released D*+ spends about 12 KB per voxel";
}

TEST(Planner, SearchStateGrowsWithTheCellsASearchTouches) {
  const OccupancyGrid grid = test::flood_map(1000, 500);  // across x = 500: a flood
  CostParams params;
  params.risk_radius_cells = 0;
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);
  {
    // With the region bound, the goal behind the wall is proved unreachable from the regions'
    // doors alone: once the graph is made (by the first plan, when it has done about as much
    // work as the graph costs: detail/heuristic.hpp), a search touches a few cells, not a half
    // of the map.
    Planner bounded;
    bounded.set_region_bound(true);
    ASSERT_EQ(bounded.set_map(grid, params), Status::ok);
    EXPECT_EQ(bounded.plan(Cell{901, 901, 0}, Cell{20, 20, 0}).status, Status::no_path);
    const std::size_t before = bounded.memory_bytes();
    const PlanResult r = bounded.plan(Cell{901, 901, 0}, Cell{30, 30, 0});  // a fresh search
    EXPECT_EQ(r.status, Status::no_path);
    EXPECT_LT(r.stats.expansions, 1000u);
    EXPECT_LT(bounded.memory_bytes(), before + std::size_t{1'000'000});
  }
  planner.set_region_bound(false);  // the floods below are the octile bound's
  const std::size_t empty = planner.memory_bytes();
  // A short plan touches a few hundred cells: a few pages of search state.
  ASSERT_TRUE(planner.plan(Cell{10, 10, 0}, Cell{20, 20, 0}).ok());
  EXPECT_LT(planner.memory_bytes() - empty, std::size_t{100'000});
  // An unreachable goal: each search floods its half, and the one that finishes first proves
  // that there is no path: the forward search, allowed three times the backward search's work
  // (RaceOptions::forward_weight). The backward search keeps its state: 8 bytes for every cell it
  // touched (g; rhs only for the queued ones, in their queue entries), about a third of its
  // half; the forward search's pages are released.
  EXPECT_EQ(planner.plan(Cell{901, 901, 0}, Cell{20, 20, 0}).status, Status::no_path);
  EXPECT_GT(planner.memory_bytes() - empty, std::size_t{1'000'000});
  EXPECT_LT(planner.memory_bytes() - empty, std::size_t{4'000'000});
  // A new search reuses the pages.
  const std::size_t flooded = planner.memory_bytes();
  ASSERT_TRUE(planner.plan(Cell{10, 10, 0}, Cell{30, 30, 0}).ok());
  EXPECT_EQ(planner.memory_bytes(), flooded);
}

// A goal in unknown space past the frontier: the forward search from the start would expand
// every known cell cheaper than the crossing before it, while the backward search crosses first
// and wins. So the race gives the backward search the larger share there (detail/race.cpp,
// choose_shares): the plan costs at most (1 + 1/forward_weight) times the backward search alone,
// plus a turn. With the shares the other way round (the rule for goals in known space) the
// forward search would take forward_weight times the backward search's work on this map, about
// 3.5 times the bound below.
TEST(PlannerRace, AGoalInUnknownSpaceLetsTheBackwardSearchLead) {
  GridGeometry g;
  g.size_x = 400;
  g.size_y = 300;
  OccupancyGrid grid(g, CellState::unknown);
  grid.fill(Cell{0, 0, 0}, Cell{199, 299, 0}, CellState::free);  // the known part, x < 200
  const Cell start{20, 150, 0}, goal{260, 140, 0};               // 61 cells past the frontier
  Planner backward_only, raced;
  RaceOptions alone;
  alone.forward_search = false;
  ASSERT_EQ(backward_only.set_race_options(alone), Status::ok);
  ASSERT_EQ(backward_only.set_map(grid), Status::ok);
  ASSERT_EQ(raced.set_map(grid), Status::ok);
  const PlanResult a = backward_only.plan(start, goal);
  const PlanResult b = raced.plan(start, goal);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  EXPECT_NEAR(a.cost, b.cost, 1e-9 * a.cost);
  EXPECT_EQ(b.stats.forward_wins, 0u);
  const RaceOptions& o = raced.race_options();
  ASSERT_GT(a.stats.expansions, 4 * o.first_alone_expansions);  // a race, not a plan alone
  EXPECT_LE(b.stats.expansions,
            a.stats.expansions + a.stats.expansions / o.forward_weight + o.turn_expansions);
}

}  // namespace
}  // namespace dsp

namespace dsp {
namespace {

// Regression: after this update a stale vertex's key equals the start's up to rounding; the
// optimized loop used to stop there and the walk along g found no path (the fresh cost is
// 3 + 2 sqrt 2).
TEST(Planner, ReplanAfterARoundingTieMatchesAFreshSearch) {
  CostParams p;
  p.risk_radius_cells = 0;
  p.unknown_cost = 10.0;
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({".#..", "....", "....", "..##", "...."}), p), Status::ok);
  ASSERT_TRUE(planner.plan(Cell{3, 0, 0}, Cell{0, 4, 0}).ok());
  const std::vector<CellUpdate> change = {{Cell{0, 3, 0}, CellState::occupied}};
  ASSERT_EQ(planner.update_cells(change), Status::ok);
  const PlanResult incremental = planner.plan();
  Planner fresh;
  ASSERT_EQ(fresh.set_map(planner.grid(), p), Status::ok);
  const PlanResult expected = fresh.plan(Cell{3, 0, 0}, Cell{0, 4, 0});
  ASSERT_TRUE(expected.ok());
  ASSERT_TRUE(incremental.ok()) << to_string(incremental.status);
  EXPECT_NEAR(incremental.cost, expected.cost, 1e-12);
  EXPECT_NEAR(expected.cost, 3.0 + 2.0 * std::sqrt(2.0), 1e-12);
}

// ---- update_map: whole new maps, growth and shrinking ----------------------------------------

/// `rows` as a grid whose cell (0, 0) lies at world (x0, y0) (resolution 1).
OccupancyGrid from_rows_at(const std::vector<std::string>& rows, double x0, double y0) {
  OccupancyGrid grid = from_rows(rows);
  GridGeometry g = grid.geometry();
  g.origin_m = Point{x0, y0, 0.0};
  OccupancyGrid moved(g);
  for (std::size_t i = 0; i < grid.size(); ++i)
    moved.set(g.cell(i), grid[i]);
  return moved;
}

TEST(PlannerUpdateMap, SameBoundsFindsTheChangedCells) {
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({".....", ".....", "....."}), no_risk()), Status::ok);
  const PlanResult first = planner.plan(Cell{0, 1, 0}, Cell{4, 1, 0});
  ASSERT_TRUE(first.ok());
  EXPECT_DOUBLE_EQ(first.cost, 4.0);
  ASSERT_EQ(planner.update_map(from_rows({".....", "..#..", "....."})), Status::ok);
  const PlanResult second = planner.plan();
  ASSERT_TRUE(second.ok());
  EXPECT_DOUBLE_EQ(second.cost, 2.0 + 2.0 * std::sqrt(2.0));
  EXPECT_EQ(second.stats.repairs, 0u);
}

TEST(PlannerUpdateMap, GrowthOpensAShorterWayAndKeepsWorldPositions) {
  // A wall with its only gap at the top row; the map then grows by two rows at the bottom
  // (y = -2, -1 in world terms, so the origin moves) where the wall is open.
  Planner planner;
  ASSERT_EQ(
      planner.set_map(from_rows_at({"..#..", "..#..", "..#..", "....."}, 0.0, 0.0), no_risk()),
      Status::ok);
  const PlanResult before = planner.plan(Cell{0, 0, 0}, Cell{4, 0, 0});
  ASSERT_TRUE(before.ok());
  EXPECT_DOUBLE_EQ(before.cost, 4.0 + 2.0 * std::sqrt(2.0) + 2.0);
  ASSERT_EQ(planner.update_map(
                from_rows_at({".....", ".....", "..#..", "..#..", "..#..", "....."}, 0.0, -2.0)),
            Status::ok);
  // The same world cells: y shifted by two.
  EXPECT_EQ(planner.start(), std::optional<Cell>(Cell{0, 2, 0}));
  EXPECT_EQ(planner.goal(), std::optional<Cell>(Cell{4, 2, 0}));
  const PlanResult after = planner.plan();
  ASSERT_TRUE(after.ok());
  EXPECT_DOUBLE_EQ(after.cost, 2.0 + 2.0 * std::sqrt(2.0));
  EXPECT_EQ(after.cells.front(), (Cell{0, 2, 0}));
  EXPECT_EQ(after.stats.repairs, 0u);
}

TEST(PlannerUpdateMap, ShrinkingRemovesPathsThroughTheCellsThatLeft) {
  // The only way around the wall is row 0; the new map drops it.
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({".....", "..#..", "..#.."}), no_risk()), Status::ok);
  ASSERT_TRUE(planner.plan(Cell{0, 2, 0}, Cell{4, 2, 0}).ok());
  ASSERT_EQ(planner.update_map(from_rows_at({"..#..", "..#.."}, 0.0, 1.0)), Status::ok);
  const PlanResult r = planner.plan();
  EXPECT_EQ(r.status, Status::no_path);
  // The vertices next to the removed row were repaired, so no fallback pass was needed.
  EXPECT_EQ(r.stats.repairs, 0u);
}

TEST(PlannerUpdateMap, AGoalThatLeavesTheMapIsCleared) {
  Planner planner;
  ASSERT_EQ(planner.set_map(from_rows({"....", "...."}), no_risk()), Status::ok);
  ASSERT_TRUE(planner.plan(Cell{0, 0, 0}, Cell{3, 1, 0}).ok());
  ASSERT_EQ(planner.update_map(from_rows_at({"...", "..."}, 0.0, 0.0)), Status::ok);
  EXPECT_FALSE(planner.goal().has_value());
  EXPECT_EQ(planner.plan().status, Status::no_goal);
  ASSERT_EQ(planner.set_goal(Cell{2, 1, 0}), Status::ok);
  const PlanResult r = planner.plan();
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.cost, 1.0 + std::sqrt(2.0));
}

TEST(Planner, CellValuesThatAreNoCellStateAreRefused) {
  // A binding or a cast can put any byte in a CellState; the planner refuses it everywhere.
  const auto bogus = static_cast<CellState>(7);
  OccupancyGrid grid = from_rows({"...", "..."});
  Planner planner;
  ASSERT_EQ(planner.set_map(grid), Status::ok);
  const std::vector<CellUpdate> bad = {{Cell{0, 0, 0}, CellState::occupied},
                                       {Cell{1, 1, 0}, bogus}};
  EXPECT_EQ(planner.update_cells(bad), Status::invalid_parameters);
  EXPECT_EQ(planner.grid().at(Cell{0, 0, 0}), CellState::free) << "nothing of the batch applied";
  OccupancyGrid broken = grid;
  broken.set(Cell{2, 1, 0}, bogus);
  EXPECT_EQ(planner.update_map(broken), Status::invalid_parameters);
  Planner other;
  EXPECT_EQ(other.set_map(broken), Status::invalid_parameters);
  EXPECT_FALSE(other.has_map());
  EXPECT_TRUE(planner.plan(Cell{0, 0, 0}, Cell{2, 1, 0}).ok()) << "the first map is kept";
}

}  // namespace
}  // namespace dsp
