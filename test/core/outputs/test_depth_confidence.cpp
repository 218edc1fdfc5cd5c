// Depth confidence from the pose prior's floor, the depth range and a flipped prediction; blanking by
// min_confidence. Hand-made maps with known answers.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/depth_confidence.h"
#include "pose_aware_depth/core/base/error.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

using pad::test_support::floorDepth;
using pad::test_support::kDeg;

TEST(DepthConfidence, FloorRangeAndFlipFactors) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(40, 30, 35.0);
  pad::CameraPose pose;
  pose.pitch = 60.0 * kDeg;
  pose.height = 1.5;
  const cv::Mat floor = floorDepth(k, pose);
  const int v = 25, u = 20;  // a pixel on the floor
  const float zf = floor.at<float>(v, u);
  ASSERT_TRUE(zf > 1.5f && zf < 5.0f) << zf;
  pad::DepthConfidenceOptions o;
  o.front_scale = 0.0;  // these two have their own test below
  o.edge_scale = 0.0;
  cv::Mat depth(k.height, k.width, CV_32FC1, cv::Scalar(3.0f));
  depth.at<float>(v, u) = zf;                             // on the floor: 1
  depth.at<float>(v, u + 1) = floor.at<float>(v, u + 1) * 0.7f;  // above the floor (furniture): 1
  depth.at<float>(v, u + 2) = floor.at<float>(v, u + 2) * 1.3f;  // 30 % under the floor
  depth.at<float>(0, 0) = 10.0f;                          // at the range's far limit
  depth.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat c = pad::depthConfidence(depth, k, &pose, cv::Mat(), o);
  ASSERT_EQ(c.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(c.at<float>(v, u), 1.0f);
  EXPECT_FLOAT_EQ(c.at<float>(v, u + 1), 1.0f);
  EXPECT_NEAR(c.at<float>(v, u + 2), std::exp(-std::log(1.3) / o.floor_scale), 1e-5);
  EXPECT_NEAR(c.at<float>(0, 0), o.range_floor, 1e-6);
  EXPECT_EQ(c.at<float>(0, 1), 0.0f);
  // Halfway into the margin: halfway between range_floor and 1.
  depth.at<float>(0, 2) = static_cast<float>(10.0 * std::exp(-0.5 * o.range_margin));
  // No prior: the floor factor is 1 everywhere.
  const cv::Mat c2 = pad::depthConfidence(depth, k, nullptr, cv::Mat(), o);
  EXPECT_FLOAT_EQ(c2.at<float>(v, u + 2), 1.0f);
  EXPECT_NEAR(c2.at<float>(0, 2), 0.5 * (1.0 + o.range_floor), 1e-5);
  // Flip disagreement of 10 % in log: exp(-ln 1.1 / flip_scale); a NaN flipped pixel: 0.
  cv::Mat flipped = depth.clone();
  flipped.at<float>(v, u) = zf * 1.1f;
  flipped.at<float>(v, u + 1) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat c3 = pad::depthConfidence(depth, k, &pose, flipped, o);
  EXPECT_NEAR(c3.at<float>(v, u), std::exp(-std::log(1.1) / o.flip_scale), 1e-5);
  EXPECT_EQ(c3.at<float>(v, u + 1), 0.0f);
  double lo = 0, hi = 0;
  cv::minMaxLoc(c3, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
}

// Front: a prediction at 70 % of the floor's depth on a downward ray gets exp(-ln(1 / 0.7) / front_scale);
// on the floor, 1 (beyond it: the floor factor's business). Edge: a step of ln z by
// ln 2 gives exp(-ln 2 / edge_scale) on both sides of it (3 x 3 neighbourhood), 1 two pixels away;
// a NaN neighbour does not count as an edge.
TEST(DepthConfidence, FrontAndEdgeFactors) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(40, 30, 35.0);
  pad::CameraPose pose;
  pose.pitch = 60.0 * kDeg;
  pose.height = 1.5;
  const cv::Mat floor = floorDepth(k, pose);
  pad::DepthConfidenceOptions front;
  front.edge_scale = 0.0;
  front.range_margin = 1e-6;  // the range factor 1 everywhere inside (1, 10) m
  cv::Mat depth = floor.clone();
  const int v = 25, u = 20;
  depth.at<float>(v, u) = 0.7f * floor.at<float>(v, u);
  const cv::Mat c = pad::depthConfidence(depth, k, &pose, cv::Mat(), front);
  EXPECT_NEAR(c.at<float>(v, u), std::exp(-std::log(1.0 / 0.7) / front.front_scale), 1e-5);
  EXPECT_NEAR(c.at<float>(v, u + 3), 1.0, 1e-5);  // on the floor
  front.front_scale = 0.0;
  EXPECT_NEAR(pad::depthConfidence(depth, k, &pose, cv::Mat(), front).at<float>(v, u), 1.0, 1e-5);

  pad::DepthConfidenceOptions edge;
  edge.front_scale = 0.0;
  edge.range_margin = 1e-6;
  cv::Mat step(k.height, k.width, CV_32FC1, cv::Scalar(2.0f));
  step.colRange(20, 40).setTo(4.0f);
  step.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat e = pad::depthConfidence(step, k, nullptr, cv::Mat(), edge);
  const double at_step = std::exp(-std::log(2.0) / edge.edge_scale);
  EXPECT_NEAR(e.at<float>(10, 19), at_step, 1e-5);
  EXPECT_NEAR(e.at<float>(10, 20), at_step, 1e-5);
  EXPECT_NEAR(e.at<float>(10, 18), 1.0, 1e-5);
  EXPECT_NEAR(e.at<float>(10, 21), 1.0, 1e-5);
  EXPECT_NEAR(e.at<float>(5, 6), 1.0, 1e-5);  // next to the NaN pixel
  EXPECT_EQ(e.at<float>(5, 5), 0.0f);
  edge.edge_radius_px = 2;
  EXPECT_NEAR(pad::depthConfidence(step, k, nullptr, cv::Mat(), edge).at<float>(10, 18), at_step, 1e-5);
}

TEST(DepthConfidence, MinConfidenceBlanksToNaNNeverZero) {
  cv::Mat depth = (cv::Mat_<float>(1, 4) << 2.0f, 3.0f, 4.0f, std::nanf(""));
  const cv::Mat conf = (cv::Mat_<float>(1, 4) << 0.9f, 0.2f, 0.5f, 0.0f);
  cv::Mat d = depth.clone();
  EXPECT_EQ(pad::blankLowConfidence(&d, conf, 0.0), 0);  // off
  EXPECT_EQ(d.at<float>(1), 3.0f);
  EXPECT_EQ(pad::blankLowConfidence(&d, conf, 0.5), 1);  // 0.2 < 0.5; 0.5 stays; NaN was NaN
  EXPECT_EQ(d.at<float>(0), 2.0f);
  EXPECT_TRUE(std::isnan(d.at<float>(1)));
  EXPECT_EQ(d.at<float>(2), 4.0f);
  EXPECT_TRUE(std::isnan(d.at<float>(3)));
  for (int i = 0; i < 4; ++i) EXPECT_NE(d.at<float>(i), 0.0f);
}

// Alignment factor: one value for the whole frame, align_floor + (1 - align_floor) min(1, q / full),
// multiplying the per-pixel factors; NaN (not aligned) or full = 0 (off): 1.
TEST(DepthConfidence, AlignmentFactorScalesTheFrameByItsFloorSupport) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(40, 30, 35.0);
  cv::Mat depth(30, 40, CV_32FC1, cv::Scalar(3.0f));
  depth.at<float>(0, 0) = 10.0f;  // at the range limit: range_floor
  depth.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  pad::DepthConfidenceOptions o;
  o.edge_scale = 0.0;
  const cv::Mat unaligned = pad::depthConfidence(depth, k, nullptr, cv::Mat(), o);
  EXPECT_FLOAT_EQ(unaligned.at<float>(10, 10), 1.0f);
  const struct { double q, factor; } cases[] = {{0.0, 0.3}, {0.05, 0.475}, {0.1, 0.65}, {0.2, 1.0}, {0.9, 1.0}};
  for (const auto& c : cases) {
    o.floor_support_fraction = c.q;
    const cv::Mat m = pad::depthConfidence(depth, k, nullptr, cv::Mat(), o);
    EXPECT_NEAR(m.at<float>(10, 10), c.factor, 1e-6) << c.q;
    EXPECT_NEAR(m.at<float>(0, 0), c.factor * o.range_floor, 1e-6) << c.q;
    EXPECT_EQ(m.at<float>(0, 1), 0.0f);
  }
  o.floor_support_fraction = 0.05;
  o.align_support_full = 0.0;  // off
  EXPECT_FLOAT_EQ(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o).at<float>(10, 10), 1.0f);
  o.align_support_full = 0.1;
  o.align_floor = 0.0;
  EXPECT_NEAR(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o).at<float>(10, 10), 0.5, 1e-6);
}

TEST(DepthConfidence, BadInputIsAnError) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(40, 30, 35.0);
  const cv::Mat depth(30, 40, CV_32FC1, cv::Scalar(2.0f));
  EXPECT_THROW(pad::depthConfidence(cv::Mat(30, 40, CV_8UC1), k, nullptr, cv::Mat()), pad::InputError);
  EXPECT_THROW(pad::depthConfidence(cv::Mat(20, 40, CV_32FC1), k, nullptr, cv::Mat()), pad::InputError);
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(10, 10, CV_32FC1)), pad::InputError);
  pad::CameraPose bad;
  bad.height = std::nan("");
  EXPECT_THROW(pad::depthConfidence(depth, k, &bad, cv::Mat()), pad::InputError);
  pad::DepthConfidenceOptions o;
  o.floor_scale = 0.0;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  o = pad::DepthConfidenceOptions();
  o.front_scale = -0.1;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  o = pad::DepthConfidenceOptions();
  o.edge_scale = -1.0;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  o = pad::DepthConfidenceOptions();
  o.edge_radius_px = 0;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  for (double bad_fraction : {-0.1, 1.5, std::numeric_limits<double>::infinity()}) {
    o = pad::DepthConfidenceOptions();
    o.floor_support_fraction = bad_fraction;
    EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError) << bad_fraction;
  }
  o = pad::DepthConfidenceOptions();
  o.align_floor = 1.2;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  o = pad::DepthConfidenceOptions();
  o.align_support_full = -0.2;
  EXPECT_THROW(pad::depthConfidence(depth, k, nullptr, cv::Mat(), o), pad::InputError);
  cv::Mat d = depth.clone();
  EXPECT_THROW(pad::blankLowConfidence(&d, cv::Mat(1, 1, CV_32FC1), 0.5), pad::InputError);
}
