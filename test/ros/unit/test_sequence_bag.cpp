// Sequence bags from the generator (sequence_bag.h, `padepth synth-bag`): every topic and stamp present
// and consistent, tf chain vs the rendered poses, the IMU's gravity against the tf chain, CLI errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "bag_test_support.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/sensor_sequence.h"
#include "pose_aware_depth/core/synth/trajectory.h"

namespace pose_aware_depth {
namespace {

namespace sb = sequence_bag;
using bagtest::sharedBag;

constexpr double kDeg = M_PI / 180.0;

struct BagContents {
  std::map<std::string, std::string> types;
  std::map<std::string, std::vector<ros::Time>> stamps;  // header stamps per topic, in bag order
  std::map<std::string, std::vector<ros::Time>> bag_times;
  std::vector<sensor_msgs::Imu::ConstPtr> imu;
  std::vector<sensor_msgs::Image::ConstPtr> images, gts;
  std::vector<sensor_msgs::CameraInfo::ConstPtr> infos;
  std::vector<tf2_msgs::TFMessage::ConstPtr> tf, tf_static;
  std::string tf_static_latching;
};

BagContents readBag(const std::string& path) {
  BagContents c;
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  rosbag::View view(bag);
  for (const rosbag::ConnectionInfo* ci : view.getConnections()) c.types[ci->topic] = ci->datatype;
  for (const rosbag::MessageInstance& m : view) {
    const std::string& t = m.getTopic();
    c.bag_times[t].push_back(m.getTime());
    if (t == sb::kImuTopic) {
      c.imu.push_back(m.instantiate<sensor_msgs::Imu>());
      c.stamps[t].push_back(c.imu.back()->header.stamp);
    } else if (t == sb::kImageTopic) {
      c.images.push_back(m.instantiate<sensor_msgs::Image>());
      c.stamps[t].push_back(c.images.back()->header.stamp);
    } else if (t == sb::kDepthGtTopic) {
      c.gts.push_back(m.instantiate<sensor_msgs::Image>());
      c.stamps[t].push_back(c.gts.back()->header.stamp);
    } else if (t == sb::kInfoTopic) {
      c.infos.push_back(m.instantiate<sensor_msgs::CameraInfo>());
      c.stamps[t].push_back(c.infos.back()->header.stamp);
    } else if (t == sb::kTfTopic) {
      c.tf.push_back(m.instantiate<tf2_msgs::TFMessage>());
    } else if (t == sb::kTfStaticTopic) {
      c.tf_static.push_back(m.instantiate<tf2_msgs::TFMessage>());
      const auto h = m.getConnectionHeader();
      if (h && h->count("latching")) c.tf_static_latching = h->at("latching");
    }
  }
  return c;
}

void fillBuffer(const BagContents& c, tf2::BufferCore* buffer) {
  for (const auto& m : c.tf_static) {
    for (const auto& t : m->transforms) buffer->setTransform(t, "test", true);
  }
  for (const auto& m : c.tf) {
    for (const auto& t : m->transforms) buffer->setTransform(t, "test", false);
  }
}

TEST(SequenceBag, EveryTopicAndStampPresent) {
  const bagtest::SharedBag& s = sharedBag();
  const BagContents c = readBag(s.bag);
  EXPECT_EQ(c.types.at(sb::kImageTopic), "sensor_msgs/Image");
  EXPECT_EQ(c.types.at(sb::kInfoTopic), "sensor_msgs/CameraInfo");
  EXPECT_EQ(c.types.at(sb::kDepthGtTopic), "sensor_msgs/Image");
  EXPECT_EQ(c.types.at(sb::kImuTopic), "sensor_msgs/Imu");
  EXPECT_EQ(c.types.at(sb::kTfTopic), "tf2_msgs/TFMessage");
  EXPECT_EQ(c.types.at(sb::kTfStaticTopic), "tf2_msgs/TFMessage");
  EXPECT_EQ(c.types.size(), 6u);

  // 3 s at 15 Hz: stamps 1000 + k / 15, k = 0..44; every image has its camera_info and ground truth.
  ASSERT_EQ(c.images.size(), 45u);
  EXPECT_EQ(s.summary.frames, 45);
  EXPECT_EQ(c.stamps.at(sb::kInfoTopic), c.stamps.at(sb::kImageTopic));
  EXPECT_EQ(c.stamps.at(sb::kDepthGtTopic), c.stamps.at(sb::kImageTopic));
  for (std::size_t k = 0; k < c.images.size(); ++k) {
    EXPECT_NEAR(c.images[k]->header.stamp.toSec(), 1000.0 + k / 15.0, 1e-9) << k;
    EXPECT_EQ(c.images[k]->header.frame_id, sb::kOpticalFrame);
    EXPECT_EQ(c.gts[k]->header.frame_id, sb::kOpticalFrame);
    EXPECT_EQ(c.infos[k]->header.frame_id, sb::kOpticalFrame);
  }
  // Bag time = header stamp everywhere (rosbag play then replays the recorded timing).
  for (const auto& kv : c.stamps) EXPECT_EQ(kv.second, c.bag_times.at(kv.first)) << kv.first;

  // Image and ground-truth formats.
  const sensor_msgs::Image& img = *c.images.front();
  EXPECT_EQ(img.encoding, "rgb8");
  EXPECT_EQ(img.width, 160u);
  EXPECT_EQ(img.height, 120u);
  EXPECT_EQ(img.step, 480u);
  const sensor_msgs::Image& gt = *c.gts.front();
  EXPECT_EQ(gt.encoding, "32FC1");
  EXPECT_EQ(gt.step, 640u);
  std::size_t finite = 0, zero_or_negative = 0;
  for (const auto& g : c.gts) {
    const float* d = reinterpret_cast<const float*>(g->data.data());
    for (std::size_t i = 0; i < g->width * g->height; ++i) {
      if (std::isfinite(d[i])) {
        ++finite;
        zero_or_negative += d[i] <= 0.0f;
      }
    }
  }
  EXPECT_GT(finite, 45u * 160u * 120u * 9 / 10);  // a closed room: (nearly) every ray hits something
  EXPECT_EQ(zero_or_negative, 0u);                // invalid is NaN, never 0
  const sensor_msgs::CameraInfo& info = *c.infos.front();
  EXPECT_DOUBLE_EQ(info.K[0], 150.0);  // 300 * 160 / 320
  EXPECT_DOUBLE_EQ(info.K[2], 79.5);
  EXPECT_DOUBLE_EQ(info.K[5], 59.5);
  EXPECT_DOUBLE_EQ(info.P[0], 150.0);
  for (double d : info.D) EXPECT_EQ(d, 0.0);
  const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(info, 160, 120);
  EXPECT_TRUE(ci.problem.ok()) << ci.problem.what;

  // IMU: 200 Hz from 1000 s to 1003 s inclusive, in imu_link, no orientation, noise in the covariances.
  ASSERT_EQ(c.imu.size(), 601u);
  for (std::size_t i = 0; i < c.imu.size(); ++i) {
    EXPECT_NEAR(c.imu[i]->header.stamp.toSec(), 1000.0 + i * 0.005, 1e-9);
    EXPECT_EQ(c.imu[i]->header.frame_id, sb::kImuFrame);
    EXPECT_EQ(c.imu[i]->orientation_covariance[0], -1.0);
  }
  EXPECT_NEAR(c.imu[0]->linear_acceleration_covariance[0], 0.02 * 0.02, 1e-12);
  EXPECT_NEAR(c.imu[0]->angular_velocity_covariance[8], 0.003 * 0.003, 1e-12);

  // tf: at every image stamp and at 30 Hz (the 15 Hz stamps are a subset): 91 messages, two transforms each.
  ASSERT_EQ(c.tf.size(), 91u);
  EXPECT_EQ(s.summary.tf_messages, 91);
  std::set<ros::Time> tf_stamps;
  for (const auto& m : c.tf) {
    ASSERT_EQ(m->transforms.size(), 2u);
    EXPECT_EQ(m->transforms[0].header.frame_id, sb::kOdomFrame);
    EXPECT_EQ(m->transforms[0].child_frame_id, sb::kFootprintFrame);
    EXPECT_EQ(m->transforms[1].header.frame_id, sb::kFootprintFrame);
    EXPECT_EQ(m->transforms[1].child_frame_id, sb::kCameraLinkFrame);
    tf_stamps.insert(m->transforms[0].header.stamp);
  }
  for (const ros::Time& t : c.stamps.at(sb::kImageTopic)) EXPECT_TRUE(tf_stamps.count(t)) << t;
  ASSERT_EQ(c.tf_static.size(), 1u);
  EXPECT_EQ(c.tf_static_latching, "1");
  ASSERT_EQ(c.tf_static[0]->transforms.size(), 2u);
  EXPECT_EQ(c.tf_static[0]->transforms[0].child_frame_id, sb::kOpticalFrame);
  EXPECT_EQ(c.tf_static[0]->transforms[1].child_frame_id, sb::kImuFrame);

  // lz4 chunks (the chunk header names its compression).
  std::ifstream f(s.bag, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("compression=lz4"), std::string::npos);
  EXPECT_EQ(bytes.find("compression=none"), std::string::npos);
  EXPECT_EQ(s.summary.bytes, bytes.size());
}

TEST(SequenceBag, TfChainMatchesTheRenderedPoses) {
  const bagtest::SharedBag& s = sharedBag();
  const BagContents c = readBag(s.bag);
  tf2::BufferCore buffer(ros::Duration(60.0));
  fillBuffer(c, &buffer);
  const std::vector<FrameRecord> records = readFramesCsv(s.dataset + "/frames.csv");
  ASSERT_EQ(records.size(), c.images.size());
  double worst_angle = 0.0, worst_height = 0.0, worst_position = 0.0;
  for (std::size_t k = 0; k < records.size(); ++k) {
    const ros::Time t = c.images[k]->header.stamp;
    const Eigen::Isometry3d T_odom_cam = tf2::transformToEigen(buffer.lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t));
    const Eigen::Isometry3d T_fp_cam = tf2::transformToEigen(buffer.lookupTransform(sb::kFootprintFrame, sb::kOpticalFrame, t));
    const Eigen::Isometry3d T_odom_fp = tf2::transformToEigen(buffer.lookupTransform(sb::kOdomFrame, sb::kFootprintFrame, t));
    const Eigen::Isometry3d T_fp_link = tf2::transformToEigen(buffer.lookupTransform(sb::kFootprintFrame, sb::kCameraLinkFrame, t));
    // The rendered camera pose (frames.csv) is the tf chain's odom <- optical.
    worst_position = std::max(worst_position, (T_odom_cam.translation() - records[k].T_world_cam.translation()).norm());
    const CameraPose p = poseFromGravityAlignedTransforms(T_odom_cam.rotation(), T_fp_cam);
    worst_angle = std::max({worst_angle, std::abs(p.pitch - records[k].pose.pitch),
                            std::abs(std::remainder(p.roll - records[k].pose.roll, 2 * M_PI))});
    worst_height = std::max(worst_height, std::abs(p.height - records[k].pose.height));
    // base_footprint is level, on the floor, directly under camera_link.
    EXPECT_NEAR(T_odom_fp.translation().z(), 0.0, 1e-12);
    EXPECT_NEAR((T_odom_fp.rotation() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(T_fp_link.translation().head<2>().norm(), 0.0, 1e-9);
  }
  // Only double rounding through quaternions separates the two (measured ~1e-15).
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_angle, 1e-9);
  EXPECT_LT(worst_height, 1e-9);
  // Hand-held preset: looking down (pitch well below 90 deg) with some roll.
  EXPECT_LT(s.summary.max_pitch, 100 * kDeg);
  EXPECT_GT(s.summary.min_height, 0.9);
}

// The IMU must agree with the tf chain: the core estimator over the bag's IMU (camera <- imu from
// /tf_static) against gravity from tf (odom's -z in the optical frame) at every image stamp.
TEST(SequenceBag, ImuGravityAgreesWithTf) {
  const bagtest::SharedBag& s = sharedBag();
  const BagContents c = readBag(s.bag);
  tf2::BufferCore buffer(ros::Duration(60.0));
  fillBuffer(c, &buffer);
  const Eigen::Quaterniond q_cam_imu(
      tf2::transformToEigen(buffer.lookupTransform(sb::kOpticalFrame, sb::kImuFrame, ros::Time(0))).rotation());

  auto worstError = [&](const Eigen::Quaterniond& mounting, double* mean) {
    ImuGravityEstimator est;
    est.setCameraFromImu(mounting);
    for (const auto& m : c.imu) est.add(ros_conv::imuFromMsg(*m));
    double worst = 0.0, sum = 0.0;
    int n = 0;
    for (const auto& img : c.images) {
      const ros::Time t = img->header.stamp;
      if ((t - c.images.front()->header.stamp).toSec() < 1.0) continue;  // filter settling (tau 1.5 s)
      Eigen::Vector3d g_imu;
      double age = 0.0;
      EXPECT_TRUE(est.gravityAt(t.toSec(), &g_imu, &age));
      const Eigen::Matrix3d R = tf2::transformToEigen(buffer.lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t)).rotation();
      const Eigen::Vector3d g_tf = R.transpose() * Eigen::Vector3d(0, 0, -1);
      const double err = std::acos(std::min(1.0, g_imu.normalized().dot(g_tf)));
      worst = std::max(worst, err);
      sum += err;
      ++n;
    }
    *mean = sum / std::max(1, n);
    return worst;
  };
  double mean = 0.0, mean_identity = 0.0;
  const double worst = worstError(q_cam_imu, &mean);
  const double worst_identity = worstError(Eigen::Quaterniond::Identity(), &mean_identity);
  // Measured on this bag (hand-held, seed 7): worst 1.50 deg, mean 1.39 deg over the frames after the
  // first second. The same bag without noise and bias gives the same figures, so this is the
  // complementary filter trusting an accelerometer that also measures the hand-held motion (tau
  // 1.5 s), not a disagreement of the simulated IMU with tf. Bound 2.5 deg: a wrong mounting (or an IMU
  // simulated with another one) is off by tens of degrees, as the identity check below shows.
  RecordProperty("imu_vs_tf_worst_deg", std::to_string(worst / kDeg));
  RecordProperty("imu_vs_tf_mean_deg", std::to_string(mean / kDeg));
  EXPECT_LT(worst, 2.5 * kDeg) << "mean " << mean / kDeg << " deg";
  EXPECT_GT(mean_identity, 30.0 * kDeg);

  // Tighter and free of filter dynamics: the gyro integrated over each second equals the rotation the
  // tf chain shows over that second. Windows start every 0.2 s (every third image), where image and
  // IMU stamps coincide. Measured: worst 0.15 deg, what the 2.7e-3 rad/s gyro bias turns in 1 s
  // (without noise and bias: 3e-4 deg); a mounting error of a few degrees tilts the rotation axis
  // and shows as ~1 deg. Bound 0.3 deg.
  const Eigen::Matrix3d R_cam_imu = q_cam_imu.toRotationMatrix();
  double worst_gyro = 0.0;
  for (std::size_t k = 0; k + 15 < c.images.size(); k += 3) {
    const ros::Time t0 = c.images[k]->header.stamp, t1 = c.images[k + 15]->header.stamp;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    for (std::size_t i = 0; i + 1 < c.imu.size(); ++i) {
      const ros::Time a = c.imu[i]->header.stamp, b = c.imu[i + 1]->header.stamp;
      if (a < t0 || b > t1) continue;
      const auto& w0 = c.imu[i]->angular_velocity;
      const auto& w1 = c.imu[i + 1]->angular_velocity;
      const Eigen::Vector3d w = R_cam_imu * (0.5 * Eigen::Vector3d(w0.x + w1.x, w0.y + w1.y, w0.z + w1.z));
      const double dt = (b - a).toSec();
      if (w.norm() > 0) R = R * Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
    }
    const Eigen::Matrix3d R0 = tf2::transformToEigen(buffer.lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t0)).rotation();
    const Eigen::Matrix3d R1 = tf2::transformToEigen(buffer.lookupTransform(sb::kOdomFrame, sb::kOpticalFrame, t1)).rotation();
    const Eigen::Matrix3d R_tf = R0.transpose() * R1;
    worst_gyro = std::max(worst_gyro, Eigen::AngleAxisd(R_tf.transpose() * R).angle());
  }
  RecordProperty("gyro_vs_tf_worst_deg", std::to_string(worst_gyro / kDeg));
  EXPECT_LT(worst_gyro, 0.3 * kDeg);
}

TEST(SequenceBag, SameSeedSameBag) {
  SequenceBagParams p = sharedBag().params;
  p.seconds = 0.5;
  p.dataset_dir.clear();
  const std::string a = bagtest::scratchDir() + "/det_a.bag", b = bagtest::scratchDir() + "/det_b.bag";
  writeSequenceBag(p, a);
  p.threads = 1;  // the renderer is deterministic for any thread count
  writeSequenceBag(p, b);
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(fa)), std::istreambuf_iterator<char>());
  const std::string sb2((std::istreambuf_iterator<char>(fb)), std::istreambuf_iterator<char>());
  EXPECT_EQ(sa, sb2);
}

// --still: the camera stands at the planned trajectory's start for the whole sequence (a static stretch).
TEST(SequenceBag, StillHoldsTheStartPose) {
  SequenceBagParams p;
  p.preset = "scannet";
  p.seconds = 3.0;
  p.seed = 3;
  const SensorSequence moving(p);
  p.still = true;
  const SensorSequence still(p);
  const TrajectoryState s0 = moving.trajectory().at(0.0);
  double moved = 0;
  for (double t = 0.0; t <= 3.0; t += 0.5) {
    const TrajectoryState s = still.trajectory().at(t);
    EXPECT_LT((s.position - s0.position).norm(), 1e-9) << t;
    EXPECT_NEAR(s.pitch, s0.pitch, 1e-12) << t;
    EXPECT_NEAR(s.roll, s0.roll, 1e-12) << t;
    EXPECT_NEAR(s.yaw, s0.yaw, 1e-12) << t;
    EXPECT_LT(s.velocity.norm(), 1e-12) << t;
    moved = std::max(moved, (moving.trajectory().at(t).position - s0.position).norm());
  }
  EXPECT_GT(moved, 0.05);  // the same seed without --still walks
}

TEST(SequenceBag, BadParametersAreErrors) {
  struct Case {
    std::function<void(SequenceBagParams*)> set;
    std::string expect;
  };
  const Case cases[] = {{[](SequenceBagParams* p) { p->preset = "office"; }, "interiornet, scannet"},
                        {[](SequenceBagParams* p) { p->rate_hz = 0; }, "--rate"},
                        {[](SequenceBagParams* p) { p->seconds = -1; }, "--seconds"},
                        {[](SequenceBagParams* p) { p->width = 4; }, "--width"},
                        {[](SequenceBagParams* p) { p->imu_rate_hz = NAN; }, "--imu-rate"},
                        {[](SequenceBagParams* p) { p->start_stamp_s = 0; }, "--start-stamp"},
                        {[](SequenceBagParams* p) { p->gyro_noise_sd = -1; }, "--gyro-noise-sd"}};
  for (const Case& c : cases) {
    SequenceBagParams p;
    c.set(&p);
    try {
      p.validate();
      ADD_FAILURE() << "accepted: " << c.expect;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
  // The command line: bad flags exit 2, an unwritable output 1 (naming the path).
  const std::string out = bagtest::scratchDir() + "/bad.bag";
  bagtest::CommandResult r = bagtest::runCommand(bagtest::padepth() + " synth-bag --out " + out + " --accel-bias 1,2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("three"), std::string::npos) << r.output;
  r = bagtest::runCommand(bagtest::padepth() + " synth-bag --seconds 0.2 --out /nonexistent_dir/x.bag");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/nonexistent_dir/x.bag"), std::string::npos) << r.output;
}

TEST(SequenceBag, CommandLineWritesTheBag) {
  const std::string out = bagtest::scratchDir() + "/cli.bag";
  const bagtest::CommandResult r = bagtest::runCommand(bagtest::padepth() +
                                                       " synth-bag --preset interiornet --seconds 0.5 --rate 10 "
                                                       "--width 64 --height 48 --seed 3 --quiet --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("5 frames 64x48"), std::string::npos) << r.output;
  const BagContents c = readBag(out);
  EXPECT_EQ(c.images.size(), 5u);
  EXPECT_EQ(c.imu.size(), 101u);
}

}  // namespace
}  // namespace pose_aware_depth
