#include "pose_aware_depth/ros/conversions.h"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <sstream>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>
#include <ros/serialization.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/base/printable.h"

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
    p.what = "unsupported encoding '" + printable(e) + "'";
    p.fix = kEncodingFix;
    return p;
  }
  if (msg->width == 0 || msg->height == 0) {
    p.what = "empty image (" + std::to_string(msg->width) + "x" + std::to_string(msg->height) + ")";
    p.fix = "check the camera driver";
    return p;
  }
  const std::string size_problem = imageSizeProblem(msg->width, msg->height);
  if (!size_problem.empty()) {
    p.what = "image size " + size_problem;
    p.fix = "check the camera driver (the message is malformed), or resize the images before this node";
    return p;
  }
  const std::size_t row_bytes = static_cast<std::size_t>(msg->width) * channels;
  // The rows lie step bytes apart, so the data needs step * height bytes (at least row_bytes * height).
  const std::size_t needed = std::max<std::size_t>(msg->step, row_bytes) * msg->height;
  if (msg->step < row_bytes || msg->data.size() < needed) {
    std::ostringstream s;
    s << "inconsistent image: " << msg->width << "x" << msg->height << " " << e << " needs step >= "
      << row_bytes << " and step * height = " << needed << " bytes, got step " << msg->step << " and "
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

namespace {
// A walk over the ROS wire format (little-endian; a string or array is a uint32 count then its
// elements), checking lengths only.
class WireWalk {
 public:
  WireWalk(const std::uint8_t* data, std::size_t size) : p_(data), left_(size) {}
  bool fixed(std::size_t n, const char* what) {
    if (n > left_) return fail(std::string(what) + ": needs " + std::to_string(n) + " bytes, " + std::to_string(left_) + " left");
    p_ += n;
    left_ -= n;
    return true;
  }
  bool count(std::uint32_t* n, const char* what) {
    if (left_ < 4) return fail(std::string(what) + ": no room for its length");
    *n = static_cast<std::uint32_t>(p_[0]) | static_cast<std::uint32_t>(p_[1]) << 8 |
         static_cast<std::uint32_t>(p_[2]) << 16 | static_cast<std::uint32_t>(p_[3]) << 24;
    p_ += 4;
    left_ -= 4;
    return true;
  }
  // An array of n elements of at least `element` bytes each (a string: element 1).
  bool array(std::size_t element, const char* what) {
    std::uint32_t n = 0;
    if (!count(&n, what)) return false;
    if (static_cast<std::uint64_t>(n) * element > left_) {
      return fail(std::string(what) + ": length " + std::to_string(n) + " but " + std::to_string(left_) + " bytes left");
    }
    return fixed(static_cast<std::size_t>(n) * element, what);
  }
  bool header() { return fixed(4 + 8, "header") && array(1, "header.frame_id"); }
  bool end() { return left_ == 0 || fail(std::to_string(left_) + " bytes after the end of the message"); }
  const std::string& problem() const { return problem_; }
  std::size_t left() const { return left_; }
  bool reject(const std::string& what) { return fail(what); }

 private:
  bool fail(const std::string& what) {
    if (problem_.empty()) problem_ = what;
    return false;
  }
  const std::uint8_t* p_;
  std::size_t left_;
  std::string problem_;
};

bool walk(WireType type, WireWalk& w) {
  switch (type) {
    case WireType::kImage:
      return w.header() && w.fixed(8, "height, width") && w.array(1, "encoding") && w.fixed(1 + 4, "is_bigendian, step") &&
             w.array(1, "data") && w.end();
    case WireType::kCameraInfo:
      return w.header() && w.fixed(8, "height, width") && w.array(1, "distortion_model") && w.array(8, "D") &&
             w.fixed(8 * (9 + 9 + 12), "K, R, P") && w.fixed(4 * 2 + 4 * 4 + 1, "binning, roi") && w.end();
    case WireType::kImu:
      return w.header() && w.fixed(8 * (4 + 9 + 3 + 9 + 3 + 9), "orientation, angular_velocity, linear_acceleration") &&
             w.end();
    case WireType::kTfMessage: {
      std::uint32_t n = 0;
      if (!w.count(&n, "transforms")) return false;
      // Each TransformStamped takes at least 4 + 8 + 4 + 4 + 7 * 8 = 76 bytes.
      if (static_cast<std::uint64_t>(n) * 76 > w.left()) {
        return w.reject("transforms: length " + std::to_string(n) + " but " + std::to_string(w.left()) + " bytes left");
      }
      for (std::uint32_t i = 0; i < n; ++i) {
        if (!(w.header() && w.array(1, "child_frame_id") && w.fixed(7 * 8, "transform"))) return false;
      }
      return w.end();
    }
  }
  return false;
}
}  // namespace

std::string wireProblem(WireType type, const std::uint8_t* data, std::size_t size) {
  WireWalk w(data, size);
  if (walk(type, w)) return "";
  return w.problem().empty() ? std::string("malformed message") : w.problem();
}

template <class M>
bool decodeMessage(WireType type, const std::uint8_t* data, std::size_t size, M* msg, std::string* why) {
  const std::string problem = wireProblem(type, data, size);
  if (!problem.empty()) {
    *why = "malformed message (" + problem + ")";
    return false;
  }
  try {
    ros::serialization::IStream stream(const_cast<std::uint8_t*>(data), static_cast<std::uint32_t>(size));
    ros::serialization::deserialize(stream, *msg);
  } catch (const ros::serialization::StreamOverrunException& e) {
    *why = std::string("malformed message (") + e.what() + ")";
    return false;
  }
  return true;
}

template bool decodeMessage(WireType, const std::uint8_t*, std::size_t, sensor_msgs::Image*, std::string*);
template bool decodeMessage(WireType, const std::uint8_t*, std::size_t, sensor_msgs::CameraInfo*, std::string*);
template bool decodeMessage(WireType, const std::uint8_t*, std::size_t, sensor_msgs::Imu*, std::string*);
template bool decodeMessage(WireType, const std::uint8_t*, std::size_t, tf2_msgs::TFMessage*, std::string*);

std::string tfFrameId(const std::string& frame_id) {
  return (!frame_id.empty() && frame_id[0] == '/') ? frame_id.substr(1) : frame_id;
}

}  // namespace ros_conv

/// Ground-truth depth image to CV_32FC1 metres with NaN invalid. 32FC1 (metres) or 16UC1 / mono16
/// (millimetres, 0 invalid: REP 118). False with a reason for anything else.
bool depthGroundTruthFromMsg(const sensor_msgs::Image& m, cv::Mat* out, std::string* why) {
  const bool f32 = m.encoding == "32FC1";
  const bool u16 = m.encoding == "16UC1" || m.encoding == "mono16";
  if (!f32 && !u16) {
    *why = "unsupported ground-truth encoding '" + printable(m.encoding) +
           "' (expected 32FC1 metres or 16UC1 millimetres)";
    return false;
  }
  const std::string size_problem = imageSizeProblem(m.width, m.height);
  if (!size_problem.empty()) {
    *why = "ground-truth image size " + size_problem;
    return false;
  }
  const std::size_t bpp = f32 ? 4 : 2;
  if (m.step < static_cast<std::size_t>(m.width) * bpp || m.data.size() < static_cast<std::size_t>(m.step) * m.height) {
    *why = "ground-truth image " + std::to_string(m.width) + "x" + std::to_string(m.height) + " with step " +
           std::to_string(m.step) + " and " + std::to_string(m.data.size()) + " bytes of data is inconsistent";
    return false;
  }
  // Row by row: a ROS step need not be a multiple of the pixel size (cv::Mat refuses such a step).
  cv::Mat copy(static_cast<int>(m.height), static_cast<int>(m.width), f32 ? CV_32FC1 : CV_16UC1);
  for (int v = 0; v < copy.rows; ++v) {
    std::memcpy(copy.ptr<std::uint8_t>(v), m.data.data() + static_cast<std::size_t>(m.step) * v,
                static_cast<std::size_t>(m.width) * bpp);
  }
  const bool host_big = [] {
    const std::uint16_t one = 1;
    std::uint8_t b;
    std::memcpy(&b, &one, 1);
    return b == 0;
  }();
  if ((m.is_bigendian != 0) != host_big) {
    for (int v = 0; v < copy.rows; ++v) {
      std::uint8_t* p = copy.ptr<std::uint8_t>(v);
      for (int u = 0; u < copy.cols; ++u) std::reverse(p + u * bpp, p + (u + 1) * bpp);
    }
  }
  *out = f32 ? copy : depthFromMillimetres(copy);
  return true;
}

}  // namespace pose_aware_depth
