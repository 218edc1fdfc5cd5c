#include "pose_aware_depth/core/outputs/depth_colormap.h"

#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

std::string colorizeRangeProblem(double min_m, double max_m) {
  if (std::isfinite(min_m) && std::isfinite(max_m) && min_m >= 0.0 && min_m < max_m) return "";
  std::ostringstream s;
  s << "colorized_min_m (" << min_m << " m) and colorized_max_m (" << max_m
    << " m) must be finite with 0 <= colorized_min_m < colorized_max_m";
  return s.str();
}

cv::Mat colorizeDepth(const cv::Mat& depth, double min_m, double max_m) {
  const std::string p = colorizeRangeProblem(min_m, max_m);
  if (!p.empty()) throw InputError("colorizeDepth: " + p);
  if (depth.type() != CV_32FC1) throw InputError("colorizeDepth: depth must be CV_32FC1 (metres)");
  cv::Mat level(depth.size(), CV_8UC1);
  cv::Mat invalid(depth.size(), CV_8UC1);
  const float scale = static_cast<float>(255.0 / (max_m - min_m));
  const float lo = static_cast<float>(min_m);
  for (int v = 0; v < depth.rows; ++v) {
    const float* d = depth.ptr<float>(v);
    std::uint8_t* l = level.ptr<std::uint8_t>(v);
    std::uint8_t* m = invalid.ptr<std::uint8_t>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const float z = d[u];
      const bool ok = z > 0.0f && std::isfinite(z);
      m[u] = ok ? 0 : 255;
      const float t = ok ? (z - lo) * scale : 0.0f;
      l[u] = static_cast<std::uint8_t>(t <= 0.0f ? 0.0f : (t >= 255.0f ? 255.0f : t + 0.5f));
    }
  }
  cv::Mat bgr;
  cv::applyColorMap(level, bgr, cv::COLORMAP_TURBO);
  bgr.setTo(cv::Scalar(0, 0, 0), invalid);
  return bgr;
}

}  // namespace pose_aware_depth
