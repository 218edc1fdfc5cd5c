#include <cmath>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/base/error.h"

using pose_aware_depth::CameraIntrinsics;
using pose_aware_depth::InputError;
using pose_aware_depth::PixelRect;

TEST(CameraModel, CentredPrincipalPoint) {
  const CameraIntrinsics k = CameraIntrinsics::centred(320, 240, 300.0);
  EXPECT_DOUBLE_EQ(k.cx, 159.5);
  EXPECT_DOUBLE_EQ(k.cy, 119.5);
  EXPECT_TRUE(k.problem().empty());
  EXPECT_TRUE((k.K() * k.Kinv()).isIdentity(1e-12));
}

TEST(CameraModel, ResizeIsPixelCentreAligned) {
  // Halving a 320-wide image: source pixel centres 0 and 1 average into target pixel 0, whose centre
  // is at source u = 0.5. A centred principal point stays centred.
  const CameraIntrinsics k = CameraIntrinsics::centred(320, 240, 300.0);
  const CameraIntrinsics h = k.resized(160, 120);
  EXPECT_DOUBLE_EQ(h.fx, 150.0);
  EXPECT_DOUBLE_EQ(h.fy, 150.0);
  EXPECT_DOUBLE_EQ(h.cx, 79.5);
  EXPECT_DOUBLE_EQ(h.cy, 59.5);
  // A ray through a source point maps to the same ray: u' = (u + 0.5) sx - 0.5.
  CameraIntrinsics off = k;
  off.cx = 170.25;
  const CameraIntrinsics r = off.resized(480, 360);
  const double u = 17.0, u_new = (u + 0.5) * 1.5 - 0.5;
  EXPECT_NEAR((u - off.cx) / off.fx, (u_new - r.cx) / r.fx, 1e-12);
}

TEST(CameraModel, CentreCropToAspect) {
  const PixelRect wide = pose_aware_depth::centreCropToAspect(640, 360, 4, 3);  // 16:9 -> 4:3
  EXPECT_EQ(wide.width, 480);
  EXPECT_EQ(wide.height, 360);
  EXPECT_EQ(wide.x, 80);
  EXPECT_EQ(wide.y, 0);
  const PixelRect tall = pose_aware_depth::centreCropToAspect(300, 300, 4, 3);
  EXPECT_EQ(tall.width, 300);
  EXPECT_EQ(tall.height, 225);
  EXPECT_EQ(tall.y, 37);
  const PixelRect same = pose_aware_depth::centreCropToAspect(320, 240, 160, 120);
  EXPECT_EQ(same.width, 320);
  EXPECT_EQ(same.height, 240);
  CameraIntrinsics k = CameraIntrinsics::centred(640, 360, 500.0);
  const CameraIntrinsics c = k.cropped(wide);
  EXPECT_DOUBLE_EQ(c.cx, k.cx - 80.0);
  EXPECT_DOUBLE_EQ(c.cy, k.cy);
  EXPECT_EQ(c.width, 480);
  EXPECT_THROW(k.cropped(PixelRect{600, 0, 100, 10}), InputError);
  EXPECT_THROW(pose_aware_depth::centreCropToAspect(0, 10, 4, 3), InputError);
}

TEST(CameraModel, FlipIsExactForAnyPrincipalPoint) {
  CameraIntrinsics k = CameraIntrinsics::centred(320, 240, 300.0);
  k.cx = 150.0;
  const CameraIntrinsics f = k.flippedHorizontally();
  EXPECT_DOUBLE_EQ(f.cx, 169.0);
  // Pixel u maps to W - 1 - u and its ray's x flips sign.
  const double u = 40.0;
  EXPECT_NEAR((u - k.cx) / k.fx, -((319.0 - u) - f.cx) / f.fx, 1e-12);
  EXPECT_DOUBLE_EQ(f.flippedHorizontally().cx, k.cx);
}

TEST(CameraModel, ValidationNamesTheField) {
  CameraIntrinsics k = CameraIntrinsics::centred(320, 240, 300.0);
  k.fx = 0.0;
  EXPECT_NE(k.problem().find("fx"), std::string::npos);
  EXPECT_THROW(k.validate(), InputError);
  k = CameraIntrinsics::centred(320, 240, 300.0);
  k.fy = std::nan("");
  EXPECT_NE(k.problem().find("fy"), std::string::npos);
  k = CameraIntrinsics::centred(320, 240, 300.0);
  k.cx = INFINITY;
  EXPECT_NE(k.problem().find("cx"), std::string::npos);
  k = CameraIntrinsics::centred(0, 240, 300.0);
  EXPECT_NE(k.problem().find("size"), std::string::npos);
  try {
    k.validate("camera_info");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("camera_info: ", 0), 0u);
  }
  EXPECT_THROW(CameraIntrinsics::centred(320, 240, 300.0).resized(0, 10), InputError);
}
