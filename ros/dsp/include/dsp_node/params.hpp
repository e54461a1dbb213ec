// dsp_node's parameters: the released D*+ node's names and defaults, plus dsp's own. ROS-free:
// the ROS layer reads each private parameter into these fields (defaults below when absent) and
// calls validate(); a ROS 2 port reads the same names. C++17 (the ROS 1 layer includes it, and
// ROS 1's message headers do not compile as C++20).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace dsp::node {

struct NodeParams {
  // ---- the released node's parameters --------------------------------------------------------
  std::string map_topic = "octomap_full";  ///< the map subscription
  bool use_3d = true;  ///< true: map_topic is octomap_msgs/Octomap; false: nav_msgs/OccupancyGrid
  int risk = 2;        ///< risk radius r, cells
  double unknown_value = 10000.0;  ///< C_u, the cost of an unknown cell
  /// OccupancyGrid values: value > upper_thresh occupied, 0 <= value < lower_thresh free,
  /// -1 and every other value unknown.
  int lower_thresh = 59;
  int upper_thresh = 60;
  double update_rate_s = 1.0;    ///< `update_rate`: replan period, seconds; 0 = only on events
  bool use_gazebo_odom = false;  ///< take the start from odom_topic (nav_msgs/Odometry)
  std::string odom_topic = "odom";
  std::string odom_frame_id = "odom";  ///< frame_id of the published paths and markers
  std::string base_link_frame = "base_link";
  // ---- dsp's own -----------------------------------------------------------------------------
  double free_cost = 1.0;                 ///< C_f
  std::string risk_formula = "released";  ///< "released" or "paper" (README, The cost model)
  double max_memory_mb = 0.0;    ///< refuse maps whose planner would need more; 0 = no bound
  double marker_period_s = 2.0;  ///< at most one dsp/occupancy_map marker pair per period
  /// dsp/splinepath: "curve" (a checked Catmull-Rom curve), "polyline" (any-angle shortcuts) or
  /// "none" (not published). Both never touch an obstacle nor cost more than the grid path
  /// (dsp/smooth.hpp).
  std::string smooth = "curve";
  /// The heuristic's crossing bound (Planner::set_crossing_bound): counts the unknown cells a path
  /// to a goal behind unknown space must cross. Off by default, as in the library: it costs a
  /// byte per cell and a breadth-first search from the goal (README, "Goals behind unknown space").
  bool crossing_bound = false;
  /// The robot's radius, metres (CostParams::robot_radius_m): cells whose centre lies within it
  /// of an occupied cell's are blocked, the risk is measured from them. 0: a point robot.
  double robot_radius = 0.0;

  /// nullopt, or a one-line reason naming the parameter ("risk must be in [0, 64], got -1").
  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace dsp::node
