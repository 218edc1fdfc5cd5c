// Robot sequence bags (`padepth synth-bag --preset robot --mount-...`): the tf chain shows the rigid
// mount, the IMU rides on the base and agrees with tf, a mount that never sees the floor is warned
// about, and the mount flags' bounds exit 2 naming the bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "bag_test_support.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/sensor_sequence.h"

namespace pose_aware_depth {
namespace {

namespace sb = sequence_bag;
constexpr double kDeg = M_PI / 180.0;

SequenceBagParams mastParams() {
  SequenceBagParams p;
  p.preset = "robot";
  p.mount_height_m = 1.2;
  p.mount_pitch_deg = 65.0;
  p.mount_roll_deg = 3.0;
  p.seconds = 12.0;
  p.rate_hz = 5.0;
  p.seed = 4;
  p.width = 64;
  p.height = 48;
  p.threads = 2;
  return p;
}

struct RobotBag {
  std::vector<sensor_msgs::Imu::ConstPtr> imu;
  std::vector<ros::Time> image_stamps;
  std::unique_ptr<tf2::BufferCore> tf{new tf2::BufferCore(ros::Duration(120.0))};
};

const RobotBag& robotBag() {
  static const RobotBag b = [] {
    RobotBag r;
    const std::string path = bagtest::scratchDir() + "/robot.bag";
    writeSequenceBag(mastParams(), path);
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
      if (m.getTopic() == sb::kImuTopic) r.imu.push_back(m.instantiate<sensor_msgs::Imu>());
      if (m.getTopic() == sb::kImageTopic) r.image_stamps.push_back(m.instantiate<sensor_msgs::Image>()->header.stamp);
      if (m.getTopic() == sb::kTfTopic || m.getTopic() == sb::kTfStaticTopic) {
        const tf2_msgs::TFMessage::ConstPtr msg = m.instantiate<tf2_msgs::TFMessage>();
        for (const auto& t : msg->transforms) r.tf->setTransform(t, "test", m.getTopic() == sb::kTfStaticTopic);
      }
    }
    return r;
  }();
  return b;
}

TEST(RobotBag, TfShowsTheRigidMount) {
  // The true pose from tf (as bag-eval's breakdowns take it) stays within the floor's tilt and
  // vibration of the mount (WheeledBaseParams: sqrt(2) x (1.43 + 0.09) deg = 2.15 deg; the height
  // within 1.2 (1 - cos) + 0.1 sin + 0.8 mm = 5.4 mm). Measured: pitch 63.6 to 66.4 deg, height 1.20 m
  // to the millimetre.
  const RobotBag& b = robotBag();
  ASSERT_EQ(b.image_stamps.size(), 60u);
  double pitch_lo = M_PI, pitch_hi = 0.0, h_lo = 10.0, h_hi = 0.0;
  for (const ros::Time& t : b.image_stamps) {
    const Eigen::Isometry3d T_odom_cam = tf2::transformToEigen(b.tf->lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t));
    const Eigen::Isometry3d T_fp_cam = tf2::transformToEigen(b.tf->lookupTransform(sb::kFootprintFrame, sb::kOpticalFrame, t));
    const CameraPose p = poseFromGravityAlignedTransforms(T_odom_cam.rotation(), T_fp_cam);
    pitch_lo = std::min(pitch_lo, p.pitch);
    pitch_hi = std::max(pitch_hi, p.pitch);
    h_lo = std::min(h_lo, p.height);
    h_hi = std::max(h_hi, p.height);
  }
  EXPECT_GT(pitch_lo, (65.0 - 2.2) * kDeg);
  EXPECT_LT(pitch_hi, (65.0 + 2.2) * kDeg);
  EXPECT_GT(pitch_hi - pitch_lo, 0.5 * kDeg);  // the floor is uneven
  EXPECT_GT(h_lo, 1.2 - 0.0055);
  EXPECT_LT(h_hi, 1.2 + 0.0055);
}

TEST(RobotBag, ImuRidesOnTheBaseAndAgreesWithTf) {
  const RobotBag& b = robotBag();
  // The IMU sits on the base, not on the pitched camera: the static camera <- imu rotation carries the
  // mount's 25 deg down-tilt, so at rest (the base stands for the first 0.5 s) the specific force seen
  // in the optical frame points up against the camera's true gravity, and its direction in the IMU
  // frame is the base's up (the camera-mounted IMU of the other presets would differ by the mount).
  const Eigen::Matrix3d R_cam_imu =
      tf2::transformToEigen(b.tf->lookupTransform(sb::kOpticalFrame, sb::kImuFrame, ros::Time(0))).rotation();
  const Eigen::Matrix3d R_link_imu_camera_mounted = cameraLinkFromImu().rotation();
  const Eigen::Matrix3d R_link_imu = cameraLinkFromImu(mastParams()).rotation();
  EXPECT_GT(Eigen::AngleAxisd(R_link_imu_camera_mounted.transpose() * R_link_imu).angle(), 20 * kDeg);
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& m : b.imu) {
    if ((m->header.stamp - b.imu.front()->header.stamp).toSec() > 0.4) break;
    f += Eigen::Vector3d(m->linear_acceleration.x, m->linear_acceleration.y, m->linear_acceleration.z);
    ++n;
  }
  f /= n;
  const ros::Time t0 = b.imu.front()->header.stamp;
  const Eigen::Matrix3d R_odom_cam = tf2::transformToEigen(b.tf->lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t0)).rotation();
  const Eigen::Vector3d up_cam = R_odom_cam.transpose() * Eigen::Vector3d::UnitZ();
  // Measured 0.29 deg (the accelerometer bias, 0.07 m/s^2 = 0.4 deg at most, and noise); bound 1 deg.
  const double rest = std::acos(std::min(1.0, (R_cam_imu * f).normalized().dot(up_cam)));
  RecordProperty("robot_imu_at_rest_deg", std::to_string(rest / kDeg));
  EXPECT_LT(rest, 1.0 * kDeg);

  // The nodelet's estimator on the bag's IMU against tf's gravity, after the filter settled (1 s).
  // The IMU is 1 m and more from the camera, so turns and vibration reach it differently: measured
  // worst 0.89 deg, mean 0.53 deg; bound 2.5 deg as for the hand-held bags (a wrong mounting is tens).
  ImuGravityEstimator est;
  est.setCameraFromImu(Eigen::Quaterniond(R_cam_imu));
  double worst = 0.0, sum = 0.0;
  int frames = 0;
  std::size_t next = 0;
  for (const ros::Time& t : b.image_stamps) {
    // As the nodelet: the IMU up to the image's stamp, then the query (the estimator keeps a short history).
    while (next < b.imu.size() && b.imu[next]->header.stamp <= t) est.add(ros_conv::imuFromMsg(*b.imu[next++]));
    if ((t - b.image_stamps.front()).toSec() < 1.0) continue;
    Eigen::Vector3d g_imu;
    double age = 0.0;
    ASSERT_TRUE(est.gravityAt(t.toSec(), &g_imu, &age));
    const Eigen::Matrix3d R = tf2::transformToEigen(b.tf->lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t)).rotation();
    const Eigen::Vector3d g_tf = R.transpose() * Eigen::Vector3d(0, 0, -1);
    const double err = std::acos(std::min(1.0, g_imu.normalized().dot(g_tf)));
    worst = std::max(worst, err);
    sum += err;
    ++frames;
  }
  RecordProperty("robot_imu_vs_tf_worst_deg", std::to_string(worst / kDeg));
  RecordProperty("robot_imu_vs_tf_mean_deg", std::to_string(sum / frames / kDeg));
  EXPECT_LT(worst, 2.5 * kDeg);
}

TEST(RobotBag, MountThatNeverSeesTheFloorIsWarnedAbout) {
  SequenceBagParams up = mastParams();
  up.mount_height_m = 0.3;
  up.mount_pitch_deg = 150.0;  // 60 deg up: the lowest ray of a 48-row image at f = 60 is still 38 deg up
  const std::string w = SensorSequence(up).floorWarning();
  EXPECT_NE(w.find("sees no floor"), std::string::npos) << w;
  EXPECT_NE(w.find("mount height 0.3 m"), std::string::npos) << w;
  EXPECT_EQ(SensorSequence(mastParams()).floorWarning(), "");
  // The command line warns and still writes the bag.
  const std::string out = bagtest::scratchDir() + "/up.bag";
  const bagtest::CommandResult r = bagtest::runCommand(
      bagtest::padepth() + " synth-bag --preset robot --mount-height-m 0.3 --mount-pitch-deg 150 --seconds 1 --rate 2 "
                           "--width 32 --height 24 --quiet --out " + out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: the camera sees no floor"), std::string::npos) << r.output;
}

TEST(RobotBag, MountFlagsOutOfBoundsExit2WithTheBound) {
  const std::string out = bagtest::scratchDir() + "/bad_mount.bag";
  struct Case {
    std::string flags, expect;
  };
  const Case cases[] = {{"--preset robot --mount-height-m 3", "(0.05, 3) m"},
                        {"--preset robot --mount-height-m 0.05", "(0.05, 3) m"},
                        {"--preset robot --mount-pitch-deg 0", "(0, 180) deg"},
                        {"--preset robot --mount-pitch-deg 180", "(0, 180) deg"},
                        {"--preset robot --mount-roll-deg -180", "(-180, 180]"},
                        {"--mount-height-m 1.2", "needs --preset robot"}};
  for (const Case& c : cases) {
    const bagtest::CommandResult r =
        bagtest::runCommand(bagtest::padepth() + " synth-bag " + c.flags + " --seconds 1 --out " + out);
    EXPECT_EQ(r.exit_code, 2) << c.flags << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.flags << ": " << r.output;
  }
  // Within the bounds but taller than the room: a clear error naming the ceiling.
  const bagtest::CommandResult r = bagtest::runCommand(
      bagtest::padepth() + " synth-bag --preset robot --mount-height-m 2.9 --seconds 1 --seed 0 --out " + out);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ceiling"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace pose_aware_depth
