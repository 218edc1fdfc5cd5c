<!--
  Two DepthNodelets in one nodelet manager, one per camera namespace (cam1, cam2), for the load report
  of docs/PERFORMANCE.md (scripts/load_two_cameras.sh plays a bag into each namespace). IMU pitch and
  roll (the camera <- IMU mounting from /tf_static), fixed height.

  roslaunch pose_aware_depth load_two_cameras.launch num_threads:=1
-->
<launch>
  <arg name="model" default="$(find pose_aware_depth)/models/default_cpp_pda.pt"/>
  <arg name="num_threads" default="1" doc="LibTorch threads (process-wide: both nodelets share them)"/>
  <arg name="manager" default="/load_manager"/>
  <arg name="num_worker_threads" default="4"/>

  <node pkg="nodelet" type="nodelet" name="load_manager" args="manager" output="screen">
    <param name="num_worker_threads" value="$(arg num_worker_threads)"/>
  </node>
  <include file="$(find pose_aware_depth)/launch/depth.launch">
    <arg name="camera" value="cam1"/>
    <arg name="imu" value="imu"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="num_threads" value="$(arg num_threads)"/>
    <arg name="external_manager" value="true"/>
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <param name="/cam1/pose_aware_depth/height_source" value="fixed"/>
  <include file="$(find pose_aware_depth)/launch/depth.launch">
    <arg name="camera" value="cam2"/>
    <arg name="imu" value="imu"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="num_threads" value="$(arg num_threads)"/>
    <arg name="external_manager" value="true"/>
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <param name="/cam2/pose_aware_depth/height_source" value="fixed"/>
</launch>
