// The D*+ planner: D* Lite (Koenig & Likhachev, optimized version) over the D*+ cost model.
//
// Incremental contract:
//  - set_map() installs a grid and cost parameters: it builds the cost layer and resets the search.
//  - set_goal() starts a fresh search (all g/rhs values are forgotten).
//  - set_start() moves the robot; the search tree is kept (the key modifier k_m absorbs the move).
//  - update_cells() changes cell states; costs and the risk layer are updated around the changed
//    cells only, and the affected vertices are repaired, keeping the rest of the search.
//  - update_map() installs a whole new map of the same resolution: the planner finds the changed
//    cells itself, and when the bounds grew or moved, the grid grows (or shrinks) in place,
//    keeping the search wherever it is still valid. Start and goal keep their world positions.
//  - plan() (re)computes the shortest path from the current start and returns it as a value.
// The planner owns no global state, prints nothing and reads the clock only to report the time a
// plan took. Stopping early is the caller's decision, through StopCondition.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/status.hpp"

namespace dsp {

/// A change of one cell's state.
struct CellUpdate {
  Cell cell;
  CellState state = CellState::free;
};

struct SearchStats {
  std::uint64_t expansions = 0;     ///< vertices expanded by this plan() call
  std::uint64_t queue_updates = 0;  ///< insertions, key updates and removals of the queue
  std::uint32_t repairs = 0;        ///< extra passes after a failed path check (normally 0)
  /// Safety net: repairs abandoned for a fresh search because they expanded more than twice
  /// the vertices the search holds, which D* Lite (each vertex at most twice per call) never
  /// does in exact arithmetic. 0 unless something is wrong; the stress tests assert it.
  std::uint32_t safety_restarts = 0;
  /// Replans in which a fresh search, raced against the repair (after the repair's first 256
  /// expansions, turn about), finished first and replaced it. `expansions` counts both.
  std::uint32_t fresh_wins = 0;
  /// 1 when the forward search from the start (RaceOptions) finished first: its exact costs then
  /// guided the backward search (or proved that there is no path). `expansions` counts both.
  std::uint32_t forward_wins = 0;
  /// Cells visited by the search of the heuristic's crossing bound (a breadth-first search from
  /// the goal, built once a search has expanded 4096 vertices; 0 when not built by this call).
  std::uint64_t crossing_visits = 0;
  /// The heuristic's region bound (a lower bound from the map's regions and the doors between
  /// them): seconds this call spent making its graph (0 when the graph was current: it is made
  /// again after the costs change, when a search first wants it), door-graph nodes its
  /// Dijkstras settled, and the graph's bytes after the call.
  double bound_build_s = 0.0;
  std::uint64_t bound_settled = 0;
  std::size_t bound_bytes = 0;
  double elapsed_s = 0.0;  ///< wall time of this plan() call, seconds
};

struct PlanResult {
  Status status = Status::no_map;
  std::vector<Cell> cells;    ///< start first, goal last; empty unless status == ok
  std::vector<Point> points;  ///< world centres of `cells`, metres
  double cost = 0.0;          ///< sum of the move costs along `cells`
  double length_cells = 0.0;  ///< sum of |step| along `cells`, in cell units
  double length_m = 0.0;      ///< length_cells * resolution
  SearchStats stats;

  [[nodiscard]] bool ok() const { return status == Status::ok; }
};

/// How plan() shares its work between its searches (src/detail/race.hpp says why): D* Lite's
/// backward search from the goal, a forward search from the start whose exact costs, when it
/// finishes first, become the backward search's heuristic, and for a replan the repair of the
/// kept search against a fresh one. The defaults were measured (BENCHMARKS.md, "Latency against a
/// textbook A*"); any setting gives the same costs, only the time to find them changes.
struct RaceOptions {
  /// Race a forward search from the start (off: the backward search alone, and a replan's repair
  /// raced by a fresh backward search only).
  bool forward_search = true;
  /// Expansions a first plan's backward search makes alone before the forward search joins.
  /// A replan after a cost dropped (the forward bound lost) runs its repair alone for the
  /// larger of 32 times this and a quarter of the last fresh search's work, then races it
  /// against the forward search only, whose bound, when it finishes first, the repair takes.
  std::uint64_t first_alone_expansions = 2048;
  /// A replan's repair (after changes that dropped no cost) runs alone until it has done this
  /// many times the work of the last fresh search (at least one turn), then the fresh searches
  /// join; after the map's box grew they join at once.
  std::uint64_t repair_alone_factor = 4;
  /// Expansions per turn; the search that has done the least work so far goes next, the forward
  /// search's work counted divided by forward_weight.
  std::uint64_t turn_expansions = 256;
  /// How many times the work of a backward search the forward search may do before the backward
  /// search's next turn. The forward search is the one a textbook A* runs, so a plan that the
  /// forward search wins then costs (1 + 1 / weight) times it (plus the alone part); one that a
  /// backward search wins costs up to (1 + weight) times that search. When the goal is behind
  /// unknown space (its cell, or every way out of its neighbourhood, costs at least C_u) and the
  /// start is not, the shares are the other way round: the backward searches may do `weight`
  /// times the forward search's work, since there the forward search would expand every known
  /// cell cheaper than the crossing first.
  std::uint64_t forward_weight = 3;
  /// Run the racers of a plan at the same time, each on a thread of its own (the caller's and one
  /// or two more), instead of taking turns on the caller's: a raced plan then takes about the
  /// time of the racer that finishes first, for up to three times its CPU time. Off by default:
  /// a plan then uses the caller's thread only, and its counts are repeatable. The stop
  /// condition is called from the caller's thread only. Not with the region bound (its graph is
  /// made by whichever backward search first wants it): the racers then take turns.
  bool parallel = false;

  /// Status::ok, or Status::invalid_parameters when turn_expansions or forward_weight is 0.
  [[nodiscard]] Status validate() const {
    return turn_expansions > 0 && forward_weight > 0 ? Status::ok : Status::invalid_parameters;
  }
};

/// Called every few hundred expansions; returning true stops the search with
/// Status::interrupted. The search state stays consistent: a later plan() resumes it.
using StopCondition = std::function<bool()>;

class Planner {
 public:
  Planner();
  ~Planner();
  Planner(Planner&&) noexcept;
  Planner& operator=(Planner&&) noexcept;
  Planner(const Planner&);
  Planner& operator=(const Planner&);

  /// Installs a map. Returns invalid_parameters (and keeps the previous map) when
  /// params.validate(grid.geometry()) fails (the robot radius is checked in cells of the grid),
  /// the grid geometry is invalid or a cell holds a value that is not a CellState. Clears start
  /// and goal. Returns out_of_memory when the planner's arrays cannot be allocated (about
  /// memory_estimate() bytes); the planner then holds no map.
  Status set_map(OccupancyGrid grid, const CostParams& params = {});

  /// The part of set_map()'s memory that a grid's geometry alone decides: the tables of the
  /// grid's and the cost layer's blocks (4 bytes per block of 512 cells in 3D, 256 in 2D) and the
  /// search state's page table (8 bytes per 64 cells of the box). The blocks themselves follow
  /// the mapped volume (see the overload). 0 when the geometry is invalid. Lets a caller refuse a
  /// box that could not fit before reading the map.
  [[nodiscard]] static std::uint64_t memory_estimate(const GridGeometry& geometry);
  /// Bytes set_map() holds for this grid: the geometry's part, the grid's blocks, and the cost
  /// layer's blocks for the cells within the risk radius (in whole blocks) of a known cell, an
  /// upper bound; a map of known space everywhere (a Moving AI map) is a map whose blocks are
  /// all allocated. The search state grows with the cells a search touches, on top of this.
  /// 0 when the geometry is invalid.
  [[nodiscard]] static std::uint64_t memory_estimate(const OccupancyGrid& grid,
                                                     const CostParams& params = {});

  /// Sets the goal and resets the search. Fails with no_map or goal_out_of_map; an occupied goal
  /// is accepted here (a later update may free it) and reported by plan().
  Status set_goal(const Cell& goal);
  /// Moves the start, keeping the search. Fails with no_map or start_out_of_map.
  Status set_start(const Cell& start);

  /// Applies state changes, in order (a later update of the same cell wins). All updates are
  /// checked first: if any cell is outside the grid, nothing is applied and cell_out_of_map is
  /// returned; a state that is not a CellState value gives invalid_parameters, likewise with
  /// nothing applied. Costs and risk are recomputed around the changed cells only, and every vertex
  /// with a changed move (within one cell of a changed cost) is repaired, so shortcuts through
  /// freed cells are found as well as detours around new obstacles. out_of_memory when an
  /// allocation fails (the planner then holds no map).
  Status update_cells(std::span<const CellUpdate> updates);

  /// Installs a new version of the map (a newer OctoMap, a grown occupancy grid), keeping the
  /// cost parameters and the search. The planner compares it with the current map and updates
  /// costs, risk and search state where cells changed, as update_cells() does.
  /// The bounds may differ: the new grid must have the same resolution and dimensionality and
  /// an origin a whole number of cells away from the current one (else map_mismatch, and
  /// nothing changes). Cells of the new bounds that the old map did not cover are added
  /// (work in proportion to their number, plus the risk radius around them); cells outside the
  /// new bounds are dropped. Start and goal keep their world positions, so their cell indices
  /// change when the origin moves (read start() and goal()); one that falls outside the new
  /// bounds is cleared (plan() then reports no_start or no_goal), and a cleared goal resets the
  /// search. Fails with no_map before set_map(), invalid_parameters for an invalid grid, and
  /// out_of_memory when growing fails (the planner then holds no map).
  Status update_map(OccupancyGrid grid);

  /// Unbounded maps: grows the grid with unknown cells so that it holds the world points (a goal
  /// past the mapped area, a robot that left it; 2D maps ignore z), as update_map() would with
  /// grown_geometry() and OccupancyGrid::grown(): start, goal and the search are kept, and the
  /// work follows the grid's blocks. Nothing changes when every point is inside. Then
  /// grid().geometry().to_cell(p) is p's cell (cell indices shift when the origin moves: read
  /// start() and goal()). Fails with no_map, invalid_parameters when a point is not finite or
  /// the grown box would be more than a grid can index (GridGeometry::kMaxPaddedCells), and
  /// out_of_memory (the planner then holds no map).
  Status grow_to_include(std::span<const Point> points);

  /// Computes (or repairs) the shortest path from the start to the goal. Status out_of_memory
  /// when the queue cannot grow; the map is kept and the next plan() searches afresh. An end
  /// that is not occupied but lies within the robot's radius of an occupied cell gives
  /// start_in_clearance or goal_in_clearance (obstacle_distance_m says how far the obstacle is).
  [[nodiscard]] PlanResult plan(const StopCondition& stop = {});

  /// One-shot convenience: set_start + set_goal (a fresh search when the goal changed) + plan.
  [[nodiscard]] PlanResult plan(const Cell& start, const Cell& goal,
                                const StopCondition& stop = {});

  [[nodiscard]] bool has_map() const;
  /// The current grid, including every applied update. Precondition: has_map().
  [[nodiscard]] const OccupancyGrid& grid() const;
  [[nodiscard]] const CostParams& params() const;
  [[nodiscard]] std::optional<Cell> start() const;
  [[nodiscard]] std::optional<Cell> goal() const;

  /// C(v) of a cell under the current map (+infinity when occupied or blocked by the robot's
  /// radius). Precondition: has_map()
  /// and grid().geometry().contains(c).
  [[nodiscard]] double cell_cost(const Cell& c) const;
  /// Bytes held by the planner's per-cell arrays and queue (not counting the grid copy).
  [[nodiscard]] std::size_t memory_bytes() const;

  /// Switches the heuristic's crossing bound on or off (default off; kept by set_map). When on,
  /// a search that has expanded `after_expansions` vertices in one plan() runs a breadth-first
  /// search from the goal that
  /// finds how many cells costing at least C_u (unknown space) any path to each cell must cross,
  /// and the heuristic counts them (C_u - C_f per cell): a goal behind unknown space is then
  /// found without expanding every free cell on the goal's side. Costs stay optimal. Its price:
  /// a byte per cell and a visit of every cell that is fewer unknown cells from the goal than
  /// the start is, which is wasted when the path needs to cross none (BENCHMARKS.md measures
  /// both). Takes effect at the next search from scratch (a new goal).
  void set_crossing_bound(bool on, std::uint64_t after_expansions = 4096);
  [[nodiscard]] bool crossing_bound() const;

  /// Switches the heuristic's region bound on or off (default off; kept by set_map): a lower bound
  /// from the map's regions (lengths of tunnel, rooms, patches of unknown space) and the doors
  /// between them, which sees walls, detours and the unknown cells a path must cross, solved from
  /// the start by a Dijkstra over the doors. Its graph is made after the map changed by the
  /// first search from scratch that has done about as much work as the graph is estimated to
  /// cost (0.5-0.7 s on the 0.2 m mines; SearchStats says how long it took), and the Dijkstra
  /// likewise in proportion to its cost. Costs stay optimal either way. Off by default: on the
  /// 0.2 m mines it cuts plans' expansions up to 5x, but on the shipped maps it made 24 of 180
  /// first plans slower than a textbook A* + 1 ms, most on 2D maps where the bound itself costs
  /// more than it saves (BENCHMARKS.md, docs/design/search.md). Takes effect at the next search
  /// from scratch.
  void set_region_bound(bool on);
  [[nodiscard]] bool region_bound() const;

  /// Bounds the memory of the search state (g, rhs and the queue, which grow with the cells a
  /// search touches) to about `bytes`; 0 (the default) means no bound. A plan() that would need
  /// more stops with Status::out_of_memory, keeping the map (the next plan() searches afresh).
  /// Map changes are not bounded by it: their repairs touch a few cells around each change.
  void set_search_memory_limit(std::size_t bytes);
  /// How plan() races its searches (RaceOptions); kept by set_map(). invalid_parameters (and
  /// nothing changes) when options.validate() fails.
  Status set_race_options(const RaceOptions& options);
  [[nodiscard]] const RaceOptions& race_options() const;
  [[nodiscard]] std::size_t search_memory_limit() const;

 private:
  struct Impl;
  /// Runs a change of the map; on std::bad_alloc the planner is emptied and out_of_memory
  /// returned.
  Status guarded(const std::function<void()>& change);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsp
