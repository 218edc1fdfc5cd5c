#include "pose_aware_depth/core/outputs/obstacle_band.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

std::string ObstacleBandParams::problem() const {
  std::ostringstream s;
  if (!std::isfinite(min_height_m) || !std::isfinite(max_height_m)) {
    s << "obstacle_min_height_m (" << min_height_m << ") and obstacle_max_height_m (" << max_height_m
      << ") must be finite";
  } else if (!(min_height_m < max_height_m)) {
    s << "obstacle_min_height_m (" << min_height_m << " m) must be below obstacle_max_height_m ("
      << max_height_m << " m): the band of heights above the floor would be empty";
  } else if (!(range_min_m >= 0.0) || std::isinf(range_min_m)) {
    s << "scan range_min (" << range_min_m << " m) must be finite and >= 0";
  } else if (!(range_max_m > range_min_m)) {
    s << "scan range_max (" << range_max_m << " m) must be above range_min (" << range_min_m << " m)";
  } else if (scan_bins < 0) {
    s << "scan_bins (" << scan_bins << ") must be >= 0 (0: one bin per image column)";
  }
  return s.str();
}

void ObstacleBandParams::validate(const std::string& what) const {
  const std::string p = problem();
  if (!p.empty()) throw InputError(what + ": " + p);
}

Eigen::Matrix3d levelFromCameraRotation(const CameraPose& pose) {
  // The z-up world of worldFromCameraRotation at yaw 0 faces the camera's horizontal forward direction.
  return worldFromCameraRotation(0.0, pose.pitch, pose.roll);
}

ObstacleBand::ObstacleBand(const ObstacleBandParams& params) : params_(params) { params_.validate(); }

void ObstacleBand::rebuildCaches(const CameraIntrinsics& k) {
  cached_ = k;
  col_x_.resize(static_cast<std::size_t>(k.width));
  row_y_.resize(static_cast<std::size_t>(k.height));
  for (int u = 0; u < k.width; ++u) col_x_[u] = static_cast<float>((u - k.cx) / k.fx);
  for (int v = 0; v < k.height; ++v) row_y_[v] = static_cast<float>((v - k.cy) / k.fy);
  // The image's left edge (u = -0.5) is the positive (counter-clockwise) end of the bearings.
  angle_hi_ = std::atan((k.cx + 0.5) / k.fx);
  angle_lo_ = -std::atan((k.width - 0.5 - k.cx) / k.fx);
  // Default: bins as wide as the central pixel column's angle (1 / fx), so that every bin holds at
  // least one column (columns are densest in angle at the image edges). About one bin per column.
  bins_ = params_.scan_bins > 0 ? params_.scan_bins
                                : std::max(1, static_cast<int>(std::floor((angle_hi_ - angle_lo_) * k.fx)));
  const double w = (angle_hi_ - angle_lo_) / bins_;
  edge_t_.resize(static_cast<std::size_t>(bins_) + 1);
  for (int i = 0; i <= bins_; ++i) edge_t_[i] = static_cast<float>(std::tan(angle_lo_ + i * w));
  t_lo_ = edge_t_.front();
  t_hi_ = edge_t_.back();
  // Cells 8x finer than the mean bin in t. A bin is never narrower in t than w (d tan / d a >= 1), so
  // for usual fields of view a guess is off by one bin at most; the loops in compute() fix any guess.
  const int cells = 8 * bins_;
  t_cells_per_unit_ = static_cast<float>(cells / (static_cast<double>(t_hi_) - t_lo_));
  t_table_.resize(static_cast<std::size_t>(cells) + 1);
  int b = 0;
  for (int j = 0; j <= cells; ++j) {
    const float t = t_lo_ + static_cast<float>(j) / t_cells_per_unit_;
    while (b + 1 < bins_ && t >= edge_t_[b + 1]) ++b;
    t_table_[j] = b;
  }
}

void ObstacleBand::compute(const cv::Mat& depth, const CameraIntrinsics& k, const CameraPose& pose,
                           std::vector<Eigen::Vector3f>* points, VirtualScan* scan) {
  k.validate("obstacle band intrinsics");
  if (depth.type() != CV_32FC1 || depth.cols != k.width || depth.rows != k.height) {
    std::ostringstream s;
    s << "obstacle band: depth must be CV_32FC1 at the intrinsics' size " << k.width << "x" << k.height
      << ", got type " << depth.type() << " at " << depth.cols << "x" << depth.rows;
    throw InputError(s.str());
  }
  if (!std::isfinite(pose.pitch) || !std::isfinite(pose.roll) || !std::isfinite(pose.height)) {
    throw InputError("obstacle band: the pose prior (pitch, roll, height) must be finite");
  }
  if (k.width != cached_.width || k.height != cached_.height || k.fx != cached_.fx || k.fy != cached_.fy ||
      k.cx != cached_.cx || k.cy != cached_.cy) {
    rebuildCaches(k);
  }
  if (points) points->clear();
  if (scan) {
    const double w = (angle_hi_ - angle_lo_) / bins_;
    scan->angle_increment = static_cast<float>(w);
    scan->angle_min = static_cast<float>(angle_lo_ + 0.5 * w);
    scan->angle_max = static_cast<float>(angle_hi_ - 0.5 * w);
    scan->range_min = static_cast<float>(params_.range_min_m);
    scan->range_max = static_cast<float>(params_.range_max_m);
    scan->ranges.assign(static_cast<std::size_t>(bins_), std::numeric_limits<float>::infinity());
  }
  if (!points && !scan) return;

  const Eigen::Matrix3f R = levelFromCameraRotation(pose).cast<float>();
  const Eigen::Vector3f c0 = R.col(0);
  // Heights relative to the camera: height above floor = h + q_z.
  const float lo = static_cast<float>(params_.min_height_m - pose.height);
  const float hi = static_cast<float>(params_.max_height_m - pose.height);
  const float r2_min = static_cast<float>(params_.range_min_m * params_.range_min_m);
  const float r2_max = static_cast<float>(params_.range_max_m * params_.range_max_m);
  const float* edges = edge_t_.data();
  const int* table = t_table_.data();
  const int last_cell = static_cast<int>(t_table_.size()) - 1;
  float* ranges = scan ? scan->ranges.data() : nullptr;

  for (int v = 0; v < k.height; ++v) {
    // Level coordinates of the ray through (u, v) per unit z-depth: a_v + x_u * c0.
    const Eigen::Vector3f a = R * Eigen::Vector3f(0.0f, row_y_[v], 1.0f);
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < k.width; ++u) {
      const float z = row[u];
      // NaN and +inf fail both comparisons: never an obstacle.
      if (!(z > 0.0f) || !(z < std::numeric_limits<float>::infinity())) continue;
      const float xu = col_x_[u];
      const float qz = z * (a.z() + xu * c0.z());
      if (!(qz >= lo && qz <= hi)) continue;
      const float qx = z * (a.x() + xu * c0.x());
      const float qy = z * (a.y() + xu * c0.y());
      if (points) points->emplace_back(qx, qy, qz);
      if (!ranges) continue;
      const float r2 = qx * qx + qy * qy;
      if (r2 < r2_min || r2 > r2_max) continue;
      if (!(qx > 0.0f)) continue;  // behind the camera's forward half plane: outside the field of view
      const float t = qy / qx;      // tan(bearing)
      if (!(t >= t_lo_ && t < t_hi_)) continue;
      int i = table[std::min(last_cell, static_cast<int>((t - t_lo_) * t_cells_per_unit_))];
      while (i + 1 < bins_ && t >= edges[i + 1]) ++i;
      while (i > 0 && t < edges[i]) --i;
      const float r = std::sqrt(r2);
      if (r < ranges[i]) ranges[i] = r;
    }
  }
}

}  // namespace pose_aware_depth
