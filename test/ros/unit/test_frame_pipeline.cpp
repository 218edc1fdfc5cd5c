// The nodelet's per-frame pipeline without ROS communication: a tf2::BufferCore fed by hand, the
// core generator's frames, trajectories and IMU simulation, and the tiny untrained test models.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tf2/buffer_core.h>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "ros_test_support.h"

namespace pose_aware_depth {
namespace {

using test::kDeg;
using test::modelPath;

const ros::Time kT0(1000, 0);

FramePipelineConfig configFor(const std::string& model, PoseSourceKind source) {
  FramePipelineConfig c;
  c.model_path = modelPath(model);
  c.pose.source = source;
  c.pose.height_source = parseHeightSource("", source);
  c.pose.imu_wait_s = 0.0;  // offline: all IMU data is there before the frame
  c.pose.tf_timeout_s = 0.0;
  return c;
}

FrameInput inputOf(const test::SyntheticFrame& f, const CameraIntrinsics& k) {
  FrameInput in;
  in.rgb = f.rgb;
  in.intrinsics = k;
  in.stamp = kT0 + ros::Duration(f.t);
  in.frame_id = test::kOptical;
  return in;
}

void addStatic(tf2::BufferCore* buf) {
  for (const auto& t : test::staticTf()) buf->setTransform(t, "test", true);
}

void addDynamic(tf2::BufferCore* buf, const test::SyntheticFrame& f) {
  for (const auto& t : test::dynamicTf(f, kT0 + ros::Duration(f.t))) buf->setTransform(t, "test", false);
}

int countFinite(const cv::Mat& m) {
  int n = 0;
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) n += std::isfinite(m.at<float>(v, u)) ? 1 : 0;
  return n;
}

class FramePipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { camera_ = new test::SyntheticCamera("interiornet", false, 64, 48, 12.0); }
  static void TearDownTestSuite() {
    delete camera_;
    camera_ = nullptr;
  }
  static test::SyntheticCamera* camera_;
};
test::SyntheticCamera* FramePipelineTest::camera_ = nullptr;

// tf path: pitch, roll and height from odom / base_footprint at the image stamp equal the
// trajectory's. Measured max error 4e-16 rad / 2e-16 m (rounding only); bound 1e-9.
TEST_F(FramePipelineTest, TfPoseIsTheTruePoseAndOutputsAreConsistent) {
  tf2::BufferCore buf(ros::Duration(100.0));
  addStatic(&buf);
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kTf));
  EXPECT_TRUE(pipe.usesPose());
  EXPECT_TRUE(pipe.needsTf());
  EXPECT_FALSE(pipe.needsImu());
  const BufferCoreLookup lookup(buf);
  const CameraIntrinsics& k = camera_->intrinsics();
  double worst_angle = 0.0, worst_height = 0.0;
  for (double t : {0.5, 2.0, 4.25, 7.5, 11.0}) {
    const test::SyntheticFrame f = camera_->frame(t);
    addDynamic(&buf, f);
    const FrameResult r = pipe.process(inputOf(f, k), &lookup, true);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth) << r.pose_status;
    EXPECT_TRUE(r.issue.empty()) << r.issue.what;
    worst_angle = std::max({worst_angle, std::abs(r.prior.pitch - f.truth.pitch), test::angleDiff(r.prior.roll, f.truth.roll)});
    worst_height = std::max(worst_height, std::abs(r.prior.height - f.truth.height));
    EXPECT_EQ(r.prior.source, PriorSource::kTf);
    EXPECT_EQ(r.prior.height_source, PriorSource::kTf);
    EXPECT_EQ(r.prior.age_s, 0.0);
    EXPECT_FALSE(r.prior.stale);
    EXPECT_FALSE(r.prior.outside_room);
    // Depth at the input resolution, 32FC1, every pixel valid (same aspect: no crop) and in range.
    ASSERT_EQ(r.depth.type(), CV_32FC1);
    ASSERT_EQ(r.depth.cols, 64);
    ASSERT_EQ(r.depth.rows, 48);
    EXPECT_EQ(countFinite(r.depth), 64 * 48);
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(r.depth, &lo, &hi);
    EXPECT_GE(lo, 1.0 - 1e-5);
    EXPECT_LE(hi, 10.0 + 1e-5);
    EXPECT_EQ(r.intrinsics.fx, k.fx);
    EXPECT_EQ(r.intrinsics.cx, k.cx);
    EXPECT_EQ(r.intrinsics.width, 64);
    // The CPP map at the published resolution is the core's definition for the prior used.
    ASSERT_EQ(r.cpp_map.type(), CV_32FC1);
    ASSERT_EQ(r.cpp_map.size(), r.depth.size());
    CppEncoderOptions o;
    o.ceiling_m = 3.0;
    const CameraPose used{r.prior.pitch, r.prior.roll, r.prior.height};
    double worst_cpp = 0.0;
    for (int v = 0; v < 48; v += 5)
      for (int u = 0; u < 64; u += 7)
        worst_cpp = std::max(worst_cpp, std::abs(r.cpp_map.at<float>(v, u) - cppReferenceValue(k, o, used, u, v)));
    EXPECT_LT(worst_cpp, 1e-6);  // float output of the encoder: ~2.4e-7 (cpp_encoder.h)
  }
  RecordProperty("worst_angle_rad", std::to_string(worst_angle * 1e15) + "e-15");
  RecordProperty("worst_height_m", std::to_string(worst_height * 1e15) + "e-15");
  EXPECT_LT(worst_angle, 1e-9);
  EXPECT_LT(worst_height, 1e-9);
}

// Without a CPP subscriber nothing is encoded for publication.
TEST_F(FramePipelineTest, CppMapOnlyWhenAskedFor) {
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kFixed));
  const FrameResult r = pipe.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_TRUE(r.cpp_map.empty());
  EXPECT_EQ(r.cpp_ms, 0.0);
}

// IMU with orientation: gravity from Imu.orientation through the camera <- imu rotation from tf (a
// non-trivial mounting). Frames at IMU sample stamps; measured max error 2e-16 rad; bound 1e-9.
TEST_F(FramePipelineTest, ImuOrientationPathIsExactThroughTheMounting) {
  tf2::BufferCore buf(ros::Duration(100.0));
  addStatic(&buf);
  const BufferCoreLookup lookup(buf);
  FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kImu);
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose.fixed.height = 1.33;
  FramePipeline pipe(c);
  EXPECT_TRUE(pipe.needsImu());
  ImuParams ip;
  ip.R_cam_imu = test::opticalFromImu();
  const std::vector<ImuSample> imu = camera_->imu(ip);
  std::size_t next = 0;
  double worst = 0.0;
  for (int j = 1; j <= 10; ++j) {
    const double t = 0.8 * j;
    while (next < imu.size() && imu[next].stamp_s <= t + 1e-9) {
      const sensor_msgs::Imu m = test::imuMsg(imu[next], kT0, true);
      pipe.addImu(ros_conv::imuFromMsg(m), m.header.frame_id);
      ++next;
    }
    const test::SyntheticFrame f = camera_->frame(t);
    const FrameResult r = pipe.process(inputOf(f, camera_->intrinsics()), &lookup, false);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth) << r.pose_status;
    EXPECT_EQ(r.prior.source, PriorSource::kImu);
    EXPECT_EQ(r.prior.height_source, PriorSource::kFixed);
    EXPECT_EQ(r.prior.height, 1.33);
    EXPECT_LT(r.prior.age_s, 1e-6);
    worst = std::max({worst, std::abs(r.prior.pitch - f.truth.pitch), test::angleDiff(r.prior.roll, f.truth.roll)});
  }
  RecordProperty("orientation_path_max_error_rad", std::to_string(worst * 1e15) + "e-15");
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(pipe.imuStatus().used_orientation, pipe.imuStatus().accepted);
}

// Swaying hand-held camera, IMU without orientation (noise + bias): the core's complementary filter,
// with nothing added by the pipeline (it equals the core estimator fed the same samples to 1e-12).
// The error is the motion's: this trajectory (scannet walk, sway 4 / 3 deg at 0.8 Hz, bob 3 cm) has
// horizontal accelerations of 0.3 m/s^2 rms, 0.9 m/s^2 peak, which an accelerometer cannot tell from
// tilt over the 1.5 s time constant. Measured over [3, 12] s at 5 Hz frames: max 3.67 deg (noise-free
// sensor 3.44 deg; without the extra sway 2.8-3.0 deg). Bound 5 deg.
TEST(FramePipelineImu, SwayingCameraFilterPathWithinMeasuredBound) {
  const test::SyntheticCamera cam("scannet", true, 64, 48, 12.0);
  tf2::BufferCore buf(ros::Duration(100.0));
  addStatic(&buf);
  const BufferCoreLookup lookup(buf);
  FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kImu);
  c.pose.height_source = HeightSourceKind::kFixed;
  FramePipeline pipe(c);
  ImuGravityEstimator direct(c.imu);
  direct.setCameraFromImu(test::opticalFromImu());
  ImuParams ip;
  ip.R_cam_imu = test::opticalFromImu();
  ip.accel_noise_sd = 0.05;
  ip.gyro_noise_sd = 0.003;
  ip.gyro_bias = Eigen::Vector3d(0.002, -0.001, 0.0015);
  ip.accel_bias = Eigen::Vector3d(0.02, 0.0, -0.02);
  const std::vector<ImuSample> imu = cam.imu(ip);
  std::size_t next = 0;
  double worst = 0.0, worst_vs_core = 0.0;
  int frames = 0;
  for (double t = 0.2; t <= 12.0; t += 0.2) {
    while (next < imu.size() && imu[next].stamp_s <= t + 0.01) {
      const sensor_msgs::Imu m = test::imuMsg(imu[next++], kT0, false);
      pipe.addImu(ros_conv::imuFromMsg(m), m.header.frame_id);
      direct.add(ros_conv::imuFromMsg(m));
    }
    if (t < 3.0) continue;
    const test::SyntheticFrame f = cam.frame(t, false);
    FrameInput in;
    in.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
    in.intrinsics = cam.intrinsics();
    in.stamp = kT0 + ros::Duration(t);
    in.frame_id = test::kOptical;
    const FrameResult r = pipe.process(in, &lookup, false);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth) << r.pose_status;
    worst = std::max({worst, std::abs(r.prior.pitch - f.truth.pitch), test::angleDiff(r.prior.roll, f.truth.roll)});
    CameraPose core;
    double age = 0.0;
    ASSERT_TRUE(direct.poseAt(in.stamp.toSec(), c.pose.fixed.height, &core, &age));
    worst_vs_core = std::max({worst_vs_core, std::abs(core.pitch - r.prior.pitch), std::abs(core.roll - r.prior.roll)});
    ++frames;
  }
  RecordProperty("imu_filter_max_error_deg", std::to_string(worst / kDeg));
  EXPECT_GT(frames, 40);
  EXPECT_LT(worst, 5.0 * kDeg) << worst / kDeg << " deg";
  EXPECT_LT(worst_vs_core, 1e-12);
  EXPECT_EQ(pipe.imuStatus().used_orientation, 0u);
}

TEST_F(FramePipelineTest, WaitingForPoseUntilTheFirstImuSample) {
  tf2::BufferCore buf;
  addStatic(&buf);
  const BufferCoreLookup lookup(buf);
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kImu));
  const FrameResult r = pipe.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), &lookup, true);
  EXPECT_EQ(r.outcome, FrameOutcome::kWaitingForPose);
  EXPECT_TRUE(r.depth.empty());
  EXPECT_EQ(r.issue.kind, "imu_no_data");
  EXPECT_NE(r.pose_status.find("waiting for pose"), std::string::npos) << r.pose_status;
}

TEST_F(FramePipelineTest, MissingImuMountingTfIsReported) {
  tf2::BufferCore buf;  // no static transforms at all
  const BufferCoreLookup lookup(buf);
  FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kImu);
  c.pose.height_source = HeightSourceKind::kFixed;
  FramePipeline pipe(c);
  ImuMeasurement s;
  s.stamp_s = (kT0 + ros::Duration(0.99)).toSec();
  s.linear_acceleration = Eigen::Vector3d(0.0, 0.0, 9.81);
  pipe.addImu(s, test::kImuFrame);
  const FrameResult r = pipe.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), &lookup, false);
  EXPECT_EQ(r.outcome, FrameOutcome::kWaitingForPose);
  EXPECT_EQ(r.issue.kind, "missing_tf_imu");
  EXPECT_NE(r.issue.what.find(std::string(test::kOptical) + " <- " + test::kImuFrame), std::string::npos) << r.issue.what;
  EXPECT_NE(r.issue.fix.find("tf_static"), std::string::npos);
}

// Staleness: tf exists only at t = 1 s. A frame at 1.5 s finds only that transform (age 0.5 s >
// max_pose_age 0.2 s) and follows on_stale_pose.
TEST_F(FramePipelineTest, StalePosePolicies) {
  const test::SyntheticFrame f1 = camera_->frame(1.0);
  const test::SyntheticFrame f2 = camera_->frame(1.5);
  for (StalePolicy policy : {StalePolicy::kSkip, StalePolicy::kLast, StalePolicy::kFixed}) {
    SCOPED_TRACE(stalePolicyName(policy));
    tf2::BufferCore buf(ros::Duration(100.0));
    addStatic(&buf);
    addDynamic(&buf, f1);
    const BufferCoreLookup lookup(buf);
    FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kTf);
    c.pose.on_stale = policy;
    c.pose.fixed = CameraPose{100.0 * kDeg, 3.0 * kDeg, 1.2};
    FramePipeline pipe(c);
    const FrameResult ok = pipe.process(inputOf(f1, camera_->intrinsics()), &lookup, false);
    ASSERT_EQ(ok.outcome, FrameOutcome::kDepth);
    EXPECT_FALSE(ok.prior.stale);
    const FrameResult r = pipe.process(inputOf(f2, camera_->intrinsics()), &lookup, false);
    EXPECT_TRUE(r.prior.stale);
    EXPECT_NEAR(r.prior.age_s, 0.5, 1e-9);
    switch (policy) {
      case StalePolicy::kSkip:
        EXPECT_EQ(r.outcome, FrameOutcome::kSkippedStale);
        EXPECT_TRUE(r.depth.empty());
        EXPECT_NE(r.pose_status.find("max_pose_age"), std::string::npos) << r.pose_status;
        break;
      case StalePolicy::kLast:
        ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
        EXPECT_EQ(r.prior.source, PriorSource::kTf);
        EXPECT_NEAR(r.prior.pitch, f1.truth.pitch, 1e-9);  // the pose of t = 1 s, not of 1.5 s
        EXPECT_NEAR(r.prior.height, f1.truth.height, 1e-9);
        break;
      case StalePolicy::kFixed:
        ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
        EXPECT_EQ(r.prior.source, PriorSource::kFixed);
        EXPECT_EQ(r.prior.height_source, PriorSource::kFixed);
        EXPECT_EQ(r.prior.pitch, 100.0 * kDeg);
        EXPECT_EQ(r.prior.height, 1.2);
        break;
    }
  }
}

// A frame whose optical frame tf does not know: reported (with tf2's reason) and, after an earlier
// success, handled as stale; before any success it is "waiting for pose".
TEST_F(FramePipelineTest, UnknownCameraFrameIsMissingTf) {
  tf2::BufferCore buf(ros::Duration(100.0));
  addStatic(&buf);
  const test::SyntheticFrame f = camera_->frame(2.0);
  addDynamic(&buf, f);
  const BufferCoreLookup lookup(buf);
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kTf));
  FrameInput in = inputOf(f, camera_->intrinsics());
  in.frame_id = "no_such_frame";
  FrameResult r = pipe.process(in, &lookup, false);
  EXPECT_EQ(r.outcome, FrameOutcome::kWaitingForPose);
  EXPECT_EQ(r.issue.kind, "missing_tf_gravity");
  EXPECT_NE(r.issue.what.find("odom <- no_such_frame"), std::string::npos) << r.issue.what;
  in.frame_id = test::kOptical;
  ASSERT_EQ(pipe.process(in, &lookup, false).outcome, FrameOutcome::kDepth);
  in.frame_id = "no_such_frame";
  r = pipe.process(in, &lookup, false);
  EXPECT_EQ(r.outcome, FrameOutcome::kSkippedStale);
  EXPECT_EQ(r.issue.kind, "missing_tf_gravity");
}

TEST_F(FramePipelineTest, RgbOnlyModelRunsWithoutAPose) {
  FramePipeline pipe(configFor("tiny_none.pt", PoseSourceKind::kImu));  // no IMU data at all
  EXPECT_FALSE(pipe.usesPose());
  EXPECT_FALSE(pipe.needsImu());
  EXPECT_FALSE(pipe.needsTf());
  const FrameResult r = pipe.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), nullptr, true);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_EQ(r.prior.source, PriorSource::kNone);
  EXPECT_TRUE(std::isnan(r.prior.pitch));
  EXPECT_TRUE(r.cpp_map.empty());
  EXPECT_EQ(countFinite(r.depth), 64 * 48);
}

// ceiling_height override: a model whose contract says C = 3 run with C = 2.5 must equal the same
// weights with C = 2.5 in the contract (made with one seed): the override only changes the encoder's C,
// so both run the very same steps and agree exactly.
TEST_F(FramePipelineTest, CeilingOverrideEqualsAModelWithThatCeiling) {
  FramePipelineConfig over = configFor("tiny_cpp.pt", PoseSourceKind::kFixed);
  over.ceiling_m = 2.5;
  over.pose.fixed = CameraPose{80.0 * kDeg, 4.0 * kDeg, 1.4};
  FramePipeline a(over);
  EXPECT_TRUE(a.ceilingOverridden());
  EXPECT_EQ(a.ceiling(), 2.5);
  FramePipelineConfig native = over;
  native.model_path = modelPath("tiny_cpp_c25.pt");
  native.ceiling_m = std::numeric_limits<double>::quiet_NaN();
  FramePipeline b(native);
  EXPECT_FALSE(b.ceilingOverridden());
  for (OutputResolution res : {OutputResolution::kInput, OutputResolution::kModel}) {
    FramePipelineConfig oa = over, ob = native;
    oa.output_resolution = ob.output_resolution = res;
    FramePipeline pa(oa), pb(ob);
    const FrameInput in = inputOf(camera_->frame(3.0), camera_->intrinsics());
    const FrameResult ra = pa.process(in, nullptr, true), rb = pb.process(in, nullptr, true);
    ASSERT_EQ(ra.depth.size(), rb.depth.size());
    double mx = 0.0;
    cv::minMaxLoc(cv::abs(ra.depth - rb.depth), nullptr, &mx);
    RecordProperty(res == OutputResolution::kInput ? "override_diff_input_m" : "override_diff_model_m", std::to_string(mx));
    EXPECT_EQ(mx, 0.0);
    cv::minMaxLoc(cv::abs(ra.cpp_map - rb.cpp_map), nullptr, &mx);
    EXPECT_EQ(mx, 0.0);
    EXPECT_EQ(ra.intrinsics.fx, rb.intrinsics.fx);
  }
  // Overriding with the contract's own value is no override.
  over.ceiling_m = 3.0;
  EXPECT_FALSE(FramePipeline(over).ceilingOverridden());
  // A model with another depth range takes the override too (its own contract de-normalises), and
  // the override reaches its input: the depth differs from the same model at the contract's C.
  over.ceiling_m = 2.5;
  over.model_path = modelPath("tiny_range.pt");
  FramePipeline ranged(over);
  EXPECT_TRUE(ranged.ceilingOverridden());
  FramePipelineConfig plain = over;
  plain.ceiling_m = std::numeric_limits<double>::quiet_NaN();
  FramePipeline unranged(plain);
  const FrameInput in = inputOf(camera_->frame(3.0), camera_->intrinsics());
  const FrameResult r1 = ranged.process(in, nullptr, false), r2 = unranged.process(in, nullptr, false);
  ASSERT_EQ(r1.outcome, FrameOutcome::kDepth);
  ASSERT_EQ(r2.outcome, FrameOutcome::kDepth);
  EXPECT_EQ(countFinite(r1.depth), countFinite(r2.depth));
  double mx = 0.0;
  cv::minMaxLoc(cv::abs(r1.depth - r2.depth), nullptr, &mx);
  EXPECT_GT(mx, 1e-4);
}

TEST_F(FramePipelineTest, ModelResolutionUsesTheModelIntrinsics) {
  FramePipelineConfig c = configFor("tiny_clip.pt", PoseSourceKind::kFixed);
  c.output_resolution = OutputResolution::kModel;
  FramePipeline pipe(c);
  const FrameResult r = pipe.process(inputOf(camera_->frame(2.0), camera_->intrinsics()), nullptr, true);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_EQ(r.depth.cols, 32);
  EXPECT_EQ(r.depth.rows, 24);
  ModelInputSpec spec;
  spec.width = 32;
  spec.height = 24;
  const CameraIntrinsics m = modelGeometry(camera_->intrinsics(), spec).model;
  EXPECT_EQ(r.intrinsics.fx, m.fx);
  EXPECT_EQ(r.intrinsics.cx, m.cx);
  EXPECT_EQ(r.intrinsics.cy, m.cy);
  EXPECT_EQ(r.intrinsics.width, 32);
  // A clip model publishes the CPP-Clip map, at the model's intrinsics.
  CppEncoderOptions o;
  o.variant = CppVariant::kClip;
  const CameraPose used{r.prior.pitch, r.prior.roll, r.prior.height};
  ASSERT_EQ(r.cpp_map.cols, 32);
  EXPECT_NEAR(r.cpp_map.at<float>(20, 5), cppReferenceValue(m, o, used, 5, 20), 1e-6);
  EXPECT_NEAR(r.cpp_map.at<float>(2, 30), cppReferenceValue(m, o, used, 30, 2), 1e-6);
}

// A 16:9 image into a 4:3 model: centre crop 48x36 of 64x36, columns outside it NaN.
TEST_F(FramePipelineTest, WiderImageIsCentreCroppedWithNaNOutside) {
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kFixed));
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 36, 58.0);
  FrameInput in;
  in.rgb = cv::Mat(36, 64, CV_8UC3, cv::Scalar(120, 80, 40));
  in.intrinsics = k;
  in.stamp = kT0;
  in.frame_id = test::kOptical;
  const FrameResult r = pipe.process(in, nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  ASSERT_EQ(r.depth.cols, 64);
  ASSERT_EQ(r.depth.rows, 36);
  EXPECT_EQ(countFinite(r.depth), 48 * 36);
  for (int v = 0; v < 36; ++v) {
    EXPECT_TRUE(std::isnan(r.depth.at<float>(v, 0)));
    EXPECT_TRUE(std::isnan(r.depth.at<float>(v, 7)));
    EXPECT_TRUE(std::isfinite(r.depth.at<float>(v, 8)));
    EXPECT_TRUE(std::isfinite(r.depth.at<float>(v, 55)));
    EXPECT_TRUE(std::isnan(r.depth.at<float>(v, 56)));
  }
}

TEST_F(FramePipelineTest, SizeChangeIsFlaggedAndHandled) {
  FramePipeline pipe(configFor("tiny_cpp.pt", PoseSourceKind::kFixed));
  FrameInput in;
  in.stamp = kT0;
  in.frame_id = test::kOptical;
  const int sizes[][2] = {{64, 48}, {64, 48}, {80, 60}, {80, 60}, {64, 48}};
  const bool changed[] = {false, false, true, false, true};
  for (int i = 0; i < 5; ++i) {
    in.intrinsics = CameraIntrinsics::centred(sizes[i][0], sizes[i][1], 0.9 * sizes[i][0]);
    in.rgb = cv::Mat(sizes[i][1], sizes[i][0], CV_8UC3, cv::Scalar(50, 100, 150));
    const FrameResult r = pipe.process(in, nullptr, true);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
    EXPECT_EQ(r.size_changed, changed[i]) << i;
    EXPECT_EQ(r.depth.cols, sizes[i][0]);
    EXPECT_EQ(r.cpp_map.cols, sizes[i][0]);
    EXPECT_EQ(countFinite(r.depth), sizes[i][0] * sizes[i][1]);
  }
}

TEST_F(FramePipelineTest, PredictedPoseFromTheRegressor) {
  FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kPredicted);
  c.pose_model_path = modelPath("pose.pt");
  FramePipeline pipe(c);
  EXPECT_FALSE(pipe.needsTf());
  const FrameResult r = pipe.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_EQ(r.prior.source, PriorSource::kPredicted);
  EXPECT_EQ(r.prior.height_source, PriorSource::kPredicted);
  EXPECT_TRUE(std::isfinite(r.prior.pitch) && std::isfinite(r.prior.roll) && std::isfinite(r.prior.height));
  EXPECT_GE(r.prior.pitch, 0.0);
  EXPECT_LE(r.prior.pitch, M_PI);
  // predicted angles with a fixed height
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose.fixed.height = 1.7;
  FramePipeline fixed_h(c);
  const FrameResult rf = fixed_h.process(inputOf(camera_->frame(1.0), camera_->intrinsics()), nullptr, false);
  EXPECT_EQ(rf.prior.height, 1.7);
  EXPECT_EQ(rf.prior.height_source, PriorSource::kFixed);
  EXPECT_EQ(rf.prior.pitch, r.prior.pitch);
  // without a pose model
  c.pose_model_path.clear();
  try {
    FramePipeline p(c);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose_model_path"), std::string::npos);
  }
}

TEST(FramePipelineErrors, BadModelsNameThePathAndTheReason) {
  struct Case {
    std::string file, reason;
  };
  for (const Case& c : {Case{"does_not_exist.pt", "does_not_exist.pt"}, Case{"corrupt.pt", "corrupt.pt"},
                        Case{"no_contract.pt", "contract"}, Case{"pose.pt", "pose model"}}) {
    FramePipelineConfig cfg = configFor(c.file, PoseSourceKind::kFixed);
    try {
      FramePipeline p(cfg);
      FAIL() << c.file;
    } catch (const ModelLoadError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(cfg.model_path), std::string::npos) << what;
      EXPECT_NE(what.find(c.reason), std::string::npos) << what;
    }
  }
  // A bad pose model is a ModelLoadError too.
  FramePipelineConfig cfg = configFor("tiny_cpp.pt", PoseSourceKind::kPredicted);
  cfg.pose_model_path = modelPath("corrupt.pt");
  EXPECT_THROW(FramePipeline p(cfg), ModelLoadError);
}

TEST(FramePipelineErrors, ParametersAreParsedAndChecked) {
  EXPECT_EQ(parsePoseSource("tf"), PoseSourceKind::kTf);
  EXPECT_EQ(parseHeightSource("", PoseSourceKind::kImu), HeightSourceKind::kTf);
  EXPECT_EQ(parseHeightSource("auto", PoseSourceKind::kFixed), HeightSourceKind::kFixed);
  EXPECT_EQ(parseHeightSource("", PoseSourceKind::kPredicted), HeightSourceKind::kPredicted);
  EXPECT_EQ(parseStalePolicy("last"), StalePolicy::kLast);
  EXPECT_EQ(parseOutputResolution("model"), OutputResolution::kModel);
  auto expectMessage = [](auto fn, const std::string& needle) {
    try {
      fn();
      ADD_FAILURE() << "no exception, expected " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectMessage([] { parsePoseSource("gps"); }, "pose_source 'gps' is not one of imu, tf, fixed, predicted");
  expectMessage([] { parseHeightSource("sonar", PoseSourceKind::kImu); }, "height_source 'sonar'");
  expectMessage([] { parseStalePolicy("wait"); }, "on_stale_pose 'wait'");
  expectMessage([] { parseOutputResolution("half"); }, "output_resolution 'half'");
  PosePolicy p;
  p.height_source = HeightSourceKind::kPredicted;
  expectMessage([&] { p.validate(); }, "height_source predicted needs pose_source predicted");
  p = PosePolicy();
  p.max_pose_age_s = 0.0;
  expectMessage([&] { p.validate(); }, "max_pose_age");
  p = PosePolicy();
  p.fixed.pitch = 200.0 * kDeg;
  expectMessage([&] { p.validate(); }, "fixed_pitch_deg");
  p = PosePolicy();
  p.source = PoseSourceKind::kTf;
  p.gravity_frame.clear();
  expectMessage([&] { p.validate(); }, "gravity_frame");
  p = PosePolicy();
  p.tf_timeout_s = -1.0;
  expectMessage([&] { p.validate(); }, "tf_timeout");
  // IMU filter constants are checked by the core estimator.
  FramePipelineConfig c = configFor("tiny_cpp.pt", PoseSourceKind::kImu);
  c.imu.time_constant_s = -1.0;
  EXPECT_THROW(FramePipeline x(c), InputError);
}

}  // namespace
}  // namespace pose_aware_depth

namespace pose_aware_depth {
namespace {

FramePipelineConfig floorConfig(const std::string& align) {
  FramePipelineConfig c = configFor("floor_relative.pt", PoseSourceKind::kFixed);
  c.pose.fixed.pitch = 70 * kDeg;
  c.pose.fixed.roll = 0.0;
  c.pose.fixed.height = 1.2;
  c.align = align;
  c.align_smoothing_s = 1.0;
  return c;
}

// A relative inverse-depth model (3 x floor disparity + 0.1, 2 % noise per pixel and frame) seen by a
// static camera whose fixed prior matches it: the pipeline aligns it to metres, the filtered scale is
// steady, and the prior is looked up although the model takes no pose.
TEST(FramePipelineAlign, RelativeModelIsAlignedAndSteady) {
  FramePipeline pipe(floorConfig("auto"));
  EXPECT_FALSE(pipe.usesPose());
  EXPECT_TRUE(pipe.aligning());
  EXPECT_TRUE(pipe.needsPrior());
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  FrameInput in;
  in.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
  in.intrinsics = k;
  in.frame_id = test::kOptical;
  std::vector<double> scales;
  FrameResult r;
  for (int i = 0; i < 50; ++i) {
    in.stamp = kT0 + ros::Duration(0.1 * i);
    r = pipe.process(in, nullptr, false);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
    ASSERT_TRUE(r.align.active);
    ASSERT_TRUE(r.align.fitted) << r.align.reason;
    if (i >= 20) scales.push_back(r.align.scale);
  }
  double mean = 0, var = 0;
  for (double s : scales) mean += s / scales.size();
  for (double s : scales) var += (s - mean) * (s - mean) / scales.size();
  // 1 / z = (raw - 0.1) / 3: scale 1/3. Measured: 3 x mean 0.9999, std/mean 0.03 %; bounds 3 % and 1 %.
  EXPECT_NEAR(mean * 3.0, 1.0, 0.03);
  EXPECT_LT(std::sqrt(var) / mean, 0.01);
  EXPECT_GT(r.align.support, 0);
  EXPECT_TRUE(std::isfinite(r.align.residual_m));
  // Floor pixels come out at the floor's depth h / s. With roll 0 the floor's z-depth is the same
  // along an image row, so the bottom row's median is compared: one pixel carries the model's 2 %
  // noise, and its draw depends on how much of LibTorch's random stream earlier tests used (a single
  // pixel was 6.4 % off in one full-suite run against the 5 % bound).
  const double s = std::sin(70 * kDeg) * (47 - 23.5) / 50.0 + std::cos(70 * kDeg);
  std::vector<float> row;
  for (int u = 0; u < r.depth.cols; ++u) {
    if (std::isfinite(r.depth.at<float>(47, u))) row.push_back(r.depth.at<float>(47, u));
  }
  ASSERT_GE(row.size(), 32u);
  std::nth_element(row.begin(), row.begin() + row.size() / 2, row.end());
  EXPECT_NEAR(row[row.size() / 2], 1.2 / s, 0.05 * 1.2 / s);
  EXPECT_EQ(r.prior.source, PriorSource::kFixed);
}

// The error a configuration is refused with at start ("" when it starts).
std::string startError(const FramePipelineConfig& c) {
  try {
    FramePipeline pipe(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FramePipelineAlign, BadAlignSettingsAreRefusedAtStart) {
  const std::string none = startError(floorConfig("none"));  // a relative model with align none
  EXPECT_NE(none.find("no metric scale"), std::string::npos) << none;
  EXPECT_THROW(FramePipeline{floorConfig("sideways")}, InputError);
  FramePipelineConfig c = floorConfig("floor");
  c.align_smoothing_s = -1.0;
  EXPECT_THROW(FramePipeline{c}, InputError);
  // A metric model: auto does not align; floor does (a correction factor).
  FramePipelineConfig m = configFor("tiny_none.pt", PoseSourceKind::kFixed);
  EXPECT_FALSE(FramePipeline{m}.aligning());
  m.align = "floor";
  FramePipeline aligned(m);
  EXPECT_TRUE(aligned.aligning());
  EXPECT_TRUE(aligned.needsPrior());
}

// Static camera, the same relative model: frame-to-frame change of the scale used, low-pass against
// median pooling (alignment_filter.h).
TEST(FramePipelineAlign, StaticScaleIsStableWithEitherPooling) {
  for (const std::string pooling : {"lowpass", "median"}) {
    FramePipelineConfig c = floorConfig("floor");
    c.align_pooling = pooling;
    FramePipeline pipe(c);
    FrameInput in;
    in.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
    in.intrinsics = CameraIntrinsics::centred(64, 48, 50.0);
    in.frame_id = test::kOptical;
    std::vector<double> steps;
    double last = std::nan("");
    for (int i = 0; i < 60; ++i) {
      in.stamp = kT0 + ros::Duration(0.1 * i);
      const FrameResult r = pipe.process(in, nullptr, false);
      ASSERT_TRUE(r.align.fitted) << pooling << ": " << r.align.reason;
      if (i >= 30) steps.push_back(std::abs(std::log(r.align.scale / last)));
      last = r.align.scale;
    }
    std::sort(steps.begin(), steps.end());
    const double median = steps[steps.size() / 2];
    std::cout << pooling << ": median |d ln scale| " << median << "\n";
    // Measured over two runs: lowpass 1.1e-4 and 2.0e-4, median 5.2e-5 and 1.4e-6 (the same image each
    // frame: what moves is the fit's own sampling, which the median hides better). Bound 1e-3, ten
    // times below the target's 1 %.
    EXPECT_LT(median, 1e-3) << pooling;
  }
  FramePipelineConfig bad = floorConfig("floor");
  bad.align_pooling = "mean";
  EXPECT_THROW(FramePipeline{bad}, InputError);
}

// floor_scale: metric models only; a strong fit corrects the scale, a weak or implausible one keeps the
// model's own (never NaN). floor_metric.pt is the floor of a camera at height 1.2 m (with a table top
// and a wall): a prior 1.3 x higher asks for a correction of 1.3, one 2.5 x higher is out of range.
TEST(FramePipelineAlign, FloorScaleCorrectsStrongFitsOnlyAndOnlyMetricModels) {
  const std::string e = startError(floorConfig("floor_scale"));  // a relative model
  EXPECT_NE(e.find("metric_depth models only"), std::string::npos) << e;
  EXPECT_NE(e.find("relative_depth, relative_inverse_depth"), std::string::npos) << e;
  FramePipeline relative(floorConfig("auto"));
  EXPECT_THROW(relative.setAlign("floor_scale"), InputError);
  auto run = [](double height_factor, const std::string& pooling) {
    FramePipelineConfig c = configFor("floor_metric.pt", PoseSourceKind::kFixed);
    c.pose.fixed.pitch = 70 * kDeg;
    c.pose.fixed.roll = 0.0;
    c.pose.fixed.height = 1.2 * height_factor;
    c.align = "floor_scale";
    c.align_pooling = pooling;
    FramePipeline pipe(c);
    EXPECT_TRUE(pipe.aligning());
    FrameInput in;
    in.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
    in.intrinsics = CameraIntrinsics::centred(64, 48, 50.0);
    in.frame_id = test::kOptical;
    FrameResult r;
    for (int i = 0; i < 10; ++i) {
      in.stamp = kT0 + ros::Duration(0.1 * i);
      r = pipe.process(in, nullptr, false);
      EXPECT_EQ(r.outcome, FrameOutcome::kDepth);
    }
    return r;
  };
  for (const std::string pooling : {"lowpass", "median"}) {
    FrameResult r = run(1.0, pooling);
    EXPECT_EQ(r.align.floor_scale, "applied") << r.align.reason;
    std::cout << pooling << ": floor_scale at the true height " << r.align.scale;
    // Measured: 1.0001 (lowpass) and 1.0002 (median) at the true height, 1.2999 and 1.2993 at 1.3 x
    // it; margins 0.01 (the fit's band is 8 %, its refinement lands well inside).
    EXPECT_NEAR(r.align.scale, 1.0, 0.01) << pooling;
    r = run(1.3, pooling);
    std::cout << ", at 1.3 x the height " << r.align.scale << "\n";
    EXPECT_EQ(r.align.floor_scale, "applied") << r.align.reason;
    EXPECT_NEAR(r.align.scale, 1.3, 0.013) << pooling;
    r = run(2.5, pooling);
    EXPECT_EQ(r.align.floor_scale, "out_of_range") << r.align.reason;
    EXPECT_FALSE(r.align.fitted);
    EXPECT_DOUBLE_EQ(r.align.scale, 1.0);
    EXPECT_NE(r.align.reason.find("model's own scale"), std::string::npos) << r.align.reason;
    EXPECT_GT(cv::countNonZero(r.depth == r.depth), 0);  // depth kept, not NaN
  }
}

// floor_scale_min_support: the guard's share of the image that must support a fit. The fit at 1.3 x the
// height above is applied at the default 8 %; at 100 % no fit is strong enough and the model's own scale
// is kept, saying why; outside [0, 1] the pipeline refuses to start, naming the parameter. Changed
// while running (dynamic_reconfigure), it applies from the next frame; a bad value changes nothing.
TEST(FramePipelineAlign, FloorScaleMinSupportSetsTheGuard) {
  FramePipelineConfig c = configFor("floor_metric.pt", PoseSourceKind::kFixed);
  c.pose.fixed.pitch = 70 * kDeg;
  c.pose.fixed.roll = 0.0;
  c.pose.fixed.height = 1.2 * 1.3;
  c.align = "floor_scale";
  c.floor_scale_guard.min_support_fraction = 1.0;
  FramePipeline pipe(c);
  FrameInput in;
  in.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
  in.intrinsics = CameraIntrinsics::centred(64, 48, 50.0);
  in.frame_id = test::kOptical;
  in.stamp = kT0;
  const FrameResult r = pipe.process(in, nullptr, false);
  EXPECT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_EQ(r.align.floor_scale, "weak_support") << r.align.reason;
  EXPECT_DOUBLE_EQ(r.align.scale, 1.0);
  EXPECT_NE(r.align.reason.find("need 100 %"), std::string::npos) << r.align.reason;
  pipe.setFloorScaleMinSupport(0.08);
  in.stamp = kT0 + ros::Duration(0.1);
  const FrameResult live = pipe.process(in, nullptr, false);
  EXPECT_EQ(live.align.floor_scale, "applied") << live.align.reason;
  EXPECT_NEAR(live.align.scale, 1.3, 0.013);
  for (const double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(pipe.setFloorScaleMinSupport(bad), InputError) << bad;
  }
  EXPECT_DOUBLE_EQ(pipe.floorScaleMinSupport(), 0.08);
  for (const double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    c.floor_scale_guard.min_support_fraction = bad;
    try {
      FramePipeline p(c);
      ADD_FAILURE() << "floor_scale_min_support " << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("floor_scale_min_support"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be in [0, 1]"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pose_aware_depth
