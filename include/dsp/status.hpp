// Outcomes of planner calls. Expected failures are values of Status, never exceptions.
#pragma once

#include <string_view>

namespace dsp {

enum class Status {
  ok,                  ///< success; for a plan: a path was found
  no_path,             ///< the goal cannot be reached from the start
  start_occupied,      ///< the start cell is occupied
  goal_occupied,       ///< the goal cell is occupied
  start_out_of_map,    ///< the start lies outside the grid
  goal_out_of_map,     ///< the goal lies outside the grid
  cell_out_of_map,     ///< a cell update names a cell outside the grid
  invalid_parameters,  ///< CostParams::validate() failed, or the grid geometry is invalid
  no_map,              ///< no map was set
  no_start,            ///< no start was set
  no_goal,             ///< no goal was set
  interrupted,         ///< the caller's stop condition ended the search; replan to resume
  map_mismatch,        ///< update_map: resolution, dimensionality or cell alignment differ
  out_of_memory,       ///< an allocation failed; see the call's documentation for what is kept
  start_in_clearance,  ///< the start is not occupied but within the robot's radius of a cell that
                       ///< is
  goal_in_clearance,   ///< the goal is not occupied but within the robot's radius of a cell that is
};

/// The last value of Status (for tables indexed by it).
inline constexpr Status kLastStatus = Status::goal_in_clearance;

/// A stable lower-case name for each status ("ok", "no_path", ...), as written by the CLI.
[[nodiscard]] std::string_view to_string(Status s);

}  // namespace dsp
