#include "pose_aware_depth/core/floor/pose_self_check.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"

namespace pose_aware_depth {

namespace {

constexpr double kDeg = M_PI / 180.0;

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
  if (!(opt.max_angle_deg > 0 && opt.max_angle_deg < 90 && opt.inlier_m > 0 && opt.min_depth_m >= 0 &&
        opt.max_depth_m > opt.min_depth_m && opt.min_height_m >= 0 && opt.smooth_px >= 0 &&
        opt.min_support_fraction >= 0)) {
    throw InputError("pose self-check options: need 0 < max_angle_deg < 90, inlier_m > 0, "
                     "0 <= min_depth_m < max_depth_m, min_height_m >= 0, smooth_px >= 0 and "
                     "min_support_fraction >= 0");
  }
  FloorObservation res;
  const Eigen::Vector3d g = gravityFromPitchRoll(prior.pitch, prior.roll);
  FloorEstimatorOptions eo;
  eo.min_depth_m = opt.min_depth_m;
  eo.max_depth_m = opt.max_depth_m;
  eo.up_hint = -g;
  eo.max_up_angle_deg = opt.max_angle_deg;
  eo.inlier_distance_m = opt.inlier_m;
  eo.smooth_px = opt.smooth_px;

  // Only pixels below the prior's horizon: the ceiling and upper walls can never be floor, and the
  // floor's share of the estimator's points rises. The candidates are counted on the estimator's grid.
  const int w = depth.cols, h = depth.rows;
  const int stride =
      std::max(1, static_cast<int>(std::floor(std::sqrt(w * static_cast<double>(h) / eo.max_points_per_frame))));
  const double grid = std::ceil(static_cast<double>(w) / stride) * std::ceil(static_cast<double>(h) / stride);
  cv::Mat below(depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (int v = 0; v < h; ++v) {
    const float* in = depth.ptr<float>(v);
    float* out = below.ptr<float>(v);
    const double s_row = g.y() * (v - k.cy) / k.fy + g.z();
    for (int u = 0; u < w; ++u) {
      if (!(g.x() * (u - k.cx) / k.fx + s_row > 0)) continue;
      const float z = in[u];
      out[u] = z;
      if (v % stride == 0 && u % stride == 0 && std::isfinite(z) && z >= opt.min_depth_m && z <= opt.max_depth_m) {
        ++res.candidates;
      }
    }
  }
  res.min_support = std::max(10, static_cast<int>(std::ceil(opt.min_support_fraction * grid)));
  if (res.candidates < res.min_support) {
    res.reason = "only " + std::to_string(res.candidates) + " valid pixels below the prior's horizon (need " +
                 std::to_string(res.min_support) + "): the view shows no floor";
    return res;
  }
  eo.min_floor_points = res.min_support;
  eo.manual_fix = "this frame gives no floor observation (the camera may face a wall, or the view shows no floor)";
  FloorEstimate e;
  try {
    e = estimateFloorSingleFrame(below, k, eo);
  } catch (const InputError& err) {
    res.reason = err.what();
    return res;
  }
  res.support = e.inliers;
  if (res.support < res.min_support) {
    res.reason = "only " + std::to_string(res.support) + " pixels support a floor plane (need " +
                 std::to_string(res.min_support) + "): the camera may face a wall, or the view shows no floor";
    return res;
  }
  const CameraPose floor = poseFromFloor(e, Eigen::Isometry3d::Identity());
  if (!(floor.height >= opt.min_height_m)) {
    res.reason = "the fitted floor plane is less than min_height_m below the camera";
    return res;
  }
  res.gravity = -e.up.normalized();
  res.pitch = floor.pitch;
  res.roll = floor.roll;
  res.height = floor.height;
  res.residual_m = e.residual_m;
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
