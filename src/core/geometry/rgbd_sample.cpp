#include "pose_aware_depth/core/geometry/rgbd_sample.h"

#include <cmath>
#include <sstream>

#include <opencv2/core/check.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

std::string matTypeName(int type) { return cv::typeToString(type); }

void validateRgbdSample(const RgbdSample& s, const std::string& what) {
  std::ostringstream m;
  if (s.rgb.empty()) {
    throw InputError(what + ": rgb image is empty (expected an 8-bit 3-channel image, CV_8UC3)");
  }
  if (s.rgb.type() != CV_8UC3) {
    throw InputError(what + ": rgb image has type " + matTypeName(s.rgb.type()) +
                     ", expected CV_8UC3 (8-bit, 3 channels); convert it with cv::cvtColor / convertTo");
  }
  if (s.depth.empty()) {
    throw InputError(what + ": depth image is empty (expected CV_32FC1 metres, NaN where invalid)");
  }
  if (s.depth.type() != CV_32FC1) {
    throw InputError(what + ": depth image has type " + matTypeName(s.depth.type()) +
                     ", expected CV_32FC1 (z-depth in metres, NaN where invalid); convert 16-bit "
                     "millimetre depth with convertTo(..., CV_32F, 0.001) and set zeros to NaN");
  }
  if (s.depth.size() != s.rgb.size()) {
    m << what << ": depth image is " << s.depth.cols << "x" << s.depth.rows << " but the rgb image is "
      << s.rgb.cols << "x" << s.rgb.rows << "; they must have the same size";
    throw InputError(m.str());
  }
  if (!s.valid.empty()) {
    if (s.valid.type() != CV_8UC1) {
      throw InputError(what + ": valid mask has type " + matTypeName(s.valid.type()) +
                       ", expected CV_8UC1 (255 = real pixel) or an empty mask");
    }
    if (s.valid.size() != s.rgb.size()) {
      m << what << ": valid mask is " << s.valid.cols << "x" << s.valid.rows
        << " but the rgb image is " << s.rgb.cols << "x" << s.rgb.rows
        << "; it must have the same size or be empty";
      throw InputError(m.str());
    }
  }
  s.intrinsics.validate(what + " intrinsics");
  if (s.intrinsics.width != s.rgb.cols || s.intrinsics.height != s.rgb.rows) {
    m << what << ": intrinsics are for a " << s.intrinsics.width << "x" << s.intrinsics.height
      << " image but the rgb image is " << s.rgb.cols << "x" << s.rgb.rows
      << "; rescale them with CameraIntrinsics::resized or crop with cropped";
    throw InputError(m.str());
  }
  if (!std::isfinite(s.pose.pitch) || !std::isfinite(s.pose.roll) || !std::isfinite(s.pose.height)) {
    m << what << ": pose (pitch " << s.pose.pitch << " rad, roll " << s.pose.roll << " rad, height "
      << s.pose.height << " m) must be finite";
    throw InputError(m.str());
  }
}

}  // namespace pose_aware_depth
