#pragma once
// Smooth, plausible camera trajectories through a generated room, for sequence bags, the IMU
// simulation and the nodelet tests (issue 3).
//
// World frame: z up, floor z = 0, metres (scene.h). Camera frame: optical (x right, y down,
// z forward). Orientation R_world_cam(t) = worldFromCameraRotation(yaw(t), pitch(t), roll(t))
// (camera_pose.h), so the pitch and roll of a state are exactly the CONVENTIONS.md prior.
//
// Construction (deterministic per seed):
//  - waypoints: a random walk of step step_m (= speed * knot interval) from a random free start;
//    each step turns by a normal angle (turn_sd) and only takes straight segments that keep
//    clearance_m + path_margin (plus the bob amplitude) from every surface; at a dead end it turns
//    round (the segment it came along is free). With probability stop_probability the walker
//    stops for stop_knots knot intervals (still looking around).
//  - position: a uniform cubic B-spline in time through those control points (C2: continuous
//    acceleration, piecewise-linear in time), plus for the hand-held style a vertical bob (two
//    sinusoids). Speeds come out near speed_mps (about 0.5 to 1 m/s by default).
//  - orientation: yaw, pitch and roll are uniform cubic B-splines on the same knots (C2) whose
//    control values are the walking direction plus a look-around offset (yaw) and the preset's
//    pitch / roll plus noise, plus sinusoidal hand-held sway for roll and pitch.
//  - freedom: the finished curve is sampled at arc-length steps of at most 2 * path_margin and
//    every sample must satisfy isCameraPositionFree(scene, p, clearance_m + path_margin); since the
//    distance to the nearest surface is 1-Lipschitz, every point of the path then keeps at least
//    clearance_m. Where a sample fails, the waypoints around it are tripled, which pulls the
//    spline onto the (verified) straight polyline there; this repeats until the whole curve
//    passes (all tripled = the polyline itself, so it terminates).
//
// Derivatives are analytic: velocity and acceleration in the world frame, angular velocity and
// angular acceleration in the camera frame (omega_cam = vee(R^T dR/dt)).
//
// The wheeled-robot style (TrajectoryParams::wheeled_base, preset "robot") replaces the walk: a
// differential-drive base on the floor that drives straight runs, stops, and turns on the spot, with
// the camera rigidly mounted on it (WheeledBaseParams: height, pitch, roll, forward offset). See
// WheeledBaseParams for the motion and the guarantees.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/synth/pose_sample.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {

class WheeledBaseMotion;

/// A wheeled base carrying a rigidly mounted camera (the "robot" preset).
///
/// Base frame: REP 103 body axes (x forward, y left, z up), origin on the floor between the wheels.
/// The base yaw psi turns only while the base stands (turn on the spot); between turns it drives
/// straight runs along +x. Runs and turns follow a speed profile with smooth ramps (the speed rises
/// as a quintic smoothstep over accel-limited ramps, cruises, and falls the same way), so velocity
/// and acceleration are continuous; at random points the base stops for stop_min_s..stop_max_s.
/// The floor is uneven: the base pitches and rolls by sums of sinusoids of the distance its wheels
/// have rolled (runs plus track / 2 * |turn| on the spot), up to tilt_amplitude_rad in each axis, and
/// vibrates (vibration_rad in pitch and roll, vibration_m vertically) at short wavelengths of that
/// distance, so it vibrates only while it moves and holds its tilt while it stands.
///
/// The camera's optical frame sits in the base frame at (forward_m, 0, height_m) with the
/// orientation of a camera of pitch pitch_rad and roll roll_rad (CONVENTIONS.md; 90 deg = level) whose
/// yaw is the base's: R_world_cam = R_world_base(t) * worldFromCameraRotation(0, pitch, roll). So on a
/// level floor its pose prior is exactly (pitch, roll, height); on the uneven floor pitch and roll
/// stay within tilt + vibration of it, the height within height * (1 - cos(tilt)) + forward * tilt +
/// vibration_m.
///
/// Freedom: the base plans on the floor; every position it stands or drives on keeps the column
/// from z = 0.05 m to the camera's height clearance_m + forward_m + height * sin(tilt) + margin away
/// from every obstacle (distanceToNearestObstacle: the floor does not count), so the camera keeps
/// clearance_m from everything but the floor it rides over (minimumClearance measures that).
struct WheeledBaseParams {
  bool enabled = false;
  double height_m = 0.45;           ///< camera centre above the floor on a level floor, (0.05, 3)
  double pitch_rad = M_PI / 2.0;    ///< mount pitch, (0, pi); pi/2 = level
  double roll_rad = 0.0;            ///< mount roll, (-pi, pi]
  double forward_m = 0.1;           ///< camera ahead of the base's turning centre, m (>= 0)
  double speed_mps = 0.4;           ///< cruise speed of the runs
  double accel_mps2 = 0.4;          ///< peak acceleration of the speed ramps
  double turn_rate_rps = 0.8;       ///< peak yaw rate on the spot
  double turn_accel_rps2 = 1.2;     ///< peak yaw acceleration
  double run_min_m = 0.4;           ///< straight runs drawn in [run_min, run_max] (shorter where blocked)
  double run_max_m = 3.0;
  double turn_sd_rad = 1.2;         ///< sd of a turn on the spot (normal, at most pi either way)
  double stop_min_s = 1.0;          ///< a stop lasts uniform [stop_min, stop_max]
  double stop_max_s = 3.0;
  double track_m = 0.4;             ///< wheel track: the wheels roll track / 2 * |turn| on the spot
  double tilt_amplitude_rad = 0.025;   ///< base pitch and roll from the uneven floor, each (1.4 deg)
  double tilt_wavelength_m = 1.7;      ///< longest undulation (a second one at 0.37 of it)
  double vibration_rad = 0.0015;       ///< vibration of pitch and roll while rolling (0.09 deg)
  double vibration_m = 0.0008;         ///< vertical vibration while rolling
  double vibration_wavelength_m = 0.06;  ///< (a second component at 0.63 of it)
};

struct TrajectoryParams {
  double duration_s = 30.0;
  double speed_mps = 0.9;         ///< nominal walking speed between stops
  double knot_interval_s = 1.0;   ///< B-spline knot spacing; waypoint step = speed * interval
  double turn_sd_rad = 0.5;       ///< sd of the heading change per step
  double stop_probability = 0.1;  ///< per waypoint
  int stop_knots = 2;             ///< a stop lasts this many extra knot intervals
  double clearance_m = 0.3;       ///< camera keeps this distance from every surface
  double path_margin_m = 0.02;    ///< extra margin used by the sampled freedom check

  double height_mean_m = 1.45;    ///< camera height of the waypoints: normal, clamped
  double height_sd_m = 0.08;
  double height_min_m = 1.1;
  double height_max_m = 1.8;

  double look_sd_rad = 0.5;       ///< yaw offset from the walking direction (looking around)
  double pitch_mean_rad = 1.6057; ///< 92 deg
  double pitch_sd_rad = 0.07;
  double pitch_min_rad = 0.35;
  double pitch_max_rad = 2.8;
  double roll_mean_rad = 0.0;
  double roll_sd_rad = 0.02;
  double roll_max_abs_rad = 0.6;   ///< spline control values are clamped to the pitch / roll limits;
                                   ///< the sway below comes on top (validated to stay in range)

  /// Hand-held motion (0 = off): vertical bob (m) at the gait frequency and half of it, and
  /// roll / pitch sway (rad) at sway_hz.
  double bob_amplitude_m = 0.0;
  double bob_hz = 1.8;
  double sway_roll_rad = 0.0;
  double sway_pitch_rad = 0.0;
  double sway_hz = 0.4;

  /// Enabled: the wheeled-robot style replaces the walk; of the fields above only duration_s,
  /// clearance_m, path_margin_m and stop_probability (per run) apply.
  WheeledBaseParams wheeled_base;
};

/// Parameters resembling a pose preset (pose_presets.h): "interiornet" (walking, level camera,
/// little roll), "scannet" (hand-held: looking down ~75 deg, roll +-5 deg, bob and sway),
/// "uniform" (walking with wide pitch and roll), or "robot" (a wheeled base with the camera rigidly
/// mounted at 0.45 m, level: WheeledBaseParams' defaults). InputError for other names.
TrajectoryParams trajectoryParamsForPreset(const std::string& preset);

/// Full kinematic state at one time.
struct TrajectoryState {
  double t = 0.0;                                             ///< s since the start
  Eigen::Vector3d position = Eigen::Vector3d::Zero();         ///< camera centre, world, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();         ///< world, m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();     ///< world, m/s^2 (no gravity)
  double yaw = 0.0;    ///< rad, continuous (not wrapped), about world +z
  double pitch = 0.0;  ///< rad, CONVENTIONS.md
  double roll = 0.0;   ///< rad, CONVENTIONS.md
  Eigen::Vector3d euler_rate = Eigen::Vector3d::Zero();   ///< d/dt (yaw, pitch, roll), rad/s
  Eigen::Vector3d euler_accel = Eigen::Vector3d::Zero();  ///< d2/dt2 (yaw, pitch, roll), rad/s^2
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d angular_velocity_cam = Eigen::Vector3d::Zero();      ///< rad/s, camera frame
  Eigen::Vector3d angular_acceleration_cam = Eigen::Vector3d::Zero();  ///< rad/s^2, camera frame

  /// As a pose-pool row (yaw wrapped to (-pi, pi]).
  PoseSample toPoseSample(std::int64_t id, int scene_id) const;
  Eigen::Isometry3d worldFromCamera() const;
};

class Trajectory {
 public:
  /// Plans a trajectory through `scene`. InputError for bad params (non-positive duration, speed
  /// or interval, min > max, ...) or when no free start position exists.
  Trajectory(const Scene& scene, const TrajectoryParams& params, std::uint64_t seed);

  /// A camera standing still at `position` with constant yaw, pitch, roll (rad), for `duration_s`.
  static Trajectory stationary(const Eigen::Vector3d& position, double yaw, double pitch, double roll,
                               double duration_s);

  double duration() const { return duration_; }
  /// State at t in [0, duration()]; InputError outside (or for non-finite t).
  TrajectoryState at(double t) const;

  /// The minimum over the path of the distance to the nearest surface, sampled every `dt_s`
  /// (diagnostics and tests; needs the scene the trajectory was planned in). For a wheeled base the
  /// floor it rides over does not count (distanceToNearestObstacle).
  double minimumClearance(const Scene& scene, double dt_s = 0.01) const;
  bool wheeledBase() const { return wheeled_ != nullptr; }
  /// How many waypoints had to be tripled to keep the path free (diagnostics).
  int tripledWaypoints() const { return tripled_; }

 private:
  Trajectory() = default;
  // Control values per knot: x, y, z, yaw, pitch, roll.
  std::vector<Eigen::Matrix<double, 6, 1>> controls_;
  double knot_ = 1.0;
  double duration_ = 0.0;
  TrajectoryParams params_;
  double bob_phase_[2] = {0.0, 0.0};
  double sway_phase_[2] = {0.0, 0.0};
  int tripled_ = 0;
  std::shared_ptr<const WheeledBaseMotion> wheeled_;  ///< set: the robot style (wheeled_base_motion.h)
};

}  // namespace pose_aware_depth
