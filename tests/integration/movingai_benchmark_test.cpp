// Optimality on real benchmark data nobody here wrote: the Moving AI 2D maps and the Warframe 3D
// maps, with the published optimal lengths of their scenario files.
//
// With r = 0 and no unknown cells, a D*+ path's cost is its length in cells, so every path must be
// legal (8/26-connected, no cell of a move's box blocked) and as long as the published optimum
// (printed to about 6 significant digits: compared within 1e-3 relative).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "dsp/io/scenario.hpp"

namespace {

const std::string kData = DSP_TEST_DATA_DIR;

/// Checks a path against the grid's states directly (not through the planner), returning its
/// length in cells, or a negative value with `why` set when a move is illegal.
double legal_length(const dsp::OccupancyGrid& grid, const std::vector<dsp::Cell>& cells,
                    std::string& why) {
  const dsp::GridGeometry& geo = grid.geometry();
  auto blocked = [&](const dsp::Cell& c) {
    return !geo.contains(c) || grid.at(c) == dsp::CellState::occupied;
  };
  double length = 0.0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (blocked(cells[i])) {
      why = "cell " + std::to_string(i) + " is blocked";
      return -1.0;
    }
    if (i == 0)
      continue;
    const dsp::Cell& a = cells[i - 1];
    const dsp::Cell& b = cells[i];
    const int dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
    if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != 1) {
      why = "move " + std::to_string(i) + " is not to a neighbour";
      return -1.0;
    }
    for (int ax : {0, dx}) {
      for (int ay : {0, dy}) {
        for (int az : {0, dz}) {
          if (blocked(dsp::Cell{a.x + ax, a.y + ay, a.z + az})) {
            why = "move " + std::to_string(i) + " cuts a blocked corner";
            return -1.0;
          }
        }
      }
    }
    length += std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
  }
  return length;
}

struct Outcome {
  std::size_t checked = 0;
  std::vector<std::string> failures;
};

/// Plans every `every`-th scenario of `scen` on `map`, split over the machine's cores (one
/// planner per thread), and checks each result.
Outcome check_scenarios(const std::string& map_path, const std::string& scen_path,
                        std::size_t every) {
  Outcome outcome;
  auto map = dsp::io::read_map(map_path);
  if (!map) {
    outcome.failures.push_back(map.error());
    return outcome;
  }
  auto scen = dsp::io::read_scenario(scen_path);
  if (!scen) {
    outcome.failures.push_back(scen.error());
    return outcome;
  }
  std::vector<dsp::io::Query> queries;
  for (std::size_t i = 0; i < scen.value().size(); i += every)
    queries.push_back(scen.value()[i]);

  const dsp::OccupancyGrid& grid = map.value();
  dsp::CostParams params;
  params.risk_radius_cells = 0;
  const unsigned threads = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  auto worker = [&] {
    dsp::Planner planner;
    if (planner.set_map(grid, params) != dsp::Status::ok) {
      std::lock_guard<std::mutex> lock(mutex);
      outcome.failures.push_back("set_map failed");
      return;
    }
    for (std::size_t i = next++; i < queries.size(); i = next++) {
      const dsp::io::Query& q = queries[i];
      const dsp::PlanResult r = planner.plan(q.start, q.goal);
      std::ostringstream fail;
      if (!r.ok()) {
        fail << "status " << dsp::to_string(r.status);
      } else {
        std::string why;
        const double legal = legal_length(grid, r.cells, why);
        const double optimum = *q.optimal_length;
        const double tol = 1e-3 * std::max(1.0, optimum);
        if (legal < 0.0) {
          fail << why;
        } else if (!(r.cells.front() == q.start) || !(r.cells.back() == q.goal)) {
          fail << "path does not join start and goal";
        } else if (std::abs(legal - optimum) > tol) {
          fail << "length " << legal << " != published " << optimum;
        } else if (std::abs(r.length_cells - legal) > 1e-9 * legal ||
                   std::abs(r.cost - legal) > 1e-9 * std::max(1.0, legal)) {
          fail << "reported length " << r.length_cells << " / cost " << r.cost << " != path length "
               << legal;
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++outcome.checked;
      if (!fail.str().empty()) {
        std::ostringstream line;
        line << "scenario " << i * every << " (" << q.start.x << "," << q.start.y << ","
             << q.start.z << ") -> (" << q.goal.x << "," << q.goal.y << "," << q.goal.z
             << "): " << fail.str();
        outcome.failures.push_back(line.str());
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back(worker);
  for (auto& t : pool)
    t.join();
  return outcome;
}

void expect_all_optimal(const std::string& map_path, const std::string& scen_path,
                        std::size_t every, std::size_t minimum_count) {
  const Outcome o = check_scenarios(map_path, scen_path, every);
  EXPECT_GE(o.checked, minimum_count);
  EXPECT_TRUE(o.failures.empty()) << o.failures.size() << " failures; first: "
                                  << (o.failures.empty() ? "" : o.failures.front());
}

class MovingAi2d : public ::testing::TestWithParam<const char*> {};

TEST_P(MovingAi2d, EveryScenarioMatchesPublishedOptimum) {
  const std::string base = kData + "/movingai/2d/" + GetParam() + ".map";
  // Scenario files list one line per problem after "version 1": all of them are checked.
  auto scen = dsp::io::read_scenario(base + ".scen");
  ASSERT_TRUE(scen) << scen.error();
  expect_all_optimal(base, base + ".scen", 1, scen.value().size());
}

INSTANTIATE_TEST_SUITE_P(Maps, MovingAi2d,
                         ::testing::Values("arena", "den201d", "lak303d", "Berlin_0_256",
                                           "random512-10-0", "maze512-1-0"),
                         [](const auto& param_info) {
                           std::string name = param_info.param;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Warframe3d, SimpleEveryScenarioMatchesPublishedOptimum) {
  const std::string base = kData + "/movingai/3d/Simple.3dmap";
  expect_all_optimal(base, base + ".3dscen", 1, 10000);
}

TEST(Warframe3d, ComplexEveryScenarioMatchesPublishedOptimum) {
  const std::string base = kData + "/movingai/3d/Complex.3dmap";
  expect_all_optimal(base, base + ".3dscen", 1, 10000);
}

}  // namespace
