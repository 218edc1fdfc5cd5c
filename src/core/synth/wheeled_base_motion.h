#pragma once
// Private to trajectory.cpp: the wheeled-robot style of Trajectory (WheeledBaseParams in
// trajectory.h describes the motion, the mount and the freedom guarantee).
//
// The plan is a list of segments in time, each a stop, a turn on the spot or a straight run; runs
// and turns follow speedProfile() (zero speed and acceleration at both ends), so segments join with
// continuous velocity and acceleration. The base's tilt and vibration are functions of the distance
// its wheels have rolled, so they are constant while it stands.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"

namespace pose_aware_depth {

/// Throws InputError naming the field and its bounds (mount height outside (0.05, 3) m, pitch
/// outside (0, pi), non-positive speeds, ...).
void validateWheeledBaseParams(const WheeledBaseParams& params);

class WheeledBaseMotion {
 public:
  /// Plans `params.duration_s` of motion in `scene` (InputError when the mount does not fit under the
  /// ceiling or no free place for the base exists).
  WheeledBaseMotion(const Scene& scene, const TrajectoryParams& params, std::uint64_t seed);

  /// The camera's state at t in [0, duration] (the caller checks the range).
  TrajectoryState at(double t) const;

  enum class Kind { kStop, kTurn, kRun };
  struct Segment {
    Kind kind = Kind::kStop;
    double t0 = 0.0, duration = 0.0;
    Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< base origin on the floor, world x, y
    double yaw0 = 0.0;        ///< base yaw at the start (unwrapped)
    double wheel0 = 0.0;      ///< distance the wheels have rolled before the segment, m
    double amount = 0.0;      ///< run length (m) or |turn| (rad)
    double sign = 1.0;        ///< turn direction
    double peak = 0.0;        ///< peak speed (m/s or rad/s) of the profile
    double ramp_s = 0.0;      ///< each ramp's duration
  };
  const std::vector<Segment>& segments() const { return segments_; }

 private:
  struct Wave {  // sum of a_i sin(k_i x + p_i) and its first two derivatives in x
    double a[4] = {0, 0, 0, 0}, k[4] = {1, 1, 1, 1}, p[4] = {0, 0, 0, 0};
    void eval(double x, double* f, double* df, double* ddf) const;
  };

  std::vector<Segment> segments_;
  WheeledBaseParams mount_;
  Wave tilt_pitch_, tilt_roll_, lift_;  // base pitch, roll (rad) and vertical offset (m) vs wheel distance
};

}  // namespace pose_aware_depth
