// The node's planning logic, ROS-free and single-threaded: maps, start and goal in world
// coordinates go in, paths and the reasons for having none come out. ReplanWorker runs it on a
// thread of its own; the ROS layer only converts messages.
//
// Contract:
//  - The first map builds the planner (Planner::set_map); every later map goes to
//    Planner::update_map, which diffs it, grows with it and repairs the search. Only a map of
//    another resolution (or one not a whole number of cells away) rebuilds, and says so.
//  - A start goes to Planner::set_start (the search is kept); a goal to Planner::set_goal (the
//    search is reset: the only reset). Before the first map both are kept and applied to it.
//  - A goal or start past the map's edge grows the map with unknown cells (Planner::
//    grow_to_include: unbounded maps), and every later map is grown to hold them too, so that
//    the robot can be sent into unmapped space; the log says so.
//  - Bad input (a goal in an obstacle, a point too far to grow the map to or not finite, a map
//    the planner refuses) is rejected with a one-line reason and changes nothing.
//  - replan() plans and tells whether the path differs from the last one it returned
//    (publish only then; an unavailable path counts as a change once, to an empty path).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dsp/planner.hpp"
#include "dsp_node/params.hpp"

namespace dsp::node {

/// What an input did: accepted or not, and a line for the log (empty: nothing to say).
struct Outcome {
  bool accepted = true;
  std::string message;
};

struct Replan {
  PlanResult result;     ///< the plan (status interrupted: resume with another replan())
  bool changed = false;  ///< the path (cells, or its availability) differs from the last replan
  std::string status;    ///< "ok: 57 cells, cost 80.3" or why there is no path
};

class Replanner {
 public:
  /// Precondition: params.validate() succeeded.
  explicit Replanner(const NodeParams& params);

  Outcome on_map(OccupancyGrid grid);
  Outcome on_start(const Point& p);
  Outcome on_goal(const Point& p);

  /// Plans from the current start to the current goal; `stop` as in Planner::plan.
  [[nodiscard]] Replan replan(const StopCondition& stop = {});

  /// The cost and path from `start` to `stop` on the current map (the service dsp/path_cost).
  /// The node's own start and goal are restored afterwards; when `stop` is not the node's goal
  /// the node's next replan searches afresh. Status as in PlanResult.
  [[nodiscard]] PlanResult path_between(const Point& start, const Point& stop);

  [[nodiscard]] const Planner& planner() const { return planner_; }
  /// Maps applied (set_map or update_map) and rebuilds among them.
  [[nodiscard]] std::uint64_t maps_applied() const { return maps_applied_; }
  [[nodiscard]] std::uint64_t rebuilds() const { return rebuilds_; }

 private:
  /// The cell of p on the current map (2D maps ignore p.z), or nullopt outside.
  [[nodiscard]] std::optional<Cell> cell_of(const Point& p) const;
  /// Grows the planner's map with unknown cells to hold p (the node's `name`: "goal", "start"),
  /// within max_memory_mb; the message says what happened.
  Outcome grow_to(const Point& p, const std::string& name);
  Outcome apply_goal(const Point& p);
  Outcome apply_start(const Point& p);
  /// After a new map: re-applies a start or goal the planner lost (or never had).
  void reapply(std::string& message);
  /// The outcome of installing a map of `geometry` (set_map or update_map returned `s`): on
  /// success counts it and re-applies start and goal (reapply), adding to `message`.
  Outcome applied(Status s, const GridGeometry& geometry, std::string& message);

  NodeParams params_;
  Planner planner_;
  std::optional<Point> start_;  ///< world positions, kept across maps
  std::optional<Point> goal_;
  std::vector<Cell> last_cells_;  ///< the path of the last replan (empty: none)
  bool last_had_path_ = false;
  bool replanned_ = false;
  std::uint64_t maps_applied_ = 0;
  std::uint64_t rebuilds_ = 0;
};

/// The cost model of the parameters. Precondition: params.validate() succeeded.
[[nodiscard]] CostParams cost_params(const NodeParams& params);

/// "(x, y, z)" in metres, 3 decimals.
[[nodiscard]] std::string to_string(const Point& p);

}  // namespace dsp::node
