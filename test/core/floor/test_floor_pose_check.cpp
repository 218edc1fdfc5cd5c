// A pose prior against its depth's floor (floor_pose_check.h) on generated frames whose true pose is
// known: the true prior agrees, offsets in pitch, roll and height are measured and named, frames
// without a floor are counted, bad input is an error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_pose_check.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::floorFraction;
using pad::test_support::kDeg;

struct View {
  cv::Mat depth;
  pad::CameraIntrinsics k;
  pad::CameraPose truth;
};

/// Eight views of a furnished room from free positions, pitch 55 .. 90 deg, roll -12 .. 12 deg,
/// heights 0.9 .. 1.6 m, each with at least 10 % of its pixels on the floor (a floor out of view
/// cannot be found: the lowest visible plane, e.g. a table, would be taken for it).
const std::vector<View>& views() {
  static const std::vector<View> v = [] {
    std::vector<View> out;
    const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(128, 96, 110.0);
    const pad::Scene scene = pad::makeScene(5, 0);
    const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
    std::uint64_t state = 12345;
    auto unit = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return static_cast<double>(state >> 11) * 0x1.0p-53;
    };
    for (int i = 0, tries = 0; i < 8 && tries < 2000; ++tries) {
      const double pitch = (55.0 + 5.0 * i) * kDeg, roll = (-12.0 + 3.0 * i) * kDeg, h = 0.9 + 0.1 * i;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = pad::worldFromCameraRotation(unit() * 2.0 * M_PI, pitch, roll);
      T.translation() = Eigen::Vector3d(b.min().x() + unit() * b.sizes().x(), b.min().y() + unit() * b.sizes().y(), h);
      if (!pad::isCameraPositionFree(scene, T.translation(), 0.3)) continue;
      const cv::Mat depth = pad::renderFrame(scene, k, T).depth;
      if (floorFraction(depth, k, T) < 0.10) continue;
      out.push_back({depth, k, {pitch, roll, h}});
      ++i;
    }
    return out;
  }();
  return v;
}

}  // namespace

TEST(FloorPoseCheck, TheTruePriorAgreesAndOffsetsAreMeasured) {
  ASSERT_EQ(views().size(), 8u);
  pad::FloorPoseCheckSummary right, pitched, rolled, higher;
  double worst_angle = 0.0, worst_height = 0.0, worst_offset_pitch = 0.0, worst_offset_height = 0.0;
  for (const View& v : views()) {
    const pad::FloorPoseCheck c = pad::checkPoseAgainstFloor(v.depth, v.k, v.truth);
    ASSERT_TRUE(c.found) << c.reason;
    worst_angle = std::max({worst_angle, std::abs(c.pitch_diff), std::abs(c.roll_diff), c.gravity_angle});
    worst_height = std::max(worst_height, std::abs(c.height_diff_m));
    // Exact rendered depth with the floor in view: measured worst 3.3e-5 deg and 6.3e-7 m over the 8
    // views (printed below); the offsets below are recovered as exactly. Bounds 0.1 deg and 5 mm (the
    // estimator's own sweep in test_floor_estimator reaches 0.23 deg / 1.4 cm on harder views).
    EXPECT_LT(std::abs(c.pitch_diff), 0.1 * kDeg);
    EXPECT_LT(std::abs(c.roll_diff), 0.1 * kDeg);
    EXPECT_LT(std::abs(c.height_diff_m), 0.005);
    EXPECT_LT(c.gravity_angle, 0.1 * kDeg);
    EXPECT_GT(c.inliers, 0);
    right.add(c);
    pad::CameraPose p = v.truth;
    p.pitch += 10.0 * kDeg;
    const pad::FloorPoseCheck cp = pad::checkPoseAgainstFloor(v.depth, v.k, p);
    ASSERT_TRUE(cp.found) << cp.reason;
    EXPECT_NEAR(cp.pitch_diff, 10.0 * kDeg, 0.1 * kDeg);  // the prior's up still guides it to the floor
    worst_offset_pitch = std::max(worst_offset_pitch, std::abs(cp.pitch_diff - 10.0 * kDeg));
    pitched.add(cp);
    p = v.truth;
    p.roll -= 8.0 * kDeg;
    rolled.add(pad::checkPoseAgainstFloor(v.depth, v.k, p));
    p = v.truth;
    p.height += 0.3;
    const pad::FloorPoseCheck ch = pad::checkPoseAgainstFloor(v.depth, v.k, p);
    EXPECT_NEAR(ch.height_diff_m, 0.3, 0.005);
    worst_offset_height = std::max(worst_offset_height, std::abs(ch.height_diff_m - 0.3));
    higher.add(ch);
  }
  std::printf("floor check on exact depth: worst |diff| %.3g deg, %.3g m (true prior); worst error of a 10 deg "
              "pitch offset %.3g deg, of a 0.3 m height offset %.3g m\n",
              worst_angle / kDeg, worst_height, worst_offset_pitch / kDeg, worst_offset_height);
  EXPECT_EQ(right.framesChecked(), 8);
  EXPECT_EQ(right.framesWithoutFloor(), 0);
  EXPECT_EQ(right.warning(), "");
  const nlohmann::json j = right.toJson();
  EXPECT_TRUE(j["warning"].is_null());
  EXPECT_LT(j["pitch_deg"]["p90_abs"].get<double>(), 0.1);
  EXPECT_EQ(j["height_m"]["frames"].get<int>(), 8);

  const std::string wp = pitched.warning();
  EXPECT_NE(wp.find("pitch is off by 10."), std::string::npos) << wp;
  EXPECT_NE(wp.find("IMU mounting"), std::string::npos) << wp;
  EXPECT_EQ(wp.find("roll"), std::string::npos) << wp;
  EXPECT_EQ(wp.find("height"), std::string::npos) << wp;
  const std::string wr = rolled.warning();
  EXPECT_NE(wr.find("roll is off by -8."), std::string::npos) << wr;
  EXPECT_EQ(wr.find("pitch"), std::string::npos) << wr;
  const std::string wh = higher.warning();
  EXPECT_NE(wh.find("camera height"), std::string::npos) << wh;
  EXPECT_NE(wh.find("fixed_height_m"), std::string::npos) << wh;
  EXPECT_EQ(wh.find("pitch"), std::string::npos) << wh;
  EXPECT_NEAR(higher.toJson()["height_m"]["median_signed"].get<double>(), 0.3, 0.03);

  // Too few frames with a floor give no verdict.
  pad::FloorPoseCheckSummary few;
  few.add(pad::checkPoseAgainstFloor(views()[0].depth, views()[0].k,
                                     {views()[0].truth.pitch + 0.3, views()[0].truth.roll, views()[0].truth.height}));
  EXPECT_EQ(few.warning(), "");
}

TEST(FloorPoseCheck, NoFloorIsCountedAndBadInputIsAnError) {
  const View& v = views()[0];
  const cv::Mat empty(v.depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const pad::FloorPoseCheck c = pad::checkPoseAgainstFloor(empty, v.k, v.truth);
  EXPECT_FALSE(c.found);
  EXPECT_FALSE(c.reason.empty());
  EXPECT_TRUE(std::isnan(c.pitch_diff));
  pad::FloorPoseCheckSummary s;
  s.add(c);
  EXPECT_EQ(s.framesChecked(), 1);
  EXPECT_EQ(s.framesWithoutFloor(), 1);
  EXPECT_TRUE(s.toJson()["pitch_deg"].is_null());

  EXPECT_THROW(pad::checkPoseAgainstFloor(v.depth, v.k, {std::nan(""), 0.0, 1.0}), pad::InputError);
  pad::CameraIntrinsics wrong = v.k;
  wrong.width += 1;
  EXPECT_THROW(pad::checkPoseAgainstFloor(v.depth, wrong, v.truth), pad::InputError);
  cv::Mat d16;
  v.depth.convertTo(d16, CV_16UC1);
  EXPECT_THROW(pad::checkPoseAgainstFloor(d16, v.k, v.truth), pad::InputError);
}
