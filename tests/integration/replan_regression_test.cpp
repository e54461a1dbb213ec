// Regression test of the replan blow-up (shared/repro/replan-blowup): a real OctoMap with much
// unknown space (geb079.bt), one query and 15 batches of 30 changed cells near its path. Each
// stage's incremental replan must cost what a fresh search costs, and expand at most twice the
// vertices the fresh search of the same stage expands: D* Lite expands a vertex at most twice
// per call, and before the fix (keys that are equal in exact arithmetic rounded apart) stage 8
// expanded 12.1 M vertices against the fresh search's 148 k.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/updates.hpp"
#include "dsp/planner.hpp"

namespace dsp {
namespace {

const std::string kData = DSP_TEST_DATA_DIR;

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

}  // namespace
}  // namespace dsp
