<!--
  The DepthNodelet on a live generated camera: no robot, no bag. synthetic_camera publishes a walk
  through a generated room in real time (camera/color/image_raw + camera_info, imu/data_raw at 200 Hz
  without orientation, /tf and /tf_static, the topics of `padepth synth-bag`), and depth.launch runs
  the nodelet on it with the IMU pose. Add rviz:=true to look at it.

  roslaunch pose_aware_depth synthetic_camera.launch
  roslaunch pose_aware_depth synthetic_camera.launch rate:=15 width:=320 height:=240 rviz:=true
  roslaunch pose_aware_depth synthetic_camera.launch scenes:=furniture rate:=10 width:=320 height:=240
-->
<launch>
  <arg name="rate" default="30" doc="camera frame rate, Hz"/>
  <arg name="width" default="640" doc="image width, pixels"/>
  <arg name="height" default="480" doc="image height, pixels"/>
  <arg name="seconds" default="600" doc="sequence length, s (the camera node exits after it)"/>
  <arg name="preset" default="scannet" doc="trajectory: interiornet | scannet (hand-held, wider poses) | robot (wheeled base, rigid mount)"/>
  <arg name="seed" default="7" doc="room and trajectory seed"/>
  <arg name="render_threads" default="1" doc="renderer threads of the camera node (0 = all cores)"/>
  <arg name="scenes" default="procedural" doc="the room: procedural | furniture (catalogue models, docs/FURNISHED_ROOMS.md)"/>
  <arg name="model" default="$(find pose_aware_depth)/models/default_cpp_pda.pt" doc="TorchScript depth model"/>
  <arg name="pose_source" default="imu" doc="imu | tf | fixed"/>
  <arg name="num_threads" default="" doc="LibTorch threads of the nodelet (empty: config/default.yaml)"/>
  <arg name="rviz" default="false" doc="also start rviz with config/pose_aware_depth.rviz"/>
  <arg name="mount_height_m" default="0.45" doc="preset robot: camera height on the rigid mount, m"/>
  <arg name="mount_pitch_deg" default="90" doc="preset robot: mount pitch, deg (90 = level)"/>
  <arg name="mount_roll_deg" default="0" doc="preset robot: mount roll, deg"/>

  <node pkg="pose_aware_depth" type="synthetic_camera" name="synthetic_camera" output="screen" required="true">
    <param name="rate" value="$(arg rate)"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
    <param name="seconds" value="$(arg seconds)"/>
    <param name="preset" value="$(arg preset)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="render_threads" value="$(arg render_threads)"/>
    <param name="mount_height_m" value="$(arg mount_height_m)"/>
    <param name="mount_pitch_deg" value="$(arg mount_pitch_deg)"/>
    <param name="mount_roll_deg" value="$(arg mount_roll_deg)"/>
    <param name="scenes" value="$(arg scenes)"/>
  </node>

  <include file="$(find pose_aware_depth)/launch/depth.launch">
    <arg name="camera" value="camera"/>
    <arg name="imu" value="/imu/data_raw"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="pose_source" value="$(arg pose_source)"/>
    <arg name="points" value="$(arg rviz)"/>
    <arg name="color_points" value="$(arg rviz)"/>
    <arg name="num_threads" value="$(arg num_threads)"/>
  </include>

  <include if="$(arg rviz)" file="$(find pose_aware_depth)/launch/rviz.launch">
    <arg name="fixed_frame" value="odom"/>
  </include>
</launch>
