#pragma once
// IMU simulation on a camera trajectory (trajectory.h), for sequence bags and the pose-source
// tests (issue 3).
//
// The IMU is rigidly mounted on the camera: its frame has orientation R_cam_imu in the camera's
// optical frame (v_cam = R_cam_imu * v_imu) and its origin sits at lever_arm_cam (m, camera
// frame; zero by default: the IMU at the optical centre). Measurements follow REP 145:
//   linear_acceleration = specific force f = R_world_imu^T (a_imu_world - g_world),
//     g_world = (0, 0, -gravity), so a sensor at rest reads +gravity along its up axis;
//     a_imu_world = a_cam + R_world_cam (alpha_cam x r + omega_cam x (omega_cam x r)), r = lever arm;
//   angular_velocity = R_cam_imu^T omega_cam (rad/s, IMU frame; the lever arm does not change it);
// then + constant bias + white Gaussian noise (independent per sample and axis; sd is the
// per-sample standard deviation, i.e. noise density * sqrt(rate)). Noise is keyed by (seed,
// sample index): deterministic per seed and independent of how the samples are requested.
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/synth/trajectory.h"

namespace pose_aware_depth {

struct ImuParams {
  double rate_hz = 200.0;
  /// Orientation of the IMU frame in the camera optical frame. Identity: IMU axes = optical axes
  /// (x right, y down, z forward), so at rest with a level camera f = (0, -gravity, 0).
  Eigen::Matrix3d R_cam_imu = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lever_arm_cam = Eigen::Vector3d::Zero();  ///< IMU origin in the camera frame, m
  double gravity_mps2 = 9.81;
  double accel_noise_sd = 0.0;  ///< m/s^2 per sample, each axis
  double gyro_noise_sd = 0.0;   ///< rad/s per sample, each axis
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();  ///< m/s^2, IMU frame, constant
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();   ///< rad/s, IMU frame, constant
};

/// R_cam_imu for an IMU whose axes are a REP 103 body frame (x forward, y left, z up) on an upright
/// camera: x_imu = z_cam, y_imu = -x_cam, z_imu = -y_cam.
Eigen::Matrix3d cameraFromBodyFrameRotation();

/// One IMU reading (what a sensor_msgs/Imu carries, plus the true orientation).
struct ImuSample {
  double stamp_s = 0.0;                                       ///< s since the trajectory's start
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();     ///< rad/s, IMU frame
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();  ///< m/s^2, specific force, IMU frame
  /// True (noise-free) orientation of the IMU frame in the world (z up): R_world_cam * R_cam_imu.
  Eigen::Quaterniond orientation_world_imu = Eigen::Quaterniond::Identity();
};

/// Noise-free measurement for one trajectory state.
ImuSample idealImuSample(const TrajectoryState& state, const ImuParams& params);

/// Samples at t_k = k / rate_hz for k = 0 .. floor(duration * rate) (stamps computed from k, never
/// accumulated), with bias and noise. InputError for a non-positive or non-finite rate, negative
/// noise sd, a non-orthonormal R_cam_imu or non-finite biases / lever arm.
std::vector<ImuSample> simulateImu(const Trajectory& trajectory, const ImuParams& params,
                                   std::uint64_t seed);
/// The same for any motion given as a function of time on [0, duration_s].
std::vector<ImuSample> simulateImu(const std::function<TrajectoryState(double)>& motion,
                                   double duration_s, const ImuParams& params, std::uint64_t seed);

}  // namespace pose_aware_depth
