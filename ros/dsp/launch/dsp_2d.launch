<!-- dsp_node on a 2D nav_msgs/OccupancyGrid (map_server, cartographer, gmapping): the released
     D*+ node's parameter names. Values above upper_thresh are obstacles, 0 <= value < lower_thresh
     free, -1 and the rest unknown.
     roslaunch dsp dsp_2d.launch [map_topic:=/map] [rviz:=true] -->
<launch>
  <arg name="map_topic" default="/map"/>
  <arg name="update_rate" default="1"/>
  <arg name="rviz" default="false"/>
  <node pkg="dsp" type="dsp_node" name="dsp" output="screen">
    <param name="map_topic" value="$(arg map_topic)"/>
    <param name="use_3d" value="false"/>
    <param name="risk" value="2"/>
    <param name="unknown_value" value="10000"/>
    <param name="lower_thresh" value="59"/>
    <param name="upper_thresh" value="60"/>
    <param name="update_rate" value="$(arg update_rate)"/>
    <param name="use_gazebo_odom" value="false"/>
    <param name="odom_topic" value="odom"/>
    <param name="odom_frame_id" value="odom"/>
    <param name="base_link_frame" value="base_link"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find dsp)/rviz/dsp.rviz"/>
</launch>
