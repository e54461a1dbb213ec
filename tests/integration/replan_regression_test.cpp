// Regression test of the replan blow-up (shared/repro/replan-blowup): a real OctoMap with much
// unknown space (geb079.bt), one query and 15 batches of 30 changed cells near its path. Each
// stage's incremental replan must cost what a fresh search costs, and expand at most twice the
// vertices the fresh search of the same stage expands: D* Lite expands a vertex at most twice
// per call, and before the fix (keys that are equal in exact arithmetic rounded apart) stage 8
// expanded 12.1 M vertices against the fresh search's 148 k.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/updates.hpp"
#include "dsp/planner.hpp"

namespace dsp {
namespace {

const std::string kData = DSP_TEST_DATA_DIR;

std::vector<Cell> all_cells_of(const GridGeometry& g) {
  std::vector<Cell> out;
  for (std::int32_t z = 0; z < g.size_z; ++z)
    for (std::int32_t y = 0; y < g.size_y; ++y)
      for (std::int32_t x = 0; x < g.size_x; ++x)
        out.push_back(Cell{x, y, z});
  return out;
}

TEST(ReplanRegression, Geb079StagesStayWithinTwiceTheFreshSearch) {
  io::Result<OccupancyGrid> map = io::read_map(kData + "/octomap/geb079.bt");
  ASSERT_TRUE(map.ok()) << map.error();
  const OccupancyGrid grid = map.value();
  io::Result<std::vector<io::UpdateBatch>> batches =
      io::read_updates(kData + "/octomap/geb079_replan.updates", grid.geometry());
  ASSERT_TRUE(batches.ok()) << batches.error();
  ASSERT_EQ(batches.value().size(), 15u);

  const Cell start{380, 30, 9}, goal{191, 44, 9};
  Planner incremental;
  ASSERT_EQ(incremental.set_map(grid), Status::ok);
  const PlanResult first = incremental.plan(start, goal);
  ASSERT_TRUE(first.ok());

  OccupancyGrid current = grid;
  std::uint64_t total_incremental = 0, total_fresh = 0;
  for (std::size_t stage = 0; stage < batches.value().size(); ++stage) {
    SCOPED_TRACE("stage " + std::to_string(stage + 1));
    const io::UpdateBatch& batch = batches.value()[stage];
    ASSERT_EQ(incremental.update_cells(batch), Status::ok);
    for (const CellUpdate& u : batch)
      current.set(u.cell, u.state);
    const PlanResult inc = incremental.plan();
    Planner fresh_planner;
    ASSERT_EQ(fresh_planner.set_map(current), Status::ok);
    const PlanResult fresh = fresh_planner.plan(start, goal);
    ASSERT_EQ(inc.status, fresh.status);
    if (!fresh.ok())
      continue;
    EXPECT_NEAR(inc.cost, fresh.cost, 1e-9 * fresh.cost);
    EXPECT_EQ(inc.stats.safety_restarts, 0u);
    // A repair races a fresh search after its first 256 expansions, turn about in turns of 256.
    EXPECT_LE(inc.stats.expansions, 2 * fresh.stats.expansions + 512)
        << "incremental " << inc.stats.expansions << ", fresh " << fresh.stats.expansions;
    total_incremental += inc.stats.expansions;
    total_fresh += fresh.stats.expansions;
  }
  EXPECT_LT(total_incremental, total_fresh);
}

TEST(ReplanRegression, Geb079StagesWithARobotRadiusEqualFreshSearches) {
  io::Result<OccupancyGrid> map = io::read_map(kData + "/octomap/geb079.bt");
  ASSERT_TRUE(map.ok()) << map.error();
  const OccupancyGrid grid = map.value();
  io::Result<std::vector<io::UpdateBatch>> batches =
      io::read_updates(kData + "/octomap/geb079_replan.updates", grid.geometry());
  ASSERT_TRUE(batches.ok()) << batches.error();
  const Cell start{380, 30, 9}, goal{191, 44, 9};
  for (const double cells : {1.0, 2.0}) {
    CostParams params;
    params.robot_radius_m = cells * grid.geometry().resolution_m;
    SCOPED_TRACE("robot radius " + std::to_string(cells) + " cells");
    Planner incremental;
    ASSERT_EQ(incremental.set_map(grid, params), Status::ok);
    ASSERT_TRUE(incremental.plan(start, goal).ok());
    OccupancyGrid current = grid;
    std::size_t paths = 0;
    for (std::size_t stage = 0; stage < batches.value().size(); ++stage) {
      SCOPED_TRACE("stage " + std::to_string(stage + 1));
      const io::UpdateBatch& batch = batches.value()[stage];
      ASSERT_EQ(incremental.update_cells(batch), Status::ok);
      for (const CellUpdate& u : batch)
        current.set(u.cell, u.state);
      const PlanResult inc = incremental.plan();
      Planner fresh_planner;
      ASSERT_EQ(fresh_planner.set_map(current, params), Status::ok);
      const PlanResult fresh = fresh_planner.plan(start, goal);
      ASSERT_EQ(inc.status, fresh.status);
      for (const Cell& c :
           stage % 7 == 0 ? all_cells_of(current.geometry()) : std::vector<Cell>{}) {
        if (incremental.cell_cost(c) != fresh_planner.cell_cost(c)) {
          ADD_FAILURE() << "cost layer differs at (" << c.x << "," << c.y << "," << c.z << ")";
          break;
        }
      }
      if (!fresh.ok())
        continue;
      ++paths;
      EXPECT_NEAR(inc.cost, fresh.cost, 1e-9 * fresh.cost);
      EXPECT_EQ(inc.stats.safety_restarts, 0u);
    }
    EXPECT_GE(paths, 5u);  // the other stages have no path, or the start in the clearance
  }
}

}  // namespace
}  // namespace dsp
