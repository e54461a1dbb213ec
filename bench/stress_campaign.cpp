// dsp_stress: the stress campaign. Thousands of incremental replans, each checked against a
// fresh search on the identical map.
//
//   dsp_stress [--quick] [--minutes M] [--seed N] [--data DIR] [--only TEXT] [--json FILE]
//              [--strict-expansions] [--astar-every-replan]
//
// Worlds: the shipped OctoMaps (geb079, freiburg1_360), the ROS maps and seeded random 2D and 3D
// maps with much unknown space. One episode: a start and a goal among free cells with a path,
// planned once with a persistent Planner; then, R times: the start moves a few cells along the
// current path, one batch of changed cells lands in a place chosen in rotation (near the robot,
// mid-path, near the goal, far from the path, or the map grows by a few cells), the planner
// replans incrementally and a fresh Planner on a copy of planner.grid() plans the same query.
//
// Checks per replan: the same status, the same cost within 1e-9 relative, no safety-net
// restart; the incremental expansions are compared with the fresh search's. The textbook A*
// (bench/textbook_astar.hpp) also plans the replan's query on the changed map (planner.grid():
// its cost layer is built outside the timing, search() is timed) and must find the same cost;
// its time and the fresh search's give the target for replans, no replan slower than
// min(fresh dsp, fresh A*) + 1 ms, which is reported (count, medians, the worst five) but not
// enforced (no timing asserts). Unless --astar-every-replan, the A* runs only on the replans
// whose verdict it decides: slower than 1 ms (at most 1 ms meets the target whatever the A*
// takes) and not slower than the fresh dsp search + 1 ms (which misses it whatever the A* takes),
// plus those that enter the five worst so far, whose A* times the report prints.
// Its cost layer is O(map) per replan and its searches flood where a goal lies in risk or unknown
// space (seconds on geb079, 48 s once on freiburg1_360), which made --quick take minutes instead
// of seconds. Its medians are then over the replans it ran on.
// Exit code: 0 when every check passed, 1 on any status/cost mismatch or safety restart (or,
// with --strict-expansions, on a replan that expanded more than the fresh search), 2 on a usage
// or data error. Progress goes to stderr, the table to stdout.
//
// Reproducing: every round r of a run uses seed + r for all its worlds, and a world's episodes
// depend only on that seed, the world and the run kind (--quick or not); a failure line names
// the world and round seed, so `dsp_stress [--quick] --seed S --only WORLD` replays it.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dsp/dsp.hpp"
#include "dsp/io/map_reader.hpp"
#include "quantile.hpp"
#include "textbook_astar.hpp"

namespace {

using dsp::bench::quantile;

using Clock = std::chrono::steady_clock;
using Rng = std::mt19937_64;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Where a batch of changes lands. `growth` is a grown map (update_map) instead of a batch.
enum class Place { near_robot, mid_path, near_goal, far, growth };
constexpr int kPlaces = 5;

const char* place_name(Place p) {
  switch (p) {
    case Place::near_robot:
      return "near robot";
    case Place::mid_path:
      return "mid-path";
    case Place::near_goal:
      return "near goal";
    case Place::far:
      return "far";
    case Place::growth:
      return "growth";
  }
  return "?";
}

/// A world of the campaign: how to get its grid (deterministic in the seed) and how hard to
/// work it.
struct World {
  std::string name;
  /// Returns the grid for a round seed, or an error message.
  std::function<dsp::io::Result<dsp::OccupancyGrid>(std::uint64_t seed)> load;
  bool reload_per_seed = false;  ///< random maps: a new map per round seed
  int episodes = 1;
  int replans = 10;  ///< R, per episode
  bool grow = true;  ///< whether update_map growth takes a turn in the rotation
  std::int32_t min_path_cells = 30;
};

// ---- random maps -----------------------------------------------------------------------------

std::int32_t uniform(Rng& rng, std::int32_t lo, std::int32_t hi) {
  return std::uniform_int_distribution<std::int32_t>(lo, hi)(rng);
}

double uniform01(Rng& rng) {
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng);
}

/// Sets every cell of the box [lo, hi] (clipped to the grid) to s.
void fill_box(dsp::OccupancyGrid& grid, dsp::Cell lo, dsp::Cell hi, dsp::CellState s) {
  const dsp::GridGeometry& g = grid.geometry();
  for (std::int32_t z = std::max(0, lo.z); z <= std::min(g.size_z - 1, hi.z); ++z)
    for (std::int32_t y = std::max(0, lo.y); y <= std::min(g.size_y - 1, hi.y); ++y)
      for (std::int32_t x = std::max(0, lo.x); x <= std::min(g.size_x - 1, hi.x); ++x)
        grid.set({x, y, z}, s);
}

/// Sets every cell of the ball of radius r around c (clipped) to s.
void fill_ball(dsp::OccupancyGrid& grid, dsp::Cell c, std::int32_t r, dsp::CellState s) {
  const dsp::GridGeometry& g = grid.geometry();
  const std::int32_t rz = g.is_2d() ? 0 : r;
  for (std::int32_t dz = -rz; dz <= rz; ++dz)
    for (std::int32_t dy = -r; dy <= r; ++dy)
      for (std::int32_t dx = -r; dx <= r; ++dx) {
        const dsp::Cell v{c.x + dx, c.y + dy, c.z + dz};
        if (dx * dx + dy * dy + dz * dz <= r * r && g.contains(v))
          grid.set(v, s);
      }
}

/// A seeded map with much unknown space: free background, unknown blobs (about a third of the
/// area), walls with gaps and obstacle blobs. 2D when sz == 1.
dsp::OccupancyGrid random_world(std::uint64_t seed, std::int32_t sx, std::int32_t sy,
                                std::int32_t sz) {
  Rng rng(seed);
  dsp::GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = 0.1;
  g.origin_m = {-0.05 * sx, -0.05 * sy, 0.0};
  dsp::OccupancyGrid grid(g, dsp::CellState::free);
  const bool flat = sz == 1;
  const double area = static_cast<double>(sx) * sy;
  const std::int32_t top = sz - 1;
  // Unknown blobs: boxes and balls.
  const int blobs = static_cast<int>(area / 2500.0) + 3;
  for (int i = 0; i < blobs; ++i) {
    const dsp::Cell c{uniform(rng, 0, sx - 1), uniform(rng, 0, sy - 1),
                      flat ? 0 : uniform(rng, 0, top)};
    const std::int32_t r = uniform(rng, 5, std::max(6, std::min(sx, sy) / 10));
    if (rng() % 2 == 0)
      fill_ball(grid, c, r, dsp::CellState::unknown);
    else
      fill_box(grid, {c.x - r, c.y - r / 2, flat ? 0 : c.z - r / 2},
               {c.x + r, c.y + r / 2, flat ? 0 : c.z + r / 2}, dsp::CellState::unknown);
  }
  // Walls: axis-aligned segments, 1-2 cells thick, with a gap; in 3D from the floor up to a
  // random height.
  const int walls = static_cast<int>(area / 4000.0) + 2;
  for (int i = 0; i < walls; ++i) {
    const bool along_x = rng() % 2 == 0;
    const std::int32_t len = uniform(rng, 15, std::max(16, std::min(sx, sy) / 3));
    const std::int32_t thick = uniform(rng, 0, 1);
    const dsp::Cell c{uniform(rng, 0, sx - 1), uniform(rng, 0, sy - 1), 0};
    const std::int32_t h = flat ? 0 : uniform(rng, top / 2, top);
    const dsp::Cell lo{c.x, c.y, 0};
    const dsp::Cell hi =
        along_x ? dsp::Cell{c.x + len, c.y + thick, h} : dsp::Cell{c.x + thick, c.y + len, h};
    fill_box(grid, lo, hi, dsp::CellState::occupied);
    const std::int32_t gap = uniform(rng, 2, len - 4);
    if (along_x)
      fill_box(grid, {c.x + gap, c.y, 0}, {c.x + gap + 2, c.y + thick, h}, dsp::CellState::free);
    else
      fill_box(grid, {c.x, c.y + gap, 0}, {c.x + thick, c.y + gap + 2, h}, dsp::CellState::free);
  }
  // Obstacle blobs, small, and a scatter of single occupied cells.
  const int rocks = static_cast<int>(area / 1500.0) + 2;
  for (int i = 0; i < rocks; ++i) {
    const dsp::Cell c{uniform(rng, 0, sx - 1), uniform(rng, 0, sy - 1),
                      flat ? 0 : uniform(rng, 0, top)};
    fill_ball(grid, c, uniform(rng, 1, 4), dsp::CellState::occupied);
  }
  const std::size_t scatter = grid.size() / 200;
  for (std::size_t i = 0; i < scatter; ++i)
    grid.set(
        grid.geometry().cell(std::uniform_int_distribution<std::size_t>(0, grid.size() - 1)(rng)),
        dsp::CellState::occupied);
  return grid;
}

// ---- statistics ------------------------------------------------------------------------------

/// Figures of one (world, place) cell of the table.
struct Tally {
  std::uint64_t replans = 0;
  std::uint64_t mismatches = 0;  ///< status or cost differs from the fresh search
  std::uint64_t safety_restarts = 0;
  std::uint64_t above_fresh = 0;  ///< incremental expansions > fresh expansions
  std::vector<double> expansion_ratio;
  std::vector<double> time_ratio;
  std::uint64_t incremental_expansions = 0, fresh_expansions = 0;
  /// Times of the replan, the fresh dsp search and the fresh textbook A* (seconds), and
  /// the replans slower than min(fresh dsp, fresh A*) + 1 ms.
  std::vector<double> replan_s, fresh_s, astar_s;
  std::uint64_t slower_than_best = 0;
};

/// A replan slower than min(fresh dsp, fresh A*) + 1 ms, with what reproduces it.
struct SlowReplan {
  std::string world;
  std::uint64_t round_seed = 0;
  int episode = 0, replan = 0;
  Place place = Place::near_robot;
  dsp::Cell start, goal;
  bool three_d = false;
  double replan_s = 0, fresh_s = 0, astar_s = 0;
  std::uint64_t replan_expansions = 0, fresh_expansions = 0, astar_expansions = 0;

  /// Over the better of the two; a lower bound when the A* did not run (astar_s infinite).
  [[nodiscard]] double excess_s() const { return replan_s - std::min(fresh_s, astar_s); }
};

/// One failed check, with what reproduces it.
struct Failure {
  std::string world;
  std::uint64_t round_seed = 0;
  int episode = 0, replan = 0;
  Place place = Place::near_robot;
  std::string what;
};

struct Campaign {
  std::map<std::string, std::array<Tally, kPlaces>> tallies;
  std::vector<std::string> world_order;
  std::vector<Failure> failures;
  std::vector<Failure> above_fresh_examples;  ///< the first few, for the report
  std::vector<SlowReplan> slow_replans;       ///< all of them; the worst are printed
  std::vector<double> worst_excess;           ///< the 5 largest SlowReplan::excess_s(), ascending

  /// Whether a slow replan whose excess is at least `excess_s` would enter the five worst.
  [[nodiscard]] bool enters_worst(double excess_s) const {
    return worst_excess.size() < 5 || excess_s > worst_excess.front();
  }
  void note_excess(double excess_s) {
    worst_excess.insert(std::upper_bound(worst_excess.begin(), worst_excess.end(), excess_s),
                        excess_s);
    if (worst_excess.size() > 5)
      worst_excess.erase(worst_excess.begin());
  }
  std::uint64_t episodes = 0;
};

// ---- one episode -----------------------------------------------------------------------------

std::int32_t chebyshev(const dsp::Cell& a, const dsp::Cell& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

/// A random cell within Chebyshev distance r of c (clipped to the grid).
dsp::Cell cell_near(Rng& rng, const dsp::GridGeometry& g, const dsp::Cell& c, std::int32_t r) {
  const std::int32_t rz = g.is_2d() ? 0 : r;
  return {std::clamp(c.x + uniform(rng, -r, r), 0, g.size_x - 1),
          std::clamp(c.y + uniform(rng, -r, r), 0, g.size_y - 1),
          std::clamp(c.z + uniform(rng, -rz, rz), 0, g.size_z - 1)};
}

dsp::Cell random_cell(Rng& rng, const dsp::GridGeometry& g) {
  return {uniform(rng, 0, g.size_x - 1), uniform(rng, 0, g.size_y - 1),
          uniform(rng, 0, g.size_z - 1)};
}

/// A cell far from every cell of `path` (Chebyshev distance > 15 where one is found among 300
/// samples; else the farthest sample).
dsp::Cell cell_far_from(Rng& rng, const dsp::GridGeometry& g, const std::vector<dsp::Cell>& path) {
  dsp::Cell best = random_cell(rng, g);
  std::int32_t best_d = -1;
  const std::size_t stride = std::max<std::size_t>(1, path.size() / 400);
  for (int k = 0; k < 300; ++k) {
    const dsp::Cell c = random_cell(rng, g);
    std::int32_t d = std::numeric_limits<std::int32_t>::max();
    for (std::size_t i = 0; i < path.size(); i += stride)
      d = std::min(d, chebyshev(c, path[i]));
    d = std::min(d, chebyshev(c, path.back()));
    if (d > best_d) {
      best = c;
      best_d = d;
    }
    if (best_d > 15 + static_cast<std::int32_t>(stride))
      break;
  }
  return best;
}

/// One batch of changes in a ball around `centre`. Modes (random): block (every cell occupied,
/// as a new obstacle across the path), mixed (each cell, with probability 1/2, to another
/// state), reveal (unknown and occupied cells turn free, as a robot mapping its surroundings or
/// an obstacle going away). Start and goal never change.
std::vector<dsp::CellUpdate> make_batch(Rng& rng, const dsp::OccupancyGrid& grid,
                                        const dsp::Cell& centre, const dsp::Cell& start,
                                        const dsp::Cell& goal) {
  const dsp::GridGeometry& g = grid.geometry();
  const std::int32_t r = g.is_2d() ? uniform(rng, 1, 4) : uniform(rng, 1, 2);
  const std::int32_t rz = g.is_2d() ? 0 : r;
  const int mode = uniform(rng, 0, 2);
  std::vector<dsp::CellUpdate> out;
  for (std::int32_t dz = -rz; dz <= rz; ++dz)
    for (std::int32_t dy = -r; dy <= r; ++dy)
      for (std::int32_t dx = -r; dx <= r; ++dx) {
        const dsp::Cell v{centre.x + dx, centre.y + dy, centre.z + dz};
        if (dx * dx + dy * dy + dz * dz > r * r || !g.contains(v) || v == start || v == goal)
          continue;
        const dsp::CellState s = grid.at(v);
        dsp::CellState to = s;
        if (mode == 0) {
          to = dsp::CellState::occupied;
        } else if (mode == 1) {
          if (uniform01(rng) < 0.5) {
            const int step = uniform(rng, 1, 2);
            to = static_cast<dsp::CellState>((static_cast<int>(s) + step) % 3);
          }
        } else if (s != dsp::CellState::free && uniform01(rng) < 0.8) {
          to = dsp::CellState::free;
        }
        if (to != s)
          out.push_back({v, to});
      }
  return out;
}

/// A copy of `grid` grown by 1-4 cells on some sides (new cells unknown): the next version of a
/// map whose bounds grew. The origin moves by whole cells on the sides that grew downwards.
dsp::OccupancyGrid grown(Rng& rng, const dsp::OccupancyGrid& grid) {
  const dsp::GridGeometry& g = grid.geometry();
  std::int32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  const int axes = g.is_2d() ? 2 : 3;
  bool any = false;
  while (!any) {
    for (int a = 0; a < axes; ++a) {
      lo[a] = uniform01(rng) < 0.35 ? uniform(rng, 1, 4) : 0;
      hi[a] = uniform01(rng) < 0.35 ? uniform(rng, 1, 4) : 0;
      any = any || lo[a] != 0 || hi[a] != 0;
    }
  }
  dsp::GridGeometry n = g;
  n.size_x += lo[0] + hi[0];
  n.size_y += lo[1] + hi[1];
  n.size_z += lo[2] + hi[2];
  n.origin_m = {g.origin_m.x - lo[0] * g.resolution_m, g.origin_m.y - lo[1] * g.resolution_m,
                g.origin_m.z - lo[2] * g.resolution_m};
  dsp::OccupancyGrid out(n, dsp::CellState::unknown);
  for (std::int32_t z = 0; z < g.size_z; ++z)
    for (std::int32_t y = 0; y < g.size_y; ++y)
      for (std::int32_t x = 0; x < g.size_x; ++x)
        out.set({x + lo[0], y + lo[1], z + lo[2]}, grid.at({x, y, z}));
  return out;
}

dsp::CostParams episode_params(int episode) {
  dsp::CostParams p;  // defaults: r = 2, C_u = 10000
  if (episode % 4 == 1) {
    p.risk_radius_cells = 1;
    p.unknown_cost = 10.0;
  } else if (episode % 4 == 3) {
    p.risk_radius_cells = 3;
    p.unknown_cost = 100.0;
  }
  return p;
}

bool same_cost(double a, double b) {
  return a == b || std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

/// --parallel: every planner (the replanning one and the fresh ones) races its searches on
/// threads of their own (RaceOptions::parallel).
bool g_parallel = false;

/// Applies --parallel to `p`.
void apply_race_options(dsp::Planner& p) {
  dsp::RaceOptions r = p.race_options();
  r.parallel = g_parallel;
  (void)p.set_race_options(r);
}

/// Runs one episode on `world_grid`; adds its replans to `campaign`.
void run_episode(const World& w, const dsp::OccupancyGrid& world_grid, bool astar_every_replan,
                 const std::vector<std::uint32_t>& free_cells, std::uint64_t round_seed,
                 int episode, Campaign& campaign) {
  Rng rng(round_seed * 1000003ull + static_cast<std::uint64_t>(episode) * 7919ull + 17ull);
  const dsp::CostParams params = episode_params(episode);
  dsp::Planner planner;
  apply_race_options(planner);
  if (planner.set_map(world_grid, params) != dsp::Status::ok || free_cells.size() < 2)
    return;
  const dsp::GridGeometry& g0 = world_grid.geometry();
  dsp::PlanResult current;
  dsp::Cell start{}, goal{};
  bool found = false;
  for (int attempt = 0; attempt < 12 && !found; ++attempt) {
    const auto pick = [&] {
      return g0.cell(
          free_cells[std::uniform_int_distribution<std::size_t>(0, free_cells.size() - 1)(rng)]);
    };
    start = pick();
    goal = pick();
    if (chebyshev(start, goal) < w.min_path_cells)
      continue;
    planner.set_goal(goal);
    planner.set_start(start);
    current = planner.plan();
    found = current.ok() && current.cells.size() >= static_cast<std::size_t>(w.min_path_cells);
  }
  if (!found)
    return;
  ++campaign.episodes;
  auto& tallies = campaign.tallies[w.name];
  std::vector<Place> rotation = {Place::near_robot, Place::mid_path, Place::near_goal, Place::far};
  if (w.grow)
    rotation.push_back(Place::growth);
  const std::size_t offset = static_cast<std::size_t>(episode) % rotation.size();
  for (int k = 0; k < w.replans; ++k) {
    // Move along the current path, keeping a few cells before the goal.
    const std::size_t n = current.cells.size();
    if (n < 10)
      break;
    const std::size_t step =
        std::min<std::size_t>(static_cast<std::size_t>(uniform(rng, 1, 4)), n - 8);
    start = current.cells[step];
    planner.set_start(start);
    const Place place = rotation[(offset + static_cast<std::size_t>(k)) % rotation.size()];
    const dsp::OccupancyGrid& grid = planner.grid();
    const std::vector<dsp::Cell>& path = current.cells;
    if (place == Place::growth) {
      dsp::OccupancyGrid next = grown(rng, grid);
      // Half the time the new version also carries a batch seen near the robot.
      if (uniform01(rng) < 0.5) {
        const std::int32_t dx = static_cast<std::int32_t>(
            std::lround((next.geometry().origin_m.x - grid.geometry().origin_m.x) /
                        grid.geometry().resolution_m));
        const std::int32_t dy = static_cast<std::int32_t>(
            std::lround((next.geometry().origin_m.y - grid.geometry().origin_m.y) /
                        grid.geometry().resolution_m));
        const std::int32_t dz = static_cast<std::int32_t>(
            std::lround((next.geometry().origin_m.z - grid.geometry().origin_m.z) /
                        grid.geometry().resolution_m));
        const dsp::Cell s_new{start.x - dx, start.y - dy, start.z - dz};
        const dsp::Cell g_new{goal.x - dx, goal.y - dy, goal.z - dz};
        const auto batch =
            make_batch(rng, next, cell_near(rng, next.geometry(), s_new, 5), s_new, g_new);
        for (const dsp::CellUpdate& u : batch)
          next.set(u.cell, u.state);
      }
      if (planner.update_map(std::move(next)) != dsp::Status::ok) {
        campaign.failures.push_back(
            {w.name, round_seed, episode, k, place, "update_map refused a grown map"});
        break;
      }
      start = *planner.start();
      goal = *planner.goal();
    } else {
      dsp::Cell centre{};
      const dsp::GridGeometry& g = grid.geometry();
      if (place == Place::near_robot)
        centre = cell_near(rng, g, start, 5);
      else if (place == Place::near_goal)
        centre = cell_near(rng, g, goal, 5);
      else if (place == Place::mid_path)
        centre = cell_near(rng, g, path[step + (n - step) / 2], 1);
      else
        centre = cell_far_from(rng, g, path);
      const auto batch = make_batch(rng, grid, centre, start, goal);
      if (planner.update_cells(batch) != dsp::Status::ok) {
        campaign.failures.push_back(
            {w.name, round_seed, episode, k, place, "update_cells refused a batch"});
        break;
      }
    }
    const dsp::PlanResult inc = planner.plan();
    dsp::Planner fresh_planner;
    apply_race_options(fresh_planner);
    fresh_planner.set_map(planner.grid(), planner.params());
    fresh_planner.set_goal(goal);
    fresh_planner.set_start(start);
    const dsp::PlanResult fresh = fresh_planner.plan();
    // The textbook A* on the same changed map and query (its cost layer, O(map), is untimed),
    // where it decides the target for replans (see the header).
    const double inc_s = inc.stats.elapsed_s, fresh_s = fresh.stats.elapsed_s;
    const bool run_astar = astar_every_replan || (inc_s > 1e-3 && inc_s <= fresh_s + 1e-3) ||
                           (inc_s > fresh_s + 1e-3 && campaign.enters_worst(inc_s - fresh_s));
    dsp::bench::AStarResult a;
    double astar_s = std::numeric_limits<double>::infinity();
    if (run_astar) {
      dsp::bench::TextbookAStar astar(planner.grid(), planner.params());
      const auto t_astar = Clock::now();
      a = astar.search(start, goal);
      astar_s = seconds_since(t_astar);
    }

    Tally& t = tallies[static_cast<int>(place)];
    ++t.replans;
    t.incremental_expansions += inc.stats.expansions;
    t.fresh_expansions += fresh.stats.expansions;
    const double exp_ratio =
        static_cast<double>(inc.stats.expansions) /
        static_cast<double>(std::max<std::uint64_t>(1, fresh.stats.expansions));
    t.expansion_ratio.push_back(exp_ratio);
    if (fresh.stats.elapsed_s > 0)
      t.time_ratio.push_back(inc.stats.elapsed_s / fresh.stats.elapsed_s);
    t.replan_s.push_back(inc.stats.elapsed_s);
    t.fresh_s.push_back(fresh.stats.elapsed_s);
    if (run_astar)
      t.astar_s.push_back(astar_s);
    if (inc.stats.elapsed_s > std::min(fresh.stats.elapsed_s, astar_s) + 1e-3) {  // inf: not run
      ++t.slower_than_best;
      campaign.slow_replans.push_back({w.name, round_seed, episode, k, place, start, goal,
                                       !planner.grid().geometry().is_2d(), inc.stats.elapsed_s,
                                       fresh.stats.elapsed_s, astar_s, inc.stats.expansions,
                                       fresh.stats.expansions, a.expansions});
      campaign.note_excess(campaign.slow_replans.back().excess_s());
    }
    char buf[512];
    if (inc.status != fresh.status || (inc.ok() && !same_cost(inc.cost, fresh.cost))) {
      ++t.mismatches;
      std::snprintf(buf, sizeof buf,
                    "mismatch: incremental %s cost %.17g, fresh %s cost %.17g (r=%d C_u=%g)",
                    std::string(dsp::to_string(inc.status)).c_str(), inc.cost,
                    std::string(dsp::to_string(fresh.status)).c_str(), fresh.cost,
                    params.risk_radius_cells, params.unknown_cost);
      campaign.failures.push_back({w.name, round_seed, episode, k, place, buf});
    }
    if (run_astar && (a.found != fresh.ok() || (fresh.ok() && !same_cost(a.cost, fresh.cost)))) {
      ++t.mismatches;
      std::snprintf(
          buf, sizeof buf, "mismatch: textbook A* %s cost %.17g, fresh %s cost %.17g (r=%d C_u=%g)",
          a.found ? "found" : "no path", a.cost, std::string(dsp::to_string(fresh.status)).c_str(),
          fresh.cost, params.risk_radius_cells, params.unknown_cost);
      campaign.failures.push_back({w.name, round_seed, episode, k, place, buf});
    }
    if (inc.stats.safety_restarts != 0) {
      t.safety_restarts += inc.stats.safety_restarts;
      std::snprintf(buf, sizeof buf, "safety restarts: %u (incremental %llu expansions)",
                    inc.stats.safety_restarts,
                    static_cast<unsigned long long>(inc.stats.expansions));
      campaign.failures.push_back({w.name, round_seed, episode, k, place, buf});
    }
    if (fresh.stats.safety_restarts != 0) {
      t.safety_restarts += fresh.stats.safety_restarts;
      campaign.failures.push_back(
          {w.name, round_seed, episode, k, place, "safety restart in the fresh search"});
    }
    if (inc.stats.expansions > fresh.stats.expansions) {
      ++t.above_fresh;
      if (campaign.above_fresh_examples.size() < 20) {
        std::snprintf(buf, sizeof buf, "incremental %llu > fresh %llu expansions (r=%d C_u=%g)",
                      static_cast<unsigned long long>(inc.stats.expansions),
                      static_cast<unsigned long long>(fresh.stats.expansions),
                      params.risk_radius_cells, params.unknown_cost);
        campaign.above_fresh_examples.push_back({w.name, round_seed, episode, k, place, buf});
      }
    }
    if (!inc.ok())
      break;  // no path (both agree, or a mismatch was recorded): the episode ends
    current = inc;
  }
}

// ---- worlds ----------------------------------------------------------------------------------

std::vector<World> worlds(const std::string& data, bool quick) {
  std::vector<World> out;
  const auto file = [data](const std::string& rel) {
    return [path = data + "/" + rel](std::uint64_t) { return dsp::io::read_map(path); };
  };
  out.push_back({"geb079.bt", file("octomap/geb079.bt"), false, 4, quick ? 15 : 20, true, 30});
  out.push_back(
      {"freiburg1_360.bt", file("octomap/freiburg1_360.bt"), false, 1, quick ? 5 : 6, false, 30});
  out.push_back(
      {"depot.yaml", file("rosmap/depot.yaml"), false, quick ? 10 : 8, quick ? 25 : 30, true, 40});
  out.push_back({"turtlebot3_world.yaml", file("rosmap/turtlebot3_world.yaml"), false,
                 quick ? 10 : 8, quick ? 25 : 30, true, 30});
  const std::int32_t s2 = quick ? 300 : 400;
  out.push_back({"random 2D " + std::to_string(s2) + "x" + std::to_string(s2),
                 [s2](std::uint64_t seed) -> dsp::io::Result<dsp::OccupancyGrid> {
                   return random_world(seed * 31 + 2, s2, s2, 1);
                 },
                 true, quick ? 12 : 8, quick ? 25 : 30, true, 40});
  const std::int32_t s3 = quick ? 80 : 120, z3 = quick ? 24 : 30;
  out.push_back(
      {"random 3D " + std::to_string(s3) + "x" + std::to_string(s3) + "x" + std::to_string(z3),
       [s3, z3](std::uint64_t seed) -> dsp::io::Result<dsp::OccupancyGrid> {
         return random_world(seed * 31 + 3, s3, s3, z3);
       },
       true, quick ? 10 : 6, quick ? 20 : 25, true, 25});
  return out;
}

nlohmann::ordered_json tally_json(const Tally& t) {
  nlohmann::ordered_json j;
  j["replans"] = t.replans;
  j["mismatches"] = t.mismatches;
  j["safety_restarts"] = t.safety_restarts;
  j["above_fresh"] = t.above_fresh;
  j["expansion_ratio_median"] = quantile(t.expansion_ratio, 0.5);
  j["expansion_ratio_p95"] = quantile(t.expansion_ratio, 0.95);
  j["expansion_ratio_max"] = quantile(t.expansion_ratio, 1.0);
  j["time_ratio_median"] = quantile(t.time_ratio, 0.5);
  j["incremental_expansions"] = t.incremental_expansions;
  j["fresh_expansions"] = t.fresh_expansions;
  j["replan_median_s"] = quantile(t.replan_s, 0.5);
  j["fresh_median_s"] = quantile(t.fresh_s, 0.5);
  j["astar_runs"] = t.astar_s.size();
  j["astar_median_s"] = quantile(t.astar_s, 0.5);
  j["slower_than_best"] = t.slower_than_best;
  return j;
}

nlohmann::ordered_json failure_json(const Failure& f) {
  nlohmann::ordered_json j;
  j["world"] = f.world;
  j["round_seed"] = f.round_seed;
  j["episode"] = f.episode;
  j["replan"] = f.replan;
  j["place"] = place_name(f.place);
  j["what"] = f.what;
  return j;
}

std::string cell_text(const dsp::Cell& c, bool three_d) {
  return three_d ? std::to_string(c.x) + "," + std::to_string(c.y) + "," + std::to_string(c.z)
                 : std::to_string(c.x) + "," + std::to_string(c.y);
}

nlohmann::ordered_json slow_json(const SlowReplan& s) {
  const auto cell = [&](const dsp::Cell& c) {
    return s.three_d ? nlohmann::ordered_json::array({c.x, c.y, c.z})
                     : nlohmann::ordered_json::array({c.x, c.y});
  };
  nlohmann::ordered_json j;
  j["world"] = s.world;
  j["round_seed"] = s.round_seed;
  j["episode"] = s.episode;
  j["replan"] = s.replan;
  j["place"] = place_name(s.place);
  j["start"] = cell(s.start);
  j["goal"] = cell(s.goal);
  j["replan_s"] = s.replan_s;
  j["fresh_s"] = s.fresh_s;
  j["astar_s"] = std::isfinite(s.astar_s) ? nlohmann::ordered_json(s.astar_s) : nullptr;  // not run
  j["replan_expansions"] = s.replan_expansions;
  j["fresh_expansions"] = s.fresh_expansions;
  j["astar_expansions"] = s.astar_expansions;
  return j;
}

/// One row of the table of replans against the better fresh search.
void print_best_row(const std::string& world, const char* place, const Tally& t) {
  char astar_ms[32];
  std::snprintf(astar_ms, sizeof astar_ms, "%.3f", 1e3 * quantile(t.astar_s, 0.5));
  std::printf("| %s | %s | %llu | %.3f | %.3f | %zu | %s | %llu |\n", world.c_str(), place,
              static_cast<unsigned long long>(t.replans), 1e3 * quantile(t.replan_s, 0.5),
              1e3 * quantile(t.fresh_s, 0.5), t.astar_s.size(), t.astar_s.empty() ? "-" : astar_ms,
              static_cast<unsigned long long>(t.slower_than_best));
}

void print_failure(const char* kind, const Failure& f, bool quick) {
  std::printf(
      "- %s: %s, round seed %llu, episode %d, replan %d, %s: %s (replay: dsp_stress%s "
      "--seed %llu --only \"%s\")\n",
      kind, f.world.c_str(), static_cast<unsigned long long>(f.round_seed), f.episode, f.replan,
      place_name(f.place), f.what.c_str(), quick ? " --quick" : "",
      static_cast<unsigned long long>(f.round_seed), f.world.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dsp_stress: incremental replans checked against fresh searches"};
  bool quick = false, strict_expansions = false, astar_every_replan = false;
  double minutes = 0.0;
  std::uint64_t seed = 1;
  std::string data = DSP_TEST_DATA_DIR, only, json_path;
  app.add_flag("--quick", quick, "a short run (a few minutes at most): smaller random maps");
  app.add_option("--minutes", minutes,
                 "keep running rounds with new seeds until M minutes have passed");
  app.add_option("--seed", seed, "the first round's seed");
  app.add_option("--data", data, "the test data directory");
  app.add_option("--only", only, "only the worlds whose name contains TEXT");
  app.add_option("--json", json_path, "also write the figures to FILE");
  app.add_flag("--parallel", g_parallel,
               "every planner races its searches on threads of their own (RaceOptions::parallel)");
  app.add_flag("--strict-expansions", strict_expansions,
               "fail on a replan with more expansions than the fresh search");
  app.add_flag("--astar-every-replan", astar_every_replan,
               "run the textbook A* on every replan, not only on those slower than 1 ms (slow: "
               "its searches flood on the OctoMaps)");
  CLI11_PARSE(app, argc, argv);

  std::vector<World> ws = worlds(data, quick);
  std::erase_if(ws, [&](const World& w) { return w.name.find(only) == std::string::npos; });
  if (ws.empty()) {
    std::fprintf(stderr, "dsp_stress: --only '%s' matches no world\n", only.c_str());
    return 2;
  }
  Campaign campaign;
  for (const World& w : ws)
    campaign.world_order.push_back(w.name);
  struct Loaded {
    dsp::OccupancyGrid grid;
    std::vector<std::uint32_t> free_cells;
  };
  std::map<std::string, Loaded> cache;
  const auto t0 = Clock::now();
  const double budget_s = minutes * 60.0;
  std::uint64_t rounds = 0;
  for (std::uint64_t round_seed = seed;; ++round_seed) {
    for (const World& w : ws) {
      if (rounds > 0 && seconds_since(t0) > budget_s)
        break;
      Loaded* loaded = nullptr;
      if (!w.reload_per_seed && cache.contains(w.name)) {
        loaded = &cache[w.name];
      } else {
        auto grid = w.load(round_seed);
        if (!grid) {
          std::fprintf(stderr, "dsp_stress: %s\n", grid.error().c_str());
          return 2;
        }
        Loaded& l = cache[w.name];
        l.grid = std::move(grid.value());
        l.free_cells.clear();
        for (std::size_t i = 0; i < l.grid.size(); ++i)
          if (l.grid[i] == dsp::CellState::free)
            l.free_cells.push_back(static_cast<std::uint32_t>(i));
        loaded = &l;
      }
      for (int e = 0; e < w.episodes; ++e) {
        if (rounds > 0 && seconds_since(t0) > budget_s)
          break;
        std::fprintf(stderr, "\r[%6.0f s] seed %llu, %s: episode %d/%d        ", seconds_since(t0),
                     static_cast<unsigned long long>(round_seed), w.name.c_str(), e + 1,
                     w.episodes);
        run_episode(w, loaded->grid, astar_every_replan, loaded->free_cells, round_seed, e,
                    campaign);
      }
    }
    ++rounds;
    if (seconds_since(t0) > budget_s)
      break;
  }
  const double wall_s = seconds_since(t0);
  std::fprintf(stderr, "\n");

  std::printf("dsp_stress%s: %llu round(s) from seed %llu, %llu episodes, %.0f s\n\n",
              quick ? " --quick" : "", static_cast<unsigned long long>(rounds),
              static_cast<unsigned long long>(seed),
              static_cast<unsigned long long>(campaign.episodes), wall_s);
  std::printf(
      "| world | place | replans | cost/status mismatches | safety restarts | exp. > fresh | "
      "exp. ratio median | p95 | max | time ratio median |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n");
  nlohmann::ordered_json j;
  j["quick"] = quick;
  j["seed"] = seed;
  j["rounds"] = rounds;
  j["episodes"] = campaign.episodes;
  j["wall_s"] = wall_s;
  nlohmann::ordered_json jw = nlohmann::ordered_json::array();
  std::uint64_t replans = 0, mismatches = 0, restarts = 0, above = 0;
  std::array<Tally, kPlaces> all_worlds;
  for (const std::string& name : campaign.world_order) {
    nlohmann::ordered_json one;
    one["world"] = name;
    for (int p = 0; p < kPlaces; ++p) {
      const Tally& t = campaign.tallies[name][p];
      if (t.replans == 0)
        continue;
      Tally& a = all_worlds[p];
      a.replans += t.replans;
      a.mismatches += t.mismatches;
      a.safety_restarts += t.safety_restarts;
      a.above_fresh += t.above_fresh;
      a.expansion_ratio.insert(a.expansion_ratio.end(), t.expansion_ratio.begin(),
                               t.expansion_ratio.end());
      a.time_ratio.insert(a.time_ratio.end(), t.time_ratio.begin(), t.time_ratio.end());
      a.incremental_expansions += t.incremental_expansions;
      a.fresh_expansions += t.fresh_expansions;
      a.replan_s.insert(a.replan_s.end(), t.replan_s.begin(), t.replan_s.end());
      a.fresh_s.insert(a.fresh_s.end(), t.fresh_s.begin(), t.fresh_s.end());
      a.astar_s.insert(a.astar_s.end(), t.astar_s.begin(), t.astar_s.end());
      a.slower_than_best += t.slower_than_best;
      replans += t.replans;
      mismatches += t.mismatches;
      restarts += t.safety_restarts;
      above += t.above_fresh;
      one[place_name(static_cast<Place>(p))] = tally_json(t);
      std::printf("| %s | %s | %llu | %llu | %llu | %llu | %.4f | %.4f | %.4f | %.4f |\n",
                  name.c_str(), place_name(static_cast<Place>(p)),
                  static_cast<unsigned long long>(t.replans),
                  static_cast<unsigned long long>(t.mismatches),
                  static_cast<unsigned long long>(t.safety_restarts),
                  static_cast<unsigned long long>(t.above_fresh), quantile(t.expansion_ratio, 0.5),
                  quantile(t.expansion_ratio, 0.95), quantile(t.expansion_ratio, 1.0),
                  quantile(t.time_ratio, 0.5));
    }
    jw.push_back(one);
  }
  nlohmann::ordered_json jall;
  for (int p = 0; p < kPlaces; ++p) {
    const Tally& t = all_worlds[p];
    if (t.replans == 0)
      continue;
    jall[place_name(static_cast<Place>(p))] = tally_json(t);
    std::printf("| all worlds | %s | %llu | %llu | %llu | %llu | %.4f | %.4f | %.4f | %.4f |\n",
                place_name(static_cast<Place>(p)), static_cast<unsigned long long>(t.replans),
                static_cast<unsigned long long>(t.mismatches),
                static_cast<unsigned long long>(t.safety_restarts),
                static_cast<unsigned long long>(t.above_fresh), quantile(t.expansion_ratio, 0.5),
                quantile(t.expansion_ratio, 0.95), quantile(t.expansion_ratio, 1.0),
                quantile(t.time_ratio, 0.5));
  }
  std::printf(
      "\n%llu replans: %llu cost/status mismatches, %llu safety restarts, %llu with more "
      "expansions than the fresh search\n",
      static_cast<unsigned long long>(replans), static_cast<unsigned long long>(mismatches),
      static_cast<unsigned long long>(restarts), static_cast<unsigned long long>(above));
  // The first 40 failures in the text (all of them in --json), so a long run stays readable.
  constexpr std::size_t kPrinted = 40;
  for (std::size_t i = 0; i < std::min(kPrinted, campaign.failures.size()); ++i)
    print_failure("FAILURE", campaign.failures[i], quick);
  if (campaign.failures.size() > kPrinted)
    std::printf("- ... and %zu more failures (all in --json)\n",
                campaign.failures.size() - kPrinted);
  for (const Failure& f : campaign.above_fresh_examples)
    print_failure("above fresh", f, quick);

  // Replans against the better of a fresh dsp search and a fresh textbook A*.
  std::printf(
      "\nReplans against the better of a fresh dsp search and a fresh textbook A\\* on the "
      "changed map (the target: no replan slower than min(fresh dsp, fresh A\\*) + 1 "
      "ms). The A\\* runs only where it decides the verdict, on replans slower than 1 ms and at "
      "most the fresh dsp search + 1 ms, and on those entering the five worst so far (A\\* runs; "
      "every replan with --astar-every-replan); its median is over those runs.\n\n"
      "| world | place | replans | replan median ms | fresh dsp median ms | A\\* runs | fresh "
      "A\\* median ms | replans > min(fresh dsp, A\\*) + 1 ms |\n"
      "|---|---|---|---|---|---|---|---|\n");
  for (const std::string& name : campaign.world_order)
    for (int p = 0; p < kPlaces; ++p)
      if (campaign.tallies[name][p].replans != 0)
        print_best_row(name, place_name(static_cast<Place>(p)), campaign.tallies[name][p]);
  std::uint64_t slower = 0;
  for (int p = 0; p < kPlaces; ++p)
    if (all_worlds[p].replans != 0) {
      print_best_row("all worlds", place_name(static_cast<Place>(p)), all_worlds[p]);
      slower += all_worlds[p].slower_than_best;
    }
  std::vector<SlowReplan> slow = campaign.slow_replans;
  std::sort(slow.begin(), slow.end(),
            [](const SlowReplan& a, const SlowReplan& b) { return a.excess_s() > b.excess_s(); });
  std::printf("\n%llu of %llu replans slower than min(fresh dsp, fresh A\\*) + 1 ms%s\n",
              static_cast<unsigned long long>(slower), static_cast<unsigned long long>(replans),
              slow.empty() ? "" : "; the worst 5 (replan - min(fresh dsp, fresh A\\*)):");
  if (!slow.empty())
    std::printf(
        "\n| world | round seed | episode | replan | place | start -> goal | replan ms (exp.) | "
        "fresh dsp ms (exp.) | fresh A\\* ms (exp.) |\n|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t i = 0; i < std::min<std::size_t>(5, slow.size()); ++i) {
    const SlowReplan& s = slow[i];
    char astar_text[64] = "not run (the fresh dsp search decides)";
    if (std::isfinite(s.astar_s))
      std::snprintf(astar_text, sizeof astar_text, "%.3f (%llu)", 1e3 * s.astar_s,
                    static_cast<unsigned long long>(s.astar_expansions));
    std::printf("| %s | %llu | %d | %d | %s | %s -> %s | %.3f (%llu) | %.3f (%llu) | %s |\n",
                s.world.c_str(), static_cast<unsigned long long>(s.round_seed), s.episode, s.replan,
                place_name(s.place), cell_text(s.start, s.three_d).c_str(),
                cell_text(s.goal, s.three_d).c_str(), 1e3 * s.replan_s,
                static_cast<unsigned long long>(s.replan_expansions), 1e3 * s.fresh_s,
                static_cast<unsigned long long>(s.fresh_expansions), astar_text);
  }
  j["worlds"] = jw;
  j["all_worlds"] = jall;
  j["replans"] = replans;
  j["mismatches"] = mismatches;
  j["safety_restarts"] = restarts;
  j["above_fresh"] = above;
  nlohmann::ordered_json jf = nlohmann::ordered_json::array();
  for (const Failure& f : campaign.failures)
    jf.push_back(failure_json(f));
  j["failures"] = jf;
  nlohmann::ordered_json ja = nlohmann::ordered_json::array();
  for (const Failure& f : campaign.above_fresh_examples)
    ja.push_back(failure_json(f));
  j["above_fresh_examples"] = ja;
  j["slower_than_best"] = slower;
  nlohmann::ordered_json js = nlohmann::ordered_json::array();
  for (const SlowReplan& s : slow)
    js.push_back(slow_json(s));
  j["slower_than_best_replans"] = js;  // worst first
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << j.dump(2) << '\n';
    if (!out) {
      std::fprintf(stderr, "dsp_stress: cannot write %s\n", json_path.c_str());
      return 2;
    }
  }
  const bool failed = !campaign.failures.empty() || mismatches != 0 || restarts != 0 ||
                      (strict_expansions && above != 0);
  return failed ? 1 : 0;
}
