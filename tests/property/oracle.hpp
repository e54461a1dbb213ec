// Independent oracles for the property tests: the D*+ cost model evaluated by brute force and a
// plain Dijkstra search, both written from the contract text in cost_model.hpp (not from the
// library's implementation), plus the random generators and path checks the tests share.
//
// The oracle uses only the library's data types (Cell, GridGeometry, OccupancyGrid, CostParams,
// PlanResult); every number it produces is computed here.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <queue>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/planner.hpp"
#include "dsp/status.hpp"

namespace dsp::test {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- cells and moves -------------------------------------------------------------------------

/// Linear index x + sx * (y + sy * z), computed here rather than by GridGeometry::index().
inline std::size_t linear_index(const GridGeometry& g, const Cell& c) {
  return static_cast<std::size_t>(c.x) +
         static_cast<std::size_t>(g.size_x) *
             (static_cast<std::size_t>(c.y) +
              static_cast<std::size_t>(g.size_y) * static_cast<std::size_t>(c.z));
}

inline bool inside(const GridGeometry& g, const Cell& c) {
  return c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < g.size_x && c.y < g.size_y && c.z < g.size_z;
}

/// Every cell of the grid in linear-index order.
inline std::vector<Cell> all_cells(const GridGeometry& g) {
  std::vector<Cell> out;
  out.reserve(g.cell_count());
  for (std::int32_t z = 0; z < g.size_z; ++z) {
    for (std::int32_t y = 0; y < g.size_y; ++y) {
      for (std::int32_t x = 0; x < g.size_x; ++x) {
        out.push_back(Cell{x, y, z});
      }
    }
  }
  return out;
}

inline CellState state_at(const OccupancyGrid& grid, const Cell& c) {
  return grid.at(c);
}

/// Occupied, or outside the grid (the box rule treats both alike).
inline bool blocked(const OccupancyGrid& grid, const Cell& c) {
  return !inside(grid.geometry(), c) || state_at(grid, c) == CellState::occupied;
}

/// The 8 (2D, size_z == 1) or 26 (3D) neighbour offsets.
inline std::vector<Cell> neighbour_offsets(const GridGeometry& g) {
  std::vector<Cell> out;
  const std::int32_t zr = g.size_z == 1 ? 0 : 1;
  for (std::int32_t dz = -zr; dz <= zr; ++dz) {
    for (std::int32_t dy = -1; dy <= 1; ++dy) {
      for (std::int32_t dx = -1; dx <= 1; ++dx) {
        if (dx != 0 || dy != 0 || dz != 0) {
          out.push_back(Cell{dx, dy, dz});
        }
      }
    }
  }
  return out;
}

inline Cell add(const Cell& a, const Cell& b) {
  return Cell{a.x + b.x, a.y + b.y, a.z + b.z};
}

inline std::int32_t chebyshev(const Cell& a, const Cell& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

/// |step| in cell units: 1, sqrt 2 or sqrt 3 for neighbours.
inline double step_length(const Cell& a, const Cell& b) {
  const int n = (a.x != b.x ? 1 : 0) + (a.y != b.y ? 1 : 0) + (a.z != b.z ? 1 : 0);
  return std::sqrt(static_cast<double>(n));
}

/// The box rule: u and v are neighbours (of the grid's connectivity) and no cell of the box they
/// span is occupied or outside the grid.
inline bool move_is_legal(const OccupancyGrid& grid, const Cell& u, const Cell& v) {
  if (chebyshev(u, v) != 1) {
    return false;
  }
  if (grid.geometry().size_z == 1 && (u.z != 0 || v.z != 0)) {
    return false;
  }
  const std::int32_t xs[2] = {u.x, v.x};
  const std::int32_t ys[2] = {u.y, v.y};
  const std::int32_t zs[2] = {u.z, v.z};
  for (const std::int32_t x : xs) {
    for (const std::int32_t y : ys) {
      for (const std::int32_t z : zs) {
        if (blocked(grid, Cell{x, y, z})) {
          return false;
        }
      }
    }
  }
  return true;
}

// ---- the cost model by brute force -----------------------------------------------------------

/// min dx^2 + dy^2 + dz^2 over occupied cells within Chebyshev distance r, or kNoObstacle.
inline std::vector<std::int32_t> brute_obstacle_distance_sq(const OccupancyGrid& grid,
                                                            std::int32_t r) {
  const GridGeometry& g = grid.geometry();
  std::vector<std::int32_t> out;
  out.reserve(g.cell_count());
  for (const Cell& v : all_cells(g)) {
    std::int32_t best = kNoObstacle;
    for (std::int32_t dz = -r; dz <= r; ++dz) {
      for (std::int32_t dy = -r; dy <= r; ++dy) {
        for (std::int32_t dx = -r; dx <= r; ++dx) {
          const Cell o{v.x + dx, v.y + dy, v.z + dz};
          if (inside(g, o) && state_at(grid, o) == CellState::occupied) {
            best = std::min(best, dx * dx + dy * dy + dz * dz);
          }
        }
      }
    }
    out.push_back(best);
  }
  return out;
}

/// C_r of every cell, straight from the text of both formulas.
inline std::vector<double> brute_risk(const OccupancyGrid& grid, const CostParams& p) {
  const GridGeometry& g = grid.geometry();
  const std::vector<Cell> cells = all_cells(g);
  const std::int32_t r = p.risk_radius_cells;
  std::vector<double> out;
  out.reserve(cells.size());
  if (p.risk_formula == RiskFormula::released) {
    // max over occupied o with max(|dx|,|dy|,|dz|) <= r of C_u / (dx^2 + dy^2 + dz^2 + 2); the
    // cells o with Chebyshev distance <= r are exactly the (clipped) window enumerated here.
    for (const Cell& v : cells) {
      double best = 0.0;
      for (std::int32_t dz = -r; dz <= r; ++dz) {
        for (std::int32_t dy = -r; dy <= r; ++dy) {
          for (std::int32_t dx = -r; dx <= r; ++dx) {
            const Cell o{v.x + dx, v.y + dy, v.z + dz};
            if (inside(g, o) && state_at(grid, o) == CellState::occupied) {
              best = std::max(
                  best, p.unknown_cost / static_cast<double>(dx * dx + dy * dy + dz * dz + 2));
            }
          }
        }
      }
      out.push_back(best);
    }
    return out;
  }
  // paper: C_u / (d + 1), d the Euclidean distance to the nearest occupied cell of the whole
  // grid, when d < r.
  std::vector<Cell> occupied;
  for (const Cell& c : cells) {
    if (state_at(grid, c) == CellState::occupied) {
      occupied.push_back(c);
    }
  }
  for (const Cell& v : cells) {
    std::int64_t d2 = std::numeric_limits<std::int64_t>::max();
    for (const Cell& o : occupied) {
      const std::int64_t dx = o.x - v.x;
      const std::int64_t dy = o.y - v.y;
      const std::int64_t dz = o.z - v.z;
      d2 = std::min(d2, dx * dx + dy * dy + dz * dz);
    }
    const double d = occupied.empty() ? kInf : std::sqrt(static_cast<double>(d2));
    out.push_back(d < static_cast<double>(r) ? p.unknown_cost / (d + 1.0) : 0.0);
  }
  return out;
}

/// The robot's body stamped by brute force: `grid` with every cell whose centre lies within
/// robot_radius_m of an occupied cell's centre (squared distance in metres, the contract's
/// relative rounding of 1e-9 on the radius in cells) set occupied. The grid's edge and unknown
/// cells block nothing.
inline OccupancyGrid brute_blocked_grid(const OccupancyGrid& grid, double robot_radius_m) {
  const GridGeometry& g = grid.geometry();
  OccupancyGrid out = grid;
  if (!(robot_radius_m > 0.0)) {
    return out;
  }
  const double q = robot_radius_m / g.resolution_m;  // the radius in cells
  const auto r = static_cast<std::int32_t>(std::ceil(q));
  for (const Cell& o : all_cells(g)) {
    if (state_at(grid, o) != CellState::occupied) {
      continue;
    }
    for (std::int32_t dz = -r; dz <= r; ++dz) {
      for (std::int32_t dy = -r; dy <= r; ++dy) {
        for (std::int32_t dx = -r; dx <= r; ++dx) {
          const Cell v{o.x + dx, o.y + dy, o.z + dz};
          const double d2 = static_cast<double>(dx * dx + dy * dy + dz * dz);
          if (inside(g, v) && d2 <= q * q * (1.0 + 1e-9)) {
            out.set(v, CellState::occupied);
          }
        }
      }
    }
  }
  return out;
}

/// C(v) of every cell: C_f + C_r, C_u + C_r, or +infinity for occupied cells; with a robot
/// radius, those of the stamped grid (brute_blocked_grid).
inline std::vector<double> brute_cell_costs(const OccupancyGrid& original, const CostParams& p) {
  const OccupancyGrid grid = brute_blocked_grid(original, p.robot_radius_m);
  const std::vector<double> risk = brute_risk(grid, p);
  std::vector<double> out(risk.size());
  for (std::size_t i = 0; i < risk.size(); ++i) {
    switch (grid[i]) {
      case CellState::free:
        out[i] = p.free_cost + risk[i];
        break;
      case CellState::unknown:
        out[i] = p.unknown_cost + risk[i];
        break;
      case CellState::occupied:
        out[i] = kInf;
        break;
    }
  }
  return out;
}

/// |step| * (C(u) + C(v)) / 2.
inline double move_cost(const std::vector<double>& costs, const GridGeometry& g, const Cell& u,
                        const Cell& v) {
  return step_length(u, v) * (costs[linear_index(g, u)] + costs[linear_index(g, v)]) / 2.0;
}

/// The cheapest path cost from start to goal (+infinity when there is none), by a textbook
/// Dijkstra over legal moves. Preconditions: start and goal are inside and not occupied.
inline double dijkstra_cost(const OccupancyGrid& grid, const std::vector<double>& costs,
                            const Cell& start, const Cell& goal) {
  const GridGeometry& g = grid.geometry();
  const std::vector<Cell> offsets = neighbour_offsets(g);
  std::vector<double> dist(g.cell_count(), kInf);
  std::vector<bool> done(g.cell_count(), false);
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const std::vector<Cell> cells = all_cells(g);
  const std::size_t s = linear_index(g, start);
  const std::size_t t = linear_index(g, goal);
  dist[s] = 0.0;
  open.push({0.0, s});
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (done[i]) {
      continue;
    }
    done[i] = true;
    if (i == t) {
      return d;
    }
    const Cell& u = cells[i];
    for (const Cell& off : offsets) {
      const Cell v = add(u, off);
      if (!move_is_legal(grid, u, v)) {
        continue;
      }
      const std::size_t j = linear_index(g, v);
      const double nd = d + move_cost(costs, g, u, v);
      if (nd < dist[j]) {
        dist[j] = nd;
        open.push({nd, j});
      }
    }
  }
  return kInf;
}

inline double dijkstra_cost(const OccupancyGrid& grid, const CostParams& p, const Cell& start,
                            const Cell& goal) {
  return dijkstra_cost(brute_blocked_grid(grid, p.robot_radius_m), brute_cell_costs(grid, p), start,
                       goal);
}

/// What plan(start, goal) must return. When several problems apply (e.g. both ends occupied) the
/// contract does not order them, so each of them is accepted.
struct Expectation {
  std::vector<Status> allowed;
  double cost = kInf;  ///< the optimal cost when allowed == {ok}
};

/// With a robot radius: `grid` the map, `body` its stamped grid (brute_blocked_grid), `costs`
/// those of body. An end that body blocks and the map does not lies in the clearance.
inline Expectation expected_plan(const OccupancyGrid& map, const OccupancyGrid& grid,
                                 const std::vector<double>& costs, const Cell& start,
                                 const Cell& goal) {
  const GridGeometry& g = grid.geometry();
  Expectation e;
  const bool start_in = inside(g, start);
  const bool goal_in = inside(g, goal);
  if (!start_in) {
    e.allowed.push_back(Status::start_out_of_map);
  }
  if (!goal_in) {
    e.allowed.push_back(Status::goal_out_of_map);
  }
  if (start_in && state_at(grid, start) == CellState::occupied) {
    e.allowed.push_back(state_at(map, start) == CellState::occupied ? Status::start_occupied
                                                                    : Status::start_in_clearance);
  }
  if (goal_in && state_at(grid, goal) == CellState::occupied) {
    e.allowed.push_back(state_at(map, goal) == CellState::occupied ? Status::goal_occupied
                                                                   : Status::goal_in_clearance);
  }
  if (!e.allowed.empty()) {
    return e;
  }
  e.cost = dijkstra_cost(grid, costs, start, goal);
  e.allowed.push_back(std::isfinite(e.cost) ? Status::ok : Status::no_path);
  return e;
}

inline Expectation expected_plan(const OccupancyGrid& grid, const std::vector<double>& costs,
                                 const Cell& start, const Cell& goal) {
  return expected_plan(grid, grid, costs, start, goal);
}

// ---- comparisons and descriptions ------------------------------------------------------------

/// |a - b| <= rel * max(|a|, |b|) (plus a tiny absolute slack for zero); equal infinities match.
inline ::testing::AssertionResult rel_near(double expected, double actual, double rel) {
  if (expected == actual) {
    return ::testing::AssertionSuccess();
  }
  const double scale = std::max(std::abs(expected), std::abs(actual));
  if (std::isfinite(expected) && std::isfinite(actual) &&
      std::abs(expected - actual) <= rel * scale + 1e-300) {
    return ::testing::AssertionSuccess();
  }
  std::ostringstream os;
  os.precision(17);
  os << "expected " << expected << ", actual " << actual << " (diff " << (actual - expected)
     << ", allowed relative " << rel << ")";
  return ::testing::AssertionFailure() << os.str();
}

inline std::string describe(const Cell& c) {
  std::ostringstream os;
  os << "(" << c.x << "," << c.y << "," << c.z << ")";
  return os.str();
}

inline std::string describe(const CostParams& p) {
  std::ostringstream os;
  os.precision(17);
  os << "C_f=" << p.free_cost << " C_u=" << p.unknown_cost << " r=" << p.risk_radius_cells
     << " formula=" << (p.risk_formula == RiskFormula::released ? "released" : "paper");
  if (p.robot_radius_m != 0.0) {
    os << " M=" << p.robot_radius_m;
  }
  return os.str();
}

inline std::string describe(const GridGeometry& g) {
  std::ostringstream os;
  os.precision(17);
  os << g.size_x << "x" << g.size_y << "x" << g.size_z << " res=" << g.resolution_m << " origin=("
     << g.origin_m.x << "," << g.origin_m.y << "," << g.origin_m.z << ")";
  return os.str();
}

/// The grid as text, one row per line, y growing downwards, layers separated by a blank line:
/// '.' free, '?' unknown, '#' occupied.
inline std::string render(const OccupancyGrid& grid) {
  const GridGeometry& g = grid.geometry();
  std::string out;
  for (std::int32_t z = 0; z < g.size_z; ++z) {
    if (g.size_z > 1) {
      out += "z=" + std::to_string(z) + "\n";
    }
    for (std::int32_t y = 0; y < g.size_y; ++y) {
      for (std::int32_t x = 0; x < g.size_x; ++x) {
        const CellState s = state_at(grid, Cell{x, y, z});
        out += s == CellState::free ? '.' : (s == CellState::unknown ? '?' : '#');
      }
      out += '\n';
    }
  }
  return out;
}

// ---- random inputs ---------------------------------------------------------------------------

inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

inline std::int32_t uniform_int(std::mt19937& rng, std::int32_t lo, std::int32_t hi) {
  return std::uniform_int_distribution<std::int32_t>(lo, hi)(rng);
}

inline bool chance(std::mt19937& rng, double p) {
  return uniform(rng, 0.0, 1.0) < p;
}

/// A geometry of the given size with a random resolution and origin.
inline GridGeometry random_geometry(std::mt19937& rng, std::int32_t sx, std::int32_t sy,
                                    std::int32_t sz) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = uniform(rng, 0.05, 2.0);
  g.origin_m = Point{uniform(rng, -50.0, 50.0), uniform(rng, -50.0, 50.0),
                     sz == 1 ? 0.0 : uniform(rng, -10.0, 10.0)};
  return g;
}

inline CellState random_state(std::mt19937& rng, double p_occupied, double p_unknown) {
  const double u = uniform(rng, 0.0, 1.0);
  if (u < p_occupied) {
    return CellState::occupied;
  }
  if (u < p_occupied + p_unknown) {
    return CellState::unknown;
  }
  return CellState::free;
}

inline OccupancyGrid random_grid(std::mt19937& rng, const GridGeometry& g, double p_occupied,
                                 double p_unknown) {
  OccupancyGrid grid(g, CellState::free);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    grid.set(g.cell(i), random_state(rng, p_occupied, p_unknown));
  }
  return grid;
}

/// C_f in [0.5, 3]; C_u in [C_f, 200], sometimes exactly C_f, sometimes the default 10000;
/// r in [0, max_radius]; either formula.
inline CostParams random_params(std::mt19937& rng, std::int32_t max_radius) {
  CostParams p;
  p.free_cost = uniform(rng, 0.5, 3.0);
  const double u = uniform(rng, 0.0, 1.0);
  if (u < 0.2) {
    p.unknown_cost = 10000.0;
  } else if (u < 0.25) {
    p.unknown_cost = p.free_cost;
  } else {
    p.unknown_cost = uniform(rng, p.free_cost, 200.0);
  }
  p.risk_radius_cells = uniform_int(rng, 0, max_radius);
  p.risk_formula = chance(rng, 0.5) ? RiskFormula::released : RiskFormula::paper;
  return p;
}

/// A robot radius in metres of grid g: 0 to 4 cells, whole and fractional numbers of cells.
inline double random_robot_radius(std::mt19937& rng, const GridGeometry& g) {
  static constexpr double kCells[] = {0.0, 0.5, 1.0, 1.0, 1.5, 2.0, 2.0, 2.3, 3.0, 3.7, 4.0};
  return kCells[uniform_int(rng, 0, 10)] * g.resolution_m;
}

inline Cell random_cell(std::mt19937& rng, const GridGeometry& g) {
  return Cell{uniform_int(rng, 0, g.size_x - 1), uniform_int(rng, 0, g.size_y - 1),
              uniform_int(rng, 0, g.size_z - 1)};
}

/// A cell just outside the grid (or far outside, or off the single layer of a 2D grid).
inline Cell random_outside_cell(std::mt19937& rng, const GridGeometry& g) {
  Cell c = random_cell(rng, g);
  switch (uniform_int(rng, 0, 6)) {
    case 0:
      c.x = -1;
      break;
    case 1:
      c.x = g.size_x;
      break;
    case 2:
      c.y = -1;
      break;
    case 3:
      c.y = g.size_y;
      break;
    case 4:
      c.z = g.size_z;
      break;
    case 5:
      c.z = -1;
      break;
    default:
      c.x = std::numeric_limits<std::int32_t>::min();
      c.y = std::numeric_limits<std::int32_t>::max();
      break;
  }
  return c;
}

/// A uniformly chosen cell whose state is in `states`, or nullopt when there is none.
inline std::optional<Cell> random_cell_in(std::mt19937& rng, const OccupancyGrid& grid,
                                          std::initializer_list<CellState> states) {
  std::vector<Cell> candidates;
  for (const Cell& c : all_cells(grid.geometry())) {
    const CellState s = state_at(grid, c);
    if (std::find(states.begin(), states.end(), s) != states.end()) {
      candidates.push_back(c);
    }
  }
  if (candidates.empty()) {
    return std::nullopt;
  }
  return candidates[static_cast<std::size_t>(
      uniform_int(rng, 0, static_cast<std::int32_t>(candidates.size()) - 1))];
}

// ---- checks of a plan result -----------------------------------------------------------------

/// Checks that `r` is a legal path from start to goal on `grid`, that its cost, lengths and
/// points agree with the cells, and that the cost equals `expected_cost` (relative 1e-9).
/// `costs` are the oracle's cell costs of `grid`.
inline void check_path(const PlanResult& r, const OccupancyGrid& grid,
                       const std::vector<double>& costs, const Cell& start, const Cell& goal,
                       double expected_cost) {
  const GridGeometry& g = grid.geometry();
  ASSERT_FALSE(r.cells.empty());
  EXPECT_EQ(r.cells.front(), start) << describe(r.cells.front()) << " vs " << describe(start);
  EXPECT_EQ(r.cells.back(), goal) << describe(r.cells.back()) << " vs " << describe(goal);
  ASSERT_EQ(r.points.size(), r.cells.size());
  double cost = 0.0;
  double length = 0.0;
  for (std::size_t i = 0; i < r.cells.size(); ++i) {
    const Cell& c = r.cells[i];
    ASSERT_TRUE(inside(g, c)) << "path cell " << i << " " << describe(c) << " outside the grid";
    ASSERT_NE(state_at(grid, c), CellState::occupied)
        << "path cell " << i << " " << describe(c) << " is occupied";
    EXPECT_EQ(r.points[i], g.to_world(c)) << "point " << i;
    const Point centre{g.origin_m.x + (c.x + 0.5) * g.resolution_m,
                       g.origin_m.y + (c.y + 0.5) * g.resolution_m,
                       g.origin_m.z + (c.z + 0.5) * g.resolution_m};
    EXPECT_NEAR(r.points[i].x, centre.x, 1e-9) << "point " << i;
    EXPECT_NEAR(r.points[i].y, centre.y, 1e-9) << "point " << i;
    EXPECT_NEAR(r.points[i].z, centre.z, 1e-9) << "point " << i;
    if (i > 0) {
      const Cell& u = r.cells[i - 1];
      ASSERT_EQ(chebyshev(u, c), 1) << "cells " << i - 1 << "," << i << ": " << describe(u)
                                    << " -> " << describe(c) << " are not neighbours";
      ASSERT_TRUE(move_is_legal(grid, u, c))
          << "illegal move (box rule) " << describe(u) << " -> " << describe(c);
      cost += move_cost(costs, g, u, c);
      length += step_length(u, c);
    }
  }
  EXPECT_TRUE(rel_near(cost, r.cost, 1e-9)) << "PlanResult::cost vs the sum along its cells";
  EXPECT_TRUE(rel_near(expected_cost, r.cost, 1e-9)) << "PlanResult::cost vs Dijkstra";
  EXPECT_TRUE(rel_near(length, r.length_cells, 1e-9)) << "length_cells";
  EXPECT_TRUE(rel_near(r.length_cells * g.resolution_m, r.length_m, 1e-9)) << "length_m";
}

/// Checks a plan result against the oracle's expectation for plan(start, goal) on `grid`.
inline void check_plan(const PlanResult& r, const OccupancyGrid& grid,
                       const std::vector<double>& costs, const Cell& start, const Cell& goal,
                       const Expectation& e) {
  const bool allowed = std::find(e.allowed.begin(), e.allowed.end(), r.status) != e.allowed.end();
  std::string names;
  for (const Status s : e.allowed) {
    names += std::string(dsp::to_string(s)) + " ";
  }
  ASSERT_TRUE(allowed) << "status " << std::string(dsp::to_string(r.status))
                       << ", expected one of: " << names << "(Dijkstra cost " << e.cost
                       << ", planner cost " << r.cost << ")";
  if (r.status == Status::ok) {
    check_path(r, grid, costs, start, goal, e.cost);
  } else {
    EXPECT_TRUE(r.cells.empty()) << "cells must be empty unless ok";
  }
}

}  // namespace dsp::test
