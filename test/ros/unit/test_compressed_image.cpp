// CompressedImage decoding / encoding (colour jpeg / png, compressedDepth 16UC1 / 32FC1), no roscore.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/compressed_image.h"

namespace pose_aware_depth {
namespace {

using namespace ros_conv;

/// A smooth colour ramp (JPEG keeps smooth images close) with distinct R, G, B so a channel swap shows.
cv::Mat smoothRgb(int w = 64, int h = 48) {
  cv::Mat m(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) m.at<cv::Vec3b>(v, u) = cv::Vec3b(40 + 2 * u, 200 - 2 * v, 90);
  return m;
}

/// Depth 0.4 .. 8 m with a NaN hole and a zero.
cv::Mat testDepth(int w = 40, int h = 30) {
  cv::Mat d(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) d.at<float>(v, u) = 0.4f + 7.6f * (u + w * v) / float(w * h - 1);
  d.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(5, 6) = 0.0f;
  return d;
}

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double mx = 0.0;
  cv::minMaxLoc(d.reshape(1), nullptr, &mx);
  return mx;
}

TEST(CompressedImage, PngColourRoundTripIsExactAndRgbOrdered) {
  const cv::Mat rgb = smoothRgb();
  const auto msg = compressRgb(rgb, std_msgs::Header(), ColourCodec::kPng);
  EXPECT_EQ(msg->format, "rgb8; png compressed bgr8");
  cv::Mat out;
  ASSERT_TRUE(rgbFromCompressed(*msg, &out).ok());
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(maxAbsDiff(out, rgb), 0.0);
  // The payload is BGR as image_transport writes it: a plain imdecode sees B first.
  const cv::Mat raw = cv::imdecode(msg->data, cv::IMREAD_COLOR);
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 0)[0], 90);
}

TEST(CompressedImage, JpegColourRoundTripWithinMeasuredError) {
  const cv::Mat rgb = smoothRgb();
  const auto msg = compressRgb(rgb, std_msgs::Header(), ColourCodec::kJpeg, 95);
  EXPECT_EQ(msg->format, "rgb8; jpeg compressed bgr8");
  cv::Mat out;
  ASSERT_TRUE(rgbFromCompressed(*msg, &out).ok());
  // JPEG is lossy: measured 3 grey levels at quality 95 on this smooth ramp (printed); bound 8.
  // A swapped R/B would be off by >= 50 somewhere.
  const double err = maxAbsDiff(out, rgb);
  RecordProperty("jpeg_max_abs_error", std::to_string(err));
  std::printf("jpeg q95 max abs error: %.0f grey levels\n", err);
  EXPECT_LE(err, 8.0);
}

TEST(CompressedImage, PlainFormatStringsAndMonoDecode) {
  const cv::Mat rgb = smoothRgb();
  auto msg = compressRgb(rgb, std_msgs::Header(), ColourCodec::kPng);
  msg->format = "png";  // what older drivers write
  cv::Mat out;
  ASSERT_TRUE(rgbFromCompressed(*msg, &out).ok());
  EXPECT_EQ(maxAbsDiff(out, rgb), 0.0);
  cv::Mat grey(10, 12, CV_8UC1, cv::Scalar(77));
  auto mono = compressRgb(grey, std_msgs::Header(), ColourCodec::kJpeg);
  EXPECT_EQ(mono->format, "mono8; jpeg compressed mono8");
  mono->format = "jpeg";
  ASSERT_TRUE(rgbFromCompressed(*mono, &out).ok());
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_NEAR(out.at<cv::Vec3b>(5, 5)[0], 77, 2);
  EXPECT_EQ(out.at<cv::Vec3b>(5, 5)[0], out.at<cv::Vec3b>(5, 5)[2]);
}

TEST(CompressedImage, ColourProblemsNameTheFormat) {
  cv::Mat out;
  sensor_msgs::CompressedImage m;
  m.format = "jpeg";
  InputProblem p = rgbFromCompressed(m, &out);  // no data
  EXPECT_FALSE(p.ok());
  EXPECT_NE(p.what.find("no data"), std::string::npos);
  m.data = {1, 2, 3, 4, 5};
  p = rgbFromCompressed(m, &out);
  EXPECT_NE(p.what.find("cannot be decoded"), std::string::npos) << p.what;
  EXPECT_FALSE(p.fix.empty());
  m.format = "theora";
  p = rgbFromCompressed(m, &out);
  EXPECT_NE(p.what.find("'theora'"), std::string::npos) << p.what;
  const auto depth = compressDepth(testDepth(), std_msgs::Header());
  p = rgbFromCompressed(*depth, &out);
  EXPECT_NE(p.what.find("compressed depth, not colour"), std::string::npos) << p.what;
  EXPECT_THROW(throwIfProblem(p, "/camera/color/image_raw/compressed"), InputError);
  try {
    throwIfProblem(p, "/camera/color/image_raw/compressed");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/camera/color/image_raw/compressed: "), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("Fix: "), std::string::npos);
  }
}

TEST(CompressedImage, Depth16Uc1RoundTripWithinHalfAMillimetre) {
  const cv::Mat d = testDepth();
  const auto msg = compressDepth(d, std_msgs::Header(), CompressedDepthEncoding::k16UC1);
  EXPECT_EQ(msg->format, "16UC1; compressedDepth png");
  cv::Mat out;
  ASSERT_TRUE(depthFromCompressed(*msg, &out).ok());
  ASSERT_EQ(out.type(), CV_32FC1);
  ASSERT_EQ(out.size(), d.size());
  EXPECT_TRUE(std::isnan(out.at<float>(3, 4)));
  EXPECT_TRUE(std::isnan(out.at<float>(5, 6)));  // 0 is invalid too, never 0 m
  double worst = 0.0;
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u)
      if (d.at<float>(v, u) > 0.0f) worst = std::max(worst, std::abs(double(out.at<float>(v, u)) - d.at<float>(v, u)));
  EXPECT_LE(worst, 0.0005 + 1e-6);  // rounding to millimetres
  // "16UC1; compressedDepth" (older plugins, no codec word) decodes the same.
  msg->format = "16UC1; compressedDepth";
  cv::Mat out2;
  ASSERT_TRUE(depthFromCompressed(*msg, &out2).ok());
  EXPECT_EQ(cv::countNonZero(out2 == out), d.total() - 2);  // NaN != NaN, the rest equal
}

TEST(CompressedImage, Depth32Fc1InverseQuantisationMatchesThePluginsFormula) {
  const cv::Mat d = testDepth();
  const auto msg = compressDepth(d, std_msgs::Header(), CompressedDepthEncoding::k32FC1, 10.0, 100.0);
  EXPECT_EQ(msg->format, "32FC1; compressedDepth png");
  float a = 0, b = 0;
  std::memcpy(&a, msg->data.data() + 4, 4);
  std::memcpy(&b, msg->data.data() + 8, 4);
  EXPECT_FLOAT_EQ(a, 100.0f * 101.0f);
  EXPECT_FLOAT_EQ(b, 1.0f - a / 10.0f);
  // The PNG behind the header holds round(a / depth + b).
  const std::vector<std::uint8_t> png(msg->data.begin() + 12, msg->data.end());
  const cv::Mat levels = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(levels.type(), CV_16UC1);
  EXPECT_EQ(levels.at<std::uint16_t>(0, 0), static_cast<std::uint16_t>(std::lround(a / 0.4f + b)));
  EXPECT_EQ(levels.at<std::uint16_t>(3, 4), 0);
  cv::Mat out;
  ASSERT_TRUE(depthFromCompressed(*msg, &out).ok());
  EXPECT_TRUE(std::isnan(out.at<float>(3, 4)));
  EXPECT_TRUE(std::isnan(out.at<float>(5, 6)));
  // Rounding to a level costs at most half a level: depth^2 / (2 a) (3.2 mm at 8 m); bound that plus
  // 1e-5 relative for float arithmetic (measured worst 3.17 mm at 8 m, printed).
  double worst = 0.0;
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      const double z = d.at<float>(v, u);
      if (!(z > 0.0)) continue;
      worst = std::max(worst, std::abs(out.at<float>(v, u) - z));
      EXPECT_NEAR(out.at<float>(v, u), z, z * z / (2.0 * a) + 1e-5 * z) << u << "," << v;
    }
  std::printf("32FC1 compressedDepth worst error 0.4..8 m: %.2f mm\n", worst * 1e3);
  // Beyond depth_max: invalid, as the plugin sends it.
  cv::Mat far(2, 2, CV_32FC1, cv::Scalar(12.0f));
  ASSERT_TRUE(depthFromCompressed(*compressDepth(far, std_msgs::Header(), CompressedDepthEncoding::k32FC1), &out).ok());
  EXPECT_TRUE(std::isnan(out.at<float>(0, 0)));
}

TEST(CompressedImage, Plain16BitPngDepthIsMillimetres) {
  cv::Mat mm(4, 5, CV_16UC1, cv::Scalar(1500));
  mm.at<std::uint16_t>(1, 1) = 0;
  sensor_msgs::CompressedImage m;
  m.format = "16UC1; png compressed 16UC1";
  cv::imencode(".png", mm, m.data);
  cv::Mat out;
  ASSERT_TRUE(depthFromCompressed(m, &out).ok());
  EXPECT_FLOAT_EQ(out.at<float>(0, 0), 1.5f);
  EXPECT_TRUE(std::isnan(out.at<float>(1, 1)));
}

TEST(CompressedImage, DepthProblemsNameTheFormatAndFix) {
  cv::Mat out;
  // Colour given to the depth decoder.
  const auto colour = compressRgb(smoothRgb(), std_msgs::Header(), ColourCodec::kJpeg);
  InputProblem p = depthFromCompressed(*colour, &out);
  EXPECT_FALSE(p.ok());
  EXPECT_NE(p.what.find("is not depth"), std::string::npos) << p.what;
  // An 8-bit png is not depth either.
  const auto colour_png = compressRgb(smoothRgb(), std_msgs::Header(), ColourCodec::kPng);
  p = depthFromCompressed(*colour_png, &out);
  EXPECT_NE(p.what.find("expected 16-bit one-channel"), std::string::npos) << p.what;
  // RVL.
  auto msg = compressDepth(testDepth(), std_msgs::Header());
  msg->format = "16UC1; compressedDepth rvl";
  p = depthFromCompressed(*msg, &out);
  EXPECT_NE(p.what.find("RVL"), std::string::npos) << p.what;
  EXPECT_NE(p.fix.find("png"), std::string::npos);
  // Unknown declared encoding.
  msg->format = "8UC1; compressedDepth png";
  p = depthFromCompressed(*msg, &out);
  EXPECT_NE(p.what.find("'8UC1'"), std::string::npos) << p.what;
  // Truncated: header only, then header + garbage.
  msg->format = "16UC1; compressedDepth png";
  msg->data.resize(12);
  p = depthFromCompressed(*msg, &out);
  EXPECT_NE(p.what.find("12-byte header"), std::string::npos) << p.what;
  msg->data.insert(msg->data.end(), {9, 9, 9, 9});
  p = depthFromCompressed(*msg, &out);
  EXPECT_NE(p.what.find("cannot be decoded as PNG"), std::string::npos) << p.what;
  // 32FC1 with a zero depthQuantA (division by zero otherwise).
  auto inv = compressDepth(testDepth(), std_msgs::Header(), CompressedDepthEncoding::k32FC1);
  const float zero = 0.0f;
  std::memcpy(inv->data.data() + 4, &zero, 4);
  p = depthFromCompressed(*inv, &out);
  EXPECT_NE(p.what.find("unusable quantisation"), std::string::npos) << p.what;
  // Encoders refuse the wrong Mat types.
  EXPECT_THROW(compressDepth(cv::Mat(2, 2, CV_16UC1), std_msgs::Header()), InputError);
  EXPECT_THROW(compressRgb(cv::Mat(2, 2, CV_32FC3), std_msgs::Header()), InputError);
}

}  // namespace
}  // namespace pose_aware_depth
