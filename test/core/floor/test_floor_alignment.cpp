// Floor-prior alignment: rendered rooms (ground truth depth and pose), relative predictions made from
// them with a known scale / affine map and noise, tables and walls that must not pull the fit,
// refusals, the ceiling option, the oracle alignments and the temporal filter.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/depth_output.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_alignment.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::floorDepth;
using pad::test_support::gauss;
using pad::test_support::kDeg;
using pad::test_support::renderRoom;
using pad::test_support::RoomFrame;
using pad::test_support::uniform;

// raw = c * depth * exp(sigma * N(0, 1)) (relative depth) or a / (depth * noise) + b (inverse).
cv::Mat relativeFrom(const cv::Mat& depth, pad::DepthOutputKind kind, double c, double b, double sigma,
                     std::mt19937_64& rng) {
  cv::Mat raw(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const double z = depth.at<float>(v, u) * std::exp(sigma * gauss(rng));
      raw.at<float>(v, u) = static_cast<float>(kind == pad::DepthOutputKind::kRelativeInverseDepth ? c / z + b : c * z);
    }
  }
  return raw;
}

// Pooled AbsRel over ground truth in [1, 10] m; NaN predictions are skipped.
double absRel(const cv::Mat& pred, const cv::Mat& gt) {
  double sum = 0;
  int n = 0;
  for (int v = 0; v < gt.rows; ++v) {
    for (int u = 0; u < gt.cols; ++u) {
      const float g = gt.at<float>(v, u), d = pred.at<float>(v, u);
      if (!(g >= 1.0f && g <= 10.0f) || !std::isfinite(d)) continue;
      sum += std::abs(d - g) / g;
      ++n;
    }
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

TEST(DepthOutput, KindNamesRoundTripAndUnknownIsAnError) {
  for (pad::DepthOutputKind k : {pad::DepthOutputKind::kMetricDepth, pad::DepthOutputKind::kRelativeDepth,
                                 pad::DepthOutputKind::kRelativeInverseDepth}) {
    EXPECT_EQ(pad::parseDepthOutputKind(pad::depthOutputKindName(k)), k);
  }
  try {
    pad::parseDepthOutputKind("disparity");
    FAIL() << "no error";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("relative_inverse_depth"), std::string::npos) << e.what();
  }
}

TEST(DepthOutput, ApplyClampsRelativeAndBlanksNonPositive) {
  cv::Mat raw = (cv::Mat_<float>(1, 5) << 0.5f, 0.0f, -1.0f, std::nanf(""), 100.0f);
  std::size_t invalid = 0;
  const cv::Mat d = pad::applyDepthAlignment(raw, pad::DepthOutputKind::kRelativeDepth, {2.0, 0.0}, 1.0, 10.0, &invalid);
  EXPECT_FLOAT_EQ(d.at<float>(0), 1.0f);
  EXPECT_TRUE(std::isnan(d.at<float>(1)));
  EXPECT_TRUE(std::isnan(d.at<float>(2)));
  EXPECT_TRUE(std::isnan(d.at<float>(3)));
  EXPECT_FLOAT_EQ(d.at<float>(4), 10.0f);
  EXPECT_EQ(invalid, 3u);
  // Inverse: 1 / (0.5 raw - 0.1): raw 0.5 -> 1 / 0.15; raw 0.2 -> disparity 0 -> NaN.
  cv::Mat r2 = (cv::Mat_<float>(1, 2) << 0.5f, 0.2f);
  const cv::Mat d2 = pad::applyDepthAlignment(r2, pad::DepthOutputKind::kRelativeInverseDepth, {0.5, -0.1}, 1.0, 10.0);
  EXPECT_NEAR(d2.at<float>(0), 1.0 / 0.15, 1e-4);
  EXPECT_TRUE(std::isnan(d2.at<float>(1)));
  // Metric: scale only, no clamp.
  const cv::Mat d3 = pad::applyDepthAlignment(raw, pad::DepthOutputKind::kMetricDepth, {2.0, 0.0}, 1.0, 10.0);
  EXPECT_FLOAT_EQ(d3.at<float>(4), 200.0f);
}

TEST(DepthOutput, OracleAlignmentsRecoverKnownMaps) {
  std::mt19937_64 rng(3);
  cv::Mat gt(30, 40, CV_32FC1);
  for (int i = 0; i < gt.rows * gt.cols; ++i) gt.at<float>(i) = static_cast<float>(uniform(rng, 1.0, 9.0));
  cv::Mat raw_depth = gt / 2.5;  // z = 2.5 raw
  cv::Mat raw_inv(gt.size(), CV_32FC1);
  for (int i = 0; i < gt.rows * gt.cols; ++i) raw_inv.at<float>(i) = static_cast<float>(3.0 / gt.at<float>(i) - 0.7);
  for (pad::OracleAlignment m : {pad::OracleAlignment::kMedian, pad::OracleAlignment::kLeastSquares}) {
    pad::DepthAlignment a;
    ASSERT_TRUE(pad::oracleAlignment(raw_depth, gt, pad::DepthOutputKind::kRelativeDepth, m, 1, 10, &a));
    EXPECT_NEAR(a.scale, 2.5, 1e-4);
    ASSERT_TRUE(pad::oracleAlignment(raw_inv, gt, pad::DepthOutputKind::kRelativeInverseDepth, m, 1, 10, &a));
    // 1 / z = (raw + 0.7) / 3.
    EXPECT_NEAR(a.scale, 1.0 / 3.0, 1e-4);
    EXPECT_NEAR(a.shift, 0.7 / 3.0, 1e-4);
  }
  pad::DepthAlignment a;
  EXPECT_FALSE(pad::oracleAlignment(cv::Mat(gt.size(), CV_32FC1, cv::Scalar(std::nanf(""))), gt,
                                    pad::DepthOutputKind::kRelativeDepth, pad::OracleAlignment::kMedian, 1, 10, &a));
}

// Generated furnished rooms: the floor fit recovers the unknown scale of a relative prediction, and the
// furniture does not pull it the way a plain median of the floor ratios does.
TEST(FloorAlignment, RecoversScaleInGeneratedRooms) {
  std::mt19937_64 rng(1601);
  int accepted = 0, frames = 0;
  double sum_err = 0, sum_median_err = 0;
  std::vector<double> errs;
  for (int scene = 0; scene < 12; ++scene) {
    const RoomFrame f = renderRoom(scene, rng);
    ++frames;
    const double c = std::exp(uniform(rng, -2.0, 2.0));
    const cv::Mat raw = relativeFrom(f.depth, pad::DepthOutputKind::kRelativeDepth, c, 0.0, 0.05, rng);
    const pad::FloorAlignmentResult r = pad::alignToFloor(raw, f.k, f.pose, pad::DepthOutputKind::kRelativeDepth);
    if (!r.ok) {
      EXPECT_FALSE(r.reason.empty());
      continue;
    }
    ++accepted;
    const double err = std::abs(std::log(r.alignment.scale * c));
    errs.push_back(err);
    sum_err += err;
    EXPECT_GE(r.support, r.min_support);
    EXPECT_GT(r.residual_m, 0.0);
    // The naive estimate: median over all downward pixels of floor depth / raw.
    const cv::Mat fd = floorDepth(f.k, f.pose);
    std::vector<double> q;
    for (int i = 0; i < raw.rows * raw.cols; ++i) {
      if (std::isfinite(fd.at<float>(i)) && fd.at<float>(i) < 10.0f) q.push_back(fd.at<float>(i) / raw.at<float>(i));
    }
    std::nth_element(q.begin(), q.begin() + q.size() / 2, q.end());
    sum_median_err += std::abs(std::log(q[q.size() / 2] * c));
  }
  ASSERT_GE(accepted, 6) << "of " << frames;
  std::sort(errs.begin(), errs.end());
  int within8 = 0;
  for (double e : errs) within8 += e < 0.08;
  // Measured (seed 1601): 7 of 12 accepted, |ln error| 0.1 - 1.6 %. The five refused: four views where
  // the floor is mostly hidden behind furniture (pitch 81 - 100 deg over a bed, a large low platform),
  // whose best band fit is a furniture top or a front and would be off by ln 0.28 - 1.9 (they were
  // accepted before the plane test), and one view near the horizon (pitch 98 deg, 51 supporting pixels;
  // 3 % off). Bounds: median 3 %, every accepted frame within 8 %, mean below 0.6 x the plain median's.
  EXPECT_LT(errs[errs.size() / 2], 0.03);
  EXPECT_EQ(within8, accepted);
  EXPECT_LT(sum_err / accepted, 0.6 * sum_median_err / accepted);
}

// Inverse depth with scale and shift (MiDaS-like): aligned AbsRel close to the noise level.
TEST(FloorAlignment, RecoversScaleAndShiftOfInverseDepth) {
  std::mt19937_64 rng(1602);
  int accepted = 0;
  std::vector<double> abs_rels;
  for (int scene = 20; scene < 32; ++scene) {
    const RoomFrame f = renderRoom(scene, rng);
    const double a = std::exp(uniform(rng, -1.0, 1.0)), b = uniform(rng, -0.2, 0.5);
    const cv::Mat raw = relativeFrom(f.depth, pad::DepthOutputKind::kRelativeInverseDepth, a, b, 0.03, rng);
    const pad::FloorAlignmentResult r =
        pad::alignToFloor(raw, f.k, f.pose, pad::DepthOutputKind::kRelativeInverseDepth);
    if (!r.ok) continue;
    ++accepted;
    const cv::Mat d = pad::applyDepthAlignment(raw, pad::DepthOutputKind::kRelativeInverseDepth, r.alignment, 1, 10);
    abs_rels.push_back(absRel(d, f.depth));
  }
  ASSERT_GE(accepted, 9);
  std::sort(abs_rels.begin(), abs_rels.end());
  // Measured (seed 1602, 12 of 12 accepted): median AbsRel 0.042 with 3 % noise. Bound 0.08.
  EXPECT_LT(abs_rels[abs_rels.size() / 2], 0.08);
}

// An analytic view in which a table top (0.75 m high) covers 60 % of the downward pixels and a wall
// the upper part: the fit must land on the floor (40 %), not the table.
TEST(FloorAlignment, LargeTableDoesNotPullTheFit) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 130.0);
  pad::CameraPose pose;
  pose.pitch = 65 * kDeg;
  pose.height = 1.4;
  const cv::Mat fd = floorDepth(k, pose);
  cv::Mat depth(k.height, k.width, CV_32FC1);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const float floor = fd.at<float>(v, u);
      float z = std::isfinite(floor) ? std::min(floor, 6.0f) : 6.0f;  // wall at 6 m
      if (u < 96 && std::isfinite(floor)) z = std::min(z, floor * (1.4f - 0.75f) / 1.4f);  // table
      depth.at<float>(v, u) = z;
    }
  }
  for (pad::DepthOutputKind kind : {pad::DepthOutputKind::kRelativeDepth, pad::DepthOutputKind::kRelativeInverseDepth}) {
    std::mt19937_64 rng(7);
    const cv::Mat raw = relativeFrom(depth, kind, 0.4, kind == pad::DepthOutputKind::kRelativeDepth ? 0.0 : 0.1, 0.03, rng);
    const pad::FloorAlignmentResult r = pad::alignToFloor(raw, k, pose, kind);
    ASSERT_TRUE(r.ok) << r.reason;
    const cv::Mat d = pad::applyDepthAlignment(raw, kind, r.alignment, 1, 10);
    // Measured: AbsRel 0.024 (scale) and 0.027 (scale and shift) with 3 % noise; fitting the table
    // would put the floor at (1.4 - 0.75) / 1.4 of its depth (AbsRel ~0.5 on the floor pixels).
    EXPECT_LT(absRel(d, depth), 0.06) << pad::depthOutputKindName(kind);
  }
}

TEST(FloorAlignment, RefusesWithoutFloorSupport) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 130.0);
  // Looking up at the ceiling: no downward ray.
  pad::CameraPose up;
  up.pitch = 160 * kDeg;
  up.height = 1.5;
  const cv::Mat ones(120, 160, CV_32FC1, cv::Scalar(2.0f));
  pad::FloorAlignmentResult r = pad::alignToFloor(ones, k, up, pad::DepthOutputKind::kRelativeDepth);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("support"), std::string::npos) << r.reason;
  // Facing a wall 1.2 m away, camera level: every ray stops at the wall, above the floor.
  pad::CameraPose level;
  level.height = 1.5;
  r = pad::alignToFloor(ones * 0.6, k, level, pad::DepthOutputKind::kRelativeDepth);
  EXPECT_FALSE(r.ok) << "scale " << r.alignment.scale;
  EXPECT_FALSE(r.reason.empty());
  r = pad::alignToFloor(ones, k, level, pad::DepthOutputKind::kRelativeInverseDepth);
  EXPECT_FALSE(r.ok);
  // Camera height not positive.
  level.height = 0.0;
  r = pad::alignToFloor(ones, k, level, pad::DepthOutputKind::kRelativeDepth);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("height"), std::string::npos);
}

// Issue 32, items 10 and 13: an all-NaN model output was blamed on the view ("the camera may face a
// wall"), and oracle refusals gave no reason. Now an output without usable values is named as the
// model's, and every oracle refusal says why (a frame without ground truth apart from a failed fit).
TEST(FloorAlignment, RefusalsNameTheModelOrTheFitNotTheView) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 130.0);
  pad::CameraPose level;
  level.height = 1.5;
  const cv::Mat nan(120, 160, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (pad::DepthOutputKind kind : {pad::DepthOutputKind::kRelativeDepth, pad::DepthOutputKind::kRelativeInverseDepth}) {
    const pad::FloorAlignmentResult r = pad::alignToFloor(nan, k, level, kind);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.reason.find("the model's output is invalid"), std::string::npos) << r.reason;
    EXPECT_EQ(r.reason.find("face a wall"), std::string::npos) << r.reason;
  }
  const cv::Mat negative(120, 160, CV_32FC1, cv::Scalar(-1.0f));
  EXPECT_NE(pad::alignToFloor(negative, k, level, pad::DepthOutputKind::kRelativeDepth).reason.find("not positive"),
            std::string::npos);

  cv::Mat gt(30, 40, CV_32FC1, cv::Scalar(3.0f));
  for (int i = 0; i < gt.rows * gt.cols; ++i) gt.at<float>(i) = 1.5f + 0.005f * static_cast<float>(i);
  pad::DepthAlignment a;
  std::string why;
  bool no_gt = true;
  // Disparity that rises with depth: an output of the other kind.
  cv::Mat rising = gt.clone();
  EXPECT_FALSE(pad::oracleAlignment(rising, gt, pad::DepthOutputKind::kRelativeInverseDepth,
                                    pad::OracleAlignment::kLeastSquares, 1, 10, &a, &why, &no_gt));
  EXPECT_NE(why.find("the fitted scale is not positive"), std::string::npos) << why;
  EXPECT_NE(why.find("depth given as inverse depth?"), std::string::npos) << why;
  EXPECT_FALSE(no_gt);
  EXPECT_FALSE(pad::oracleAlignment(cv::Mat(gt.size(), CV_32FC1, cv::Scalar(2.0f)), gt,
                                    pad::DepthOutputKind::kRelativeInverseDepth, pad::OracleAlignment::kMedian, 1, 10,
                                    &a, &why, &no_gt));
  EXPECT_NE(why.find("no spread"), std::string::npos) << why;
  EXPECT_FALSE(pad::oracleAlignment(nan(cv::Rect(0, 0, 40, 30)).clone(), gt, pad::DepthOutputKind::kRelativeDepth,
                                    pad::OracleAlignment::kMedian, 1, 10, &a, &why, &no_gt));
  EXPECT_NE(why.find("too few pixels with a usable prediction: 0 of 1200"), std::string::npos) << why;
  EXPECT_FALSE(no_gt);
  // No ground truth in range: nothing to fit, said as such.
  EXPECT_FALSE(pad::oracleAlignment(gt, gt * 10.0, pad::DepthOutputKind::kRelativeDepth,
                                    pad::OracleAlignment::kMedian, 1, 10, &a, &why, &no_gt));
  EXPECT_TRUE(no_gt);
  EXPECT_NE(why.find("fewer than 2 ground-truth pixels"), std::string::npos) << why;
}

// Bad predictions and priors are refusals with a reason and a counted kind, never exceptions: NaN or
// infinite output, a constant output (every kind), a far-off prior, and the refusal names.
TEST(FloorAlignment, BadPredictionsAndPriorsAreRefusals) {
  std::mt19937_64 rng(1603);
  pad::test_support::RoomViewOptions view;
  view.min_floor_fraction = 0.3;
  const RoomFrame f = renderRoom(5, rng, view);
  const pad::DepthOutputKind kinds[] = {pad::DepthOutputKind::kMetricDepth, pad::DepthOutputKind::kRelativeDepth,
                                        pad::DepthOutputKind::kRelativeInverseDepth};
  for (pad::DepthOutputKind kind : kinds) {
    const std::string name = pad::depthOutputKindName(kind);
    // The clean view aligns (the baseline of the refusals below).
    const cv::Mat good = kind == pad::DepthOutputKind::kRelativeInverseDepth ? 1.0 / f.depth : f.depth * 1.0;
    pad::FloorAlignmentResult r = pad::alignToFloor(good, f.k, f.pose, kind);
    ASSERT_TRUE(r.ok) << name << ": " << r.reason;
    EXPECT_EQ(r.refusal, pad::FloorRefusal::kNone);
    // NaN and infinity everywhere: no usable floor ray.
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
      r = pad::alignToFloor(cv::Mat(f.depth.size(), CV_32FC1, cv::Scalar(bad)), f.k, f.pose, kind);
      EXPECT_FALSE(r.ok) << name;
      EXPECT_EQ(r.refusal, pad::FloorRefusal::kNoFloorRays) << name << ": " << r.reason;
      EXPECT_NE(r.reason.find("the model's output is invalid"), std::string::npos) << r.reason;  // not the view
    }
    // A constant output does not recede like the floor: the plane test leaves too little support.
    r = pad::alignToFloor(cv::Mat(f.depth.size(), CV_32FC1, cv::Scalar(0.7f)), f.k, f.pose, kind);
    EXPECT_FALSE(r.ok) << name;
    EXPECT_FALSE(r.reason.empty());
    // A prior far off: the roll 40 deg off either way (the tilt test), and for the depth kinds the
    // pitch 40 deg too high or too low. For inverse depth a pitch error alone cannot be refused: with
    // roll 0 the floor's disparity is affine in the image row under any pitch, so a scale and shift
    // absorb it (the pose self-check is what notices).
    std::vector<pad::CameraPose> off(2, f.pose);
    off[0].roll += 40 * kDeg;
    off[1].roll -= 40 * kDeg;
    if (kind != pad::DepthOutputKind::kRelativeInverseDepth) {
      off.push_back(f.pose);
      off.back().pitch += 40 * kDeg;
      off.push_back(f.pose);
      off.back().pitch -= 40 * kDeg;
    }
    for (const pad::CameraPose& o : off) {
      r = pad::alignToFloor(good, f.k, o, kind);
      EXPECT_FALSE(r.ok) << name << " pitch " << o.pitch / kDeg << " roll " << o.roll / kDeg << " scale " << r.alignment.scale;
      EXPECT_NE(r.refusal, pad::FloorRefusal::kNone);
      EXPECT_FALSE(r.reason.empty());
    }
  }
  EXPECT_STREQ(pad::floorRefusalName(pad::FloorRefusal::kFacingSurface), "facing_surface");
  EXPECT_STREQ(pad::floorRefusalName(pad::FloorRefusal::kLittleSupport), "little_support");
}

TEST(FloorAlignment, BadInputThrows) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 130.0);
  pad::CameraPose pose;
  pose.height = 1.5;
  EXPECT_THROW(pad::alignToFloor(cv::Mat(120, 160, CV_8UC1), k, pose, pad::DepthOutputKind::kRelativeDepth),
               pad::InputError);
  EXPECT_THROW(pad::alignToFloor(cv::Mat(60, 80, CV_32FC1), k, pose, pad::DepthOutputKind::kRelativeDepth),
               pad::InputError);
  pose.pitch = std::nan("");
  EXPECT_THROW(pad::alignToFloor(cv::Mat(120, 160, CV_32FC1), k, pose, pad::DepthOutputKind::kRelativeDepth),
               pad::InputError);
}

// The ceiling is used only when its real height is given: then a view of the ceiling alone aligns.
TEST(FloorAlignment, CeilingOnlyWhenItsHeightIsGiven) {
  const pad::Scene s = pad::makeScene(16, 3, [] {
    pad::SceneParams p;
    p.empty_room = true;
    p.empty_room_ceiling_m = 2.8;
    return p;
  }());
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 130.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pad::worldFromCameraRotation(0.0, 125 * kDeg, 0.0);
  T.translation() = Eigen::Vector3d(0, 0, 1.3);
  const cv::Mat depth = pad::renderFrame(s, k, T).depth;
  const pad::CameraPose pose = pad::poseFromWorldTransform(T);
  std::mt19937_64 rng(5);
  const cv::Mat raw = relativeFrom(depth, pad::DepthOutputKind::kRelativeDepth, 3.0, 0.0, 0.02, rng);
  pad::FloorAlignmentOptions opt;
  EXPECT_FALSE(pad::alignToFloor(raw, k, pose, pad::DepthOutputKind::kRelativeDepth, opt).ok);
  opt.ceiling_height_m = 2.8;
  const pad::FloorAlignmentResult r = pad::alignToFloor(raw, k, pose, pad::DepthOutputKind::kRelativeDepth, opt);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.alignment.scale * 3.0, 1.0, 0.02);
}

// Static scene: per-frame fits with 3 % scatter; after the filter settles the scale varies < 1 %.
// A step in the prior's height (x 1.3) is followed to >= 63 % within one time constant.
TEST(AlignmentFilter, SteadyWhenStaticAndFollowsSteps) {
  std::mt19937_64 rng(11);
  pad::AlignmentFilter filter(1.0);
  const double dt = 0.1;  // 10 Hz
  std::vector<double> settled;
  double t = 0;
  for (int i = 0; i < 100; ++i, t += dt) {
    const double fit = 2.0 * std::exp(0.03 * gauss(rng));
    const double s = filter.update({fit, 0.0}, t).scale;
    if (i >= 30) settled.push_back(s);
  }
  double mean = 0, var = 0;
  for (double s : settled) mean += s / settled.size();
  for (double s : settled) var += (s - mean) * (s - mean) / settled.size();
  // Measured: std/mean 0.32 % (3 % scatter x sqrt(k / (2 - k)), k = 0.095, predicts 0.67 %); bound 1 %
  // (the figure).
  EXPECT_LT(std::sqrt(var) / mean, 0.01);
  const double before = filter.current().scale;
  const double target = 2.0 * 1.3;
  for (int i = 0; i < 10; ++i, t += dt) filter.update({target, 0.0}, t);  // one time constant
  const double moved = std::log(filter.current().scale / before) / std::log(target / before);
  EXPECT_GT(moved, 0.6);
  EXPECT_LT(moved, 0.75);  // 1 - e^-1 = 0.632 in log space
  // Time going back (a bag restarted) resets to the new fit.
  EXPECT_DOUBLE_EQ(filter.update({5.0, 0.0}, 0.0).scale, 5.0);
  pad::AlignmentFilter none(0.0);
  none.update({1.0, 0.0}, 0.0);
  EXPECT_DOUBLE_EQ(none.update({3.0, 0.0}, 0.1).scale, 3.0);
  EXPECT_THROW(none.update({-1.0, 0.0}, 0.2), pad::InputError);
}
