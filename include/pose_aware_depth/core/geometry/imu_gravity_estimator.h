#pragma once
// Gravity direction from an IMU, for the camera pose prior (pitch and roll; CONVENTIONS.md, "Where g
// and h come from"). ROS-free: the ROS layer converts each sensor_msgs/Imu into an ImuMeasurement and
// takes the camera <- imu rotation from tf; the rosbag evaluator does the same offline.
//
// Frames and units
//   IMU frame:    the frame of the Imu message (its header.frame_id). Angular velocity in rad/s and
//                 specific force ("linear_acceleration", REP 145) in m/s^2, both in this frame. At rest
//                 the specific force points UP (+9.81 along the up axis): it is acceleration minus the
//                 gravitational acceleration, f = p'' - (0, 0, -9.81) expressed in the IMU frame.
//   World frame:  gravity-aligned, z up (REP 103/145; what imu_filter_madgwick publishes). Its yaw is
//                 arbitrary: yaw is unobservable from an IMU without a magnetometer and plays no part
//                 in the pose prior, so only the gravity direction is estimated.
//   Camera frame: the ROS optical frame (x right, y down, z forward). R_camera_imu rotates IMU-frame
//                 vectors into it (from tf; usually static, but settable at any time).
//   Output:       g = unit gravity ("down") vector in the camera optical frame, as camera_pose.h uses it.
//   Stamps:       seconds (double), e.g. header.stamp.toSec(); any epoch, consistently.
//
// Method
//   A sample with a usable orientation (R_world_imu) gives g_imu = R_world_imu^T (0, 0, -1) directly.
//   Otherwise a gyro-aided complementary filter on the gravity direction in the IMU frame:
//     predict  g_imu <- Exp(-w_avg dt) g_imu, the exact rotation over dt with w_avg the mean of the
//              previous and the current angular velocity (g is fixed in the world, the body turns by
//              Exp(w dt), so g seen from the body turns by the inverse);
//     correct  rotate g_imu towards -a/|a| by the fraction alpha = weight * max(1 - exp(-dt / tau),
//              1 / (n + 1)) of the angle between them, n = samples since the (re)initialisation.
//   The 1 / (n + 1) term makes the first tau of samples a (gyro-compensated) running mean of the
//   accelerometer directions instead of trusting the very first sample for a whole time constant.
//   weight = exp(-0.5 ((|a| - gravity) / accel_gate_sigma)^2) softly reduces the accelerometer's say
//   when |a| departs from g. It cannot reject sideways motion (1.5 m/s^2 sideways tilts -a/|a| by
//   ~8.7 deg but changes |a| by ~1 %): the time constant tau, i.e. trusting the gyro over short
//   periods, is what suppresses that. A gyro bias b (component perpendicular to g) gives a steady
//   error of about |b_perp| * tau rad; see the tests for measured figures.
//
// Bad sensor samples never throw: add() returns why a sample was rejected and status() counts it.
// Configuration errors (parameters, the camera <- imu rotation) throw InputError.
// Thread-safe: every public method locks an internal mutex (an IMU callback may add while an image
// callback queries).
#include <cstdint>
#include <deque>
#include <mutex>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

/// One IMU reading, the plain content of a sensor_msgs/Imu. (imu_simulation.h's ImuSample is the
/// simulator's output, with the true orientation always set; copy its fields into this to feed it.)
struct ImuMeasurement {
  double stamp_s = 0.0;                                          ///< s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();    ///< rad/s, IMU frame
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero(); ///< specific force, m/s^2, IMU frame
  /// Orientation of the IMU frame in a gravity-aligned z-up world (R_world_imu), used only when
  /// has_orientation is true. Eigen's constructor order is (w, x, y, z); geometry_msgs stores x, y, z, w.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  /// The ROS wrapper sets this from orientation_covariance[0] != -1 (REP 145: -1 means "no orientation").
  bool has_orientation = false;
};

struct ImuGravityEstimatorParams {
  /// Time constant tau (s) of the accelerometer correction: per sample the estimate moves the fraction
  /// 1 - exp(-dt / tau) of the way to the accelerometer's direction (at full weight). Longer = less
  /// sensitive to motion accelerations, more sensitive to gyro bias (steady error ~ |b_perp| tau).
  double time_constant_s = 1.5;
  /// Nominal gravity magnitude (m/s^2) that the magnitude gate compares |a| with.
  double gravity = 9.80665;
  /// Width (m/s^2) of the soft magnitude gate: weight = exp(-0.5 ((|a| - gravity) / sigma)^2).
  /// Infinity disables the gate (weight 1).
  double accel_gate_sigma = 0.5;
  /// Filtered states kept for gravityAt(), seconds back from the newest sample.
  double history_s = 5.0;
  /// A step longer than this (s) between accepted samples re-initialises the filter from the new
  /// sample; queries inside such a gap fail (kInGap).
  double max_gap_s = 0.5;
  /// Plausibility bounds of the filter path. Below min_specific_force the accelerometer has no usable
  /// direction (free fall, or a driver that leaves linear_acceleration at zero).
  double min_specific_force = 1.0;    ///< m/s^2
  double max_specific_force = 30.0;   ///< m/s^2
  double max_angular_velocity = 35.0; ///< rad/s

  /// Throws InputError naming the bad parameter.
  void validate() const;
};

/// What add() did with a sample. kInitialised and kReinitialised come from either path (the sample's
/// orientation if usable, else its accelerometer direction).
enum class ImuAddResult {
  kAcceptedOrientation,  ///< the sample's orientation set the estimate
  kAcceptedFilter,       ///< the complementary filter used the gyro and accelerometer
  kInitialised,          ///< first sample (or first after reset) initialised the estimate
  kReinitialised,        ///< accepted after a gap longer than max_gap_s: estimate restarted from it
  kRejectedNonFinite,    ///< non-finite stamp, or (without a usable orientation) non-finite angular
                         ///< velocity or specific force
  kRejectedImplausible,  ///< without a usable orientation: |a| or |w| outside the plausibility bounds
  kRejectedOutOfOrder,   ///< stamp not strictly after the newest accepted sample
};

/// Why gravityAt() succeeded or failed.
enum class ImuQueryResult {
  kOk,                  ///< interpolated inside the history, or the newest state (see age)
  kNoData,              ///< no sample accepted yet (or since reset())
  kBeforeFirstSample,   ///< stamp earlier than the first accepted sample
  kExpired,             ///< stamp earlier than the oldest state still kept (history_s)
  kInGap,               ///< stamp inside a gap longer than max_gap_s (the filter restarted after it)
  kNonFiniteStamp,
};

/// A short English phrase for logs, e.g. "rejected: stamp not after the newest accepted sample".
const char* describe(ImuAddResult r);
const char* describe(ImuQueryResult r);

struct ImuGravityStatus {
  bool initialised = false;
  double first_stamp = 0.0;          ///< s, first accepted sample since construction / reset()
  double newest_stamp = 0.0;         ///< s, newest accepted sample
  double oldest_kept_stamp = 0.0;    ///< s, oldest state in the history
  double segment_start_stamp = 0.0;  ///< s, last (re)initialisation: the estimate settles over ~tau
  std::size_t history_size = 0;
  double last_accel_weight = 0.0;    ///< magnitude-gate weight of the last filter-path sample, [0, 1]

  std::uint64_t accepted = 0;               ///< all accepted samples (either path, (re)starts included)
  std::uint64_t used_orientation = 0;       ///< accepted through their orientation
  std::uint64_t rejected_non_finite = 0;
  std::uint64_t rejected_implausible = 0;
  std::uint64_t rejected_out_of_order = 0;
  std::uint64_t consecutive_out_of_order = 0;  ///< since the last accepted sample: a clock jump backwards
                                               ///< shows as a growing run; the caller may reset()
  std::uint64_t orientation_unusable = 0;   ///< flagged orientation that was non-finite or not unit
                                            ///< length (|q| outside [0.9, 1.1]); the filter was used
  std::uint64_t orientation_disagrees = 0;  ///< orientation samples whose gravity is > 30 deg from the
                                            ///< accelerometer's while |a| is near g (gate weight > 0.5):
                                            ///< a world frame that is not z up (NED?) or a bad tf/frame_id
  std::uint64_t reinitialisations = 0;      ///< restarts after gaps (not counting the first start)
};

class ImuGravityEstimator {
 public:
  /// Throws InputError on invalid parameters. R_camera_imu defaults to identity.
  explicit ImuGravityEstimator(const ImuGravityEstimatorParams& params = ImuGravityEstimatorParams());

  /// Rotation camera_optical <- imu (rotation part of tf's camera <- imu transform). May be changed at
  /// any time; it applies to every later query, including ones for stamps already in the history
  /// (the history is kept in the IMU frame). Throws InputError when non-finite or not a rotation
  /// (|q| outside [0.9, 1.1], which is then normalised; a matrix must be orthonormal with det +1 to 1e-6).
  void setCameraFromImu(const Eigen::Quaterniond& q_camera_imu);
  void setCameraFromImu(const Eigen::Matrix3d& R_camera_imu);
  Eigen::Quaterniond cameraFromImu() const;

  /// Feeds one sample (stamps strictly increasing). Never throws on bad sensor data.
  ImuAddResult add(const ImuMeasurement& sample);

  /// Unit gravity in the camera optical frame at `stamp` (s). Inside the history: interpolated (slerp)
  /// between the neighbouring filtered states, age = 0. After the newest sample: the newest state, with
  /// age = stamp - newest stamp (s; the caller decides what is too old). Returns false (outputs left
  /// untouched) before the first sample, before the oldest kept state, inside a gap, or when nothing
  /// was accepted; `why` (optional) says which. g_camera and age may be null.
  bool gravityAt(double stamp, Eigen::Vector3d* g_camera, double* age,
                 ImuQueryResult* why = nullptr) const;

  /// The pose prior at `stamp`: pitch and roll from gravityAt(), the given height (m, from tf or a
  /// parameter; the IMU cannot observe it). Same return value and failure cases as gravityAt().
  bool poseAt(double stamp, double height, CameraPose* pose, double* age,
              ImuQueryResult* why = nullptr) const;

  /// Unit gravity of the newest state in the IMU frame (false when not initialised).
  bool latestGravityImu(Eigen::Vector3d* g_imu) const;

  ImuGravityStatus status() const;
  const ImuGravityEstimatorParams& params() const { return params_; }

  /// Forgets the estimate and the history (e.g. after the clock jumped backwards); keeps the counters
  /// and the camera <- imu rotation.
  void reset();

 private:
  struct State {
    double stamp;
    Eigen::Vector3d g_imu;  // unit
    bool segment_start;     // first state after (re)initialisation
  };

  void initialiseLocked(double stamp, const Eigen::Vector3d& g_imu, bool first);
  void pushLocked(double stamp, const Eigen::Vector3d& g_imu, bool segment_start);
  bool queryImuLocked(double stamp, Eigen::Vector3d* g_imu, double* age, ImuQueryResult* why) const;

  const ImuGravityEstimatorParams params_;
  mutable std::mutex mutex_;
  Eigen::Matrix3d R_camera_imu_ = Eigen::Matrix3d::Identity();

  std::deque<State> history_;
  Eigen::Vector3d g_imu_ = Eigen::Vector3d(0.0, 0.0, -1.0);  // current estimate, unit
  Eigen::Vector3d last_w_ = Eigen::Vector3d::Zero();
  bool have_last_w_ = false;
  std::uint64_t samples_since_init_ = 0;
  ImuGravityStatus status_;
};

}  // namespace pose_aware_depth
