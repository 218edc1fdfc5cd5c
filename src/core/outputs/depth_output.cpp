#include "pose_aware_depth/core/outputs/depth_output.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <limits>
#include <vector>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

const char* depthOutputKindName(DepthOutputKind kind) {
  switch (kind) {
    case DepthOutputKind::kMetricDepth: return "metric_depth";
    case DepthOutputKind::kRelativeDepth: return "relative_depth";
    case DepthOutputKind::kRelativeInverseDepth: return "relative_inverse_depth";
  }
  return "?";
}

DepthOutputKind parseDepthOutputKind(const std::string& name) {
  if (name == "metric_depth") return DepthOutputKind::kMetricDepth;
  if (name == "relative_depth") return DepthOutputKind::kRelativeDepth;
  if (name == "relative_inverse_depth") return DepthOutputKind::kRelativeInverseDepth;
  throw InputError("output kind '" + name +
                   "' is unknown; use metric_depth, relative_depth or relative_inverse_depth");
}

cv::Mat applyDepthAlignment(const cv::Mat& raw, DepthOutputKind kind, const DepthAlignment& a,
                            double min_depth_m, double max_depth_m, std::size_t* invalid) {
  if (raw.type() != CV_32FC1) throw InputError("raw depth output must be a 32-bit float, one-channel image");
  cv::Mat out(raw.rows, raw.cols, CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float lo = static_cast<float>(min_depth_m), hi = static_cast<float>(max_depth_m);
  const float s = static_cast<float>(a.scale), t = static_cast<float>(a.shift);
  std::size_t bad = 0;
  for (int v = 0; v < raw.rows; ++v) {
    const float* r = raw.ptr<float>(v);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) {
      const float x = r[u];
      float z;
      if (kind == DepthOutputKind::kMetricDepth) {
        z = s * x;  // NaN stays NaN; metric models keep their own range
      } else if (!std::isfinite(x)) {
        z = nan;
        ++bad;
      } else {
        if (kind == DepthOutputKind::kRelativeDepth) {
          z = s * x;
        } else {
          const float d = s * x + t;
          z = d > 0.0f ? 1.0f / d : nan;
        }
        if (z > 0.0f) {
          z = std::min(hi, std::max(lo, z));
        } else {
          z = nan;
          ++bad;
        }
      }
      o[u] = z;
    }
  }
  if (invalid) *invalid = bad;
  return out;
}

namespace {
double median(std::vector<double>& v) {
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double hi = v[n / 2];
  if (n % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + n / 2));
}
}  // namespace

bool oracleAlignment(const cv::Mat& raw, const cv::Mat& gt, DepthOutputKind kind, OracleAlignment method,
                     double min_depth_m, double max_depth_m, DepthAlignment* alignment, std::string* reason,
                     bool* no_ground_truth) {
  if (raw.type() != CV_32FC1 || gt.type() != CV_32FC1 || raw.size() != gt.size()) {
    throw InputError("oracle alignment: prediction and ground truth must be 32-bit float maps of one size");
  }
  std::string local;
  std::string& why = reason ? *reason : local;
  why.clear();
  if (no_ground_truth) *no_ground_truth = false;
  const bool inverse = kind == DepthOutputKind::kRelativeInverseDepth;
  // x = what the model gives (depth, or raw disparity), y = the ground truth in the same space.
  std::vector<double> xs, ys;
  xs.reserve(static_cast<std::size_t>(raw.total()));
  ys.reserve(static_cast<std::size_t>(raw.total()));
  std::size_t gt_pixels = 0;
  for (int v = 0; v < raw.rows; ++v) {
    const float* r = raw.ptr<float>(v);
    const float* g = gt.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) {
      if (!(std::isfinite(g[u]) && g[u] >= min_depth_m && g[u] <= max_depth_m)) continue;
      ++gt_pixels;
      if (!std::isfinite(r[u])) continue;
      if (!inverse && !(r[u] > 0.0f)) continue;
      xs.push_back(r[u]);
      ys.push_back(inverse ? 1.0 / g[u] : g[u]);
    }
  }
  if (gt_pixels < 2) {
    if (no_ground_truth) *no_ground_truth = true;
    why = "fewer than 2 ground-truth pixels in the depth range: nothing to fit";
    return false;
  }
  if (xs.size() < 2) {
    why = "too few pixels with a usable prediction: " + std::to_string(xs.size()) + " of " +
          std::to_string(gt_pixels) + " ground-truth pixels have a finite" + std::string(inverse ? "" : ", positive") +
          " prediction";
    return false;
  }
  const char* no_spread = "the prediction has no spread over the ground-truth pixels (one value everywhere)";
  DepthAlignment a;
  if (method == OracleAlignment::kMedian) {
    std::vector<double> xm = xs, ym = ys;
    const double mx = median(xm), my = median(ym);
    if (!inverse) {
      if (!(mx > 0)) {
        why = "the median prediction is not positive";
        return false;
      }
      a.scale = my / mx;
    } else {
      double dx = 0, dy = 0;
      for (std::size_t i = 0; i < xs.size(); ++i) {
        dx += std::abs(xs[i] - mx);
        dy += std::abs(ys[i] - my);
      }
      if (!(dx > 0)) {
        why = no_spread;
        return false;
      }
      a.scale = dy / dx;
      a.shift = my - a.scale * mx;
    }
  } else if (!inverse) {
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      sxy += xs[i] * ys[i];
      sxx += xs[i] * xs[i];
    }
    if (!(sxx > 0)) {
      why = no_spread;
      return false;
    }
    a.scale = sxy / sxx;
  } else {
    const double n = static_cast<double>(xs.size());
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      mx += xs[i];
      my += ys[i];
    }
    mx /= n;
    my /= n;
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      sxy += (xs[i] - mx) * (ys[i] - my);
      sxx += (xs[i] - mx) * (xs[i] - mx);
    }
    if (!(sxx > 0)) {
      why = no_spread;
      return false;
    }
    a.scale = sxy / sxx;
    a.shift = my - a.scale * mx;
  }
  if (!(std::isfinite(a.scale) && std::isfinite(a.shift))) {
    why = "the fit is not finite";
    return false;
  }
  if (!(a.scale > 0)) {
    std::ostringstream m;
    m << "the fitted scale is not positive: " << a.scale << "; the prediction falls where the ground truth "
      << (inverse ? "disparity" : "depth") << " rises (an output of the other kind, "
      << (inverse ? "depth given as inverse depth?" : "inverse depth given as depth?") << ")";
    why = m.str();
    return false;
  }
  *alignment = a;
  return true;
}

}  // namespace pose_aware_depth
