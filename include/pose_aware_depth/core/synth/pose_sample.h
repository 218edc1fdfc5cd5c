#pragma once
// One row of a pose pool: a scene and a full camera placement in it, nothing rendered yet.
// World frame: z up, floor at z = 0 (CONVENTIONS.md). Pools are drawn by the generator's presets
// (pose_presets.h), subsets by subset_sampler.h, and only the chosen rows are rendered.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct PoseSample {
  std::int64_t id = 0;        ///< unique within the pool, kept through subsets and datasets
  int scene_id = 0;           ///< which generated room (see scene.h)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< camera centre in world, m (z = height)
  double yaw = 0.0;           ///< rad about world +z; 0 looks along +x
  double pitch = 1.5707963267948966;  ///< rad, CONVENTIONS.md
  double roll = 0.0;          ///< rad, CONVENTIONS.md

  /// The 3-DoF prior (pitch, roll, height = position.z).
  CameraPose prior() const { return CameraPose{pitch, roll, position.z()}; }
  /// Optical camera to world: rotation worldFromCameraRotation(yaw, pitch, roll), translation position.
  Eigen::Isometry3d worldFromCamera() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = worldFromCameraRotation(yaw, pitch, roll);
    T.translation() = position;
    return T;
  }
};

}  // namespace pose_aware_depth
