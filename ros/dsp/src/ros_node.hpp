// The ROS 1 layer of dsp_node: reads the parameters, converts messages to the logic's plain types
// and back, and owns the topics. Everything else (map conversion, planning, the replan loop and
// its publish policy) is behind dsp_node/node.hpp, which knows nothing of ROS. C++17.
#pragma once

#include <geometry_msgs/Point.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <octomap_msgs/Octomap.h>
#include <ros/ros.h>

#include <chrono>
#include <memory>

#include "dsp/pathCost.h"
#include "dsp_node/node.hpp"
#include "dsp_node/params.hpp"

namespace dsp::node {

/// Reads the private parameters (the released names; defaults from NodeParams).
NodeParams read_params(const ros::NodeHandle& private_nh);

class RosNode {
 public:
  /// Precondition: params.validate() returned nullopt.
  RosNode(ros::NodeHandle& nh, const NodeParams& params);

 private:
  void on_octomap(const octomap_msgs::Octomap::ConstPtr& msg);
  void on_occupancy_grid(const nav_msgs::OccupancyGrid::ConstPtr& msg);
  void on_start(const geometry_msgs::Point::ConstPtr& msg);
  void on_goal(const geometry_msgs::Point::ConstPtr& msg);
  void on_odom(const nav_msgs::Odometry::ConstPtr& msg);
  bool on_path_cost(dsp::pathCost::Request& req, dsp::pathCost::Response& res);
  void on_timer(const ros::WallTimerEvent&);

  [[nodiscard]] nav_msgs::Path to_path(const std::vector<Vec3>& points) const;
  [[nodiscard]] bool wants_map_cells();
  void publish_markers(const MapCells& cells);

  NodeParams params_;
  ros::Publisher path_pub_;
  ros::Publisher splinepath_pub_;
  ros::Publisher status_pub_;
  ros::Publisher marker_pub_;
  ros::Subscriber map_sub_;
  ros::Subscriber start_sub_;
  ros::Subscriber goal_sub_;
  ros::Subscriber odom_sub_;
  ros::ServiceServer path_cost_srv_;
  ros::WallTimer timer_;
  std::chrono::steady_clock::time_point last_markers_{};
  std::unique_ptr<Node> node_;  // last: destroyed first (its worker thread calls the above)
};

}  // namespace dsp::node
