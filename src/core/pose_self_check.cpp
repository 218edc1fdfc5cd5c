#include "pose_aware_depth/core/pose_self_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>

#include "pose_aware_depth/core/error.h"

namespace pose_aware_depth {

namespace {

constexpr double kDeg = M_PI / 180.0;
// A point under the floor is impossible, one above it is furniture (floor_alignment.cpp, same weight).
constexpr int kViolatorWeight = 3;

struct Point {
  Eigen::Vector3d p;
  double band;  // inlier half-width at this depth, m
};

std::uint64_t nextRandom(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// MSAC: an inlier gains 1 - (dist / band)^2, so that of two planes with the same inliers the closer
// one wins (a plane tilted through the floor and the foot of a wall would otherwise tie with it).
double score(const std::vector<Point>& pts, const Eigen::Vector3d& n, double d) {
  double s = 0;
  for (const Point& q : pts) {
    const double dist = n.dot(q.p) - d;  // > 0: beyond the plane, under the floor
    if (std::abs(dist) <= q.band) {
      const double r = dist / q.band;
      s += 1.0 - r * r;
    } else if (dist > q.band) {
      s -= kViolatorWeight;
    }
  }
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  if (v.size() % 2 == 1) return v[m];
  const double hi = v[m];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + m));
}

double wrapAngle(double a) {
  while (a > M_PI) a -= 2.0 * M_PI;
  while (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

}  // namespace

FloorObservation observeFloor(const cv::Mat& depth, const CameraIntrinsics& k, const CameraPose& prior,
                              const FloorObservationOptions& opt) {
  if (depth.type() != CV_32FC1 || depth.empty()) {
    throw InputError("pose self-check: the depth must be a non-empty 32-bit float, one-channel map (metres)");
  }
  if (k.width != depth.cols || k.height != depth.rows) {
    std::ostringstream s;
    s << "pose self-check: intrinsics are for " << k.width << "x" << k.height << " but the depth is " << depth.cols
      << "x" << depth.rows << "; pass the depth map's own intrinsics";
    throw InputError(s.str());
  }
  k.validate("pose self-check intrinsics");
  if (!(std::isfinite(prior.pitch) && std::isfinite(prior.roll) && std::isfinite(prior.height))) {
    throw InputError("pose self-check: the pose prior is not finite; give a pitch, roll and height");
  }
  if (!(opt.max_angle_deg > 0 && opt.max_angle_deg < 90 && opt.inlier_m >= 0 && opt.inlier_rel >= 0 &&
        opt.inlier_m + opt.inlier_rel > 0 && opt.min_depth_m >= 0 && opt.max_depth_m > opt.min_depth_m &&
        opt.hypotheses > 0 && opt.min_height_m >= 0)) {
    throw InputError("pose self-check options: need 0 < max_angle_deg < 90, inlier_m, inlier_rel >= 0 (not both 0), "
                     "0 <= min_depth_m < max_depth_m, hypotheses > 0 and min_height_m >= 0");
  }
  FloorObservation res;
  const Eigen::Vector3d g = gravityFromPitchRoll(prior.pitch, prior.roll);
  const int w = depth.cols, h = depth.rows;
  const int stride = std::max(1, static_cast<int>(std::floor(std::sqrt(w * static_cast<double>(h) / 4000.0))));
  const double grid = std::ceil(static_cast<double>(w) / stride) * std::ceil(static_cast<double>(h) / stride);
  // Only pixels below the prior's horizon: the ceiling and upper walls can never be floor, and the
  // floor's share of the candidates (so the chance that a random triple lies on it) rises.
  std::vector<Point> pts;
  pts.reserve(static_cast<std::size_t>(grid));
  for (int v = 0; v < h; v += stride) {
    const float* row = depth.ptr<float>(v);
    const double ry = (v - k.cy) / k.fy;
    for (int u = 0; u < w; u += stride) {
      const double z = row[u];
      if (!std::isfinite(z) || z < opt.min_depth_m || z > opt.max_depth_m) continue;
      const Eigen::Vector3d r((u - k.cx) / k.fx, ry, 1.0);
      if (!(g.dot(r) > 0)) continue;
      pts.push_back({z * r, opt.inlier_m + opt.inlier_rel * z});
    }
  }
  res.candidates = static_cast<int>(pts.size());
  res.min_support = std::max(10, static_cast<int>(std::ceil(opt.min_support_fraction * grid)));
  if (res.candidates < res.min_support) {
    res.reason = "only " + std::to_string(res.candidates) + " valid pixels below the prior's horizon (need " +
                 std::to_string(res.min_support) + "): the view shows no floor";
    return res;
  }

  std::vector<Point> sample;
  const std::size_t step = std::max<std::size_t>(1, pts.size() / 600);
  for (std::size_t i = 0; i < pts.size(); i += step) sample.push_back(pts[i]);
  const double cos_max = std::cos(opt.max_angle_deg * kDeg);
  std::uint64_t state = 0x5E1FC4ECULL;
  Eigen::Vector3d best_n = Eigen::Vector3d::Zero();
  double best_d = 0.0;
  double best = -std::numeric_limits<double>::infinity();
  for (int t = 0; t < opt.hypotheses; ++t) {
    const Eigen::Vector3d& a = sample[nextRandom(state) % sample.size()].p;
    const Eigen::Vector3d& b = sample[nextRandom(state) % sample.size()].p;
    const Eigen::Vector3d& c = sample[nextRandom(state) % sample.size()].p;
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-9)) continue;
    n /= len;
    if (n.dot(g) < 0) n = -n;
    if (n.dot(g) < cos_max) continue;
    const double d = n.dot(a);
    if (!(d >= opt.min_height_m)) continue;
    const double sc = score(sample, n, d);
    if (sc > best) best = sc, best_n = n, best_d = d;
  }
  if (best == -std::numeric_limits<double>::infinity()) {
    res.reason = "no plane within " + fmt(opt.max_angle_deg, 0) + " deg of the prior's gravity fits the prediction";
    return res;
  }

  // Weighted least squares (smallest principal axis of the inliers, Tukey weights (1 - (dist /
  // band)^2)^2), alternating with the inlier set.
  Eigen::Vector3d n = best_n;
  double d = best_d;
  int support = 0;
  double sum_r2 = 0.0;
  // The band narrows over the iterations: surfaces just above the floor (skirting, low furniture,
  // a wall's foot) fall out once the plane is close.
  constexpr int kIterations = 7;
  const double narrow[kIterations] = {1.0, 1.0, 0.6, 0.4, 0.3, 0.3, 1.0};
  for (int iter = 0; iter < kIterations; ++iter) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
    double sw = 0.0;
    support = 0;
    sum_r2 = 0.0;
    for (const Point& q : pts) {
      const double dist = n.dot(q.p) - d;
      const double band = narrow[iter] * q.band;
      if (std::abs(dist) > band) continue;
      ++support;
      sum_r2 += dist * dist;
      const double r = dist / band;
      const double wt = (1.0 - r * r) * (1.0 - r * r) / (band * band);
      sw += wt;
      mean += wt * q.p;
      second += wt * q.p * q.p.transpose();
    }
    if (support < 3 || !(sw > 0) || iter == kIterations - 1) break;  // the last pass: support, residual
    mean /= sw;
    const Eigen::Matrix3d cov = second / sw - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d m = eig.eigenvectors().col(0);
    if (m.dot(g) < 0) m = -m;
    if (!(m.dot(g) >= cos_max) || !std::isfinite(m.norm())) break;  // keep the last plane within the cone
    n = m.normalized();
    d = n.dot(mean);
  }
  res.support = support;
  if (support < res.min_support) {
    res.reason = "only " + std::to_string(support) + " pixels support a floor plane (need " +
                 std::to_string(res.min_support) + "): the camera may face a wall, or the view shows no floor";
    return res;
  }
  if (!(d >= opt.min_height_m)) {
    res.reason = "the fitted floor plane is less than min_height_m below the camera";
    return res;
  }
  res.gravity = n;
  pitchRollFromGravity(n, &res.pitch, &res.roll);
  res.height = d;
  res.residual_m = std::sqrt(sum_r2 / support);
  res.ok = true;
  return res;
}

PoseSelfCheck::PoseSelfCheck(const PoseCheckOptions& o) : options_(o) {
  if (!(std::isfinite(o.window_s) && o.window_s > 0)) throw InputError("pose_check_window_s must be > 0 s");
  if (o.min_frames < 1) throw InputError("pose_check_min_frames must be >= 1");
  if (!(o.max_height_error_m > 0 && o.max_pitch_error_deg > 0 && o.max_roll_error_deg > 0)) {
    throw InputError("pose_check_max_height_error_m, pose_check_max_pitch_error_deg and "
                     "pose_check_max_roll_error_deg must be > 0");
  }
}

void PoseSelfCheck::add(double stamp_s, const CameraPose& prior, const FloorObservation& obs, bool height_comparable) {
  if (!frames_.empty() && stamp_s < frames_.back().stamp_s) frames_.clear();
  Entry e;
  e.stamp_s = stamp_s;
  e.prior = prior;
  e.observed = obs.ok;
  e.height_comparable = height_comparable;
  e.image_pitch = obs.pitch;
  e.image_roll = obs.roll;
  e.image_height = obs.height;
  e.support = obs.support;
  frames_.push_back(e);
  while (!frames_.empty() && frames_.front().stamp_s < stamp_s - options_.window_s) frames_.pop_front();
}

PoseCheckReport PoseSelfCheck::report() const {
  PoseCheckReport r;
  r.frames = static_cast<int>(frames_.size());
  std::vector<double> dp, dr, dh, ph, ih, sup;
  for (const Entry& e : frames_) {
    if (!e.observed) continue;
    ++r.frames_observed;
    dp.push_back((e.prior.pitch - e.image_pitch) / kDeg);
    dr.push_back(wrapAngle(e.prior.roll - e.image_roll) / kDeg);
    sup.push_back(e.support);
    if (e.height_comparable) {
      dh.push_back(e.prior.height - e.image_height);
      ph.push_back(e.prior.height);
      ih.push_back(e.image_height);
    }
  }
  if (r.frames_observed < options_.min_frames) {
    r.text = "collecting: " + std::to_string(r.frames_observed) + " of " + std::to_string(options_.min_frames) +
             " frames with a visible floor in the last " + fmt(options_.window_s, 1) + " s";
    return r;
  }
  r.ready = true;
  r.pitch_offset_deg = median(dp);
  r.roll_offset_deg = median(dr);
  r.support = static_cast<int>(median(sup));
  // Heights only when most observed frames can compare them (a metric prediction).
  r.height_checked = 2 * dh.size() > static_cast<std::size_t>(r.frames_observed);
  if (r.height_checked) {
    r.height_error_m = median(dh);
    r.prior_height_m = median(ph);
    r.image_height_m = median(ih);
    r.height_bad = std::abs(r.height_error_m) > options_.max_height_error_m;
  }
  r.pitch_bad = std::abs(r.pitch_offset_deg) > options_.max_pitch_error_deg;
  r.roll_bad = std::abs(r.roll_offset_deg) > options_.max_roll_error_deg;
  r.ok = !(r.height_bad || r.pitch_bad || r.roll_bad);
  std::vector<std::string> parts;
  if (r.height_bad) {
    parts.push_back(options_.height_name + " " + fmt(r.prior_height_m, 2) + " m, the image says " +
                    fmt(r.image_height_m, 2) + " m: " + options_.height_fix);
  }
  if (r.pitch_bad) {
    parts.push_back("pitch off by " + fmt(r.pitch_offset_deg, 1) + " deg (prior minus image): " + options_.angle_fix);
  }
  if (r.roll_bad) {
    parts.push_back("roll off by " + fmt(r.roll_offset_deg, 1) + " deg (prior minus image): " + options_.angle_fix);
  }
  if (parts.empty()) {
    r.text = "pose prior agrees with the image (pitch " + fmt(r.pitch_offset_deg, 1) + " deg, roll " +
             fmt(r.roll_offset_deg, 1) + " deg" +
             (r.height_checked ? ", height " + fmt(r.height_error_m, 2) + " m" : std::string(", height not comparable")) +
             " off, " + std::to_string(r.frames_observed) + " frames)";
  } else {
    r.text = parts[0];
    for (std::size_t i = 1; i < parts.size(); ++i) r.text += "; " + parts[i];
  }
  return r;
}

}  // namespace pose_aware_depth
