<?xml version="1.0"?>
<package format="3">
  <name>pose_aware_depth</name>
  <version>0.1.0</version>
  <description>
    Online monocular depth that knows where its camera points: the camera pose prior (CPP) and
    perspective-aware data augmentation (PDA) of "Camera Pose Matters" (Zhao, Kong, Fowlkes, CVPR 2021),
    as a ROS-free core library, a LibTorch predictor and trainer, and a ROS nodelet.
  </description>
  <maintainer email="dev@pose-aware-depth.invalid">pose_aware_depth developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>nlohmann-json3-dev</depend>
  <depend>libtorch-dev</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>diagnostic_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>rosbag</depend>
  <depend>roslib</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>message_filters</depend>
  <exec_depend>depth_image_proc</exec_depend>
  <exec_depend>rviz</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
