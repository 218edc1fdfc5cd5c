// A pose prior against its depth's floor (floor_pose_check.h).
#include "pose_aware_depth/core/floor/floor_pose_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {

constexpr double kDeg = M_PI / 180.0;
/// Roll is compared only where both poses are this far from looking straight down or up: the roll
/// of a camera looking down is undefined (CONVENTIONS.md) and noisy near it.
constexpr double kRollMinSinPitch = 0.17;  // 10 deg

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::floor(q * (v.size() - 1) + 0.5)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::vector<double> absolute(const std::vector<double>& v) {
  std::vector<double> a(v.size());
  std::transform(v.begin(), v.end(), a.begin(), [](double x) { return std::abs(x); });
  return a;
}

nlohmann::json stats(const std::vector<double>& v, double unit) {
  if (v.empty()) return nullptr;
  const std::vector<double> a = absolute(v);
  return {{"median_abs", quantile(a, 0.5) / unit}, {"p90_abs", quantile(a, 0.9) / unit},
          {"median_signed", quantile(v, 0.5) / unit}, {"frames", v.size()}};
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

FloorPoseCheck checkPoseAgainstFloor(const cv::Mat& depth, const CameraIntrinsics& intrinsics, const CameraPose& prior,
                                     FloorEstimatorOptions options) {
  if (!std::isfinite(prior.pitch) || !std::isfinite(prior.roll) || !std::isfinite(prior.height)) {
    throw InputError("floor check: the pose prior must be finite");
  }
  const Eigen::Vector3d g = gravityFromPitchRoll(prior.pitch, prior.roll);
  options.up_hint = -g;
  FloorPoseCheck c;
  FloorEstimate e;
  try {
    e = estimateFloorSingleFrame(depth, intrinsics, options);
  } catch (const InputError& err) {
    // A depth of the wrong type or size is the caller's bug: let it through. No floor is an outcome.
    if (depth.type() != CV_32FC1 || depth.cols != intrinsics.width || depth.rows != intrinsics.height) throw;
    c.reason = err.what();
    return c;
  }
  c.found = true;
  c.inliers = e.inliers;
  c.floor_pose = poseFromFloor(e, Eigen::Isometry3d::Identity());
  c.pitch_diff = prior.pitch - c.floor_pose.pitch;
  c.roll_diff = std::remainder(prior.roll - c.floor_pose.roll, 2.0 * M_PI);
  c.height_diff_m = prior.height - c.floor_pose.height;
  const Eigen::Vector3d gf = gravityFromPitchRoll(c.floor_pose.pitch, c.floor_pose.roll);
  c.gravity_angle = std::acos(std::max(-1.0, std::min(1.0, g.normalized().dot(gf.normalized()))));
  if (std::sin(prior.pitch) < kRollMinSinPitch || std::sin(c.floor_pose.pitch) < kRollMinSinPitch) {
    c.roll_diff = std::numeric_limits<double>::quiet_NaN();
  }
  return c;
}

void FloorPoseCheckSummary::add(const FloorPoseCheck& c) {
  ++checked_;
  if (!c.found) {
    ++no_floor_;
    return;
  }
  pitch_.push_back(c.pitch_diff);
  if (std::isfinite(c.roll_diff)) roll_.push_back(c.roll_diff);
  height_.push_back(c.height_diff_m);
  angle_.push_back(c.gravity_angle);
  prior_height_sum_ += c.floor_pose.height + c.height_diff_m;
  floor_height_sum_ += c.floor_pose.height;
}

std::string FloorPoseCheckSummary::warning(const FloorPoseCheckThresholds& t) const {
  if (static_cast<int>(pitch_.size()) < t.min_frames) return "";
  std::string w;
  auto add = [&](const std::string& s) { w += (w.empty() ? "" : "; ") + s; };
  const double pitch = quantile(pitch_, 0.5);
  if (std::abs(pitch) > t.angle_rad) {
    add("the prior's pitch is off by " + fixed(pitch / kDeg, 1) + " deg against the depth's floor (median of " +
        std::to_string(pitch_.size()) + " frames): check the IMU mounting (the camera <- imu rotation in tf) or "
        "the gravity_frame");
  }
  if (static_cast<int>(roll_.size()) >= t.min_frames) {
    const double roll = quantile(roll_, 0.5);
    if (std::abs(roll) > t.angle_rad) {
      add("the prior's roll is off by " + fixed(roll / kDeg, 1) + " deg against the depth's floor (median of " +
          std::to_string(roll_.size()) + " frames): check the IMU mounting (the camera <- imu rotation in tf)");
    }
  }
  const double height = quantile(height_, 0.5);
  if (std::abs(height) > t.height_m) {
    const double n = static_cast<double>(height_.size());
    add("the camera height of the prior is " + fixed(prior_height_sum_ / n, 2) + " m on average, the depth's floor "
        "says " + fixed(floor_height_sum_ / n, 2) + " m (median difference " + fixed(height, 2) +
        " m): check the camera height (fixed_height_m, or the floor_frame tf)");
  }
  return w;
}

bool FloorPoseCheckSummary::judged(const FloorPoseCheckThresholds& t) const {
  return static_cast<int>(pitch_.size()) >= t.min_frames;
}

std::string FloorPoseCheckSummary::notJudgedReason(const FloorPoseCheckThresholds& t) const {
  if (judged(t)) return "";
  return "not enough frames with a floor to judge (" + std::to_string(pitch_.size()) + " of " +
         std::to_string(checked_) + " checked frames show one, at least " + std::to_string(t.min_frames) +
         " needed): the prior is neither confirmed nor contradicted; check more frames (a lower "
         "--floor-check-every) or a part of the recording where the floor is in view";
}

nlohmann::json FloorPoseCheckSummary::toJson(const FloorPoseCheckThresholds& t) const {
  const std::string w = warning(t);
  const double n = static_cast<double>(height_.size());
  return {{"frames_checked", checked_},
          {"frames_without_floor", no_floor_},
          {"description", "pose prior minus the floor estimated from each checked frame's depth"},
          {"pitch_deg", stats(pitch_, kDeg)},
          {"roll_deg", stats(roll_, kDeg)},
          {"gravity_angle_deg", stats(angle_, kDeg)},
          {"height_m", stats(height_, 1.0)},
          {"mean_prior_height_m", n > 0 ? nlohmann::json(prior_height_sum_ / n) : nlohmann::json()},
          {"mean_floor_height_m", n > 0 ? nlohmann::json(floor_height_sum_ / n) : nlohmann::json()},
          {"thresholds", {{"angle_deg", t.angle_rad / kDeg}, {"height_m", t.height_m}, {"min_frames", t.min_frames}}},
          {"warning", w.empty() ? nlohmann::json() : nlohmann::json(w)},
          {"verdict", !judged(t) ? "not enough frames with a floor" : w.empty() ? "agrees" : "disagrees"}};
}

}  // namespace pose_aware_depth
