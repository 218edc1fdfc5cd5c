#include "pose_aware_depth/core/data/depth_plausibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {

double medianOf(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string metres(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v << " m";
  return s.str();
}

}  // namespace

void DepthPlausibility::add(const cv::Mat& depth_m) {
  if (depth_m.type() != CV_32FC1) throw InputError("depth plausibility: expected a CV_32FC1 depth image in metres");
  ++frames_;
  std::vector<double> valid;
  valid.reserve(depth_m.total());
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* p = depth_m.ptr<float>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      if (std::isfinite(p[c]) && p[c] > 0.0f) valid.push_back(p[c]);
    }
  }
  if (valid.empty()) {
    ++empty_frames_;
    return;
  }
  valid_ += static_cast<std::int64_t>(valid.size());
  medians_.push_back(medianOf(std::move(valid)));
}

double DepthPlausibility::typicalDepthM() const { return medianOf(medians_); }

std::string DepthPlausibility::problem(const std::string& source) const {
  if (frames_ == 0) return "";
  if (valid_ == 0) {
    return source + ": no valid depth pixel in any of its " + std::to_string(frames_) +
           " frames (all NaN, zero or negative): the depth stream carries no measurement (a sensor that was "
           "off or covered, or the wrong topic or file); nothing can be trained on it";
  }
  const double m = typicalDepthM();
  if (m > kMaxMedianM) {
    return source + ": the typical depth is " + metres(m) + " (median over " + std::to_string(medians_.size()) +
           " frames), beyond the " + metres(kMaxMedianM) + " any depth camera sees: the values are likely "
           "millimetres sent as metres (a 32FC1 image must hold metres; a 16UC1 image holds millimetres)";
  }
  if (m < kMinMedianM) {
    return source + ": the typical depth is " + metres(m) + " (median over " + std::to_string(medians_.size()) +
           " frames), closer than the " + metres(kMinMedianM) + " any depth camera measures: the values are likely "
           "metres stored where millimetres are expected (a 16UC1 image holds millimetres), or another depth scale";
  }
  return "";
}

}  // namespace pose_aware_depth
