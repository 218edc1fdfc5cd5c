<!--
  pose_aware_depth/DepthNodelet in a camera namespace, in its own nodelet manager or an external one,
  optionally with depth_image_proc/point_cloud_xyz in the same manager (zero-copy hand-over).

  roslaunch pose_aware_depth depth.launch camera:=camera image:=color/image_raw imu:=/imu/data_raw
  roslaunch pose_aware_depth depth.launch pose_source:=tf points:=true
  roslaunch pose_aware_depth depth.launch pose_source:=fixed color_points:=true
  roslaunch pose_aware_depth depth.launch external_manager:=true manager:=/camera/realsense2_camera_manager

  Topics (relative to the camera namespace): subscribes $(arg image) and its sibling camera_info,
  $(arg imu) (pose_source imu); publishes depth/image, depth/camera_info, depth/colorized, depth/rgb,
  depth/obstacles, scan, pose_prior, cpp_map, the level frame on tf and, with points:=true,
  depth/points, with color_points:=true depth/color_points. See docs/NODES.md.
-->
<launch>
  <arg name="camera" default="camera" doc="camera namespace; every topic below is relative to it"/>
  <arg name="image" default="color/image_raw" doc="rectified colour image (camera_info is its sibling)"/>
  <arg name="imu" default="imu" doc="sensor_msgs/Imu topic (pose_source imu)"/>
  <arg name="model" default="$(find pose_aware_depth)/models/default_cpp_pda.pt" doc="TorchScript depth model"/>
  <arg name="pose_model" default="" doc="pose regressor (pose_source predicted)"/>
  <arg name="pose_source" default="imu" doc="imu | tf | fixed | predicted"/>
  <arg name="config" default="$(find pose_aware_depth)/config/default.yaml" doc="parameter file"/>
  <arg name="output_resolution" default="input" doc="input | model"/>
  <arg name="num_threads" default="" doc="LibTorch threads (empty: the config file's num_threads)"/>
  <arg name="image_transport" default="" doc="raw | compressed (empty: the config file's image_transport)"/>
  <arg name="external_manager" default="false" doc="true: load into the manager named by `manager`"/>
  <arg name="manager" default="depth_manager" doc="nodelet manager name (relative to the camera namespace)"/>
  <arg name="num_worker_threads" default="4" doc="callback threads of our own manager"/>
  <arg name="points" default="false" doc="also run depth_image_proc/point_cloud_xyz on our depth"/>
  <arg name="color_points" default="false"
       doc="also run depth_image_proc/point_cloud_xyzrgb on depth/image + depth/rgb (depth/color_points)"/>
  <arg name="name" default="pose_aware_depth" doc="nodelet name"/>
  <arg name="respawn" default="false" doc="respawn the loader if the manager restarts"/>

  <group ns="$(arg camera)">
    <node unless="$(arg external_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
          output="screen">
      <param name="num_worker_threads" value="$(arg num_worker_threads)"/>
    </node>

    <node pkg="nodelet" type="nodelet" name="$(arg name)" output="screen" respawn="$(arg respawn)"
          args="load pose_aware_depth/DepthNodelet $(arg manager)">
      <rosparam command="load" file="$(arg config)"/>
      <param name="model_path" value="$(arg model)"/>
      <param name="pose_model_path" value="$(arg pose_model)"/>
      <param name="pose_source" value="$(arg pose_source)"/>
      <param name="output_resolution" value="$(arg output_resolution)"/>
      <param if="$(eval arg('num_threads') != '')" name="num_threads" value="$(arg num_threads)"/>
      <param if="$(eval arg('image_transport') != '')" name="image_transport" value="$(arg image_transport)"/>
      <remap from="image" to="$(arg image)"/>
      <remap from="imu" to="$(arg imu)"/>
    </node>

    <node if="$(arg points)" pkg="nodelet" type="nodelet" name="$(arg name)_points" output="screen"
          respawn="$(arg respawn)" args="load depth_image_proc/point_cloud_xyz $(arg manager)">
      <remap from="camera_info" to="depth/camera_info"/>
      <remap from="image_rect" to="depth/image"/>
      <remap from="points" to="depth/points"/>
    </node>

    <!-- RGB-coloured cloud: depth/rgb has depth/image's header and size, so depth/camera_info serves both. -->
    <node if="$(arg color_points)" pkg="nodelet" type="nodelet" name="$(arg name)_color_points" output="screen"
          respawn="$(arg respawn)" args="load depth_image_proc/point_cloud_xyzrgb $(arg manager)">
      <remap from="rgb/camera_info" to="depth/camera_info"/>
      <remap from="rgb/image_rect_color" to="depth/rgb"/>
      <remap from="depth_registered/image_rect" to="depth/image"/>
      <remap from="depth_registered/points" to="depth/color_points"/>
    </node>
  </group>
</launch>
