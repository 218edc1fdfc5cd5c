// libFuzzer target: the Image / CameraInfo / Imu message conversions the nodelet and bag-eval share
// (conversions.h rgbFromImage, depthGroundTruthFromMsg, intrinsicsFromCameraInfo, imuFromMsg).
// Messages are built field by field from the input, so that sizes, steps, encodings and numbers
// (NaN and infinities included) take any value a publisher could send.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstring>

#include <sensor_msgs/image_encodings.h>

#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/ros/conversions.h"

namespace {

double rawDouble(FuzzedDataProvider& in) {
  const std::uint64_t bits = in.ConsumeIntegral<std::uint64_t>();
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

std::uint32_t side(FuzzedDataProvider& in) {
  // Mostly small (so the data can match), sometimes anything.
  return in.ConsumeBool() ? in.ConsumeIntegralInRange<std::uint32_t>(0, 64) : in.ConsumeIntegral<std::uint32_t>();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace enc = sensor_msgs::image_encodings;
  using namespace pose_aware_depth;
  FuzzedDataProvider in(data, size);
  static const char* const kEncodings[] = {"rgb8", "bgr8", "rgba8", "bgra8", "mono8", "32FC1", "16UC1", "mono16", "bayer_rggb8"};

  sensor_msgs::ImagePtr img(new sensor_msgs::Image);
  img->width = side(in);
  img->height = side(in);
  img->encoding = in.ConsumeBool() ? std::string(kEncodings[in.ConsumeIntegralInRange<int>(0, 8)])
                                   : in.ConsumeRandomLengthString(16);
  img->is_bigendian = in.ConsumeIntegral<std::uint8_t>();
  img->step = in.ConsumeBool() ? img->width * in.ConsumeIntegralInRange<std::uint32_t>(0, 5) : in.ConsumeIntegral<std::uint32_t>();
  img->data = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 1 << 16));
  cv::Mat rgb;
  const ros_conv::InputProblem p = ros_conv::rgbFromImage(img, &rgb);
  if (p.ok() && (rgb.type() != CV_8UC3 || rgb.cols != static_cast<int>(img->width) || rgb.rows != static_cast<int>(img->height))) {
    std::abort();
  }
  cv::Mat depth;
  std::string why;
  if (depthGroundTruthFromMsg(*img, &depth, &why) &&
      (depth.type() != CV_32FC1 || depth.cols != static_cast<int>(img->width))) {
    std::abort();
  }

  sensor_msgs::CameraInfo info;
  info.width = in.ConsumeBool() ? img->width : side(in);
  info.height = in.ConsumeBool() ? img->height : side(in);
  info.D.resize(in.ConsumeIntegralInRange<int>(0, 8));
  for (double& d : info.D) d = rawDouble(in);
  for (double& k : info.K) k = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<double>(-1e3, 1e3) : rawDouble(in);
  for (double& v : info.P) v = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<double>(-1e3, 1e3) : rawDouble(in);
  info.binning_x = in.ConsumeIntegralInRange<std::uint32_t>(0, 3);
  info.binning_y = in.ConsumeIntegralInRange<std::uint32_t>(0, 3);
  if (in.ConsumeBool()) info.roi.width = in.ConsumeIntegral<std::uint32_t>();
  const ros_conv::CameraInfoResult r = ros_conv::intrinsicsFromCameraInfo(info, static_cast<int>(img->width),
                                                                           static_cast<int>(img->height));
  if (r.problem.ok() && !r.intrinsics.problem().empty()) std::abort();  // accepted intrinsics must be valid

  sensor_msgs::Imu imu;
  imu.header.stamp.sec = in.ConsumeIntegral<std::uint32_t>();
  imu.header.stamp.nsec = in.ConsumeIntegralInRange<std::uint32_t>(0, 999999999);
  imu.orientation.x = rawDouble(in);
  imu.orientation.w = rawDouble(in);
  imu.orientation_covariance[0] = in.ConsumeBool() ? -1.0 : 0.0;
  imu.angular_velocity.z = rawDouble(in);
  imu.linear_acceleration.x = rawDouble(in);
  imu.linear_acceleration.z = in.ConsumeFloatingPointInRange<double>(-20.0, 20.0);
  ImuGravityEstimator est;
  est.add(ros_conv::imuFromMsg(imu));
  Eigen::Vector3d g;
  est.gravityAt(imu.header.stamp.toSec(), &g, nullptr);
  return 0;
}
