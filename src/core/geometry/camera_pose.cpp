#include "pose_aware_depth/core/geometry/camera_pose.h"

#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

Eigen::Vector3d gravityFromPitchRoll(double pitch, double roll) {
  const double st = std::sin(pitch);
  return Eigen::Vector3d(std::sin(roll) * st, std::cos(roll) * st, std::cos(pitch));
}

void pitchRollFromGravity(const Eigen::Vector3d& g, double* pitch, double* roll) {
  const double n = g.norm();
  if (!std::isfinite(n) || n < 1e-12) {
    std::ostringstream s;
    s << "gravity vector (" << g.x() << ", " << g.y() << ", " << g.z()
      << ") must be finite and non-zero to give a pitch and roll";
    throw InputError(s.str());
  }
  const Eigen::Vector3d u = g / n;
  // acos loses precision near 0 and pi; atan2 of the horizontal and vertical parts does not.
  const double horizontal = std::hypot(u.x(), u.y());
  *pitch = std::atan2(horizontal, u.z());
  if (horizontal < 1e-9) {
    *roll = 0.0;
  } else {
    double r = std::atan2(u.x(), u.y());
    if (r <= -M_PI) r += 2.0 * M_PI;  // keep (-pi, pi]
    *roll = r;
  }
}

CameraPose poseFromGravity(const Eigen::Vector3d& g, double height) {
  CameraPose p;
  pitchRollFromGravity(g, &p.pitch, &p.roll);
  p.height = height;
  return p;
}

CameraPose poseFromGravityAlignedTransforms(const Eigen::Matrix3d& R_gravity_cam,
                                            const Eigen::Isometry3d& T_floor_cam) {
  const Eigen::Vector3d g = R_gravity_cam.transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
  return poseFromGravity(g, T_floor_cam.translation().z());
}

CameraPose poseFromWorldTransform(const Eigen::Isometry3d& T_world_cam) {
  return poseFromGravityAlignedTransforms(T_world_cam.rotation(), T_world_cam);
}

Eigen::Matrix3d worldFromCameraRotation(double yaw, double pitch, double roll) {
  // Columns are the optical axes in a world where the camera faces +x (x fwd, y left, z up):
  // x_c = right = -y_w; y_c = image down; z_c = forward, tilted from straight down by pitch.
  const double st = std::sin(pitch), ct = std::cos(pitch);
  Eigen::Matrix3d r0;
  r0.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);
  r0.col(1) = Eigen::Vector3d(-ct, 0.0, -st);
  r0.col(2) = Eigen::Vector3d(st, 0.0, -ct);
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * r0 *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace pose_aware_depth
