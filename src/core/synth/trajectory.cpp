#include "pose_aware_depth/core/synth/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_rng.h"
#include "wheeled_base_motion.h"

namespace pose_aware_depth {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
constexpr double kDeg = M_PI / 180.0;

double wrapPi(double a) {
  a = std::atan2(std::sin(a), std::cos(a));
  return a <= -M_PI ? M_PI : a;
}

void requireParam(bool ok, const std::string& what) {
  if (!ok) throw InputError("trajectory parameters: " + what);
}

void validate(const TrajectoryParams& p) {
  auto fin = [](double v) { return std::isfinite(v); };
  requireParam(fin(p.duration_s) && p.duration_s > 0.0, "duration_s must be > 0");
  requireParam(fin(p.speed_mps) && p.speed_mps > 0.0, "speed_mps must be > 0");
  requireParam(fin(p.knot_interval_s) && p.knot_interval_s > 0.0, "knot_interval_s must be > 0");
  requireParam(p.duration_s / p.knot_interval_s <= 1e6, "duration_s / knot_interval_s must be <= 1e6");
  requireParam(fin(p.turn_sd_rad) && p.turn_sd_rad >= 0.0, "turn_sd_rad must be >= 0");
  requireParam(fin(p.stop_probability) && p.stop_probability >= 0.0 && p.stop_probability <= 1.0,
               "stop_probability must be in [0, 1]");
  requireParam(p.stop_knots >= 0 && p.stop_knots <= 100, "stop_knots must be in [0, 100]");
  requireParam(fin(p.clearance_m) && p.clearance_m >= 0.0, "clearance_m must be >= 0");
  requireParam(fin(p.path_margin_m) && p.path_margin_m > 0.0, "path_margin_m must be > 0");
  requireParam(fin(p.height_mean_m) && fin(p.height_sd_m) && p.height_sd_m >= 0.0,
               "height_mean_m must be finite and height_sd_m >= 0");
  requireParam(fin(p.height_min_m) && fin(p.height_max_m) && p.height_min_m <= p.height_max_m &&
                   p.height_min_m > 0.0,
               "need 0 < height_min_m <= height_max_m");
  requireParam(fin(p.look_sd_rad) && p.look_sd_rad >= 0.0, "look_sd_rad must be >= 0");
  requireParam(fin(p.pitch_mean_rad) && fin(p.pitch_sd_rad) && p.pitch_sd_rad >= 0.0,
               "pitch_mean_rad must be finite and pitch_sd_rad >= 0");
  requireParam(fin(p.pitch_min_rad) && fin(p.pitch_max_rad) && p.pitch_min_rad >= 0.0 &&
                   p.pitch_min_rad <= p.pitch_max_rad && p.pitch_max_rad <= M_PI,
               "need 0 <= pitch_min_rad <= pitch_max_rad <= pi");
  requireParam(fin(p.roll_mean_rad) && fin(p.roll_sd_rad) && p.roll_sd_rad >= 0.0,
               "roll_mean_rad must be finite and roll_sd_rad >= 0");
  requireParam(fin(p.roll_max_abs_rad) && p.roll_max_abs_rad >= 0.0 && p.roll_max_abs_rad < M_PI,
               "roll_max_abs_rad must be in [0, pi)");
  requireParam(fin(p.bob_amplitude_m) && p.bob_amplitude_m >= 0.0 && fin(p.bob_hz) && p.bob_hz > 0.0,
               "bob_amplitude_m must be >= 0 and bob_hz > 0");
  requireParam(fin(p.sway_roll_rad) && fin(p.sway_pitch_rad) && p.sway_roll_rad >= 0.0 &&
                   p.sway_pitch_rad >= 0.0 && fin(p.sway_hz) && p.sway_hz > 0.0,
               "sway amplitudes must be >= 0 and sway_hz > 0");
  // The sway is added to the clamped spline values: keep the sum a valid pitch and roll.
  requireParam(p.pitch_min_rad - p.sway_pitch_rad >= 0.0 && p.pitch_max_rad + p.sway_pitch_rad <= M_PI,
               "pitch_min_rad - sway_pitch_rad and pitch_max_rad + sway_pitch_rad must stay in [0, pi]");
  requireParam(p.roll_max_abs_rad + p.sway_roll_rad < M_PI, "roll_max_abs_rad + sway_roll_rad must be < pi");
}

// Uniform cubic B-spline basis at local parameter u in [0, 1]: value, d/du, d2/du2.
void basis(double u, double b[4], double d1[4], double d2[4]) {
  const double v = 1.0 - u, u2 = u * u, u3 = u2 * u;
  b[0] = v * v * v / 6.0;
  b[1] = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0;
  b[2] = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0;
  b[3] = u3 / 6.0;
  d1[0] = -0.5 * v * v;
  d1[1] = 0.5 * (3.0 * u2 - 4.0 * u);
  d1[2] = 0.5 * (-3.0 * u2 + 2.0 * u + 1.0);
  d1[3] = 0.5 * u2;
  d2[0] = v;
  d2[1] = 3.0 * u - 2.0;
  d2[2] = -3.0 * u + 1.0;
  d2[3] = u;
}

struct Waypoint {
  Eigen::Vector3d p;
  double heading = 0.0;  // unwrapped direction of the outgoing step
  int stop_multiplicity = 1;
  bool tripled = false;
  int multiplicity() const { return std::max(stop_multiplicity, tripled ? 3 : 1); }
};

// Every point of the segment keeps `clearance` when samples spaced <= spacing keep
// clearance + spacing / 2 (the distance to the nearest surface is 1-Lipschitz).
bool segmentFree(const Scene& scene, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                 double clearance, double spacing) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / n);
    if (!isCameraPositionFree(scene, p, clearance + 0.5 * spacing)) return false;
  }
  return true;
}

}  // namespace

TrajectoryParams trajectoryParamsForPreset(const std::string& preset) {
  TrajectoryParams p;
  if (preset == "interiornet") return p;  // the defaults: walking, level, little roll
  if (preset == "scannet") {
    p.speed_mps = 0.6;
    p.stop_probability = 0.15;
    p.height_mean_m = 1.4;
    p.height_sd_m = 0.1;
    p.height_min_m = 1.05;
    p.height_max_m = 1.75;
    p.look_sd_rad = 0.7;
    p.pitch_mean_rad = 75 * kDeg;
    p.pitch_sd_rad = 10 * kDeg;
    p.pitch_min_rad = 40 * kDeg;
    p.pitch_max_rad = 105 * kDeg;
    p.roll_sd_rad = 5 * kDeg;
    p.roll_max_abs_rad = 15 * kDeg;
    p.bob_amplitude_m = 0.015;
    p.sway_roll_rad = 1.5 * kDeg;
    p.sway_pitch_rad = 1.0 * kDeg;
    return p;
  }
  if (preset == "uniform") {
    p.pitch_mean_rad = 90 * kDeg;
    p.pitch_sd_rad = 25 * kDeg;
    p.pitch_min_rad = 30 * kDeg;
    p.pitch_max_rad = 150 * kDeg;
    p.roll_sd_rad = 15 * kDeg;
    p.roll_max_abs_rad = 30 * kDeg;
    p.height_mean_m = 1.3;
    p.height_sd_m = 0.4;
    p.height_min_m = 0.5;
    p.height_max_m = 2.1;
    return p;
  }
  if (preset == "robot") {
    p.wheeled_base.enabled = true;  // WheeledBaseParams' defaults: a small ground robot, level camera
    p.stop_probability = 0.3;       // per run; the base stands still at every turn as well
    return p;
  }
  throw InputError("unknown trajectory preset '" + preset + "': use interiornet, scannet, uniform or robot");
}

PoseSample TrajectoryState::toPoseSample(std::int64_t id, int scene_id) const {
  PoseSample s;
  s.id = id;
  s.scene_id = scene_id;
  s.position = position;
  s.yaw = wrapPi(yaw);
  s.pitch = pitch;
  s.roll = roll;
  return s;
}

Eigen::Isometry3d TrajectoryState::worldFromCamera() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_world_cam;
  T.translation() = position;
  return T;
}

Trajectory::Trajectory(const Scene& scene, const TrajectoryParams& params, std::uint64_t seed) {
  validate(params);
  params_ = params;
  knot_ = params.knot_interval_s;
  duration_ = params.duration_s;
  if (params.wheeled_base.enabled) {
    wheeled_ = std::make_shared<const WheeledBaseMotion>(scene, params, seed);
    return;
  }
  const int segments = static_cast<int>(std::ceil(duration_ / knot_ - 1e-9));
  const int controls_needed = segments + 3;

  pose_detail::PoseRng rng(pose_detail::hashKey(seed, pose_detail::kStreamTrajectory, 0));
  for (double& ph : bob_phase_) ph = rng.uniform(0.0, 2.0 * M_PI);
  for (double& ph : sway_phase_) ph = rng.uniform(0.0, 2.0 * M_PI);

  const double ceiling = sceneCeilingHeight(scene);
  const Eigen::AlignedBox3d bounds = sceneFreeBounds(scene);
  const double margin = params.path_margin_m;
  // Waypoints and their segments keep clearance + margin + bob, so the tripled polyline plus the
  // vertical bob still passes the final check at clearance + margin.
  const double plan_clearance = params.clearance_m + margin + params.bob_amplitude_m * 1.35;
  const double z_lo = std::max(params.height_min_m, plan_clearance + margin);
  const double z_hi = std::min(params.height_max_m, ceiling - plan_clearance - margin);
  if (!(z_lo <= z_hi)) {
    std::ostringstream m;
    m << "trajectory: the heights [" << params.height_min_m << ", " << params.height_max_m
      << "] m do not fit scene " << scene.scene_id << " (ceiling " << ceiling
      << " m) with clearance " << params.clearance_m << " m";
    throw InputError(m.str());
  }
  auto drawHeight = [&]() {
    return std::min(z_hi, std::max(z_lo, rng.normal(params.height_mean_m, params.height_sd_m)));
  };
  const double step = params.speed_mps * knot_;

  // --- Random walk of waypoints -----------------------------------------------------------
  std::vector<Waypoint> wps;
  bool started = false;
  for (int start_try = 0; start_try < 50 && !started; ++start_try) {
    Eigen::Vector3d p0;
    bool found = false;
    for (int k = 0; k < 2000 && !found; ++k) {
      p0 = Eigen::Vector3d(rng.uniform(bounds.min().x(), bounds.max().x()),
                           rng.uniform(bounds.min().y(), bounds.max().y()), drawHeight());
      found = isCameraPositionFree(scene, p0, plan_clearance + margin);
    }
    if (!found) break;
    double heading = rng.uniform(-M_PI, M_PI);
    wps.clear();
    Waypoint w0;
    w0.p = p0;
    w0.heading = heading;
    wps.push_back(w0);
    // Control points so far; tripling later only adds more, so the curve keeps covering duration.
    int total = 0;
    bool stuck = false;
    while (total < controls_needed) {
      const Waypoint& cur = wps.back();
      const double z_next = drawHeight();
      bool moved = false;
      Eigen::Vector3d next;
      double next_heading = cur.heading;
      // Random turns first, then a fixed fan of turns, so that dead ends are rare.
      static const double fan[] = {0.5, -0.5, 1.0, -1.0, 1.6, -1.6, 2.2, -2.2};
      for (int k = 0; k < 8 + 8 && !moved; ++k) {
        const double turn = k < 8 ? rng.normal(0.0, params.turn_sd_rad) : fan[k - 8];
        const double h = cur.heading + turn;
        next = cur.p + Eigen::Vector3d(step * std::cos(h), step * std::sin(h), z_next - cur.p.z());
        if (segmentFree(scene, cur.p, next, plan_clearance, margin)) {
          moved = true;
          next_heading = h;
        }
      }
      if (!moved) {
        if (wps.size() < 2) {
          stuck = true;
          break;
        }
        // Dead end: walk back the way we came (that segment is known to be free).
        next = wps[wps.size() - 2].p;
        const Eigen::Vector3d d = next - cur.p;
        next_heading = cur.heading + wrapPi(std::atan2(d.y(), d.x()) - cur.heading);
      }
      wps.back().heading = next_heading;  // look where we are about to go
      Waypoint w;
      w.p = next;
      w.heading = next_heading;
      if (rng.uniform() < params.stop_probability) w.stop_multiplicity = 3 + params.stop_knots;
      total += wps.back().multiplicity();
      wps.push_back(w);
    }
    if (!stuck) started = true;
  }
  if (!started) {
    std::ostringstream m;
    m << "trajectory: no free start position with room to walk in scene " << scene.scene_id
      << " (clearance " << params.clearance_m << " m); lower the clearance";
    throw InputError(m.str());
  }

  // Per-control orientation noise, keyed by (waypoint, copy) so tripling does not reshuffle it.
  auto orientationControl = [&](size_t wi, int copy) {
    pose_detail::PoseRng r(pose_detail::hashKey(seed, pose_detail::kStreamTrajectory, wi + 1,
                                                static_cast<std::uint64_t>(copy)));
    Eigen::Vector3d ypr;
    ypr[0] = wps[wi].heading + r.normal(0.0, params.look_sd_rad);
    ypr[1] = std::min(params.pitch_max_rad,
                      std::max(params.pitch_min_rad, r.normal(params.pitch_mean_rad, params.pitch_sd_rad)));
    ypr[2] = std::min(params.roll_max_abs_rad,
                      std::max(-params.roll_max_abs_rad, r.normal(params.roll_mean_rad, params.roll_sd_rad)));
    return ypr;
  };

  // --- Build, check, triple where needed -----------------------------------------------------
  std::vector<int> control_waypoint;
  auto build = [&]() {
    controls_.clear();
    control_waypoint.clear();
    for (size_t i = 0; i < wps.size(); ++i) {
      const int m = wps[i].multiplicity();
      for (int c = 0; c < m; ++c) {
        Vec6 v;
        v.head<3>() = wps[i].p;
        v.tail<3>() = orientationControl(i, c);
        controls_.push_back(v);
        control_waypoint.push_back(static_cast<int>(i));
      }
    }
  };
  const double check_clearance = params.clearance_m + margin;
  for (int iteration = 0;; ++iteration) {
    build();
    if (static_cast<int>(controls_.size()) < controls_needed) {
      throw std::logic_error("trajectory: too few control points for the duration");
    }
    std::vector<int> bad_waypoints;
    const double dt = 0.005;
    const int n = static_cast<int>(std::ceil(duration_ / dt));
    Eigen::Vector3d prev = at(0.0).position;
    auto checkAt = [&](double t) {
      const TrajectoryState s = at(t);
      if (!isCameraPositionFree(scene, s.position, check_clearance)) {
        const int seg = std::min(static_cast<int>(controls_.size()) - 4, static_cast<int>(t / knot_));
        for (int c = seg; c < seg + 4; ++c) bad_waypoints.push_back(control_waypoint[static_cast<size_t>(c)]);
      }
      return s.position;
    };
    checkAt(0.0);
    for (int k = 1; k <= n; ++k) {
      const double t1 = std::min(duration_, k * dt), t0 = std::min(duration_, (k - 1) * dt);
      const Eigen::Vector3d p1 = at(t1).position;
      // Keep the arc-length spacing of the samples below 2 * margin.
      const int sub = std::max(1, static_cast<int>(std::ceil((p1 - prev).norm() / (2.0 * margin))));
      for (int j = 1; j <= sub; ++j) checkAt(t0 + (t1 - t0) * j / sub);
      prev = p1;
    }
    if (bad_waypoints.empty()) break;
    bool changed = false;
    for (int wi : bad_waypoints) {
      if (!wps[static_cast<size_t>(wi)].tripled) {
        wps[static_cast<size_t>(wi)].tripled = true;
        ++tripled_;
        changed = true;
      }
    }
    if (!changed) {
      std::ostringstream m;
      m << "trajectory: could not keep the path free in scene " << scene.scene_id
        << " even along the straight polyline (the scene's distance function is not 1-Lipschitz?)";
      throw InputError(m.str());
    }
  }
}

Trajectory Trajectory::stationary(const Eigen::Vector3d& position, double yaw, double pitch, double roll,
                                  double duration_s) {
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || !position.allFinite() || !std::isfinite(yaw) ||
      !std::isfinite(pitch) || !std::isfinite(roll)) {
    throw InputError("stationary trajectory: position, angles and a duration > 0 must be finite");
  }
  Trajectory t;
  t.params_ = TrajectoryParams();
  t.params_.bob_amplitude_m = 0.0;
  t.params_.sway_pitch_rad = 0.0;
  t.params_.sway_roll_rad = 0.0;
  t.knot_ = duration_s;
  t.duration_ = duration_s;
  Vec6 v;
  v << position, yaw, pitch, roll;
  t.controls_.assign(4, v);
  return t;
}

TrajectoryState Trajectory::at(double t) const {
  if (!std::isfinite(t) || t < 0.0 || t > duration_ * (1.0 + 1e-12)) {
    std::ostringstream m;
    m << "trajectory time " << t << " s is outside [0, " << duration_ << "] s";
    throw InputError(m.str());
  }
  if (wheeled_) return wheeled_->at(std::min(t, duration_));
  const int last_seg = static_cast<int>(controls_.size()) - 4;
  int seg = static_cast<int>(std::floor(t / knot_));
  seg = std::max(0, std::min(seg, last_seg));
  const double u = t / knot_ - seg;
  double b[4], d1[4], d2[4];
  basis(u, b, d1, d2);
  Vec6 v = Vec6::Zero(), dv = Vec6::Zero(), ddv = Vec6::Zero();
  for (int k = 0; k < 4; ++k) {
    // Offsets relative to the first control keep constant segments exactly constant.
    const Vec6& c = controls_[static_cast<size_t>(seg + k)];
    const Vec6 offset = c - controls_[static_cast<size_t>(seg)];
    v += b[k] * offset;
    dv += d1[k] * offset;   // the d1 and d2 weights sum to 0, so this equals sum d1[k] * c
    ddv += d2[k] * offset;
  }
  v += controls_[static_cast<size_t>(seg)];
  dv /= knot_;
  ddv /= knot_ * knot_;

  // Hand-held additions (sinusoids: exact derivatives).
  const TrajectoryParams& p = params_;
  if (p.bob_amplitude_m > 0.0) {
    const double w1 = 2.0 * M_PI * p.bob_hz, w2 = 0.5 * w1, a1 = p.bob_amplitude_m, a2 = 0.35 * a1;
    const double x1 = w1 * t + bob_phase_[0], x2 = w2 * t + bob_phase_[1];
    v[2] += a1 * std::sin(x1) + a2 * std::sin(x2);
    dv[2] += a1 * w1 * std::cos(x1) + a2 * w2 * std::cos(x2);
    ddv[2] += -a1 * w1 * w1 * std::sin(x1) - a2 * w2 * w2 * std::sin(x2);
  }
  if (p.sway_roll_rad > 0.0 || p.sway_pitch_rad > 0.0) {
    const double wr = 2.0 * M_PI * p.sway_hz, wp = 0.77 * wr;
    const double xr = wr * t + sway_phase_[0], xp = wp * t + sway_phase_[1];
    v[5] += p.sway_roll_rad * std::sin(xr);
    dv[5] += p.sway_roll_rad * wr * std::cos(xr);
    ddv[5] += -p.sway_roll_rad * wr * wr * std::sin(xr);
    v[4] += p.sway_pitch_rad * std::sin(xp);
    dv[4] += p.sway_pitch_rad * wp * std::cos(xp);
    ddv[4] += -p.sway_pitch_rad * wp * wp * std::sin(xp);
  }

  TrajectoryState s;
  s.t = t;
  s.position = v.head<3>();
  s.velocity = dv.head<3>();
  s.acceleration = ddv.head<3>();
  s.yaw = v[3];
  s.pitch = v[4];
  s.roll = v[5];
  s.euler_rate = dv.tail<3>();
  s.euler_accel = ddv.tail<3>();
  s.R_world_cam = worldFromCameraRotation(s.yaw, s.pitch, s.roll);

  // R = Rz(yaw) R0(pitch) Rz(roll): dR/dyaw = [e_z]x R, dR/dpitch = [a]x R with a = Rz(yaw) (0,-1,0)
  // (the camera's x axis before roll), dR/droll = [c]x R with c = R e_z (the optical axis).
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d a(std::sin(s.yaw), -std::cos(s.yaw), 0.0);
  const Eigen::Vector3d c = s.R_world_cam.col(2);
  const double yd = s.euler_rate[0], pd = s.euler_rate[1], rd = s.euler_rate[2];
  const Eigen::Vector3d w_world = yd * ez + pd * a + rd * c;
  const Eigen::Vector3d alpha_world = s.euler_accel[0] * ez + s.euler_accel[1] * a +
                                      pd * yd * ez.cross(a) + s.euler_accel[2] * c +
                                      rd * w_world.cross(c);
  s.angular_velocity_cam = s.R_world_cam.transpose() * w_world;
  // d/dt (R^T w) = R^T alpha - [w_cam]x R^T w = R^T alpha (the second term is w_cam x w_cam = 0).
  s.angular_acceleration_cam = s.R_world_cam.transpose() * alpha_world;
  return s;
}

double Trajectory::minimumClearance(const Scene& scene, double dt_s) const {
  if (!(dt_s > 0.0)) throw InputError("minimumClearance: dt_s must be > 0");
  double best = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(std::ceil(duration_ / dt_s));
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(duration_, k * dt_s);
    const Eigen::Vector3d p = at(t).position;
    best = std::min(best, wheeled_ ? distanceToNearestObstacle(scene, p) : distanceToNearestSurface(scene, p));
  }
  return best;
}

}  // namespace pose_aware_depth
