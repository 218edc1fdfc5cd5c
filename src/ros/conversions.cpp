#include "pose_aware_depth/ros/conversions.h"

#include <cmath>
#include <sstream>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

namespace pose_aware_depth {
namespace ros_conv {

namespace enc = sensor_msgs::image_encodings;

ImuMeasurement imuFromMsg(const sensor_msgs::Imu& msg) {
  ImuMeasurement m;
  m.stamp_s = msg.header.stamp.toSec();
  m.angular_velocity = Eigen::Vector3d(msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z);
  m.linear_acceleration =
      Eigen::Vector3d(msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z);
  m.orientation = Eigen::Quaterniond(msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z);
  m.has_orientation = msg.orientation_covariance[0] != -1.0;
  return m;
}

namespace {
const char* const kEncodingFix =
    "publish rectified colour as rgb8, bgr8, rgba8, bgra8 or mono8 (image_proc debayers and rectifies "
    "raw images: use its image_rect_color)";
}  // namespace

InputProblem rgbFromImage(const sensor_msgs::ImageConstPtr& msg, cv::Mat* rgb) {
  InputProblem p;
  int channels = 0;
  int code = -1;  // cv::cvtColor code; -1 = already R, G, B
  const std::string& e = msg->encoding;
  if (e == enc::RGB8) {
    channels = 3;
  } else if (e == enc::BGR8) {
    channels = 3;
    code = cv::COLOR_BGR2RGB;
  } else if (e == enc::RGBA8) {
    channels = 4;
    code = cv::COLOR_RGBA2RGB;
  } else if (e == enc::BGRA8) {
    channels = 4;
    code = cv::COLOR_BGRA2RGB;
  } else if (e == enc::MONO8) {
    channels = 1;
    code = cv::COLOR_GRAY2RGB;
  } else {
    p.what = "unsupported encoding '" + e + "'";
    p.fix = kEncodingFix;
    return p;
  }
  if (msg->width == 0 || msg->height == 0) {
    p.what = "empty image (" + std::to_string(msg->width) + "x" + std::to_string(msg->height) + ")";
    p.fix = "check the camera driver";
    return p;
  }
  const std::size_t row_bytes = static_cast<std::size_t>(msg->width) * channels;
  if (msg->step < row_bytes || msg->data.size() < static_cast<std::size_t>(msg->step) * msg->height) {
    std::ostringstream s;
    s << "inconsistent image: " << msg->width << "x" << msg->height << " " << e << " needs step >= "
      << row_bytes << " and " << row_bytes * msg->height << " bytes, got step " << msg->step << " and "
      << msg->data.size() << " bytes";
    p.what = s.str();
    p.fix = "check the camera driver (the message is malformed)";
    return p;
  }
  // cv::Mat over the message's bytes (no copy); the const_cast is safe because rgb8 is only read and
  // every other encoding is converted into a new buffer below.
  const cv::Mat view(static_cast<int>(msg->height), static_cast<int>(msg->width), CV_8UC(channels),
                     const_cast<unsigned char*>(msg->data.data()), msg->step);
  if (code < 0) {
    *rgb = view;
  } else {
    cv::cvtColor(view, *rgb, code);
  }
  return p;
}

namespace {
bool allFinite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}
}  // namespace

CameraInfoResult intrinsicsFromCameraInfo(const sensor_msgs::CameraInfo& info, int image_width,
                                          int image_height) {
  CameraInfoResult r;
  const char* const calib_fix =
      "calibrate the camera (camera_calibration) and set the driver's camera_info_url, or fix the "
      "camera_info publisher";
  if (static_cast<int>(info.width) != image_width || static_cast<int>(info.height) != image_height) {
    std::ostringstream s;
    s << "camera_info size " << info.width << "x" << info.height << " differs from the image's "
      << image_width << "x" << image_height;
    r.problem.what = s.str();
    r.problem.fix = "publish the camera_info that belongs to this image (after any resize or crop, the "
                    "camera_info must be resized or cropped with it, e.g. by image_proc/resize)";
    return r;
  }
  const bool binned = info.binning_x > 1 || info.binning_y > 1;
  const bool roi = info.roi.width != 0 || info.roi.height != 0 || info.roi.x_offset != 0 || info.roi.y_offset != 0;
  if (binned || roi) {
    std::ostringstream s;
    s << "camera_info uses " << (binned ? "binning" : "an ROI") << " (binning " << info.binning_x << "x"
      << info.binning_y << ", roi " << info.roi.width << "x" << info.roi.height << "+" << info.roi.x_offset << "+"
      << info.roi.y_offset << "), which this node does not support";
    r.problem.what = s.str();
    r.problem.fix = "publish full-resolution images, or a camera_info whose K already describes the "
                    "binned / cropped image (binning 0, empty roi)";
    return r;
  }
  const double* K = info.K.data();
  if (!allFinite(K, 9) || !(K[0] > 0.0) || !(K[4] > 0.0)) {
    std::ostringstream s;
    s << "camera_info K has " << (allFinite(K, 9) ? "a zero or negative focal length" : "non-finite entries")
      << " (fx " << K[0] << ", fy " << K[4] << ", cx " << K[2] << ", cy " << K[5] << ")";
    r.problem.what = s.str();
    r.problem.fix = calib_fix;
    return r;
  }
  const double* P = info.P.data();
  const bool p_set = P[0] != 0.0 || P[5] != 0.0;
  if (p_set && (!allFinite(P, 12) || !(P[0] > 0.0) || !(P[5] > 0.0))) {
    std::ostringstream s;
    s << "camera_info P is set but unusable (fx " << P[0] << ", fy " << P[5] << ", cx " << P[2] << ", cy "
      << P[6] << ")";
    r.problem.what = s.str();
    r.problem.fix = calib_fix;
    return r;
  }
  CameraIntrinsics k;
  k.width = image_width;
  k.height = image_height;
  if (p_set) {
    k.fx = P[0];
    k.fy = P[5];
    k.cx = P[2];
    k.cy = P[6];
    r.used_projection = true;
  } else {
    k.fx = K[0];
    k.fy = K[4];
    k.cx = K[2];
    k.cy = K[5];
  }
  const std::string why = k.problem();
  if (!why.empty()) {
    r.problem.what = "camera_info intrinsics unusable: " + why;
    r.problem.fix = calib_fix;
    return r;
  }
  r.intrinsics = k;
  for (double d : info.D) {
    if (d != 0.0) r.distortion_nonzero = true;  // NaN compares unequal too: also flagged
  }
  return r;
}

sensor_msgs::ImagePtr depthToMsg(const cv::Mat& depth_m, const std_msgs::Header& header) {
  return cv_bridge::CvImage(header, enc::TYPE_32FC1, depth_m).toImageMsg();
}

sensor_msgs::CameraInfoPtr cameraInfoFor(const CameraIntrinsics& k, const std_msgs::Header& header) {
  sensor_msgs::CameraInfoPtr info(new sensor_msgs::CameraInfo);
  info->header = header;
  info->width = static_cast<uint32_t>(k.width);
  info->height = static_cast<uint32_t>(k.height);
  info->distortion_model = "plumb_bob";
  info->D.assign(5, 0.0);
  info->K = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
  info->R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  info->P = {k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return info;
}

sensor_msgs::Imu imuToMsg(const ImuSample& s, const ros::Time& stamp, const std::string& frame_id,
                          bool with_orientation) {
  sensor_msgs::Imu m;
  m.header.stamp = stamp;
  m.header.frame_id = frame_id;
  m.angular_velocity.x = s.angular_velocity.x();
  m.angular_velocity.y = s.angular_velocity.y();
  m.angular_velocity.z = s.angular_velocity.z();
  m.linear_acceleration.x = s.linear_acceleration.x();
  m.linear_acceleration.y = s.linear_acceleration.y();
  m.linear_acceleration.z = s.linear_acceleration.z();
  if (with_orientation) {
    m.orientation.x = s.orientation_world_imu.x();
    m.orientation.y = s.orientation_world_imu.y();
    m.orientation.z = s.orientation_world_imu.z();
    m.orientation.w = s.orientation_world_imu.w();
    m.orientation_covariance[0] = 1e-4;
  } else {
    m.orientation.w = 1.0;
    m.orientation_covariance[0] = -1.0;
  }
  return m;
}

geometry_msgs::TransformStamped transformMsg(const Eigen::Isometry3d& T_parent_child, const std::string& parent,
                                             const std::string& child, const ros::Time& stamp) {
  geometry_msgs::TransformStamped t = tf2::eigenToTransform(T_parent_child);
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  return t;
}

PosePrior posePriorToMsg(const PosePriorInfo& prior, const std_msgs::Header& header) {
  static_assert(PosePrior::SOURCE_IMU == static_cast<int>(PriorSource::kImu) &&
                    PosePrior::SOURCE_TF == static_cast<int>(PriorSource::kTf) &&
                    PosePrior::SOURCE_FIXED == static_cast<int>(PriorSource::kFixed) &&
                    PosePrior::SOURCE_PREDICTED == static_cast<int>(PriorSource::kPredicted) &&
                    PosePrior::SOURCE_NONE == static_cast<int>(PriorSource::kNone),
                "PriorSource must use PosePrior.msg's numbers");
  PosePrior m;
  m.header = header;
  m.pitch = prior.pitch;
  m.roll = prior.roll;
  m.height = prior.height;
  m.source = static_cast<uint8_t>(prior.source);
  m.height_source = static_cast<uint8_t>(prior.height_source);
  m.age = prior.age_s;
  m.stale = prior.stale;
  m.outside_room = prior.outside_room;
  return m;
}

std::string tfFrameId(const std::string& frame_id) {
  return (!frame_id.empty() && frame_id[0] == '/') ? frame_id.substr(1) : frame_id;
}

}  // namespace ros_conv
}  // namespace pose_aware_depth
