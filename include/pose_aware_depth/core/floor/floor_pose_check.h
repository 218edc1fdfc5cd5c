#pragma once
// A pose prior (pitch, roll, height: an IMU / tf / fixed prior) checked against the floor its own
// depth image shows (floor_estimator.h), per frame, and a summary over many frames that names the
// likely cause of a systematic disagreement (a wrong IMU mounting rotation, a wrong camera height).
// Used by `padepth bag-to-dataset --floor-check`; units: radians and metres inside, degrees only in
// the JSON fields named *_deg.
//
// Per frame: the floor estimator runs on the depth with up_hint = -g of the prior (the prior's "up"
// in the optical frame), so it looks for the floor near where the prior puts it (a prior 10 deg off
// still finds it: max_up_angle_deg is 75). Differences are prior minus floor: pitch, roll (wrapped to
// (-pi, pi]), height, and the angle between the two gravity directions (roll is undefined looking
// straight down or up, the angle never is).
//
// Summary: median and 90th percentile of |difference| per quantity, and the median of the signed
// difference. A |median signed difference| above the thresholds is a systematic disagreement: per-frame
// noise (a moving IMU, depth noise) averages out in the median, an offset does not.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"

namespace pose_aware_depth {

struct FloorPoseCheck {
  bool found = false;       ///< false: the depth shows no usable floor (reason)
  std::string reason;
  CameraPose floor_pose;    ///< pitch, roll, height from the depth's floor (found only)
  double pitch_diff = std::numeric_limits<double>::quiet_NaN();     ///< prior - floor, rad
  double roll_diff = std::numeric_limits<double>::quiet_NaN();      ///< prior - floor, wrapped, rad
  double height_diff_m = std::numeric_limits<double>::quiet_NaN();  ///< prior - floor, m
  double gravity_angle = std::numeric_limits<double>::quiet_NaN();  ///< between the two g, rad
  int inliers = 0;          ///< floor inliers of the estimate
};

/// depth: CV_32FC1 z-depth in metres (NaN invalid) with its intrinsics; prior: finite. InputError for
/// a non-finite prior or a depth that does not match its intrinsics; no floor is found = false.
FloorPoseCheck checkPoseAgainstFloor(const cv::Mat& depth, const CameraIntrinsics& intrinsics, const CameraPose& prior,
                                     FloorEstimatorOptions options = {});

struct FloorPoseCheckThresholds {
  double angle_rad = 3.0 * M_PI / 180.0;  ///< pitch or roll: |median signed difference| above it warns
  double height_m = 0.10;                 ///< height: the same, metres
  int min_frames = 5;                     ///< fewer frames with a floor: no verdict
};

class FloorPoseCheckSummary {
 public:
  void add(const FloorPoseCheck& c);
  std::int64_t framesChecked() const { return checked_; }
  std::int64_t framesWithoutFloor() const { return no_floor_; }
  /// Empty when the prior agrees (or too few frames had a floor); otherwise one sentence per
  /// quantity naming the disagreement and its likely cause.
  std::string warning(const FloorPoseCheckThresholds& t = {}) const;
  /// Whether enough frames showed a floor (t.min_frames) for a verdict at all.
  bool judged(const FloorPoseCheckThresholds& t = {}) const;
  /// Empty when judged; otherwise "not enough frames with a floor to judge (K of N checked frames show
  /// one, at least M needed)": neither agreement nor disagreement may be claimed.
  std::string notJudgedReason(const FloorPoseCheckThresholds& t = {}) const;
  /// {"frames_checked", "frames_without_floor", "pitch_deg" / "roll_deg" / "gravity_angle_deg" /
  ///  "height_m": {"median_abs", "p90_abs", "median_signed"} (null without data), "mean_prior_height_m",
  ///  "mean_floor_height_m", "thresholds", "warning" (null when none), "verdict": "agrees",
  ///  "disagrees" or "not enough frames with a floor"}.
  nlohmann::json toJson(const FloorPoseCheckThresholds& t = {}) const;

 private:
  std::int64_t checked_ = 0;
  std::int64_t no_floor_ = 0;
  std::vector<double> pitch_, roll_, height_, angle_;
  double prior_height_sum_ = 0.0, floor_height_sum_ = 0.0;
};

}  // namespace pose_aware_depth
