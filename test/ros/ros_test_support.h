#pragma once
// Shared fixtures of the ROS-layer tests (unit tests and rostest nodes): a synthetic camera moving
// through a generated room (core scene generator, trajectory and renderer), its simulated IMU, and
// the ROS messages for them (image, camera_info, Imu, tf chain odom -> base_footprint -> camera_link
// -> camera_color_optical_frame, static imu mounting).
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <geometry_msgs/TransformStamped.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {
namespace test {

constexpr double kDeg = M_PI / 180.0;

inline std::string modelPath(const std::string& name) { return std::string(PADEPTH_TEST_MODEL_DIR) + "/" + name; }

const char* const kOdom = "odom";
const char* const kBase = "base_footprint";
const char* const kLink = "camera_link";
const char* const kOptical = "camera_color_optical_frame";
const char* const kImuFrame = "imu_link";

/// v_optical = R * v_link for a REP 103 camera_link (x forward, y left, z up).
inline Eigen::Matrix3d opticalFromLink() { return cameraFromBodyFrameRotation(); }

/// A non-trivial IMU mounting: body axes on the camera_link, then turned 20 deg about an oblique axis.
inline Eigen::Matrix3d opticalFromImu() {
  return opticalFromLink() * Eigen::AngleAxisd(20.0 * kDeg, Eigen::Vector3d(1.0, 2.0, -1.0).normalized()).toRotationMatrix();
}

struct SyntheticFrame {
  double t = 0.0;  ///< s since the trajectory start
  cv::Mat rgb;     ///< CV_8UC3 R, G, B
  cv::Mat depth;   ///< CV_32FC1 m
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  CameraPose truth;
  double yaw = 0.0;
};

/// A camera on a trajectory through room `scene_id`. The swaying variant is the hand-held (scannet)
/// trajectory with stronger sway and bob: pitch and roll oscillate by several degrees.
class SyntheticCamera {
 public:
  SyntheticCamera(const std::string& preset, bool sway, int width, int height, double duration_s,
                  std::uint64_t seed = 7, int scene_id = 3)
      : scene_(makeScene(seed, scene_id)),
        trajectory_(scene_, params(preset, sway, duration_s), seed),
        intrinsics_(CameraIntrinsics::centred(width, height, 0.9 * width)) {}

  static TrajectoryParams params(const std::string& preset, bool sway, double duration_s) {
    TrajectoryParams p = trajectoryParamsForPreset(preset);
    p.duration_s = duration_s;
    if (sway) {
      p.sway_roll_rad = 4.0 * kDeg;
      p.sway_pitch_rad = 3.0 * kDeg;
      p.sway_hz = 0.8;
      p.bob_amplitude_m = 0.03;
    }
    return p;
  }

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const Trajectory& trajectory() const { return trajectory_; }
  const Scene& scene() const { return scene_; }

  SyntheticFrame frame(double t, bool render = true) const {
    SyntheticFrame f;
    const TrajectoryState s = trajectory_.at(t);
    f.t = t;
    f.T_world_cam = s.worldFromCamera();
    f.truth.pitch = s.pitch;
    f.truth.roll = s.roll;
    f.truth.height = s.position.z();
    f.yaw = s.yaw;
    if (render) {
      RenderOptions o;
      o.frame_id = static_cast<std::uint64_t>(t * 1000.0);
      RenderedFrame r = renderFrame(scene_, intrinsics_, f.T_world_cam, o);
      f.rgb = r.rgb;
      f.depth = r.depth;
    }
    return f;
  }

  std::vector<ImuSample> imu(const ImuParams& p, std::uint64_t seed = 11) const {
    return simulateImu(trajectory_, p, seed);
  }

 private:
  Scene scene_;
  Trajectory trajectory_;
  CameraIntrinsics intrinsics_;
};

inline std_msgs::Header header(const ros::Time& stamp, const std::string& frame = kOptical, std::uint32_t seq = 0) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frame;
  h.seq = seq;
  return h;
}

/// rgb (R, G, B) as a message of the given encoding (rgb8, bgr8, rgba8, bgra8, mono8).
inline sensor_msgs::ImagePtr imageMsg(const cv::Mat& rgb, const std_msgs::Header& h,
                                      const std::string& encoding = sensor_msgs::image_encodings::RGB8) {
  namespace enc = sensor_msgs::image_encodings;
  cv::Mat m;
  if (encoding == enc::RGB8) m = rgb;
  else if (encoding == enc::BGR8) cv::cvtColor(rgb, m, cv::COLOR_RGB2BGR);
  else if (encoding == enc::RGBA8) cv::cvtColor(rgb, m, cv::COLOR_RGB2RGBA);
  else if (encoding == enc::BGRA8) cv::cvtColor(rgb, m, cv::COLOR_RGB2BGRA);
  else if (encoding == enc::MONO8) cv::cvtColor(rgb, m, cv::COLOR_RGB2GRAY);
  else m = rgb;  // any other name: the bytes of rgb with a wrong label (bad-input tests)
  sensor_msgs::ImagePtr msg(new sensor_msgs::Image);
  msg->header = h;
  msg->width = static_cast<uint32_t>(m.cols);
  msg->height = static_cast<uint32_t>(m.rows);
  msg->encoding = encoding;
  msg->step = static_cast<uint32_t>(m.cols * m.elemSize());
  msg->data.resize(static_cast<std::size_t>(msg->step) * m.rows);
  for (int v = 0; v < m.rows; ++v) {
    std::memcpy(msg->data.data() + static_cast<std::size_t>(v) * msg->step, m.ptr(v), msg->step);
  }
  return msg;
}

// Written out field by field on purpose, not ros_conv::cameraInfoFor: test_conversions checks the
// conversions against this independent construction.
inline sensor_msgs::CameraInfoPtr infoMsg(const CameraIntrinsics& k, const std_msgs::Header& h) {
  sensor_msgs::CameraInfoPtr info(new sensor_msgs::CameraInfo);
  info->header = h;
  info->width = static_cast<uint32_t>(k.width);
  info->height = static_cast<uint32_t>(k.height);
  info->distortion_model = "plumb_bob";
  info->D.assign(5, 0.0);
  info->K = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
  info->R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  info->P = {k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return info;
}

inline sensor_msgs::Imu imuMsg(const ImuSample& s, const ros::Time& t0, bool with_orientation,
                               const std::string& frame = kImuFrame) {
  return ros_conv::imuToMsg(s, t0 + ros::Duration(s.stamp_s), frame, with_orientation);
}

using ros_conv::transformMsg;

/// The dynamic part of the camera's tf chain at one instant: odom -> base_footprint (level, z = 0,
/// under the camera, turned by the camera's yaw) and base_footprint -> camera_link.
inline std::vector<geometry_msgs::TransformStamped> dynamicTf(const SyntheticFrame& f, const ros::Time& stamp) {
  Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
  T_odom_base.translation() = Eigen::Vector3d(f.T_world_cam.translation().x(), f.T_world_cam.translation().y(), 0.0);
  T_odom_base.linear() = Eigen::AngleAxisd(f.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T_link_optical = Eigen::Isometry3d::Identity();
  T_link_optical.linear() = opticalFromLink().transpose();
  const Eigen::Isometry3d T_base_link = T_odom_base.inverse() * f.T_world_cam * T_link_optical.inverse();
  return {transformMsg(T_odom_base, kOdom, kBase, stamp), transformMsg(T_base_link, kBase, kLink, stamp)};
}

/// Static part: camera_link -> camera_color_optical_frame and camera_color_optical_frame -> imu_link.
inline std::vector<geometry_msgs::TransformStamped> staticTf(const ros::Time& stamp = ros::Time(0)) {
  Eigen::Isometry3d T_link_optical = Eigen::Isometry3d::Identity();
  T_link_optical.linear() = opticalFromLink().transpose();
  Eigen::Isometry3d T_optical_imu = Eigen::Isometry3d::Identity();
  T_optical_imu.linear() = opticalFromImu();
  T_optical_imu.translation() = Eigen::Vector3d(0.02, -0.01, 0.0);
  return {transformMsg(T_link_optical, kLink, kOptical, stamp), transformMsg(T_optical_imu, kOptical, kImuFrame, stamp)};
}

/// Smallest absolute difference of two angles, rad.
inline double angleDiff(double a, double b) { return std::abs(std::remainder(a - b, 2.0 * M_PI)); }

}  // namespace test
}  // namespace pose_aware_depth
