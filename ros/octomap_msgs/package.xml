<?xml version="1.0"?>
<package format="2">
  <name>octomap_msgs</name>
  <version>0.3.5</version>
  <description>
    The OctoMap message (octomap_msgs/Octomap) with the upstream definition, so that
    octomap_server, bags and dsp_node interoperate. Debian packages no octomap_msgs; dsp ships
    this one (message only, no conversion library).
  </description>
  <maintainer email="dsp@example.invalid">dsp</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
</package>
