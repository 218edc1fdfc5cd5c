// ROS message <-> core conversions and their input checks (no roscore).
#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <ros/serialization.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/ros/conversions.h"
#include "ros_test_support.h"

namespace pose_aware_depth {
namespace {

namespace enc = sensor_msgs::image_encodings;
using namespace ros_conv;

cv::Mat testRgb(int w = 8, int h = 6) {
  cv::Mat m(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) m.at<cv::Vec3b>(v, u) = cv::Vec3b(10 * u + v, 200 - 7 * v, (u * v) % 251);
  return m;
}

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double mx = 0.0;
  cv::minMaxLoc(d.reshape(1), nullptr, &mx);
  return mx;
}

TEST(RosConversions, ImuFieldsOrderAndOrientationFlag) {
  sensor_msgs::Imu m;
  m.header.stamp = ros::Time(12, 500000000);
  m.angular_velocity.x = 0.1;
  m.angular_velocity.y = -0.2;
  m.angular_velocity.z = 0.3;
  m.linear_acceleration.x = 1.0;
  m.linear_acceleration.y = 2.0;
  m.linear_acceleration.z = 9.0;
  m.orientation.x = 0.1;
  m.orientation.y = 0.2;
  m.orientation.z = 0.3;
  m.orientation.w = 0.9;
  m.orientation_covariance[0] = -1.0;
  ImuMeasurement s = imuFromMsg(m);
  EXPECT_DOUBLE_EQ(s.stamp_s, 12.5);
  EXPECT_EQ(s.angular_velocity, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_EQ(s.linear_acceleration, Eigen::Vector3d(1.0, 2.0, 9.0));
  EXPECT_FALSE(s.has_orientation);  // REP 145: covariance[0] = -1 means "no orientation"
  // geometry_msgs (x, y, z, w) -> Eigen (w, x, y, z).
  EXPECT_DOUBLE_EQ(s.orientation.w(), 0.9);
  EXPECT_DOUBLE_EQ(s.orientation.x(), 0.1);
  EXPECT_DOUBLE_EQ(s.orientation.z(), 0.3);
  m.orientation_covariance[0] = 0.0;  // "covariance unknown" still carries an orientation
  EXPECT_TRUE(imuFromMsg(m).has_orientation);
}

TEST(RosConversions, EveryColourEncodingGivesTheSameRgb) {
  const cv::Mat rgb = testRgb();
  const std_msgs::Header h = test::header(ros::Time(1));
  for (const std::string e : {enc::RGB8, enc::BGR8, enc::RGBA8, enc::BGRA8}) {
    const sensor_msgs::ImagePtr msg = test::imageMsg(rgb, h, e);
    cv::Mat out;
    ASSERT_TRUE(rgbFromImage(msg, &out).ok()) << e;
    EXPECT_EQ(out.type(), CV_8UC3) << e;
    EXPECT_EQ(maxAbsDiff(out, rgb), 0.0) << e;
  }
  // rgb8 is shared, not copied.
  const sensor_msgs::ImagePtr msg = test::imageMsg(rgb, h, enc::RGB8);
  cv::Mat shared;
  ASSERT_TRUE(rgbFromImage(msg, &shared).ok());
  EXPECT_EQ(static_cast<const void*>(shared.data), static_cast<const void*>(msg->data.data()));
  // mono8: grey replicated into three channels.
  cv::Mat grey, expected, out;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  cv::cvtColor(grey, expected, cv::COLOR_GRAY2RGB);
  ASSERT_TRUE(rgbFromImage(test::imageMsg(rgb, h, enc::MONO8), &out).ok());
  EXPECT_EQ(maxAbsDiff(out, expected), 0.0);
}

TEST(RosConversions, RowPaddingIsHonoured) {
  const cv::Mat rgb = testRgb(5, 4);
  sensor_msgs::ImagePtr msg(new sensor_msgs::Image);
  msg->width = 5;
  msg->height = 4;
  msg->encoding = enc::RGB8;
  msg->step = 5 * 3 + 7;  // padded rows
  msg->data.assign(msg->step * 4, 0);
  for (int v = 0; v < 4; ++v) std::memcpy(msg->data.data() + v * msg->step, rgb.ptr(v), 15);
  cv::Mat out;
  ASSERT_TRUE(rgbFromImage(msg, &out).ok());
  EXPECT_EQ(maxAbsDiff(out, rgb), 0.0);
}

TEST(RosConversions, GroundTruthDepthWithAnOddStep) {
  // Found by fuzz_ros_messages: a 16UC1 step that is not a multiple of 2 bytes made cv::Mat throw.
  sensor_msgs::Image m;
  m.encoding = "16UC1";
  m.width = 3;
  m.height = 2;
  m.step = 7;  // 6 bytes of pixels + 1 byte of padding per row
  m.data.assign(m.step * m.height, 0);
  const std::uint16_t mm[2][3] = {{1000, 0, 2500}, {65535, 1, 400}};
  for (int v = 0; v < 2; ++v) std::memcpy(m.data.data() + m.step * v, mm[v], sizeof(mm[v]));
  cv::Mat d;
  std::string why;
  ASSERT_TRUE(depthGroundTruthFromMsg(m, &d, &why)) << why;
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 1.0f);
  EXPECT_TRUE(std::isnan(d.at<float>(0, 1)));  // 0 mm: invalid (REP 118)
  EXPECT_FLOAT_EQ(d.at<float>(0, 2), 2.5f);
  EXPECT_FLOAT_EQ(d.at<float>(1, 2), 0.4f);
}

TEST(RosConversions, BadImagesAreProblemsWithAFix) {
  const cv::Mat rgb = testRgb();
  const std_msgs::Header h = test::header(ros::Time(1));
  cv::Mat out;
  for (const std::string e : {std::string("16UC1"), std::string(enc::BAYER_RGGB8), std::string(enc::RGB16),
                              std::string("32FC1"), std::string("")}) {
    const InputProblem p = rgbFromImage(test::imageMsg(rgb, h, e), &out);
    EXPECT_FALSE(p.ok()) << e;
    EXPECT_NE(p.what.find("unsupported encoding '" + e + "'"), std::string::npos) << p.what;
    EXPECT_NE(p.fix.find("rgb8"), std::string::npos);
    EXPECT_NE(p.fix.find("image_proc"), std::string::npos);
  }
  sensor_msgs::ImagePtr short_msg = test::imageMsg(rgb, h, enc::RGB8);
  short_msg->data.resize(short_msg->data.size() - 1);
  InputProblem p = rgbFromImage(short_msg, &out);
  EXPECT_FALSE(p.ok());
  EXPECT_NE(p.what.find("inconsistent image"), std::string::npos) << p.what;
  sensor_msgs::ImagePtr bad_step = test::imageMsg(rgb, h, enc::RGB8);
  bad_step->step = 3;
  EXPECT_FALSE(rgbFromImage(bad_step, &out).ok());
  sensor_msgs::ImagePtr empty(new sensor_msgs::Image);
  empty->encoding = enc::RGB8;
  p = rgbFromImage(empty, &out);
  EXPECT_FALSE(p.ok());
  EXPECT_NE(p.what.find("empty image"), std::string::npos);
}

// The byte count in the message follows the actual step: a 160x120 rgb8 image with step 487 needs
// 487 * 120 = 58440 bytes (it used to say 480 * 120 = 57600).
TEST(RosConversions, StepMessageComputesTheBytesFromTheActualStep) {
  sensor_msgs::ImagePtr msg(new sensor_msgs::Image);
  msg->width = 160;
  msg->height = 120;
  msg->encoding = enc::RGB8;
  msg->step = 487;
  msg->data.assign(57600, 0);
  cv::Mat out;
  const InputProblem p = rgbFromImage(msg, &out);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.what.find("needs step >= 480 and step * height = 58440 bytes, got step 487 and 57600 bytes"),
            std::string::npos) << p.what;
  msg->data.assign(58440, 0);
  EXPECT_TRUE(rgbFromImage(msg, &out).ok());
  EXPECT_EQ(out.size(), cv::Size(160, 120));
}

// Sizes beyond the image limits are refused by their header fields alone (the data may be any size),
// and encodings with control bytes are escaped in the message.
TEST(RosConversions, HugeOrHostileImageHeadersAreProblems) {
  sensor_msgs::ImagePtr msg(new sensor_msgs::Image);
  msg->width = 4000000000u;
  msg->height = 1;
  msg->encoding = enc::MONO8;
  msg->step = 4000000000u;
  cv::Mat out;
  InputProblem p = rgbFromImage(msg, &out);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.what.find("side longer than 65536"), std::string::npos) << p.what;
  msg->width = 10000;
  msg->height = 10000;
  msg->step = 10000;
  p = rgbFromImage(msg, &out);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.what.find("more than 67108864 pixels"), std::string::npos) << p.what;
  msg->encoding = std::string("rgb8\x1b[2J", 8);
  p = rgbFromImage(msg, &out);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.what.find("'rgb8\\x1B[2J'"), std::string::npos) << p.what;
}

template <class M>
std::vector<std::uint8_t> wire(const M& msg) {
  std::vector<std::uint8_t> bytes(ros::serialization::serializationLength(msg));
  ros::serialization::OStream os(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  ros::serialization::serialize(os, msg);
  return bytes;
}

void putU32(std::vector<std::uint8_t>* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// A corrupt length must be refused before ROS's deserializer resizes an array to it (it allocates
// first and checks the bytes afterwards: 4 GB for a 4-byte lie).
TEST(RosConversions, DecodeMessageChecksEveryLengthFirst) {
  const std_msgs::Header h = test::header(ros::Time(3, 500));
  const sensor_msgs::ImagePtr img = test::imageMsg(testRgb(), h, enc::RGB8);
  std::vector<std::uint8_t> b = wire(*img);
  sensor_msgs::Image back;
  std::string why;
  ASSERT_TRUE(decodeMessage(WireType::kImage, b.data(), b.size(), &back, &why)) << why;
  EXPECT_EQ(back.data, img->data);
  EXPECT_EQ(back.encoding, img->encoding);
  EXPECT_EQ(back.header.stamp, img->header.stamp);
  // The data length (the last uint32 before the pixels) claims 4 GB.
  std::vector<std::uint8_t> lie = b;
  putU32(&lie, b.size() - img->data.size() - 4, 0xFFFFFFF0u);
  EXPECT_FALSE(decodeMessage(WireType::kImage, lie.data(), lie.size(), &back, &why));
  EXPECT_NE(why.find("data: length 4294967280"), std::string::npos) << why;
  // Truncated by one byte, one byte too many, and the wrong type.
  EXPECT_FALSE(decodeMessage(WireType::kImage, b.data(), b.size() - 1, &back, &why));
  std::vector<std::uint8_t> longer = b;
  longer.push_back(0);
  EXPECT_FALSE(decodeMessage(WireType::kImage, longer.data(), longer.size(), &back, &why));
  EXPECT_NE(why.find("1 bytes after the end"), std::string::npos) << why;
  sensor_msgs::Imu imu;
  EXPECT_FALSE(decodeMessage(WireType::kImu, b.data(), b.size(), &imu, &why));

  const CameraIntrinsics k{300.0, 310.0, 159.5, 119.0, 320, 240};
  const std::vector<std::uint8_t> ci = wire(*test::infoMsg(k, h));
  sensor_msgs::CameraInfo info;
  ASSERT_TRUE(decodeMessage(WireType::kCameraInfo, ci.data(), ci.size(), &info, &why)) << why;
  EXPECT_EQ(info.K[0], 300.0);

  tf2_msgs::TFMessage tf;
  tf.transforms.resize(2);
  tf.transforms[0].child_frame_id = "camera";
  tf.transforms[1].header.frame_id = "odom";
  std::vector<std::uint8_t> tb = wire(tf);
  tf2_msgs::TFMessage tf_back;
  ASSERT_TRUE(decodeMessage(WireType::kTfMessage, tb.data(), tb.size(), &tf_back, &why)) << why;
  ASSERT_EQ(tf_back.transforms.size(), 2u);
  EXPECT_EQ(tf_back.transforms[0].child_frame_id, "camera");
  putU32(&tb, 0, 0x7FFFFFFFu);  // 2^31 transforms of >= 76 bytes each
  EXPECT_FALSE(decodeMessage(WireType::kTfMessage, tb.data(), tb.size(), &tf_back, &why));
  EXPECT_NE(why.find("transforms: length 2147483647"), std::string::npos) << why;
}

TEST(RosConversions, CameraInfoIntrinsicsAndChecks) {
  const CameraIntrinsics k{300.0, 310.0, 159.5, 119.0, 320, 240};
  const std_msgs::Header h = test::header(ros::Time(1));
  sensor_msgs::CameraInfoPtr info = test::infoMsg(k, h);
  CameraInfoResult r = intrinsicsFromCameraInfo(*info, 320, 240);
  ASSERT_TRUE(r.problem.ok()) << r.problem.what;
  EXPECT_EQ(r.intrinsics.fx, 300.0);
  EXPECT_EQ(r.intrinsics.fy, 310.0);
  EXPECT_EQ(r.intrinsics.cx, 159.5);
  EXPECT_EQ(r.intrinsics.cy, 119.0);
  EXPECT_EQ(r.intrinsics.width, 320);
  EXPECT_FALSE(r.distortion_nonzero);

  // P (the rectified intrinsics) wins over K when set.
  sensor_msgs::CameraInfo p_info = *info;
  p_info.P[0] = 290.0;
  p_info.P[2] = 158.0;
  r = intrinsicsFromCameraInfo(p_info, 320, 240);
  ASSERT_TRUE(r.problem.ok());
  EXPECT_TRUE(r.used_projection);
  EXPECT_EQ(r.intrinsics.fx, 290.0);
  EXPECT_EQ(r.intrinsics.cx, 158.0);
  // P all zero (some drivers): K is used.
  p_info.P.fill(0.0);
  r = intrinsicsFromCameraInfo(p_info, 320, 240);
  ASSERT_TRUE(r.problem.ok());
  EXPECT_FALSE(r.used_projection);
  EXPECT_EQ(r.intrinsics.fx, 300.0);

  // Size unlike the image.
  r = intrinsicsFromCameraInfo(*info, 640, 480);
  EXPECT_FALSE(r.problem.ok());
  EXPECT_NE(r.problem.what.find("camera_info size 320x240 differs from the image's 640x480"), std::string::npos)
      << r.problem.what;
  EXPECT_NE(r.problem.fix.find("image_proc/resize"), std::string::npos);

  // Zero K.
  sensor_msgs::CameraInfo bad = *info;
  bad.K.fill(0.0);
  r = intrinsicsFromCameraInfo(bad, 320, 240);
  EXPECT_FALSE(r.problem.ok());
  EXPECT_NE(r.problem.what.find("zero or negative focal length"), std::string::npos) << r.problem.what;
  EXPECT_NE(r.problem.fix.find("camera_calibration"), std::string::npos);
  // Non-finite K.
  bad = *info;
  bad.K[2] = std::numeric_limits<double>::quiet_NaN();
  r = intrinsicsFromCameraInfo(bad, 320, 240);
  EXPECT_FALSE(r.problem.ok());
  EXPECT_NE(r.problem.what.find("non-finite"), std::string::npos) << r.problem.what;
  // Set but unusable P.
  bad = *info;
  bad.P[5] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(intrinsicsFromCameraInfo(bad, 320, 240).problem.ok());
  // Binning and ROI.
  bad = *info;
  bad.binning_x = 2;
  r = intrinsicsFromCameraInfo(bad, 320, 240);
  EXPECT_FALSE(r.problem.ok());
  EXPECT_NE(r.problem.what.find("binning"), std::string::npos);
  bad = *info;
  bad.roi.width = 100;
  bad.roi.height = 100;
  EXPECT_FALSE(intrinsicsFromCameraInfo(bad, 320, 240).problem.ok());

  // Distortion is reported, not rejected.
  sensor_msgs::CameraInfo dist = *info;
  dist.D = {0.1, -0.05, 0.0, 0.0, 0.0};
  r = intrinsicsFromCameraInfo(dist, 320, 240);
  EXPECT_TRUE(r.problem.ok());
  EXPECT_TRUE(r.distortion_nonzero);
  dist.D = {0.0, 0.0, 0.0, 0.0, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_TRUE(intrinsicsFromCameraInfo(dist, 320, 240).distortion_nonzero);
  dist.D.clear();  // an empty D is "no distortion"
  EXPECT_FALSE(intrinsicsFromCameraInfo(dist, 320, 240).distortion_nonzero);
}

TEST(RosConversions, DepthMessageKeepsHeaderValuesAndNaN) {
  cv::Mat d(3, 4, CV_32FC1, cv::Scalar(2.5f));
  d.at<float>(1, 2) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(2, 3) = 9.75f;
  const std_msgs::Header h = test::header(ros::Time(5, 123), "cam_optical", 42);
  const sensor_msgs::ImagePtr m = depthToMsg(d, h);
  EXPECT_EQ(m->header.stamp, h.stamp);
  EXPECT_EQ(m->header.frame_id, "cam_optical");
  EXPECT_EQ(m->header.seq, 42u);
  EXPECT_EQ(m->encoding, enc::TYPE_32FC1);
  EXPECT_EQ(m->width, 4u);
  EXPECT_EQ(m->height, 3u);
  EXPECT_EQ(m->step, 16u);
  const float* px = reinterpret_cast<const float*>(m->data.data());
  EXPECT_EQ(px[0], 2.5f);
  EXPECT_TRUE(std::isnan(px[1 * 4 + 2]));
  EXPECT_EQ(px[2 * 4 + 3], 9.75f);

  const CameraIntrinsics k{100.0, 101.0, 1.5, 0.75, 4, 3};
  const sensor_msgs::CameraInfoPtr info = cameraInfoFor(k, h);
  EXPECT_EQ(info->header.stamp, h.stamp);
  EXPECT_EQ(info->header.frame_id, h.frame_id);
  EXPECT_EQ(info->width, 4u);
  EXPECT_EQ(info->height, 3u);
  EXPECT_EQ(info->K[0], 100.0);
  EXPECT_EQ(info->K[2], 1.5);
  EXPECT_EQ(info->K[4], 101.0);
  EXPECT_EQ(info->K[5], 0.75);
  EXPECT_EQ(info->P[0], 100.0);
  EXPECT_EQ(info->P[2], 1.5);
  EXPECT_EQ(info->P[5], 101.0);
  EXPECT_EQ(info->P[6], 0.75);
  EXPECT_EQ(info->P[10], 1.0);
  for (double v : info->D) EXPECT_EQ(v, 0.0);
  // Round trip through our own check.
  const CameraInfoResult back = intrinsicsFromCameraInfo(*info, 4, 3);
  ASSERT_TRUE(back.problem.ok());
  EXPECT_EQ(back.intrinsics.fx, k.fx);
  EXPECT_EQ(back.intrinsics.cy, k.cy);
}

TEST(RosConversions, PosePriorMessageAndFrameIds) {
  PosePriorInfo p;
  p.pitch = 1.5;
  p.roll = -0.1;
  p.height = 1.4;
  p.source = PriorSource::kImu;
  p.height_source = PriorSource::kTf;
  p.age_s = 0.02;
  p.stale = true;
  p.outside_room = true;
  const PosePrior m = posePriorToMsg(p, test::header(ros::Time(3)));
  EXPECT_EQ(m.header.stamp, ros::Time(3));
  EXPECT_EQ(m.pitch, 1.5);
  EXPECT_EQ(m.roll, -0.1);
  EXPECT_EQ(m.height, 1.4);
  EXPECT_EQ(m.source, PosePrior::SOURCE_IMU);
  EXPECT_EQ(m.height_source, PosePrior::SOURCE_TF);
  EXPECT_EQ(m.age, 0.02);
  EXPECT_TRUE(m.stale);
  EXPECT_TRUE(m.outside_room);
  EXPECT_EQ(tfFrameId("/camera_optical"), "camera_optical");
  EXPECT_EQ(tfFrameId("camera_optical"), "camera_optical");
  EXPECT_EQ(tfFrameId(""), "");
}

}  // namespace
}  // namespace pose_aware_depth
