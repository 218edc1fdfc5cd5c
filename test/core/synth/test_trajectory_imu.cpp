// Camera trajectories (smoothness, exact derivatives, freedom, determinism) and the IMU simulation
// (specific force at rest, integration back to velocity and orientation, noise statistics).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

double rotationAngle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

pad::Trajectory makeTrajectory(const std::string& preset, int scene_id, std::uint64_t seed,
                               double duration = 40.0) {
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset(preset);
  p.duration_s = duration;
  return pad::Trajectory(pad::makeScene(3, scene_id), p, seed);
}

// A 6 x 6 m room with a grid of 0.3 m pillars 1.3 m apart: the corridors between them (1.0 m) leave
// little room beyond the clearance, so corner-cutting splines must be pulled onto the polyline.
pad::Scene pillarForest() {
  pad::Scene s;
  s.scene_id = 900;
  s.ceiling_m = 2.6;
  s.floor_rects.push_back(Eigen::AlignedBox2d(Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, 3)));
  for (int axis = 0; axis < 2; ++axis) {
    for (int side = -1; side <= 1; side += 2) {
      pad::WallSegment w;
      w.axis = axis;
      w.coord = 3.0 * side;
      w.lo = -3.0;
      w.hi = 3.0;
      w.inward_sign = -side;
      s.walls.push_back(w);
    }
  }
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      pad::SceneBox b;
      const Eigen::Vector3d c(1.3 * i, 1.3 * j, 0.0);
      b.box = Eigen::AlignedBox3d(c + Eigen::Vector3d(-0.15, -0.15, 0.0), c + Eigen::Vector3d(0.15, 0.15, 2.6));
      s.boxes.push_back(b);
    }
  }
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Trajectories
// ---------------------------------------------------------------------------------------------------
TEST(Trajectory, AnalyticDerivativesMatchFiniteDifferences) {
  // Central differences with h = 1e-5 s. Truncation error is O(h^2) inside a knot interval and
  // O(h * jump of the next derivative) at a knot (the position spline is C2, its jerk jumps), so
  // velocity and angular velocity from the state are compared with differences of positions and
  // rotations, acceleration and angular acceleration with differences of the analytic velocity and
  // angular velocity. Measured worst errors over 3 presets x 400 times: velocity 4.1e-10 m/s,
  // acceleration 4.4e-9 m/s^2, angular velocity 4.1e-10 rad/s, angular acceleration 1.2e-9 rad/s^2;
  // bounds 1e-8, 1e-4, 1e-8, 1e-4 (the loose second-derivative bounds cover a sample within h of a
  // knot, where the error can reach h * jump(jerk) / 4 ~ 1e-5).
  const double h = 1e-5;
  double worst[4] = {0, 0, 0, 0};
  for (const std::string preset : {"interiornet", "scannet", "uniform", "robot"}) {
    const pad::Trajectory traj = makeTrajectory(preset, 1, 21);
    for (int k = 0; k < 400; ++k) {
      const double t = 0.001 + (traj.duration() - 0.002) * (k + 0.37) / 400.0;
      const pad::TrajectoryState s = traj.at(t), a = traj.at(t - h), b = traj.at(t + h);
      const Eigen::Vector3d v_fd = (b.position - a.position) / (2 * h);
      const Eigen::Vector3d acc_fd = (b.velocity - a.velocity) / (2 * h);
      const Eigen::Vector3d w_fd = rotationVector(a.R_world_cam.transpose() * b.R_world_cam) / (2 * h);
      const Eigen::Vector3d alpha_fd = (b.angular_velocity_cam - a.angular_velocity_cam) / (2 * h);
      worst[0] = std::max(worst[0], (v_fd - s.velocity).norm());
      worst[1] = std::max(worst[1], (acc_fd - s.acceleration).norm());
      worst[2] = std::max(worst[2], (w_fd - s.angular_velocity_cam).norm());
      worst[3] = std::max(worst[3], (alpha_fd - s.angular_acceleration_cam).norm());
      // The Euler-angle rates, and the rotation is exactly worldFromCameraRotation of the angles.
      EXPECT_NEAR((b.pitch - a.pitch) / (2 * h), s.euler_rate[1], 1e-7);
      EXPECT_NEAR((b.euler_rate[2] - a.euler_rate[2]) / (2 * h), s.euler_accel[2], 1e-4);
      EXPECT_TRUE(s.R_world_cam.isApprox(pad::worldFromCameraRotation(s.yaw, s.pitch, s.roll), 1e-15));
      // The pose prior of the state's transform is its pitch and roll (CONVENTIONS.md).
      const pad::CameraPose prior = pad::poseFromWorldTransform(s.worldFromCamera());
      EXPECT_NEAR(prior.pitch, s.pitch, 1e-9);
      EXPECT_NEAR(prior.roll, s.roll, 1e-9);
      EXPECT_EQ(prior.height, s.position.z());
    }
  }
  EXPECT_LT(worst[0], 1e-8);
  EXPECT_LT(worst[1], 1e-4);
  EXPECT_LT(worst[2], 1e-8);
  EXPECT_LT(worst[3], 1e-4);
}

TEST(Trajectory, AccelerationIsContinuousAcrossKnots) {
  // C2: the acceleration just before and after each knot agrees (up to jerk times 2e-9 s and
  // rounding); measured worst 4.4e-8 m/s^2, angular velocity 9e-9 rad/s, angular acceleration
  // 5.5e-9 rad/s^2; bounds 1e-6.
  const pad::Trajectory traj = makeTrajectory("scannet", 2, 5);
  const double knot = pad::trajectoryParamsForPreset("scannet").knot_interval_s;
  for (double t = knot; t < traj.duration() - 1e-6; t += knot) {
    const pad::TrajectoryState a = traj.at(t - 1e-9), b = traj.at(t + 1e-9);
    EXPECT_LT((a.acceleration - b.acceleration).norm(), 1e-6) << t;
    EXPECT_LT((a.angular_velocity_cam - b.angular_velocity_cam).norm(), 1e-6) << t;
    EXPECT_LT((a.angular_acceleration_cam - b.angular_acceleration_cam).norm(), 1e-6) << t;
  }
}

TEST(Trajectory, StaysFreeAndWalksPlausibly) {
  for (const std::string preset : {"interiornet", "scannet", "uniform"}) {
    const pad::TrajectoryParams params = pad::trajectoryParamsForPreset(preset);
    for (int scene_id = 0; scene_id < 6; ++scene_id) {
      const pad::Scene scene = pad::makeScene(3, scene_id);
      pad::TrajectoryParams p = params;
      p.duration_s = 60.0;
      const pad::Trajectory traj(scene, p, 100 + scene_id);
      // Every sampled position keeps the clearance (the construction guarantees it between samples too).
      EXPECT_GE(traj.minimumClearance(scene, 0.005), p.clearance_m) << preset << " scene " << scene_id;
      double path = 0.0, vmax = 0.0, pitch_sum = 0.0, roll_max = 0.0, moving_sum = 0.0;
      int n = 0, moving = 0;
      for (double t = 0.0; t <= traj.duration(); t += 0.01, ++n) {
        const pad::TrajectoryState s = traj.at(t);
        path += s.velocity.head<2>().norm() * 0.01;
        vmax = std::max(vmax, s.velocity.norm());
        if (s.velocity.norm() > 0.2) {
          moving_sum += s.velocity.norm();
          ++moving;
        }
        pitch_sum += s.pitch;
        roll_max = std::max(roll_max, std::fabs(s.roll));
        ASSERT_GE(s.pitch, 0.0);
        ASSERT_LE(s.pitch, M_PI);
      }
      // Walking at ~0.5 to 1 m/s with stops: mean speed while moving (|v| > 0.2 m/s) measured
      // 0.52 to 0.85 m/s, mean horizontal speed over all 0.34 to 0.72 m/s, peak 1.25 m/s.
      EXPECT_GT(moving_sum / moving, 0.4) << preset << " scene " << scene_id;
      EXPECT_LT(moving_sum / moving, 1.0) << preset << " scene " << scene_id;
      const double mean_speed = path / traj.duration();
      EXPECT_GT(mean_speed, 0.2) << preset << " scene " << scene_id;
      EXPECT_LT(mean_speed, 1.0) << preset << " scene " << scene_id;
      EXPECT_LT(vmax, 2.0) << preset << " scene " << scene_id;
      const double pitch_mean = pitch_sum / n;
      EXPECT_NEAR(pitch_mean, p.pitch_mean_rad, 12 * kDeg) << preset;
      EXPECT_LE(roll_max, p.roll_max_abs_rad + p.sway_roll_rad + 1e-12) << preset;
    }
  }
}

TEST(Trajectory, PillarForestPullsTheSplineOntoThePolyline) {
  // Measured over seeds 0..9, 60 s each: minimum clearance 0.331 to 0.341 m (the guarantee is
  // >= 0.3 m everywhere; checked here every 2 ms); waypoints were tripled in 6 of the 10 runs.
  const pad::Scene scene = pillarForest();
  int tripled = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    pad::TrajectoryParams p = pad::trajectoryParamsForPreset("uniform");
    p.duration_s = 60.0;
    const pad::Trajectory traj(scene, p, seed);
    EXPECT_GE(traj.minimumClearance(scene, 0.002), p.clearance_m) << seed;
    tripled += traj.tripledWaypoints();
  }
  EXPECT_GT(tripled, 0);  // the repair path was exercised
}

TEST(Trajectory, DeterministicPerSeed) {
  const pad::Trajectory a = makeTrajectory("scannet", 4, 77, 20.0);
  const pad::Trajectory b = makeTrajectory("scannet", 4, 77, 20.0);
  const pad::Trajectory c = makeTrajectory("scannet", 4, 78, 20.0);
  for (double t = 0.0; t <= 20.0; t += 0.37) {
    EXPECT_EQ(a.at(t).position, b.at(t).position);
    EXPECT_EQ(a.at(t).R_world_cam, b.at(t).R_world_cam);
    EXPECT_NE(a.at(t).position, c.at(t).position);
  }
}

TEST(Trajectory, BadInput) {
  const pad::Scene scene = pad::makeScene(3, 0);
  auto bad = [&](auto edit) {
    pad::TrajectoryParams p;
    edit(p);
    EXPECT_THROW(pad::Trajectory(scene, p, 1), pad::InputError);
  };
  bad([](pad::TrajectoryParams& p) { p.duration_s = 0.0; });
  bad([](pad::TrajectoryParams& p) { p.speed_mps = -1.0; });
  bad([](pad::TrajectoryParams& p) { p.knot_interval_s = NAN; });
  bad([](pad::TrajectoryParams& p) { p.height_min_m = 2.0; p.height_max_m = 1.0; });
  bad([](pad::TrajectoryParams& p) { p.pitch_max_rad = 4.0; });
  bad([](pad::TrajectoryParams& p) { p.stop_probability = 2.0; });
  bad([](pad::TrajectoryParams& p) { p.pitch_min_rad = 0.0; p.sway_pitch_rad = 0.01; });  // pitch < 0
  bad([](pad::TrajectoryParams& p) { p.roll_max_abs_rad = 3.1; p.sway_roll_rad = 0.1; });
  bad([](pad::TrajectoryParams& p) { p.height_min_m = 5.0; p.height_max_m = 6.0; });  // above the ceiling
  EXPECT_THROW(pad::trajectoryParamsForPreset("drone"), pad::InputError);
  const pad::Trajectory t = makeTrajectory("interiornet", 0, 1, 5.0);
  EXPECT_THROW(t.at(-0.1), pad::InputError);
  EXPECT_THROW(t.at(5.1), pad::InputError);
  EXPECT_THROW(t.at(NAN), pad::InputError);
  EXPECT_NO_THROW(t.at(5.0));
  EXPECT_THROW(pad::Trajectory::stationary(Eigen::Vector3d::Zero(), 0, 1, 0, 0.0), pad::InputError);
}

TEST(Trajectory, EmptyRoomAndPoseSample) {
  pad::SceneParams sp;
  sp.empty_room = true;
  const pad::Scene scene = pad::makeScene(3, 0, sp);
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset("scannet");
  p.duration_s = 10.0;
  const pad::Trajectory traj(scene, p, 9);
  EXPECT_EQ(traj.tripledWaypoints(), 0);  // nothing to avoid
  const pad::TrajectoryState s = traj.at(3.3);
  const pad::PoseSample row = s.toPoseSample(42, 0);
  EXPECT_EQ(row.id, 42);
  EXPECT_GT(row.yaw, -M_PI);
  EXPECT_LE(row.yaw, M_PI);
  EXPECT_TRUE(row.worldFromCamera().isApprox(s.worldFromCamera(), 1e-12));
}

// ---------------------------------------------------------------------------------------------------
// IMU simulation
// ---------------------------------------------------------------------------------------------------
TEST(ImuSimulation, AtRestSpecificForcePointsUp) {
  // Level camera, IMU axes = optical axes: f = (0, -9.81, 0) (optical y is down).
  {
    const pad::Trajectory still = pad::Trajectory::stationary(Eigen::Vector3d(1, 2, 1.5), 0.4, M_PI / 2, 0.0, 2.0);
    pad::ImuParams p;
    const auto samples = pad::simulateImu(still, p, 1);
    ASSERT_EQ(samples.size(), 401u);  // 0 .. 2 s at 200 Hz
    EXPECT_DOUBLE_EQ(samples.back().stamp_s, 2.0);
    for (const auto& m : samples) {
      EXPECT_LT((m.linear_acceleration - Eigen::Vector3d(0, -9.81, 0)).norm(), 1e-9);
      EXPECT_LT(m.angular_velocity.norm(), 1e-12);
    }
  }
  // Tilted camera, body-frame IMU with an extra mounting rotation and a lever arm (irrelevant at
  // rest): f = R_world_imu^T (0, 0, +9.81), and CONVENTIONS.md's g = -R_cam_imu f / |f| gives back
  // the camera's pitch and roll.
  const double yaw = -2.0, pitch = 1.1, roll = 0.25;
  const pad::Trajectory still = pad::Trajectory::stationary(Eigen::Vector3d(0, 0, 1.2), yaw, pitch, roll, 1.0);
  pad::ImuParams p;
  p.R_cam_imu = pad::cameraFromBodyFrameRotation() *
                Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.lever_arm_cam = Eigen::Vector3d(0.05, -0.02, 0.01);
  const Eigen::Matrix3d R_world_imu = pad::worldFromCameraRotation(yaw, pitch, roll) * p.R_cam_imu;
  for (const auto& m : pad::simulateImu(still, p, 1)) {
    EXPECT_LT((m.linear_acceleration - R_world_imu.transpose() * Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-9);
    EXPECT_NEAR(m.linear_acceleration.norm(), 9.81, 1e-9);
    const Eigen::Vector3d g_cam = -(p.R_cam_imu * m.linear_acceleration).normalized();
    EXPECT_LT((g_cam - pad::gravityFromPitchRoll(pitch, roll)).norm(), 1e-9);
    EXPECT_LT(rotationAngle(m.orientation_world_imu.toRotationMatrix(), R_world_imu), 1e-9);
  }
  // Body-frame IMU on a level camera: +9.81 on its z (up) axis.
  pad::ImuParams body;
  body.R_cam_imu = pad::cameraFromBodyFrameRotation();
  const pad::Trajectory level = pad::Trajectory::stationary(Eigen::Vector3d(0, 0, 1.0), 0.0, M_PI / 2, 0.0, 0.1);
  EXPECT_LT((pad::simulateImu(level, body, 0)[0].linear_acceleration - Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-9);
}

TEST(ImuSimulation, IntegratesBackToVelocityAndOrientation) {
  // Trapezoidal integration of R_world_imu f + g at 200 Hz over 40 s, starting from the true
  // velocity of the IMU point (v + R (w x r)); and R_{k+1} = R_k exp(dt (w_k + w_{k+1}) / 2).
  // Measured worst errors: velocity 5.8e-5 m/s (scannet, whose bob makes the acceleration
  // non-linear within a knot interval; interiornet 3e-6), orientation 2.1e-5 rad; bounds 5e-4 m/s
  // and 2e-4 rad (the trapezoid's error is O(dt^2) per unit time).
  for (const std::string preset : {"interiornet", "scannet", "robot"}) {
    for (int lever = 0; lever < 2; ++lever) {
      const pad::Trajectory traj = makeTrajectory(preset, 3, 8, 40.0);
      pad::ImuParams p;
      p.R_cam_imu = pad::cameraFromBodyFrameRotation();
      if (lever) p.lever_arm_cam = Eigen::Vector3d(0.03, 0.08, -0.05);
      const auto samples = pad::simulateImu(traj, p, 2);
      const double dt = 1.0 / p.rate_hz;
      const Eigen::Vector3d g(0, 0, -9.81);
      auto imuVelocity = [&](double t) {
        const pad::TrajectoryState s = traj.at(t);
        return Eigen::Vector3d(s.velocity + s.R_world_cam * s.angular_velocity_cam.cross(p.lever_arm_cam));
      };
      Eigen::Vector3d v = imuVelocity(0.0);
      Eigen::Matrix3d R = samples[0].orientation_world_imu.toRotationMatrix();
      double worst_v = 0.0, worst_r = 0.0;
      for (size_t k = 0; k + 1 < samples.size(); ++k) {
        const Eigen::Vector3d a0 = samples[k].orientation_world_imu * samples[k].linear_acceleration + g;
        const Eigen::Vector3d a1 = samples[k + 1].orientation_world_imu * samples[k + 1].linear_acceleration + g;
        v += 0.5 * dt * (a0 + a1);
        R = R * expSO3(0.5 * dt * (samples[k].angular_velocity + samples[k + 1].angular_velocity));
        worst_v = std::max(worst_v, (v - imuVelocity(samples[k + 1].stamp_s)).norm());
        worst_r = std::max(worst_r, rotationAngle(R, samples[k + 1].orientation_world_imu.toRotationMatrix()));
      }
      EXPECT_LT(worst_v, 5e-4) << preset << " lever " << lever;
      EXPECT_LT(worst_r, 2e-4) << preset << " lever " << lever;
    }
  }
}

TEST(ImuSimulation, NoiseAndBiasStatistics) {
  // 100 s at 200 Hz = 20001 samples x 3 axes: the mean of the noise has sd sd/sqrt(60003)
  // (0.4 % of sd), the sample sd a relative sd of 1/sqrt(2 * 60003) = 0.3 %. Bounds: bias within
  // 2 % of sd per axis (5 sigma of the per-axis mean), sd within 3 %. Measured worst: bias 0.86 %
  // of sd, sd 0.42 %.
  const pad::Trajectory still = pad::Trajectory::stationary(Eigen::Vector3d(0, 0, 1.5), 0.0, 1.4, 0.1, 100.0);
  pad::ImuParams ideal;
  pad::ImuParams p;
  p.accel_noise_sd = 0.05;
  p.gyro_noise_sd = 0.003;
  p.accel_bias = Eigen::Vector3d(0.1, -0.2, 0.05);
  p.gyro_bias = Eigen::Vector3d(-0.01, 0.002, 0.004);
  const auto clean = pad::simulateImu(still, ideal, 5);
  const auto noisy = pad::simulateImu(still, p, 5);
  ASSERT_EQ(clean.size(), noisy.size());
  Eigen::Vector3d sa = Eigen::Vector3d::Zero(), sa2 = sa, sg = sa, sg2 = sa;
  for (size_t k = 0; k < noisy.size(); ++k) {
    const Eigen::Vector3d da = noisy[k].linear_acceleration - clean[k].linear_acceleration;
    const Eigen::Vector3d dg = noisy[k].angular_velocity - clean[k].angular_velocity;
    sa += da;
    sa2 += da.cwiseProduct(da);
    sg += dg;
    sg2 += dg.cwiseProduct(dg);
  }
  const double n = static_cast<double>(noisy.size());
  double pooled_a = 0.0, pooled_g = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double ma = sa[i] / n, mg = sg[i] / n;
    EXPECT_NEAR(ma, p.accel_bias[i], 0.02 * p.accel_noise_sd) << i;
    EXPECT_NEAR(mg, p.gyro_bias[i], 0.02 * p.gyro_noise_sd) << i;
    pooled_a += sa2[i] / n - ma * ma;
    pooled_g += sg2[i] / n - mg * mg;
  }
  EXPECT_NEAR(std::sqrt(pooled_a / 3), p.accel_noise_sd, 0.03 * p.accel_noise_sd);
  EXPECT_NEAR(std::sqrt(pooled_g / 3), p.gyro_noise_sd, 0.03 * p.gyro_noise_sd);
  // Deterministic per seed, different for another seed.
  const auto again = pad::simulateImu(still, p, 5);
  const auto other = pad::simulateImu(still, p, 6);
  EXPECT_EQ(again[1000].linear_acceleration, noisy[1000].linear_acceleration);
  EXPECT_EQ(again[1000].angular_velocity, noisy[1000].angular_velocity);
  EXPECT_NE(other[1000].linear_acceleration, noisy[1000].linear_acceleration);
}

TEST(ImuSimulation, RateAndBadParams) {
  const pad::Trajectory still = pad::Trajectory::stationary(Eigen::Vector3d(0, 0, 1.5), 0.0, 1.4, 0.1, 1.0);
  pad::ImuParams p;
  p.rate_hz = 400.0;
  const auto s = pad::simulateImu(still, p, 0);
  ASSERT_EQ(s.size(), 401u);
  EXPECT_DOUBLE_EQ(s[123].stamp_s, 123.0 / 400.0);
  auto bad = [&](auto edit) {
    pad::ImuParams q;
    edit(q);
    EXPECT_THROW(pad::simulateImu(still, q, 0), pad::InputError);
  };
  bad([](pad::ImuParams& q) { q.rate_hz = 0.0; });
  bad([](pad::ImuParams& q) { q.rate_hz = INFINITY; });
  bad([](pad::ImuParams& q) { q.accel_noise_sd = -1.0; });
  bad([](pad::ImuParams& q) { q.gyro_bias.x() = NAN; });
  bad([](pad::ImuParams& q) { q.R_cam_imu = 2.0 * Eigen::Matrix3d::Identity(); });
  bad([](pad::ImuParams& q) { q.R_cam_imu = -Eigen::Matrix3d::Identity(); });  // a reflection
}
