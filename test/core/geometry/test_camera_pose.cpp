#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"

namespace pad = pose_aware_depth;

namespace {
constexpr double kDeg = M_PI / 180.0;
}

TEST(CameraPose, UprightHorizontalCamera) {
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(M_PI / 2, 0.0);
  EXPECT_TRUE(g.isApprox(Eigen::Vector3d(0, 1, 0), 1e-15));
  double p, r;
  pad::pitchRollFromGravity(Eigen::Vector3d(0, 9.81, 0), &p, &r);
  EXPECT_NEAR(p, M_PI / 2, 1e-15);
  EXPECT_NEAR(r, 0.0, 1e-15);
}

TEST(CameraPose, RoundTripOverTheSphere) {
  for (double pitch_deg = 0.0; pitch_deg <= 180.0; pitch_deg += 2.5) {
    for (double roll_deg = -177.5; roll_deg <= 180.0; roll_deg += 2.5) {
      const double pitch = pitch_deg * kDeg, roll = roll_deg * kDeg;
      const Eigen::Vector3d g = pad::gravityFromPitchRoll(pitch, roll);
      EXPECT_NEAR(g.norm(), 1.0, 1e-14);
      double p, r;
      pad::pitchRollFromGravity(3.0 * g, &p, &r);
      EXPECT_NEAR(p, pitch, 1e-12) << pitch_deg << " " << roll_deg;
      if (pitch_deg == 0.0 || pitch_deg == 180.0) {
        EXPECT_EQ(r, 0.0);  // undefined roll reports 0
      } else {
        EXPECT_NEAR(r, roll, 1e-12) << pitch_deg << " " << roll_deg;
      }
      EXPECT_TRUE(pad::gravityFromPitchRoll(p, r).isApprox(g, 1e-12));
    }
  }
}

TEST(CameraPose, StraightDownAndUp) {
  double p, r;
  pad::pitchRollFromGravity(Eigen::Vector3d(0, 0, 1), &p, &r);
  EXPECT_EQ(p, 0.0);
  EXPECT_EQ(r, 0.0);
  pad::pitchRollFromGravity(Eigen::Vector3d(1e-12, 0, -1), &p, &r);
  EXPECT_NEAR(p, M_PI, 1e-11);
  EXPECT_EQ(r, 0.0);
}

TEST(CameraPose, RollSignMeansRightSideDips) {
  // omega > 0: the camera's +x (right) axis has a downward component (g_x > 0).
  EXPECT_GT(pad::gravityFromPitchRoll(M_PI / 2, 10 * kDeg).x(), 0.0);
  EXPECT_NEAR(pad::gravityFromPitchRoll(M_PI / 2, M_PI).y(), -1.0, 1e-15);
  double p, r;
  pad::pitchRollFromGravity(Eigen::Vector3d(0, -1, 1e-3), &p, &r);
  EXPECT_NEAR(r, M_PI, 1e-12);  // (-pi, pi]: upside down is +pi
}

TEST(CameraPose, BadGravityIsAnError) {
  double p, r;
  EXPECT_THROW(pad::pitchRollFromGravity(Eigen::Vector3d::Zero(), &p, &r), pad::InputError);
  EXPECT_THROW(pad::pitchRollFromGravity(Eigen::Vector3d(NAN, 0, 1), &p, &r), pad::InputError);
  EXPECT_THROW(pad::pitchRollFromGravity(Eigen::Vector3d(INFINITY, 0, 1), &p, &r), pad::InputError);
}

TEST(CameraPose, WorldRotationMatchesAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), pitch(0.05, M_PI - 0.05), roll(-1.5, 1.5);
  for (int i = 0; i < 500; ++i) {
    const double y = yaw(rng), p = pitch(rng), r = roll(rng);
    const Eigen::Matrix3d R = pad::worldFromCameraRotation(y, p, r);
    EXPECT_TRUE((R.transpose() * R).isIdentity(1e-12));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = Eigen::Vector3d(2.0, -1.0, 1.37);
    const pad::CameraPose pose = pad::poseFromWorldTransform(T);
    EXPECT_NEAR(pose.pitch, p, 1e-12);
    EXPECT_NEAR(pose.roll, r, 1e-12);
    EXPECT_DOUBLE_EQ(pose.height, 1.37);
  }
  // Yaw 0, horizontal: the optical axis is world +x and image-right is world -y.
  const Eigen::Matrix3d R = pad::worldFromCameraRotation(0, M_PI / 2, 0);
  EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d(1, 0, 0), 1e-15));
  EXPECT_TRUE(R.col(0).isApprox(Eigen::Vector3d(0, -1, 0), 1e-15));
}

TEST(CameraPose, TwoFrameTransforms) {
  // tf path: orientation from the gravity frame, height from a separate floor frame.
  const Eigen::Matrix3d R = pad::worldFromCameraRotation(0.3, 80 * kDeg, -4 * kDeg);
  Eigen::Isometry3d T_floor_cam = Eigen::Isometry3d::Identity();
  T_floor_cam.translation() = Eigen::Vector3d(0.1, 0.0, 0.85);
  const pad::CameraPose pose = pad::poseFromGravityAlignedTransforms(R, T_floor_cam);
  EXPECT_NEAR(pose.pitch, 80 * kDeg, 1e-12);
  EXPECT_NEAR(pose.roll, -4 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(pose.height, 0.85);
}

TEST(PoseBins, OneBinningEverywhere) {
  using pad::PoseAxis;
  EXPECT_EQ(pad::poseBin(PoseAxis::kPitch, M_PI / 2), 9);
  EXPECT_EQ(pad::poseBin(PoseAxis::kPitch, 89.99 * kDeg), 8);
  EXPECT_EQ(pad::poseBin(PoseAxis::kRoll, -0.1 * kDeg), -1);
  EXPECT_EQ(pad::poseBin(PoseAxis::kRoll, 5 * kDeg), 1);
  EXPECT_EQ(pad::poseBin(PoseAxis::kHeight, 1.5), 15);
  EXPECT_EQ(pad::poseBin(PoseAxis::kHeight, 1.49), 14);
  EXPECT_EQ(pad::poseBinLabel(PoseAxis::kPitch, 9), "[90, 100) deg");
  EXPECT_EQ(pad::poseBinLabel(PoseAxis::kHeight, 14), "[1.4, 1.5) m");
  EXPECT_EQ(pad::parsePoseAxis("roll"), PoseAxis::kRoll);
  EXPECT_THROW(pad::parsePoseAxis("yaw"), pad::InputError);
  EXPECT_THROW(pad::poseBin(PoseAxis::kHeight, NAN), pad::InputError);
}
