#include "pose_aware_depth/core/floor/floor_alignment.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include <Eigen/Core>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {

struct Candidate {
  float x;        ///< the prior's disparity of the plane along this ray, 1/m
  float y;        ///< the prediction in disparity space (1 / raw, or raw for inverse depth)
  float plane_m;  ///< distance from the camera to the plane this ray meets (h or H - h), m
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

// Inliers minus weighted violators of the line y = alpha x + beta on the candidates (a subsample when
// scoring hypotheses). rho = x / d with d = (y - beta) / alpha the aligned disparity.
int score(const std::vector<Candidate>& c, double alpha, double beta, double lo, double hi) {
  int s = 0;
  const double inv_alpha = 1.0 / alpha;
  for (const Candidate& p : c) {
    const double d = (p.y - beta) * inv_alpha;
    if (!(d > 0)) {
      s -= kViolatorWeight;  // aligned point at or beyond infinity: far beyond the floor
      continue;
    }
    const double rho = p.x / d;
    if (rho > hi) s -= kViolatorWeight;
    else if (rho >= lo) ++s;
  }
  return s;
}

std::string refusal(int support, int min_support, const char* what) {
  std::ostringstream o;
  o << "only " << support << " pixels support " << what << " (need " << min_support
    << "): the camera may face a wall or the ceiling, the pose prior may be wrong, or the view shows no floor";
  return o.str();
}

}  // namespace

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
  FloorAlignmentResult res;
  const int w = raw.cols, h_px = raw.rows;
  res.stride = opt.stride > 0 ? opt.stride
                              : std::max(1, static_cast<int>(std::floor(std::sqrt(w * static_cast<double>(h_px) / 20000.0))));
  const int stride = res.stride;
  const double grid = std::ceil(static_cast<double>(w) / stride) * std::ceil(static_cast<double>(h_px) / stride);
  res.min_support = std::max(10, static_cast<int>(std::ceil(opt.min_support_fraction * grid)));
  const double h = prior.height;
  if (!(h > 0)) {
    res.reason = "the pose prior's height is not positive (camera at or under the floor): no floor to align to";
    return res;
  }
  const bool inverse = kind == DepthOutputKind::kRelativeInverseDepth;
  const double ceil_h = opt.ceiling_height_m;
  const bool use_ceiling = std::isfinite(ceil_h) && ceil_h > h;
  const Eigen::Vector3d g = gravityFromPitchRoll(prior.pitch, prior.roll);
  const double x_min = 1.0 / opt.max_depth_m, x_max = 1.0 / opt.min_depth_m;

  std::vector<Candidate> cand;
  cand.reserve(static_cast<std::size_t>(grid));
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
      const float value = r[u];
      if (!std::isfinite(value)) continue;
      if (!inverse && !(value > 0.0f)) continue;
      cand.push_back({static_cast<float>(x), inverse ? value : 1.0f / value, static_cast<float>(plane)});
    }
  }
  res.candidates = static_cast<int>(cand.size());
  if (res.candidates < res.min_support) {
    res.reason = refusal(res.candidates, res.min_support, "any floor ray in the depth range");
    return res;
  }

  // ---- hypotheses, scored on a subsample ----
  const double lo = std::exp(-opt.inlier_band), hi = std::exp(opt.inlier_band);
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
      if (!(a > 0)) continue;
      const int sc = score(sample, a, 0.0, lo, hi);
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
      const int sc = score(sample, al, be, lo, hi);
      if (sc > best) best = sc, alpha = al, beta = be;
    }
    if (best == std::numeric_limits<int>::min()) {
      res.reason = "no floor line with a positive scale exists in the prediction (the floor's disparity does not "
                   "fall with distance); is the output really inverse depth?";
      return res;
    }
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
      const double d = (p.y - beta) * inv_alpha;
      if (!(d > 0)) continue;
      const double rho = p.x / d;
      if (rho < lo || rho > hi) continue;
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
        res.reason = "the floor fit gives a non-positive scale (disparity rising with distance): the output is not "
                     "inverse depth, or the pose prior is wrong";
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
  for (const Candidate& p : cand) {
    const double d = (p.y - beta) * inv_alpha;
    if (!(d > 0)) continue;
    const double rho = p.x / d;
    if (rho < lo || rho > hi) continue;
    ++support;
    const double l = std::log(rho);
    sum_l2 += l * l;
    sum_m2 += (p.plane_m * (rho - 1.0)) * (p.plane_m * (rho - 1.0));
    sum_x += p.x;
    sum_xx += static_cast<double>(p.x) * p.x;
  }
  res.support = support;
  if (support < res.min_support) {
    res.reason = refusal(support, res.min_support, "a floor plane");
    return res;
  }
  // A surface facing the camera (a wall, a cupboard front) can hold a band of rows at one distance
  // for any scale; a floor recedes. Demand that the support spans a range of distances.
  buf.clear();
  for (const Candidate& p : cand) {
    const double d = (p.y - beta) * inv_alpha;
    if (!(d > 0)) continue;
    const double rho = p.x / d;
    if (rho >= lo && rho <= hi) buf.push_back(p.x);
  }
  std::nth_element(buf.begin(), buf.begin() + buf.size() / 20, buf.end());
  const double x05 = buf[buf.size() / 20];
  std::nth_element(buf.begin(), buf.begin() + (buf.size() * 19) / 20, buf.end());
  const double x95 = buf[(buf.size() * 19) / 20];
  if (!(x95 >= opt.min_distance_ratio * x05)) {
    std::ostringstream o;
    o << "the supporting pixels span distances of only x" << x95 / x05 << " (need x" << opt.min_distance_ratio
      << "): they lie on a surface facing the camera (a wall?), not on a receding floor";
    res.reason = o.str();
    return res;
  }
  res.residual_rel = std::sqrt(sum_l2 / support);
  res.residual_m = std::sqrt(sum_m2 / support);
  if (inverse) {
    const double mean = sum_x / support;
    const double sd = std::sqrt(std::max(0.0, sum_xx / support - mean * mean));
    if (!(sd > opt.min_shift_spread * mean)) {
      std::ostringstream o;
      o << "the floor pixels span too narrow a range of distances (spread " << sd / mean << " < "
        << opt.min_shift_spread << ") to fit a shift in inverse depth";
      res.reason = o.str();
      return res;
    }
    res.alignment.scale = inv_alpha;
    res.alignment.shift = -beta * inv_alpha;
  } else {
    res.alignment.scale = alpha;
    res.alignment.shift = 0.0;
  }
  if (!(std::isfinite(res.alignment.scale) && res.alignment.scale > 0 && std::isfinite(res.alignment.shift))) {
    res.reason = "the floor fit is not finite";
    return res;
  }
  res.ok = true;
  return res;
}

AlignmentFilter::AlignmentFilter(double smoothing_s, double reset_gap_s)
    : smoothing_s_(smoothing_s), reset_gap_s_(reset_gap_s) {
  if (!std::isfinite(smoothing_s)) throw InputError("align_smoothing_s must be finite (seconds; 0: no smoothing)");
}

void AlignmentFilter::setSmoothing(double smoothing_s) {
  if (!std::isfinite(smoothing_s)) throw InputError("align_smoothing_s must be finite (seconds; 0: no smoothing)");
  smoothing_s_ = smoothing_s;
}

DepthAlignment AlignmentFilter::update(const DepthAlignment& fit, double stamp_s) {
  if (!(fit.scale > 0) || !std::isfinite(fit.scale) || !std::isfinite(fit.shift)) {
    throw InputError("alignment filter: the fit must have a positive finite scale");
  }
  const double dt = stamp_s - last_stamp_;
  if (!initialised_ || !(dt > 0) || dt > reset_gap_s_ || !(smoothing_s_ > 0)) {
    log_scale_ = std::log(fit.scale);
    shift_ = fit.shift;
    initialised_ = true;
  } else {
    const double k = 1.0 - std::exp(-dt / smoothing_s_);
    log_scale_ += k * (std::log(fit.scale) - log_scale_);
    shift_ += k * (fit.shift - shift_);
  }
  last_stamp_ = stamp_s;
  return current();
}

DepthAlignment AlignmentFilter::current() const {
  if (!initialised_) return identityAlignment();
  return DepthAlignment{std::exp(log_scale_), shift_};
}

}  // namespace pose_aware_depth
