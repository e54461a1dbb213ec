// Soak test: one long-lived Planner replans thousands of times while a robot explores a world
// whose obstacles keep moving. Every replan must cost exactly what a fresh search on the robot's
// current map costs, and the process's memory must stay flat once the planner is warmed up.
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dsp/planner.hpp"
#include "dsp/sim/sensor.hpp"
#include "property/oracle.hpp"

// AddressSanitizer keeps freed blocks in quarantine, so resident memory grows under it by
// design; there LeakSanitizer checks for leaks instead of the RSS bound below.
#if defined(__SANITIZE_ADDRESS__)
#define DSP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DSP_UNDER_ASAN 1
#endif
#endif

namespace dsp::test {
namespace {

/// Resident set size in bytes, from /proc/self/statm (0 where it cannot be read).
std::size_t resident_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr)
    return 0;
  unsigned long pages_total = 0, pages_resident = 0;
  const int n = std::fscanf(f, "%lu %lu", &pages_total, &pages_resident);
  std::fclose(f);
  return n == 2 ? pages_resident * 4096ul : 0;
}

std::optional<Cell> random_free(std::mt19937& rng, const OccupancyGrid& truth) {
  return random_cell_in(rng, truth, {CellState::free});
}

TEST(Soak, ThousandsOfReplansStayOptimalAndMemoryStaysFlat) {
  std::mt19937 rng(20261212);
  GridGeometry g;
  g.size_x = 64;
  g.size_y = 64;
  OccupancyGrid truth = random_grid(rng, g, 0.18, 0.0);
  OccupancyGrid map(g, CellState::unknown);
  CostParams params;
  params.unknown_cost = 40.0;  // unknown space is worth exploring in this test
  Planner planner;
  ASSERT_EQ(planner.set_map(map, params), Status::ok);

  constexpr int kReplans = 3000;
  constexpr int kWarmUp = 500;
  std::size_t rss_after_warm_up = 0, planner_bytes_after_warm_up = 0;
  int replans = 0, missions = 0, reached = 0, no_path = 0, fresh_mismatches = 0;
  std::vector<CellUpdate> changes;
  while (replans < kReplans && !HasFailure()) {
    // A new mission: a new goal (a fresh search) on the map the robot has built so far.
    std::optional<Cell> start = random_free(rng, truth), goal = random_free(rng, truth);
    ASSERT_TRUE(start && goal);
    ++missions;
    ASSERT_EQ(planner.set_goal(*goal), Status::ok);
    Cell robot = *start;
    for (int step = 0; step < 400 && replans < kReplans; ++step) {
      // The world moves: every few steps some obstacles appear and others vanish.
      if (step % 7 == 3) {
        for (int k = 0; k < 6; ++k) {
          const Cell c = random_cell(rng, g);
          if (!(c == robot) && !(c == *goal))
            truth.set(c,
                      truth.at(c) == CellState::occupied ? CellState::free : CellState::occupied);
        }
      }
      changes.clear();
      sim::sense(truth, map, robot, 6.0, changes);
      ASSERT_EQ(planner.update_cells(changes), Status::ok);
      ASSERT_EQ(planner.set_start(robot), Status::ok);
      const PlanResult r = planner.plan();
      ++replans;

      Planner fresh;
      ASSERT_EQ(fresh.set_map(map, params), Status::ok);
      const PlanResult f = fresh.plan(robot, *goal);
      if (r.status != f.status || (r.ok() && !rel_near(f.cost, r.cost, 1e-9))) {
        ++fresh_mismatches;
        ADD_FAILURE() << "replan " << replans << ": incremental " << to_string(r.status) << " "
                      << r.cost << ", fresh " << to_string(f.status) << " " << f.cost;
      }
      if (replans == kWarmUp) {
        rss_after_warm_up = resident_bytes();
        planner_bytes_after_warm_up = planner.memory_bytes();
      }
      if (!r.ok()) {
        ++no_path;
        break;
      }
      if (r.cells.size() < 2) {
        ++reached;
        break;
      }
      const Cell next = r.cells[1];
      if (truth.at(next) == CellState::occupied)
        continue;  // seen next step: the sensor marks it and the planner detours
      robot = next;
    }
  }
  EXPECT_EQ(replans, kReplans);
  EXPECT_EQ(fresh_mismatches, 0);
  EXPECT_GT(reached, 5) << "missions " << missions << ", no path " << no_path;
  // Flat memory: the planner's arrays and queue do not grow after the warm-up beyond the
  // capacity a larger search needs once, and the process does not grow by more than a few MB.
  EXPECT_LE(planner.memory_bytes(), planner_bytes_after_warm_up + 64 * 1024);
  const std::size_t rss_end = resident_bytes();
#ifdef DSP_UNDER_ASAN
  rss_after_warm_up = 0;
#endif
  if (rss_after_warm_up != 0 && rss_end != 0) {
    EXPECT_LT(rss_end, rss_after_warm_up + 4u * 1024u * 1024u)
        << "resident memory grew from " << rss_after_warm_up << " to " << rss_end << " bytes";
  }
}

}  // namespace
}  // namespace dsp::test
