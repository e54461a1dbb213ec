// The planner under allocation failure: a replaced global operator new throws std::bad_alloc for
// large blocks on demand, so the out_of_memory paths run for real. Its own executable, since the
// replacement applies to the whole program.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>

#include "core/flood_map.hpp"
#include "dsp/planner.hpp"

namespace {

std::size_t g_fail_above = 0;  ///< 0: never fail; else blocks larger than this throw

}  // namespace

void* operator new(std::size_t n) {
  if (g_fail_above != 0 && n > g_fail_above)
    throw std::bad_alloc();
  if (void* p = std::malloc(n == 0 ? 1 : n))
    return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace dsp {
namespace {

/// Allocations above `bytes` fail while this lives.
struct FailAbove {
  explicit FailAbove(std::size_t bytes) { g_fail_above = bytes; }
  ~FailAbove() { g_fail_above = 0; }
  FailAbove(const FailAbove&) = delete;
  FailAbove& operator=(const FailAbove&) = delete;
};

OccupancyGrid open_grid(std::int32_t sx, std::int32_t sy) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  return OccupancyGrid(g);
}

TEST(OutOfMemory, SetMapReportsItAndHoldsNoMap) {
  Planner planner;
  const OccupancyGrid grid = open_grid(200, 200);
  {
    const FailAbove guard(50'000);  // the 202 x 202 cost codes take about 82 kB
    EXPECT_EQ(planner.set_map(grid), Status::out_of_memory);
  }
  EXPECT_FALSE(planner.has_map());
  EXPECT_EQ(planner.plan().status, Status::no_map);
  // Memory back: the same planner works.
  ASSERT_EQ(planner.set_map(grid), Status::ok);
  EXPECT_TRUE(planner.plan(Cell{0, 0, 0}, Cell{199, 199, 0}).ok());
}

TEST(OutOfMemory, APlanThatCannotGrowItsQueueSearchesAfreshNextTime) {
  CostParams params;
  params.risk_radius_cells = 0;
  Planner planner;
  ASSERT_EQ(planner.set_map(open_grid(300, 300), params), Status::ok);
  ASSERT_EQ(planner.set_goal(Cell{299, 299, 0}), Status::ok);
  ASSERT_EQ(planner.set_start(Cell{0, 0, 0}), Status::ok);
  {
    const FailAbove guard(16'000);  // the queue's heap outgrows this within a few hundred entries
    const PlanResult r = planner.plan();
    EXPECT_EQ(r.status, Status::out_of_memory);
    EXPECT_TRUE(r.cells.empty());
  }
  EXPECT_TRUE(planner.has_map());
  const PlanResult again = planner.plan();
  ASSERT_TRUE(again.ok());
  EXPECT_NEAR(again.cost, 299.0 * std::sqrt(2.0), 1e-9);
}

TEST(OutOfMemory, GrowthThatCannotAllocateReportsItAndHoldsNoMap) {
  Planner planner;
  ASSERT_EQ(planner.set_map(open_grid(100, 100)), Status::ok);
  ASSERT_TRUE(planner.plan(Cell{0, 0, 0}, Cell{99, 99, 0}).ok());
  OccupancyGrid bigger = open_grid(400, 400);  // allocated before the failures start
  {
    const FailAbove guard(200'000);  // the cost codes of a 400 x 400 box take over 320 kB
    EXPECT_EQ(planner.update_map(std::move(bigger)), Status::out_of_memory);
  }
  EXPECT_FALSE(planner.has_map());
}

TEST(OutOfMemory, ASearchMemoryLimitStopsAFloodAndKeepsTheMap) {
  const OccupancyGrid grid = test::flood_map(1000, 500);  // across x = 500: a flood
  CostParams params;
  params.risk_radius_cells = 0;
  Planner planner;
  ASSERT_EQ(planner.set_map(grid, params), Status::ok);
  // The region bound proves the far goal unreachable without a flood (no door crosses the
  // wall): the flood this test bounds is the octile bound's.
  planner.set_region_bound(false);
  planner.set_search_memory_limit(4'000'000);  // each search's flood needs about 4 MB
  EXPECT_EQ(planner.search_memory_limit(), 4'000'000u);
  const PlanResult flood = planner.plan(Cell{901, 901, 0}, Cell{20, 20, 0});
  EXPECT_EQ(flood.status, Status::out_of_memory);
  EXPECT_LE(planner.memory_bytes(), std::size_t{4'000'000} + 2'200'000);  // + the cost codes
  // A plan that fits still works on the same planner, and map changes are not bounded.
  const PlanResult near = planner.plan(Cell{30, 30, 0}, Cell{20, 20, 0});
  ASSERT_TRUE(near.ok());
  EXPECT_NEAR(near.cost, 10.0 * std::sqrt(2.0), 1e-9);
  const CellUpdate wall[] = {{Cell{25, 25, 0}, CellState::occupied}};
  EXPECT_EQ(planner.update_cells(wall), Status::ok);
  EXPECT_TRUE(planner.plan().ok());
  // Without the limit the flood runs to its end.
  planner.set_search_memory_limit(0);
  EXPECT_EQ(planner.plan(Cell{901, 901, 0}, Cell{20, 20, 0}).status, Status::no_path);
}

TEST(OutOfMemory, EstimateCoversTheArrays) {
  GridGeometry g;
  g.size_x = 100;
  g.size_y = 100;
  g.size_z = 10;
  // From the geometry alone: a 4-byte table entry per block of 8^3 cells of the grid and of the
  // 102 x 102 x 12 padded box, and for each of the three searches (backward, the fresh one raced
  // against a repair, forward) its page table, 8 bytes per 64 cells of the box in 4 kB parts (a
  // small table is committed when made), and its bitmap, a bit per part in 8-byte words.
  const std::uint64_t box = 102u * 102u * 12u;
  const std::uint64_t table_parts = ((box + 63u) / 64u * 8u + 4095u) / 4096u;
  EXPECT_EQ(Planner::memory_estimate(g),
            (100'000u + box) / 512u * 4u + 8u +
                3u * (table_parts * 4096u + (table_parts + 63u) / 64u * 8u));
  EXPECT_EQ(Planner::memory_estimate(GridGeometry{}), 0u);  // invalid geometry
  // A grid of known space: every block of codes is allocated, and the estimate covers them.
  const OccupancyGrid known(g, CellState::free);
  Planner planner;
  ASSERT_EQ(planner.set_map(known), Status::ok);
  EXPECT_LE(planner.memory_bytes() + planner.grid().memory_bytes(),
            Planner::memory_estimate(known));
  EXPECT_GE(Planner::memory_estimate(known), box * 2u);
  // Unknown space with one obstacle: only the blocks within the risk radius of it are
  // allocated, and the estimate follows them, not the box.
  OccupancyGrid rock(g, CellState::unknown);
  rock.set(Cell{50, 50, 5}, CellState::occupied);
  ASSERT_EQ(planner.set_map(rock), Status::ok);
  EXPECT_LE(planner.memory_bytes() + planner.grid().memory_bytes(), Planner::memory_estimate(rock));
  EXPECT_LT(Planner::memory_estimate(rock), Planner::memory_estimate(known) / 4u);
}

}  // namespace
}  // namespace dsp
