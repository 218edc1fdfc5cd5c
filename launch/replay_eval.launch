<!--
  Live replay evaluation (docs/BAG_EVAL.md): plays a sequence bag with simulated time, runs
  pose_aware_depth/DepthNodelet on it (launch/depth.launch) and scores its depth/image against the bag's
  ground truth with the replay_evaluator node, which publishes running metrics on
  /camera/replay_evaluator/metrics (std_msgs/String, JSON) and writes the same report as
  `padepth bag-eval` (metrics.json, report.md, breakdown.png) to report_dir at the end.

  roslaunch pose_aware_depth replay_eval.launch bag:=$PWD/run.bag
  roslaunch pose_aware_depth replay_eval.launch bag:=$PWD/run.bag model:=$PWD/m.pt pose_source:=tf rviz:=true

  The launch ends by itself: once the bag has played and no depth or ground truth arrived for
  idle_timeout s (wall), the evaluator writes the report and exits (it is required="true").
  Bag topics: those of `padepth synth-bag` (camera/color/image_raw + camera_info, camera/depth_gt/image,
  imu/data_raw, tf, tf_static); remap with the arguments below for other bags.
-->
<launch>
  <arg name="bag" doc="bag to play (absolute path)"/>
  <arg name="model" default="$(find pose_aware_depth)/models/default_cpp_pda.pt" doc="TorchScript depth model"/>
  <arg name="pose_model" default="" doc="pose regressor (pose_source predicted)"/>
  <arg name="pose_source" default="imu" doc="imu | tf | fixed | predicted"/>
  <arg name="config" default="$(find pose_aware_depth)/config/default.yaml" doc="nodelet parameter file"/>
  <arg name="report_dir" default="$(env PWD)/replay_report" doc="folder for metrics.json, report.md, breakdown.png"/>
  <arg name="camera" default="camera" doc="camera namespace of the bag's topics"/>
  <arg name="image" default="color/image_raw" doc="colour image, relative to the camera namespace"/>
  <arg name="gt" default="depth_gt/image" doc="ground-truth depth, relative to the camera namespace"/>
  <arg name="imu" default="/imu/data_raw" doc="IMU topic"/>
  <arg name="gravity_frame" default="odom" doc="true pose: gravity-aligned frame (z up)"/>
  <arg name="floor_frame" default="base_footprint" doc="true pose: floor frame (z = 0 on the floor)"/>
  <arg name="rate" default="1.0" doc="playback rate factor (below 1 when the network is slower than the camera)"/>
  <arg name="start_delay" default="3.0" doc="s (wall) before rosbag play starts, so the nodelet has loaded its model and subscribed"/>
  <arg name="advertise_delay" default="0.5" doc="s (wall) rosbag play waits after advertising, so subscribers connect before the first message"/>
  <arg name="idle_timeout" default="3.0" doc="s (wall) without depth or ground truth after which the report is written"/>
  <arg name="depth_range_min" default="1.0" doc="m: ground truth scored from here (1-10 m: the paper's range)"/>
  <arg name="depth_range_max" default="10.0" doc="m: ground truth scored up to here (0.25-1 m: the near range)"/>
  <arg name="exit_when_done" default="true" doc="end the whole launch when the evaluator has written its report"/>
  <arg name="rviz" default="false" doc="also start rviz with config/pose_aware_depth.rviz"/>

  <param name="/use_sim_time" value="true"/>

  <!-- The lazy nodelet subscribes to the camera only once depth/image has a subscriber (the evaluator),
       so playback waits start_delay seconds; frames played before that are counted as unmatched. -->
  <node pkg="rosbag" type="play" name="player" output="screen"
        launch-prefix="bash -c 'sleep $(arg start_delay); $0 $@' "
        args="--clock --quiet -d $(arg advertise_delay) --rate=$(arg rate) $(arg bag)"/>

  <include file="$(find pose_aware_depth)/launch/depth.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="imu" value="$(arg imu)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="pose_model" value="$(arg pose_model)"/>
    <arg name="pose_source" value="$(arg pose_source)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="output_resolution" value="input"/>
    <arg name="color_points" value="$(arg rviz)"/>
  </include>

  <group ns="$(arg camera)">
    <node pkg="pose_aware_depth" type="replay_evaluator" name="replay_evaluator" output="screen"
          required="$(arg exit_when_done)">
      <param name="report_dir" value="$(arg report_dir)"/>
      <param name="model_path" value="$(arg model)"/>
      <param name="gravity_frame" value="$(arg gravity_frame)"/>
      <param name="floor_frame" value="$(arg floor_frame)"/>
      <param name="idle_timeout" value="$(arg idle_timeout)"/>
      <param name="depth_min" value="$(arg depth_range_min)"/>
      <param name="depth_max" value="$(arg depth_range_max)"/>
      <remap from="depth_gt/image" to="$(arg gt)"/>
    </node>
  </group>

  <include if="$(arg rviz)" file="$(find pose_aware_depth)/launch/rviz.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="fixed_frame" value="$(arg gravity_frame)"/>
  </include>
</launch>
