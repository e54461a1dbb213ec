// dsp_node: the D*+ planner as a ROS 1 node (node name `dsp`), a drop-in for the released node.
#include <ros/ros.h>

#include "ros_node.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "dsp");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  const dsp::node::NodeParams params = dsp::node::read_params(private_nh);
  if (const auto error = params.validate()) {
    ROS_FATAL_STREAM("dsp: invalid parameter: " << *error);
    return 2;
  }
  dsp::node::RosNode node(nh, params);
  // Two threads: a service call waiting for the planner never holds up the map and goal topics.
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
