#include "pose_aware_depth/core/synth/imu_simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_rng.h"

namespace pose_aware_depth {
namespace {

void validate(const ImuParams& p) {
  if (!std::isfinite(p.rate_hz) || p.rate_hz <= 0.0) throw InputError("IMU simulation: rate_hz must be > 0");
  if (!std::isfinite(p.gravity_mps2)) throw InputError("IMU simulation: gravity_mps2 must be finite");
  if (!std::isfinite(p.accel_noise_sd) || p.accel_noise_sd < 0.0 || !std::isfinite(p.gyro_noise_sd) ||
      p.gyro_noise_sd < 0.0) {
    throw InputError("IMU simulation: accel_noise_sd and gyro_noise_sd must be finite and >= 0");
  }
  if (!p.accel_bias.allFinite() || !p.gyro_bias.allFinite() || !p.lever_arm_cam.allFinite()) {
    throw InputError("IMU simulation: biases and lever arm must be finite");
  }
  const Eigen::Matrix3d& R = p.R_cam_imu;
  if (!R.allFinite() || !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      std::fabs(R.determinant() - 1.0) > 1e-9) {
    throw InputError("IMU simulation: R_cam_imu must be a rotation matrix (orthonormal, det +1)");
  }
}

}  // namespace

Eigen::Matrix3d cameraFromBodyFrameRotation() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0.0, 0.0, 1.0);   // body x (forward) = optical z
  R.col(1) = Eigen::Vector3d(-1.0, 0.0, 0.0);  // body y (left)    = -optical x
  R.col(2) = Eigen::Vector3d(0.0, -1.0, 0.0);  // body z (up)      = -optical y
  return R;
}

ImuSample idealImuSample(const TrajectoryState& s, const ImuParams& p) {
  const Eigen::Vector3d& w = s.angular_velocity_cam;
  const Eigen::Vector3d& r = p.lever_arm_cam;
  const Eigen::Vector3d a_imu_world =
      s.acceleration + s.R_world_cam * (s.angular_acceleration_cam.cross(r) + w.cross(w.cross(r)));
  const Eigen::Matrix3d R_world_imu = s.R_world_cam * p.R_cam_imu;
  const Eigen::Vector3d g_world(0.0, 0.0, -p.gravity_mps2);
  ImuSample out;
  out.stamp_s = s.t;
  out.linear_acceleration = R_world_imu.transpose() * (a_imu_world - g_world);
  out.angular_velocity = p.R_cam_imu.transpose() * w;
  out.orientation_world_imu = Eigen::Quaterniond(R_world_imu).normalized();
  return out;
}

std::vector<ImuSample> simulateImu(const std::function<TrajectoryState(double)>& motion, double duration_s,
                                   const ImuParams& params, std::uint64_t seed) {
  validate(params);
  if (!std::isfinite(duration_s) || duration_s < 0.0) {
    throw InputError("IMU simulation: duration must be finite and >= 0");
  }
  const double n_real = std::floor(duration_s * params.rate_hz * (1.0 + 1e-12));
  if (n_real > 1e8) throw InputError("IMU simulation: more than 1e8 samples requested");
  const long long n = static_cast<long long>(n_real);
  std::vector<ImuSample> out;
  out.reserve(static_cast<size_t>(n + 1));
  for (long long k = 0; k <= n; ++k) {
    const double t = std::min(duration_s, static_cast<double>(k) / params.rate_hz);
    ImuSample m = idealImuSample(motion(t), params);
    m.stamp_s = static_cast<double>(k) / params.rate_hz;
    m.linear_acceleration += params.accel_bias;
    m.angular_velocity += params.gyro_bias;
    if (params.accel_noise_sd > 0.0 || params.gyro_noise_sd > 0.0) {
      pose_detail::PoseRng rng(
          pose_detail::hashKey(seed, pose_detail::kStreamImuNoise, static_cast<std::uint64_t>(k)));
      for (int i = 0; i < 3; ++i) m.linear_acceleration[i] += params.accel_noise_sd * rng.normal();
      for (int i = 0; i < 3; ++i) m.angular_velocity[i] += params.gyro_noise_sd * rng.normal();
    }
    out.push_back(m);
  }
  return out;
}

std::vector<ImuSample> simulateImu(const Trajectory& trajectory, const ImuParams& params,
                                   std::uint64_t seed) {
  return simulateImu([&trajectory](double t) { return trajectory.at(t); }, trajectory.duration(), params,
                     seed);
}

}  // namespace pose_aware_depth
