// Property test: the cost layer's block storage, through the public API only. Large,
// mostly unknown maps (several blocks a side, sizes that are not multiples of the block's) with
// sparse clusters of known cells, some touching the grid's faces and corners, under risk radii
// that reach zero, one, two and three blocks away: every cell's Planner::cell_cost must be
// dsp::cell_costs of the same grid, bit for bit, after set_map, after batches of update_cells
// (obstacles removed, obstacles appearing in untouched unknown space) and after update_map
// sequences that grow, shrink and move the map so that cells leave the window and come back;
// and plan() must cost what a fresh Planner and the Dijkstra oracle find.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/planner.hpp"
#include "property/oracle.hpp"

namespace dsp::test {
namespace {

// Radii within a block (0, 1, 2, 7), just over half a 2D block and over a 3D one (9), and over
// a 2D block and two 3D ones (17).
constexpr std::int32_t kRadii[] = {0, 1, 2, 7, 9, 17};

CostParams params_of(std::int32_t radius, RiskFormula formula, double unknown_cost) {
  CostParams p;
  p.free_cost = 1.0;
  p.unknown_cost = unknown_cost;
  p.risk_radius_cells = radius;
  p.risk_formula = formula;
  return p;
}

void set_if_inside(OccupancyGrid& grid, const Cell& c, CellState s) {
  if (inside(grid.geometry(), c))
    grid.set(c, s);
}

/// The box of cells [lo, lo + size) (clipped to the grid), each occupied with probability
/// p_occupied, else free.
void put_box(std::mt19937& rng, OccupancyGrid& grid, const Cell& lo, const Cell& size,
             double p_occupied) {
  for (std::int32_t z = lo.z; z < lo.z + size.z; ++z) {
    for (std::int32_t y = lo.y; y < lo.y + size.y; ++y) {
      for (std::int32_t x = lo.x; x < lo.x + size.x; ++x)
        set_if_inside(grid, Cell{x, y, z},
                      chance(rng, p_occupied) ? CellState::occupied : CellState::free);
    }
  }
}

/// Sizes in [1, max] along each axis (1 along z in 2D).
Cell random_size(std::mt19937& rng, const GridGeometry& g, std::int32_t max) {
  return Cell{uniform_int(rng, 1, max), uniform_int(rng, 1, max),
              g.is_2d() ? 1 : uniform_int(rng, 1, max)};
}

/// A box of up to `max` cells a side at `lo` (see put_box).
void put_cluster(std::mt19937& rng, OccupancyGrid& grid, const Cell& lo, std::int32_t max,
                 double p_occupied) {
  put_box(rng, grid, lo, random_size(rng, grid.geometry(), max), p_occupied);
}

/// A mostly unknown grid: clusters in corners, flush with every face, and a few inside, plus
/// lone occupied and free cells.
OccupancyGrid sparse_grid(std::mt19937& rng, const GridGeometry& g) {
  OccupancyGrid grid(g, CellState::unknown);
  const int axes = g.is_2d() ? 2 : 3;
  const std::int32_t hi[3] = {g.size_x - 1, g.size_y - 1, g.size_z - 1};
  // Corners: the cluster's box holds the corner cell.
  for (int corner = 0; corner < (1 << axes); ++corner) {
    if (chance(rng, 0.25))
      continue;
    const Cell size = random_size(rng, g, 4);
    const Cell lo{(corner & 1) ? hi[0] - size.x + 1 : 0, (corner & 2) ? hi[1] - size.y + 1 : 0,
                  (corner & 4) ? hi[2] - size.z + 1 : 0};
    put_box(rng, grid, lo, size, 0.6);
  }
  // Faces: one or two clusters flush with each face.
  for (int axis = 0; axis < axes; ++axis) {
    for (int side = 0; side < 2; ++side) {
      for (int k = uniform_int(rng, 1, 2); k > 0; --k) {
        Cell lo = random_cell(rng, g);
        const Cell size = random_size(rng, g, 5);
        const std::int32_t extent = axis == 0 ? size.x : (axis == 1 ? size.y : size.z);
        std::int32_t& a = axis == 0 ? lo.x : (axis == 1 ? lo.y : lo.z);
        a = side == 0 ? 0 : hi[axis] - extent + 1;
        put_box(rng, grid, lo, size, 0.5);
      }
    }
  }
  for (int k = uniform_int(rng, 2, 5); k > 0; --k)
    put_cluster(rng, grid, random_cell(rng, g), 6, 0.3);
  for (int k = uniform_int(rng, 2, 6); k > 0; --k)
    set_if_inside(grid, random_cell(rng, g), CellState::occupied);
  for (int k = uniform_int(rng, 1, 4); k > 0; --k)
    set_if_inside(grid, random_cell(rng, g), CellState::free);
  return grid;
}

/// Every cell's Planner::cell_cost is want[cell] (linear order), bit for bit (+infinity for
/// occupied cells). Reports the first few differences with the cell's state and obstacle
/// distance.
void expect_costs(const Planner& planner, const std::vector<double>& want, const char* what) {
  const OccupancyGrid& grid = planner.grid();
  const GridGeometry& g = grid.geometry();
  std::vector<std::int32_t> d2;
  int reported = 0;
  for (const Cell& c : all_cells(g)) {
    const std::size_t i = linear_index(g, c);
    const double got = planner.cell_cost(c);
    if (got == want[i])
      continue;
    if (d2.empty())
      d2 = obstacle_distance_sq(grid, planner.params().risk_radius_cells);
    std::ostringstream os;
    os.precision(17);
    os << "cell " << describe(c) << " state " << static_cast<int>(grid[i]) << " d2 " << d2[i]
       << ": cell_cost " << got << ", " << what << " " << want[i];
    ADD_FAILURE() << os.str();
    if (++reported == 6)
      return;
  }
}

/// Every cell's Planner::cell_cost is dsp::cell_costs(grid, params), and the planner holds
/// `grid`.
void expect_costs_are_the_formulas(const Planner& planner, const OccupancyGrid& grid,
                                   const CostParams& params) {
  ASSERT_TRUE(planner.grid() == grid) << "the planner's grid is not the test's";
  expect_costs(planner, cell_costs(grid, params), "dsp::cell_costs");
}

/// What a planner's state is compared with after a step: a planner built from scratch on its
/// grid, and dsp::cell_costs of that grid.
struct Reference {
  Planner fresh;
  std::vector<double> costs;

  Reference(const OccupancyGrid& grid, const CostParams& params) : costs(cell_costs(grid, params)) {
    EXPECT_EQ(fresh.set_map(grid, params), Status::ok);
  }
};

/// Every cell's cost equals the fresh planner's and the formula's, bit for bit.
void expect_costs_are_a_fresh_planners(const Planner& planner, const Reference& ref) {
  const OccupancyGrid& grid = planner.grid();
  std::vector<double> fresh(grid.size());
  for (const Cell& c : all_cells(grid.geometry()))
    fresh[linear_index(grid.geometry(), c)] = ref.fresh.cell_cost(c);
  expect_costs(planner, fresh, "fresh planner");
  expect_costs(planner, ref.costs, "dsp::cell_costs");
}

/// plan() of `planner` (its own start and goal) against the reference's fresh planner (same
/// status, cost to 1e-9) and the Dijkstra oracle over dsp::cell_costs (the path's legality and
/// cost).
void expect_plan_is_a_fresh_planners(Planner& planner, Reference& ref) {
  const OccupancyGrid& grid = planner.grid();
  const Cell start = *planner.start();
  const Cell goal = *planner.goal();
  SCOPED_TRACE("plan " + describe(start) + " -> " + describe(goal));
  const PlanResult r = planner.plan();
  const PlanResult f = ref.fresh.plan(start, goal);
  EXPECT_EQ(std::string(to_string(r.status)), std::string(to_string(f.status)));
  if (r.ok() && f.ok()) {
    EXPECT_TRUE(rel_near(f.cost, r.cost, 1e-9)) << "incremental vs fresh planner";
  }
  check_plan(r, grid, ref.costs, start, goal, expected_plan(grid, ref.costs, start, goal));
}

GridGeometry geometry_of(std::int32_t sx, std::int32_t sy, std::int32_t sz) {
  GridGeometry g;
  g.size_x = sx;
  g.size_y = sy;
  g.size_z = sz;
  g.resolution_m = 0.25;
  g.origin_m = Point{-3.0, 7.5, sz == 1 ? 0.0 : -1.25};
  return g;
}

// ---- a. set_map ---------------------------------------------------------------------------

void check_sparse_maps(const std::vector<GridGeometry>& sizes, std::uint32_t seed0) {
  std::uint32_t seed = seed0;
  for (const GridGeometry& g : sizes) {
    for (const std::int32_t r : kRadii) {
      for (const RiskFormula f : {RiskFormula::released, RiskFormula::paper}) {
        std::mt19937 rng(++seed);
        const CostParams params =
            params_of(r, f, chance(rng, 0.2) ? 1.0 : (chance(rng, 0.5) ? 10000.0 : 37.5));
        const OccupancyGrid grid = sparse_grid(rng, g);
        SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(g) + " " + describe(params));
        Planner planner;
        ASSERT_EQ(planner.set_map(grid, params), Status::ok);
        expect_costs_are_the_formulas(planner, grid, params);
        if (::testing::Test::HasFailure())
          return;
      }
    }
  }
}

TEST(BlockStorage, SparseMapsCostWhatTheFormulaGives2d) {
  check_sparse_maps({geometry_of(200, 150, 1), geometry_of(17, 33, 1), geometry_of(1, 40, 1),
                     geometry_of(47, 1, 1)},
                    1000);
}

TEST(BlockStorage, SparseMapsCostWhatTheFormulaGives3d) {
  check_sparse_maps({geometry_of(70, 45, 33), geometry_of(9, 2, 17), geometry_of(1, 1, 30),
                     geometry_of(25, 3, 2)},
                    2000);
}

/// An obstacle alone in unknown space, at every offset in a block along each axis: its risk must
/// reach exactly r cells into the blocks around it, which no known cell marks.
TEST(BlockStorage, ALoneObstacleAtEveryOffsetOfABlock) {
  for (const bool three_d : {false, true}) {
    // The obstacle at 10 .. 10 + block along x: the largest radius is clipped by the low faces.
    const GridGeometry g = three_d ? geometry_of(34, 31, 37) : geometry_of(66, 60, 1);
    const std::int32_t block = three_d ? 8 : 16;
    for (const std::int32_t r : kRadii) {
      for (const RiskFormula f : {RiskFormula::released, RiskFormula::paper}) {
        const CostParams params = params_of(r, f, 100.0);
        Planner planner;
        // `block` consecutive positions along the diagonal: every offset in a block of 16 (2D)
        // or 8 (3D) along each axis, whatever the alignment of the blocks with the grid.
        for (std::int32_t k = 10; k < 10 + block && !HasFailure(); ++k) {
          OccupancyGrid grid(g, CellState::unknown);
          const Cell o{k, k + 3, three_d ? k + 5 : 0};
          grid.set(o, CellState::occupied);
          SCOPED_TRACE(describe(g) + " " + describe(params) + " obstacle " + describe(o));
          ASSERT_EQ(planner.set_map(grid, params), Status::ok);
          expect_costs_are_the_formulas(planner, grid, params);
        }
      }
    }
  }
}

// ---- b. update_cells ----------------------------------------------------------------------

/// A cell whose neighbourhood of Chebyshev radius `clear` is all unknown, if one is found.
std::optional<Cell> far_unknown_cell(std::mt19937& rng, const OccupancyGrid& grid,
                                     std::int32_t clear) {
  const GridGeometry& g = grid.geometry();
  for (int attempt = 0; attempt < 200; ++attempt) {
    const Cell c = random_cell(rng, g);
    bool ok = true;
    for (std::int32_t z = std::max(0, c.z - clear); ok && z <= std::min(g.size_z - 1, c.z + clear);
         ++z) {
      for (std::int32_t y = std::max(0, c.y - clear);
           ok && y <= std::min(g.size_y - 1, c.y + clear); ++y) {
        for (std::int32_t x = std::max(0, c.x - clear);
             ok && x <= std::min(g.size_x - 1, c.x + clear); ++x)
          ok = state_at(grid, Cell{x, y, z}) == CellState::unknown;
      }
    }
    if (ok)
      return c;
  }
  return std::nullopt;
}

/// A random cell within Chebyshev distance `reach` of c, clamped to the box [lo, hi].
Cell cell_near(std::mt19937& rng, const Cell& c, std::int32_t reach, const Cell& lo,
               const Cell& hi) {
  return Cell{std::clamp(c.x + uniform_int(rng, -reach, reach), lo.x, hi.x),
              std::clamp(c.y + uniform_int(rng, -reach, reach), lo.y, hi.y),
              std::clamp(c.z + uniform_int(rng, -reach, reach), lo.z, hi.z)};
}

/// Cells of the grid in a state.
std::vector<Cell> cells_in(const OccupancyGrid& grid, CellState s) {
  std::vector<Cell> out;
  for (const Cell& c : all_cells(grid.geometry())) {
    if (state_at(grid, c) == s)
      out.push_back(c);
  }
  return out;
}

/// A random cell on the grid's boundary: on one face, sometimes on an edge or a corner.
Cell boundary_cell(std::mt19937& rng, const GridGeometry& g) {
  Cell c = random_cell(rng, g);
  const int axes = g.is_2d() ? 2 : 3;
  const int face = uniform_int(rng, 0, axes - 1);
  const std::int32_t hi[3] = {g.size_x - 1, g.size_y - 1, g.size_z - 1};
  std::int32_t* v[3] = {&c.x, &c.y, &c.z};
  for (int a = 0; a < axes; ++a) {
    if (a == face || chance(rng, 0.3))
      *v[a] = chance(rng, 0.5) ? 0 : hi[a];
  }
  return c;
}

void check_update_batches(const GridGeometry& g, std::uint32_t seed0, int batches) {
  std::uint32_t seed = seed0;
  for (const std::int32_t r : kRadii) {
    for (const RiskFormula f : {RiskFormula::released, RiskFormula::paper}) {
      std::mt19937 rng(++seed);
      const CostParams params = params_of(r, f, chance(rng, 0.5) ? 10000.0 : 60.0);
      OccupancyGrid model = sparse_grid(rng, g);
      SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(g) + " " + describe(params));
      Planner planner;
      ASSERT_EQ(planner.set_map(model, params), Status::ok);
      // A search kept across the batches, from a cell to another not far from it (the searches
      // stop there: a goal across the whole map would cost the time of a flood).
      const Cell start = random_cell(rng, g);
      const Cell goal =
          cell_near(rng, start, 20, Cell{}, Cell{g.size_x - 1, g.size_y - 1, g.size_z - 1});
      ASSERT_EQ(planner.set_goal(goal), Status::ok);
      ASSERT_EQ(planner.set_start(start), Status::ok);
      {
        Reference ref(model, params);
        expect_plan_is_a_fresh_planners(planner, ref);
      }
      std::string history;
      for (int batch = 0; batch < batches && !::testing::Test::HasFailure(); ++batch) {
        std::vector<CellUpdate> updates;
        const auto add_update = [&](Cell c, CellState s) {
          updates.push_back(CellUpdate{c, s});
          model.set(c, s);
        };
        switch (batch % 4) {
          case 0: {  // every occupied cell of a random part of the map freed (or made unknown)
            const std::vector<Cell> occupied = cells_in(model, CellState::occupied);
            const Cell centre = occupied.empty()
                                    ? random_cell(rng, g)
                                    : occupied[static_cast<std::size_t>(uniform_int(
                                          rng, 0, static_cast<std::int32_t>(occupied.size()) - 1))];
            const std::int32_t reach = uniform_int(rng, 0, 12);
            for (const Cell& c : occupied) {
              if (chebyshev(c, centre) <= reach)
                add_update(c, chance(rng, 0.7) ? CellState::free : CellState::unknown);
            }
            history += " freed around " + describe(centre);
            break;
          }
          case 1: {  // an obstacle (with a free cell or two) far from every known cell
            std::optional<Cell> c = far_unknown_cell(rng, model, r + 8);
            if (!c)
              c = far_unknown_cell(rng, model, r + 1);
            if (c) {
              add_update(*c, CellState::occupied);
              for (int k = uniform_int(rng, 0, 2); k > 0; --k) {
                const Cell n{c->x + uniform_int(rng, -1, 1), c->y + uniform_int(rng, -1, 1),
                             g.is_2d() ? 0 : c->z + uniform_int(rng, -1, 1)};
                if (inside(g, n) && !(n == *c))
                  add_update(n, CellState::free);
              }
              history += " new obstacle at " + describe(*c);
            }
            break;
          }
          case 2: {  // cells on the faces, edges and corners
            for (int k = uniform_int(rng, 1, 8); k > 0; --k)
              add_update(boundary_cell(rng, g), random_state(rng, 0.5, 0.25));
            history += " boundary cells";
            break;
          }
          default: {  // random cells anywhere, a cell sometimes changed twice (the last wins)
            for (int k = uniform_int(rng, 1, 20); k > 0; --k)
              add_update(random_cell(rng, g), random_state(rng, 0.4, 0.3));
            if (!updates.empty() && chance(rng, 0.5))
              add_update(updates.front().cell, random_state(rng, 0.4, 0.3));
            history += " random cells";
            break;
          }
        }
        SCOPED_TRACE("batch " + std::to_string(batch) + ":" + history);
        ASSERT_EQ(planner.update_cells(updates), Status::ok);
        ASSERT_TRUE(planner.grid() == model) << "the planner's grid is not the test's";
        Reference ref(model, params);
        expect_costs(planner, ref.costs, "dsp::cell_costs");
        expect_plan_is_a_fresh_planners(planner, ref);
      }
      if (::testing::Test::HasFailure())
        return;
    }
  }
}

TEST(BlockStorage, UpdateCellsKeepEveryCostExact2d) {
  check_update_batches(geometry_of(200, 150, 1), 3000, 8);
}

TEST(BlockStorage, UpdateCellsKeepEveryCostExact3d) {
  check_update_batches(geometry_of(45, 35, 29), 4000, 4);
}

// ---- c. update_map ------------------------------------------------------------------------

/// Inclusive bounds of the robot's map, in world cells.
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

std::string describe_window(const Window& w) {
  return describe(w.lo) + ".." + describe(w.hi);
}

/// The part of `world` inside `w`, as a grid whose origin is the window's corner (a whole
/// number of cells from the world's).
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
  for (const Cell& c : all_cells(g))
    out.set(c, state_at(world, add(c, w.lo)));
  return out;
}

/// A world truth: free space with sparse obstacle clusters and lone obstacles.
OccupancyGrid truth_world(std::mt19937& rng, const GridGeometry& g) {
  OccupancyGrid t(g, CellState::free);
  const std::size_t clusters = g.cell_count() / (g.is_2d() ? 300 : 1500) + 2;
  for (std::size_t k = 0; k < clusters; ++k)
    put_cluster(rng, t, random_cell(rng, g), 5, 0.8);
  return t;
}

/// The robot's knowledge: the truth where it has looked, unknown elsewhere.
struct Knowledge {
  OccupancyGrid truth;
  OccupancyGrid map;  // world-sized

  /// The cells within Chebyshev distance `reach` of `at` become known.
  void look(const Cell& at, std::int32_t reach) {
    const GridGeometry& g = truth.geometry();
    for (std::int32_t z = at.z - reach; z <= at.z + reach; ++z) {
      for (std::int32_t y = at.y - reach; y <= at.y + reach; ++y) {
        for (std::int32_t x = at.x - reach; x <= at.x + reach; ++x) {
          const Cell c{x, y, z};
          if (inside(g, c))
            map.set(c, truth.at(c));
        }
      }
    }
  }
  /// The world changes a little anywhere (inside the map or not): obstacles appear and vanish,
  /// known cells are forgotten. What the robot knows follows the truth where it is known.
  void change(std::mt19937& rng) {
    const GridGeometry& g = truth.geometry();
    for (int k = uniform_int(rng, 0, 10); k > 0; --k) {
      const Cell c = random_cell(rng, g);
      const CellState s = chance(rng, 0.5) ? CellState::occupied : CellState::free;
      truth.set(c, s);
      const int what = uniform_int(rng, 0, 2);
      if (what == 0)
        map.set(c, s);  // seen
      else if (what == 1)
        map.set(c, CellState::unknown);  // forgotten
    }
  }
};

Window clip(Window w, const GridGeometry& g) {
  const std::int32_t hi[3] = {g.size_x - 1, g.size_y - 1, g.size_z - 1};
  std::int32_t* lo_v[3] = {&w.lo.x, &w.lo.y, &w.lo.z};
  std::int32_t* hi_v[3] = {&w.hi.x, &w.hi.y, &w.hi.z};
  for (int a = 0; a < 3; ++a) {
    *lo_v[a] = std::clamp(*lo_v[a], 0, hi[a]);
    *hi_v[a] = std::clamp(*hi_v[a], *lo_v[a], hi[a]);
  }
  return w;
}

/// The bounding box of the known cells of `map`, grown by `margin` and clipped.
Window known_bounds(const OccupancyGrid& map, std::int32_t margin) {
  const GridGeometry& g = map.geometry();
  Window w{Cell{g.size_x, g.size_y, g.size_z}, Cell{-1, -1, -1}};
  for (const Cell& c : all_cells(g)) {
    if (state_at(map, c) != CellState::unknown) {
      w.lo = Cell{std::min(w.lo.x, c.x), std::min(w.lo.y, c.y), std::min(w.lo.z, c.z)};
      w.hi = Cell{std::max(w.hi.x, c.x), std::max(w.hi.y, c.y), std::max(w.hi.z, c.z)};
    }
  }
  const std::int32_t mz = g.is_2d() ? 0 : margin;
  w.lo = Cell{w.lo.x - margin, w.lo.y - margin, w.lo.z - mz};
  w.hi = Cell{w.hi.x + margin, w.hi.y + margin, w.hi.z + mz};
  return clip(w, g);
}

enum class Motion {
  explore,  ///< the map is the growing explored region (plus a margin of unknown)
  roam,     ///< the map is a box around the robot, which goes back and forth
};

/// A robot walks through a world, looking around; after every step its map arrives through
/// update_map, and the costs and a plan are compared with a fresh planner's.
void run_update_map_case(const GridGeometry& wg, Motion motion, const CostParams& params,
                         std::uint32_t seed, int steps) {
  std::mt19937 rng(seed);
  const bool three_d = !wg.is_2d();
  const std::int32_t sight = three_d ? 3 : 5;
  Knowledge k{truth_world(rng, wg), OccupancyGrid(wg, CellState::unknown)};
  Cell robot{wg.size_x / 2, wg.size_y / 2, wg.size_z / 2};
  k.truth.set(robot, CellState::free);
  k.look(robot, sight);
  // roam: the box's half sizes, and the direction of travel along x.
  Cell half{three_d ? 9 : 20, three_d ? 7 : 14, three_d ? 5 : 0};
  std::int32_t direction = 1;
  const auto window = [&] {
    if (motion == Motion::explore)
      return known_bounds(k.map, uniform_int(rng, 0, 4));
    return clip(Window{Cell{robot.x - half.x, robot.y - half.y, robot.z - half.z},
                       Cell{robot.x + half.x, robot.y + half.y, robot.z + half.z}},
                wg);
  };
  Window w = window();
  SCOPED_TRACE("seed " + std::to_string(seed) + " world " + describe(wg) + " " + describe(params) +
               (motion == Motion::explore ? " explore" : " roam"));
  Planner planner;
  ASSERT_EQ(planner.set_map(crop(k.map, w), params), Status::ok);
  // The goal in world cells: somewhere in the map; replaced when it leaves it.
  const auto random_in = [&](const Window& b) {
    return Cell{uniform_int(rng, b.lo.x, b.hi.x), uniform_int(rng, b.lo.y, b.hi.y),
                uniform_int(rng, b.lo.z, b.hi.z)};
  };
  Cell goal = random_in(w);
  ASSERT_EQ(planner.set_goal(to_map(w, goal)), Status::ok);
  ASSERT_EQ(planner.set_start(to_map(w, robot)), Status::ok);
  {
    Reference ref(planner.grid(), params);
    expect_plan_is_a_fresh_planners(planner, ref);
  }
  std::string history;
  for (int step = 0; step < steps && !::testing::Test::HasFailure(); ++step) {
    // The robot moves: a walk along x (back and forth when roaming) with some drift.
    std::int32_t jump = uniform_int(rng, 1, three_d ? 4 : 7);
    if (motion == Motion::roam) {
      if (chance(rng, 0.15))
        jump = uniform_int(rng, 10, 3 * half.x);  // far: much of the map is new (or all of it)
      if (chance(rng, 0.2))
        direction = -direction;
      if (chance(rng, 0.3)) {  // the box's size changes
        half.x = std::clamp(half.x + uniform_int(rng, -3, 3), 2, three_d ? 14 : 30);
        half.y = std::clamp(half.y + uniform_int(rng, -3, 3), 2, three_d ? 10 : 22);
        if (three_d)
          half.z = std::clamp(half.z + uniform_int(rng, -2, 2), 1, 8);
      }
    } else if (chance(rng, 0.3)) {
      direction = -direction;
    }
    robot.x = std::clamp(robot.x + direction * jump, 0, wg.size_x - 1);
    robot.y = std::clamp(robot.y + uniform_int(rng, -2, 2), 0, wg.size_y - 1);
    if (three_d)
      robot.z = std::clamp(robot.z + uniform_int(rng, -1, 1), 0, wg.size_z - 1);
    k.change(rng);
    k.truth.set(robot, CellState::free);
    k.look(robot, sight);
    const Window old = w;
    w = window();
    history.append(" ").append(describe_window(w));
    SCOPED_TRACE("step " + std::to_string(step) + ", maps:" + history);
    const OccupancyGrid map = crop(k.map, w);
    ASSERT_EQ(planner.update_map(map), Status::ok);
    ASSERT_TRUE(planner.grid() == map);
    Reference ref(map, params);
    expect_costs_are_a_fresh_planners(planner, ref);
    if (!in_window(w, goal)) {
      ASSERT_FALSE(planner.goal().has_value());
      goal = random_in(w);
      ASSERT_EQ(planner.set_goal(to_map(w, goal)), Status::ok);
    } else {
      ASSERT_EQ(planner.goal(), std::optional<Cell>(to_map(w, goal)));
    }
    // The kept search's start: the robot, or half the time a cell that the map just gained (its
    // path to the goal, in the kept cells, crosses the seam between old and new cells).
    Cell start = robot;
    for (int attempt = 0; attempt < 50 && chance(rng, attempt == 0 ? 0.5 : 1.0); ++attempt) {
      const Cell c = random_in(w);
      if (!in_window(old, c)) {
        start = c;
        break;
      }
    }
    ASSERT_EQ(planner.set_start(to_map(w, start)), Status::ok);
    expect_plan_is_a_fresh_planners(planner, ref);
    // Another pair, on a copy (whose search is reset by the new goal), the goal near the start.
    Planner copy = planner;
    const Cell s2 = random_in(w), g2 = cell_near(rng, s2, 12, w.lo, w.hi);
    ASSERT_EQ(copy.set_goal(to_map(w, g2)), Status::ok);
    ASSERT_EQ(copy.set_start(to_map(w, s2)), Status::ok);
    expect_plan_is_a_fresh_planners(copy, ref);
  }
}

void check_update_maps(const GridGeometry& wg, Motion motion, std::uint32_t seed0, int steps) {
  std::uint32_t seed = seed0;
  for (const std::int32_t r : kRadii) {
    const RiskFormula f = (seed % 2 == 0) ? RiskFormula::released : RiskFormula::paper;
    const CostParams params = params_of(r, f, (seed % 3 == 0) ? 10000.0 : 25.0);
    run_update_map_case(wg, motion, params, ++seed, steps);
    if (::testing::Test::HasFailure())
      return;
  }
}

TEST(BlockStorage, AGrowingExploredRegion2d) {
  check_update_maps(geometry_of(150, 110, 1), Motion::explore, 5000, 14);
}

TEST(BlockStorage, AGrowingExploredRegion3d) {
  check_update_maps(geometry_of(46, 36, 27), Motion::explore, 6000, 8);
}

TEST(BlockStorage, AMapThatMovesBackAndForth2d) {
  check_update_maps(geometry_of(150, 110, 1), Motion::roam, 7001, 16);
}

TEST(BlockStorage, AMapThatMovesBackAndForth3d) {
  check_update_maps(geometry_of(56, 40, 30), Motion::roam, 8001, 12);
}

/// After a search that ended by exhausting its queue (no path: the start walled in), every
/// cell it reached is consistent and nothing is queued: the map then grows or moves, and a
/// start in the new cells is reached only if the cells next to the old map (the seam) are
/// repaired, even when their costs did not change (unknown space out of every risk radius,
/// which the layer held before as well). The kept planner races no forward search, which would
/// prove the missing path alone and make the next plan start afresh.
void run_flood_then_grow_case(const GridGeometry& wg, const CostParams& params, std::uint32_t seed,
                              int steps) {
  std::mt19937 rng(seed);
  const bool three_d = !wg.is_2d();
  OccupancyGrid world = sparse_grid(rng, wg);
  const Cell size{three_d ? 10 : 20, three_d ? 9 : 16, three_d ? 8 : 1};
  Window w{Cell{wg.size_x / 3, wg.size_y / 3, three_d ? wg.size_z / 3 : 0}, Cell{}};
  w.hi = Cell{w.lo.x + size.x - 1, w.lo.y + size.y - 1, w.lo.z + size.z - 1};
  SCOPED_TRACE("seed " + std::to_string(seed) + " world " + describe(wg) + " " + describe(params));
  Planner planner;
  planner.set_region_bound(seed % 2 == 0);  // the region bound in half of the cases
  RaceOptions backward_only;
  backward_only.forward_search = false;
  ASSERT_EQ(planner.set_race_options(backward_only), Status::ok);
  ASSERT_EQ(planner.set_map(crop(world, w), params), Status::ok);
  const auto random_in = [&](const Window& b) {
    return Cell{uniform_int(rng, b.lo.x, b.hi.x), uniform_int(rng, b.lo.y, b.hi.y),
                uniform_int(rng, b.lo.z, b.hi.z)};
  };
  std::optional<Cell> goal;
  std::string history;
  for (int step = 0; step < steps && !::testing::Test::HasFailure(); ++step) {
    // 1. A start walled in by occupied cells, a goal elsewhere: the search floods what the goal
    //    reaches.
    if (!goal || !in_window(w, *goal)) {
      goal = random_in(w);
      world.set(*goal, CellState::free);
    }
    Cell start = random_in(w);
    for (int attempt = 0; attempt < 20 && chebyshev(start, *goal) < 2; ++attempt)
      start = random_in(w);
    if (chebyshev(start, *goal) < 2)
      continue;
    for (const Cell& d : neighbour_offsets(wg)) {
      if (in_window(w, add(start, d)))
        world.set(add(start, d), CellState::occupied);
    }
    world.set(start, CellState::free);
    {
      SCOPED_TRACE("step " + std::to_string(step) + ", flood from " + describe(*goal) +
                   ", maps:" + history);
      const OccupancyGrid map = crop(world, w);
      ASSERT_EQ(planner.update_map(map), Status::ok);
      ASSERT_EQ(planner.set_goal(to_map(w, *goal)), Status::ok);
      ASSERT_EQ(planner.set_start(to_map(w, start)), Status::ok);
      Reference ref(map, params);
      expect_plan_is_a_fresh_planners(planner, ref);
      ASSERT_EQ(planner.plan().status, Status::no_path) << "the walled-in start has a path";
    }
    // 2. The map grows (or moves), keeping the goal; the start goes to a new cell.
    const Window old = w;
    do {
      w = old;
      std::int32_t* lo[3] = {&w.lo.x, &w.lo.y, &w.lo.z};
      std::int32_t* hi[3] = {&w.hi.x, &w.hi.y, &w.hi.z};
      const bool shift = chance(rng, 0.4);
      for (int a = 0; a < (three_d ? 3 : 2); ++a) {
        if (shift) {
          const std::int32_t d = uniform_int(rng, -6, 6);
          *lo[a] += d;
          *hi[a] += d;
        } else {
          *lo[a] -= chance(rng, 0.5) ? uniform_int(rng, 1, 12) : 0;
          *hi[a] += chance(rng, 0.5) ? uniform_int(rng, 1, 12) : 0;
        }
      }
      w = clip(w, wg);
    } while (!in_window(w, *goal));
    history.append(" ").append(describe_window(w));
    SCOPED_TRACE("step " + std::to_string(step) + ", maps:" + history);
    const OccupancyGrid map = crop(world, w);
    ASSERT_EQ(planner.update_map(map), Status::ok);
    ASSERT_EQ(planner.goal(), std::optional<Cell>(to_map(w, *goal)));
    Reference ref(map, params);
    expect_costs_are_a_fresh_planners(planner, ref);
    for (int attempt = 0; attempt < 100; ++attempt) {
      const Cell c = random_in(w);
      if (!in_window(old, c) && world.at(c) != CellState::occupied) {
        ASSERT_EQ(planner.set_start(to_map(w, c)), Status::ok);
        expect_plan_is_a_fresh_planners(planner, ref);
        break;
      }
    }
  }
}

void check_flood_then_grow(const GridGeometry& wg, std::uint32_t seed0, int steps) {
  std::uint32_t seed = seed0;
  for (const std::int32_t r : kRadii) {
    const RiskFormula f = (seed % 2 == 0) ? RiskFormula::released : RiskFormula::paper;
    const CostParams params = params_of(r, f, (seed % 3 == 0) ? 10000.0 : 25.0);
    run_flood_then_grow_case(wg, params, ++seed, steps);
    if (::testing::Test::HasFailure())
      return;
  }
}

TEST(BlockStorage, AMapThatGrowsAfterAFlood2d) {
  check_flood_then_grow(geometry_of(120, 90, 1), 10000, 8);
}

TEST(BlockStorage, AMapThatGrowsAfterAFlood3d) {
  check_flood_then_grow(geometry_of(34, 29, 25), 11000, 6);
}

// ---- regions of more than 2^20 cells ------------------------------------------------------

/// Regions of more than 2^20 cells, which the layer recomputes in pieces: a map that grows from
/// a corner to over a million cells in one update_map, then cell updates spread over all of it
/// (dense enough to be recomputed as one bounding box).
void check_large_regions(const GridGeometry& big, const Cell& small, int updates,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  const CostParams params =
      params_of(9, seed % 2 == 0 ? RiskFormula::released : RiskFormula::paper, 10000.0);
  OccupancyGrid world = sparse_grid(rng, big);
  for (int k = 0; k < 150; ++k)
    put_cluster(rng, world, random_cell(rng, big), 6, 0.4);
  SCOPED_TRACE("seed " + std::to_string(seed) + " " + describe(big) + " " + describe(params));
  Planner planner;
  const Window corner{Cell{}, Cell{small.x - 1, small.y - 1, small.z - 1}};
  ASSERT_EQ(planner.set_map(crop(world, corner), params), Status::ok);
  const Cell start{small.x / 2, small.y / 2, small.z / 2};
  ASSERT_EQ(planner.set_goal(Cell{small.x - 1, small.y - 1, small.z - 1}), Status::ok);
  ASSERT_EQ(planner.set_start(start), Status::ok);
  ASSERT_EQ(planner.update_map(world), Status::ok);
  {
    SCOPED_TRACE("grown to the whole map");
    Reference ref(world, params);
    expect_costs_are_a_fresh_planners(planner, ref);
    expect_plan_is_a_fresh_planners(planner, ref);
  }
  // Occupancy changes all over the map: each moves the risk within r around it.
  std::vector<CellUpdate> batch;
  for (int k = 0; k < updates; ++k) {
    const Cell c = random_cell(rng, big);
    const CellState s = world.at(c) == CellState::occupied ? CellState::free : CellState::occupied;
    world.set(c, s);
    batch.push_back(CellUpdate{c, s});
  }
  ASSERT_EQ(planner.update_cells(batch), Status::ok);
  SCOPED_TRACE("after " + std::to_string(updates) + " cell updates");
  expect_costs_are_the_formulas(planner, world, params);
}

TEST(BlockStorage, RegionsOfOverAMillionCells2d) {
  check_large_regions(geometry_of(1200, 1000, 1), Cell{40, 30, 1}, 1000, 9000);
}

TEST(BlockStorage, RegionsOfOverAMillionCells3d) {
  check_large_regions(geometry_of(120, 100, 100), Cell{20, 20, 20}, 100, 9001);
}

}  // namespace
}  // namespace dsp::test
