// Pose-prior self-check: rendered furnished rooms (ground-truth depth and pose) seen through a prior
// with a known error; the observed floor must give the true pose back, so that the window's medians
// show the error; refusals, the window and the texts.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/pose_self_check.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::kDeg;
using pad::test_support::RoomFrame;

// A furnished generated room from a free position, camera pitched 65-95 deg, roll +-6 deg, height
// 0.8-1.7 m, with at least 15 % of the pixels on the floor in the model's range (random free
// positions often face a wall or a cupboard at arm's length).
RoomFrame renderRoom(int scene_id, std::mt19937_64& rng) {
  pad::test_support::RoomViewOptions o;
  o.scene_seed = 21;
  o.min_height_m = 0.8;
  o.max_height_m = 1.7;
  o.min_pitch_deg = 65.0;
  o.max_pitch_deg = 95.0;
  o.max_abs_roll_deg = 6.0;
  o.min_floor_fraction = 0.15;
  return pad::test_support::renderRoom(scene_id, rng, o);
}

}  // namespace

// The true floor from a prior that is off by 10 deg in pitch, -4 deg in roll and +0.3 m in height
// (the fit must not take the prior's plane), 3 % depth noise, 12 rooms with a visible floor.
// Measured (the floor estimator with smooth_px 2): median error 0.23 deg and 0.005 m, 12 of 12 views
// within 2 deg; the same views with smooth_px 1: 12 of 12 within 2 deg, with smooth_px 0 (no
// smoothing): only 1 of 12 observed (the pixel noise defeats the estimator's normals). Single frames are still never judged alone (furniture and the feet of walls can win
// a frame's fit): PoseSelfCheck takes medians over a window. Bounds: the median error 1.5 deg /
// 0.05 m, at least 8 of 12 views within 2 deg.
TEST(PoseSelfCheck, ObservedFloorIsTheTrueOneWhateverThePrior) {
  std::mt19937_64 rng(5);
  std::vector<double> angle_err, height_err;
  int close = 0, less_ok[2] = {0, 0}, less_close[2] = {0, 0};
  for (int scene = 0; scene < 12; ++scene) {
    const RoomFrame f = renderRoom(scene, rng);
    pad::CameraPose wrong = f.pose;
    wrong.pitch += 10.0 * kDeg;
    wrong.roll -= 4.0 * kDeg;
    wrong.height += 0.3;
    const cv::Mat noisy = pad::test_support::withLogNoise(f.depth, 0.03, rng);
    const pad::FloorObservation o = pad::observeFloor(noisy, f.k, wrong);
    for (int r = 0; r < 2; ++r) {  // why smooth_px 2: the same views without or with less smoothing
      pad::FloorObservationOptions less;
      less.smooth_px = r;
      const pad::FloorObservation q = pad::observeFloor(noisy, f.k, wrong, less);
      less_ok[r] += q.ok ? 1 : 0;
      if (q.ok) less_close[r] += std::max(std::abs(q.pitch - f.pose.pitch), std::abs(q.roll - f.pose.roll)) / kDeg < 2.0;
    }
    ASSERT_TRUE(o.ok) << "scene " << scene << ": " << o.reason;
    EXPECT_GE(o.support, o.min_support);
    EXPECT_NEAR(o.gravity.norm(), 1.0, 1e-9);
    const double a = std::max(std::abs(o.pitch - f.pose.pitch), std::abs(o.roll - f.pose.roll)) / kDeg;
    angle_err.push_back(a);
    height_err.push_back(std::abs(o.height - f.pose.height));
    close += a < 2.0 ? 1 : 0;
  }
  std::sort(angle_err.begin(), angle_err.end());
  std::sort(height_err.begin(), height_err.end());
  std::cout << "median angle error " << angle_err[6] << " deg, height " << height_err[6] << " m; " << close
            << " of 12 within 2 deg; smooth_px 0: " << less_ok[0] << " observed, " << less_close[0]
            << " within 2 deg; smooth_px 1: " << less_ok[1] << " observed, " << less_close[1] << " within 2 deg\n";
  EXPECT_LT(angle_err[6], 1.5);
  EXPECT_LT(height_err[6], 0.05);
  EXPECT_GE(close, 8);
}

TEST(PoseSelfCheck, WallAndCeilingViewsAreRefused) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(80, 60, 70.0);
  // A wall 2 m in front of a horizontal camera: the only plane is vertical (90 deg from gravity).
  cv::Mat wall(60, 80, CV_32FC1, cv::Scalar(2.0f));
  pad::CameraPose level;
  level.pitch = 90.0 * kDeg;
  level.height = 1.2;
  pad::FloorObservation o = pad::observeFloor(wall, k, level);
  EXPECT_FALSE(o.ok);
  EXPECT_FALSE(o.reason.empty());
  // Nothing valid at all.
  cv::Mat none(60, 80, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  o = pad::observeFloor(none, k, level);
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.reason.find("no floor"), std::string::npos) << o.reason;
}

TEST(PoseSelfCheck, BadInputIsAnError) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(80, 60, 70.0);
  pad::CameraPose p;
  p.height = 1.0;
  EXPECT_THROW(pad::observeFloor(cv::Mat(60, 80, CV_8UC1, cv::Scalar(1)), k, p), pad::InputError);
  EXPECT_THROW(pad::observeFloor(cv::Mat(30, 40, CV_32FC1, cv::Scalar(1)), k, p), pad::InputError);
  pad::CameraPose nan_pose = p;
  nan_pose.pitch = std::nan("");
  EXPECT_THROW(pad::observeFloor(cv::Mat(60, 80, CV_32FC1, cv::Scalar(1)), k, nan_pose), pad::InputError);
  pad::FloorObservationOptions bad;
  bad.max_angle_deg = 95.0;
  EXPECT_THROW(pad::observeFloor(cv::Mat(60, 80, CV_32FC1, cv::Scalar(1)), k, p, bad), pad::InputError);
  pad::PoseCheckOptions o;
  o.window_s = 0.0;
  EXPECT_THROW(pad::PoseSelfCheck{o}, pad::InputError);
  o = pad::PoseCheckOptions();
  o.min_frames = 0;
  EXPECT_THROW(pad::PoseSelfCheck{o}, pad::InputError);
  o = pad::PoseCheckOptions();
  o.max_pitch_error_deg = -1.0;
  EXPECT_THROW(pad::PoseSelfCheck{o}, pad::InputError);
}

namespace {
pad::FloorObservation obsOf(double pitch, double roll, double height) {
  pad::FloorObservation o;
  o.ok = true;
  o.pitch = pitch;
  o.roll = roll;
  o.height = height;
  o.support = 500;
  o.gravity = pad::gravityFromPitchRoll(pitch, roll);
  return o;
}
}  // namespace

TEST(PoseSelfCheck, WindowMediansNameTheQuantity) {
  pad::PoseCheckOptions opt;
  opt.window_s = 1.0;
  opt.min_frames = 5;
  opt.height_name = "fixed_height_m";
  pad::PoseSelfCheck check(opt);
  pad::CameraPose prior;
  prior.pitch = 80.0 * kDeg;
  prior.roll = 0.0;
  prior.height = 1.2;
  // The image says pitch 92 deg and 0.9 m; one outlier frame per five does not move the medians.
  for (int i = 0; i < 10; ++i) {
    const bool outlier = i % 5 == 2;
    check.add(10.0 + 0.1 * i, prior,
              outlier ? obsOf(60.0 * kDeg, 0.3, 3.0) : obsOf(92.0 * kDeg, 0.5 * kDeg, 0.9), true);
    if (i < 4) EXPECT_FALSE(check.report().ready);
  }
  pad::PoseCheckReport r = check.report();
  ASSERT_TRUE(r.ready);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.height_checked);
  EXPECT_TRUE(r.height_bad);
  EXPECT_TRUE(r.pitch_bad);
  EXPECT_FALSE(r.roll_bad);
  EXPECT_NEAR(r.pitch_offset_deg, -12.0, 1e-6);
  EXPECT_NEAR(r.height_error_m, 0.3, 1e-6);
  EXPECT_NEAR(r.prior_height_m, 1.2, 1e-9);
  EXPECT_NEAR(r.image_height_m, 0.9, 1e-6);
  EXPECT_EQ(r.frames, 10);  // 10.0 .. 10.9 all within 1 s of the newest
  EXPECT_NE(r.text.find("fixed_height_m 1.20 m, the image says 0.90 m"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("pitch off by -12.0 deg"), std::string::npos) << r.text;

  // Heights not comparable (an aligned prediction): only the angles are judged.
  pad::PoseSelfCheck aligned(opt);
  for (int i = 0; i < 6; ++i) aligned.add(0.1 * i, prior, obsOf(81.0 * kDeg, 0.0, 0.5), false);
  r = aligned.report();
  ASSERT_TRUE(r.ready);
  EXPECT_TRUE(r.ok) << r.text;
  EXPECT_FALSE(r.height_checked);
  EXPECT_TRUE(std::isnan(r.image_height_m));
  EXPECT_NE(r.text.find("agrees"), std::string::npos) << r.text;

  // Old frames leave the window; a stamp going back clears it.
  for (int i = 0; i < 6; ++i) check.add(20.0 + 0.1 * i, prior, obsOf(80.5 * kDeg, 0.0, 1.25), true);
  r = check.report();
  EXPECT_EQ(r.frames, 6);
  EXPECT_TRUE(r.ok) << r.text;
  check.add(1.0, prior, obsOf(80.0 * kDeg, 0.0, 1.2), true);
  EXPECT_EQ(check.report().frames, 1);
  EXPECT_FALSE(check.report().ready);

  // Frames without a floor count in the window but give no verdict.
  pad::PoseSelfCheck blind(opt);
  for (int i = 0; i < 8; ++i) blind.add(0.1 * i, prior, pad::FloorObservation(), true);
  r = blind.report();
  EXPECT_EQ(r.frames, 8);
  EXPECT_EQ(r.frames_observed, 0);
  EXPECT_FALSE(r.ready);
  EXPECT_TRUE(r.ok);
  EXPECT_NE(r.text.find("collecting"), std::string::npos) << r.text;
}

TEST(PoseSelfCheck, RollOffsetWrapsAroundPi) {
  pad::PoseSelfCheck check;
  pad::CameraPose prior;
  prior.pitch = 90.0 * kDeg;
  prior.roll = 179.0 * kDeg;
  prior.height = 1.0;
  for (int i = 0; i < 5; ++i) check.add(0.1 * i, prior, obsOf(90.0 * kDeg, -179.0 * kDeg, 1.0), true);
  const pad::PoseCheckReport r = check.report();
  ASSERT_TRUE(r.ready);
  EXPECT_NEAR(r.roll_offset_deg, -2.0, 1e-6);
  EXPECT_TRUE(r.ok) << r.text;
}
