#pragma once
// The 3-DoF camera pose prior (pitch, roll, height) and its relation to gravity and to full
// camera poses.
//
// g is the unit gravity ("down") vector in the camera optical frame (x right, y down, z forward):
//   pitch theta = acos(g_z) in [0, pi]: 0 looking straight down, pi/2 horizontal, pi straight up;
//   roll  omega = atan2(g_x, g_y) in (-pi, pi]: positive = camera turned about its own +z, so its
//         right side dips and the horizon rises to the right in the image; 0 where sin(theta) < 1e-9;
//   g = (sin(omega) sin(theta), cos(omega) sin(theta), cos(theta)).
// height: camera centre above the floor plane, metres. Yaw plays no part in the prior.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pose_aware_depth {

struct CameraPose {
  double pitch = 1.5707963267948966;  ///< rad, [0, pi]
  double roll = 0.0;                  ///< rad, (-pi, pi]
  double height = 0.0;                ///< m above the floor
};

/// Unit gravity in the camera optical frame for a pitch and roll (rad).
Eigen::Vector3d gravityFromPitchRoll(double pitch, double roll);

/// Pitch and roll (rad) of a gravity vector in the camera optical frame; it is normalised first.
/// Throws InputError when g is non-finite or (near) zero.
void pitchRollFromGravity(const Eigen::Vector3d& g, double* pitch, double* roll);

/// Pose prior from gravity (any length, camera optical frame) and a height (m).
CameraPose poseFromGravity(const Eigen::Vector3d& g, double height);

/// Pose prior of a camera whose optical frame has orientation R_gravity_cam in a gravity-aligned frame
/// (z up, e.g. odom or map; as tf gives it) and whose origin is at T_floor_cam in a floor frame
/// (z = 0 on the floor, e.g. base_footprint). g = R_gravity_cam^T (0, 0, -1), h = T_floor_cam.z.
CameraPose poseFromGravityAlignedTransforms(const Eigen::Matrix3d& R_gravity_cam,
                                            const Eigen::Isometry3d& T_floor_cam);

/// The same from one world transform (world z up, floor at z = 0), as frames.csv stores T_world_cam.
CameraPose poseFromWorldTransform(const Eigen::Isometry3d& T_world_cam);

/// Orientation of the camera optical frame in a z-up world for a yaw (rad, about world +z; yaw 0 looks
/// along world +x), pitch and roll. R = Rz(yaw) * R0(pitch) * Rz_cam(roll), where R0 maps the optical
/// frame of a level camera tilted by `pitch` from straight down. Inverse of poseFromWorldTransform's
/// angles: gravityFromPitchRoll(pitch, roll) == R^T (0, 0, -1).
Eigen::Matrix3d worldFromCameraRotation(double yaw, double pitch, double roll);


}  // namespace pose_aware_depth
