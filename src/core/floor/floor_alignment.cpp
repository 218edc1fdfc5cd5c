#include "pose_aware_depth/core/floor/floor_alignment.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Candidate {
  int index;      ///< v * width + u in the prediction
  float x;        ///< the prior's disparity of the plane along this ray, 1/m
  float y;        ///< the prediction in disparity space (1 / raw, or raw for inverse depth)
  float plane_m;  ///< distance from the camera to the plane this ray meets (h or H - h), m
  float lx;       ///< d ln x / de, the plane's log-disparity gradient along e, 1/px
  float gy;       ///< d y / de of the smoothed prediction, y units / px; NaN where not measurable
  float gp;       ///< d y / de_perp (along the floor's lines of equal depth), y units / px
};

// splitmix64 step: deterministic pair draws, independent of the platform's std distributions.
std::uint64_t nextRandom(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A point under the floor is impossible; a point above it is merely furniture. Violators therefore
// cost more than an inlier gains, so that a table top (whose hypothesis puts the whole visible floor
// under the floor) loses even where it covers more pixels than the floor.
constexpr int kViolatorWeight = 3;

struct InlierTest {
  double lo, hi;          ///< band on rho = x / aligned disparity
  bool gradient;          ///< the plane test is on
  double grad_rel, grad_abs;
};

enum class Verdict { kOut, kBand, kInlier, kViolator };

// kBand: within the band but failing the plane test. rho = x / d with d = (y - beta) / alpha the
// aligned disparity; b = d ln d / de = gy / (y - beta).
inline Verdict classify(const Candidate& p, double inv_alpha, double beta, const InlierTest& t) {
  const double d = (p.y - beta) * inv_alpha;
  if (!(d > 0)) return Verdict::kViolator;  // aligned point at or beyond infinity: far beyond the floor
  const double rho = p.x / d;
  if (rho > t.hi) return Verdict::kViolator;
  if (rho < t.lo) return Verdict::kOut;
  if (t.gradient) {
    const double tol = t.grad_rel * std::abs(p.lx) + t.grad_abs;
    const double inv_y = 1.0 / (p.y - beta);
    // Along e the floor recedes at rate lx; across e (along its lines of equal depth) it does not
    // change, which a wall seen obliquely or a floor under a wrong roll does. The cross test is looser
    // (2 x): it is what catches a roll error, and measured stricter it cost coverage for no accuracy.
    if (!(std::abs(p.gy * inv_y - p.lx) <= tol) || !(std::abs(p.gp * inv_y) <= 2.0 * tol)) return Verdict::kBand;
  }
  return Verdict::kInlier;
}

// Inliers minus weighted violators of the line y = alpha x + beta on the candidates (a subsample when
// scoring hypotheses).
int score(const std::vector<Candidate>& c, double alpha, double beta, const InlierTest& t) {
  int s = 0;
  const double inv_alpha = 1.0 / alpha;
  for (const Candidate& p : c) {
    const Verdict v = classify(p, inv_alpha, beta, t);
    if (v == Verdict::kInlier) ++s;
    else if (v == Verdict::kViolator) s -= kViolatorWeight;
  }
  return s;
}

void refuse(FloorAlignmentResult* res, FloorRefusal why, const std::string& reason) {
  res->ok = false;
  res->refusal = why;
  res->reason = reason;
}

std::string refusal(int support, int min_support, const char* what) {
  std::ostringstream o;
  o << "only " << support << " pixels support " << what << " (need " << min_support
    << "): the camera may face a wall or the ceiling, the pose prior may be wrong, or the view shows no floor";
  return o.str();
}

// The prediction in disparity space (NaN where unusable), box-smoothed for gradients: a central
// difference of single network pixels is dominated by their noise.
cv::Mat smoothedDisparity(const cv::Mat& raw, bool inverse, int box) {
  cv::Mat y(raw.size(), CV_32FC1);
  for (int v = 0; v < raw.rows; ++v) {
    const float* r = raw.ptr<float>(v);
    float* o = y.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) {
      const float value = r[u];
      o[u] = (!std::isfinite(value) || (!inverse && !(value > 0.0f))) ? kNaN : (inverse ? value : 1.0f / value);
    }
  }
  if (box > 1) cv::boxFilter(y, y, -1, cv::Size(box, box), cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  return y;
}

}  // namespace

const char* floorRefusalName(FloorRefusal r) {
  switch (r) {
    case FloorRefusal::kNone: return "none";
    case FloorRefusal::kNoHeight: return "height";
    case FloorRefusal::kNoFloorRays: return "no_floor_rays";
    case FloorRefusal::kNoFloorLine: return "no_floor_line";
    case FloorRefusal::kNonPositiveScale: return "non_positive_scale";
    case FloorRefusal::kLittleSupport: return "little_support";
    case FloorRefusal::kFacingSurface: return "facing_surface";
    case FloorRefusal::kNarrowSpread: return "narrow_spread";
    case FloorRefusal::kTilted: return "tilted";
    case FloorRefusal::kNotFinite: return "not_finite";
  }
  return "?";
}

FloorAlignmentResult alignToFloor(const cv::Mat& raw, const CameraIntrinsics& k, const CameraPose& prior,
                                  DepthOutputKind kind, const FloorAlignmentOptions& opt) {
  if (raw.type() != CV_32FC1 || raw.empty()) {
    throw InputError("floor alignment: the prediction must be a non-empty 32-bit float, one-channel map");
  }
  if (k.width != raw.cols || k.height != raw.rows) {
    std::ostringstream s;
    s << "floor alignment: intrinsics are for " << k.width << "x" << k.height << " but the prediction is "
      << raw.cols << "x" << raw.rows << "; pass the model-resolution intrinsics";
    throw InputError(s.str());
  }
  k.validate("floor alignment intrinsics");
  if (!(std::isfinite(prior.pitch) && std::isfinite(prior.roll) && std::isfinite(prior.height))) {
    throw InputError("floor alignment: the pose prior is not finite; give a pitch, roll and height");
  }
  if (!(opt.inlier_band > 0 && opt.min_depth_m > 0 && opt.max_depth_m > opt.min_depth_m)) {
    throw InputError("floor alignment options: need inlier_band > 0 and 0 < min_depth_m < max_depth_m");
  }
  if (!(opt.gradient_tolerance >= 0 && opt.gradient_slack_per_rad >= 0)) {
    throw InputError("floor alignment options: gradient_tolerance and gradient_slack_per_rad must be >= 0");
  }
  FloorAlignmentResult res;
  const int w = raw.cols, h_px = raw.rows;
  res.stride = opt.stride > 0 ? opt.stride
                              : std::max(1, static_cast<int>(std::floor(std::sqrt(w * static_cast<double>(h_px) / 20000.0))));
  const int stride = res.stride;
  const double grid = std::ceil(static_cast<double>(w) / stride) * std::ceil(static_cast<double>(h_px) / stride);
  res.min_support = std::max(10, static_cast<int>(std::ceil(opt.min_support_fraction * grid)));
  const double h = prior.height;
  if (!(h > 0)) {
    refuse(&res, FloorRefusal::kNoHeight,
           "the pose prior's height is not positive (camera at or under the floor): no floor to align to");
    return res;
  }
  const bool inverse = kind == DepthOutputKind::kRelativeInverseDepth;
  const double ceil_h = opt.ceiling_height_m;
  const bool use_ceiling = std::isfinite(ceil_h) && ceil_h > h;
  const Eigen::Vector3d g = gravityFromPitchRoll(prior.pitch, prior.roll);
  const double x_min = 1.0 / opt.max_depth_m;
  const double x_max = isRelative(kind) ? std::numeric_limits<double>::infinity() : 1.0 / opt.min_depth_m;

  InlierTest test;
  test.lo = std::exp(-opt.inlier_band);
  test.hi = std::exp(opt.inlier_band);
  test.gradient = opt.gradient_tolerance > 0;
  test.grad_rel = opt.gradient_tolerance;
  test.grad_abs = opt.gradient_slack_per_rad / (0.5 * (k.fx + k.fy));
  // Gradient baseline and smoothing: 2 pixels and a 5 x 5 box at 160 pixels across, in proportion.
  const int gstep = std::max(1, static_cast<int>(std::lround(w / 80.0)));
  // s = g . K^-1 (u, v, 1) is affine in (u, v): its gradient per pixel, (su, sv), is constant, and so
  // is the direction e = (su, sv) / |(su, sv)| in which the plane's disparity changes fastest.
  const double su = g.x() / k.fx, sv = g.y() / k.fy;
  const double sn = std::hypot(su, sv);
  const double eu = sn > 0 ? su / sn : 0.0, ev = sn > 0 ? sv / sn : 1.0;
  const cv::Mat ys = test.gradient ? smoothedDisparity(raw, inverse, 2 * gstep + 1) : cv::Mat();
  auto ysAt = [&](int u, int v) -> double {
    return (u < 0 || v < 0 || u >= w || v >= h_px) ? std::numeric_limits<double>::quiet_NaN() : ys.at<float>(v, u);
  };

  std::vector<Candidate> cand;
  cand.reserve(static_cast<std::size_t>(grid));
  int rays = 0, unusable = 0;  // floor / ceiling rays in the depth range, and those without a usable output
  for (int v = 0; v < h_px; v += stride) {
    const float* r = raw.ptr<float>(v);
    const double ry = (v - k.cy) / k.fy;
    const double s_row = g.y() * ry + g.z();
    for (int u = 0; u < w; u += stride) {
      const double s = g.x() * (u - k.cx) / k.fx + s_row;
      double x, plane;
      if (s > 0) {
        x = s / h;
        plane = h;
      } else if (use_ceiling && s < 0) {
        x = -s / (ceil_h - h);
        plane = ceil_h - h;
      } else {
        continue;
      }
      if (x < x_min || x > x_max) continue;
      ++rays;
      const float value = r[u];
      if (!std::isfinite(value) || (!inverse && !(value > 0.0f))) {
        ++unusable;
        continue;
      }
      float gy = kNaN, gp = kNaN;
      if (test.gradient) {
        const double du = (ysAt(u + gstep, v) - ysAt(u - gstep, v)) / (2.0 * gstep);
        const double dv = (ysAt(u, v + gstep) - ysAt(u, v - gstep)) / (2.0 * gstep);
        gy = static_cast<float>(eu * du + ev * dv);
        gp = static_cast<float>(-ev * du + eu * dv);
      }
      // d ln x / de = (ds / de) / s on the floor (x = s / h) and on the ceiling (x = -s / (H - h)).
      cand.push_back({v * w + u, static_cast<float>(x), inverse ? value : 1.0f / value, static_cast<float>(plane),
                      static_cast<float>(sn / s), gy, gp});
    }
  }
  res.candidates = static_cast<int>(cand.size());
  if (res.candidates < res.min_support) {
    // Most floor rays without a usable value: the model's output is broken, not the view.
    if (rays >= res.min_support && 2 * unusable > rays) {
      std::ostringstream o;
      o << "the model's output is invalid: " << unusable << " of " << rays << " floor rays in the depth range are "
        << (inverse ? "NaN or infinite" : "NaN, infinite or not positive") << " (the model, not the view)";
      refuse(&res, FloorRefusal::kNoFloorRays, o.str());
    } else {
      refuse(&res, FloorRefusal::kNoFloorRays,
             refusal(res.candidates, res.min_support, "any floor ray in the depth range (with a finite prediction)"));
    }
    return res;
  }

  // ---- hypotheses, scored on a subsample ----
  std::vector<Candidate> sample;
  const std::size_t step = std::max<std::size_t>(1, cand.size() / 800);
  for (std::size_t i = 0; i < cand.size(); i += step) sample.push_back(cand[i]);
  double alpha = 1.0, beta = 0.0;
  int best = std::numeric_limits<int>::min();
  if (!inverse) {
    std::vector<double> q(sample.size());
    for (std::size_t i = 0; i < sample.size(); ++i) q[i] = sample[i].y / sample[i].x;
    std::sort(q.begin(), q.end());
    constexpr int kQuantiles = 64;
    for (int j = 1; j <= kQuantiles; ++j) {
      const double a = q[std::min(q.size() - 1, q.size() * j / (kQuantiles + 1))];
      if (!(a > 0) || !std::isfinite(a)) continue;
      const int sc = score(sample, a, 0.0, test);
      if (sc > best) best = sc, alpha = a;
    }
  } else {
    float xs_lo = sample[0].x, xs_hi = sample[0].x;
    for (const Candidate& p : sample) xs_lo = std::min(xs_lo, p.x), xs_hi = std::max(xs_hi, p.x);
    const double min_dx = 0.1 * (xs_hi - xs_lo);
    std::uint64_t state = 0x5EEDF100ULL;
    constexpr int kPairs = 160;
    for (int t = 0; t < kPairs; ++t) {
      const Candidate& a = sample[nextRandom(state) % sample.size()];
      const Candidate& b = sample[nextRandom(state) % sample.size()];
      const double dx = a.x - b.x;
      if (!(std::abs(dx) > min_dx)) continue;
      const double al = (a.y - b.y) / dx;
      if (!(al > 0) || !std::isfinite(al)) continue;
      const double be = a.y - al * a.x;
      const int sc = score(sample, al, be, test);
      if (sc > best) best = sc, alpha = al, beta = be;
    }
  }
  if (best == std::numeric_limits<int>::min()) {
    refuse(&res, FloorRefusal::kNoFloorLine,
           inverse ? "no floor line with a positive scale exists in the prediction (the floor's disparity does not "
                     "fall with distance); is the output really inverse depth?"
                   : "no positive finite scale puts the prediction on the floor");
    return res;
  }

  // ---- refinement: fit on the inliers, inliers of the fit ----
  std::vector<double> buf;
  buf.reserve(cand.size());
  int support = 0;
  for (int iter = 0; iter < 5; ++iter) {
    const double inv_alpha = 1.0 / alpha;
    support = 0;
    buf.clear();
    double sw = 0, swx = 0, swy = 0, swxx = 0, swxy = 0;
    for (const Candidate& p : cand) {
      if (classify(p, inv_alpha, beta, test) != Verdict::kInlier) continue;
      ++support;
      if (!inverse) {
        buf.push_back(p.y / p.x);
      } else {
        const double wt = 1.0 / (static_cast<double>(p.x) * p.x);
        sw += wt;
        swx += wt * p.x;
        swy += wt * p.y;
        swxx += wt * p.x * p.x;
        swxy += wt * p.x * p.y;
      }
    }
    if (support < 2) break;
    if (!inverse) {
      std::nth_element(buf.begin(), buf.begin() + buf.size() / 2, buf.end());
      alpha = buf[buf.size() / 2];
    } else {
      const double det = sw * swxx - swx * swx;
      if (!(det > 0)) break;
      const double al = (sw * swxy - swx * swy) / det;
      if (!(al > 0)) {
        res.support = support;
        refuse(&res, FloorRefusal::kNonPositiveScale,
               "the floor fit gives a non-positive scale (disparity rising with distance): the output is not "
               "inverse depth, or the pose prior is wrong");
        return res;
      }
      alpha = al;
      beta = (swy - al * swx) / sw;
    }
  }

  // ---- final support, residual, spread ----
  const double inv_alpha = 1.0 / alpha;
  support = 0;
  double sum_l2 = 0, sum_m2 = 0, sum_x = 0, sum_xx = 0;
  buf.clear();
  std::vector<double> tilt;  // direction of the prediction's gradient against e, rad
  if (test.gradient) tilt.reserve(cand.size());
  if (opt.keep_support_mask) res.support_mask = cv::Mat::zeros(raw.size(), CV_8UC1);
  for (const Candidate& p : cand) {
    const Verdict verdict = classify(p, inv_alpha, beta, test);
    if (verdict == Verdict::kBand) ++res.band_support;
    if (verdict != Verdict::kInlier) continue;
    ++res.band_support;
    ++support;
    const double rho = p.x / ((p.y - beta) * inv_alpha);
    const double l = std::log(rho);
    sum_l2 += l * l;
    sum_m2 += (p.plane_m * (rho - 1.0)) * (p.plane_m * (rho - 1.0));
    sum_x += p.x;
    sum_xx += static_cast<double>(p.x) * p.x;
    buf.push_back(p.x);
    if (test.gradient) tilt.push_back(p.lx > 0 ? std::atan2(p.gp, p.gy) : std::atan2(-p.gp, -p.gy));
    if (opt.keep_support_mask) res.support_mask.data[p.index] = 1;
  }
  res.support = support;
  if (support < res.min_support) {
    refuse(&res, FloorRefusal::kLittleSupport, refusal(support, res.min_support, "a floor plane"));
    return res;
  }
  res.residual_rel = std::sqrt(sum_l2 / support);
  res.residual_m = std::sqrt(sum_m2 / support);
  // A surface facing the camera (a wall, a cupboard front) can hold a band of rows at one distance
  // for any scale; a floor recedes. Demand that the support spans a range of distances.
  std::nth_element(buf.begin(), buf.begin() + buf.size() / 20, buf.end());
  const double x05 = buf[buf.size() / 20];
  std::nth_element(buf.begin(), buf.begin() + (buf.size() * 19) / 20, buf.end());
  const double x95 = buf[(buf.size() * 19) / 20];
  if (!(x95 >= opt.min_distance_ratio * x05)) {
    std::ostringstream o;
    o << "the supporting pixels span distances of only x" << x95 / x05 << " (need x" << opt.min_distance_ratio
      << "): they lie on a surface facing the camera (a wall?), not on a receding floor";
    refuse(&res, FloorRefusal::kFacingSurface, o.str());
    return res;
  }
  // The floor's lines of equal depth are parallel to the prior's horizon. Where the prediction's are
  // turned against it over the whole support, the prior's roll is wrong (or the surface is not the
  // floor); pixel by pixel the cross test is too loose to see it.
  if (!tilt.empty()) {
    std::nth_element(tilt.begin(), tilt.begin() + tilt.size() / 2, tilt.end());
    res.tilt_rad = tilt[tilt.size() / 2];
    if (!(std::abs(res.tilt_rad) <= opt.max_tilt_rad)) {
      std::ostringstream o;
      o << "the prediction's floor is turned by " << res.tilt_rad * 180.0 / M_PI
        << " deg against the prior's horizon (at most " << opt.max_tilt_rad * 180.0 / M_PI
        << "): the prior's roll may be wrong, or the surface is not the floor";
      refuse(&res, FloorRefusal::kTilted, o.str());
      return res;
    }
  }
  if (inverse) {
    const double mean = sum_x / support;
    const double sd = std::sqrt(std::max(0.0, sum_xx / support - mean * mean));
    if (!(sd > opt.min_shift_spread * mean)) {
      std::ostringstream o;
      o << "the floor pixels span too narrow a range of distances (spread " << sd / mean << " < "
        << opt.min_shift_spread << ") to fit a shift in inverse depth";
      refuse(&res, FloorRefusal::kNarrowSpread, o.str());
      return res;
    }
    res.alignment.scale = inv_alpha;
    res.alignment.shift = -beta * inv_alpha;
  } else {
    res.alignment.scale = alpha;
    res.alignment.shift = 0.0;
  }
  if (!(std::isfinite(res.alignment.scale) && res.alignment.scale > 0 && std::isfinite(res.alignment.shift))) {
    refuse(&res, FloorRefusal::kNotFinite, "the floor fit is not finite");
    return res;
  }
  res.ok = true;
  return res;
}

}  // namespace pose_aware_depth
