<!--
  rviz with the camera image, the colourised depth, the RGB-coloured point cloud seen from behind and
  above the camera, the obstacle band and the virtual scan (config/pose_aware_depth.rviz). Start
  depth.launch with color_points:=true first.

  roslaunch pose_aware_depth rviz.launch camera:=camera image:=color/image_raw fixed_frame:=odom
-->
<launch>
  <arg name="camera" default="camera" doc="camera namespace used by depth.launch"/>
  <arg name="image" default="color/image_raw" doc="colour image topic in that namespace"/>
  <arg name="fixed_frame" default="camera_color_optical_frame" doc="rviz fixed frame (e.g. odom when tf has it)"/>
  <arg name="config" default="$(find pose_aware_depth)/config/pose_aware_depth.rviz"/>

  <node pkg="rviz" type="rviz" name="pose_aware_depth_rviz" args="-d $(arg config) -f $(arg fixed_frame)"
        output="screen">
    <remap from="/camera/color/image_raw" to="/$(arg camera)/$(arg image)"/>
    <remap from="/camera/depth/image" to="/$(arg camera)/depth/image"/>
    <remap from="/camera/cpp_map" to="/$(arg camera)/cpp_map"/>
    <remap from="/camera/depth/points" to="/$(arg camera)/depth/points"/>
    <remap from="/camera/depth/color_points" to="/$(arg camera)/depth/color_points"/>
    <remap from="/camera/depth/colorized" to="/$(arg camera)/depth/colorized"/>
    <remap from="/camera/depth/obstacles" to="/$(arg camera)/depth/obstacles"/>
    <remap from="/camera/scan" to="/$(arg camera)/scan"/>
  </node>
</launch>
