// Floor-mask agreement (floor_mask_agreement.h): the true floor from ground truth and the true pose,
// a mask's precision and recall against it, and its bad inputs.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/evaluation/floor_mask_agreement.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

TEST(FloorMaskAgreement, PrecisionAndRecallAgainstTheTrueFloor) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(40, 30, 30.0);
  pad::CameraPose pose;
  pose.pitch = 70 * pad::test_support::kDeg;
  pose.height = 1.2;
  // Ground truth: the floor everywhere it is in view, a box 0.3 m high on the left third.
  cv::Mat gt = pad::test_support::floorDepth(k, pose);
  int floor_px = 0;
  for (int v = 0; v < gt.rows; ++v) {
    for (int u = 0; u < gt.cols; ++u) {
      float& z = gt.at<float>(v, u);
      if (!std::isfinite(z)) {
        z = 5.0f;  // a wall where the ray does not go down
      } else if (u < 13) {
        z *= (1.2f - 0.3f) / 1.2f;
      } else {
        ++floor_px;
      }
    }
  }
  // A mask taking the lower half of the image: on the floor except the box's part.
  cv::Mat mask = cv::Mat::zeros(gt.size(), CV_8UC1);
  mask.rowRange(15, 30).setTo(1);
  int expect_both = 0;
  for (int v = 15; v < 30; ++v) expect_both += gt.cols - 13;
  const pad::FloorMaskAgreement a = pad::floorMaskAgreement(mask, gt, k, pose);
  EXPECT_EQ(a.floor_pixels, floor_px);
  EXPECT_EQ(a.mask_pixels, 15 * 40);
  EXPECT_EQ(a.both, expect_both);
  EXPECT_NEAR(a.precision, expect_both / 600.0, 1e-12);
  EXPECT_NEAR(a.recall, static_cast<double>(expect_both) / floor_px, 1e-12);
  EXPECT_NEAR(a.floor_fraction, floor_px / 1200.0, 1e-12);
  // No mask: precision undefined, recall 0; a wrong pose finds no floor.
  const pad::FloorMaskAgreement none = pad::floorMaskAgreement(cv::Mat(), gt, k, pose);
  EXPECT_TRUE(std::isnan(none.precision));
  EXPECT_EQ(none.recall, 0.0);
  pad::CameraPose high = pose;
  high.height = 1.5;
  EXPECT_EQ(pad::floorMaskAgreement(mask, gt, k, high).floor_pixels, 0);
  EXPECT_THROW(pad::floorMaskAgreement(mask, cv::Mat(29, 40, CV_32FC1), k, pose), pad::InputError);
  EXPECT_THROW(pad::floorMaskAgreement(cv::Mat(30, 40, CV_32FC1), gt, k, pose), pad::InputError);
  EXPECT_THROW(pad::floorMaskAgreement(mask, gt, k, pose, 0.0), pad::InputError);
}
