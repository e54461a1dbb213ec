<?xml version="1.0"?>
<package format="2">
  <name>dsp</name>
  <version>0.1.0</version>
  <description>
    dsp_node: the D*+ risk-aware planner as a ROS 1 node, a drop-in for the released D*+ node
    (same names, types and defaults) that replans incrementally as the map arrives.
  </description>
  <maintainer email="dsp@example.invalid">dsp</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>octomap_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
