// Property test: incremental replanning. After random cell changes and start moves, the repaired
// search of one Planner must cost exactly what a fresh Planner on the changed map and the
// Dijkstra oracle find. Also the failure statuses of the incremental API and the stop condition.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

/// Collects updates for distinct cells (a later change of the same cell replaces an earlier one)
/// and applies them to the test's own copy of the map.
class UpdateBatch {
 public:
  explicit UpdateBatch(OccupancyGrid& model) : model_(model) {}

  void set(const Cell& c, CellState s) {
    if (inside(model_.geometry(), c)) {
      states_[linear_index(model_.geometry(), c)] = {c, s};
    }
  }

  /// The updates, in a random order; the model is changed accordingly.
  std::vector<CellUpdate> take(std::mt19937& rng) {
    std::vector<CellUpdate> out;
    for (const auto& [i, u] : states_) {
      out.push_back(u);
      model_.set(u.cell, u.state);
    }
    std::shuffle(out.begin(), out.end(), rng);
    states_.clear();
    return out;
  }

 private:
  OccupancyGrid& model_;
  std::map<std::size_t, CellUpdate> states_;
};

CellState random_blocking_state(std::mt19937& rng) {
  return chance(rng, 0.75) ? CellState::occupied : CellState::unknown;
}

/// One random batch of changes: scattered cells, clusters, cells on and next to the path,
/// occupied cells freed next to the path (opening shortcuts) and unknown cells becoming known.
void random_changes(std::mt19937& rng, const OccupancyGrid& model, const std::vector<Cell>& path,
                    UpdateBatch& batch) {
  const GridGeometry& g = model.geometry();
  const std::vector<Cell> offsets = neighbour_offsets(g);
  const int kinds = uniform_int(rng, 1, 3);
  for (int k = 0; k < kinds; ++k) {
    switch (uniform_int(rng, 0, 5)) {
      case 0: {  // scattered cells, any state (no-op changes included)
        const int n = uniform_int(rng, 1, 8);
        for (int j = 0; j < n; ++j) {
          batch.set(random_cell(rng, g), random_state(rng, 0.5, 0.25));
        }
        break;
      }
      case 1: {  // a cluster: a box of up to 5x5(x5) cells
        const Cell centre = random_cell(rng, g);
        const std::int32_t h = uniform_int(rng, 0, 2);
        const std::int32_t hz = g.size_z == 1 ? 0 : h;
        const CellState s = chance(rng, 0.7) ? CellState::occupied : random_state(rng, 0.0, 0.5);
        for (std::int32_t dz = -hz; dz <= hz; ++dz) {
          for (std::int32_t dy = -h; dy <= h; ++dy) {
            for (std::int32_t dx = -h; dx <= h; ++dx) {
              batch.set(Cell{centre.x + dx, centre.y + dy, centre.z + dz}, s);
            }
          }
        }
        break;
      }
      case 2: {  // on the path or next to it
        if (path.size() < 3) {
          break;
        }
        const int n = uniform_int(rng, 1, 4);
        for (int j = 0; j < n; ++j) {
          const std::size_t i = static_cast<std::size_t>(
              uniform_int(rng, 1, static_cast<std::int32_t>(path.size()) - 2));
          Cell c = path[i];
          if (chance(rng, 0.6)) {
            c = add(c, offsets[static_cast<std::size_t>(
                           uniform_int(rng, 0, static_cast<std::int32_t>(offsets.size()) - 1))]);
          }
          batch.set(c, random_blocking_state(rng));
        }
        break;
      }
      case 3: {  // occupied -> free near the path (shortcuts) or anywhere
        std::vector<Cell> occupied;
        for (const Cell& c : all_cells(g)) {
          if (state_at(model, c) != CellState::occupied) {
            continue;
          }
          const bool near_path = std::any_of(path.begin(), path.end(),
                                             [&](const Cell& p) { return chebyshev(p, c) <= 2; });
          if (near_path || path.empty() || chance(rng, 0.1)) {
            occupied.push_back(c);
          }
        }
        std::shuffle(occupied.begin(), occupied.end(), rng);
        const std::size_t n = static_cast<std::size_t>(uniform_int(rng, 1, 12));
        for (std::size_t j = 0; j < std::min(n, occupied.size()); ++j) {
          batch.set(occupied[j], chance(rng, 0.85) ? CellState::free : CellState::unknown);
        }
        break;
      }
      case 4: {  // unknown cells get known
        for (int j = 0; j < 10; ++j) {
          if (const auto c = random_cell_in(rng, model, {CellState::unknown})) {
            batch.set(*c, chance(rng, 0.8) ? CellState::free : CellState::occupied);
          }
        }
        break;
      }
      default: {  // a wall segment across the path
        if (path.empty()) {
          break;
        }
        const Cell c = path[path.size() / 2];
        const bool along_x = chance(rng, 0.5);
        const std::int32_t len = uniform_int(rng, 1, 6);
        for (std::int32_t d = -len; d <= len; ++d) {
          batch.set(along_x ? Cell{c.x + d, c.y, c.z} : Cell{c.x, c.y + d, c.z},
                    CellState::occupied);
        }
        break;
      }
    }
  }
}

/// Plans with `planner` (incremental) and checks it against the oracle and a fresh planner on
/// Planner::grid(). Returns the result of the incremental plan.
PlanResult plan_and_check(Planner& planner, const OccupancyGrid& model, const CostParams& params,
                          const Cell& start, const Cell& goal) {
  const PlanResult r = planner.plan();
  EXPECT_TRUE(planner.grid() == model) << "Planner::grid() differs from the updated map";
  const std::vector<double> costs = brute_cell_costs(model, params);
  const Expectation e = expected_plan(model, costs, start, goal);
  {
    SCOPED_TRACE("incremental plan");
    check_plan(r, model, costs, start, goal, e);
  }
  Planner fresh;
  EXPECT_EQ(fresh.set_map(planner.grid(), params), Status::ok);
  const PlanResult f = fresh.plan(start, goal);
  {
    SCOPED_TRACE("fresh plan");
    check_plan(f, model, costs, start, goal, e);
  }
  EXPECT_EQ(std::string(dsp::to_string(r.status)), std::string(dsp::to_string(f.status)))
      << "incremental vs fresh status";
  if (r.ok() && f.ok()) {
    EXPECT_TRUE(rel_near(f.cost, r.cost, 1e-9)) << "incremental vs fresh cost";
  }
  return r;
}

/// With `eager`, the planner under test races its searches from the first expansion, in turns of
/// a few expansions (RaceOptions), so that on these small maps the repair, the fresh backward
/// search and the forward search all win some replans, and the forward bound is carried through
/// start moves and map changes.
struct RaceCounts {
  int forward_wins = 0, fresh_wins = 0, replans = 0;
};

void run_incremental_case(std::uint32_t seed, bool three_d, int steps, int& failing_cases,
                          bool eager = false, RaceCounts* counts = nullptr) {
  std::mt19937 rng(seed);
  const GridGeometry g =
      three_d ? random_geometry(rng, uniform_int(rng, 3, 12), uniform_int(rng, 3, 12),
                                uniform_int(rng, 2, 7))
              : random_geometry(rng, uniform_int(rng, 5, 35), uniform_int(rng, 5, 35), 1);
  static constexpr double kOccupied[] = {0.05, 0.15, 0.25, 0.35};
  static constexpr double kUnknown[] = {0.0, 0.05, 0.2};
  OccupancyGrid model =
      random_grid(rng, g, kOccupied[uniform_int(rng, 0, 3)], kUnknown[uniform_int(rng, 0, 2)]);
  const CostParams params = random_params(rng, 3);
  auto start_opt = random_cell_in(rng, model, {CellState::free, CellState::unknown});
  const auto goal_opt = random_cell_in(rng, model, {CellState::free, CellState::unknown});
  if (!start_opt || !goal_opt) {
    return;
  }
  Cell start = *start_opt;
  const Cell goal = *goal_opt;
  SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params) +
               " goal " + describe(goal));
  const bool had_failure = ::testing::Test::HasFailure();

  Planner planner;
  planner.set_region_bound(seed % 2 == 0);  // the region bound in half of the cases
  ASSERT_EQ(planner.set_map(model, params), Status::ok);
  if (eager) {
    RaceOptions race;
    race.first_alone_expansions = static_cast<std::uint64_t>(uniform_int(rng, 0, 3));
    race.repair_alone_factor = static_cast<std::uint64_t>(uniform_int(rng, 0, 1));
    race.turn_expansions = static_cast<std::uint64_t>(uniform_int(rng, 1, 16));
    // The racers on threads of their own in the other half (not with the region bound).
    race.parallel = seed % 2 == 1;
    ASSERT_EQ(planner.set_race_options(race), Status::ok);
  }
  ASSERT_EQ(planner.set_goal(goal), Status::ok);
  ASSERT_EQ(planner.set_start(start), Status::ok);
  std::vector<Cell> path;
  {
    SCOPED_TRACE("initial plan, start " + describe(start));
    path = plan_and_check(planner, model, params, start, goal).cells;
  }
  UpdateBatch batch(model);
  std::string history;  // the steps so far, for the failure message
  for (int step = 0; step < steps && !::testing::Test::HasFailure(); ++step) {
    // The robot moves (before or after the map changes): along the last path, as a robot
    // would, or jumps to a random cell.
    const bool move_first = chance(rng, 0.5);
    const auto move_start = [&] {
      const double u = uniform(rng, 0.0, 1.0);
      if (u < 0.3) {
        return;
      }
      if (u < 0.7 && path.size() > 1) {
        const std::size_t k = std::min<std::size_t>(
            path.size() - 1, static_cast<std::size_t>(uniform_int(rng, 1, 4)));
        start = path[k];
      } else if (u < 0.95) {
        if (const auto c = random_cell_in(rng, model, {CellState::free, CellState::unknown})) {
          start = *c;
        }
      } else {
        start = random_cell(rng, g);
      }
      ASSERT_EQ(planner.set_start(start), Status::ok);
      history += " start->" + describe(start);
    };
    if (move_first) {
      move_start();
    }
    random_changes(rng, model, path, batch);
    // An occupied goal or start is freed again sometimes, so that later steps have paths.
    if (state_at(model, goal) == CellState::occupied && chance(rng, 0.5)) {
      batch.set(goal, CellState::free);
    }
    if (state_at(model, start) == CellState::occupied && chance(rng, 0.5)) {
      batch.set(start, CellState::free);
    }
    const std::vector<CellUpdate> updates = batch.take(rng);
    history += " [" + std::to_string(updates.size()) + " updates]";
    ASSERT_EQ(planner.update_cells(updates), Status::ok);
    if (!move_first) {
      move_start();
    }
    SCOPED_TRACE("step " + std::to_string(step) + ", start " + describe(start) + ", history" +
                 history);
    const PlanResult r = plan_and_check(planner, model, params, start, goal);
    if (r.ok()) {
      path = r.cells;
    }
    if (counts != nullptr) {
      counts->forward_wins += static_cast<int>(r.stats.forward_wins);
      counts->fresh_wins += static_cast<int>(r.stats.fresh_wins);
      ++counts->replans;
    }
  }
  if (!had_failure && ::testing::Test::HasFailure()) {
    ADD_FAILURE() << "map after the last step:\n" << render(model);
    ++failing_cases;
  }
}

TEST(Incremental, RandomChangesAndStartMoves2d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 200 && failing_cases < 3; ++k) {
    run_incremental_case(50000u + k, false, 10, failing_cases);
  }
}

TEST(Incremental, RandomChangesAndStartMoves3d) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 120 && failing_cases < 3; ++k) {
    run_incremental_case(60000u + k, true, 8, failing_cases);
  }
}

TEST(Incremental, RandomChangesAndStartMovesEagerRace2d) {
  int failing_cases = 0;
  RaceCounts counts;
  for (std::uint32_t k = 0; k < 200 && failing_cases < 3; ++k) {
    run_incremental_case(55000u + k, false, 10, failing_cases, true, &counts);
  }
  // Each racer won a share of the replans.
  EXPECT_GT(counts.forward_wins, counts.replans / 20) << counts.replans << " replans";
  EXPECT_GT(counts.fresh_wins, counts.replans / 50) << counts.replans << " replans";
}

TEST(Incremental, RandomChangesAndStartMovesEagerRace3d) {
  int failing_cases = 0;
  RaceCounts counts;
  for (std::uint32_t k = 0; k < 120 && failing_cases < 3; ++k) {
    run_incremental_case(65000u + k, true, 8, failing_cases, true, &counts);
  }
  EXPECT_GT(counts.forward_wins, counts.replans / 20) << counts.replans << " replans";
  EXPECT_GT(counts.fresh_wins, counts.replans / 50) << counts.replans << " replans";
}

/// A robot with a sensor: the planner starts from a map where the world's obstacles are unknown
/// or absent, the robot steps along its path and the cells within two cells of it are revealed.
TEST(Incremental, RobotDiscoversTheWorldWhileMoving) {
  int failing_cases = 0;
  for (std::uint32_t k = 0; k < 24 && failing_cases < 3; ++k) {
    const std::uint32_t seed = 70000u + k;
    std::mt19937 rng(seed);
    const bool three_d = k % 4 == 3;
    const GridGeometry g =
        three_d ? random_geometry(rng, 10, 10, 4) : random_geometry(rng, 30, 20, 1);
    const OccupancyGrid world = random_grid(rng, g, 0.25, 0.0);
    OccupancyGrid model(g, chance(rng, 0.5) ? CellState::free : CellState::unknown);
    CostParams params = random_params(rng, 3);
    if (params.unknown_cost > 300.0) {
      params.unknown_cost = 300.0;
    }
    const Cell goal{g.size_x - 1, g.size_y - 1, g.size_z - 1};
    Cell start{0, 0, 0};
    SCOPED_TRACE("seed " + std::to_string(seed) + " grid " + describe(g) + " " + describe(params));
    const bool had_failure = HasFailure();
    model.set(goal, CellState::free);
    model.set(start, CellState::free);
    OccupancyGrid truth = world;
    truth.set(goal, CellState::free);
    truth.set(start, CellState::free);

    Planner planner;
    ASSERT_EQ(planner.set_map(model, params), Status::ok);
    ASSERT_EQ(planner.set_goal(goal), Status::ok);
    ASSERT_EQ(planner.set_start(start), Status::ok);
    UpdateBatch batch(model);
    for (int step = 0; step < 200 && !HasFailure(); ++step) {
      for (std::int32_t dz = -2; dz <= 2; ++dz) {
        for (std::int32_t dy = -2; dy <= 2; ++dy) {
          for (std::int32_t dx = -2; dx <= 2; ++dx) {
            const Cell c{start.x + dx, start.y + dy, start.z + dz};
            if (inside(g, c) && state_at(model, c) != state_at(truth, c)) {
              batch.set(c, state_at(truth, c));
            }
          }
        }
      }
      const std::vector<CellUpdate> updates = batch.take(rng);
      ASSERT_EQ(planner.update_cells(updates), Status::ok);
      SCOPED_TRACE("step " + std::to_string(step) + " robot at " + describe(start));
      const PlanResult r = plan_and_check(planner, model, params, start, goal);
      if (!r.ok() || r.cells.size() < 2) {
        break;
      }
      start = r.cells[1];
      ASSERT_EQ(planner.set_start(start), Status::ok);
    }
    if (!had_failure && HasFailure()) {
      ADD_FAILURE() << "map at the failure:\n" << render(model);
      ++failing_cases;
    }
  }
}

struct Fixture {
  OccupancyGrid grid;
  CostParams params;
  Cell start;
  Cell goal;
};

/// A 2D map with a wall and a gap, start left of it and goal right of it.
Fixture wall_fixture() {
  GridGeometry g;
  g.size_x = 20;
  g.size_y = 12;
  g.resolution_m = 0.5;
  OccupancyGrid grid(g, CellState::free);
  for (std::int32_t y = 0; y < 10; ++y) {
    grid.set(Cell{10, y, 0}, CellState::occupied);
  }
  grid.set(Cell{4, 4, 0}, CellState::unknown);
  CostParams params;
  params.unknown_cost = 50.0;
  params.risk_radius_cells = 2;
  return Fixture{grid, params, Cell{2, 2, 0}, Cell{17, 3, 0}};
}

double oracle_cost(const OccupancyGrid& grid, const CostParams& params, const Cell& s,
                   const Cell& t) {
  return dijkstra_cost(grid, params, s, t);
}

TEST(Incremental, GoalOccupiedThenFreeAgain) {
  Fixture f = wall_fixture();
  Planner planner;
  ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
  const PlanResult first = planner.plan(f.start, f.goal);
  ASSERT_EQ(first.status, Status::ok);
  EXPECT_TRUE(rel_near(oracle_cost(f.grid, f.params, f.start, f.goal), first.cost, 1e-9));

  const CellUpdate occupy{f.goal, CellState::occupied};
  ASSERT_EQ(planner.update_cells({&occupy, 1}), Status::ok);
  const PlanResult blocked_plan = planner.plan();
  EXPECT_EQ(std::string(dsp::to_string(blocked_plan.status)), "goal_occupied");
  EXPECT_TRUE(blocked_plan.cells.empty());

  const CellUpdate release{f.goal, CellState::free};
  ASSERT_EQ(planner.update_cells({&release, 1}), Status::ok);
  const PlanResult again = planner.plan();
  ASSERT_EQ(again.status, Status::ok);
  EXPECT_TRUE(rel_near(first.cost, again.cost, 1e-9));
  check_path(again, planner.grid(), brute_cell_costs(planner.grid(), f.params), f.start, f.goal,
             first.cost);

  // An occupied goal passed to set_goal is accepted and reported by plan().
  Fixture h = wall_fixture();
  h.grid.set(h.goal, CellState::occupied);
  Planner other;
  ASSERT_EQ(other.set_map(h.grid, h.params), Status::ok);
  EXPECT_EQ(other.set_goal(h.goal), Status::ok);
  EXPECT_EQ(other.set_start(h.start), Status::ok);
  EXPECT_EQ(std::string(dsp::to_string(other.plan().status)), "goal_occupied");
  ASSERT_EQ(other.update_cells({&release, 1}), Status::ok);
  const PlanResult freed = other.plan();
  ASSERT_EQ(freed.status, Status::ok);
  EXPECT_TRUE(rel_near(first.cost, freed.cost, 1e-9));
}

TEST(Incremental, StartBecomesOccupied) {
  Fixture f = wall_fixture();
  Planner planner;
  ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
  ASSERT_EQ(planner.plan(f.start, f.goal).status, Status::ok);

  const CellUpdate occupy{f.start, CellState::occupied};
  ASSERT_EQ(planner.update_cells({&occupy, 1}), Status::ok);
  const PlanResult r = planner.plan();
  EXPECT_EQ(std::string(dsp::to_string(r.status)), "start_occupied");
  EXPECT_TRUE(r.cells.empty());

  // The robot is moved off the obstacle: the plan from there is optimal on the changed map.
  const Cell moved{f.start.x + 1, f.start.y + 1, 0};
  ASSERT_EQ(planner.set_start(moved), Status::ok);
  const PlanResult m = planner.plan();
  ASSERT_EQ(m.status, Status::ok);
  const std::vector<double> costs = brute_cell_costs(planner.grid(), f.params);
  check_path(m, planner.grid(), costs, moved, f.goal,
             dijkstra_cost(planner.grid(), costs, moved, f.goal));

  // Back to the old start, freed again.
  const CellUpdate release{f.start, CellState::free};
  ASSERT_EQ(planner.update_cells({&release, 1}), Status::ok);
  ASSERT_EQ(planner.set_start(f.start), Status::ok);
  const PlanResult back = planner.plan();
  ASSERT_EQ(back.status, Status::ok);
  EXPECT_TRUE(rel_near(oracle_cost(f.grid, f.params, f.start, f.goal), back.cost, 1e-9));
}

TEST(Incremental, OutOfMapUpdateChangesNothing) {
  for (const std::int32_t sz : {1, 4}) {
    SCOPED_TRACE("size_z " + std::to_string(sz));
    std::mt19937 rng(80000u + static_cast<std::uint32_t>(sz));
    const GridGeometry g = random_geometry(rng, 15, 12, sz);
    const OccupancyGrid grid = random_grid(rng, g, 0.2, 0.1);
    const CostParams params = random_params(rng, 3);
    const auto start = random_cell_in(rng, grid, {CellState::free});
    const auto goal = random_cell_in(rng, grid, {CellState::free});
    ASSERT_TRUE(start && goal);
    Planner planner;
    ASSERT_EQ(planner.set_map(grid, params), Status::ok);
    const PlanResult before = planner.plan(*start, *goal);
    const std::vector<double> costs_before = brute_cell_costs(grid, params);

    for (int trial = 0; trial < 12; ++trial) {
      // Valid changes (that would change the path and the risk) plus one outside cell.
      std::vector<CellUpdate> updates;
      for (int j = 0; j < 6; ++j) {
        updates.push_back(CellUpdate{random_cell(rng, g), random_state(rng, 0.6, 0.2)});
      }
      const Cell outside = random_outside_cell(rng, g);
      const std::size_t at = static_cast<std::size_t>(uniform_int(rng, 0, 6));
      updates.insert(updates.begin() + static_cast<std::ptrdiff_t>(at),
                     CellUpdate{outside, CellState::occupied});
      SCOPED_TRACE("outside cell " + describe(outside) + " at position " + std::to_string(at));
      EXPECT_EQ(std::string(dsp::to_string(planner.update_cells(updates))), "cell_out_of_map");
      EXPECT_TRUE(planner.grid() == grid) << "the map changed";
      for (const Cell& c : all_cells(g)) {
        const double expected = costs_before[linear_index(g, c)];
        const double actual = planner.cell_cost(c);
        if (!(expected == actual || rel_near(expected, actual, 1e-12))) {
          ADD_FAILURE() << "cell_cost changed at " << describe(c);
          break;
        }
      }
      const PlanResult after = planner.plan();
      ASSERT_EQ(std::string(dsp::to_string(after.status)),
                std::string(dsp::to_string(before.status)));
      if (after.ok()) {
        EXPECT_TRUE(rel_near(before.cost, after.cost, 1e-9));
      }
    }
  }
}

TEST(Incremental, InvalidParametersAreRejectedAndKeepThePreviousMap) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::string, CostParams>> invalid;
  const auto add_case = [&](const std::string& name, auto change) {
    CostParams p;
    change(p);
    invalid.emplace_back(name, p);
  };
  add_case("C_f < 0", [](CostParams& p) { p.free_cost = -1.0; });
  add_case("C_f == 0", [](CostParams& p) { p.free_cost = 0.0; });
  add_case("C_u < 0", [](CostParams& p) { p.unknown_cost = -5.0; });
  add_case("C_u < C_f", [](CostParams& p) {
    p.free_cost = 2.0;
    p.unknown_cost = 1.5;
  });
  add_case("r < 0", [](CostParams& p) { p.risk_radius_cells = -1; });
  add_case("r > max", [](CostParams& p) { p.risk_radius_cells = CostParams::kMaxRiskRadius + 1; });
  add_case("C_f NaN", [&](CostParams& p) { p.free_cost = nan; });
  add_case("C_u NaN", [&](CostParams& p) { p.unknown_cost = nan; });
  add_case("C_f inf", [&](CostParams& p) { p.free_cost = inf; });
  add_case("C_u inf", [&](CostParams& p) { p.unknown_cost = inf; });

  const Fixture f = wall_fixture();
  for (const auto& [name, params] : invalid) {
    SCOPED_TRACE(name);
    EXPECT_EQ(std::string(dsp::to_string(params.validate())), "invalid_parameters");
    Planner empty;
    EXPECT_EQ(std::string(dsp::to_string(empty.set_map(f.grid, params))), "invalid_parameters");
    EXPECT_FALSE(empty.has_map());
    EXPECT_EQ(std::string(dsp::to_string(empty.plan().status)), "no_map");

    Planner planner;
    ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
    OccupancyGrid other = f.grid;
    other.set(Cell{0, 0, 0}, CellState::occupied);
    EXPECT_EQ(std::string(dsp::to_string(planner.set_map(other, params))), "invalid_parameters");
    ASSERT_TRUE(planner.has_map());
    EXPECT_TRUE(planner.grid() == f.grid) << "the previous map must be kept";
    EXPECT_EQ(planner.params().free_cost, f.params.free_cost);
    EXPECT_EQ(planner.params().unknown_cost, f.params.unknown_cost);
    const PlanResult r = planner.plan(f.start, f.goal);
    ASSERT_EQ(r.status, Status::ok);
    EXPECT_TRUE(rel_near(oracle_cost(f.grid, f.params, f.start, f.goal), r.cost, 1e-9));
  }
  // The boundaries are valid.
  CostParams edge;
  edge.free_cost = 2.0;
  edge.unknown_cost = 2.0;
  edge.risk_radius_cells = CostParams::kMaxRiskRadius;
  EXPECT_EQ(edge.validate(), Status::ok);
  edge.risk_radius_cells = 0;
  EXPECT_EQ(edge.validate(), Status::ok);
  EXPECT_EQ(CostParams{}.validate(), Status::ok);
  // A grid with an invalid geometry (the default-constructed one) is rejected too.
  Planner planner;
  EXPECT_EQ(std::string(dsp::to_string(planner.set_map(OccupancyGrid{}, CostParams{}))),
            "invalid_parameters");
  EXPECT_FALSE(planner.has_map());
}

TEST(Incremental, CallsWithoutMapStartOrGoal) {
  Planner planner;
  EXPECT_FALSE(planner.has_map());
  EXPECT_EQ(std::string(dsp::to_string(planner.plan().status)), "no_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.plan(Cell{0, 0, 0}, Cell{1, 1, 0}).status)),
            "no_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.set_start(Cell{0, 0, 0}))), "no_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.set_goal(Cell{0, 0, 0}))), "no_map");

  const Fixture f = wall_fixture();
  ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
  ASSERT_EQ(planner.set_goal(f.goal), Status::ok);
  EXPECT_EQ(std::string(dsp::to_string(planner.plan().status)), "no_start");
  Planner other;
  ASSERT_EQ(other.set_map(f.grid, f.params), Status::ok);
  ASSERT_EQ(other.set_start(f.start), Status::ok);
  EXPECT_EQ(std::string(dsp::to_string(other.plan().status)), "no_goal");

  // Out-of-map start and goal are refused and leave the previous ones in place.
  ASSERT_EQ(planner.set_start(f.start), Status::ok);
  ASSERT_EQ(planner.plan().status, Status::ok);
  EXPECT_EQ(std::string(dsp::to_string(planner.set_start(Cell{-1, 0, 0}))), "start_out_of_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.set_goal(Cell{0, 0, 1}))), "goal_out_of_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.plan(Cell{20, 0, 0}, f.goal).status)),
            "start_out_of_map");
  EXPECT_EQ(std::string(dsp::to_string(planner.plan(f.start, Cell{0, 12, 0}).status)),
            "goal_out_of_map");
  EXPECT_EQ(planner.goal(), std::optional<Cell>(f.goal));
  const PlanResult r = planner.plan(f.start, f.goal);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_TRUE(rel_near(oracle_cost(f.grid, f.params, f.start, f.goal), r.cost, 1e-9));

  // A new map clears start and goal.
  ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
  EXPECT_FALSE(planner.start().has_value());
  EXPECT_FALSE(planner.goal().has_value());
  const Status s = planner.plan().status;
  EXPECT_TRUE(s == Status::no_start || s == Status::no_goal) << std::string(dsp::to_string(s));
}

/// A map large enough that a search needs many thousands of expansions.
Fixture large_fixture(bool three_d) {
  std::mt19937 rng(three_d ? 90001u : 90000u);
  GridGeometry g;
  g.size_x = three_d ? 30 : 120;
  g.size_y = three_d ? 30 : 120;
  g.size_z = three_d ? 12 : 1;
  OccupancyGrid grid = random_grid(rng, g, 0.1, 0.05);
  const Cell start{0, 0, 0};
  const Cell goal{g.size_x - 1, g.size_y - 1, g.size_z - 1};
  grid.set(start, CellState::free);
  grid.set(goal, CellState::free);
  CostParams params;
  params.unknown_cost = 40.0;
  params.risk_radius_cells = 2;
  return Fixture{grid, params, start, goal};
}

TEST(Incremental, StopConditionInterruptsAndPlanResumes) {
  for (const bool three_d : {false, true}) {
    SCOPED_TRACE(three_d ? "3D" : "2D");
    const Fixture f = large_fixture(three_d);
    const std::vector<double> costs = brute_cell_costs(f.grid, f.params);
    const Expectation e = expected_plan(f.grid, costs, f.start, f.goal);
    ASSERT_EQ(e.allowed.front(), Status::ok);

    Planner planner;
    ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
    int calls = 0;
    const PlanResult stopped = planner.plan(f.start, f.goal, [&] {
      ++calls;
      return true;
    });
    EXPECT_EQ(std::string(dsp::to_string(stopped.status)), "interrupted");
    EXPECT_GE(calls, 1);
    EXPECT_TRUE(stopped.cells.empty());
    check_plan(planner.plan(), f.grid, costs, f.start, f.goal, e);

    // The one-shot call with the same start and goal after an interruption.
    Planner again;
    ASSERT_EQ(again.set_map(f.grid, f.params), Status::ok);
    EXPECT_EQ(again.plan(f.start, f.goal, [] { return true; }).status, Status::interrupted);
    check_plan(again.plan(f.start, f.goal), f.grid, costs, f.start, f.goal, e);
  }
}

TEST(Incremental, RepeatedInterruptionsWithUpdatesInBetween) {
  for (const bool three_d : {false, true}) {
    SCOPED_TRACE(three_d ? "3D" : "2D");
    const Fixture f = large_fixture(three_d);
    OccupancyGrid model = f.grid;
    Planner planner;
    ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
    ASSERT_EQ(planner.set_goal(f.goal), Status::ok);
    ASSERT_EQ(planner.set_start(f.start), Status::ok);
    // Stops on every second call, so each plan() makes some progress and is then interrupted.
    int calls = 0;
    const StopCondition every_second = [&] { return ++calls % 2 == 0; };
    std::mt19937 rng(91000u);
    UpdateBatch batch(model);
    int interruptions = 0;
    PlanResult r;
    for (int i = 0; i < 100000; ++i) {
      r = planner.plan(every_second);
      if (r.status != Status::interrupted) {
        break;
      }
      ++interruptions;
      if (interruptions % 3 == 0) {  // the map changes while the search is unfinished
        for (int j = 0; j < 5; ++j) {
          const Cell c = random_cell(rng, model.geometry());
          if (!(c == f.start) && !(c == f.goal)) {
            batch.set(c, random_state(rng, 0.6, 0.2));
          }
        }
        ASSERT_EQ(planner.update_cells(batch.take(rng)), Status::ok);
      }
    }
    EXPECT_GT(interruptions, 0);
    const std::vector<double> costs = brute_cell_costs(model, f.params);
    check_plan(r, model, costs, f.start, f.goal, expected_plan(model, costs, f.start, f.goal));
  }
}

TEST(Incremental, CopiedPlannerContinuesLikeTheOriginal) {
  std::mt19937 rng(92000u);
  Fixture f = wall_fixture();
  OccupancyGrid model = f.grid;
  Planner planner;
  ASSERT_EQ(planner.set_map(f.grid, f.params), Status::ok);
  ASSERT_EQ(planner.plan(f.start, f.goal).status, Status::ok);
  Planner copy = planner;
  UpdateBatch batch(model);
  std::vector<Cell> path;
  for (int step = 0; step < 10; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    random_changes(rng, model, path, batch);
    batch.set(f.start, CellState::free);
    batch.set(f.goal, CellState::free);
    const std::vector<CellUpdate> updates = batch.take(rng);
    ASSERT_EQ(planner.update_cells(updates), Status::ok);
    ASSERT_EQ(copy.update_cells(updates), Status::ok);
    const PlanResult a = plan_and_check(planner, model, f.params, f.start, f.goal);
    const PlanResult b = plan_and_check(copy, model, f.params, f.start, f.goal);
    EXPECT_EQ(std::string(dsp::to_string(a.status)), std::string(dsp::to_string(b.status)));
    if (a.ok()) {
      path = a.cells;
    }
  }
}

}  // namespace
}  // namespace dsp::test
