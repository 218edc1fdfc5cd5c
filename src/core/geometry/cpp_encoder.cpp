#include "pose_aware_depth/core/geometry/cpp_encoder.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include <Eigen/LU>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"

namespace pose_aware_depth {

namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------------
// Row geometry. Along row v, s(u) = s_row + gx (u - cx) / fx = A (u - u0) with A = gx / fx and u0 the
// column where the ray is parallel to the floor (the horizon, possibly far outside the image). With
// d = u - u0 in pixels, M = a / |s| = (a / |A|) / |d|, a = h (floor side) or C - h (ceiling side), so
//   atan:  CPP = atan2(y, x),          x = |d|, y = a / |A|  (both in pixels)
//   clip:  CPP = min(k / x, 2) - 1,    k = 2 a / (tau |A|)
// d is evaluated in float as (u - n0) - f0 with u0 = n0 + f0, n0 integral: u - n0 is exact, so d has
// the exact sign and a relative error of about one float ulp everywhere, also next to the horizon
// (s itself in float would carry an absolute error ~1e-7, i.e. ~1e-7 / h rad next to the horizon).
// d is monotonic in u, so each row splits into a side with d <= 0 and a side with d > 0, each with a
// fixed a, and within a side into the three intervals of the atan range reduction below: the row
// loops have no per-pixel select or branch and auto-vectorise.
//
// Float atan of the first quadrant, atan2(y, x) with y > 0, x >= 0, reduced to |z| <= tan(pi/8):
//   steep  x < y tan(pi/8):                  pi/2 - atan(x / y)
//   diag   y tan(pi/8) <= x < y tan(3pi/8):  pi/4 + atan((y - x) / (y + x))
//   flat   x >= y tan(3pi/8):                atan(y / x)
// atan(z) ~ z + z^3 P(z^2), P cubic. The coefficients were fitted for this encoder (Lawson-weighted
// least squares towards the minimax fit of the absolute error on [0, tan(pi/8)], in double); the fit's
// own error is 4.9e-9 rad, evaluated in float about 2e-8, below the float rounding of a result near
// pi/2 (6e-8). The interval ends are computed in double from u0; a pixel placed in the neighbouring
// interval by rounding has |z| exceeding tan(pi/8) by a relative ~1e-7 only, where P is still accurate.
constexpr float kAtanC0 = -3.3332756660e-01f;
constexpr float kAtanC1 = 1.9971878981e-01f;
constexpr float kAtanC2 = -1.3824450323e-01f;
constexpr float kAtanC3 = 7.9025871018e-02f;
constexpr double kTanPi8 = 0.41421356237309504880;   // tan(pi/8)
constexpr double kTan3Pi8 = 2.41421356237309504880;  // tan(3pi/8)
// Offsets as a float head plus the remainder, so that float(pi/2) (off by 4.4e-8) adds no error of
// its own beyond the final rounding.
constexpr float kHalfPiHi = static_cast<float>(kPi / 2);
constexpr float kHalfPiLo = static_cast<float>(kPi / 2 - static_cast<double>(kHalfPiHi));
constexpr float kQuarterPiHi = static_cast<float>(kPi / 4);
constexpr float kQuarterPiLo = static_cast<float>(kPi / 4 - static_cast<double>(kQuarterPiHi));

inline float atanReduced(float z) {
  const float w = z * z;
  const float p = ((kAtanC3 * w + kAtanC2) * w + kAtanC1) * w + kAtanC0;
  return z + z * w * p;
}

struct RowLine {
  double u0 = 0.0;   ///< horizon column, s(u0) = 0
  float n0 = 0.0f;   ///< integral part of u0 (u0 itself beyond 2^24, where the image is far away)
  float f0 = 0.0f;   ///< u0 - n0
  /// d(u) = u - u0 in float, exact sign, monotonic non-decreasing in u.
  float d(int u) const { return (static_cast<float>(u) - n0) - f0; }
};

RowLine makeRowLine(double u0) {
  RowLine r;
  r.u0 = u0;
  const double n = std::fabs(u0) < 16777216.0 ? std::nearbyint(u0) : u0;
  r.n0 = static_cast<float>(n);
  r.f0 = static_cast<float>(u0 - static_cast<double>(r.n0));
  return r;
}

// Clamps a double index (possibly +-inf or huge) to [lo, hi].
int clampIndex(double i, int lo, int hi) {
  if (!(i > lo)) return lo;  // also NaN
  if (i >= hi) return hi;
  return static_cast<int>(i);
}

// out[u] for u in [b, e): the three atan intervals. x = |d(u)|. Each loop clamps x to its interval
// (so |z| <= tan(pi/8)): a no-op, up to rounding, for every pixel the interval ends put there correctly;
// it only matters for absurd heights (say 1e-20 m), where y is so small that the interval ends are
// lost in the rounding of u0: a pixel next to the horizon could then land in the wrong interval, far
// outside the range of the polynomial (or divide by x = 0).
void atanSteep(const RowLine& r, int b, int e, float y, float* out) {
  const float n0 = r.n0, f0 = r.f0, neg_inv_y = -1.0f / y;
  const float x_max = y * static_cast<float>(kTanPi8);
  for (int u = b; u < e; ++u) {
    const float x = std::fabs((static_cast<float>(u) - n0) - f0);
    out[u] = kHalfPiHi + (atanReduced(std::min(x, x_max) * neg_inv_y) + kHalfPiLo);
  }
}
void atanDiag(const RowLine& r, int b, int e, float y, float* out) {
  const float n0 = r.n0, f0 = r.f0;
  const float x_min = y * static_cast<float>(kTanPi8), x_max = y * static_cast<float>(kTan3Pi8);
  for (int u = b; u < e; ++u) {
    const float x = std::min(std::max(std::fabs((static_cast<float>(u) - n0) - f0), x_min), x_max);
    out[u] = kQuarterPiHi + (atanReduced((y - x) / (y + x)) + kQuarterPiLo);
  }
}
void atanFlat(const RowLine& r, int b, int e, float y, float* out) {
  const float n0 = r.n0, f0 = r.f0;
  const float x_min = y * static_cast<float>(kTan3Pi8);
  for (int u = b; u < e; ++u) {
    const float x = std::fabs((static_cast<float>(u) - n0) - f0);
    out[u] = atanReduced(y / std::max(x, x_min));
  }
}

// One side of the horizon, [b, e), with y > 0 (pixels). right: d > 0 there, x = u - u0 grows with u;
// otherwise d <= 0 and x = u0 - u shrinks with u.
void atanSide(const RowLine& r, int b, int e, bool right, double y_d, float* out) {
  if (b >= e) return;
  const float y = std::min(std::max(static_cast<float>(y_d), FLT_MIN), FLT_MAX);
  const double t_steep = y_d * kTanPi8, t_diag = y_d * kTan3Pi8;  // interval ends in x
  if (right) {
    const int s1 = clampIndex(std::ceil(r.u0 + t_steep), b, e);  // first pixel with x >= t_steep
    const int s2 = clampIndex(std::ceil(r.u0 + t_diag), s1, e);
    atanSteep(r, b, s1, y, out);
    atanDiag(r, s1, s2, y, out);
    atanFlat(r, s2, e, y, out);
  } else {
    const int s2 = clampIndex(std::floor(r.u0 - t_diag) + 1.0, b, e);  // first pixel with x < t_diag
    const int s1 = clampIndex(std::floor(r.u0 - t_steep) + 1.0, s2, e);
    atanFlat(r, b, s2, y, out);
    atanDiag(r, s2, s1, y, out);
    atanSteep(r, s1, e, y, out);
  }
}

// clip on one side, k > 0 (pixels): saturated (1) where x <= k / 2, else min(k / x, 2) - 1, written
// k / max(x, k / 2) - 1 (the same, and it vectorises, which a min of the quotient does not under GCC's
// default -ftrapping-math); it keeps values next to the saturation end inside [-1, 1] whatever the
// rounding of the interval end.
void clipSide(const RowLine& r, int b, int e, bool right, double k_d, float* out) {
  if (b >= e) return;
  const float k = std::min(std::max(static_cast<float>(k_d), FLT_MIN), FLT_MAX);
  const float n0 = r.n0, f0 = r.f0, half_k = k * 0.5f;
  const double t = k_d / 2.0;
  int cb = b, ce = e;  // the computed interval
  if (right) {
    cb = clampIndex(std::floor(r.u0 + t) + 1.0, b, e);
    std::fill(out + b, out + cb, 1.0f);
  } else {
    ce = clampIndex(std::ceil(r.u0 - t), b, e);
    std::fill(out + ce, out + e, 1.0f);
  }
  for (int u = cb; u < ce; ++u) {
    const float x = std::fabs((static_cast<float>(u) - n0) - f0);
    out[u] = k / std::max(x, half_k) - 1.0f;
  }
}

// ---------------------------------------------------------------------------------------------------
// Scalar double-precision definition, shared by the reference and by the constant-row path.
double valueFromS(double s, double h, double ceiling, CppVariant variant, double tau, bool* fallback) {
  double m;
  if (s > 0.0) {
    m = h / s;
  } else if (s < 0.0) {
    m = (ceiling - h) / (-s);
  } else {
    m = std::numeric_limits<double>::infinity();
  }
  const bool bad = !(m > 0.0);
  if (fallback) *fallback = bad;
  if (variant == CppVariant::kClip) return bad ? -1.0 : 2.0 * std::min(m, tau) / tau - 1.0;
  return bad ? 0.0 : std::atan(m);
}

void checkFinite(double value, const char* name, const char* unit_and_fix) {
  if (!std::isfinite(value)) {
    std::ostringstream s;
    s << "CPP encoder: " << name << " = " << value << " must be finite (" << unit_and_fix << ")";
    throw InputError(s.str());
  }
}

void validateOptions(const CppEncoderOptions& o) {
  if (!(std::isfinite(o.ceiling_m) && o.ceiling_m > 0.0)) {
    std::ostringstream s;
    s << "CPP encoder: ceiling height C = " << o.ceiling_m
      << " m must be finite and positive (metres above the floor; the paper uses 3.0)";
    throw InputError(s.str());
  }
  if (!(std::isfinite(o.clip_tau_m) && o.clip_tau_m > 0.0)) {
    std::ostringstream s;
    s << "CPP encoder: clip tau = " << o.clip_tau_m
      << " m must be finite and positive (metres; the paper uses 20)";
    throw InputError(s.str());
  }
  if (o.variant != CppVariant::kAtan && o.variant != CppVariant::kClip &&
      o.variant != CppVariant::kNaive) {
    throw InputError("CPP encoder: unknown variant value (use atan, clip or naive)");
  }
}

void validatePose(const CameraPose& p) {
  checkFinite(p.pitch, "camera pose pitch", "radians, 0 = looking down, pi/2 = horizontal");
  checkFinite(p.roll, "camera pose roll", "radians");
  checkFinite(p.height, "camera pose height", "metres above the floor");
}

struct NaiveValues {
  double theta, omega, height;
};

NaiveValues naiveValues(const CameraPose& pose, double ceiling) {
  double pitch = 0.0, roll = 0.0;
  pitchRollFromGravity(gravityFromPitchRoll(pose.pitch, pose.roll), &pitch, &roll);
  return {2.0 * pitch / kPi - 1.0, roll / (kPi / 2.0), 2.0 * pose.height / ceiling - 1.0};
}


}  // namespace

const char* cppVariantName(CppVariant variant) {
  switch (variant) {
    case CppVariant::kAtan:
      return "atan";
    case CppVariant::kClip:
      return "clip";
    case CppVariant::kNaive:
      return "naive";
  }
  return "unknown";
}

CppVariant parseCppVariant(const std::string& name) {
  if (name == "atan") return CppVariant::kAtan;
  if (name == "clip") return CppVariant::kClip;
  if (name == "naive") return CppVariant::kNaive;
  throw InputError("CPP variant '" + printable(name) + "' is unknown: use atan (the paper's CPP), clip or naive");
}

int cppVariantChannels(CppVariant variant) { return variant == CppVariant::kNaive ? 3 : 1; }

CppEncoder::CppEncoder(const CameraIntrinsics& intrinsics, const CppEncoderOptions& options)
    : intrinsics_(intrinsics), options_(options) {
  intrinsics_.validate("CPP encoder intrinsics");
  validateOptions(options_);
  // Columns are handled as exact floats (u < 2^24); 2^20 also keeps C * H * W well inside cv::Mat.
  constexpr int kMaxSide = 1 << 20;
  if (intrinsics_.width > kMaxSide || intrinsics_.height > kMaxSide) {
    std::ostringstream s;
    s << "CPP encoder intrinsics: image size " << intrinsics_.width << "x" << intrinsics_.height
      << " is too large (at most " << kMaxSide << " pixels per side)";
    throw InputError(s.str());
  }
  ray_y_.resize(static_cast<std::size_t>(intrinsics_.height));
  for (int v = 0; v < intrinsics_.height; ++v) ray_y_[v] = (v - intrinsics_.cy) / intrinsics_.fy;
  max_abs_ray_x_ = std::max(std::fabs(0.0 - intrinsics_.cx), std::fabs(intrinsics_.width - 1.0 - intrinsics_.cx)) /
                   intrinsics_.fx;
}

std::size_t CppEncoder::floatCount() const {
  return static_cast<std::size_t>(channels()) * static_cast<std::size_t>(intrinsics_.width) *
         static_cast<std::size_t>(intrinsics_.height);
}

CppMap CppEncoder::encode(const CameraPose& pose) const {
  validatePose(pose);
  const int w = intrinsics_.width, h = intrinsics_.height, c = channels();
  cv::Mat block(c * h, w, CV_32FC1);  // contiguous C x H x W
  CppMap map;
  map.status = encodeInto(pose, block.ptr<float>(), floatCount());
  for (int i = 0; i < c; ++i) map.planes.push_back(block.rowRange(i * h, (i + 1) * h));
  return map;
}

CppEncodeStatus CppEncoder::encodeInto(const CameraPose& pose, float* dst, std::size_t dst_floats) const {
  validatePose(pose);
  if (dst == nullptr) throw InputError("CPP encoder: the destination buffer is null");
  if (dst_floats != floatCount()) {
    std::ostringstream s;
    s << "CPP encoder: the destination buffer holds " << dst_floats << " floats, but a "
      << cppVariantName(options_.variant) << " map of " << intrinsics_.width << "x"
      << intrinsics_.height << " needs " << floatCount() << " (" << channels() << " x H x W)";
    throw InputError(s.str());
  }
  const int w = intrinsics_.width, rows = intrinsics_.height;
  const double ceiling = options_.ceiling_m, tau = options_.clip_tau_m, hgt = pose.height;
  CppEncodeStatus status;
  status.outside_room = !(hgt > 0.0 && hgt < ceiling);

  if (options_.variant == CppVariant::kNaive) {
    const NaiveValues nv = naiveValues(pose, ceiling);
    const std::size_t plane = static_cast<std::size_t>(w) * rows;
    std::fill(dst, dst + plane, static_cast<float>(nv.theta));
    std::fill(dst + plane, dst + 2 * plane, static_cast<float>(nv.omega));
    std::fill(dst + 2 * plane, dst + 3 * plane, static_cast<float>(nv.height));
    return status;
  }

  const Eigen::Vector3d g = gravityFromPitchRoll(pose.pitch, pose.roll);
  const bool clip = options_.variant == CppVariant::kClip;
  // a of each side of the horizon, in metres (atan) or as 2 a / tau (clip); not positive = fallback.
  const double a_floor = clip ? 2.0 * hgt / tau : hgt;
  const double a_ceil = clip ? 2.0 * (ceiling - hgt) / tau : ceiling - hgt;
  const float fallback_value = clip ? -1.0f : 0.0f;
  const double gx = g.x(), fx = intrinsics_.fx, cx = intrinsics_.cx;
  const double row_variation = std::fabs(gx) * max_abs_ray_x_;  // max |s(u) - s_row| along a row

  for (int v = 0; v < rows; ++v) {
    const double s_row = g.y() * ray_y_[v] + g.z();  // s at u = cx
    float* out = dst + static_cast<std::size_t>(v) * w;
    if (row_variation <= 1e-17 * std::fabs(s_row)) {
      // s is constant along the row to double precision (always so for gx = 0, e.g. roll = 0): one
      // double-precision value fills it. (s_row = 0 with gx = 0 lands here as well: M = +inf.)
      bool bad = false;
      const double value = valueFromS(s_row, hgt, ceiling, options_.variant, tau, &bad);
      std::fill(out, out + w, static_cast<float>(value));
      if (bad) status.fallback_pixels += w;
      continue;
    }
    // s(u) = A (u - u0); |u0 - cx| < 1e17 * max |u - cx| here, so u0 is finite.
    const double slope = gx / fx;
    const RowLine line = makeRowLine(cx - s_row / slope);
    // k: the first column with d > 0 (d is monotonic, so a short walk from the estimate).
    int k = clampIndex(std::floor(line.u0), 0, w);
    while (k > 0 && line.d(k - 1) > 0.0f) --k;
    while (k < w && !(line.d(k) > 0.0f)) ++k;
    // The right side [k, w) has s > 0 (floor) when the slope is positive.
    const double a_right = slope > 0.0 ? a_floor : a_ceil;
    const double a_left = slope > 0.0 ? a_ceil : a_floor;
    const double inv_abs_slope = 1.0 / std::fabs(slope);
    for (int side = 0; side < 2; ++side) {
      const bool right = side == 1;
      const int b = right ? k : 0, e = right ? w : k;
      if (b >= e) continue;
      const double a = right ? a_right : a_left;
      if (a > 0.0) {
        if (clip) {
          clipSide(line, b, e, right, a * inv_abs_slope, out);
        } else {
          atanSide(line, b, e, right, a * inv_abs_slope, out);
        }
        continue;
      }
      // The whole side looks at its plane from behind. (A column with d exactly 0 ends the left side;
      // it is within rounding of the horizon, where the definition jumps between the fallback and
      // M = +inf on the last bit of s, so it is not treated apart.)
      std::fill(out + b, out + e, fallback_value);
      status.fallback_pixels += e - b;
    }
  }
  return status;
}

double cppReferenceValue(const CameraIntrinsics& intrinsics, const CppEncoderOptions& options,
                         const CameraPose& pose, double u, double v, int channel, bool* fallback) {
  intrinsics.validate("CPP reference intrinsics");
  validateOptions(options);
  validatePose(pose);
  checkFinite(u, "pixel u", "column");
  checkFinite(v, "pixel v", "row");
  if (fallback) *fallback = false;
  if (channel < 0 || channel >= cppVariantChannels(options.variant)) {
    std::ostringstream s;
    s << "CPP reference: channel " << channel << " does not exist for the "
      << cppVariantName(options.variant) << " variant";
    throw InputError(s.str());
  }
  if (options.variant == CppVariant::kNaive) {
    const NaiveValues nv = naiveValues(pose, options.ceiling_m);
    return channel == 0 ? nv.theta : channel == 1 ? nv.omega : nv.height;
  }
  const Eigen::Vector3d r = intrinsics.K().inverse() * Eigen::Vector3d(u, v, 1.0);
  const double s = gravityFromPitchRoll(pose.pitch, pose.roll).dot(r);
  return valueFromS(s, pose.height, options.ceiling_m, options.variant, options.clip_tau_m, fallback);
}

}  // namespace pose_aware_depth
