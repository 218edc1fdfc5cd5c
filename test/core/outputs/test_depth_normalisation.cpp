// Depth targets: the [1, 10] m range, the normalisation to [-1, 1] and back, and the target mask.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"

namespace pad = pose_aware_depth;

TEST(DepthNormalisation, RangeAndEndpoints) {
  EXPECT_EQ(pad::kMinDepthM, 1.0);
  EXPECT_EQ(pad::kMaxDepthM, 10.0);
  EXPECT_EQ(pad::normaliseDepth(1.0), -1.0);  // exact in double: (0 / 9 - 0.5) * 2
  EXPECT_EQ(pad::normaliseDepth(10.0), 1.0);
  EXPECT_EQ(pad::normaliseDepth(5.5), 0.0);
  EXPECT_EQ(pad::denormaliseDepth(-1.0), 1.0);
  EXPECT_EQ(pad::denormaliseDepth(1.0), 10.0);
  EXPECT_EQ(pad::denormaliseDepth(0.0), 5.5);
  // Hand values: 2.8 m -> (1.8 / 9 - 0.5) * 2 = -0.6; outside the range the map is simply extended.
  EXPECT_NEAR(pad::normaliseDepth(2.8), -0.6, 1e-15);
  EXPECT_NEAR(pad::normaliseDepth(0.1), -1.2, 1e-15);
  EXPECT_NEAR(pad::normaliseDepth(19.0), 3.0, 1e-15);
  EXPECT_TRUE(std::isnan(pad::normaliseDepth(NAN)));
  EXPECT_TRUE(std::isnan(pad::denormaliseDepth(NAN)));
}

TEST(DepthNormalisation, RoundTrip) {
  double worst = 0.0;
  for (double y = 0.5; y <= 12.0; y += 0.0137) {
    worst = std::max(worst, std::abs(pad::denormaliseDepth(pad::normaliseDepth(y)) - y) / y);
  }
  EXPECT_LT(worst, 1e-15);  // measured: a few ulp at most
  for (double yn = -1.0; yn <= 1.0; yn += 0.01) {
    EXPECT_NEAR(pad::normaliseDepth(pad::denormaliseDepth(yn)), yn, 1e-15);
  }
}

TEST(DepthNormalisation, ValidTargets) {
  EXPECT_TRUE(pad::isValidDepthTarget(1.0));   // both ends included
  EXPECT_TRUE(pad::isValidDepthTarget(10.0));
  EXPECT_TRUE(pad::isValidDepthTarget(5.5));
  EXPECT_FALSE(pad::isValidDepthTarget(0.999));
  EXPECT_FALSE(pad::isValidDepthTarget(10.001));
  EXPECT_FALSE(pad::isValidDepthTarget(0.0));
  EXPECT_FALSE(pad::isValidDepthTarget(-3.0));
  EXPECT_FALSE(pad::isValidDepthTarget(NAN));
  EXPECT_FALSE(pad::isValidDepthTarget(INFINITY));
}

TEST(DepthNormalisation, ImagesKeepNaNAndMatchTheScalarFunctions) {
  cv::Mat d(2, 4, CV_32FC1);
  d.at<float>(0, 0) = 1.0f;
  d.at<float>(0, 1) = 10.0f;
  d.at<float>(0, 2) = 5.5f;
  d.at<float>(0, 3) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(1, 0) = 0.5f;
  d.at<float>(1, 1) = 12.0f;
  d.at<float>(1, 2) = std::numeric_limits<float>::infinity();
  d.at<float>(1, 3) = 3.3f;
  const cv::Mat n = pad::normaliseDepthImage(d);
  ASSERT_EQ(n.type(), CV_32FC1);
  ASSERT_EQ(n.size(), d.size());
  EXPECT_EQ(n.at<float>(0, 0), -1.0f);
  EXPECT_EQ(n.at<float>(0, 1), 1.0f);
  EXPECT_EQ(n.at<float>(0, 2), 0.0f);
  EXPECT_TRUE(std::isnan(n.at<float>(0, 3)));
  EXPECT_EQ(n.at<float>(1, 0), static_cast<float>(pad::normaliseDepth(0.5)));
  EXPECT_EQ(n.at<float>(1, 2), std::numeric_limits<float>::infinity());
  EXPECT_EQ(n.at<float>(1, 3), static_cast<float>(pad::normaliseDepth(3.3f)));
  const cv::Mat back = pad::denormaliseDepthImage(n);
  for (int i = 0; i < 8; ++i) {
    const float a = d.at<float>(i / 4, i % 4), b = back.at<float>(i / 4, i % 4);
    if (std::isnan(a)) {
      EXPECT_TRUE(std::isnan(b));
    } else if (std::isfinite(a)) {
      EXPECT_NEAR(b, a, 2e-6f * a);  // two float roundings: measured <= 1 ulp
    }
  }
  const cv::Mat m = pad::depthTargetMask(d);
  ASSERT_EQ(m.type(), CV_8UC1);
  const uchar want[8] = {255, 255, 255, 0, 0, 0, 0, 255};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(m.at<uchar>(i / 4, i % 4), want[i]) << i;
  // A region of interest (non-continuous) works like a compact image.
  cv::Mat big(10, 10, CV_32FC1, cv::Scalar(2.0f));
  const cv::Mat roi = big(cv::Rect(2, 3, 4, 5));
  EXPECT_EQ(cv::countNonZero(pad::normaliseDepthImage(roi) == static_cast<float>(pad::normaliseDepth(2.0))), 20);
}

TEST(DepthNormalisation, BadImagesAreInputErrors) {
  auto expectError = [](auto f, const char* what) {
    try {
      f();
      ADD_FAILURE() << "no InputError";
    } catch (const pad::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError([] { pad::normaliseDepthImage(cv::Mat()); }, "depth image to normalise is empty");
  expectError([] { pad::normaliseDepthImage(cv::Mat(2, 2, CV_64FC1, cv::Scalar(1))); },
              "depth image to normalise has type CV_64FC1");
  expectError([] { pad::denormaliseDepthImage(cv::Mat(2, 2, CV_32FC3, cv::Scalar(1))); },
              "normalised depth image to convert back to metres has type CV_32FC3");
  expectError([] { pad::depthTargetMask(cv::Mat(2, 2, CV_16UC1, cv::Scalar(1))); },
              "depth image for the target mask has type CV_16UC1");
}

// ---- DepthRange: the contract's range and normalisation (robot models: [0.25, 10] m, log) ----

TEST(DepthRange, PaperRangeEqualsTheFreeFunctionsBitForBit) {
  const pad::DepthRange r = pad::DepthRange::paper();
  for (double y = 0.2; y <= 12.0; y += 0.0371) {
    EXPECT_EQ(r.normalise(y), pad::normaliseDepth(y)) << y;
    EXPECT_EQ(r.isValidTarget(y), pad::isValidDepthTarget(y)) << y;
  }
  for (double yn = -1.2; yn <= 1.2; yn += 0.013) EXPECT_EQ(r.denormalise(yn), pad::denormaliseDepth(yn)) << yn;
}

TEST(DepthRange, LogNormalisationEndpointsAndRoundTrip) {
  const pad::DepthRange r = pad::DepthRange::robot();
  EXPECT_EQ(r.min_m, 0.25);
  EXPECT_EQ(r.max_m, 10.0);
  EXPECT_EQ(r.normalisation, pad::DepthNormalisation::kLog);
  EXPECT_NEAR(r.normalise(0.25), -1.0, 1e-15);
  EXPECT_NEAR(r.normalise(10.0), 1.0, 1e-15);
  // The geometric mean sqrt(0.25 * 10) = 1.581 m is the middle of the output range.
  EXPECT_NEAR(r.normalise(std::sqrt(2.5)), 0.0, 1e-15);
  // Hand value: 1 m -> (ln 4 / ln 40 - 0.5) * 2 = (1.3862944 / 3.6888795 - 0.5) * 2 = -0.2483927.
  EXPECT_NEAR(r.normalise(1.0), (std::log(4.0) / std::log(40.0) - 0.5) * 2.0, 1e-15);
  EXPECT_NEAR(r.normalise(1.0), -0.2483927, 1e-7);
  double worst = 0.0;
  for (double y = 0.2; y <= 12.0; y += 0.0137) {
    worst = std::max(worst, std::abs(r.denormalise(r.normalise(y)) - y) / y);
  }
  EXPECT_LT(worst, 1e-14);  // measured: a few ulp (exp / log)
  EXPECT_TRUE(r.isValidTarget(0.25));
  EXPECT_TRUE(r.isValidTarget(10.0));
  EXPECT_FALSE(r.isValidTarget(0.2499));
  EXPECT_FALSE(r.isValidTarget(NAN));
  EXPECT_TRUE(std::isnan(r.normalise(NAN)));
  // Relative error: equal ratios give equal normalised distances anywhere in the range.
  EXPECT_NEAR(r.normalise(0.33) - r.normalise(0.3), r.normalise(8.8) - r.normalise(8.0), 1e-14);
}

TEST(DepthRange, ParseAndErrors) {
  const pad::DepthRange r = pad::parseDepthRangeText("0.25,10", pad::DepthNormalisation::kLog, "--depth-range");
  EXPECT_EQ(r, pad::DepthRange::robot());
  EXPECT_EQ(pad::parseDepthNormalisation("log_to_tanh_range"), pad::DepthNormalisation::kLog);
  EXPECT_EQ(pad::parseDepthNormalisation("linear"), pad::DepthNormalisation::kLinear);
  EXPECT_STREQ(pad::depthNormalisationContractName(pad::DepthNormalisation::kLinear), "linear_to_tanh_range");
  EXPECT_EQ(r.describe(), "[0.25, 10] m, log");
  auto error = [](const std::string& text) {
    try {
      pad::parseDepthRangeText(text, pad::DepthNormalisation::kLinear, "--depth-range");
    } catch (const pad::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("0.25").find("is not MIN,MAX in metres"), std::string::npos);
  EXPECT_NE(error("a,10").find("is not MIN,MAX"), std::string::npos);
  EXPECT_NE(error("0.25,10x").find("is not MIN,MAX"), std::string::npos);
  EXPECT_NE(error("0,10").find("0 < min < max"), std::string::npos);
  EXPECT_NE(error("5,2").find("0 < min < max"), std::string::npos);
  EXPECT_NE(error("1,inf").find("0 < min < max"), std::string::npos);
  EXPECT_THROW(pad::parseDepthNormalisation("sqrt"), pad::InputError);
}
