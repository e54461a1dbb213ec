# The catkin workspace of dsp's ROS 1 packages (octomap_msgs, dsp). The project's top-level
# CMakeLists.txt configures it as a nested build in build/ros when ROS 1 is found; in a catkin
# workspace of your own, link ros/dsp and ros/octomap_msgs into its src/ instead (README).
# This is what catkin's toplevel.cmake does, without a symlink to a system path.
cmake_minimum_required(VERSION 3.16)
project(dsp_ros_workspace LANGUAGES C CXX)
set(CATKIN_TOPLEVEL TRUE)
set(CATKIN_TOPLEVEL_FIND_PACKAGE TRUE)
find_package(catkin REQUIRED NO_POLICY_SCOPE)
unset(CATKIN_TOPLEVEL_FIND_PACKAGE)
catkin_workspace()
