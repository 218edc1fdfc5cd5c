#include "pose_aware_depth/core/evaluation/floor_mask_agreement.h"

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

FloorMaskAgreement floorMaskAgreement(const cv::Mat& mask, const cv::Mat& gt, const CameraIntrinsics& k,
                                      const CameraPose& truth, double tolerance, cv::Mat* floor_out) {
  if (gt.type() != CV_32FC1 || gt.cols != k.width || gt.rows != k.height) {
    throw InputError("floor mask agreement: the ground truth must be a 32-bit float map at the intrinsics' size");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gt.size())) {
    throw InputError("floor mask agreement: the mask must be 8-bit, one channel, of the ground truth's size");
  }
  if (!(std::isfinite(truth.pitch) && std::isfinite(truth.roll) && std::isfinite(truth.height)) || !(tolerance > 0)) {
    throw InputError("floor mask agreement: need a finite pose and a tolerance > 0");
  }
  const Eigen::Vector3d g = gravityFromPitchRoll(truth.pitch, truth.roll);
  FloorMaskAgreement a;
  if (floor_out) *floor_out = cv::Mat::zeros(gt.size(), CV_8UC1);
  for (int v = 0; v < gt.rows; ++v) {
    const float* z = gt.ptr<float>(v);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(v);
    const double s_row = g.y() * (v - k.cy) / k.fy + g.z();
    for (int u = 0; u < gt.cols; ++u) {
      const bool taken = m && m[u] != 0;
      a.mask_pixels += taken;
      const double s = g.x() * (u - k.cx) / k.fx + s_row;
      const bool floor = s > 0 && std::isfinite(z[u]) && z[u] > 0 &&
                         std::abs(std::log(z[u] * s / truth.height)) < tolerance;
      a.floor_pixels += floor;
      a.both += floor && taken;
      if (floor_out && floor) floor_out->at<unsigned char>(v, u) = 1;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  a.floor_fraction = static_cast<double>(a.floor_pixels) / static_cast<double>(gt.total());
  a.precision = a.mask_pixels > 0 ? static_cast<double>(a.both) / a.mask_pixels : nan;
  a.recall = a.floor_pixels > 0 ? static_cast<double>(a.both) / a.floor_pixels : nan;
  return a;
}

}  // namespace pose_aware_depth
