<!-- dsp_node on an OctoMap (octomap_server's octomap_full): the released D*+ node's launch
     parameters, names and defaults; a launch file written for the released node works unchanged.
     roslaunch dsp dsp_3d.launch [map_topic:=...] [rviz:=true] -->
<launch>
  <arg name="map_topic" default="octomap_full"/>
  <arg name="rviz" default="false"/>
  <node pkg="dsp" type="dsp_node" name="dsp" output="screen">
    <param name="map_topic" value="$(arg map_topic)"/>
    <param name="use_3d" value="true"/>
    <param name="risk" value="2"/>
    <param name="unknown_value" value="10000"/>
    <param name="update_rate" value="1"/>
    <param name="use_gazebo_odom" value="false"/>
    <param name="odom_topic" value="odom"/>
    <param name="odom_frame_id" value="odom"/>
    <param name="base_link_frame" value="base_link"/>
    <!-- dsp's own (defaults shown): free_cost 1, risk_formula released, max_memory_mb 0 -->
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find dsp)/rviz/dsp.rviz"/>
</launch>
