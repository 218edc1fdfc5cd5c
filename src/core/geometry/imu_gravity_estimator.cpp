#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {

// After an orientation sample the state is as good as the orientation source: the filter must not
// treat the next accelerometer samples as the start of a running mean.
constexpr std::uint64_t kSettled = std::numeric_limits<std::uint64_t>::max() / 2;

constexpr double kCos30Deg = 0.8660254037844387;

// Turns unit vector a towards unit vector b by the fraction `frac` of the angle between them (a slerp
// on the sphere). Exact for any angle, unlike a normalised lerp, which would make the correction gain
// depend on how far the accelerometer is from the estimate.
Eigen::Vector3d rotateTowards(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double frac) {
  const Eigen::Vector3d axis = a.cross(b);
  const double s = axis.norm();
  const double c = a.dot(b);
  const double angle = std::atan2(s, c);
  if (angle < 1e-12) return (a + frac * (b - a)).normalized();
  Eigen::Vector3d unit_axis;
  if (s > 1e-12) {
    unit_axis = axis / s;
  } else {
    // a and b (nearly) opposite: any axis perpendicular to a turns a onto b.
    unit_axis = a.unitOrthogonal();
  }
  return (Eigen::AngleAxisd(frac * angle, unit_axis) * a).normalized();
}

// Soft magnitude gate; sigma = infinity gives dev = 0 and weight 1.
double gateWeight(const ImuGravityEstimatorParams& p, double a_norm) {
  const double dev = (a_norm - p.gravity) / p.accel_gate_sigma;
  return std::exp(-0.5 * dev * dev);
}

bool finite3(const Eigen::Vector3d& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

void requirePositive(const char* name, double v, bool allow_infinity) {
  if (!(v > 0.0) || (!allow_infinity && !std::isfinite(v))) {
    std::ostringstream s;
    s << "IMU gravity estimator parameter " << name << " = " << v << " must be a positive"
      << (allow_infinity ? "" : " finite") << " number";
    throw InputError(s.str());
  }
}

}  // namespace

void ImuGravityEstimatorParams::validate() const {
  requirePositive("time_constant_s", time_constant_s, false);
  requirePositive("gravity", gravity, false);
  requirePositive("accel_gate_sigma", accel_gate_sigma, true);
  requirePositive("history_s", history_s, false);
  requirePositive("max_gap_s", max_gap_s, false);
  requirePositive("max_specific_force", max_specific_force, false);
  requirePositive("max_angular_velocity", max_angular_velocity, false);
  if (!(min_specific_force >= 0.0) || !(min_specific_force < max_specific_force)) {
    std::ostringstream s;
    s << "IMU gravity estimator parameter min_specific_force = " << min_specific_force
      << " must be >= 0 and below max_specific_force = " << max_specific_force;
    throw InputError(s.str());
  }
}

const char* describe(ImuAddResult r) {
  switch (r) {
    case ImuAddResult::kAcceptedOrientation: return "accepted: orientation used";
    case ImuAddResult::kAcceptedFilter: return "accepted: complementary filter";
    case ImuAddResult::kInitialised: return "accepted: estimate initialised";
    case ImuAddResult::kReinitialised: return "accepted: estimate re-initialised after a gap";
    case ImuAddResult::kRejectedNonFinite:
      return "rejected: non-finite stamp, angular velocity or linear acceleration";
    case ImuAddResult::kRejectedImplausible:
      return "rejected: implausible |linear acceleration| or |angular velocity|";
    case ImuAddResult::kRejectedOutOfOrder:
      return "rejected: stamp not after the newest accepted sample";
  }
  return "unknown";
}

const char* describe(ImuQueryResult r) {
  switch (r) {
    case ImuQueryResult::kOk: return "ok";
    case ImuQueryResult::kNoData: return "no IMU sample accepted yet";
    case ImuQueryResult::kBeforeFirstSample: return "stamp before the first IMU sample";
    case ImuQueryResult::kExpired: return "stamp older than the IMU history kept";
    case ImuQueryResult::kInGap: return "stamp inside a gap in the IMU data";
    case ImuQueryResult::kNonFiniteStamp: return "non-finite stamp";
  }
  return "unknown";
}

ImuGravityEstimator::ImuGravityEstimator(const ImuGravityEstimatorParams& params)
    : params_(params) {
  params_.validate();
}

void ImuGravityEstimator::setCameraFromImu(const Eigen::Quaterniond& q_camera_imu) {
  const Eigen::Vector4d c = q_camera_imu.coeffs();
  const double n = c.norm();
  if (!c.allFinite() || !(n >= 0.9 && n <= 1.1)) {
    std::ostringstream s;
    s << "camera <- imu quaternion (x, y, z, w) = (" << c.transpose()
      << ") must be finite with unit length (|q| = " << n
      << "); check the tf between the camera optical frame and the IMU frame";
    throw InputError(s.str());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  R_camera_imu_ = q_camera_imu.normalized().toRotationMatrix();
}

void ImuGravityEstimator::setCameraFromImu(const Eigen::Matrix3d& R_camera_imu) {
  const double orth = (R_camera_imu.transpose() * R_camera_imu - Eigen::Matrix3d::Identity())
                          .cwiseAbs()
                          .maxCoeff();
  if (!R_camera_imu.allFinite() || !(orth < 1e-6) || !(R_camera_imu.determinant() > 0.0)) {
    std::ostringstream s;
    s << "camera <- imu matrix must be a finite rotation (orthonormal to 1e-6, det +1); got max "
         "|R^T R - I| = "
      << orth << ", det = " << R_camera_imu.determinant()
      << "; check the tf between the camera optical frame and the IMU frame";
    throw InputError(s.str());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  R_camera_imu_ = Eigen::Quaterniond(R_camera_imu).normalized().toRotationMatrix();
}

Eigen::Quaterniond ImuGravityEstimator::cameraFromImu() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return Eigen::Quaterniond(R_camera_imu_);
}

void ImuGravityEstimator::initialiseLocked(double stamp, const Eigen::Vector3d& g_imu, bool first) {
  if (first) {
    status_.initialised = true;
    status_.first_stamp = stamp;
  } else {
    ++status_.reinitialisations;
  }
  status_.segment_start_stamp = stamp;
  g_imu_ = g_imu;
  samples_since_init_ = 0;
  pushLocked(stamp, g_imu, true);
}

void ImuGravityEstimator::pushLocked(double stamp, const Eigen::Vector3d& g_imu, bool segment_start) {
  history_.push_back(State{stamp, g_imu, segment_start});
  const double oldest_allowed = stamp - params_.history_s;
  while (history_.size() > 1 && history_.front().stamp < oldest_allowed) history_.pop_front();
  status_.newest_stamp = stamp;
  status_.oldest_kept_stamp = history_.front().stamp;
  status_.history_size = history_.size();
  ++status_.accepted;
  status_.consecutive_out_of_order = 0;
}

ImuAddResult ImuGravityEstimator::add(const ImuMeasurement& sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!std::isfinite(sample.stamp_s)) {
    ++status_.rejected_non_finite;
    return ImuAddResult::kRejectedNonFinite;
  }
  if (status_.initialised && !(sample.stamp_s > status_.newest_stamp)) {
    ++status_.rejected_out_of_order;
    ++status_.consecutive_out_of_order;
    return ImuAddResult::kRejectedOutOfOrder;
  }

  const Eigen::Vector3d& w = sample.angular_velocity;
  const bool w_finite = finite3(w);
  const bool w_plausible = w_finite && w.norm() <= params_.max_angular_velocity;
  const bool gap = status_.initialised && sample.stamp_s - status_.newest_stamp > params_.max_gap_s;

  // --- Orientation path: the IMU (or its driver's filter) already knows the tilt.
  if (sample.has_orientation) {
    const Eigen::Vector4d c = sample.orientation.coeffs();
    const double n = c.norm();
    if (c.allFinite() && n >= 0.9 && n <= 1.1) {
      const Eigen::Quaterniond q_world_imu = sample.orientation.normalized();
      const Eigen::Vector3d g = q_world_imu.conjugate() * Eigen::Vector3d(0.0, 0.0, -1.0);
      // Cross-check with the accelerometer where it is trustworthy: a driver whose orientation is in a
      // z-down (NED) world gives g pointing up, which would flip the pitch unnoticed.
      const Eigen::Vector3d& a = sample.linear_acceleration;
      if (finite3(a) && a.norm() >= params_.min_specific_force) {
        if (gateWeight(params_, a.norm()) > 0.5 && g.dot(-a.normalized()) < kCos30Deg) {
          ++status_.orientation_disagrees;
        }
      }
      ImuAddResult result = ImuAddResult::kAcceptedOrientation;
      if (!status_.initialised) {
        initialiseLocked(sample.stamp_s, g, true);
        result = ImuAddResult::kInitialised;
      } else if (gap) {
        initialiseLocked(sample.stamp_s, g, false);
        result = ImuAddResult::kReinitialised;
      } else {
        g_imu_ = g;
        pushLocked(sample.stamp_s, g, false);
      }
      samples_since_init_ = kSettled;
      // Keep the rate for the next filter step only if it is usable; the orientation needs none.
      have_last_w_ = w_plausible;
      if (w_plausible) last_w_ = w;
      ++status_.used_orientation;
      return result;
    }
    ++status_.orientation_unusable;
  }

  // --- Filter path.
  const Eigen::Vector3d& a = sample.linear_acceleration;
  if (!w_finite || !finite3(a)) {
    ++status_.rejected_non_finite;
    return ImuAddResult::kRejectedNonFinite;
  }
  const double a_norm = a.norm();
  if (!w_plausible || a_norm < params_.min_specific_force || a_norm > params_.max_specific_force) {
    ++status_.rejected_implausible;
    return ImuAddResult::kRejectedImplausible;
  }

  // Specific force points up at rest, gravity points down.
  const Eigen::Vector3d g_meas = -a / a_norm;
  const double weight = gateWeight(params_, a_norm);
  status_.last_accel_weight = weight;

  ImuAddResult result = ImuAddResult::kAcceptedFilter;
  if (!status_.initialised || gap) {
    const bool first = !status_.initialised;
    initialiseLocked(sample.stamp_s, g_meas, first);
    result = first ? ImuAddResult::kInitialised : ImuAddResult::kReinitialised;
  } else {
    const double dt = sample.stamp_s - status_.newest_stamp;
    // Predict: trapezoidal mean rate over the step, applied as one exact rotation.
    const Eigen::Vector3d w_avg = have_last_w_ ? Eigen::Vector3d(0.5 * (last_w_ + w)) : w;
    const double angle = w_avg.norm() * dt;
    if (angle > 0.0) {
      g_imu_ = (Eigen::AngleAxisd(-angle, w_avg.normalized()) * g_imu_).normalized();
    }
    // Correct towards the accelerometer.
    ++samples_since_init_;
    const double alpha_steady = -std::expm1(-dt / params_.time_constant_s);
    const double alpha_mean = 1.0 / static_cast<double>(samples_since_init_ + 1);
    const double alpha = weight * std::max(alpha_steady, alpha_mean);
    g_imu_ = rotateTowards(g_imu_, g_meas, alpha);
    pushLocked(sample.stamp_s, g_imu_, false);
  }
  last_w_ = w;
  have_last_w_ = true;
  return result;
}

bool ImuGravityEstimator::queryImuLocked(double stamp, Eigen::Vector3d* g_imu, double* age,
                                         ImuQueryResult* why) const {
  auto fail = [why](ImuQueryResult r) {
    if (why) *why = r;
    return false;
  };
  if (!std::isfinite(stamp)) return fail(ImuQueryResult::kNonFiniteStamp);
  if (history_.empty()) return fail(ImuQueryResult::kNoData);
  if (stamp < status_.first_stamp) return fail(ImuQueryResult::kBeforeFirstSample);
  if (stamp < history_.front().stamp) return fail(ImuQueryResult::kExpired);

  const State& newest = history_.back();
  if (stamp >= newest.stamp) {
    *g_imu = newest.g_imu;
    *age = stamp - newest.stamp;
  } else {
    // First state strictly after the stamp; the one before it is at or before the stamp.
    const auto next = std::upper_bound(
        history_.begin(), history_.end(), stamp,
        [](double t, const State& s) { return t < s.stamp; });
    const State& prev = *(next - 1);
    if (stamp == prev.stamp) {
      *g_imu = prev.g_imu;
    } else {
      if (next->segment_start) return fail(ImuQueryResult::kInGap);
      const double frac = (stamp - prev.stamp) / (next->stamp - prev.stamp);
      *g_imu = rotateTowards(prev.g_imu, next->g_imu, frac);
    }
    *age = 0.0;
  }
  if (why) *why = ImuQueryResult::kOk;
  return true;
}

bool ImuGravityEstimator::gravityAt(double stamp, Eigen::Vector3d* g_camera, double* age,
                                    ImuQueryResult* why) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Eigen::Vector3d g_imu;
  double a = 0.0;
  if (!queryImuLocked(stamp, &g_imu, &a, why)) return false;
  if (g_camera) *g_camera = (R_camera_imu_ * g_imu).normalized();
  if (age) *age = a;
  return true;
}

bool ImuGravityEstimator::poseAt(double stamp, double height, CameraPose* pose, double* age,
                                 ImuQueryResult* why) const {
  Eigen::Vector3d g;
  double a = 0.0;
  if (!gravityAt(stamp, &g, &a, why)) return false;
  if (pose) *pose = poseFromGravity(g, height);
  if (age) *age = a;
  return true;
}

bool ImuGravityEstimator::latestGravityImu(Eigen::Vector3d* g_imu) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!status_.initialised || history_.empty()) return false;
  if (g_imu) *g_imu = g_imu_;
  return true;
}

ImuGravityStatus ImuGravityEstimator::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

void ImuGravityEstimator::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  history_.clear();
  g_imu_ = Eigen::Vector3d(0.0, 0.0, -1.0);
  have_last_w_ = false;
  samples_since_init_ = 0;
  status_.initialised = false;
  status_.first_stamp = status_.newest_stamp = status_.oldest_kept_stamp = 0.0;
  status_.segment_start_stamp = 0.0;
  status_.history_size = 0;
  status_.last_accel_weight = 0.0;
  status_.consecutive_out_of_order = 0;
}

}  // namespace pose_aware_depth
