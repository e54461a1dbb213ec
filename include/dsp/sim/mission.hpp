// A simulated mission: a robot with the range sensor of sensor.hpp explores a ground-truth grid,
// replanning incrementally with dsp::Planner after every observation, until it reaches its goal,
// finds no path, or runs out of steps.
//
// Frame and units: cells of the truth's geometry; lengths and clearances in cells (multiply by
// GridGeometry::resolution_m for metres); times in seconds of wall clock.
//
// The loop, from the start cell (set_map with the prior and set_goal once, then incremental):
//   1. if the robot is at the goal: status reached; if max_steps move attempts were made:
//      status step_limit;
//   2. sense at the robot's cell (sensor.hpp), Planner::update_cells(changes),
//      Planner::set_start(robot), Planner::plan();
//   3. no path (including a goal found occupied): status no_path;
//   4. the planned path is checked against the truth (plans_through_obstacles);
//   5. the robot attempts to move to path cell [1]. The move fails -- a collision -- when a cell
//      of the move's box (the cells the planner's box rule checks) is not free in the truth
//      (occupied, or truth-unknown: there is no ground truth there, so the robot may not go):
//      those cells are marked occupied in the robot's map (a bumper), the planner is updated and
//      the robot stays. With a robot radius (cost.robot_radius_m), a move also fails when the truth
//      has an occupied cell within the radius of the cell moved to (the robot's body touches
//      it); those cells are marked likewise. Otherwise the robot moves.
// The library prints nothing; a per-step callback reports progress.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/cost_model.hpp"
#include "dsp/geometry.hpp"
#include "dsp/grid.hpp"
#include "dsp/planner.hpp"
#include "dsp/status.hpp"

namespace dsp::sim {

/// The planner configuration a mission runs with. All but `dsp` override CostParams fields.
enum class Baseline {
  dsp,         ///< D*+ as given by the CostParams
  dstar_lite,  ///< unknown as free (C_u = C_f) and no risk (r = 0): D* Lite as used on an OctoMap
  no_risk,     ///< r = 0
  no_unknown,  ///< C_u = C_f
};

/// "dsp", "dstar-lite", "no-risk", "no-unknown" (the CLI's spelling).
[[nodiscard]] std::string_view to_string(Baseline b);
/// The inverse of to_string(); also accepts '_' for '-'. nullopt for any other text.
[[nodiscard]] std::optional<Baseline> parse_baseline(std::string_view text);
/// `params` with the baseline's overrides applied.
[[nodiscard]] CostParams apply_baseline(CostParams params, Baseline b);

struct MissionOptions {
  Cell start;
  Cell goal;
  double sensor_range_cells = 8.0;  ///< R, cells, > 0 and finite
  /// Bound on move attempts (moves plus collisions); 0 means 20 * (size_x + size_y + size_z).
  std::int64_t max_steps = 0;
  CostParams cost;  ///< before the baseline's overrides
  Baseline baseline = Baseline::dsp;
};

enum class MissionStatus {
  reached,        ///< the robot is at the goal
  no_path,        ///< a replan found no path (the goal may have turned out occupied)
  step_limit,     ///< max_steps move attempts were made without reaching the goal
  invalid_input,  ///< the inputs were refused before the mission started (see `message`)
};

/// "reached", "no_path", "step_limit", "invalid_input".
[[nodiscard]] std::string_view to_string(MissionStatus s);

/// What one replan saw and decided; passed to the step callback right after the plan, before the
/// robot moves. The references and spans are valid only during the call.
struct StepRecord {
  std::size_t step = 0;     ///< index of this replan, 0 for the first
  Cell position;            ///< the robot's cell (the plan's start)
  std::size_t changed = 0;  ///< cells changed since the previous replan (sensor and bumper)
  /// Those changes: the bumper's after the previous replan, then the sensor's (changed.size()).
  std::span<const CellUpdate> changes;
  Status plan_status = Status::ok;
  double replan_time_s = 0.0;  ///< PlanResult::stats.elapsed_s
  std::uint64_t expansions = 0;
  double path_cost = 0.0;                  ///< PlanResult::cost (0 without a path)
  std::span<const Cell> path;              ///< start first, goal last; empty without a path
  std::size_t obstacle_cells_on_path = 0;  ///< path cells that are occupied in the truth
  const OccupancyGrid* map = nullptr;      ///< the robot's map the plan was made on
};

using StepCallback = std::function<void(const StepRecord&)>;

struct MissionResult {
  MissionStatus status = MissionStatus::invalid_input;
  std::string message;                   ///< why the inputs were refused; empty otherwise
  Status last_plan_status = Status::ok;  ///< of the last replan (goal_occupied, no_path, ...)
  Baseline baseline = Baseline::dsp;
  CostParams params;  ///< the parameters the planner ran with (baseline applied)

  std::int64_t steps = 0;       ///< moves made (== trajectory.size() - 1)
  std::size_t replans = 0;      ///< plan() calls
  double travelled = 0.0;       ///< sum of |move|, cells (1, sqrt 2, sqrt 3 per move)
  std::int64_t collisions = 0;  ///< failed move attempts, the robot's radius included (above)
  /// Minimum over the trajectory of the Euclidean distance (cells, centre to centre) from the
  /// robot's cell to the nearest truth-occupied cell; exact, no cap (clearance_sq() of the truth);
  /// +infinity when the truth has no occupied cell or the mission did not start.
  double min_clearance = std::numeric_limits<double>::infinity();

  std::vector<double> replan_times_s;  ///< one per replan, in order
  double replan_time_median_s = 0.0;   ///< 0 without replans
  double replan_time_max_s = 0.0;
  std::uint64_t expansions = 0;  ///< summed over the replans

  /// Replans whose path crossed at least one truth-occupied cell ("plans through the rock"),
  /// and the largest number of such cells on one path.
  std::size_t plans_through_obstacles = 0;
  std::size_t max_obstacle_cells_on_plan = 0;

  std::vector<Cell> trajectory;  ///< the robot's cells, start first
  std::vector<Cell> first_path;  ///< the first replan's path (empty when it found none)
  std::vector<Cell> last_path;   ///< the last successful replan's path (start first)
  double last_path_cost = 0.0;   ///< its PlanResult::cost
  OccupancyGrid final_map;       ///< the robot's map at the end (prior plus observations)
};

/// Runs a mission on `truth`. The robot's map starts as `prior` (all unknown when nullopt), which
/// must have the truth's geometry. Expected failures are results with status invalid_input and a
/// one-line message: prior geometry differs, start or goal outside the grid, start occupied in the
/// truth (occupied, or unknown: the robot may not stand where there is no ground truth), sensor
/// range not positive and finite, max_steps negative, invalid cost parameters, or
/// 3D cells on a 2D grid. A goal occupied in the truth is accepted (the mission ends no_path when
/// the robot sees it). Nothing is printed; `on_step` (optional) is called after every replan.
[[nodiscard]] MissionResult run_mission(const OccupancyGrid& truth,
                                        const std::optional<OccupancyGrid>& prior,
                                        const MissionOptions& options,
                                        const StepCallback& on_step = {});

/// For every cell, the squared Euclidean distance (cells, centre to centre) to the nearest
/// occupied cell of `grid`, linear-index order: 0 for occupied cells, +infinity everywhere when no
/// cell is occupied. Exact separable distance transform (Felzenszwalb & Huttenlocher 2012),
/// O(cells * dimensions) time, 4 bytes per cell; values are exact integers up to 2^24 (distances
/// up to 4096 cells), rounded to float beyond.
[[nodiscard]] std::vector<float> clearance_sq(const OccupancyGrid& grid);

}  // namespace dsp::sim
