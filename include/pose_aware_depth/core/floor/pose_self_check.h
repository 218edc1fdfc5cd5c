#pragma once
// Self-check of the camera pose prior (pitch, roll, height; CONVENTIONS.md) against the floor that a
// depth prediction shows: a wrong fixed_height_m, a mis-mounted IMU (its tf) or a floor_frame at the
// wrong height makes every depth the node publishes wrong, and nothing else in the pipeline notices.
//
// observeFloor: one frame. The prediction (metres, any resolution, with its intrinsics) is cut to the
// pixels below the prior's horizon (the ceiling and upper walls can never be floor) and handed to the
// single-frame floor estimator (floor_estimator.h) with the prior's gravity as its up hint: normal
// clustering, horizontal planes, and the LOWEST one with enough support is the floor, so a table top
// or a counter (the floor under it) does not win. Directions farther than max_angle_deg from the
// prior's gravity (walls, the ceiling) are never taken for up, so offsets up to that angle are
// measurable. The floor's normal n (pointing down, the image's gravity) and its distance (the camera
// height the image says) are the observation.
//
// PoseSelfCheck: a window of frames (window_s of stamp time). The medians over the window of the
// per-frame differences prior - image (pitch, roll: deg; height: m) are the disagreement; any above
// its threshold makes the report not ok, with a text naming the quantity and its likely cause.
// Heights are compared only where the prediction has its own metric scale (a metric model without
// floor alignment): an aligned prediction has its floor at the prior's height by construction.
//
// Limitation: a pose-conditioned model (CPP input) is given the prior it is checked against, and
// partly follows it; the measured offsets are then smaller than the true ones (see docs/NODES.md, "Pose
// self-check", for the figures of the shipped model). Core only (Eigen, OpenCV, std).
#include <deque>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct FloorObservationOptions {
  /// Up candidates farther than this from the prior's gravity are rejected, deg (the estimator's
  /// max_up_angle_deg).
  double max_angle_deg = 30.0;
  /// Half-width of the floor's height window, m (the estimator's inlier_distance_m). A floor point's
  /// height h' = z (g . K^-1 (u, v, 1)) moves by h' * (relative depth error), about 4 cm at 1.4 m for
  /// a 3 % error, whatever its distance.
  double inlier_m = 0.05;
  /// Fewest inliers, as a fraction of the candidate grid; below it the frame gives no observation.
  double min_support_fraction = 0.03;
  /// Depths outside this range are not used, m (the model's range: beyond it outputs clamp).
  double min_depth_m = 1.0;
  double max_depth_m = 10.0;
  /// The estimator's smooth_px: box radius over which the prediction's inverse depth is averaged
  /// before normals are taken (predictions carry a few percent of pixel noise), pixels.
  int smooth_px = 2;
  /// Planes nearer than this below the camera are not taken for the floor, m.
  double min_height_m = 0.1;
};

struct FloorObservation {
  bool ok = false;
  std::string reason;  ///< why there is no observation (empty when ok)
  /// The image's floor: unit normal pointing down (camera optical frame) and its pitch / roll (rad).
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  double pitch = std::numeric_limits<double>::quiet_NaN();
  double roll = std::numeric_limits<double>::quiet_NaN();
  double height = std::numeric_limits<double>::quiet_NaN();  ///< camera above the image's floor, m
  int candidates = 0;    ///< finite grid points below the prior's horizon in the depth range
  int support = 0;       ///< inliers of the floor plane (the estimator's grid points)
  int min_support = 0;   ///< the threshold in force
  double residual_m = std::numeric_limits<double>::quiet_NaN();  ///< RMS inlier height about the plane, m
};

/// depth: CV_32FC1 metres, NaN invalid, at `intrinsics`' size; prior: the pose the frame was given.
/// Throws InputError for a wrong map type or size, or a non-finite prior; no floor is a refusal.
FloorObservation observeFloor(const cv::Mat& depth, const CameraIntrinsics& intrinsics, const CameraPose& prior,
                              const FloorObservationOptions& options = {});

struct PoseCheckOptions {
  double window_s = 1.5;                ///< frames whose stamp is within this of the newest, s
  int min_frames = 5;                   ///< fewest observed frames in the window before a verdict
  double max_height_error_m = 0.15;     ///< |median(prior h - image h)| above this: WARN, m
  double max_pitch_error_deg = 5.0;     ///< |median(prior pitch - image pitch)| above this: WARN, deg
  double max_roll_error_deg = 5.0;      ///< same for roll, deg
  /// Words for the texts: what the height and the angles come from, and what to check for each.
  std::string height_name = "camera height";        ///< e.g. "fixed_height_m", "camera height (tf base_footprint)"
  std::string height_fix = "check the camera height (fixed_height_m or the floor_frame tf)";
  std::string angle_fix = "check the camera's mounting (the IMU or camera tf)";
};

struct PoseCheckReport {
  bool ready = false;   ///< enough observed frames in the window for a verdict
  bool ok = true;       ///< no disagreement above its threshold (true while not ready)
  bool height_checked = false;  ///< the heights are comparable (metric prediction, not aligned)
  bool height_bad = false, pitch_bad = false, roll_bad = false;
  double prior_height_m = std::numeric_limits<double>::quiet_NaN();  ///< median over the window
  double image_height_m = std::numeric_limits<double>::quiet_NaN();  ///< median over the window
  double height_error_m = std::numeric_limits<double>::quiet_NaN();  ///< median of prior - image
  double pitch_offset_deg = std::numeric_limits<double>::quiet_NaN();  ///< median of prior - image pitch
  double roll_offset_deg = std::numeric_limits<double>::quiet_NaN();   ///< median of prior - image roll
  int frames = 0;           ///< frames in the window
  int frames_observed = 0;  ///< of which gave a floor observation
  int support = 0;          ///< median inliers of the observed frames
  std::string text;         ///< one line: "pose prior agrees with the image" or the disagreements
};

class PoseSelfCheck {
 public:
  /// Throws InputError for a non-positive window, min_frames < 1 or non-positive thresholds.
  explicit PoseSelfCheck(const PoseCheckOptions& options = {});
  /// One frame at stamp_s (s). height_comparable: the prediction has its own metric scale. A stamp
  /// before the newest one (a bag restarted) clears the window first.
  void add(double stamp_s, const CameraPose& prior, const FloorObservation& observation, bool height_comparable);
  PoseCheckReport report() const;
  const PoseCheckOptions& options() const { return options_; }
  void reset() { frames_.clear(); }

 private:
  struct Entry {
    double stamp_s;
    CameraPose prior;
    bool observed;
    bool height_comparable;
    double image_pitch, image_roll, image_height;
    int support;
  };
  PoseCheckOptions options_;
  std::deque<Entry> frames_;
};

}  // namespace pose_aware_depth
