#include "wheeled_base_motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_rng.h"

namespace pose_aware_depth {
namespace {

using Segment = WheeledBaseMotion::Segment;
using Kind = WheeledBaseMotion::Kind;

// Lowest point of the column that must stay clear around the base (bumpers and wheels reach down to
// the floor; obstacles lower than this, such as rugs, are driven over).
constexpr double kColumnBottomM = 0.05;
// Salt of the robot planner's random stream (distinct from the walk's draws of the same seed).
constexpr std::uint64_t kRobotStream = 0x526F626F74426173ull;

double wrapPi(double a) {
  a = std::atan2(std::sin(a), std::cos(a));
  return a <= -M_PI ? M_PI : a;
}

// Quintic smoothstep S(u) = 10u^3 - 15u^4 + 6u^5 (S' = S'' = 0 at u = 0 and 1), S' and the integral of S.
double smoothStep(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }
double smoothStepD(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }
double smoothStepI(double u) { return u * u * u * u * (2.5 + u * (-3.0 + u)); }

// A move of `amount` under a speed limit and an acceleration limit: the speed rises as peak * S(t /
// ramp), holds, and falls the same way. The peak acceleration is 1.875 peak / ramp (S' at u = 1/2).
void speedProfile(double amount, double vmax, double amax, Segment* g) {
  const double ramp_full = 1.875 * vmax / amax;
  g->amount = amount;
  if (amount >= vmax * ramp_full) {
    g->peak = vmax;
    g->ramp_s = ramp_full;
    g->duration = 2.0 * ramp_full + (amount - vmax * ramp_full) / vmax;
  } else {  // too short to reach vmax: amount = peak * ramp
    g->peak = std::sqrt(amount * amax / 1.875);
    g->ramp_s = 1.875 * g->peak / amax;
    g->duration = 2.0 * g->ramp_s;
  }
}

// Distance covered, speed and acceleration at tau (clamped to the segment) into a move.
void profileAt(const Segment& g, double tau, double* s, double* ds, double* dds) {
  const double v = g.peak, ta = g.ramp_s, T = g.duration;
  tau = std::min(T, std::max(0.0, tau));
  if (tau < ta) {
    const double u = tau / ta;
    *s = v * ta * smoothStepI(u);
    *ds = v * smoothStep(u);
    *dds = v * smoothStepD(u) / ta;
  } else if (tau <= T - ta) {
    *s = 0.5 * v * ta + v * (tau - ta);
    *ds = v;
    *dds = 0.0;
  } else {  // the mirror image of the rising ramp, by the time left
    const double u = (T - tau) / ta;
    *s = g.amount - v * ta * smoothStepI(u);
    *ds = v * smoothStep(u);
    *dds = -v * smoothStepD(u) / ta;
  }
}

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("wheeled base: " + what);
}

// The vertical column the base and its mast occupy, sampled at z spacing <= margin: its sampled
// distance to the nearest obstacle is within margin / 2 of the true minimum over the column.
struct Column {
  const Scene* scene = nullptr;
  double z_lo = 0.0, z_hi = 0.0;
  int n = 2;
  double distance(const Eigen::Vector2d& q) const {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n && best > 0.0; ++i) {
      const double z = z_lo + (z_hi - z_lo) * i / (n - 1);
      best = std::min(best, distanceToNearestObstacle(*scene, Eigen::Vector3d(q.x(), q.y(), z)));
    }
    return best;
  }
  // How far the base can drive from q along `dir` (unit) keeping the column `need` from every
  // obstacle, up to max_len: sphere tracing, each step as long as the distance to spare (the distance
  // is 1-Lipschitz), so every point up to the returned length keeps `need`. q itself must keep it.
  double freeRun(const Eigen::Vector2d& q, const Eigen::Vector2d& dir, double need, double max_len) const {
    double reach = distance(q) - need;
    if (reach < 0.0) return 0.0;
    for (int it = 0; it < 4000; ++it) {
      if (reach >= max_len) return max_len;
      const double spare = distance(q + reach * dir) - need;
      if (spare < 1e-3) return reach;
      reach += spare;
    }
    return std::min(reach, max_len);
  }
};

}  // namespace

void WheeledBaseMotion::Wave::eval(double x, double* f, double* df, double* ddf) const {
  *f = *df = *ddf = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double arg = k[i] * x + p[i];
    *f += a[i] * std::sin(arg);
    *df += a[i] * k[i] * std::cos(arg);
    *ddf -= a[i] * k[i] * k[i] * std::sin(arg);
  }
}

void validateWheeledBaseParams(const WheeledBaseParams& p) {
  auto fin = [](double v) { return std::isfinite(v); };
  {
    std::ostringstream m;
    m << "mount height " << p.height_m << " m is outside (0.05, 3) m";
    require(fin(p.height_m) && p.height_m > 0.05 && p.height_m < 3.0, m.str());
  }
  {
    std::ostringstream m;
    m << "mount pitch " << p.pitch_rad * 180.0 / M_PI << " deg is outside (0, 180) deg (90 = level)";
    require(fin(p.pitch_rad) && p.pitch_rad > 0.0 && p.pitch_rad < M_PI, m.str());
  }
  require(fin(p.roll_rad) && p.roll_rad > -M_PI && p.roll_rad <= M_PI, "mount roll must be in (-180, 180] deg");
  require(fin(p.forward_m) && p.forward_m >= 0.0 && p.forward_m <= 1.0, "forward_m must be in [0, 1] m");
  require(fin(p.speed_mps) && p.speed_mps > 0.0 && fin(p.accel_mps2) && p.accel_mps2 > 0.0,
          "speed_mps and accel_mps2 must be > 0");
  require(fin(p.turn_rate_rps) && p.turn_rate_rps > 0.0 && fin(p.turn_accel_rps2) && p.turn_accel_rps2 > 0.0,
          "turn_rate_rps and turn_accel_rps2 must be > 0");
  require(fin(p.run_min_m) && fin(p.run_max_m) && p.run_min_m > 0.0 && p.run_min_m <= p.run_max_m,
          "need 0 < run_min_m <= run_max_m");
  require(fin(p.turn_sd_rad) && p.turn_sd_rad >= 0.0, "turn_sd_rad must be >= 0");
  require(fin(p.stop_min_s) && fin(p.stop_max_s) && p.stop_min_s >= 0.0 && p.stop_min_s <= p.stop_max_s,
          "need 0 <= stop_min_s <= stop_max_s");
  require(fin(p.track_m) && p.track_m >= 0.0, "track_m must be >= 0");
  require(fin(p.tilt_amplitude_rad) && fin(p.vibration_rad) && p.tilt_amplitude_rad >= 0.0 && p.vibration_rad >= 0.0 &&
              p.tilt_amplitude_rad + p.vibration_rad <= 0.2,
          "tilt_amplitude_rad and vibration_rad must be >= 0 with a sum <= 0.2 rad");
  require(fin(p.vibration_m) && p.vibration_m >= 0.0 && p.vibration_m <= 0.05, "vibration_m must be in [0, 0.05] m");
  require(fin(p.tilt_wavelength_m) && p.tilt_wavelength_m > 0.0 && fin(p.vibration_wavelength_m) &&
              p.vibration_wavelength_m > 0.0,
          "tilt_wavelength_m and vibration_wavelength_m must be > 0");
}

WheeledBaseMotion::WheeledBaseMotion(const Scene& scene, const TrajectoryParams& params, std::uint64_t seed)
    : mount_(params.wheeled_base) {
  const WheeledBaseParams& w = mount_;
  validateWheeledBaseParams(w);
  pose_detail::PoseRng rng(pose_detail::hashKey(seed, pose_detail::kStreamTrajectory, kRobotStream));

  // The floor: two undulations and two vibration wavelengths in pitch and roll, one vibration in z.
  const double two_pi = 2.0 * M_PI;
  const double kt[2] = {two_pi / w.tilt_wavelength_m, two_pi / (0.37 * w.tilt_wavelength_m)};
  const double kv[2] = {two_pi / w.vibration_wavelength_m, two_pi / (0.63 * w.vibration_wavelength_m)};
  for (Wave* wave : {&tilt_pitch_, &tilt_roll_}) {
    const double amp[4] = {0.6 * w.tilt_amplitude_rad, 0.4 * w.tilt_amplitude_rad, 0.6 * w.vibration_rad,
                           0.4 * w.vibration_rad};
    for (int i = 0; i < 4; ++i) {
      wave->a[i] = amp[i];
      wave->k[i] = i < 2 ? kt[i] : kv[i - 2];
      wave->p[i] = rng.uniform(0.0, two_pi);
    }
  }
  for (int i = 0; i < 2; ++i) {
    lift_.a[i] = (i == 0 ? 0.6 : 0.4) * w.vibration_m;
    lift_.k[i] = kv[i];
    lift_.p[i] = rng.uniform(0.0, two_pi);
  }

  // Where the camera can be relative to the base origin: the tilt moves it by up to height * sin(tilt)
  // sideways (both axes at once: sqrt(2) of one) and the turns swing it round at forward_m.
  const double tilt = std::sqrt(2.0) * (w.tilt_amplitude_rad + w.vibration_rad);
  const double margin = params.path_margin_m;
  const double reach = w.forward_m + (w.height_m + w.vibration_m) * std::sin(tilt);
  const double plan_clearance = params.clearance_m + reach + margin;
  Column column;
  column.scene = &scene;
  column.z_hi = w.height_m + w.forward_m * std::sin(tilt) + w.vibration_m;
  column.z_lo = std::max(0.01, std::min(kColumnBottomM, w.height_m * std::cos(tilt) - w.forward_m * std::sin(tilt) -
                                                            w.vibration_m));
  column.n = std::max(2, static_cast<int>(std::ceil((column.z_hi - column.z_lo) / margin)) + 1);
  const double need = plan_clearance + 0.5 * margin;  // the column's z sampling
  const double ceiling = sceneCeilingHeight(scene);
  if (column.z_hi + need > ceiling) {
    std::ostringstream m;
    m << "a camera mounted at " << w.height_m << " m does not fit under the ceiling of scene " << scene.scene_id
      << " (" << ceiling << " m) with clearance " << params.clearance_m << " m: lower the mount or use another room";
    throw InputError(m.str());
  }

  const Eigen::AlignedBox3d bounds = sceneFreeBounds(scene);
  Eigen::Vector2d q;
  bool found = false;
  for (int k = 0; k < 4000 && !found; ++k) {
    q = Eigen::Vector2d(rng.uniform(bounds.min().x(), bounds.max().x()), rng.uniform(bounds.min().y(), bounds.max().y()));
    found = column.distance(q) >= need + 0.05;  // some room to turn and drive from
  }
  if (!found) {
    std::ostringstream m;
    m << "trajectory: no free place for a wheeled base with a " << w.height_m << " m mount in scene " << scene.scene_id
      << " (clearance " << params.clearance_m << " m); lower the clearance or use another room";
    throw InputError(m.str());
  }

  double yaw = rng.uniform(-M_PI, M_PI), wheel = 0.0, t = 0.0;
  auto push = [&](Segment g) {
    g.t0 = t;
    g.start = q;
    g.yaw0 = yaw;
    g.wheel0 = wheel;
    t += g.duration;
    if (g.kind == Kind::kRun) {
      q += g.amount * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
      wheel += g.amount;
    } else if (g.kind == Kind::kTurn) {
      yaw += g.sign * g.amount;
      wheel += 0.5 * w.track_m * g.amount;
    }
    segments_.push_back(g);
  };
  auto stop = [&](double seconds) {
    Segment g;
    g.kind = Kind::kStop;
    g.duration = seconds;
    push(g);
  };
  // Standing at the start, as a robot does before it sets off (an IMU filter settles meanwhile).
  stop(std::max(0.5, w.stop_min_s));
  static const double fan[] = {0.6, -0.6, 1.2, -1.2, 1.8, -1.8, 2.4, -2.4, 3.0, -3.0, M_PI};
  while (t < params.duration_s) {
    double turn = 0.0, len = -1.0;
    double best_turn = M_PI, best_len = -1.0;
    for (int k = 0; k < 8 + 11; ++k) {
      const double c = k < 8 ? std::max(-M_PI, std::min(M_PI, rng.normal(0.0, w.turn_sd_rad))) : fan[k - 8];
      const double h = yaw + c;
      const double free_len = column.freeRun(q, Eigen::Vector2d(std::cos(h), std::sin(h)), need, w.run_max_m);
      if (free_len > best_len) {
        best_len = free_len;
        best_turn = c;
      }
      if (free_len >= w.run_min_m) {
        turn = c;
        len = rng.uniform(w.run_min_m, free_len);
        break;
      }
    }
    if (len < 0.0) {  // boxed in: the longest way out there is
      turn = best_turn;
      len = best_len;
    }
    bool moved = false;
    if (std::fabs(turn) > 1e-3) {
      Segment g;
      g.kind = Kind::kTurn;
      g.sign = turn > 0.0 ? 1.0 : -1.0;
      speedProfile(std::fabs(turn), w.turn_rate_rps, w.turn_accel_rps2, &g);
      push(g);
      moved = true;
    }
    if (len >= 0.02) {
      Segment g;
      g.kind = Kind::kRun;
      speedProfile(len, w.speed_mps, w.accel_mps2, &g);
      push(g);
      moved = true;
    }
    if (!moved || rng.uniform() < params.stop_probability) {
      const double s = rng.uniform(w.stop_min_s, w.stop_max_s);
      stop(s > 0.0 ? s : 1.0);
    }
  }
}

TrajectoryState WheeledBaseMotion::at(double t) const {
  const WheeledBaseParams& w = mount_;
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double x, const Segment& g) { return x < g.t0; });
  const Segment& g = it == segments_.begin() ? segments_.front() : *(it - 1);

  // The base on the floor: position, yaw and rolled wheel distance, with first and second derivatives.
  Eigen::Vector2d xy = g.start, dxy = Eigen::Vector2d::Zero(), ddxy = Eigen::Vector2d::Zero();
  double yaw = g.yaw0, dyaw = 0.0, ddyaw = 0.0, wheel = g.wheel0, dwheel = 0.0, ddwheel = 0.0;
  if (g.kind != Kind::kStop) {
    double s, ds, dds;
    profileAt(g, t - g.t0, &s, &ds, &dds);
    if (g.kind == Kind::kRun) {
      const Eigen::Vector2d dir(std::cos(g.yaw0), std::sin(g.yaw0));
      xy += s * dir;
      dxy = ds * dir;
      ddxy = dds * dir;
      wheel += s;
      dwheel = ds;
      ddwheel = dds;
    } else {
      yaw += g.sign * s;
      dyaw = g.sign * ds;
      ddyaw = g.sign * dds;
      const double half = 0.5 * w.track_m;
      wheel += half * s;
      dwheel = half * ds;
      ddwheel = half * dds;
    }
  }
  // The floor's tilt and vibration as functions of the wheel distance, by the chain rule in time.
  auto inTime = [&](const Wave& wave, double* f, double* df, double* ddf) {
    double d1, d2;
    wave.eval(wheel, f, &d1, &d2);
    *df = d1 * dwheel;
    *ddf = d2 * dwheel * dwheel + d1 * ddwheel;
  };
  double bp, dbp, ddbp, br, dbr, ddbr, lz, dlz, ddlz;
  inTime(tilt_pitch_, &bp, &dbp, &ddbp);
  inTime(tilt_roll_, &br, &dbr, &ddbr);
  inTime(lift_, &lz, &dlz, &ddlz);

  // R_world_base = Rz(yaw) Ry(pitch) Rx(roll) (body axes). For R = R_prev Rot(k, a): omega gains
  // R_prev k a', alpha gains R_prev k a'' + omega_prev x (R_prev k a').
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, ez).toRotationMatrix();
  Eigen::Vector3d omega = dyaw * ez, alpha = ddyaw * ez;
  const Eigen::Vector3d ky = Rz * Eigen::Vector3d::UnitY();
  alpha += ky * ddbp + omega.cross(ky) * dbp;
  omega += ky * dbp;
  const Eigen::Matrix3d R1 = Rz * Eigen::AngleAxisd(bp, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d kx = R1 * Eigen::Vector3d::UnitX();
  alpha += kx * ddbr + omega.cross(kx) * dbr;
  omega += kx * dbr;
  const Eigen::Matrix3d R_wb = R1 * Eigen::AngleAxisd(br, Eigen::Vector3d::UnitX()).toRotationMatrix();

  // The rigid mount: camera at (forward, 0, height) in the base, oriented as a camera of the mount's
  // pitch and roll looking along the base's +x.
  const Eigen::Matrix3d R_wc = R_wb * worldFromCameraRotation(0.0, w.pitch_rad, w.roll_rad);
  const Eigen::Vector3d m = R_wb * Eigen::Vector3d(w.forward_m, 0.0, w.height_m);

  TrajectoryState s;
  s.t = t;
  s.position = Eigen::Vector3d(xy.x(), xy.y(), lz) + m;
  s.velocity = Eigen::Vector3d(dxy.x(), dxy.y(), dlz) + omega.cross(m);
  s.acceleration = Eigen::Vector3d(ddxy.x(), ddxy.y(), ddlz) + alpha.cross(m) + omega.cross(omega.cross(m));

  // Angles of the CONVENTIONS.md prior; yaw continuous (unwrapped) next to the base's.
  pitchRollFromGravity(R_wc.transpose() * Eigen::Vector3d(0.0, 0.0, -1.0), &s.pitch, &s.roll);
  const Eigen::Vector3d axis = R_wc.col(2);
  s.yaw = std::hypot(axis.x(), axis.y()) > 1e-12 ? yaw + wrapPi(std::atan2(axis.y(), axis.x()) - yaw) : yaw;
  // Rebuilt from the angles so that the state is exactly worldFromCameraRotation(yaw, pitch, roll)
  // (it equals R_wc to rounding).
  s.R_world_cam = worldFromCameraRotation(s.yaw, s.pitch, s.roll);
  s.angular_velocity_cam = s.R_world_cam.transpose() * omega;
  s.angular_acceleration_cam = s.R_world_cam.transpose() * alpha;

  // Euler rates from omega = yaw' ez + pitch' a + roll' c (a: the camera's x axis before the roll,
  // c: the optical axis; trajectory.cpp), solvable wherever sin(pitch) != 0.
  const Eigen::Vector3d a(std::sin(s.yaw), -std::cos(s.yaw), 0.0);
  const Eigen::Vector3d c = s.R_world_cam.col(2);
  Eigen::Matrix3d M;
  M << ez, a, c;
  if (std::fabs(std::sin(s.pitch)) > 1e-9) {
    const Eigen::Matrix3d Minv = M.inverse();
    s.euler_rate = Minv * omega;
    const double yd = s.euler_rate[0], pd = s.euler_rate[1], rd = s.euler_rate[2];
    s.euler_accel = Minv * (alpha - pd * yd * ez.cross(a) - rd * omega.cross(c));
  }
  return s;
}

}  // namespace pose_aware_depth
