#include "pose_aware_depth/core/outputs/depth_confidence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

cv::Mat depthConfidence(const cv::Mat& depth, const CameraIntrinsics& k, const CameraPose* prior,
                        const cv::Mat& flipped, const DepthConfidenceOptions& o) {
  if (depth.type() != CV_32FC1 || depth.empty()) {
    throw InputError("depth confidence: the depth must be a non-empty 32-bit float, one-channel map (metres)");
  }
  if (k.width != depth.cols || k.height != depth.rows) {
    std::ostringstream s;
    s << "depth confidence: intrinsics are for " << k.width << "x" << k.height << " but the depth is " << depth.cols
      << "x" << depth.rows << "; pass the depth map's own intrinsics";
    throw InputError(s.str());
  }
  if (!flipped.empty() && (flipped.type() != CV_32FC1 || flipped.size() != depth.size())) {
    throw InputError("depth confidence: the flipped prediction must be a 32-bit float map of the depth's size");
  }
  if (!(o.min_depth_m > 0 && o.max_depth_m > o.min_depth_m && o.range_margin > 0 && o.range_floor >= 0 &&
        o.range_floor <= 1 && o.floor_scale > 0 && o.flip_scale > 0 && o.edge_scale >= 0 && o.edge_radius_px >= 1 &&
        o.front_scale >= 0 && o.align_support_full >= 0 && o.align_support_full <= 1 && o.align_floor >= 0 &&
        o.align_floor <= 1 && !(o.floor_support_fraction < 0 || o.floor_support_fraction > 1))) {
    throw InputError("depth confidence options: need 0 < min_depth_m < max_depth_m, range_margin > 0, range_floor in "
                     "[0, 1], floor_scale > 0, flip_scale > 0, front_scale >= 0 (0: off), edge_scale >= 0 (0: off), "
                     "edge_radius_px >= 1, align_support_full in [0, 1] (0: off), align_floor in [0, 1], "
                     "floor_support_fraction in [0, 1] or NaN (not aligned)");
  }
  const bool use_floor = prior != nullptr;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  if (use_floor) {
    if (!(std::isfinite(prior->pitch) && std::isfinite(prior->roll) && std::isfinite(prior->height))) {
      throw InputError("depth confidence: the pose prior is not finite");
    }
    g = gravityFromPitchRoll(prior->pitch, prior->roll);
  }
  const double h = use_floor ? prior->height : 0.0;
  const double ln_min = std::log(o.min_depth_m), ln_max = std::log(o.max_depth_m);
  const double inv_floor = 1.0 / o.floor_scale, inv_flip = 1.0 / o.flip_scale;
  const bool use_edges = o.edge_scale > 0, use_front = o.front_scale > 0;
  const double inv_front = use_front ? 1.0 / o.front_scale : 0.0;
  // Edges: the spread of ln z over the neighbourhood, from a max and a min filter over the valid
  // pixels (invalid ones enter as -big to the max and +big to the min, so they do not count).
  cv::Mat spread;
  if (use_edges) {
    constexpr float kBig = 1e6f;
    cv::Mat hi(depth.size(), CV_32FC1), lo(depth.size(), CV_32FC1);
    for (int v = 0; v < depth.rows; ++v) {
      const float* d = depth.ptr<float>(v);
      float* a = hi.ptr<float>(v);
      float* b = lo.ptr<float>(v);
      for (int u = 0; u < depth.cols; ++u) {
        const bool ok = std::isfinite(d[u]) && d[u] > 0;
        const float l = ok ? std::log(d[u]) : 0.0f;
        a[u] = ok ? l : -kBig;
        b[u] = ok ? l : kBig;
      }
    }
    const cv::Mat kernel = cv::getStructuringElement(
        cv::MORPH_RECT, cv::Size(2 * o.edge_radius_px + 1, 2 * o.edge_radius_px + 1));
    cv::dilate(hi, hi, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(-kBig));
    cv::erode(lo, lo, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(kBig));
    spread = hi - lo;
  }
  const double inv_edge = use_edges ? 1.0 / o.edge_scale : 0.0;
  const double frame_factor =
      (o.align_support_full > 0 && std::isfinite(o.floor_support_fraction))
          ? o.align_floor + (1.0 - o.align_floor) * std::min(1.0, o.floor_support_fraction / o.align_support_full)
          : 1.0;
  cv::Mat conf(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    const float* d = depth.ptr<float>(v);
    const float* f = flipped.empty() ? nullptr : flipped.ptr<float>(v);
    float* c = conf.ptr<float>(v);
    const float* e = use_edges ? spread.ptr<float>(v) : nullptr;
    const double s_row = g.y() * (v - k.cy) / k.fy + g.z();
    for (int u = 0; u < depth.cols; ++u) {
      const double z = d[u];
      if (!(std::isfinite(z) && z > 0)) {
        c[u] = 0.0f;
        continue;
      }
      const double lz = std::log(z);
      const double margin = std::min(lz - ln_min, ln_max - lz);
      double conf_v = margin >= o.range_margin
                          ? frame_factor
                          : frame_factor * (o.range_floor + (1.0 - o.range_floor) * std::max(0.0, margin) / o.range_margin);
      if (use_floor && h > 0) {
        const double s = g.x() * (u - k.cx) / k.fx + s_row;
        if (s > 0) {
          const double beyond = std::log(z * s / h);  // > 0: the point would lie under the floor
          if (beyond > 0) conf_v *= std::exp(-beyond * inv_floor);
          if (beyond < 0 && use_front) conf_v *= std::exp(beyond * inv_front);
        }
      }
      if (e != nullptr) conf_v *= std::exp(-e[u] * inv_edge);
      if (f != nullptr) {
        const double zf = f[u];
        conf_v *= (std::isfinite(zf) && zf > 0) ? std::exp(-std::abs(lz - std::log(zf)) * inv_flip) : 0.0;
      }
      c[u] = static_cast<float>(std::min(1.0, std::max(0.0, conf_v)));
    }
  }
  return conf;
}

int blankLowConfidence(cv::Mat* depth, const cv::Mat& confidence, double min_confidence) {
  if (depth == nullptr || depth->type() != CV_32FC1 || confidence.type() != CV_32FC1 ||
      depth->size() != confidence.size()) {
    throw InputError("min_confidence: the depth and the confidence must be 32-bit float maps of one size");
  }
  if (!(min_confidence > 0)) return 0;
  int blanked = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < depth->rows; ++v) {
    float* d = depth->ptr<float>(v);
    const float* c = confidence.ptr<float>(v);
    for (int u = 0; u < depth->cols; ++u) {
      if (c[u] < min_confidence) {
        if (std::isfinite(d[u])) ++blanked;
        d[u] = nan;
      }
    }
  }
  return blanked;
}

}  // namespace pose_aware_depth
