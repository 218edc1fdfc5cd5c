#pragma once
// Gravity-aware obstacles from a depth image and the camera pose prior: the points whose height above
// the floor lies in a band [min_height_m, max_height_m] (floor and ceiling removed), expressed in the
// level frame, and a virtual laser scan (nearest obstacle per bearing) built from the same band.
//
// Level frame (what the ROS side calls `<optical frame>_level`): origin at the camera centre, z up
// (against gravity), x = the camera's optical axis (forward) projected on the horizontal plane, y = z
// cross x (to the left), as REP 103 body frames. Its rotation from the optical frame is
// worldFromCameraRotation(0, pitch, roll) (camera_pose.h): that function's world with yaw 0 is exactly
// this frame, so gravity is defined in one place only. Where the camera looks straight down (pitch 0)
// the forward axis has no horizontal part; that function then makes x the image's up direction
// (straight up, pitch pi: its down direction), the limit of the forward projection.
//
// A point p (optical frame, z-depth z at pixel (u, v): p = z K^-1 (u, v, 1)) has the level coordinates
// q = R_level_cam p and the height above the floor h + q_z (h = the prior's height). Because the band
// is cut on heights, not on image rows, it stays right when the camera pitches or rolls.
//
// Scan (sensor_msgs/LaserScan semantics, REP 117): bearing = atan2(q_y, q_x), counter-clockwise about
// the level z axis, 0 = level x; range = the horizontal distance sqrt(q_x^2 + q_y^2), m. Bins of equal
// width cover the camera's horizontal field of view, angle_min = -atan((W - 0.5 - cx) / fx) (image
// right edge) to angle_max = atan((cx + 0.5) / fx) (left edge); band points outside it are left out of
// the scan (they stay in the cloud). Each bin holds the nearest range in [range_min_m, range_max_m],
// +inf where no band point falls into it. Depth that is NaN, infinite or not positive is never an
// obstacle.
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct ObstacleBandParams {
  double min_height_m = 0.1;  ///< m above the floor; points lower than this (the floor) are dropped
  double max_height_m = 1.8;  ///< m above the floor; points higher than this (the ceiling) are dropped
  double range_min_m = 0.0;   ///< m, horizontal; nearer band points are left out of the scan
  double range_max_m = std::numeric_limits<double>::infinity();  ///< m, horizontal; farther ones too
  /// Bins over the horizontal field of view; 0: floor(field of view * fx), bins as wide as the central
  /// pixel column's angle, so every bin holds at least one column (about one bin per column).
  int scan_bins = 0;

  /// Empty when usable; otherwise a sentence naming the parameter (min_height_m < max_height_m, both
  /// finite; 0 <= range_min_m < range_max_m; scan_bins >= 0).
  std::string problem() const;
  /// Throws InputError "<what>: <problem>" unless problem() is empty.
  void validate(const std::string& what = "obstacle band") const;
};

/// A virtual laser scan in the level frame (field names as in sensor_msgs/LaserScan).
struct VirtualScan {
  float angle_min = 0.0f;        ///< rad, bearing of the first bin's centre
  float angle_max = 0.0f;        ///< rad, bearing of the last bin's centre
  float angle_increment = 0.0f;  ///< rad between bin centres, > 0
  float range_min = 0.0f;        ///< m
  float range_max = 0.0f;        ///< m
  std::vector<float> ranges;     ///< m, nearest obstacle per bin, +inf: no return
};

/// Rotation from the camera optical frame into the level frame (see the file comment).
Eigen::Matrix3d levelFromCameraRotation(const CameraPose& pose);

/// Cuts the band and builds the scan. Holds per-column / per-row ray caches that are rebuilt when the
/// intrinsics change, so one instance per stream. Not thread-safe (one caller at a time).
class ObstacleBand {
 public:
  /// Throws InputError for bad params (ObstacleBandParams::problem).
  explicit ObstacleBand(const ObstacleBandParams& params = {});

  const ObstacleBandParams& params() const { return params_; }

  /// depth: CV_32FC1 z-depth in metres at `intrinsics`' size, NaN where invalid. pose: the prior for
  /// this frame (height in metres above the floor). points (optional): band points in the level frame,
  /// m, in row-major pixel order (cleared first). scan (optional): the virtual scan. Either output may
  /// be null, and the work for it is skipped. Throws InputError for a depth image of the wrong type or
  /// size, invalid intrinsics or a non-finite pose.
  void compute(const cv::Mat& depth, const CameraIntrinsics& intrinsics, const CameraPose& pose,
               std::vector<Eigen::Vector3f>* points, VirtualScan* scan);

 private:
  void rebuildCaches(const CameraIntrinsics& k);

  ObstacleBandParams params_;
  CameraIntrinsics cached_;
  std::vector<float> col_x_;  // (u - cx) / fx per column
  std::vector<float> row_y_;  // (v - cy) / fy per row
  double angle_lo_ = 0.0, angle_hi_ = 0.0;  // rad, the field of view's edges
  int bins_ = 0;
  // Binning without atan2: bearings inside the field of view (|bearing| < pi/2) are monotonic in
  // t = q_y / q_x, so bin edges are compared as tangents; a table over t gives the first guess.
  std::vector<float> edge_t_;    // tan(edge k), k = 0..bins
  std::vector<int> t_table_;     // bin of the t at the start of each cell
  float t_lo_ = 0.0f, t_hi_ = 0.0f, t_cells_per_unit_ = 0.0f;
};

}  // namespace pose_aware_depth
