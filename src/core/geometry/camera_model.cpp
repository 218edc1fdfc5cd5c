#include "pose_aware_depth/core/geometry/camera_model.h"

#include <cmath>
#include <sstream>

#include <Eigen/LU>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

CameraIntrinsics CameraIntrinsics::centred(int width, int height, double f) {
  CameraIntrinsics k;
  k.fx = f;
  k.fy = f;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  k.width = width;
  k.height = height;
  return k;
}

std::string CameraIntrinsics::problem() const {
  std::ostringstream s;
  if (!(std::isfinite(fx) && fx > 0.0)) {
    s << "fx = " << fx << " must be positive and finite (focal length in pixels, K[0])";
  } else if (!(std::isfinite(fy) && fy > 0.0)) {
    s << "fy = " << fy << " must be positive and finite (focal length in pixels, K[4])";
  } else if (!std::isfinite(cx)) {
    s << "cx = " << cx << " must be finite (principal point column, K[2])";
  } else if (!std::isfinite(cy)) {
    s << "cy = " << cy << " must be finite (principal point row, K[5])";
  } else if (width <= 0 || height <= 0) {
    s << "image size " << width << "x" << height << " must be positive";
  }
  return s.str();
}

void CameraIntrinsics::validate(const std::string& what) const {
  const std::string p = problem();
  if (!p.empty()) throw InputError(what + ": " + p);
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d CameraIntrinsics::Kinv() const {
  Eigen::Matrix3d k;
  k << 1.0 / fx, 0.0, -cx / fx, 0.0, 1.0 / fy, -cy / fy, 0.0, 0.0, 1.0;
  return k;
}

CameraIntrinsics CameraIntrinsics::resized(int new_width, int new_height) const {
  validate("resize source intrinsics");
  if (new_width <= 0 || new_height <= 0) {
    std::ostringstream s;
    s << "resize target size " << new_width << "x" << new_height << " must be positive";
    throw InputError(s.str());
  }
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  CameraIntrinsics k;
  k.fx = fx * sx;
  k.fy = fy * sy;
  k.cx = (cx + 0.5) * sx - 0.5;
  k.cy = (cy + 0.5) * sy - 0.5;
  k.width = new_width;
  k.height = new_height;
  return k;
}

CameraIntrinsics CameraIntrinsics::cropped(const PixelRect& rect) const {
  if (rect.width <= 0 || rect.height <= 0 || rect.x < 0 || rect.y < 0 ||
      rect.x + rect.width > width || rect.y + rect.height > height) {
    std::ostringstream s;
    s << "crop rectangle (x " << rect.x << ", y " << rect.y << ", " << rect.width << "x" << rect.height
      << ") does not lie inside the " << width << "x" << height << " image";
    throw InputError(s.str());
  }
  CameraIntrinsics k = *this;
  k.cx = cx - rect.x;
  k.cy = cy - rect.y;
  k.width = rect.width;
  k.height = rect.height;
  return k;
}

CameraIntrinsics CameraIntrinsics::flippedHorizontally() const {
  CameraIntrinsics k = *this;
  k.cx = (width - 1) - cx;
  return k;
}

PixelRect centreCropToAspect(int width, int height, int aspect_width, int aspect_height) {
  if (width <= 0 || height <= 0 || aspect_width <= 0 || aspect_height <= 0) {
    std::ostringstream s;
    s << "centre crop: image " << width << "x" << height << " and aspect " << aspect_width << ":"
      << aspect_height << " must all be positive";
    throw InputError(s.str());
  }
  PixelRect r{0, 0, width, height};
  // Compare width/height with aspect_width/aspect_height in integers to avoid rounding surprises.
  const long long lhs = static_cast<long long>(width) * aspect_height;
  const long long rhs = static_cast<long long>(height) * aspect_width;
  if (lhs > rhs) {  // too wide: keep all rows
    r.width = static_cast<int>(std::llround(static_cast<double>(rhs) / aspect_height));
    r.width = std::max(1, std::min(width, r.width));
    r.x = (width - r.width) / 2;
  } else if (lhs < rhs) {  // too tall: keep all columns
    r.height = static_cast<int>(std::llround(static_cast<double>(lhs) / aspect_width));
    r.height = std::max(1, std::min(height, r.height));
    r.y = (height - r.height) / 2;
  }
  return r;
}

}  // namespace pose_aware_depth
