#include "pose_aware_depth/core/outputs/depth_normalisation.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {
namespace {

constexpr double kSpanM = kMaxDepthM - kMinDepthM;

void checkImage(const cv::Mat& m, const char* what) {
  if (m.empty()) throw InputError(std::string(what) + " is empty (expected a CV_32FC1 image)");
  if (m.type() != CV_32FC1) {
    throw InputError(std::string(what) + " has type " + matTypeName(m.type()) +
                     ", expected CV_32FC1 (metres, NaN where invalid)");
  }
}

template <typename F>
cv::Mat mapPixels(const cv::Mat& in, F f) {
  cv::Mat out(in.size(), CV_32FC1);
  for (int v = 0; v < in.rows; ++v) {
    const float* a = in.ptr<float>(v);
    float* b = out.ptr<float>(v);
    for (int u = 0; u < in.cols; ++u) b[u] = static_cast<float>(f(static_cast<double>(a[u])));
  }
  return out;
}

}  // namespace

double normaliseDepth(double y) { return ((y - kMinDepthM) / kSpanM - 0.5) * 2.0; }

double denormaliseDepth(double yn) { return (yn / 2.0 + 0.5) * kSpanM + kMinDepthM; }

bool isValidDepthTarget(double y) { return std::isfinite(y) && y >= kMinDepthM && y <= kMaxDepthM; }

cv::Mat normaliseDepthImage(const cv::Mat& depth_m) {
  checkImage(depth_m, "depth image to normalise");
  return mapPixels(depth_m, normaliseDepth);
}

cv::Mat denormaliseDepthImage(const cv::Mat& normalised) {
  checkImage(normalised, "normalised depth image to convert back to metres");
  return mapPixels(normalised, denormaliseDepth);
}

cv::Mat depthTargetMask(const cv::Mat& depth_m) {
  checkImage(depth_m, "depth image for the target mask");
  cv::Mat out(depth_m.size(), CV_8UC1);
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* a = depth_m.ptr<float>(v);
    uchar* b = out.ptr<uchar>(v);
    for (int u = 0; u < depth_m.cols; ++u) b[u] = isValidDepthTarget(a[u]) ? 255 : 0;
  }
  return out;
}

const char* depthNormalisationName(DepthNormalisation n) {
  return n == DepthNormalisation::kLog ? "log" : "linear";
}

const char* depthNormalisationContractName(DepthNormalisation n) {
  return n == DepthNormalisation::kLog ? "log_to_tanh_range" : "linear_to_tanh_range";
}

DepthNormalisation parseDepthNormalisation(const std::string& name) {
  if (name == "linear" || name == "linear_to_tanh_range") return DepthNormalisation::kLinear;
  if (name == "log" || name == "log_to_tanh_range") return DepthNormalisation::kLog;
  throw InputError("unknown depth normalisation '" + name + "' (expected linear or log)");
}

double DepthRange::normalise(double y) const {
  if (normalisation == DepthNormalisation::kLog) {
    return ((std::log(y) - std::log(min_m)) / (std::log(max_m) - std::log(min_m)) - 0.5) * 2.0;
  }
  // The same expression as normaliseDepth, so the paper's range gives the same bits.
  return ((y - min_m) / (max_m - min_m) - 0.5) * 2.0;
}

double DepthRange::denormalise(double yn) const {
  if (normalisation == DepthNormalisation::kLog) {
    return min_m * std::exp((yn / 2.0 + 0.5) * (std::log(max_m) - std::log(min_m)));
  }
  return (yn / 2.0 + 0.5) * (max_m - min_m) + min_m;
}

bool DepthRange::isValidTarget(double y) const { return std::isfinite(y) && y >= min_m && y <= max_m; }

void DepthRange::check(const std::string& what) const {
  if (!(std::isfinite(min_m) && std::isfinite(max_m) && min_m > 0 && max_m > min_m)) {
    std::ostringstream s;
    s << what << ": depth range [" << min_m << ", " << max_m << "] m must satisfy 0 < min < max (finite)";
    throw InputError(s.str());
  }
}

std::string DepthRange::describe() const {
  std::ostringstream s;
  s << "[" << min_m << ", " << max_m << "] m, " << depthNormalisationName(normalisation);
  return s.str();
}

DepthRange parseDepthRangeText(const std::string& text, DepthNormalisation normalisation,
                               const std::string& what) {
  const std::size_t comma = text.find(',');
  auto number = [&](const std::string& part, double* v) {
    if (part.empty()) return false;
    char* end = nullptr;
    *v = std::strtod(part.c_str(), &end);
    return end == part.c_str() + part.size();
  };
  DepthRange r;
  r.normalisation = normalisation;
  if (comma == std::string::npos || !number(text.substr(0, comma), &r.min_m) ||
      !number(text.substr(comma + 1), &r.max_m)) {
    throw InputError(what + ": '" + text + "' is not MIN,MAX in metres (e.g. 0.25,10)");
  }
  r.check(what + " '" + text + "'");
  return r;
}

}  // namespace pose_aware_depth
