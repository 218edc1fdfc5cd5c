// Tests of the IMU gravity estimator against an analytic simulated IMU.
//
// The simulator is deliberately small and local (a later issue gives the scene generator its own IMU
// simulation; these tests may switch to it then). A trajectory is a world acceleration p''(t) and an
// orientation R_world_imu(t) in a z-up world. The IMU measures
//   specific force  f_imu = R^T (p'' - g_world) = R^T (p'' + (0, 0, 9.81))   (REP 145: up at rest),
//   angular rate    w_imu = vee(R^T R'), here Log(R(t-h)^T R(t+h)) / 2h (error ~1e-10 rad/s),
// sampled at 200 Hz with optional Gaussian noise and a constant gyro bias.
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.81;  // the simulated world's gravity (the estimator's nominal is 9.80665)

struct Trajectory {
  std::function<Eigen::Vector3d(double)> accel_world;      // p''(t), m/s^2
  std::function<Eigen::Matrix3d(double)> R_world_imu;
};

struct SimOptions {
  double rate_hz = 200.0;
  double accel_noise = 0.0;  // m/s^2, per sample, per axis
  double gyro_noise = 0.0;   // rad/s, per sample, per axis
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  // rad/s, IMU frame
  bool with_orientation = false;  // attach the true orientation (as a driver with its own filter)
  unsigned seed = 1;
};

Eigen::Vector3d angularVelocityImu(const Trajectory& tr, double t) {
  const double h = 1e-5;
  const Eigen::AngleAxisd d(tr.R_world_imu(t - h).transpose() * tr.R_world_imu(t + h));
  return d.axis() * d.angle() / (2.0 * h);
}

pad::ImuMeasurement trueSample(const Trajectory& tr, double t) {
  pad::ImuMeasurement s;
  s.stamp_s = t;
  const Eigen::Matrix3d R = tr.R_world_imu(t);
  s.linear_acceleration = R.transpose() * (tr.accel_world(t) + Eigen::Vector3d(0, 0, kG));
  s.angular_velocity = angularVelocityImu(tr, t);
  s.orientation = Eigen::Quaterniond(R);
  return s;
}

std::vector<pad::ImuMeasurement> simulate(const Trajectory& tr, double t0, double t1,
                                     const SimOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise = [&](double sigma) {
    return Eigen::Vector3d(sigma * n01(rng), sigma * n01(rng), sigma * n01(rng));
  };
  std::vector<pad::ImuMeasurement> out;
  const int n = static_cast<int>(std::floor((t1 - t0) * o.rate_hz + 1e-9)) + 1;
  for (int i = 0; i < n; ++i) {
    pad::ImuMeasurement s = trueSample(tr, t0 + i / o.rate_hz);
    s.linear_acceleration += noise(o.accel_noise);
    s.angular_velocity += o.gyro_bias + noise(o.gyro_noise);
    s.has_orientation = o.with_orientation;
    out.push_back(s);
  }
  return out;
}

// A common mounting: IMU axes x forward, y left, z up on the camera body (REP 103 body frame), so
// optical x = -imu y, optical y = -imu z, optical z = imu x.
Eigen::Matrix3d bodyToOptical() {
  Eigen::Matrix3d R;
  R << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  return R;
}

// A rigid camera with IMU: the camera's true orientation from yaw/pitch/roll functions (camera_pose.h
// convention) and R_camera_imu fixed.
struct CameraRig {
  std::function<double(double)> yaw, pitch, roll;
  Eigen::Matrix3d R_camera_imu = bodyToOptical();
  std::function<Eigen::Vector3d(double)> accel_world = [](double) {
    return Eigen::Vector3d::Zero().eval();
  };

  Eigen::Matrix3d R_world_camera(double t) const {
    return pad::worldFromCameraRotation(yaw(t), pitch(t), roll(t));
  }
  Trajectory trajectory() const {
    const CameraRig rig = *this;
    return Trajectory{accel_world, [rig](double t) {
                        return Eigen::Matrix3d(rig.R_world_camera(t) * rig.R_camera_imu);
                      }};
  }
  Eigen::Vector3d trueGravityCamera(double t) const {
    return R_world_camera(t).transpose() * Eigen::Vector3d(0, 0, -1);
  }
};

CameraRig stillRig(double yaw, double pitch, double roll) {
  CameraRig rig;
  rig.yaw = [yaw](double) { return yaw; };
  rig.pitch = [pitch](double) { return pitch; };
  rig.roll = [roll](double) { return roll; };
  return rig;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

double wrapPi(double x) { return std::remainder(x, 2.0 * M_PI); }

// Feeds all samples, expecting each to be accepted.
void feed(pad::ImuGravityEstimator* est, const std::vector<pad::ImuMeasurement>& samples) {
  for (const auto& s : samples) {
    const pad::ImuAddResult r = est->add(s);
    ASSERT_TRUE(r == pad::ImuAddResult::kAcceptedFilter ||
                r == pad::ImuAddResult::kAcceptedOrientation ||
                r == pad::ImuAddResult::kInitialised)
        << pad::describe(r) << " at t = " << s.stamp_s;
  }
}

struct ErrorStats {
  double max_deg = 0.0, rms_deg = 0.0, max_pitch_deg = 0.0, max_roll_deg = 0.0;
};

// Feeds the samples and measures the causal estimate (what a nodelet sees: the state right after
// each sample) against the truth at the stamps within [t_from, t_to].
ErrorStats feedAndMeasure(pad::ImuGravityEstimator* est, const CameraRig& rig,
                          const std::vector<pad::ImuMeasurement>& samples, double t_from, double t_to) {
  ErrorStats e;
  double sum_sq = 0.0;
  int n = 0;
  for (const auto& s : samples) {
    const pad::ImuAddResult r = est->add(s);
    EXPECT_TRUE(r == pad::ImuAddResult::kAcceptedFilter ||
                r == pad::ImuAddResult::kInitialised)
        << pad::describe(r) << " at t = " << s.stamp_s;
    if (s.stamp_s < t_from || s.stamp_s > t_to) continue;
    Eigen::Vector3d g;
    double age = -1.0;
    if (!est->gravityAt(s.stamp_s, &g, &age)) {
      ADD_FAILURE() << "no estimate at " << s.stamp_s;
      continue;
    }
    EXPECT_EQ(age, 0.0);
    const Eigen::Vector3d truth = rig.trueGravityCamera(s.stamp_s);
    const double err = angleDeg(g, truth);
    const pad::CameraPose p = pad::poseFromGravity(g, 1.0);
    const pad::CameraPose q = pad::poseFromGravity(truth, 1.0);
    e.max_deg = std::max(e.max_deg, err);
    e.max_pitch_deg = std::max(e.max_pitch_deg, std::abs(p.pitch - q.pitch) / kDeg);
    e.max_roll_deg = std::max(e.max_roll_deg, std::abs(wrapPi(p.roll - q.roll)) / kDeg);
    sum_sq += err * err;
    ++n;
  }
  EXPECT_GT(n, 0);
  e.rms_deg = std::sqrt(sum_sq / std::max(n, 1));
  return e;
}

// The naive accelerometer-only estimate g = -R_camera_imu a / |a| (CONVENTIONS.md, still sensor).
double naiveMaxErrorDeg(const CameraRig& rig, const std::vector<pad::ImuMeasurement>& samples,
                        double t_from) {
  double worst = 0.0;
  for (const auto& s : samples) {
    if (s.stamp_s < t_from) continue;
    const Eigen::Vector3d g = -(rig.R_camera_imu * s.linear_acceleration).normalized();
    worst = std::max(worst, angleDeg(g, rig.trueGravityCamera(s.stamp_s)));
  }
  return worst;
}

// Hand-held sway: pitch/roll oscillations of several degrees at 0.7 and 0.9 Hz, some yaw, 1.5 m/s^2
// of sideways (world y) acceleration at 0.7 Hz and a 0.5 m/s^2 vertical bob at 1.8 Hz (walking).
CameraRig swayingRig() {
  CameraRig rig;
  rig.yaw = [](double t) { return 0.3 + 10 * kDeg * std::sin(2 * M_PI * 0.3 * t); };
  rig.pitch = [](double t) { return 80 * kDeg + 5 * kDeg * std::sin(2 * M_PI * 0.7 * t); };
  rig.roll = [](double t) { return 3 * kDeg + 4 * kDeg * std::sin(2 * M_PI * 0.9 * t + 1.0); };
  rig.accel_world = [](double t) {
    return Eigen::Vector3d(0.0, 1.5 * std::sin(2 * M_PI * 0.7 * t + 0.4),
                           0.5 * std::sin(2 * M_PI * 1.8 * t));
  };
  return rig;
}

SimOptions noisy() {
  SimOptions o;
  o.accel_noise = 0.05;  // m/s^2: a consumer MEMS accelerometer at 200 Hz
  o.gyro_noise = 0.005;  // rad/s: pessimistic for a MEMS gyro at 200 Hz
  return o;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// (a) still, tilted sensor with noise.
TEST(ImuGravityEstimator, StillTiltedNoisySensor) {
  const CameraRig rig = stillRig(0.7, 70 * kDeg, 8 * kDeg);
  const auto samples = simulate(rig.trajectory(), 100.0, 110.0, noisy());
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  // Measured (default tau = 1.5 s): over [1, 10] s after the first sample max 0.066 deg (pitch 0.066,
  // roll 0.046), rms 0.035 deg; worst of 10 noise seeds 0.089 deg. A single sample is off by ~0.4 deg
  // (noise 0.05 / 9.81 rad per axis). Bound: 0.25 deg.
  const ErrorStats e = feedAndMeasure(&est, rig, samples, 101.0, 110.0);
  RecordProperty("max_error_deg_after_1s", std::to_string(e.max_deg));
  EXPECT_LT(e.max_deg, 0.25);
  EXPECT_LT(e.max_pitch_deg, 0.25);
  EXPECT_LT(e.max_roll_deg, 0.25);
  const pad::ImuGravityStatus st = est.status();
  EXPECT_TRUE(st.initialised);
  EXPECT_EQ(st.accepted, samples.size());
  EXPECT_EQ(st.used_orientation, 0u);
  EXPECT_EQ(st.first_stamp, 100.0);
  EXPECT_GT(st.last_accel_weight, 0.9);
}

// (b) hand-held sway: the filter holds where the accelerometer alone does not.
TEST(ImuGravityEstimator, SwayingCameraFilterBeatsNaiveAccelerometer) {
  const CameraRig rig = swayingRig();
  const auto samples = simulate(rig.trajectory(), 0.0, 30.0, noisy());
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  const ErrorStats e = feedAndMeasure(&est, rig, samples, 5.0, 30.0);
  const double naive = naiveMaxErrorDeg(rig, samples, 5.0);
  // Measured (default tau = 1.5 s) over [5, 30] s: filter max 1.20 deg (pitch 0.49, roll 1.19), rms
  // 0.73 deg, worst of 10 noise seeds 1.27 deg; naive max 10.1 deg (least of 10 seeds 9.7 deg).
  // For other tau (worst of 10 seeds): 0.5 s 3.2 deg, 1 s 1.7, 2 s 1.1, 3 s 1.0 deg: longer tau rides
  // out the sway better but raises the gyro-bias error (test below). Bounds: filter < 2 deg,
  // naive > 5 deg and > 3x the filter.
  EXPECT_LT(e.max_deg, 2.0);
  EXPECT_LT(e.max_pitch_deg, 2.0);
  EXPECT_LT(e.max_roll_deg, 2.0);
  EXPECT_GT(naive, 5.0);
  EXPECT_GT(naive, 3.0 * e.max_deg);
}

// The running-mean start: under sway the first seconds are not hostage to the first sample. The run
// starts at the peak of the sideways acceleration, so the first sample alone is ~8 deg off.
TEST(ImuGravityEstimator, SwayingCameraSettlesQuickly) {
  const CameraRig rig = swayingRig();
  const double t0 = (M_PI / 2 - 0.4) / (2 * M_PI * 0.7);  // sin(2 pi 0.7 t + 0.4) = 1
  const auto samples = simulate(rig.trajectory(), t0, t0 + 6.0, noisy());
  EXPECT_GT(naiveMaxErrorDeg(rig, {samples.front()}, 0.0), 7.0);  // measured 8.3 deg
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  // Measured over [t0 + 1, t0 + 6] s: worst of 10 noise seeds 1.40 deg; a plain exponential start
  // (alpha = 1 - exp(-dt / tau) from the first sample on) gave 4.4 deg. Bound 2.5 deg.
  EXPECT_LT(feedAndMeasure(&est, rig, samples, t0 + 1.0, t0 + 6.0).max_deg, 2.5);
}

// (c) orientation provided: used directly, exact.
TEST(ImuGravityEstimator, OrientationPathIsExact) {
  const CameraRig rig = swayingRig();
  SimOptions o = noisy();
  o.with_orientation = true;
  const auto samples = simulate(rig.trajectory(), 50.0, 52.0, o);
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  feed(&est, samples);
  for (const auto& s : samples) {
    Eigen::Vector3d g;
    double age;
    ASSERT_TRUE(est.gravityAt(s.stamp_s, &g, &age));
    EXPECT_LT((g - rig.trueGravityCamera(s.stamp_s)).norm(), 1e-9) << s.stamp_s;
  }
  const pad::ImuGravityStatus st = est.status();
  EXPECT_EQ(st.used_orientation, samples.size());
  EXPECT_EQ(st.orientation_unusable, 0u);
  EXPECT_EQ(st.orientation_disagrees, 0u);  // the sway's ~10 deg of apparent tilt is no disagreement
}

// A driver publishing orientation in a z-down (NED) world: still used (it is what the message says),
// but counted so that the ROS layer can warn; a z-up world is not counted.
TEST(ImuGravityEstimator, OrientationInZDownWorldIsFlagged) {
  const CameraRig rig = stillRig(0.0, 80 * kDeg, 5 * kDeg);
  SimOptions o;
  o.with_orientation = true;
  auto samples = simulate(rig.trajectory(), 0.0, 0.5, o);
  const Eigen::Quaterniond ned_from_enu(Eigen::AngleAxisd(M_PI, Eigen::Vector3d(1, 1, 0).normalized()));
  for (auto& s : samples) s.orientation = ned_from_enu * s.orientation;
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  feed(&est, samples);
  EXPECT_EQ(est.status().orientation_disagrees, samples.size());
  pad::CameraPose pose;
  ASSERT_TRUE(est.poseAt(0.5, 1.0, &pose, nullptr));
  EXPECT_NEAR(pose.pitch, 100 * kDeg, 1e-9);  // flipped: the reason for the warning
}

// A driver's orientation-only message (specific force left at zero) is still usable.
TEST(ImuGravityEstimator, OrientationWithoutAccelerometer) {
  const CameraRig rig = stillRig(0.0, 100 * kDeg, -20 * kDeg);
  pad::ImuMeasurement s = trueSample(rig.trajectory(), 1.0);
  s.linear_acceleration.setZero();
  s.angular_velocity.setConstant(std::numeric_limits<double>::quiet_NaN());
  s.has_orientation = true;
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  EXPECT_EQ(est.add(s), pad::ImuAddResult::kInitialised);
  s.stamp_s = 1.01;
  EXPECT_EQ(est.add(s), pad::ImuAddResult::kAcceptedOrientation);
  pad::CameraPose pose;
  ASSERT_TRUE(est.poseAt(1.01, 1.3, &pose, nullptr));
  EXPECT_NEAR(pose.pitch, 100 * kDeg, 1e-9);
  EXPECT_NEAR(pose.roll, -20 * kDeg, 1e-9);
  EXPECT_EQ(pose.height, 1.3);
}

// (d) the camera <- imu rotation: a non-trivial mounting, checked against camera_pose.h.
TEST(ImuGravityEstimator, MountingRotationAppliedCorrectly) {
  CameraRig rig = stillRig(-1.1, 65 * kDeg, -12 * kDeg);
  // IMU mounted upside down, turned 37 deg and tipped 15 deg about an oblique axis.
  rig.R_camera_imu = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                      Eigen::AngleAxisd(37 * kDeg, Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(15 * kDeg, Eigen::Vector3d(1, 2, 3).normalized()))
                         .toRotationMatrix();
  const auto samples = simulate(rig.trajectory(), 0.0, 2.0, SimOptions());
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(Eigen::Quaterniond(rig.R_camera_imu));
  feed(&est, samples);
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  T_world_cam.linear() = rig.R_world_camera(2.0);
  T_world_cam.translation() = Eigen::Vector3d(4.0, -2.0, 1.45);
  const pad::CameraPose truth = pad::poseFromWorldTransform(T_world_cam);
  pad::CameraPose pose;
  double age = -1;
  ASSERT_TRUE(est.poseAt(2.0, 1.45, &pose, &age));
  EXPECT_EQ(age, 0.0);
  // Noise-free still sensor: exact to rounding (measured 1e-15).
  EXPECT_NEAR(pose.pitch, truth.pitch, 1e-9);
  EXPECT_NEAR(pose.roll, truth.roll, 1e-9);
  EXPECT_NEAR(pose.pitch, 65 * kDeg, 1e-9);
  EXPECT_NEAR(pose.roll, -12 * kDeg, 1e-9);
  EXPECT_EQ(pose.height, truth.height);

  // Without the mounting rotation the answer is wrong: the test can tell.
  pad::ImuGravityEstimator wrong;
  feed(&wrong, samples);
  ASSERT_TRUE(wrong.poseAt(2.0, 1.45, &pose, nullptr));
  EXPECT_GT(std::abs(pose.pitch - truth.pitch) + std::abs(wrapPi(pose.roll - truth.roll)), 0.1);

  // Changing the rotation at run time applies to stamps already in the history.
  wrong.setCameraFromImu(rig.R_camera_imu);
  ASSERT_TRUE(wrong.poseAt(1.5, 1.45, &pose, nullptr));
  EXPECT_NEAR(pose.pitch, truth.pitch, 1e-9);
  EXPECT_NEAR(pose.roll, truth.roll, 1e-9);
  EXPECT_TRUE(wrong.cameraFromImu().toRotationMatrix().isApprox(rig.R_camera_imu, 1e-12));
}

// A moving camera with a mounting rotation: the filter tracks the camera's own pitch and roll.
TEST(ImuGravityEstimator, MountingRotationWhileSwaying) {
  CameraRig rig = swayingRig();
  rig.R_camera_imu = (Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.3, -1, 0.5).normalized()))
                         .toRotationMatrix();
  const auto samples = simulate(rig.trajectory(), 0.0, 20.0, noisy());
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  // Measured: max 1.20 deg over [5, 20] s (the sway test's motion). Bound 2 deg.
  EXPECT_LT(feedAndMeasure(&est, rig, samples, 5.0, 20.0).max_deg, 2.0);
}

// (e) bad samples rejected and counted, the estimate untouched.
TEST(ImuGravityEstimator, BadSamplesRejectedAndCounted) {
  const CameraRig rig = swayingRig();
  const auto clean = simulate(rig.trajectory(), 0.0, 4.0, noisy());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  pad::ImuGravityEstimator ref, est;
  ref.setCameraFromImu(rig.R_camera_imu);
  est.setCameraFromImu(rig.R_camera_imu);
  int expect_non_finite = 0, expect_implausible = 0, expect_out_of_order = 0, expect_unusable = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    ASSERT_NE(ref.add(clean[i]), pad::ImuAddResult::kRejectedNonFinite);
    ASSERT_NE(est.add(clean[i]), pad::ImuAddResult::kRejectedNonFinite);
    if (i % 50 != 25) continue;
    // A burst of bad samples, each between clean[i] and clean[i + 1] in time.
    pad::ImuMeasurement b = clean[i];
    b.stamp_s += 0.001;
    auto expect = [&](pad::ImuMeasurement s, pad::ImuAddResult r) {
      EXPECT_EQ(est.add(s), r) << pad::describe(r) << " at t = " << s.stamp_s;
    };
    pad::ImuMeasurement s = b;
    s.linear_acceleration.y() = nan;
    expect(s, pad::ImuAddResult::kRejectedNonFinite), ++expect_non_finite;
    s = b;
    s.angular_velocity.z() = -inf;
    expect(s, pad::ImuAddResult::kRejectedNonFinite), ++expect_non_finite;
    s = b;
    s.stamp_s = nan;
    expect(s, pad::ImuAddResult::kRejectedNonFinite), ++expect_non_finite;
    s = b;
    s.linear_acceleration = Eigen::Vector3d(25.0, 20.0, 0.0);  // |a| = 32 > 30
    expect(s, pad::ImuAddResult::kRejectedImplausible), ++expect_implausible;
    s = b;
    s.angular_velocity = Eigen::Vector3d(0.0, 40.0, 0.0);  // > 35 rad/s
    expect(s, pad::ImuAddResult::kRejectedImplausible), ++expect_implausible;
    s = b;
    s.linear_acceleration.setZero();  // a driver that does not fill it
    expect(s, pad::ImuAddResult::kRejectedImplausible), ++expect_implausible;
    s = b;
    s.has_orientation = true;  // unusable orientation and no usable accelerometer
    s.orientation.coeffs() << nan, 0, 0, 1;
    s.linear_acceleration.x() = inf;
    expect(s, pad::ImuAddResult::kRejectedNonFinite), ++expect_non_finite, ++expect_unusable;
    s = b;
    s.has_orientation = true;
    s.orientation.coeffs().setZero();  // zero quaternion, falls back to an implausible filter sample
    s.angular_velocity *= 1000.0;
    if (s.angular_velocity.norm() <= 35.0) s.angular_velocity = Eigen::Vector3d(36, 0, 0);
    expect(s, pad::ImuAddResult::kRejectedImplausible), ++expect_implausible, ++expect_unusable;
    s = b;
    s.stamp_s = clean[i].stamp_s;  // duplicate stamp
    expect(s, pad::ImuAddResult::kRejectedOutOfOrder), ++expect_out_of_order;
    s = b;
    s.stamp_s = clean[i].stamp_s - 0.5;  // late
    expect(s, pad::ImuAddResult::kRejectedOutOfOrder), ++expect_out_of_order;
    EXPECT_EQ(est.status().consecutive_out_of_order, 2u);
  }
  ASSERT_GT(expect_non_finite, 0);
  const pad::ImuGravityStatus st = est.status();
  EXPECT_EQ(st.rejected_non_finite, static_cast<uint64_t>(expect_non_finite));
  EXPECT_EQ(st.rejected_implausible, static_cast<uint64_t>(expect_implausible));
  EXPECT_EQ(st.rejected_out_of_order, static_cast<uint64_t>(expect_out_of_order));
  EXPECT_EQ(st.orientation_unusable, static_cast<uint64_t>(expect_unusable));
  EXPECT_EQ(st.accepted, clean.size());
  EXPECT_EQ(st.consecutive_out_of_order, 0u);  // the last sample was clean
  EXPECT_EQ(st.reinitialisations, 0u);
  // The estimate is bit-for-bit the clean run's.
  for (double t = 0.0; t <= 4.5; t += 0.0123) {
    Eigen::Vector3d g1, g2;
    ASSERT_TRUE(ref.gravityAt(t, &g1, nullptr));
    ASSERT_TRUE(est.gravityAt(t, &g2, nullptr));
    EXPECT_EQ(g1, g2) << t;
  }
}

// An unusable orientation with a good accelerometer falls back to the filter.
TEST(ImuGravityEstimator, UnusableOrientationFallsBackToFilter) {
  const CameraRig rig = stillRig(0.0, 90 * kDeg, 0.0);
  pad::ImuMeasurement s = trueSample(rig.trajectory(), 0.0);
  s.has_orientation = true;
  s.orientation = Eigen::Quaterniond(0.5, 0.0, 0.0, 0.0);  // |q| = 0.5
  pad::ImuGravityEstimator est;
  est.setCameraFromImu(rig.R_camera_imu);
  EXPECT_EQ(est.add(s), pad::ImuAddResult::kInitialised);
  s.stamp_s = 0.005;
  EXPECT_EQ(est.add(s), pad::ImuAddResult::kAcceptedFilter);
  EXPECT_EQ(est.status().orientation_unusable, 2u);
  EXPECT_EQ(est.status().used_orientation, 0u);
  Eigen::Vector3d g;
  ASSERT_TRUE(est.gravityAt(0.005, &g, nullptr));
  EXPECT_LT((g - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

// (f) queries.
TEST(ImuGravityEstimator, QueriesBeforeFirstSampleFail) {
  pad::ImuGravityEstimator est;
  Eigen::Vector3d g(7, 7, 7);
  double age = 7;
  pad::ImuQueryResult why = pad::ImuQueryResult::kOk;
  EXPECT_FALSE(est.gravityAt(1.0, &g, &age, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kNoData);
  EXPECT_EQ(g, Eigen::Vector3d(7, 7, 7));  // untouched
  EXPECT_EQ(age, 7.0);
  EXPECT_FALSE(est.latestGravityImu(&g));
  pad::CameraPose pose;
  EXPECT_FALSE(est.poseAt(1.0, 1.0, &pose, &age, &why));
  EXPECT_FALSE(est.status().initialised);

  pad::ImuMeasurement s;
  s.stamp_s = 10.0;
  s.linear_acceleration = Eigen::Vector3d(0, 0, kG);
  est.add(s);
  EXPECT_FALSE(est.gravityAt(9.999, &g, &age, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kBeforeFirstSample);
  EXPECT_FALSE(est.gravityAt(std::numeric_limits<double>::quiet_NaN(), &g, &age, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kNonFiniteStamp);
  ASSERT_TRUE(est.gravityAt(10.0, &g, &age, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kOk);
  EXPECT_EQ(g, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(age, 0.0);
  for (auto r : {pad::ImuQueryResult::kOk, pad::ImuQueryResult::kNoData,
                 pad::ImuQueryResult::kBeforeFirstSample, pad::ImuQueryResult::kExpired,
                 pad::ImuQueryResult::kInGap, pad::ImuQueryResult::kNonFiniteStamp}) {
    EXPECT_GT(std::string(pad::describe(r)).size(), 1u);
  }
  for (auto r : {pad::ImuAddResult::kAcceptedOrientation, pad::ImuAddResult::kAcceptedFilter,
                 pad::ImuAddResult::kInitialised, pad::ImuAddResult::kReinitialised,
                 pad::ImuAddResult::kRejectedNonFinite, pad::ImuAddResult::kRejectedImplausible,
                 pad::ImuAddResult::kRejectedOutOfOrder}) {
    EXPECT_GT(std::string(pad::describe(r)).size(), 1u);
  }
}

TEST(ImuGravityEstimator, InterpolationAndAge) {
  // Two orientation samples 0.1 s apart, the second turned 20 deg about an axis perpendicular to g.
  pad::ImuGravityEstimator est;
  pad::ImuMeasurement s;
  s.has_orientation = true;
  s.stamp_s = 10.0;
  s.orientation = Eigen::Quaterniond::Identity();  // g_imu = (0, 0, -1)
  ASSERT_EQ(est.add(s), pad::ImuAddResult::kInitialised);
  s.stamp_s = 10.1;
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitX()));
  ASSERT_EQ(est.add(s), pad::ImuAddResult::kAcceptedOrientation);
  const Eigen::Vector3d g1 = s.orientation.conjugate() * Eigen::Vector3d(0, 0, -1);

  Eigen::Vector3d g;
  double age = -1;
  ASSERT_TRUE(est.gravityAt(10.025, &g, &age));
  EXPECT_EQ(age, 0.0);
  // Slerp: a quarter of the way is 5 deg from the first state, on the great circle.
  const Eigen::Vector3d expected =
      Eigen::AngleAxisd(-5 * kDeg, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT((g - expected).norm(), 1e-12);
  EXPECT_NEAR(angleDeg(g, g1), 15.0, 1e-9);

  // After the newest: the newest, with its age.
  ASSERT_TRUE(est.gravityAt(10.6, &g, &age));
  EXPECT_NEAR(age, 0.5, 1e-12);
  EXPECT_LT((g - g1).norm(), 1e-15);
  ASSERT_TRUE(est.gravityAt(10.1, &g, &age));
  EXPECT_EQ(age, 0.0);
  Eigen::Vector3d latest;
  ASSERT_TRUE(est.latestGravityImu(&latest));
  EXPECT_LT((latest - g1).norm(), 1e-15);
}

TEST(ImuGravityEstimator, HistoryExpires) {
  pad::ImuGravityEstimatorParams p;
  p.history_s = 1.0;
  pad::ImuGravityEstimator est(p);
  const auto samples = simulate(stillRig(0, 80 * kDeg, 0).trajectory(), 0.0, 3.0, SimOptions());
  feed(&est, samples);
  const pad::ImuGravityStatus st = est.status();
  EXPECT_DOUBLE_EQ(st.newest_stamp, 3.0);
  EXPECT_GE(st.oldest_kept_stamp, 3.0 - 1.0 - 1e-9);
  EXPECT_LE(st.oldest_kept_stamp, 3.0 - 1.0 + 0.005 + 1e-9);
  EXPECT_NEAR(static_cast<double>(st.history_size), 201.0, 1.0);
  pad::ImuQueryResult why;
  Eigen::Vector3d g;
  EXPECT_FALSE(est.gravityAt(1.5, &g, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kExpired);
  EXPECT_TRUE(est.gravityAt(2.05, &g, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kOk);
  EXPECT_FALSE(est.gravityAt(-1.0, &g, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kBeforeFirstSample);
}

// (g) re-initialisation after a long gap.
TEST(ImuGravityEstimator, ReinitialisesAfterLongGap) {
  const CameraRig a = stillRig(0.0, 60 * kDeg, 10 * kDeg);
  const CameraRig b = stillRig(0.0, 110 * kDeg, -15 * kDeg);
  pad::ImuGravityEstimator est;  // max_gap_s = 0.5
  est.setCameraFromImu(a.R_camera_imu);
  feed(&est, simulate(a.trajectory(), 0.0, 2.0, SimOptions()));
  const auto after = simulate(b.trajectory(), 3.0, 4.0, SimOptions());
  EXPECT_EQ(est.add(after[0]), pad::ImuAddResult::kReinitialised);
  Eigen::Vector3d g;
  ASSERT_TRUE(est.gravityAt(3.0, &g, nullptr));
  EXPECT_LT((g - b.trueGravityCamera(3.0)).norm(), 1e-12);  // restarted from that sample alone
  for (size_t i = 1; i < after.size(); ++i) {
    ASSERT_EQ(est.add(after[i]), pad::ImuAddResult::kAcceptedFilter);
  }
  ASSERT_TRUE(est.gravityAt(4.0, &g, nullptr));
  EXPECT_LT((g - b.trueGravityCamera(4.0)).norm(), 1e-12);
  pad::ImuQueryResult why;
  EXPECT_FALSE(est.gravityAt(2.5, &g, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kInGap);
  ASSERT_TRUE(est.gravityAt(1.999, &g, nullptr, &why));
  EXPECT_LT((g - a.trueGravityCamera(1.999)).norm(), 1e-12);
  const pad::ImuGravityStatus st = est.status();
  EXPECT_EQ(st.reinitialisations, 1u);
  EXPECT_EQ(st.segment_start_stamp, 3.0);
  EXPECT_EQ(st.first_stamp, 0.0);

  // The orientation path restarts after a gap too.
  pad::ImuMeasurement with_q = simulate(a.trajectory(), 5.0, 5.0, SimOptions())[0];
  with_q.has_orientation = true;
  EXPECT_EQ(est.add(with_q), pad::ImuAddResult::kReinitialised);
  EXPECT_EQ(est.status().reinitialisations, 2u);
  EXPECT_FALSE(est.gravityAt(4.5, &g, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kInGap);
  ASSERT_TRUE(est.gravityAt(5.0, &g, nullptr));
  EXPECT_LT((g - a.trueGravityCamera(5.0)).norm(), 1e-12);

  // A gap shorter than max_gap_s is bridged: the filter keeps the old tilt and only starts to move.
  pad::ImuGravityEstimator bridged;
  bridged.setCameraFromImu(a.R_camera_imu);
  feed(&bridged, simulate(a.trajectory(), 0.0, 2.0, SimOptions()));
  EXPECT_EQ(bridged.add(simulate(b.trajectory(), 2.3, 2.3, SimOptions())[0]),
            pad::ImuAddResult::kAcceptedFilter);
  ASSERT_TRUE(bridged.gravityAt(2.3, &g, nullptr));
  EXPECT_LT(angleDeg(g, a.trueGravityCamera(2.3)), 20.0);
  EXPECT_GT(angleDeg(g, b.trueGravityCamera(2.3)), 40.0);
  EXPECT_EQ(bridged.status().reinitialisations, 0u);
}

TEST(ImuGravityEstimator, ResetForgetsEstimateKeepsCounters) {
  const CameraRig rig = stillRig(0.0, 90 * kDeg, 0.0);
  pad::ImuGravityEstimator est;
  feed(&est, simulate(rig.trajectory(), 100.0, 101.0, SimOptions()));
  pad::ImuMeasurement late = trueSample(rig.trajectory(), 5.0);  // the clock jumped back (bag loop)
  EXPECT_EQ(est.add(late), pad::ImuAddResult::kRejectedOutOfOrder);
  EXPECT_EQ(est.status().consecutive_out_of_order, 1u);
  est.reset();
  EXPECT_FALSE(est.status().initialised);
  EXPECT_EQ(est.status().rejected_out_of_order, 1u);
  pad::ImuQueryResult why;
  EXPECT_FALSE(est.gravityAt(100.5, nullptr, nullptr, &why));
  EXPECT_EQ(why, pad::ImuQueryResult::kNoData);
  EXPECT_EQ(est.add(late), pad::ImuAddResult::kInitialised);
  EXPECT_EQ(est.status().first_stamp, 5.0);
}

// (h) a gyro bias is bounded by the accelerometer correction: steady error ~ |b_perp| * tau.
TEST(ImuGravityEstimator, GyroBiasGivesBoundedSteadyError) {
  const CameraRig rig = stillRig(0.4, 75 * kDeg, 5 * kDeg);
  SimOptions o;
  o.gyro_bias = Eigen::Vector3d(0.01, -0.006, 0.004);  // rad/s, |b| = 0.0123
  const auto samples = simulate(rig.trajectory(), 0.0, 60.0, o);
  pad::ImuGravityEstimatorParams keep_all;
  keep_all.history_s = 100.0;
  pad::ImuGravityEstimator est(keep_all);
  est.setCameraFromImu(rig.R_camera_imu);
  feed(&est, samples);
  const Eigen::Vector3d g_imu =
      rig.trajectory().R_world_imu(0.0).transpose() * Eigen::Vector3d(0, 0, -1);
  const double b_perp = (o.gyro_bias - o.gyro_bias.dot(g_imu) * g_imu).norm();
  const double predicted_deg = std::atan(b_perp * est.params().time_constant_s) / kDeg;
  Eigen::Vector3d g30, g60;
  ASSERT_TRUE(est.gravityAt(30.0, &g30, nullptr));
  ASSERT_TRUE(est.gravityAt(60.0, &g60, nullptr));
  const double e30 = angleDeg(g30, rig.trueGravityCamera(30.0));
  const double e60 = angleDeg(g60, rig.trueGravityCamera(60.0));
  // Measured: b_perp = 0.0123 rad/s, steady error 1.056 deg at 30 s and at 60 s; the prediction
  // atan(b_perp tau) is 1.058 deg (0.86 deg per 0.01 rad/s at tau = 1.5 s). Bounds: within 5 % of the
  // prediction, 30 s and 60 s equal to 0.01 deg, below 1.2 deg.
  RecordProperty("steady_error_deg", std::to_string(e60));
  EXPECT_NEAR(e60, predicted_deg, 0.05 * predicted_deg);
  EXPECT_NEAR(e30, e60, 0.01);  // steady: not growing
  EXPECT_LT(e60, 1.2);

  // A gyro-only integration of the same data drifts without bound (0.0123 rad/s * 60 s = 42 deg).
  pad::ImuGravityEstimatorParams gyro_only = keep_all;
  gyro_only.time_constant_s = 1e9;
  pad::ImuGravityEstimator drift(gyro_only);
  drift.setCameraFromImu(rig.R_camera_imu);
  // The running-mean start would still pull towards the accelerometer: begin from an orientation.
  pad::ImuMeasurement first = samples[0];
  first.has_orientation = true;
  drift.add(first);
  for (size_t i = 1; i < samples.size(); ++i) drift.add(samples[i]);
  ASSERT_TRUE(drift.gravityAt(60.0, &g60, nullptr));
  EXPECT_GT(angleDeg(g60, rig.trueGravityCamera(60.0)), 20.0);
}

// The soft magnitude gate: a jolt with a large specific force barely moves the estimate.
TEST(ImuGravityEstimator, MagnitudeGateDampsJolts) {
  CameraRig rig = stillRig(0.0, 85 * kDeg, 0.0);
  // 0.3 s jolt: 5 m/s^2 sideways and 4 m/s^2 up (|a| = 14.7 m/s^2, apparent tilt 20 deg).
  rig.accel_world = [](double t) {
    return (t >= 5.0 && t < 5.3) ? Eigen::Vector3d(0, 5, 4) : Eigen::Vector3d(0, 0, 0);
  };
  const auto samples = simulate(rig.trajectory(), 0.0, 6.0, SimOptions());
  pad::ImuGravityEstimator gated;
  pad::ImuGravityEstimatorParams p;
  p.accel_gate_sigma = std::numeric_limits<double>::infinity();
  pad::ImuGravityEstimator ungated(p);
  gated.setCameraFromImu(rig.R_camera_imu);
  ungated.setCameraFromImu(rig.R_camera_imu);
  feed(&gated, samples);
  feed(&ungated, samples);
  Eigen::Vector3d g1, g2;
  ASSERT_TRUE(gated.gravityAt(5.3, &g1, nullptr));
  ASSERT_TRUE(ungated.gravityAt(5.3, &g2, nullptr));
  const double e_gated = angleDeg(g1, rig.trueGravityCamera(5.3));
  const double e_ungated = angleDeg(g2, rig.trueGravityCamera(5.3));
  // Measured: gated 0.0000 deg (weight exp(-0.5 (4.9 / 0.5)^2) ~ 1e-21), ungated 3.60 deg.
  EXPECT_LT(e_gated, 0.01);
  EXPECT_GT(e_ungated, 2.0);
  EXPECT_GT(gated.status().last_accel_weight, 0.99);  // back to normal after the jolt
}

// Configuration errors throw InputError naming the parameter.
TEST(ImuGravityEstimator, InvalidParametersThrow) {
  using P = pad::ImuGravityEstimatorParams;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::pair<const char*, std::function<void(P&)>>> bad = {
      {"time_constant_s", [](P& p) { p.time_constant_s = 0.0; }},
      {"time_constant_s", [&](P& p) { p.time_constant_s = inf; }},
      {"gravity", [](P& p) { p.gravity = -9.8; }},
      {"accel_gate_sigma", [&](P& p) { p.accel_gate_sigma = nan; }},
      {"accel_gate_sigma", [](P& p) { p.accel_gate_sigma = 0.0; }},
      {"history_s", [](P& p) { p.history_s = 0.0; }},
      {"max_gap_s", [](P& p) { p.max_gap_s = -1.0; }},
      {"max_specific_force", [&](P& p) { p.max_specific_force = nan; }},
      {"max_angular_velocity", [](P& p) { p.max_angular_velocity = 0.0; }},
      {"min_specific_force", [](P& p) { p.min_specific_force = -1.0; }},
      {"min_specific_force", [](P& p) { p.min_specific_force = 40.0; }},
  };
  for (const auto& [name, mutate] : bad) {
    P p;
    mutate(p);
    try {
      pad::ImuGravityEstimator est(p);
      ADD_FAILURE() << "no throw for " << name;
    } catch (const pad::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(P().validate());
}

TEST(ImuGravityEstimator, InvalidMountingRotationThrows) {
  pad::ImuGravityEstimator est;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(est.setCameraFromImu(Eigen::Quaterniond(nan, 0, 0, 0)), pad::InputError);
  EXPECT_THROW(est.setCameraFromImu(Eigen::Quaterniond(0, 0, 0, 0)), pad::InputError);
  EXPECT_THROW(est.setCameraFromImu(Eigen::Quaterniond(2, 0, 0, 0)), pad::InputError);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_THROW(est.setCameraFromImu(reflection), pad::InputError);
  EXPECT_THROW(est.setCameraFromImu(Eigen::Matrix3d(2.0 * Eigen::Matrix3d::Identity())),
               pad::InputError);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 1) = nan;
  EXPECT_THROW(est.setCameraFromImu(m), pad::InputError);
  // A slightly non-unit quaternion is accepted and normalised.
  est.setCameraFromImu(Eigen::Quaterniond(1.05, 0, 0, 0));
  EXPECT_NEAR(est.cameraFromImu().norm(), 1.0, 1e-15);
  // The failed calls left the previous rotation in place.
  EXPECT_TRUE(est.cameraFromImu().toRotationMatrix().isApprox(Eigen::Matrix3d::Identity(), 1e-15));
}
