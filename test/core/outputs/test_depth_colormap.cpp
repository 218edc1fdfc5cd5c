// Colourised depth: turbo over a fixed range, invalid depth black, range errors named.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/outputs/depth_colormap.h"
#include "pose_aware_depth/core/base/error.h"

namespace pad = pose_aware_depth;

TEST(DepthColormap, TurboOverTheRangeInvalidBlack) {
  cv::Mat d(2, 4, CV_32FC1);
  d.at<float>(0, 0) = 1.0f;   // min -> turbo's first entry
  d.at<float>(0, 1) = 10.0f;  // max -> its last
  d.at<float>(0, 2) = 0.2f;   // below: clamped to min
  d.at<float>(0, 3) = 50.0f;  // above: clamped to max
  d.at<float>(1, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(1, 1) = std::numeric_limits<float>::infinity();
  d.at<float>(1, 2) = 0.0f;
  d.at<float>(1, 3) = 5.5f;  // the middle
  const cv::Mat c = pad::colorizeDepth(d, 1.0, 10.0);
  ASSERT_EQ(c.type(), CV_8UC3);
  ASSERT_EQ(c.size(), d.size());
  cv::Mat lut(1, 256, CV_8UC1), turbo;
  for (int i = 0; i < 256; ++i) lut.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(lut, turbo, cv::COLORMAP_TURBO);
  EXPECT_EQ(c.at<cv::Vec3b>(0, 0), turbo.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 1), turbo.at<cv::Vec3b>(0, 255));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 2), turbo.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 3), turbo.at<cv::Vec3b>(0, 255));
  EXPECT_EQ(c.at<cv::Vec3b>(1, 3), turbo.at<cv::Vec3b>(0, 128));  // (5.5 - 1) / 9 * 255 = 127.5 -> 128
  for (int u = 0; u < 3; ++u) EXPECT_EQ(c.at<cv::Vec3b>(1, u), cv::Vec3b(0, 0, 0)) << u;
  // Turbo's ends are not black, so black means invalid only; near is blue (B > R), far is red (R > B).
  EXPECT_GT(c.at<cv::Vec3b>(0, 0)[0], c.at<cv::Vec3b>(0, 0)[2]);
  EXPECT_GT(c.at<cv::Vec3b>(0, 1)[2], c.at<cv::Vec3b>(0, 1)[0]);
}

TEST(DepthColormap, BadRangeOrTypeIsAnError) {
  const cv::Mat d(2, 2, CV_32FC1, cv::Scalar(2.0f));
  EXPECT_THROW(pad::colorizeDepth(d, 5.0, 5.0), pad::InputError);
  EXPECT_THROW(pad::colorizeDepth(d, 6.0, 5.0), pad::InputError);
  EXPECT_THROW(pad::colorizeDepth(d, -1.0, 5.0), pad::InputError);
  EXPECT_THROW(pad::colorizeDepth(d, 1.0, std::numeric_limits<double>::infinity()), pad::InputError);
  EXPECT_THROW(pad::colorizeDepth(cv::Mat(2, 2, CV_64FC1), 1.0, 5.0), pad::InputError);
  EXPECT_NE(pad::colorizeRangeProblem(3.0, 2.0).find("colorized_min_m"), std::string::npos);
  EXPECT_TRUE(pad::colorizeRangeProblem(1.0, 10.0).empty());
}
